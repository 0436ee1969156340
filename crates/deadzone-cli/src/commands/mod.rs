//! The subcommands, one a module, and what they share: loading a scenario, the progress
//! bar, running a study in its folder, its summary and its failures.

use std::path::Path;

use anyhow::{Context, Result};
use deadzone::scenario::Scenario;
use deadzone::study::{self, StudyFolder, StudyKind};
use indicatif::{ProgressBar, ProgressStyle};

use crate::cli::StudyArgs;
use crate::exit::RunsFailed;

pub(crate) mod analyze;
pub(crate) mod compare;
pub(crate) mod merge;
pub(crate) mod montecarlo;
pub(crate) mod paper;
pub(crate) mod run;
pub(crate) mod sweep;

pub(crate) fn progress_bar(total: u64) -> ProgressBar {
    ProgressBar::new(total).with_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}% of {human_len} control steps, eta {eta}",
        )
        .expect("valid template"),
    )
}

/// Runs a study's jobs (this shard's, resuming if asked) in its folder, which stays locked
/// while the returned [`StudyFolder`] lives; returns this shard's records and whether they
/// are the whole study (not sharded), which then gets its summary.
pub(crate) fn run_study(
    dir: &Path,
    kind: StudyKind,
    scenario: &Scenario,
    jobs: &[study::Job],
    args: &StudyArgs,
) -> Result<(StudyFolder, Vec<study::RunRecord>, bool)> {
    let shard = args.shard.unwrap_or(study::Shard::ALL);
    let start = if args.resume {
        study::Start::Resume
    } else if args.overwrite {
        study::Start::Overwrite
    } else {
        study::Start::Fresh
    };
    let folder = StudyFolder::open(dir, kind, scenario, start)?;
    if let Some(pid) = folder.took_over() {
        eprintln!(
            "note: took over the lock of {} left by process {pid}, which is gone",
            dir.display()
        );
    }
    let bar = progress_bar(study::total_steps(jobs, shard));
    let records = folder.run_jobs(jobs, shard, &|n| bar.inc(n))?;
    bar.finish_and_clear();
    if shard.count > 1 {
        eprintln!(
            "shard {}/{}: {} runs recorded in {}; join the shards with `deadzone merge`",
            shard.index,
            shard.count,
            records.len(),
            study::record_path(dir).display()
        );
        return Ok((folder, records, false));
    }
    Ok((folder, records, true))
}

/// Writes a study's summary with `write`. When every run failed, a figure that cannot be
/// drawn (nothing finite to plot) is noted instead of failing the command, so the failures
/// themselves are what the command reports (see [`check_failures`]).
pub(crate) fn summary_files<T: Default>(
    records: &[study::RunRecord],
    write: impl FnOnce() -> Result<T, deadzone::output::OutputError>,
) -> Result<T> {
    match write() {
        Err(deadzone::output::OutputError::Plot { path, .. })
            if !records.is_empty() && records.iter().all(|r| !r.ok()) =>
        {
            eprintln!(
                "note: the summary figures were not drawn ({} and the rest): every run failed",
                path.display()
            );
            Ok(T::default())
        }
        r => Ok(r?),
    }
}

/// Fails with [`RunsFailed`] (exit 4) when every run failed, or more than `max_share` of
/// them; says how many and the first reason.
pub(crate) fn check_failures(records: &[study::RunRecord], max_share: f64) -> Result<()> {
    let failed: Vec<&study::RunRecord> = records.iter().filter(|r| !r.ok()).collect();
    let total = records.len();
    let all = total > 0 && failed.len() == total;
    if failed.is_empty() || !(all || failed.len() as f64 > max_share * total as f64) {
        return Ok(());
    }
    let first = failed[0];
    Err(RunsFailed {
        failed: failed.len(),
        total,
        what: if all {
            "failed (every run)".into()
        } else {
            format!(
                "failed, more than --max-failed-share = {}",
                deadzone::format::number(max_share)
            )
        },
        first: format!(
            "; the first, run {} ({} {}): {}",
            first.index,
            first.case,
            first.condition,
            first.failure.as_deref().unwrap_or("no reason recorded")
        ),
    }
    .into())
}

pub(crate) fn report_study(dir: &Path, files: usize, records: &[study::RunRecord]) {
    let failed = records.iter().filter(|r| !r.ok()).count();
    if files == 0 {
        eprintln!(
            "{} runs ({failed} failed); the records are in {}",
            records.len(),
            study::record_path(dir).display()
        );
        return;
    }
    eprintln!(
        "{} runs ({failed} failed); wrote {files} summary files to {}",
        records.len(),
        dir.display()
    );
}

/// Writes a report to standard output; a reader that went away (`deadzone analyze … | head`)
/// ends the output quietly instead of a panic of `print!`.
pub(crate) fn to_stdout(text: &str) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    let _ = stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush());
}

pub(crate) fn load(file: &Path) -> Result<Scenario> {
    let bytes = std::fs::read(file)
        .with_context(|| format!("cannot read scenario file {}", file.display()))?;
    Scenario::from_bytes(&bytes)
        .with_context(|| format!("invalid scenario file {}", file.display()))
}

/// Loads a scenario file and checks that the method applies to its plant (the analysis
/// verdict binds; warnings are printed).
pub(crate) fn load_applicable(file: &Path) -> Result<Scenario> {
    let scenario = load(file)?;
    let warnings = scenario
        .check_applicable()
        .with_context(|| format!("scenario file {}", file.display()))?;
    for w in warnings {
        eprintln!("warning: {w}");
    }
    Ok(scenario)
}
