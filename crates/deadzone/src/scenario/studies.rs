//! The study tables of a scenario file: the `[[sweep]]` axes and the `[montecarlo]` study.
//! They are part of the schema (the study modules use them; they import nothing back).
//!
//! Choices that exclude each other are enums (an axis has a list of values or a range, a
//! drawn field one distribution). The file keeps its flat form (`values = [...]` or
//! `from`/`to`/`steps`; `uniform = [...]` or `normal = {...}`): each type reads and writes
//! through a mirror of that form, and a file that gives both is refused when it is parsed,
//! with the field named.

use serde::{Deserialize, Serialize};

/// Spacing of a `from`/`to`/`steps` axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// Equal steps.
    #[default]
    Linear,
    /// Equal ratios (`from`, `to` > 0).
    Log,
}

/// The values of a sweep axis.
#[derive(Debug, Clone, PartialEq)]
pub enum AxisValues {
    /// `values = [...]`: the values as given.
    List(Vec<f64>),
    /// `from`, `to`, `steps` (and `scale`): `steps` values from `from` to `to`.
    Range {
        /// First value.
        from: f64,
        /// Last value.
        to: f64,
        /// Number of values (≥ 2).
        steps: usize,
        /// Spacing.
        scale: Scale,
    },
}

/// One swept axis: a field, or several fields set to the same value at each point
/// (`field = ["sensors.channel[0].counts", "sensors.channel[1].counts"]`: both encoders of
/// the same resolution).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SweepAxisFile", into = "SweepAxisFile")]
pub struct SweepAxis {
    /// The field's path in the scenario file (`deadzone.d_plus`, `plant.I`, `model.params.k`);
    /// of a list, the first.
    pub field: String,
    /// The other fields of a list, set to the same values as `field` (empty for one field).
    pub linked: Vec<String>,
    /// Its values.
    pub values: AxisValues,
}

impl SweepAxis {
    /// Every field of the axis: `field`, then the linked ones.
    pub fn fields(&self) -> impl Iterator<Item = &str> {
        std::iter::once(self.field.as_str()).chain(self.linked.iter().map(String::as_str))
    }

    /// The axis in words: its field, or its fields joined by ` = `.
    pub fn name(&self) -> String {
        self.fields().collect::<Vec<_>>().join(" = ")
    }
}

/// `field` as written in the file: one path, or a list of paths set together.
#[derive(Serialize)]
#[serde(untagged)]
enum FieldsFile {
    One(String),
    Many(Vec<String>),
}

impl<'de> Deserialize<'de> for FieldsFile {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Paths;
        impl<'de> serde::de::Visitor<'de> for Paths {
            type Value = FieldsFile;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a field path (\"deadzone.d_plus\") or a list of field paths set together",
                )
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<FieldsFile, E> {
                Ok(FieldsFile::One(v.to_string()))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<FieldsFile, A::Error> {
                let mut paths = Vec::new();
                while let Some(p) = a.next_element::<String>()? {
                    paths.push(p);
                }
                Ok(FieldsFile::Many(paths))
            }
        }
        d.deserialize_any(Paths)
    }
}

/// A `[[sweep]]` entry as written in the file.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepAxisFile {
    field: FieldsFile,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    values: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    from: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    to: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    steps: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    scale: Option<Scale>,
}

impl TryFrom<SweepAxisFile> for SweepAxis {
    type Error = String;

    fn try_from(f: SweepAxisFile) -> Result<Self, String> {
        let (field, linked) = match f.field {
            FieldsFile::One(one) => (one, Vec::new()),
            FieldsFile::Many(many) => {
                let mut many = many.into_iter();
                let Some(first) = many.next() else {
                    return Err("sweep axis: field = [] names no field; give one path or a list of paths set together".into());
                };
                let linked: Vec<String> = many.collect();
                let all: Vec<&String> = std::iter::once(&first).chain(&linked).collect();
                for (i, path) in all.iter().enumerate() {
                    if all[..i].contains(path) {
                        return Err(format!(
                            "sweep axis {first:?}: field {path:?} is listed twice"
                        ));
                    }
                }
                (first, linked)
            }
        };
        let which = |s: &str| format!("sweep axis {field:?}: {s}");
        let values = match (f.values, f.from, f.to, f.steps) {
            (Some(_), Some(_), _, _) | (Some(_), _, Some(_), _) | (Some(_), _, _, Some(_)) => {
                return Err(which(
                    "give either values = [...] or from, to and steps, not both",
                ))
            }
            (Some(_), None, None, None) if f.scale == Some(Scale::Log) => {
                return Err(which(
                    "scale applies to from, to and steps, not to a list of values",
                ))
            }
            (Some(v), None, None, None) => AxisValues::List(v),
            (None, Some(from), Some(to), Some(steps)) => AxisValues::Range {
                from,
                to,
                steps,
                scale: f.scale.unwrap_or_default(),
            },
            (None, None, None, None) => {
                return Err(which("give values = [...] or from, to and steps"))
            }
            (None, from, to, steps) => {
                let missing: Vec<&str> = [("from", from.is_none()), ("to", to.is_none())]
                    .into_iter()
                    .chain([("steps", steps.is_none())])
                    .filter(|(_, m)| *m)
                    .map(|(n, _)| n)
                    .collect();
                return Err(which(&format!(
                    "a range needs from, to and steps; {} missing",
                    missing.join(" and ")
                )));
            }
        };
        Ok(Self {
            field,
            linked,
            values,
        })
    }
}

impl From<SweepAxis> for SweepAxisFile {
    fn from(a: SweepAxis) -> Self {
        let (values, from, to, steps, scale) = match a.values {
            AxisValues::List(v) => (Some(v), None, None, None, Scale::Linear),
            AxisValues::Range {
                from,
                to,
                steps,
                scale,
            } => (None, Some(from), Some(to), Some(steps), scale),
        };
        // One field is written as a string, as the file has always had it.
        let field = if a.linked.is_empty() {
            FieldsFile::One(a.field)
        } else {
            FieldsFile::Many(std::iter::once(a.field).chain(a.linked).collect())
        };
        Self {
            field,
            values,
            from,
            to,
            steps,
            // Written always, as the file has always had it.
            scale: Some(scale),
        }
    }
}

/// The Monte Carlo study of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarloSpec {
    /// Number of draws (each runs every case and condition of the scenario).
    #[serde(default = "default_runs")]
    pub runs: usize,
    /// Seed of the generator.
    #[serde(default)]
    pub seed: u64,
    /// A run has converged if both final estimates are within this fraction of the true widths.
    #[serde(default = "default_within")]
    pub converged_within: f64,
    /// How many of the worst runs (largest RMS over the last 20 %) of every case and condition
    /// keep their trajectories and figures.
    #[serde(default = "default_worst")]
    pub keep_worst: usize,
    /// The drawn fields.
    #[serde(default)]
    pub vary: Vec<Vary>,
}

fn default_runs() -> usize {
    100
}
fn default_within() -> f64 {
    0.05
}
fn default_worst() -> usize {
    3
}

/// How a field is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    /// `uniform = [lo, hi]`: uniform on `[lo, hi]`.
    Uniform([f64; 2]),
    /// `normal = { mean, sd, min, max }`: normal, truncated to `[min, max]`.
    Normal(Normal),
}

/// One drawn field and its distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "VaryFile", into = "VaryFile")]
pub struct Vary {
    /// The field's path in the scenario file.
    pub field: String,
    /// Its distribution.
    pub distribution: Distribution,
}

/// A `[[montecarlo.vary]]` entry as written in the file.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct VaryFile {
    field: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    uniform: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    normal: Option<Normal>,
}

impl TryFrom<VaryFile> for Vary {
    type Error = String;

    fn try_from(f: VaryFile) -> Result<Self, String> {
        let distribution = match (f.uniform, f.normal) {
            (Some(u), None) => Distribution::Uniform(u),
            (None, Some(n)) => Distribution::Normal(n),
            (Some(_), Some(_)) => {
                return Err(format!(
                    "montecarlo.vary {:?}: give one of uniform = [lo, hi] or normal = {{...}}, not both",
                    f.field
                ))
            }
            (None, None) => {
                return Err(format!(
                    "montecarlo.vary {:?}: give uniform = [lo, hi] or normal = {{...}}",
                    f.field
                ))
            }
        };
        Ok(Self {
            field: f.field,
            distribution,
        })
    }
}

impl From<Vary> for VaryFile {
    fn from(v: Vary) -> Self {
        let (uniform, normal) = match v.distribution {
            Distribution::Uniform(u) => (Some(u), None),
            Distribution::Normal(n) => (None, Some(n)),
        };
        Self {
            field: v.field,
            uniform,
            normal,
        }
    }
}

/// A normal distribution truncated to `[min, max]` (by rejection).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normal {
    /// Mean.
    pub mean: f64,
    /// Standard deviation (> 0).
    pub sd: f64,
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
}

/// Fields that describe the controller, not the unknown plant: they cannot be drawn.
pub(crate) const DESIGN_TABLES: [&str; 6] = [
    "design",
    "compensator",
    "tuning",
    "flex",
    "flexdamp",
    "montecarlo",
];
