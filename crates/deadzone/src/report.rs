//! The outputs of a scenario: per run a CSV trajectory and a JSON report, per case a figure
//! like the paper's Fig. 4/5 and a zoom on a sign change of `w`, and a Markdown metrics table.
//!
//! Layout: `DIR/<scenario>/<case>_<condition>.{csv,json}`, `DIR/<scenario>/<case>.{png,svg}`,
//! `DIR/<scenario>/<case>_zoom.{png,svg}`, `DIR/<scenario>/metrics.md`,
//! `DIR/<scenario>/scenario.toml` (the scenario as run).

use std::path::{Path, PathBuf};

use crate::output::{csv::save_csv, write_atomic, OutputError};
use crate::plot;
use crate::run::RunOutcome;
use crate::scenario::{Case, PlantSpec, Scenario};

/// The Markdown table of the metrics of `outcomes` (4 significant digits).
pub fn metrics_table(outcomes: &[RunOutcome]) -> String {
    let mut s = String::from(
        "| scenario | case | condition | RMS e | RMS e, last 20 % | max abs e | max abs e, last 20 % | IAE | ISE | ITAE | final dhat_plus | final dhat_minus | min abs w | status |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for o in outcomes {
        let m = &o.metrics;
        let status = match &o.failure {
            None => "ok".to_string(),
            Some(e) => format!("failed at t = {} s: {}", e.t, e.failure),
        };
        s += &format!(
            "| {} | {} | {} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.4} | {:.4} | {:.2e} | {} |\n",
            o.spec.scenario,
            o.spec.case,
            o.spec.condition.name(),
            m.rms,
            m.rms_last20,
            m.max_abs,
            m.max_abs_last20,
            m.iae,
            m.ise,
            m.itae,
            m.final_dhat_plus,
            m.final_dhat_minus,
            m.min_abs_w,
            status
        );
    }
    s
}

/// Writes every output of one scenario's `outcomes` under `dir/<scenario name>/` and returns
/// the files written. Every file is written atomically.
pub fn write_scenario(
    dir: &Path,
    scenario: &Scenario,
    outcomes: &[RunOutcome],
) -> Result<Vec<PathBuf>, OutputError> {
    let dir = dir.join(&scenario.name);
    let mut files = Vec::new();
    files.push(write_atomic(
        &dir.join("scenario.toml"),
        scenario.to_toml().as_bytes(),
    )?);
    for o in outcomes {
        let stem = o.spec.stem();
        files.push(save_csv(
            &dir.join(format!("{stem}.csv")),
            &o.trajectory,
            o.spec.csv_every,
        )?);
        let json = serde_json::to_string_pretty(&o.report()).expect("reports serialize");
        files.push(write_atomic(
            &dir.join(format!("{stem}.json")),
            json.as_bytes(),
        )?);
    }
    let mut cases: Vec<&str> = Vec::new();
    for o in outcomes {
        if !cases.contains(&o.spec.case.as_str()) {
            cases.push(&o.spec.case);
        }
    }
    for case in cases {
        let runs: Vec<&RunOutcome> = outcomes.iter().filter(|o| o.spec.case == case).collect();
        let Some(last) = runs.last() else { continue };
        let labelled: Vec<(&str, &crate::Trajectory)> = runs
            .iter()
            .filter(|o| !o.trajectory.is_empty())
            .map(|o| (o.spec.condition.label(), &o.trajectory))
            .collect();
        if labelled.is_empty() {
            continue;
        }
        let what = match &last.spec.plant {
            PlantSpec::Arm {
                case: Case::Flex, ..
            } => "flexible joint",
            PlantSpec::Arm { .. } => "flexible joint with damping",
            PlantSpec::Model(_) => "model",
        };
        let title = format!(
            "{case} — {what} (ρ = {}, n = {}), scenario {}",
            last.spec.rho, last.spec.n, scenario.name
        );
        files.extend(plot::case_figure(
            &dir.join(case),
            &title,
            &labelled,
            last.spec.d,
        )?);
        if !last.trajectory.is_empty() {
            let title = format!(
                "{}: w, v, u around a sign change of w ({})",
                case,
                last.spec.condition.label()
            );
            files.extend(plot::zoom_figure(
                &dir.join(format!("{}_zoom", case)),
                &title,
                &last.trajectory,
            )?);
        }
    }
    files.push(write_atomic(
        &dir.join("metrics.md"),
        metrics_table(outcomes).as_bytes(),
    )?);
    Ok(files)
}
