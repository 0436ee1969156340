//! The outputs of a scenario: per run a CSV trajectory (about `[output] csv_rows` rows, see
//! [`csv_stride`]) and a JSON report, per case a figure like the paper's Fig. 4/5 and a zoom
//! on a sign change of `w`, and a Markdown metrics table (docs/outputs.md). The full-rate
//! `.npy` files of a run are streamed while it runs ([`crate::recording`]).
//!
//! Layout: `DIR/<scenario>/<case>_<condition>.{csv,json}`, `DIR/<scenario>/<case>.{png,svg}`,
//! `DIR/<scenario>/<case>_zoom.{png,svg}`, `DIR/<scenario>/metrics.md`,
//! `DIR/<scenario>/scenario.toml` (the scenario as run), and beside Theorem 1's bound
//! (docs/theorem.md) `DIR/<scenario>/theorem.md` and, per run of the adaptive compensator,
//! `DIR/<scenario>/<case>_<condition>_theorem.{png,svg}`.

use std::path::{Path, PathBuf};

use crate::guarantee::{figure::theorem_figure, Guarantee};
use crate::output::{
    csv::{save_csv, stride as csv_stride},
    remove_stale_temps, write_atomic, OutputError,
};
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
            Some(e) => format!(
                "failed at t = {} s: {}",
                crate::format::time(e.t),
                e.failure.describe(&o.spec.signals)
            ),
        };
        s += &format!(
            "| {} | {} | {} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.4} | {:.4} | {:.2e} | {} |\n",
            o.spec.scenario,
            o.spec.case(),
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

/// The scenario as run: `scenario.toml`, or `scenario.json` without the feature
/// `scenario-files`.
pub(crate) fn write_scenario_file(dir: &Path, scenario: &Scenario) -> Result<PathBuf, OutputError> {
    #[cfg(feature = "scenario-files")]
    let (name, text) = ("scenario.toml", scenario.to_toml());
    #[cfg(not(feature = "scenario-files"))]
    let (name, text) = (
        "scenario.json",
        serde_json::to_string_pretty(scenario).expect("a scenario serializes"),
    );
    write_atomic(&dir.join(name), text.as_bytes())
}

/// The Markdown table of the runs of `outcomes` beside Theorem 1's bound of their case in
/// `g` (docs/theorem.md §5; 4 significant digits, `-` where the theorem does not cover the
/// run).
pub fn theorem_table(outcomes: &[RunOutcome], g: &[Guarantee]) -> String {
    let mut s = String::from(
        "| scenario | case | condition | B_z | B_d | after t [s] | max abs z~ after | max abs z~ / B_z | B_z sampled | max abs d~ after | V(0) | V last | within B_z |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let opt =
        |v: Option<crate::output::Real>| v.map_or("-".to_string(), |v| format!("{:.3e}", v.0));
    for o in outcomes {
        let Some(t) = o.theorem_beside(g) else {
            continue;
        };
        let within = match (t.within, t.within_sampled) {
            (Some(true), _) => "yes",
            (Some(false), Some(true)) => "sampled bound only",
            (Some(false), _) => "NO",
            (None, _) => "-",
        };
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {:.3e} | {} | {} | {:.3e} | {:.3e} | {:.3e} | {within} |\n",
            o.spec.scenario,
            o.spec.case(),
            o.spec.condition.name(),
            opt(t.b_z),
            opt(t.b_d),
            crate::format::time(t.t_after.0),
            t.z_max_after.0,
            opt(t.ratio),
            opt(t.b_z_sampled),
            t.d_max_after.0,
            t.v0.0,
            t.v_last.0,
        );
    }
    s
}

/// Writes every output of one scenario's `outcomes` under `dir/<scenario name>/` and returns
/// the files written ([`write_scenario_with`] the scenario's own [`Scenario::guarantees`],
/// none where they cannot be computed).
pub fn write_scenario(
    dir: &Path,
    scenario: &Scenario,
    outcomes: &[RunOutcome],
) -> Result<Vec<PathBuf>, OutputError> {
    let g = scenario.guarantees().unwrap_or_default();
    write_scenario_with(dir, scenario, outcomes, &g)
}

/// Writes every output of one scenario's `outcomes` under `dir/<scenario name>/`, beside the
/// guarantees `g` of its cases, and returns the files written. Every file is written
/// atomically; first, the temporary files a killed process left in that folder are removed
/// ([`remove_stale_temps`]).
pub fn write_scenario_with(
    dir: &Path,
    scenario: &Scenario,
    outcomes: &[RunOutcome],
    g: &[Guarantee],
) -> Result<Vec<PathBuf>, OutputError> {
    let dir = dir.join(&scenario.name);
    // What a run killed while it wrote into this folder left (see `remove_stale_temps`).
    remove_stale_temps(&dir);
    let mut files = vec![write_scenario_file(&dir, scenario)?];
    let mut cases: Vec<&str> = Vec::new();
    for o in outcomes {
        if !cases.contains(&o.spec.case()) {
            cases.push(o.spec.case());
        }
    }
    // Files are independent: the figures per case and the CSV/JSON per run are written in
    // one parallel batch, so that the threads steal the small jobs while the figures last.
    let mut jobs: Vec<WriteJob> = cases
        .iter()
        .flat_map(|case| {
            let runs: Vec<&RunOutcome> =
                outcomes.iter().filter(|o| o.spec.case() == *case).collect();
            [
                WriteJob::Figure(FigureJob::Case(case, runs.clone())),
                WriteJob::Figure(FigureJob::Zoom(case, runs)),
            ]
        })
        .collect();
    jobs.extend(outcomes.iter().map(WriteJob::Theorem));
    let figure_jobs = jobs.len();
    jobs.extend(outcomes.iter().map(WriteJob::Run));
    let mut written = crate::parallel::map(&jobs, |job| match job {
        WriteJob::Figure(figure) => figure.draw(&dir, &scenario.name),
        WriteJob::Theorem(o) => match o.theorem_beside(g) {
            Some(t) => theorem_figure(&dir, &o.spec, &o.trajectory, &t),
            None => Ok(Vec::new()),
        },
        WriteJob::Run(o) => write_run(&dir, o, scenario.output.csv_rows, g),
    });
    // The files of the runs, then those of the figures.
    let runs = written.split_off(figure_jobs);
    for r in runs.into_iter().chain(written) {
        files.extend(r?);
    }
    files.push(write_atomic(
        &dir.join("metrics.md"),
        metrics_table(outcomes).as_bytes(),
    )?);
    files.push(write_atomic(
        &dir.join("theorem.md"),
        theorem_table(outcomes, g).as_bytes(),
    )?);
    Ok(files)
}

/// One job of [`write_scenario`]: a figure, or the CSV and JSON of a run.
enum WriteJob<'a> {
    Figure(FigureJob<'a>),
    /// The figure of a run beside Theorem 1's radii.
    Theorem(&'a RunOutcome),
    Run(&'a RunOutcome),
}

/// Writes `<stem>.csv` (about `csv_rows` rows, [`save_run_csv`]) and `<stem>.json` (the
/// run's report, with its measurement beside the guarantees `g`) of the outcome `o` under
/// `dir`.
fn write_run(
    dir: &Path,
    o: &RunOutcome,
    csv_rows: usize,
    g: &[Guarantee],
) -> Result<Vec<PathBuf>, OutputError> {
    let stem = o.spec.stem();
    let csv = save_run_csv(&dir.join(format!("{stem}.csv")), o, csv_rows)?;
    let json = serde_json::to_string_pretty(&o.report_with(g)).expect("reports serialize");
    let json = write_atomic(&dir.join(format!("{stem}.json")), json.as_bytes())?;
    Ok(vec![csv, json])
}

/// Writes the CSV of one run's outcome `o` at `path`: about `csv_rows` rows (the stride of
/// [`csv_stride`]), the rows of `o.trajectory` it kept at that stride.
pub(crate) fn save_run_csv(
    path: &Path,
    o: &RunOutcome,
    csv_rows: usize,
) -> Result<PathBuf, OutputError> {
    let every = csv_stride(
        o.spec.experiment.steps,
        o.spec.experiment.csv_every,
        csv_rows,
        o.every,
    );
    // The CSV's stride is a multiple of the recording's: every `every / o.every`-th row of
    // what was kept.
    save_csv(path, &o.trajectory, &o.spec.signals, every / o.every.max(1))
}

/// One figure of a scenario's outputs.
enum FigureJob<'a> {
    /// Panels (a)-(c) of every condition and the estimates (d) of the last one.
    Case(&'a str, Vec<&'a RunOutcome>),
    /// `w`, `v`, `u` around a sign change of `w`, in the conditions that estimate the widths
    /// (the last condition if none does).
    Zoom(&'a str, Vec<&'a RunOutcome>),
}

/// The runs of a case a figure can draw (a time axis needs two control instants at least),
/// as the figures take them.
fn drawable<'a>(runs: &[&'a RunOutcome]) -> Vec<plot::CaseRun<'a>> {
    runs.iter()
        .filter(|o| o.trajectory.len() >= 2)
        .map(|o| plot::CaseRun {
            label: o.spec.condition.label(),
            name: o.spec.condition.name(),
            trajectory: &o.trajectory,
            estimates_widths: o.spec.condition.estimates_widths(),
        })
        .collect()
}

impl FigureJob<'_> {
    fn draw(&self, dir: &Path, scenario: &str) -> Result<Vec<PathBuf>, OutputError> {
        match self {
            FigureJob::Case(case, runs) => {
                let Some(last) = runs.last() else {
                    return Ok(Vec::new());
                };
                let labelled = drawable(runs);
                if labelled.is_empty() {
                    return Ok(Vec::new());
                }
                let what = match &last.spec.plant {
                    PlantSpec::Arm {
                        case: Case::Flex, ..
                    } => "flexible joint",
                    PlantSpec::Arm { .. } => "flexible joint with damping",
                    PlantSpec::Model(_) => "model",
                };
                let title = format!(
                    "{case} — {what} (ρ = {}, n = {}), scenario {scenario}",
                    last.spec.rho(),
                    last.spec.n()
                );
                plot::case_figure(
                    &dir.join(case),
                    &title,
                    &last.spec.signals,
                    &labelled,
                    last.spec.d(),
                )
            }
            FigureJob::Zoom(case, runs) => {
                let labelled = drawable(runs);
                let title = match plot::CaseRun::drawn(&labelled).as_slice() {
                    [] => return Ok(Vec::new()),
                    [one] => format!("{case}: w, v, u around a sign change of w ({})", one.label),
                    _ => format!("{case}: w, v, u around a sign change of w"),
                };
                // A run to draw: the case has runs, and they share their signals.
                plot::zoom_figure(
                    &dir.join(format!("{case}_zoom")),
                    &title,
                    &runs[0].spec.signals,
                    &labelled,
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Condition;

    /// A run killed while it wrote leaves `<file>.tmp-<pid>-<n>`; the next run into the same
    /// folder removes it. It leaves alone a temporary file a live writer holds locked, one
    /// written less than `STALE_AFTER` ago, and files of other names.
    #[test]
    fn a_killed_runs_temporary_files_are_removed_by_the_next_run() {
        let out = std::env::temp_dir().join(format!("dz-report-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let mut s = Scenario::main();
        s.horizon = 0.05;
        s.case = vec![Case::Flexdamp];
        s.condition = vec![Condition::Dz];
        let outcomes =
            crate::run::execute_all(&s.runs().unwrap(), &crate::run::full, &Default::default())
                .unwrap();
        let dir = out.join(&s.name);
        std::fs::create_dir_all(&dir).unwrap();
        let old = std::time::SystemTime::now() - std::time::Duration::from_secs(3600);
        let file = |name: &str, modified| {
            let path = dir.join(name);
            let f = std::fs::File::create(&path).unwrap();
            f.set_modified(modified).unwrap();
            (path, f)
        };
        let (stale, _) = file("flexdamp_dz.csv.tmp-17-1", old);
        let (locked, writer) = file("flexdamp_dz.json.tmp-18-1", old);
        let lock = writer.try_lock().is_ok();
        let (fresh, _) = file("flexdamp.svg.tmp-19-2", std::time::SystemTime::now());
        let (other, _) = file("notes.tmp-2024.txt", old);
        write_scenario(&out, &s, &outcomes).unwrap();
        let left = [&stale, &locked, &fresh, &other].map(|p| p.exists());
        drop(writer);
        std::fs::remove_dir_all(&out).unwrap();
        assert!(!left[0], "the killed run's temporary file is left");
        assert!(
            left[1] || !lock,
            "a locked (live) temporary file was removed"
        );
        assert!(left[2], "a temporary file written just now was removed");
        assert!(left[3], "a file of another name was removed");
    }
}
