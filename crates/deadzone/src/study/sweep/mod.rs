//! `deadzone sweep`: a grid over numeric scenario fields, declared in the file:
//!
//! ```toml
//! [[sweep]]
//! field = "deadzone.d_minus"
//! values = [0.1, 0.2, 0.4]
//!
//! [[sweep]]
//! field = "design.lambda"
//! from = 0.25
//! to = 4.0
//! steps = 5
//! scale = "log"
//!
//! [[sweep]]                    # one axis, two fields set to each value
//! field = ["sensors.channel[0].counts", "sensors.channel[1].counts"]
//! values = [1024, 65536, 4194304]
//! ```
//!
//! Every grid point runs the scenario's cases and conditions; one summary row per run. An
//! axis over a channel's resolution is drawn against on log–log axes with its quantization
//! floor `q/√12` ([`floor`](SweepFloor)).

use std::path::{Path, PathBuf};

use crate::output::{write_atomic, OutputError};
use crate::plot;
use crate::scenario::{Condition, FieldPath, Reason, Scenario, ScenarioError, Variable};

/// The axes, defined with the scenario schema.
pub use crate::scenario::studies::{AxisValues, Scale, SweepAxis};

use super::{profile, records_csv, records_csv_with, runs_with, Job, Metric, RunRecord};

mod floor;
pub use floor::{
    quantization_floor, resolution_field, FloorChannel, Resolution, SweepFloor,
    COLUMNS as FLOOR_COLUMNS,
};

/// The values of each axis, and the grid points (one value per axis).
pub type Grid = (Vec<Vec<f64>>, Vec<Vec<f64>>);

/// The grid of a scenario's `[[sweep]]` axes: the axis values and the points in row-major
/// order (the last axis fastest).
pub fn grid(s: &Scenario) -> Result<Grid, ScenarioError> {
    if s.sweep.is_empty() {
        return Err(ScenarioError::Invalid {
            field: FieldPath::new("sweep"),
            reason: "declare at least one [[sweep]] axis (field and values)".into(),
        });
    }
    let axes: Vec<Vec<f64>> = s
        .sweep
        .iter()
        .enumerate()
        .map(|(i, a)| a.values(i))
        .collect::<Result<_, _>>()?;
    let size: f64 = axes.iter().map(|a| a.len() as f64).product();
    if size > 1e7 {
        return Err(ScenarioError::Invalid {
            field: FieldPath::new("sweep"),
            reason: format!("the grid has {size:e} points; at most 1e7").into(),
        });
    }
    let mut points = vec![Vec::new()];
    for axis in &axes {
        points = points
            .into_iter()
            .flat_map(|p| {
                axis.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push(*v);
                    q
                })
            })
            .collect();
    }
    Ok((axes, points))
}

/// The runs of a sweep: for every grid point, every case and condition of the scenario.
/// A grid point whose scenario is invalid gives failed jobs, and the sweep goes on.
pub fn plan(s: &Scenario) -> Result<Vec<Job>, ScenarioError> {
    let base = s.runs()?;
    let per_point = base.len();
    let (_, points) = grid(s)?;
    // Every field is resolved once on the base scenario, so a typo is an error, not failed runs.
    let variables = axis_variables(s)?;
    let mut grid_free = s.clone();
    grid_free.sweep.clear();
    let mut jobs = Vec::with_capacity(points.len() * per_point);
    for (gi, point) in points.iter().enumerate() {
        // Every field of an axis takes the axis' value: a column each in the records.
        let values: Vec<(String, f64)> = (s.sweep.iter().zip(point))
            .flat_map(|(a, v)| a.fields().map(move |f| (f.to_string(), *v)))
            .collect();
        let at: Vec<f64> = values.iter().map(|v| v.1).collect();
        let specs = runs_with(&grid_free, &variables, &at);
        for j in 0..per_point {
            jobs.push(Job {
                index: gi * per_point + j,
                values: values.clone(),
                spec: match &specs {
                    Ok(v) => Ok(v[j].clone()),
                    Err(e) => Err(e.clone()),
                },
                labels: (base[j].case().to_string(), base[j].condition),
            });
        }
    }
    Ok(jobs)
}

/// The variables of the axes' fields, in order (the linked fields of an axis after its
/// first): each resolved on `s`, and none swept twice. The path of an error is the field's,
/// `sweep[i].field`, or `sweep[i].field[j]` in a list.
fn axis_variables(s: &Scenario) -> Result<Vec<Variable>, ScenarioError> {
    let mut seen: Vec<(&str, FieldPath)> = Vec::new();
    let mut variables = Vec::new();
    for (i, a) in s.sweep.iter().enumerate() {
        for (j, f) in a.fields().enumerate() {
            let path = FieldPath::new("sweep").index(i).key("field");
            let path = if a.linked.is_empty() {
                path
            } else {
                path.index(j)
            };
            if let Some((_, first)) = seen.iter().find(|(g, _)| *g == f) {
                return Err(ScenarioError::Invalid {
                    field: path,
                    reason: format!("{f:?} is already swept by {first}").into(),
                });
            }
            variables.push(Variable::resolve(s, f).map_err(|e| ScenarioError::Invalid {
                field: path.clone(),
                reason: Reason::Other(e.to_string()),
            })?);
            seen.push((f, path));
        }
    }
    Ok(variables)
}

/// The value of axis `axis` in a record of the sweep of `s` (the value of its first field).
fn axis_value(s: &Scenario, r: &RunRecord, axis: usize) -> f64 {
    let at: usize = s.sweep[..axis].iter().map(|a| 1 + a.linked.len()).sum();
    r.values.get(at).map_or(f64::NAN, |v| v.1)
}

/// An axis value in a label: six significant digits ([`crate::format::number`]), but a whole
/// number from 1e6 to 1e15 in full (`1048576` counts, not `1.04858e6`).
fn axis_number(v: f64) -> String {
    if v.fract() == 0.0 && (1e6..1e15).contains(&v.abs()) {
        format!("{v:.0}")
    } else {
        crate::format::number(v)
    }
}

/// The unit of a scenario field, where it is plain from the scenario: the deadzone widths
/// and `design.d_nom` in the plant input's unit, `reference.a` and `reference.offset` in the
/// output's, `horizon`, `reference.period` and `sim.ts` in s, `design.p` in 1/s, and the
/// built-in arm's `plant.*` parameters in SI units (`examples/main.toml`). `None` for every
/// other field (a user model's parameters, dimensionless gains): no unit is invented. A
/// channel's `counts` are per revolution (`counts/rev`), its `quantum`, `noise_sd` and
/// `bias` in the unit of the state it measures (none for an expression), its `delay` in
/// control periods.
pub fn field_unit(s: &Scenario, field: &str) -> Option<String> {
    let signals = s.signals();
    let arm = s.model.is_none();
    if let Some(rest) = field.strip_prefix("sensors.channel[") {
        let (i, name) = rest.split_once("].")?;
        let of = s
            .sensors
            .as_ref()?
            .channels
            .get(i.parse::<usize>().ok()?)?
            .of
            .trim();
        let state = signals.states.iter().find(|x| x.name == of);
        return match name {
            "counts" => Some("counts/rev".into()),
            "quantum" | "noise_sd" | "bias" => state.and_then(|x| x.unit.clone()),
            "delay" => Some("periods".into()),
            _ => None,
        }
        .filter(|u| !u.is_empty());
    }
    match field {
        "deadzone.d_plus" | "deadzone.d_minus" | "design.d_nom" => signals.input.unit,
        "reference.a" | "reference.offset" => signals.output.unit,
        "horizon" | "reference.period" | "sim.ts" => Some("s".into()),
        "design.p" => Some("1/s".into()),
        _ if arm => match field {
            "plant.M" => Some("kg"),
            "plant.g" => Some("m/s^2"),
            "plant.L" => Some("m"),
            "plant.I" | "plant.J" => Some("kg m^2"),
            "plant.ke" => Some("N m/rad"),
            "plant.b" => Some("N m s/rad"),
            _ => None,
        }
        .map(Into::into),
        _ => None,
    }
    .filter(|u| !u.is_empty())
}

/// An axis title for a swept field: `deadzone.d_plus [N m]`, or the field name alone when
/// [`field_unit`] knows no unit.
pub fn field_label(s: &Scenario, field: &str) -> String {
    match field_unit(s, field) {
        Some(u) => format!("{field} [{u}]"),
        None => field.to_string(),
    }
}

/// An axis title for sweep axis `axis`: its field's [`field_label`], or for linked fields
/// their names joined by ` = ` with the unit they share (none if they differ).
pub fn axis_label(s: &Scenario, axis: usize) -> String {
    let a = &s.sweep[axis];
    if a.linked.is_empty() {
        return field_label(s, &a.field);
    }
    let unit = field_unit(s, &a.field);
    let shared = a.fields().all(|f| field_unit(s, f) == unit);
    match unit.filter(|_| shared) {
        Some(u) => format!("{} [{u}]", a.name()),
        None => a.name(),
    }
}

/// An axis title for a metric with its unit from the scenario's signals: the error metrics
/// in the output's unit (times s, s² or squared for IAE, ITAE, ISE), the estimates and
/// `min_abs_w` in the input's; the name alone where the signal has no unit.
pub fn metric_label(s: &Scenario, metric: Metric) -> String {
    let signals = s.signals();
    let (y, u) = (signals.output.unit, signals.input.unit);
    let unit = match metric {
        Metric::Rms | Metric::RmsLast20 | Metric::MaxAbs | Metric::MaxAbsLast20 => y,
        Metric::Iae => y.map(|y| format!("{y} s")),
        Metric::Ise => y.map(|y| format!("({y})^2 s")),
        Metric::Itae => y.map(|y| format!("{y} s^2")),
        Metric::FinalDhatPlus | Metric::FinalDhatMinus | Metric::MinAbsW => u,
    };
    match unit.filter(|u| !u.is_empty()) {
        Some(u) => format!("{} [{u}]", metric.name()),
        None => metric.name().to_string(),
    }
}

/// Writes `summary.csv` (one row per run) and the figures: for one axis a line plot of
/// `metric` against the value per case and condition, for two a heat map per case and
/// condition; and the error over time per value of the first axis (`bands.csv`,
/// `profile_<case>_<condition>`, see `write_profiles`). A sweep over a channel's resolution
/// ([`SweepFloor`]) has the summary's floor columns and its figures against the resolution
/// log–log with the quantization floor `q/√12` (the heat maps of two axes stay).
pub fn write(
    dir: &Path,
    s: &Scenario,
    records: &[RunRecord],
    metric: Metric,
) -> Result<Vec<PathBuf>, OutputError> {
    let metric_name = metric.name();
    let floor = SweepFloor::of(s);
    let csv = match &floor {
        None => records_csv(records),
        Some(f) => records_csv_with(records, &FLOOR_COLUMNS, |r| f.cells(s, r).to_vec()),
    };
    let mut files = vec![write_atomic(&dir.join("summary.csv"), csv.as_bytes())?];
    let Ok((axes, _)) = grid(s) else {
        return Ok(files);
    };
    let mut groups: Vec<(String, Condition)> = Vec::new();
    for r in records {
        let g = (r.case.clone(), r.condition);
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    // A failed run's partial metric is no result: NaN, a gap in a line and a grey cell.
    let value_of = |r: &RunRecord| match (&r.metrics, r.ok()) {
        (Some(m), true) => metric.of(m),
        _ => f64::NAN,
    };
    match axes.len() {
        1 if floor.is_some() => {}
        1 => {
            let data: Vec<(String, Vec<f64>, Vec<f64>)> = groups
                .iter()
                .map(|(c, k)| {
                    let mut pts: Vec<(f64, f64)> = records
                        .iter()
                        .filter(|r| &r.case == c && r.condition == *k)
                        .map(|r| (axis_value(s, r, 0), value_of(r)))
                        .collect();
                    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                    (
                        format!("{c} {k}"),
                        pts.iter().map(|p| p.0).collect(),
                        pts.iter().map(|p| p.1).collect(),
                    )
                })
                .collect();
            let series: Vec<(&str, &[f64], &[f64])> = data
                .iter()
                .map(|(l, x, y)| (l.as_str(), x.as_slice(), y.as_slice()))
                .collect();
            files.extend(plot::line_plot(
                &dir.join(format!("sweep_{metric_name}")),
                &format!("{metric_name} against {}", s.sweep[0].name()),
                &axis_label(s, 0),
                &metric_label(s, metric),
                &series,
            )?);
            // Per case, the conditions on a log scale: errors of different methods differ by
            // decades, and on the linear figure the small ones lie on the axis.
            let mut cases: Vec<&str> = Vec::new();
            for (c, _) in &groups {
                if !cases.contains(&c.as_str()) {
                    cases.push(c);
                }
            }
            for case in cases {
                let of_case: Vec<(&str, &[f64], &[f64])> = groups
                    .iter()
                    .zip(&data)
                    .filter(|((c, _), _)| c == case)
                    .map(|((_, k), (_, x, y))| (k.label(), x.as_slice(), y.as_slice()))
                    .collect();
                files.extend(plot::log_line_plot(
                    &dir.join(format!("sweep_{metric_name}_{case}_log")),
                    &format!("{metric_name} against {}, {case}", s.sweep[0].name()),
                    &axis_label(s, 0),
                    &metric_label(s, metric),
                    &of_case,
                )?);
            }
        }
        2 => {
            let mut xs = axes[0].clone();
            let mut ys = axes[1].clone();
            xs.sort_by(f64::total_cmp);
            ys.sort_by(f64::total_cmp);
            xs.dedup();
            ys.dedup();
            for (c, k) in &groups {
                let mut z = vec![f64::NAN; xs.len() * ys.len()];
                for r in records.iter().filter(|r| &r.case == c && r.condition == *k) {
                    let i = xs.iter().position(|x| *x == axis_value(s, r, 0));
                    let j = ys.iter().position(|y| *y == axis_value(s, r, 1));
                    if let (Some(i), Some(j)) = (i, j) {
                        z[j * xs.len() + i] = value_of(r);
                    }
                }
                if z.iter().any(|v| v.is_finite()) {
                    files.extend(plot::heat_map(
                        &dir.join(format!("sweep_{metric_name}_{c}_{k}")),
                        &format!("{metric_name}, {c} {k}"),
                        &axis_label(s, 0),
                        &axis_label(s, 1),
                        &xs,
                        &ys,
                        &z,
                        &metric_label(s, metric),
                    )?);
                }
            }
        }
        _ => {}
    }
    if let Some(f) = floor.as_ref().filter(|_| axes.len() <= 2) {
        files.extend(floor::figures(dir, s, records, metric, &groups, f)?);
    }
    files.extend(write_profiles(dir, s, records, &groups)?);
    Ok(files)
}

/// The error over time per value of the first axis: `bands.csv` (the percentiles of each
/// time bin's RMS error across the runs of a case, condition and first-axis value, that is
/// across the other axes' points; one run each for a single axis, where the five columns are
/// its profile) and per case and condition the figure `profile_<case>_<condition>`, the
/// median over time of each first-axis value, `|e|` on a log axis.
fn write_profiles(
    dir: &Path,
    s: &Scenario,
    records: &[RunRecord],
    groups: &[(String, Condition)],
) -> Result<Vec<PathBuf>, OutputError> {
    let field = &s.sweep[0].field;
    let output = s.signals().output;
    let mut csv = profile::bands_csv_header(&format!("case,condition,{field}"));
    let mut files = Vec::new();
    let mut buf = crate::output::Shortest::new();
    for (c, k) in groups {
        let rs: Vec<&RunRecord> = records
            .iter()
            .filter(|r| &r.case == c && r.condition == *k && r.ok())
            .collect();
        let mut values: Vec<f64> = rs.iter().map(|r| axis_value(s, r, 0)).collect();
        values.sort_by(f64::total_cmp);
        values.dedup();
        let mut lines: Vec<(String, Vec<f64>, Vec<f64>)> = Vec::new();
        let mut width = f64::NAN;
        for v in values {
            let at = rs
                .iter()
                .filter(|r| axis_value(s, r, 0) == v)
                .filter_map(|r| r.profile.as_ref());
            if let Some(b) = profile::bands(at) {
                csv += &profile::bands_csv(&format!("{c},{k},{}", buf.format(v)), &b);
                width = b.horizon / b.q.len().max(1) as f64;
                let label = match field_unit(s, field) {
                    Some(u) => format!("{field} = {} {u}", axis_number(v)),
                    None => format!("{field} = {}", axis_number(v)),
                };
                lines.push((label, b.centres(), b.series(2)));
            }
        }
        if !lines.is_empty() {
            let series: Vec<(&str, &[f64], &[f64])> = lines
                .iter()
                .map(|(l, x, y)| (l.as_str(), x.as_slice(), y.as_slice()))
                .collect();
            let what = if s.sweep.len() > 1 {
                "median over the other axes"
            } else {
                "one run each"
            };
            files.extend(plot::log_line_plot(
                &dir.join(format!("profile_{c}_{k}")),
                &format!("|e| over time by {}, {c} {k} ({what})", s.sweep[0].name()),
                "t [s] (bin centre)",
                &profile::bands_label(width, &output),
                &series,
            )?);
        }
    }
    files.push(write_atomic(&dir.join("bands.csv"), csv.as_bytes())?);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Units where the scenario makes them plain, the field name alone elsewhere.
    #[test]
    fn field_labels_carry_known_units_only() {
        let arm = Scenario::main();
        assert_eq!(
            field_label(&arm, "deadzone.d_plus"),
            "deadzone.d_plus [N m]"
        );
        assert_eq!(
            field_label(&arm, "reference.period"),
            "reference.period [s]"
        );
        assert_eq!(field_label(&arm, "plant.I"), "plant.I [kg m^2]");
        assert_eq!(field_label(&arm, "reference.a"), "reference.a [rad]");
        assert_eq!(field_label(&arm, "design.lambda"), "design.lambda");
        assert_eq!(metric_label(&arm, Metric::RmsLast20), "rms_last20 [rad]");
        assert_eq!(metric_label(&arm, Metric::Iae), "iae [rad s]");
        // A user model: its parameters have no known unit, and its input none at all.
        let mut user = arm.clone();
        user.model = Some(
            toml::from_str(
                "states = [\"x\"]\nf = [\"-x\"]\ng = [\"1\"]\nh = \"x\"\n[params]\nk = 1.0",
            )
            .unwrap(),
        );
        assert_eq!(user.signals().input.unit, None);
        assert_eq!(field_label(&user, "plant.I"), "plant.I");
        assert_eq!(field_label(&user, "model.params.k"), "model.params.k");
        assert_eq!(field_label(&user, "deadzone.d_plus"), "deadzone.d_plus");
        assert_eq!(field_label(&user, "horizon"), "horizon [s]");
        assert_eq!(metric_label(&user, Metric::Rms), "rms");
    }
}
