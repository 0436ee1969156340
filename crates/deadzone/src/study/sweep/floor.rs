//! The quantization floor of a sweep over a sensor's resolution.
//!
//! A channel of quantum `q` reads `m = q·round(c/q)`. When `c` moves over many counts, the
//! rounding error `ε = m − c` is uniform on `[−q/2, q/2]`, so
//!
//! ```text
//! E[ε²] = (1/q) ∫_{−q/2}^{q/2} ε² dε = q²/12,   RMS ε = q/√12,
//! ```
//!
//! with `q = 2π/counts` for an encoder given in counts per revolution. This is the floor
//! issue 29 names for the RMS of the tracking error `e = y − z_m1` when the channel measures
//! the output `y`: the error of what the controller is told about `y`. It is a reference
//! level, not a bound (an estimator on a model can average below it).
//!
//! A sweep axis that sets `sensors.channel[i].counts` or `.quantum` (alone or linked with
//! other fields) is a resolution axis. Its floor is that of the channel whose `of` is the
//! plant's output `h(x)` (written as `model.h` is, spaces aside; `x1` for the arm). Where
//! the swept channels do not measure the output, or the metric is not an RMS of `e`, no floor
//! is drawn and the figure's caption and the summary's `quantization_floor_of` column say why.

use std::path::{Path, PathBuf};

use crate::output::OutputError;
use crate::plot;
use crate::scenario::{counts_quantum, Condition, Scenario};
use crate::study::{Metric, RunRecord};

use super::{axis_label, axis_number, axis_value, metric_label};

/// `q/√12`: the RMS of the rounding error of a channel of quantum `q`.
pub fn quantization_floor(q: f64) -> f64 {
    q / 12f64.sqrt()
}

/// How a field sets a channel's resolution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resolution {
    /// `counts` per revolution: `q = 2π/counts`.
    Counts,
    /// `quantum`: `q` itself.
    Quantum,
}

impl Resolution {
    /// The quantum `q` a value of the field gives.
    pub fn quantum(self, value: f64) -> f64 {
        match self {
            Resolution::Counts => counts_quantum(value),
            Resolution::Quantum => value,
        }
    }
}

/// The channel and the resolution a path sets: `sensors.channel[i].counts` or `.quantum`.
pub fn resolution_field(path: &str) -> Option<(usize, Resolution)> {
    let rest = path.strip_prefix("sensors.channel[")?;
    let (i, field) = rest.split_once("].")?;
    let kind = match field {
        "counts" => Resolution::Counts,
        "quantum" => Resolution::Quantum,
        _ => return None,
    };
    Some((i.parse().ok()?, kind))
}

/// The channel measuring the output on a resolution axis.
#[derive(Debug, Clone, PartialEq)]
pub struct FloorChannel {
    /// Its index in `[[sensors.channel]]`.
    pub index: usize,
    /// What it is, in words.
    pub name: String,
    /// `c(x)`, as written.
    pub of: String,
    /// How the axis sets its resolution.
    pub resolution: Resolution,
}

/// The floor of a sweep with a resolution axis.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepFloor {
    /// The resolution axis: the first one that sets the output's channel, else the first.
    pub axis: usize,
    /// The output's channel, or why the axis' channels set no floor on `e`.
    pub channel: Result<FloorChannel, String>,
}

/// The plant's output `h(x)` as written (the arm's is `x1`).
fn output_expression(s: &Scenario) -> &str {
    s.model.as_ref().map_or("x1", |m| m.h.one().unwrap_or(""))
}

/// `text` without white space.
fn squeezed(text: &str) -> String {
    text.split_whitespace().collect()
}

impl SweepFloor {
    /// The floor of `s`'s sweep, if an axis sets a channel's resolution.
    pub fn of(s: &Scenario) -> Option<Self> {
        let h = output_expression(s);
        let channels = s.sensors.as_ref().map_or(&[][..], |x| &x.channels[..]);
        let mut first: Option<Self> = None;
        for (axis, a) in s.sweep.iter().enumerate() {
            let mut why = Vec::new();
            for (index, resolution) in a.fields().filter_map(resolution_field) {
                let Some(c) = channels.get(index) else {
                    why.push(format!("sensors.channel[{index}] does not exist"));
                    continue;
                };
                if squeezed(&c.of) == squeezed(h) {
                    let channel = FloorChannel {
                        index,
                        name: c.name.clone(),
                        of: c.of.clone(),
                        resolution,
                    };
                    return Some(Self {
                        axis,
                        channel: Ok(channel),
                    });
                }
                why.push(format!(
                    "sensors.channel[{index}] ({}) measures {}, not the output {} = {h}",
                    c.name,
                    c.of.trim(),
                    s.signals().output.name
                ));
            }
            if first.is_none() && !why.is_empty() {
                first = Some(Self {
                    axis,
                    channel: Err(why.join("; ")),
                });
            }
        }
        first
    }

    /// The floor `q/√12` at the axis value `value`, where the axis sets the output's channel.
    pub fn at(&self, value: f64) -> Option<f64> {
        let c = self.channel.as_ref().ok()?;
        Some(quantization_floor(c.resolution.quantum(value)))
    }

    /// The floor's channel in words (`sensors.channel[0] (link encoder) measures the output
    /// y = x1`), or `none: ` and why there is no floor.
    pub fn source(&self, s: &Scenario) -> String {
        match &self.channel {
            Ok(c) => format!(
                "sensors.channel[{}] ({}) measures the output {} = {}",
                c.index,
                c.name,
                s.signals().output.name,
                c.of.trim()
            ),
            Err(why) => format!("none: {why}"),
        }
    }

    /// Whether the floor is drawn on a figure of `metric`, or why not: `q/√12` is an RMS, so
    /// only `rms` and `rms_last20` are compared with it.
    pub fn drawn_for(&self, metric: Metric) -> Result<&FloorChannel, String> {
        let c = self.channel.as_ref().map_err(String::clone)?;
        match metric {
            Metric::Rms | Metric::RmsLast20 => Ok(c),
            m => Err(format!(
                "q/\u{221a}12 is the RMS of the quantization error and {} is not an RMS of e",
                m.name()
            )),
        }
    }

    /// The summary's columns `quantization_floor` (`q/√12` in the output's unit, empty
    /// without a floor) and `quantization_floor_of` (its channel, or why there is none) of
    /// record `r`.
    pub fn cells(&self, s: &Scenario, r: &RunRecord) -> [String; 2] {
        let floor = self
            .at(axis_value(s, r, self.axis))
            .map_or(String::new(), |f| {
                crate::output::Shortest::new().format(f).to_string()
            });
        [floor, format!("\"{}\"", self.source(s).replace('"', "'"))]
    }
}

/// The names of the summary's floor columns ([`SweepFloor::cells`]).
pub const COLUMNS: [&str; 2] = ["quantization_floor", "quantization_floor_of"];

/// A line of a figure: its label, `x` and `y`.
type Line = (String, Vec<f64>, Vec<f64>);

/// The figures of `metric` against the resolution axis, log–log, with the floor drawn as a
/// dashed black line where [`SweepFloor::drawn_for`] allows and the reason in the caption
/// where not. One axis: `sweep_<metric>` (every case and condition) and
/// `sweep_<metric>_<case>_log` (the conditions of a case). Two axes: per case and condition
/// `sweep_<metric>_<case>_<condition>_log`, a line per value of the other axis.
pub(super) fn figures(
    dir: &Path,
    s: &Scenario,
    records: &[RunRecord],
    metric: Metric,
    groups: &[(String, Condition)],
    floor: &SweepFloor,
) -> Result<Vec<PathBuf>, OutputError> {
    let a = floor.axis;
    let name = metric.name();
    let value_of = |r: &RunRecord| match (&r.metrics, r.ok()) {
        (Some(m), true) => metric.of(m),
        _ => f64::NAN,
    };
    // The line of the runs of case `c`, condition `k` and, with two axes, other-axis value `o`.
    let line = |label: String, c: &str, k: Condition, o: Option<(usize, f64)>| -> Line {
        let mut pts: Vec<(f64, f64)> = records
            .iter()
            .filter(|r| r.case == c && r.condition == k)
            .filter(|r| o.is_none_or(|(b, v)| axis_value(s, r, b) == v))
            .map(|r| (axis_value(s, r, a), value_of(r)))
            .collect();
        pts.sort_by(|p, q| p.0.total_cmp(&q.0));
        (
            label,
            pts.iter().map(|p| p.0).collect(),
            pts.iter().map(|p| p.1).collect(),
        )
    };
    let mut xs: Vec<f64> = records.iter().map(|r| axis_value(s, r, a)).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let (references, caption) = match floor.drawn_for(metric) {
        Ok(c) => {
            let label = format!(
                "q/\u{221a}12 of the {} (sensors.channel[{}])",
                c.name, c.index
            );
            let ys: Vec<f64> = xs
                .iter()
                .map(|&x| floor.at(x).unwrap_or(f64::NAN))
                .collect();
            let q = match c.resolution {
                Resolution::Counts => "q = 2\u{3c0}/counts",
                Resolution::Quantum => "q the quantum",
            };
            let caption = format!(
                "black dashed: the quantization floor q/\u{221a}12, {q}, of sensors.channel[{}] ({}), which measures the output {} = {}",
                c.index,
                c.name,
                s.signals().output.name,
                c.of.trim()
            );
            (vec![(label, xs.clone(), ys)], caption)
        }
        Err(why) => (Vec::new(), format!("no quantization floor drawn: {why}")),
    };
    let x_label = axis_label(s, a);
    let y_label = metric_label(s, metric);
    let draw = |stem: String, title: String, lines: &[Line]| {
        let series: Vec<(&str, &[f64], &[f64])> = lines
            .iter()
            .map(|(l, x, y)| (l.as_str(), x.as_slice(), y.as_slice()))
            .collect();
        let refs: Vec<(&str, &[f64], &[f64])> = references
            .iter()
            .map(|(l, x, y)| (l.as_str(), x.as_slice(), y.as_slice()))
            .collect();
        plot::log_log_plot(
            &dir.join(stem),
            &title,
            &caption,
            &x_label,
            &y_label,
            &series,
            &refs,
        )
    };
    let axis = s.sweep[a].name();
    let mut files = Vec::new();
    if s.sweep.len() == 1 {
        let all: Vec<Line> = groups
            .iter()
            .map(|(c, k)| line(format!("{c} {k}"), c, *k, None))
            .collect();
        files.extend(draw(
            format!("sweep_{name}"),
            format!("{name} against {axis}"),
            &all,
        )?);
        let mut cases: Vec<&str> = Vec::new();
        for (c, _) in groups {
            if !cases.contains(&c.as_str()) {
                cases.push(c);
            }
        }
        for case in cases {
            let of_case: Vec<Line> = groups
                .iter()
                .filter(|(c, _)| c == case)
                .map(|(c, k)| line(k.label().to_string(), c, *k, None))
                .collect();
            files.extend(draw(
                format!("sweep_{name}_{case}_log"),
                format!("{name} against {axis}, {case}"),
                &of_case,
            )?);
        }
    } else {
        let b = 1 - a;
        let mut others: Vec<f64> = records.iter().map(|r| axis_value(s, r, b)).collect();
        others.sort_by(f64::total_cmp);
        others.dedup();
        let other = axis_label(s, b);
        for (c, k) in groups {
            let lines: Vec<Line> = others
                .iter()
                .map(|&v| {
                    let label = format!("{other} = {}", axis_number(v));
                    line(label, c, *k, Some((b, v)))
                })
                .collect();
            files.extend(draw(
                format!("sweep_{name}_{c}_{k}_log"),
                format!("{name} against {axis}, {c} {k}"),
                &lines,
            )?);
        }
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `q/√12` and `q = 2π/counts`: a 16-bit encoder's floor is 2.77e-5 rad (issue 29's
    /// 2.8e-5), and a wrong factor (12 for √12, π for 2π, q/2 for q/√12) fails.
    #[test]
    fn the_floor_is_q_over_root_12() {
        let q = Resolution::Counts.quantum(65536.0);
        assert_eq!(q, 2.0 * std::f64::consts::PI / 65536.0);
        let f = quantization_floor(q);
        assert!((f - 2.767_638e-5).abs() < 1e-11, "{f}");
        // The mean square of the rounding error over one count, summed exactly enough.
        let n = 100_000;
        let ms: f64 = (0..n)
            .map(|i| {
                let c = (i as f64 + 0.5) / n as f64 * q;
                let e = q * (c / q).round() - c;
                e * e
            })
            .sum::<f64>()
            / n as f64;
        assert!((ms.sqrt() / f - 1.0).abs() < 1e-6, "{} {f}", ms.sqrt());
        assert_eq!(Resolution::Quantum.quantum(1e-6), 1e-6);
        assert_eq!(quantization_floor(12f64.sqrt()), 1.0);
    }

    /// Which paths are resolution fields.
    #[test]
    fn resolution_fields_are_counts_and_quantum() {
        assert_eq!(
            resolution_field("sensors.channel[0].counts"),
            Some((0, Resolution::Counts))
        );
        assert_eq!(
            resolution_field("sensors.channel[12].quantum"),
            Some((12, Resolution::Quantum))
        );
        for other in [
            "sensors.channel[0].noise_sd",
            "sensors.channel[x].counts",
            "sensors.seed",
            "deadzone.d_plus",
        ] {
            assert_eq!(resolution_field(other), None, "{other}");
        }
    }
}
