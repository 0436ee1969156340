//! `deadzone compare`: the adaptive fuzzy compensator against the baselines on one
//! scenario — no deadzone (the target), the uncompensated deadzone, a fixed inverse with the
//! true widths (the ideal adaptation should approach), a fixed inverse with the nominal
//! widths, and the adaptive compensator with crisp and with smooth (tanh) memberships.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use crate::output::{write_atomic, OutputError};
use crate::plot;
use crate::recording::Recording;
use crate::run::{execute_all, RunError, RunOptions, RunOutcome};
use crate::scenario::{CompensatorKind, CompensatorSpec, Condition, MembershipKind, Scenario};

use super::{Metric, StudyError};

/// One compensator of a comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// Its label in tables and legends.
    pub label: String,
    /// The condition it runs under.
    pub condition: Condition,
    /// The compensator (for `dzcomp`).
    pub compensator: CompensatorSpec,
}

/// The variants compared, with the scenario's `compensator.epsilon` and `nominal`.
pub fn variants(base: &CompensatorSpec) -> Vec<Variant> {
    let with = |kind, membership| CompensatorSpec {
        kind,
        membership,
        ..*base
    };
    vec![
        Variant {
            label: "no deadzone".into(),
            condition: Condition::Nodz,
            compensator: *base,
        },
        Variant {
            label: "deadzone, uncompensated".into(),
            condition: Condition::Dz,
            compensator: *base,
        },
        Variant {
            label: "fixed inverse, true widths".into(),
            condition: Condition::Dzcomp,
            compensator: with(CompensatorKind::FixedTrue, MembershipKind::Crisp),
        },
        Variant {
            label: "fixed inverse, nominal widths".into(),
            condition: Condition::Dzcomp,
            compensator: with(CompensatorKind::FixedNominal, MembershipKind::Crisp),
        },
        Variant {
            label: "adaptive fuzzy, crisp".into(),
            condition: Condition::Dzcomp,
            compensator: with(CompensatorKind::Adaptive, MembershipKind::Crisp),
        },
        Variant {
            label: format!("adaptive fuzzy, tanh (eps = {})", base.epsilon),
            condition: Condition::Dzcomp,
            compensator: with(CompensatorKind::Adaptive, MembershipKind::Tanh),
        },
    ]
}

/// The variants of a comparison of `scenario`: [`variants`], then the robust mode and its
/// baselines for each of `pid`, `adrc`, `robust` that the scenario's `condition` lists
/// (opt-in: a scenario without them compares exactly the six variants above).
pub fn variants_for(scenario: &Scenario) -> Vec<Variant> {
    let mut out = variants(&scenario.compensator);
    for (condition, label) in [
        (Condition::Pid, "PID, fixed inverse, nominal widths"),
        (Condition::Adrc, "ADRC, no inverse"),
        (Condition::Robust, "robust (observer, identified widths)"),
    ] {
        if scenario.condition.contains(&condition) {
            out.push(Variant {
                label: label.into(),
                condition,
                compensator: scenario.compensator,
            });
        }
    }
    out
}

/// One run of a comparison.
#[derive(Debug, Clone)]
pub struct CompareRun {
    /// The variant's label.
    pub label: String,
    /// The run.
    pub outcome: RunOutcome,
}

/// Runs every variant on every case of the scenario, in parallel.
pub fn compare(
    scenario: &Scenario,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<CompareRun>, StudyError> {
    static NEVER: AtomicBool = AtomicBool::new(false);
    compare_cancellable(scenario, progress, &NEVER)
}

/// As [`compare`], stopped when `cancel` is set (from another thread), with
/// [`StudyError::Cancelled`] ([`execute_all`]).
pub fn compare_cancellable(
    scenario: &Scenario,
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
) -> Result<Vec<CompareRun>, StudyError> {
    let mut labels = Vec::new();
    let mut specs = Vec::new();
    for v in variants_for(scenario) {
        let mut s = scenario.clone();
        s.condition = vec![v.condition];
        s.compensator = v.compensator;
        for spec in s.runs()? {
            labels.push(v.label.clone());
            specs.push(spec);
        }
    }
    // A bounded recording per run: its figures need the error over time, never more than
    // `Recording::LIMIT` rows of it.
    let bounded = |_: &crate::scenario::RunSpec| Ok(Recording::bounded());
    let options = RunOptions::default().progress(progress).cancel(cancel);
    let outcomes = execute_all(&specs, &bounded, &options).map_err(|e| match e {
        RunError::Cancelled => StudyError::Cancelled,
        e => StudyError::Invalid(e.to_string()),
    })?;
    Ok(labels
        .into_iter()
        .zip(outcomes)
        .map(|(label, outcome)| CompareRun { label, outcome })
        .collect())
}

/// Planned control steps of a comparison (for a progress bar).
pub fn total_steps(scenario: &Scenario) -> Result<u64, StudyError> {
    let per: u64 = scenario
        .runs()?
        .iter()
        .map(|r| r.experiment.steps as u64 + 1)
        .sum();
    Ok(per / scenario.condition.len().max(1) as u64 * variants_for(scenario).len() as u64)
}

/// The comparison table (Markdown).
pub fn table(runs: &[CompareRun]) -> String {
    let mut s = String::from(
        "| case | compensator | RMS e | RMS e, last 20 % | max abs e | final dhat_plus | final dhat_minus | status |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in runs {
        let m = &r.outcome.metrics;
        s += &format!(
            "| {} | {} | {:.3e} | {:.3e} | {:.3e} | {:.4} | {:.4} | {} |\n",
            r.outcome.spec.case(),
            r.label,
            m.rms,
            m.rms_last20,
            m.max_abs,
            m.final_dhat_plus,
            m.final_dhat_minus,
            r.outcome
                .failure
                .as_ref()
                .map_or("ok".to_string(), |f| format!("failed: {}", f.failure))
        );
    }
    s
}

/// Writes `compare.md`, `compare.csv` and, per case, the overlays `<case>_error` (tracking
/// error against time), `<case>_error_abs_log` (`|e|` on a log axis, see
/// [`plot::log_line_plot`]: the 1e-5 of the ideal compensators against the 1e-2 of the
/// uncompensated deadzone) and `<case>_u` (plant input against time) under `dir`. Every
/// compensator has its own colour and dash pattern; one equal to an earlier one to a pixel
/// says so in the legend.
pub fn write(dir: &Path, runs: &[CompareRun]) -> Result<Vec<PathBuf>, OutputError> {
    let mut files = vec![write_atomic(
        &dir.join("compare.md"),
        table(runs).as_bytes(),
    )?];
    let mut csv = format!("case,compensator,{},status\n", Metric::NAMES.join(","));
    let mut buf = crate::output::Shortest::new();
    for r in runs {
        let m = &r.outcome.metrics;
        csv += &format!("{},\"{}\"", r.outcome.spec.case(), r.label);
        for metric in Metric::ALL {
            csv.push(',');
            csv += buf.format(metric.of(m));
        }
        csv += if r.outcome.failure.is_some() {
            ",failed\n"
        } else {
            ",ok\n"
        };
    }
    files.push(write_atomic(&dir.join("compare.csv"), csv.as_bytes())?);
    let mut cases: Vec<&str> = Vec::new();
    for r in runs {
        if !cases.contains(&r.outcome.spec.case()) {
            cases.push(r.outcome.spec.case());
        }
    }
    for case in cases {
        let these: Vec<&CompareRun> = runs
            .iter()
            .filter(|r| r.outcome.spec.case() == case)
            .collect();
        let errors: Vec<Vec<f64>> = these
            .iter()
            .map(|r| r.outcome.trajectory.error().collect())
            .collect();
        let series: Vec<(&str, &[f64], &[f64])> = these
            .iter()
            .zip(&errors)
            .map(|(r, e)| {
                (
                    r.label.as_str(),
                    r.outcome.trajectory.t.as_slice(),
                    e.as_slice(),
                )
            })
            .collect();
        let signals = &these[0].outcome.spec.signals;
        let y = &signals.output;
        files.extend(plot::line_plot(
            &dir.join(format!("{case}_error")),
            &format!("{case}: tracking error e = {} - zm1 by compensator", y.name),
            &signals.time.label(),
            &format!("e {}", y.unit_label()),
            &series,
        )?);
        files.extend(plot::log_line_plot(
            &dir.join(format!("{case}_error_abs_log")),
            &format!("{case}: |e| = |{} - zm1| by compensator, log scale", y.name),
            &signals.time.label(),
            &format!(
                "|e| {}, largest per pixel column (zeros at {:e} of the max)",
                y.unit_label(),
                plot::LOG_FLOOR
            ),
            &series,
        )?);
        let series: Vec<(&str, &[f64], &[f64])> = these
            .iter()
            .map(|r| {
                (
                    r.label.as_str(),
                    r.outcome.trajectory.t.as_slice(),
                    r.outcome.trajectory.u.as_slice(),
                )
            })
            .collect();
        files.extend(plot::line_plot(
            &dir.join(format!("{case}_u")),
            &format!("{case}: plant input {} by compensator", signals.input.name),
            &signals.time.label(),
            &signals.input.label(),
            &series,
        )?);
    }
    Ok(files)
}
