//! `deadzone.compare`, `deadzone.sweep`, `deadzone.montecarlo`: the library's studies
//! (`deadzone::study`), kept in memory or written to the study folder as the CLI writes it,
//! stopped by Ctrl-C ([`interruptible`]). Their rows are dicts with the columns of the CSV
//! files the CLI writes (`compare.csv`, `summary.csv`, `stats.csv`).

use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::atomic::AtomicBool;

use deadzone::output::OutputError;
use deadzone::run::RunOutcome;
use deadzone::scenario::{Condition, Scenario};
use deadzone::study::{
    self, compare, montecarlo, sweep, Job, Metric, RunRecord, Shard, Start, Stats, StudyError,
    StudyFolder, StudyKind,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::BindingError;
use crate::interrupt::interruptible;
use crate::run::{outcome, scenario};

/// The comparison of `deadzone compare`: one row a run (`case`, `condition`, every metric,
/// `status`, `failure`; `condition` is the compared variant's label, `compare.csv`'s
/// `compensator` column, named as in the other studies' rows) and the runs themselves (`(label, report_json, signals)`, as
/// `run_scenario` gives them); with `out`, also written to `<out>/<name>/compare` as the
/// CLI does (the folder and the files are returned).
#[pyfunction]
#[pyo3(signature = (text, json = false, out = None))]
#[allow(clippy::type_complexity)]
pub fn compare_scenario<'py>(
    py: Python<'py>,
    text: &str,
    json: bool,
    out: Option<PathBuf>,
) -> Result<
    (
        Vec<Bound<'py, PyDict>>,
        Vec<(String, String, Bound<'py, PyDict>)>,
        Option<PathBuf>,
        Vec<PathBuf>,
    ),
    BindingError,
> {
    let s = scenario(text, json)?;
    s.check_applicable()?;
    let dir = out.map(|o| o.join(&s.name).join("compare"));
    let (runs, files) = interruptible(py, |cancel| {
        let runs = compare::compare_cancellable(&s, &|_| {}, cancel)?;
        let files = match &dir {
            Some(d) => compare::write(d, &runs)?,
            None => Vec::new(),
        };
        Ok::<_, StudyError>((runs, files))
    })??;
    let mut rows = Vec::with_capacity(runs.len());
    let mut outcomes = Vec::with_capacity(runs.len());
    for r in runs {
        let row = PyDict::new(py);
        row.set_item("case", r.outcome.spec.case())?;
        row.set_item("condition", &r.label)?;
        metric_items(&row, Some(&r.outcome))?;
        row.set_item("status", r.outcome.report().status.name())?;
        row.set_item("failure", r.outcome.report().failure)?;
        rows.push(row);
        let (report, signals) = outcome(py, r.outcome)?;
        outcomes.push((r.label, report, signals));
    }
    Ok((rows, outcomes, dir, files))
}

fn metric_items(row: &Bound<'_, PyDict>, o: Option<&RunOutcome>) -> PyResult<()> {
    for m in Metric::ALL {
        row.set_item(m.name(), o.map_or(f64::NAN, |o| m.of(&o.metrics)))?;
    }
    Ok(())
}

/// What a sweep or Monte Carlo study gives back to Python.
type StudyOut<'py> = (
    Vec<Bound<'py, PyDict>>,
    Vec<Bound<'py, PyDict>>,
    Vec<Bound<'py, PyDict>>,
    Option<PathBuf>,
    Vec<PathBuf>,
    Option<String>,
);

/// A sweep (`kind = "sweep"`) or Monte Carlo study (`"montecarlo"`, with `runs` and `seed`
/// overriding the file's) of the runs of `shard` (`"i/N"`; default: all). In memory, or with
/// `out` in `<out>/<name>/<kind>` as the CLI writes it (`start`: `"fresh"`, `"resume"`,
/// `"overwrite"`; the summary and figures when the study is complete, with `metric` the
/// one a sweep plots).
///
/// Returns the records (one row a run, the columns of `summary.csv`), for a complete Monte
/// Carlo study its statistics (rows of `stats.csv`) and convergence per case and condition,
/// the folder, the files written and the text of `summary.md`.
#[pyfunction]
#[pyo3(signature = (kind, text, json = false, out = None, runs = None, seed = None,
                    shard = None, start = "fresh", metric = "rms_last20"))]
#[allow(clippy::too_many_arguments)]
pub fn study_scenario<'py>(
    py: Python<'py>,
    kind: &str,
    text: &str,
    json: bool,
    out: Option<PathBuf>,
    runs: Option<usize>,
    seed: Option<u64>,
    shard: Option<&str>,
    start: &str,
    metric: &str,
) -> Result<StudyOut<'py>, BindingError> {
    let kind = match kind {
        "sweep" => StudyKind::Sweep,
        "montecarlo" => StudyKind::MonteCarlo,
        other => return Err(BindingError::NotAStudy(other.into())),
    };
    let metric = Metric::from_str(metric).map_err(BindingError::Metric)?;
    let start = match start {
        "fresh" => Start::Fresh,
        "resume" => Start::Resume,
        "overwrite" => Start::Overwrite,
        other => {
            return Err(BindingError::NotOneOf {
                arg: "start",
                got: other.into(),
                choices: &["fresh", "resume", "overwrite"],
            })
        }
    };
    let shard = match shard {
        None => Shard::ALL,
        Some(text) => Shard::parse(text).map_err(BindingError::Shard)?,
    };
    let mut s = scenario(text, json)?;
    s.check_applicable()?;
    if kind == StudyKind::MonteCarlo {
        let mc = s.montecarlo.as_mut().ok_or(BindingError::NoMonteCarlo)?;
        if let Some(r) = runs {
            mc.runs = r;
        }
        if let Some(seed) = seed {
            mc.seed = seed;
        }
    } else if runs.is_some() || seed.is_some() {
        return Err(BindingError::DrawsOfASweep);
    }
    let jobs = kind.plan_shard(&s, shard)?;
    let dir = out.map(|o| o.join(&s.name).join(kind.name()));
    let complete = shard.count == 1;
    let (records, files, summary) = interruptible(py, |cancel| match &dir {
        Some(d) => in_folder(d, kind, &s, &jobs, shard, start, metric, cancel),
        None => in_memory(&jobs, shard, cancel).map(|r| (r, Vec::new(), None)),
    })??;
    let rows = records
        .iter()
        .map(|r| record_row(py, r))
        .collect::<PyResult<Vec<_>>>()?;
    let (stats, convergence) = match (&s.montecarlo, kind, complete) {
        (Some(mc), StudyKind::MonteCarlo, true) => mc_stats(py, &records, mc.converged_within)?,
        _ => (Vec::new(), Vec::new()),
    };
    Ok((rows, stats, convergence, dir, files, summary))
}

/// The jobs of `shard`, run in parallel and kept in memory.
fn in_memory(
    jobs: &[Job],
    shard: Shard,
    cancel: &AtomicBool,
) -> Result<Vec<RunRecord>, StudyError> {
    let mine: Vec<&Job> = jobs.iter().filter(|j| shard.owns(j.index)).collect();
    let tapes = study::tapes_for(mine.iter().copied());
    let mut records =
        deadzone::parallel::try_map(&mine, |j| study::record_shared(j, &|_| {}, cancel, &tapes))?;
    records.sort_by_key(|r| r.index);
    Ok(records)
}

/// A study's records, the files written and the text of `summary.md`.
type Written = (Vec<RunRecord>, Vec<PathBuf>, Option<String>);

/// The study in its folder, as the CLI runs it: records as they finish, and the summary
/// when the study is complete (figures that cannot be drawn because every run failed are
/// left out, as the CLI does).
#[allow(clippy::too_many_arguments)]
fn in_folder(
    dir: &Path,
    kind: StudyKind,
    s: &Scenario,
    jobs: &[Job],
    shard: Shard,
    start: Start,
    metric: Metric,
    cancel: &AtomicBool,
) -> Result<Written, StudyError> {
    let folder = StudyFolder::open(dir, kind, s, start)?;
    let records = folder.run_jobs_cancellable(jobs, shard, &|_| {}, cancel)?;
    if shard.count > 1 {
        return Ok((records, Vec::new(), None));
    }
    let written = match kind {
        StudyKind::Sweep => sweep::write(folder.dir(), s, &records, metric).map(|f| (f, None)),
        StudyKind::MonteCarlo => {
            montecarlo::write(folder.dir(), s, &records).map(|w| (w.files, Some(w.summary)))
        }
    };
    let (files, summary) = match written {
        Err(OutputError::Plot { .. }) if !records.is_empty() && records.iter().all(|r| !r.ok()) => {
            (Vec::new(), None)
        }
        w => w?,
    };
    Ok((records, files, summary))
}

/// A record as a row of `summary.csv`: `index`, the study variables, `case`, `condition`,
/// `d_plus`, `d_minus`, `status`, every metric (NaN when the run computed none), `failure`.
fn record_row<'py>(py: Python<'py>, r: &RunRecord) -> PyResult<Bound<'py, PyDict>> {
    let row = PyDict::new(py);
    row.set_item("index", r.index)?;
    for (field, v) in &r.values {
        row.set_item(field, v)?;
    }
    row.set_item("case", &r.case)?;
    row.set_item("condition", r.condition.to_string())?;
    row.set_item("d_plus", r.d[0])?;
    row.set_item("d_minus", r.d[1])?;
    row.set_item("status", r.status.name())?;
    for m in Metric::ALL {
        row.set_item(m.name(), r.metrics.as_ref().map_or(f64::NAN, |mm| m.of(mm)))?;
    }
    row.set_item("failure", r.failure.as_deref())?;
    Ok(row)
}

/// The statistics of a complete Monte Carlo study, by the library's [`Stats`] and
/// [`montecarlo::converged`], per case and condition in the order they first appear (as
/// `summary.md` and `stats.csv`): rows `case, condition, metric, n, mean, median, p5, p95`
/// over the runs that completed, and rows `case, condition, runs, failed, converged` (the
/// share of all runs whose final estimates are within `converged_within` of the true
/// widths; `None` for a condition without compensator).
#[allow(clippy::type_complexity)]
fn mc_stats<'py>(
    py: Python<'py>,
    records: &[RunRecord],
    converged_within: f64,
) -> PyResult<(Vec<Bound<'py, PyDict>>, Vec<Bound<'py, PyDict>>)> {
    let mut groups: Vec<(&str, Condition)> = Vec::new();
    for r in records {
        if !groups.contains(&(r.case.as_str(), r.condition)) {
            groups.push((r.case.as_str(), r.condition));
        }
    }
    let (mut stats, mut convergence) = (Vec::new(), Vec::new());
    for (case, condition) in groups {
        let rs: Vec<&RunRecord> = records
            .iter()
            .filter(|r| r.case == case && r.condition == condition)
            .collect();
        let ok: Vec<&RunRecord> = rs.iter().copied().filter(|r| r.ok()).collect();
        for m in Metric::ALL {
            let st = Stats::of(
                ok.iter()
                    .filter_map(|r| r.metrics.as_ref().map(|mm| m.of(mm))),
            );
            let row = PyDict::new(py);
            row.set_item("case", case)?;
            row.set_item("condition", condition.to_string())?;
            row.set_item("metric", m.name())?;
            row.set_item("n", st.n)?;
            row.set_item("mean", st.mean)?;
            row.set_item("median", st.median)?;
            row.set_item("p5", st.p5)?;
            row.set_item("p95", st.p95)?;
            stats.push(row);
        }
        let row = PyDict::new(py);
        row.set_item("case", case)?;
        row.set_item("condition", condition.to_string())?;
        row.set_item("runs", rs.len())?;
        row.set_item("failed", rs.len() - ok.len())?;
        let converged = (condition == Condition::Dzcomp).then(|| {
            ok.iter()
                .filter(|r| montecarlo::converged(r, converged_within))
                .count() as f64
                / rs.len().max(1) as f64
        });
        row.set_item("converged", converged)?;
        convergence.push(row);
    }
    Ok((stats, convergence))
}
