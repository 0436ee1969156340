//! What `deadzone run` writes of a square plant's runs ([`write_square`]), under
//! `<dir>/<scenario>/`: per condition `<name>_<condition>.csv` (every signal of every output
//! and input) and `.json` (the design, the metrics of every output and a summary), one
//! `metrics.md` with a row per output and condition, one figure per condition
//! (`<name>_<condition>.png`, `.svg`: a panel per output and, when it adapts, per input), and
//! `scenario.toml`.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::metrics::Metrics;
use crate::output::csv::stride;
use crate::output::{write_atomic, AtomicFile, OutputError, Real, Shortest};
use crate::plot::{square_figure, CaseRun};
use crate::report::write_scenario_file;
use crate::scenario::{Condition, Scenario};
use crate::signals::Signal;

use super::run::{SquareRun, SquareRuns};

/// The summary of one run across its outputs and inputs.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SquareSummary {
    /// The largest RMS of the outputs' errors.
    pub worst_rms: Real,
    /// The largest last-20 % RMS of the outputs' errors.
    pub worst_rms_last20: Real,
    /// The largest `max |e_i|`.
    pub worst_max_abs: Real,
    /// The largest `|d̂ − d| / d` over every width at the end (NaN where a width is 0).
    pub worst_width_error: Real,
    /// Whether it ran to the horizon.
    pub completed: bool,
}

impl SquareRun {
    /// The run's summary; `d_true[j]` the true widths of input `j`.
    pub fn summary(&self, d_true: &[[f64; 2]]) -> SquareSummary {
        let worst = |f: fn(&Metrics) -> f64| Real(self.metrics.iter().map(f).fold(0.0, f64::max));
        SquareSummary {
            worst_rms: worst(|m| m.rms),
            worst_rms_last20: worst(|m| m.rms_last20),
            worst_max_abs: worst(|m| m.max_abs),
            worst_width_error: Real(self.width_errors(d_true).into_iter().fold(0.0, f64::max)),
            completed: self.failure.is_none(),
        }
    }

    /// `|d̂ − d| / d` of every width at the last recorded instant, `[d₊, d₋]` per input.
    pub fn width_errors(&self, d_true: &[[f64; 2]]) -> Vec<f64> {
        let traj = &self.trajectory;
        d_true
            .iter()
            .enumerate()
            .flat_map(|(j, d)| {
                (0..2).map(move |k| {
                    let last = traj.dhat[j][k].last().copied().unwrap_or(f64::NAN);
                    (last - d[k]).abs() / d[k]
                })
            })
            .collect()
    }
}

/// A signal's name with its unit, `theta1 [rad]`.
fn named(s: &Signal) -> String {
    s.label()
}

/// Writes every output of `runs` under `dir/<name>/` and returns the files written.
pub fn write_square(
    dir: &Path,
    scenario: &Scenario,
    runs: &SquareRuns,
) -> Result<Vec<PathBuf>, OutputError> {
    let dir = dir.join(&runs.name);
    crate::output::remove_stale_temps(&dir);
    let mut files = vec![write_scenario_file(&dir, scenario)?];
    let written = crate::parallel::map(&runs.runs, |run| -> Result<Vec<PathBuf>, OutputError> {
        let stem = dir.join(format!("{}_{}", runs.name, run.condition.name()));
        let mut files = vec![write_csv(&stem, runs, run, scenario)?];
        files.push(write_json(&stem, runs, run)?);
        if run.trajectory.len() >= 2 {
            files.extend(figure(&stem, runs, run)?);
        }
        Ok(files)
    });
    for w in written {
        files.extend(w?);
    }
    files.push(write_atomic(
        &dir.join("metrics.md"),
        metrics_table(runs).as_bytes(),
    )?);
    Ok(files)
}

/// `<stem>.csv`: `t`, the states, every `y_i`, `zm1_<y_i>`, `w_<u_j>`, `v_<u_j>`, `u_j`,
/// `dhat_plus_<u_j>`, `dhat_minus_<u_j>`, about `[output] csv_rows` rows.
fn write_csv(
    stem: &Path,
    runs: &SquareRuns,
    run: &SquareRun,
    scenario: &Scenario,
) -> Result<PathBuf, OutputError> {
    let path = stem.with_extension("csv");
    let traj = &run.trajectory;
    let every = stride(
        runs.config.steps,
        scenario.sim.csv_every,
        scenario.output.csv_rows,
        1,
    );
    let outs = runs.plant.outputs();
    let ins = runs.plant.inputs();
    let mut head = vec!["t".to_string()];
    head.extend(runs.plant.states().iter().map(|s| s.name.clone()));
    head.extend(outs.iter().map(|s| s.name.clone()));
    head.extend(outs.iter().map(|s| format!("zm1_{}", s.name)));
    head.extend(ins.iter().map(|s| format!("w_{}", s.name)));
    head.extend(ins.iter().map(|s| format!("v_{}", s.name)));
    head.extend(ins.iter().map(|s| s.name.clone()));
    for s in ins {
        head.push(format!("dhat_plus_{}", s.name));
        head.push(format!("dhat_minus_{}", s.name));
    }
    let mut f = AtomicFile::create(&path)?;
    let io = |source| OutputError::Io {
        path: path.clone(),
        source,
    };
    let w = f.writer();
    writeln!(w, "{}", head.join(",")).map_err(io)?;
    let mut buf = Shortest::new();
    let mut line = String::with_capacity(512);
    let len = traj.len();
    let mut k = 0;
    while k < len {
        line.clear();
        line.push_str(buf.format(traj.t[k]));
        let columns = (traj.x.iter())
            .chain(&traj.y)
            .chain(&traj.zm1)
            .chain(&traj.w)
            .chain(&traj.v)
            .chain(&traj.u)
            .chain(traj.dhat.iter().flatten());
        for c in columns {
            line.push(',');
            line.push_str(buf.format(c[k]));
        }
        line.push('\n');
        w.write_all(line.as_bytes()).map_err(io)?;
        k = if k + 1 == len {
            len
        } else {
            (k + every).min(len - 1)
        };
    }
    f.commit()
}

/// `<stem>.json`: the condition, the design, the metrics of every output by name, the final
/// estimates of every input by name with their errors, the summary and the failure.
fn write_json(stem: &Path, runs: &SquareRuns, run: &SquareRun) -> Result<PathBuf, OutputError> {
    let d_true: Vec<[f64; 2]> = runs.design.inputs.iter().map(|i| i.d_true).collect();
    let metrics: serde_json::Map<String, serde_json::Value> = (runs.plant.outputs().iter())
        .zip(&run.metrics)
        .map(|(s, m)| {
            (
                s.name.clone(),
                serde_json::json!({ "unit": s.unit, "metrics": m }),
            )
        })
        .collect();
    let errors = run.width_errors(&d_true);
    let widths: serde_json::Map<String, serde_json::Value> = (runs.plant.inputs().iter())
        .enumerate()
        .map(|(j, s)| {
            let d = &run.trajectory.dhat[j];
            let last = |k: usize| Real(d[k].last().copied().unwrap_or(f64::NAN));
            let v = serde_json::json!({
                "unit": s.unit,
                "final_dhat": [last(0), last(1)],
                "true": d_true[j],
                "relative_error": [Real(errors[2 * j]), Real(errors[2 * j + 1])],
            });
            (s.name.clone(), v)
        })
        .collect();
    let report = serde_json::json!({
        "scenario": runs.name,
        "condition": run.condition.name(),
        "ts": runs.config.ts,
        "steps": runs.config.steps,
        "samples": run.trajectory.len(),
        "design": runs.design,
        "outputs": metrics,
        "inputs": widths,
        "summary": run.summary(&d_true),
        "failure": run.failure,
    });
    let text = serde_json::to_string_pretty(&report).map_err(|e| OutputError::Io {
        path: stem.with_extension("json"),
        source: e.into(),
    })?;
    write_atomic(&stem.with_extension("json"), text.as_bytes())
}

/// `metrics.md`: one row per output and condition, its input's final estimates beside it.
pub fn metrics_table(runs: &SquareRuns) -> String {
    let mut s = String::from(
        "| scenario | condition | output | RMS e | RMS e, last 20 % | max abs e | max abs e, last 20 % | IAE | input | final dhat_plus | final dhat_minus | true d_plus | true d_minus | status |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for run in &runs.runs {
        let status = run.failure.as_deref().unwrap_or("ok");
        for (i, m) in run.metrics.iter().enumerate() {
            let (out, inp) = (&runs.plant.outputs()[i], &runs.design.inputs[i]);
            s += &format!(
                "| {} | {} | {} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {} | {:.4} | {:.4} | {} | {} | {} |\n",
                runs.name,
                run.condition.name(),
                named(out),
                m.rms,
                m.rms_last20,
                m.max_abs,
                m.max_abs_last20,
                m.iae,
                inp.name,
                m.final_dhat_plus,
                m.final_dhat_minus,
                inp.d_true[0],
                inp.d_true[1],
                status
            );
        }
    }
    s
}

/// The figure of one run: a panel per output (`y_i` against `z_m1,i`, the error under it),
/// then, when the run adapts, a panel per input (`d̂_j` against the true widths).
fn figure(stem: &Path, runs: &SquareRuns, run: &SquareRun) -> Result<Vec<PathBuf>, OutputError> {
    let m = runs.design.outputs.len();
    let channels: Vec<_> = (0..m).map(|i| run.trajectory.channel(i)).collect();
    let signals: Vec<_> = (0..m).map(|i| runs.channel_signals(i)).collect();
    let labels: Vec<String> = (0..m)
        .map(|i| format!("{}, {}", signals[i].output.name, run.condition.label()))
        .collect();
    let width_labels: Vec<String> = (0..m)
        .map(|j| format!("{}, {}", signals[j].input.name, run.condition.label()))
        .collect();
    let outputs: Vec<_> = (0..m)
        .map(|i| {
            let r = CaseRun {
                label: &labels[i],
                name: run.condition.name(),
                trajectory: &channels[i],
                estimates_widths: false,
            };
            (&signals[i], r)
        })
        .collect();
    let adapts = run.condition == Condition::Dzcomp;
    let inputs: Vec<_> = (0..m)
        .filter(|_| adapts)
        .map(|j| {
            let r = CaseRun {
                label: &width_labels[j],
                name: run.condition.name(),
                trajectory: &channels[j],
                estimates_widths: true,
            };
            (&signals[j], r, runs.design.inputs[j].d_true)
        })
        .collect();
    let title = format!("{}: {}", runs.name, run.condition.label());
    square_figure(stem, &title, &outputs, &inputs)
}
