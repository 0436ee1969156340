//! `deadzone montecarlo`: true widths and plant parameters drawn from declared
//! distributions, unknown to the compensator, which keeps its nominal design:
//!
//! ```toml
//! [montecarlo]
//! runs = 1000
//! seed = 1
//!
//! [[montecarlo.vary]]
//! field = "deadzone.d_plus"
//! uniform = [0.1, 0.4]
//!
//! [[montecarlo.vary]]
//! field = "plant.I"
//! normal = { mean = 1.5, sd = 0.1, min = 1.2, max = 1.8 }
//! ```
//!
//! Draw `k` comes from a ChaCha8 generator seeded with `seed` on stream `k`, so every run
//! is reproducible on its own, whatever the thread count, order or shard.

use std::path::{Path, PathBuf};

use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::output::{csv::save_csv, write_atomic, OutputError};
use crate::plot;
use crate::run::execute;
use crate::scenario::{CompensatorKind, RunSpec, Scenario, ScenarioError};

use super::{records_csv, runs_with, set_field, Job, Metric, RunRecord, Stats};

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

/// One drawn field and its distribution (exactly one of `uniform`, `normal`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vary {
    /// The field's path in the scenario file.
    pub field: String,
    /// Uniform on `[lo, hi]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uniform: Option<[f64; 2]>,
    /// Normal, truncated to `[min, max]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<Normal>,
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
const DESIGN_TABLES: [&str; 6] = [
    "design",
    "compensator",
    "tuning",
    "flex",
    "flexdamp",
    "montecarlo",
];

impl MonteCarloSpec {
    fn check(&self) -> Result<(), ScenarioError> {
        let bad = |field: String, reason: String| ScenarioError::Invalid { field, reason };
        if self.runs == 0 || self.runs > 10_000_000 {
            return Err(bad(
                "montecarlo.runs".into(),
                format!("must be 1 to 10000000, got {}", self.runs),
            ));
        }
        if !(self.converged_within.is_finite() && self.converged_within > 0.0) {
            return Err(bad(
                "montecarlo.converged_within".into(),
                "must be > 0".into(),
            ));
        }
        for (i, v) in self.vary.iter().enumerate() {
            let f = |x: &str| format!("montecarlo.vary[{i}].{x}");
            if DESIGN_TABLES
                .iter()
                .any(|t| v.field.split('.').next() == Some(t))
            {
                return Err(bad(
                    f("field"),
                    format!("{:?} belongs to the controller's design, which knows only nominal values: use a sweep", v.field),
                ));
            }
            match (v.uniform, v.normal) {
                (Some([lo, hi]), None) if lo.is_finite() && hi.is_finite() && lo <= hi => {}
                (Some(_), None) => {
                    return Err(bad(
                        f("uniform"),
                        "needs finite [lo, hi] with lo <= hi".into(),
                    ))
                }
                (None, Some(n)) => {
                    if !(n.sd > 0.0 && n.sd.is_finite() && n.mean.is_finite() && n.min < n.max) {
                        return Err(bad(
                            f("normal"),
                            "needs finite mean, sd > 0 and min < max".into(),
                        ));
                    }
                    if n.max < n.mean - 6.0 * n.sd || n.min > n.mean + 6.0 * n.sd {
                        return Err(bad(
                            f("normal"),
                            "[min, max] lies beyond 6 sd of the mean".into(),
                        ));
                    }
                }
                _ => {
                    return Err(bad(
                        f("field"),
                        "give exactly one of uniform = [lo, hi] or normal = {...}".into(),
                    ))
                }
            }
        }
        Ok(())
    }
}

/// A uniform `f64` in `[0, 1)` from 53 random bits.
fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The values of draw `k`: one per `vary` entry, in order.
pub fn draw(spec: &MonteCarloSpec, k: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    rng.set_stream(k as u64);
    spec.vary
        .iter()
        .map(|v| match (v.uniform, v.normal) {
            (Some([lo, hi]), _) => lo + (hi - lo) * unit(&mut rng),
            (_, Some(n)) => loop {
                // Box–Muller; 1 − u ∈ (0, 1] keeps the logarithm finite.
                let (u1, u2) = (1.0 - unit(&mut rng), unit(&mut rng));
                let z = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
                let x = n.mean + n.sd * z;
                if (n.min..=n.max).contains(&x) {
                    break x;
                }
            },
            _ => unreachable!("checked"),
        })
        .collect()
}

/// The runs of a Monte Carlo study: draw `k` runs every case and condition, with the true
/// plant and widths drawn and the controller designed for the nominal scenario.
pub fn plan(s: &Scenario) -> Result<Vec<Job>, ScenarioError> {
    let mc = s
        .montecarlo
        .as_ref()
        .ok_or_else(|| ScenarioError::Invalid {
            field: "montecarlo".into(),
            reason: "declare a [montecarlo] table with [[montecarlo.vary]] entries".into(),
        })?;
    mc.check()?;
    let mut nominal = s.clone();
    nominal.montecarlo = None;
    let base = nominal.runs()?;
    for (i, v) in mc.vary.iter().enumerate() {
        set_field(&nominal, &v.field, 0.0).map_err(|e| ScenarioError::Invalid {
            field: format!("montecarlo.vary[{i}].field"),
            reason: e.to_string(),
        })?;
    }
    let per = base.len();
    let mut jobs = Vec::with_capacity(mc.runs * per);
    for k in 0..mc.runs {
        let x = draw(mc, k);
        let values: Vec<(String, f64)> = mc.vary.iter().map(|v| v.field.clone()).zip(x).collect();
        let specs = runs_with(&nominal, &values);
        for j in 0..per {
            let spec = specs
                .as_ref()
                .map(|v| with_nominal_design(&v[j], &base[j]))
                .map_err(Clone::clone);
            jobs.push(Job {
                index: k * per + j,
                values: values.clone(),
                spec,
                labels: (base[j].case.clone(), base[j].condition.name().to_string()),
            });
        }
    }
    Ok(jobs)
}

/// The drawn run with the controller of the nominal run: gains, reference, initial model
/// state and the nominal plant for the linearizing law.
fn with_nominal_design(drawn: &RunSpec, nominal: &RunSpec) -> RunSpec {
    let mut r = drawn.clone();
    r.alpha = nominal.alpha;
    r.f = nominal.f.clone();
    r.p = nominal.p.clone();
    r.pb = nominal.pb.clone();
    r.gamma = nominal.gamma;
    r.k_e = nominal.k_e;
    r.amp = nominal.amp;
    r.bias = nominal.bias;
    r.zm0 = nominal.zm0.clone();
    r.compensator = nominal.compensator;
    r.linearization = nominal.linearization;
    if r.compensator.kind != CompensatorKind::FixedTrue {
        r.dhat0 = nominal.dhat0;
    }
    r.nominal_plant = Some(nominal.plant.clone());
    r
}

/// Whether both final estimates are within `tol` (relative) of the true widths.
pub fn converged(r: &RunRecord, tol: f64) -> bool {
    r.metrics.as_ref().is_some_and(|m| {
        (m.final_dhat_plus - r.d[0]).abs() <= tol * r.d[0].abs()
            && (m.final_dhat_minus - r.d[1]).abs() <= tol * r.d[1].abs()
    })
}

/// Writes `summary.csv` (one row per run), `stats.csv` and `summary.md` (mean, median,
/// 5/95 % of every metric per case and condition, convergence rate, failures),
/// histograms, and the worst runs' trajectories and figures under `worst/`.
///
/// Returns the files and the text of `summary.md`, as computed here (to print it, never
/// read it back: the folder is another process's once this one has released it).
pub fn write(dir: &Path, s: &Scenario, records: &[RunRecord]) -> Result<Written, OutputError> {
    let mc = s.montecarlo.as_ref().expect("planned");
    let output = s.signals().output;
    let mut files = vec![write_atomic(
        &dir.join("summary.csv"),
        records_csv(records).as_bytes(),
    )?];
    let mut groups: Vec<(String, String)> = Vec::new();
    for r in records {
        let g = (r.case.clone(), r.condition.clone());
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    let mut md = format!(
        "# Monte Carlo: {} draws, seed {}\n\n| case | condition | runs | failed | converged within {} % | metric | mean | median | 5 % | 95 % |\n|---|---|---|---|---|---|---|---|---|---|\n",
        mc.runs,
        mc.seed,
        100.0 * mc.converged_within
    );
    let mut stats_csv = String::from("case,condition,metric,n,mean,median,p5,p95\n");
    let mut buf = ryu::Buffer::new();
    for (c, k) in &groups {
        let rs: Vec<&RunRecord> = records
            .iter()
            .filter(|r| &r.case == c && &r.condition == k)
            .collect();
        let ok: Vec<&RunRecord> = rs.iter().copied().filter(|r| r.ok()).collect();
        let failed = rs.len() - ok.len();
        let conv = if k == "dzcomp" {
            format!(
                "{:.1} %",
                100.0
                    * ok.iter()
                        .filter(|r| converged(r, mc.converged_within))
                        .count() as f64
                    / rs.len().max(1) as f64
            )
        } else {
            "-".into()
        };
        for (mi, m) in Metric::ALL.iter().enumerate() {
            let st = Stats::of(
                ok.iter()
                    .filter_map(|r| r.metrics.as_ref().map(|mm| m.of(mm))),
            );
            stats_csv += &format!("{c},{k},{m},{}", st.n);
            for v in [st.mean, st.median, st.p5, st.p95] {
                stats_csv.push(',');
                stats_csv += buf.format(v);
            }
            stats_csv.push('\n');
            let lead = if mi == 0 {
                format!("| {c} | {k} | {} | {failed} | {conv} ", rs.len())
            } else {
                "| | | | | ".into()
            };
            md += &format!(
                "{lead}| {m} | {:.3e} | {:.3e} | {:.3e} | {:.3e} |\n",
                st.mean, st.median, st.p5, st.p95
            );
        }
        let values: Vec<f64> = ok
            .iter()
            .filter_map(|r| r.metrics.map(|m| m.rms_last20))
            .collect();
        if !values.is_empty() {
            files.extend(plot::histogram(
                &dir.join(format!("hist_rms_last20_{c}_{k}")),
                &format!(
                    "RMS error over the last 20 %, {c} {k} ({} runs)",
                    values.len()
                ),
                &format!("RMS e, last 20 % {}", output.unit_label()),
                &values,
                30,
            )?);
        }
        if k == "dzcomp" {
            let err: Vec<f64> = ok
                .iter()
                .filter_map(|r| {
                    r.metrics.map(|m| {
                        ((m.final_dhat_plus - r.d[0]) / r.d[0])
                            .abs()
                            .max(((m.final_dhat_minus - r.d[1]) / r.d[1]).abs())
                    })
                })
                .collect();
            if !err.is_empty() {
                let threshold = format!(
                    "converged within {} % (montecarlo.converged_within)",
                    crate::format::number(100.0 * mc.converged_within)
                );
                files.extend(plot::histogram_marked(
                    &dir.join(format!("hist_dhat_error_{c}")),
                    &format!("largest relative error of the final width estimates, {c}"),
                    "max |dhat - d| / d (relative)",
                    &err,
                    30,
                    Some((mc.converged_within, &threshold)),
                )?);
            }
        }
    }
    let failures: Vec<&RunRecord> = records.iter().filter(|r| !r.ok()).collect();
    if !failures.is_empty() {
        md += "\n## Failed runs\n\n| index | case | condition | values | reason |\n|---|---|---|---|---|\n";
        for r in failures.iter().take(50) {
            md += &format!(
                "| {} | {} | {} | {:?} | {} |\n",
                r.index,
                r.case,
                r.condition,
                r.values,
                r.failure.as_deref().unwrap_or("")
            );
        }
    }
    files.push(write_atomic(&dir.join("stats.csv"), stats_csv.as_bytes())?);
    files.push(write_atomic(&dir.join("summary.md"), md.as_bytes())?);
    files.extend(write_worst(dir, s, records, mc.keep_worst)?);
    Ok(Written { files, summary: md })
}

/// What [`write()`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// The files.
    pub files: Vec<PathBuf>,
    /// The text of `summary.md`.
    pub summary: String,
}

/// The title of a worst-run figure: `worst run 17: flex, dzcomp — d+ = 0.31 N m,
/// d- = 0.12 N m, plant.I = 1.52 kg m^2`, the drawn values as [`crate::format::number`]
/// writes them, the widths named `d+`, `d-`, every value with its unit where
/// [`super::sweep::field_unit`] knows one.
pub(crate) fn worst_title(s: &Scenario, r: &RunRecord) -> String {
    let values: Vec<String> = r
        .values
        .iter()
        .map(|(field, v)| {
            let name = match field.as_str() {
                "deadzone.d_plus" => "d+",
                "deadzone.d_minus" => "d-",
                other => other,
            };
            let unit =
                super::sweep::field_unit(s, field).map_or(String::new(), |u| format!(" {u}"));
            format!("{name} = {}{unit}", crate::format::number(*v))
        })
        .collect();
    let head = format!("worst run {}: {}, {}", r.index, r.case, r.condition);
    if values.is_empty() {
        head
    } else {
        format!("{head} \u{2014} {}", values.join(", "))
    }
}

/// The `count` worst runs of every case and condition (by RMS over the last 20 %, failures
/// first, then by index), grouped in the order the groups first appear.
pub(crate) fn worst_runs(records: &[RunRecord], count: usize) -> Vec<&RunRecord> {
    let score = |r: &RunRecord| {
        if r.ok() {
            r.metrics.map_or(f64::INFINITY, |m| m.rms_last20)
        } else {
            f64::INFINITY
        }
    };
    let mut groups: Vec<(&str, &str)> = Vec::new();
    for r in records {
        let g = (r.case.as_str(), r.condition.as_str());
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    let mut out = Vec::new();
    for (c, k) in groups {
        let mut cand: Vec<&RunRecord> = records
            .iter()
            .filter(|r| r.case == c && r.condition == k)
            .collect();
        cand.sort_by(|a, b| score(b).total_cmp(&score(a)).then(a.index.cmp(&b.index)));
        cand.truncate(count);
        out.extend(cand);
    }
    out
}

/// Re-runs the `count` worst runs of every case and condition (see [`worst_runs`]) and keeps
/// their trajectories and figures under `worst/`.
fn write_worst(
    dir: &Path,
    s: &Scenario,
    records: &[RunRecord],
    count: usize,
) -> Result<Vec<PathBuf>, OutputError> {
    let cand = worst_runs(records, count);
    let Ok(jobs) = plan(s) else {
        return Ok(Vec::new());
    };
    let mut files = Vec::new();
    for r in cand {
        let Some(Ok(spec)) = jobs
            .iter()
            .find(|j| j.index == r.index)
            .map(|j| j.spec.as_ref())
        else {
            continue;
        };
        let Ok(o) = execute(spec, &|_| {}) else {
            continue;
        };
        if o.trajectory.is_empty() {
            continue;
        }
        let stem = dir
            .join("worst")
            .join(format!("{:06}_{}", r.index, spec.stem()));
        files.push(save_csv(
            &stem.with_extension("csv"),
            &o.trajectory,
            &spec.signals,
            spec.csv_every,
        )?);
        files.extend(plot::case_figure(
            &stem,
            &worst_title(s, r),
            &spec.signals,
            &[(spec.condition.label(), &o.trajectory)],
            spec.d,
        )?);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> MonteCarloSpec {
        MonteCarloSpec {
            runs: 10,
            seed: 7,
            converged_within: 0.05,
            keep_worst: 1,
            vary: vec![
                Vary {
                    field: "deadzone.d_plus".into(),
                    uniform: Some([0.1, 0.3]),
                    normal: None,
                },
                Vary {
                    field: "plant.I".into(),
                    uniform: None,
                    normal: Some(Normal {
                        mean: 1.5,
                        sd: 0.1,
                        min: 1.4,
                        max: 1.6,
                    }),
                },
            ],
        }
    }

    #[test]
    fn draws_are_reproducible_and_in_range() {
        let s = spec();
        for k in 0..200 {
            let a = draw(&s, k);
            assert_eq!(a, draw(&s, k));
            assert!((0.1..0.3).contains(&a[0]) && (1.4..=1.6).contains(&a[1]));
        }
        assert_ne!(draw(&s, 0), draw(&s, 1));
    }

    #[test]
    fn design_fields_cannot_be_drawn() {
        let mut s = spec();
        s.vary[0].field = "design.lambda".into();
        assert!(s
            .check()
            .unwrap_err()
            .to_string()
            .contains("montecarlo.vary[0].field"));
    }

    fn record(index: usize, case: &str, condition: &str, rms_last20: Option<f64>) -> RunRecord {
        RunRecord {
            index,
            values: vec![
                ("deadzone.d_plus".into(), 0.31),
                ("deadzone.d_minus".into(), 0.12),
                ("plant.I".into(), 1.52),
                ("design.kappa".into(), 0.0125),
            ],
            case: case.into(),
            condition: condition.into(),
            d: [0.31, 0.12],
            status: if rms_last20.is_some() { "ok" } else { "failed" }.into(),
            failure: None,
            metrics: rms_last20.map(|r| crate::metrics::Metrics {
                rms: r,
                rms_last20: r,
                max_abs: r,
                max_abs_last20: r,
                iae: r,
                ise: r,
                itae: r,
                final_dhat_plus: 0.3,
                final_dhat_minus: 0.1,
                min_abs_w: 0.0,
                samples: 10,
            }),
        }
    }

    /// Readable titles: the drawn values as numbers with their units, no debug dump.
    #[test]
    fn worst_titles_read_as_words() {
        let s = Scenario::main();
        let title = worst_title(&s, &record(17, "flex", "dzcomp", Some(1e-3)));
        assert_eq!(
            title,
            "worst run 17: flex, dzcomp \u{2014} d+ = 0.31 N m, d- = 0.12 N m, \
             plant.I = 1.52 kg m^2, design.kappa = 0.0125"
        );
        assert!(!title.contains('(') && !title.contains('"'), "{title}");
        let mut bare = record(3, "flexdamp", "dz", None);
        bare.values.clear();
        assert_eq!(worst_title(&s, &bare), "worst run 3: flexdamp, dz");
    }

    /// Every case and condition gets its own worst runs, worst (failures) first.
    #[test]
    fn worst_runs_of_every_case_and_condition() {
        let records = vec![
            record(0, "flex", "dzcomp", Some(1e-3)),
            record(1, "flex", "dz", Some(1e-2)),
            record(2, "flexdamp", "dzcomp", Some(1e-5)),
            record(3, "flex", "dzcomp", Some(5e-3)),
            record(4, "flex", "dz", Some(2e-2)),
            record(5, "flexdamp", "dzcomp", None),
            record(6, "flex", "dzcomp", Some(2e-3)),
            record(7, "flexdamp", "dzcomp", Some(1e-4)),
        ];
        let worst: Vec<usize> = worst_runs(&records, 2).iter().map(|r| r.index).collect();
        assert_eq!(worst, [3, 6, 4, 1, 5, 7]);
        let one: Vec<usize> = worst_runs(&records, 1).iter().map(|r| r.index).collect();
        assert_eq!(one, [3, 4, 5]);
        assert!(worst_runs(&records, 0).is_empty());
    }
}
