//! Studies: many closed-loop runs of one scenario file, in parallel, recorded run by run.
//!
//! - [`compare`]: the adaptive fuzzy compensator against the baselines on one scenario;
//! - [`sweep`]: a grid over numeric scenario fields;
//! - [`montecarlo`]: true widths and plant parameters drawn from distributions, unknown to
//!   the compensator, which keeps its nominal design.
//!
//! Every run of a sweep or Monte Carlo study is a [`RunRecord`] appended as one line to the
//! folder's record file `runs/records.jsonl` as soon as it is done ([`jsonl`]), so an
//! interrupted study loses at most the runs under way, and `--resume` skips the runs it
//! already has. `--shard i/N` runs the indices `k ≡ i (mod N)` ([`Shard`]; `auto` reads the
//! batch system's job array); [`merge`] joins shard folders, and the record file and the
//! summary are written from the records sorted by index, so the merged result equals a
//! single-machine run bit for bit.
//!
//! A study folder cannot be mixed, raced or left dirty ([`folder`] has the details):
//!
//! ```text
//! <out>/<name>/<kind>/  .lock  manifest.json  study.toml  runs/records.jsonl  summary...
//! ```
//!
//! - every record and the manifest carry the study's [`Identity`], the SHA-256 of its kind
//!   and resolved definition (`study.toml`); `--resume`, a fresh run and [`merge`] refuse a
//!   folder holding records of another identity (a fresh run replaces them only when asked,
//!   [`Start::Overwrite`], `--overwrite` on the command line);
//! - `.lock` holds the pid of the one process writing there; a second one is refused, a
//!   lock left by a killed process is taken over;
//! - temporary files are removed on every error path, and those of killed processes when
//!   the next study starts in the folder; reading records ignores them, and the torn last
//!   line a killed process may leave in the record file;
//! - non-finite numbers (the NaN widths of a job that could not be set up, an infinite
//!   `min_abs_w`) are stored as `"NaN"`, `"inf"`, `"-inf"` and read back
//!   ([`output::Real`](crate::output::Real)).
//!
//! A study killed at any moment and resumed leaves its folder byte-identical to an
//! uninterrupted run (tested with SIGKILL at several points).

pub mod compare;
pub mod folder;
pub mod jsonl;
pub mod metric;
pub mod montecarlo;
pub mod profile;
pub mod record;
pub mod shard;
pub mod sweep;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use serde::{Deserialize, Serialize};

use crate::metrics::OnlineMetrics;
use crate::output::OutputError;
use crate::run::{execute, RunError, RunOptions, Status};
use crate::scenario::{with_values, Condition, RunSpec, Scenario, ScenarioError, Variable};
use crate::sim::{Failure, Tapes};

pub use folder::{
    lock_holder, read_manifest, read_records, Identity, Manifest, Start, StudyFolder, StudyKind,
};
pub use metric::{Metric, UnknownMetric};
pub use profile::{Bands, ErrorProfile};
pub use record::RunRecord;
pub use shard::{Shard, ShardError};

/// Errors of a study.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// The study definition is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// Output failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A shard argument or folder is invalid.
    #[error("{0}")]
    Invalid(String),
    /// A `--shard` argument gives no shard.
    #[error(transparent)]
    Shard(#[from] ShardError),
    /// A file or folder could not be read or created.
    #[error("cannot read or create {path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A line of the record file that is not a record of this version of deadzone (a torn
    /// last line is not one: see [`jsonl`]).
    #[error(
        "{path}, line {line}: not a run record (delete the line to run that job again): {source}"
    )]
    NotARecordLine {
        /// The record file.
        path: PathBuf,
        /// The line, from 1.
        line: usize,
        /// Why it does not parse.
        #[source]
        source: serde_json::Error,
    },
    /// `manifest.json` does not parse.
    #[error("{path} is not a study manifest: {source}")]
    NotAManifest {
        /// The file.
        path: PathBuf,
        /// Why it does not parse.
        #[source]
        source: serde_json::Error,
    },
    /// The folder holds records of another study.
    #[error(
        "{dir} holds {what} of another study (identity {found}; this study is {expected}): {hint}"
    )]
    Foreign {
        /// The folder.
        dir: PathBuf,
        /// What is foreign (the records, one record, a shard).
        what: String,
        /// The identity found.
        found: String,
        /// This study's identity.
        expected: String,
        /// What to do.
        hint: &'static str,
    },
    /// Another live process holds the folder's lock.
    #[error("another deadzone process (pid {pid}) is writing to {dir}")]
    Locked {
        /// The folder.
        dir: PathBuf,
        /// The process holding `.lock`.
        pid: u32,
    },
    /// The caller cancelled the study (see [`record_cancellable`]): the records written
    /// until then stay, and `--resume` (or [`Start::Resume`]) continues from them.
    #[error("cancelled by the caller")]
    Cancelled,
    /// A lock file without a pid.
    #[error("{path} holds no process id ({content:?}); if no deadzone process is writing to {dir}, remove it")]
    BadLock {
        /// The lock file.
        path: PathBuf,
        /// The folder.
        dir: PathBuf,
        /// What it holds.
        content: String,
    },
}

/// One planned run of a study.
#[derive(Debug, Clone)]
pub struct Job {
    /// Its index in the study (stable across threads, shards and resumes).
    pub index: usize,
    /// The study variables of this run (`field = value`).
    pub values: Vec<(String, f64)>,
    /// The run, or why it could not be set up.
    pub spec: Result<RunSpec, String>,
    /// `(case, condition)` of the run, also when it could not be set up.
    pub labels: (String, Condition),
}

/// Runs `job` and records it.
pub fn record(job: &Job, progress: &(dyn Fn(u64) + Sync)) -> RunRecord {
    static NEVER: AtomicBool = AtomicBool::new(false);
    record_cancellable(job, progress, &NEVER).expect("never cancelled")
}

/// As [`record()`], stopped when `cancel` is set (from another thread): a job cancelled before
/// or during its run gives [`StudyError::Cancelled`] and no record, so that a cancelled run is
/// never taken for a finished one.
pub fn record_cancellable(
    job: &Job,
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
) -> Result<RunRecord, StudyError> {
    record_shared(job, progress, cancel, &Tapes::none())
}

/// The reference tapes of these jobs: one for each reference model trajectory that two or
/// more of them share (the runs of a case in a Monte Carlo study), see [`Tapes`].
pub fn tapes_for<'a>(jobs: impl IntoIterator<Item = &'a Job>) -> Tapes {
    Tapes::plan(
        jobs.into_iter()
            .filter_map(|j| j.spec.as_ref().ok())
            .map(crate::run::tape_key),
    )
}

/// As [`record_cancellable`], reading the reference model's trajectory from `tapes`
/// ([`tapes_for`] the jobs of the study) when it has one for this job: the same record.
pub fn record_shared(
    job: &Job,
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
    tapes: &Tapes,
) -> Result<RunRecord, StudyError> {
    let failed = |reason: String, case: String, condition: Condition, d: [f64; 2]| RunRecord {
        index: job.index,
        values: job.values.clone(),
        case,
        condition,
        d,
        status: Status::Failed,
        failure: Some(reason),
        metrics: None,
        profile: None,
    };
    let spec = match &job.spec {
        Ok(s) => s,
        Err(e) => {
            return Ok(failed(
                e.clone(),
                job.labels.0.clone(),
                job.labels.1,
                [f64::NAN; 2],
            ))
        }
    };
    let (case, condition) = (spec.case().to_string(), spec.condition);
    // A study keeps only the metrics and the error profile of a run, computed online: no
    // trajectory. Each thread reuses its recorder (the tail of the errors the metrics keep),
    // so there is no allocation and no fresh memory after the first run.
    thread_local! {
        static RECORDER: std::cell::RefCell<JobRecorder> = std::cell::RefCell::default();
    }
    let recorder = RECORDER.with(|b| std::mem::take(&mut *b.borrow_mut()));
    let options = RunOptions::default()
        .progress(progress)
        .cancel(cancel)
        .tapes(tapes);
    let (recorder, failure) = match execute(spec, recorder, &options) {
        Err(RunError::Cancelled) => return Err(StudyError::Cancelled),
        Err(e) => return Ok(failed(e.to_string(), case, condition, spec.d())),
        Ok(r) => r,
    };
    let (metrics, profile) = (&recorder.0, &recorder.1);
    let record = RunRecord {
        index: job.index,
        values: job.values.clone(),
        case,
        condition,
        d: spec.d(),
        status: Status::of(failure.as_ref()),
        failure: failure.as_ref().map(|f| f.to_string()),
        metrics: (!metrics.is_empty()).then(|| metrics.metrics()),
        profile: (!metrics.is_empty()).then(|| profile.profile()),
    };
    let cancelled = failure
        .as_ref()
        .is_some_and(|f| matches!(f.failure, Failure::Cancelled));
    RECORDER.with(|b| *b.borrow_mut() = recorder);
    if cancelled {
        return Err(StudyError::Cancelled);
    }
    Ok(record)
}

/// What a study keeps of a run: its metrics and its error profile, both computed as the run
/// goes ([`OnlineMetrics`], [`profile::OnlineProfile`]), bit-identical to those of the
/// whole trajectory.
pub type JobRecorder = (OnlineMetrics, profile::OnlineProfile);
/// A study's recorder gives itself back, with the failure of the run.
impl crate::run::RunRecorder for JobRecorder {
    type Outcome = (Self, Option<crate::sim::SimError>);

    fn finish(
        self,
        _: &RunSpec,
        failure: Option<crate::sim::SimError>,
    ) -> Result<Self::Outcome, RunError> {
        Ok((self, failure))
    }
}

/// The record file of the study folder `dir`, `runs/records.jsonl` (see [`jsonl`]).
pub fn record_path(dir: &Path) -> PathBuf {
    jsonl::path(dir)
}

/// Total control steps of the jobs of `shard` (for a progress bar).
pub fn total_steps(jobs: &[Job], shard: Shard) -> u64 {
    jobs.iter()
        .filter(|j| shard.owns(j.index))
        .filter_map(|j| j.spec.as_ref().ok())
        .map(|s| s.experiment.steps as u64 + 1)
        .sum()
}

/// The runs of `s` with the study variables set to `values` (one value a variable): the
/// scenario's runs, or why the values make it invalid (the run is then recorded as failed and
/// the study goes on).
pub fn runs_with(
    s: &Scenario,
    variables: &[Variable],
    values: &[f64],
) -> Result<Vec<RunSpec>, String> {
    with_values(s, variables, values)
        .and_then(|sc| sc.runs())
        .map_err(|e| e.to_string())
}

/// The `p`-quantile (`p` in `[0, 1]`) of the sorted values `v` by linear interpolation
/// between order statistics: `v[⌊pos⌋] + (v[⌈pos⌉] − v[⌊pos⌋]) (pos − ⌊pos⌋)`, `pos = p (n − 1)`;
/// NaN when `v` is empty.
pub(crate) fn quantile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let pos = p * (v.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (pos - lo as f64)
}

/// Mean, median, 5 % and 95 % quantiles (linear interpolation) of the finite values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Number of finite values.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// 5 % quantile.
    pub p5: f64,
    /// 95 % quantile.
    pub p95: f64,
}

impl Stats {
    /// The statistics of `values` (NaN where there is no finite value).
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let q = |p: f64| quantile(&v, p);
        Self {
            n: v.len(),
            mean: if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            },
            median: q(0.5),
            p5: q(0.05),
            p95: q(0.95),
        }
    }
}

/// The records as CSV: index, the study variables, case, condition, true widths, status,
/// every metric, and the failure reason.
pub fn records_csv(records: &[RunRecord]) -> String {
    let names: Vec<&str> = records
        .first()
        .map(|r| r.values.iter().map(|(n, _)| n.as_str()).collect())
        .unwrap_or_default();
    let mut s = String::from("index");
    for n in &names {
        s += &format!(",{n}");
    }
    s += ",case,condition,d_plus,d_minus,status";
    for m in Metric::ALL {
        s += &format!(",{m}");
    }
    s += ",failure\n";
    let mut buf = crate::output::Shortest::new();
    for r in records {
        s += &r.index.to_string();
        for (_, v) in &r.values {
            s.push(',');
            s += buf.format(*v);
        }
        s += &format!(",{},{},", r.case, r.condition);
        s += buf.format(r.d[0]);
        s.push(',');
        s += buf.format(r.d[1]);
        s += &format!(",{}", r.status);
        for m in Metric::ALL {
            s.push(',');
            if let Some(x) = r.metrics.as_ref().map(|mm| m.of(mm)) {
                s += buf.format(x);
            }
        }
        s.push(',');
        if let Some(f) = &r.failure {
            s += &format!("\"{}\"", f.replace('"', "'"));
        }
        s.push('\n');
    }
    s
}

/// Shard folders joined by [`merge`]: the output folder (locked until dropped), the study
/// and all its records by index.
#[derive(Debug)]
pub struct Merged {
    /// The output folder, holding the merged records.
    pub folder: StudyFolder,
    /// The study definition.
    pub scenario: Scenario,
    /// Every record, by index.
    pub records: Vec<RunRecord>,
}

/// Joins the records of shard folders into `out`. Every shard must hold the same study (the
/// identity of its manifest, its `study.toml` and each of its records), none may be being
/// written, and together they must hold every run.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<Merged, StudyError> {
    let mut first: Option<(PathBuf, Manifest, String)> = None;
    let mut all = Vec::new();
    for dir in shards {
        if let Some(pid) = lock_holder(dir) {
            return Err(StudyError::Locked {
                dir: dir.clone(),
                pid,
            });
        }
        let manifest = read_manifest(dir)?.ok_or_else(|| {
            StudyError::Invalid(format!(
                "{} has no manifest.json: not the folder of a sweep or Monte Carlo study",
                dir.display()
            ))
        })?;
        let path = dir.join("study.toml");
        let text =
            std::fs::read_to_string(&path).map_err(|source| StudyError::Io { path, source })?;
        let identity = Identity::of(manifest.kind, &text);
        if identity.as_str() != manifest.study {
            return Err(StudyError::Invalid(format!(
                "{}: study.toml (identity {identity}) is not the study of manifest.json ({})",
                dir.display(),
                manifest.study
            )));
        }
        match &first {
            None => first = Some((dir.clone(), manifest, text)),
            Some((first_dir, m, _)) if *m != manifest => {
                return Err(StudyError::Foreign {
                    dir: dir.clone(),
                    what: "the shard".into(),
                    found: manifest.study,
                    expected: format!("{}, that of {}", m.study, first_dir.display()),
                    hint: "merge joins the shards of one study",
                })
            }
            Some(_) => {}
        }
        all.extend(read_records(dir, &identity)?);
    }
    let (_, manifest, text) =
        first.ok_or_else(|| StudyError::Invalid("no shard folder given".into()))?;
    let scenario = Scenario::from_toml(&text)?;
    let planned = manifest.kind.plan(&scenario)?.len();
    all.sort_by_key(|r| r.index);
    all.dedup_by_key(|r| r.index);
    if all.len() != planned || all.last().is_some_and(|r| r.index >= planned) {
        return Err(StudyError::Invalid(format!(
            "the shards hold {} of the study's {planned} runs; run the missing shards (or --resume them) first",
            all.len()
        )));
    }
    let folder = StudyFolder::open_defined(out, manifest.kind, &text, Start::Fresh)?;
    folder.replace_records(&all)?;
    Ok(Merged {
        folder,
        scenario,
        records: all,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_known() {
        let s = Stats::of([1.0, 2.0, 3.0, 4.0, 5.0, f64::NAN]);
        assert_eq!((s.n, s.mean, s.median), (5, 3.0, 3.0));
        assert!((s.p5 - 1.2).abs() < 1e-12 && (s.p95 - 4.8).abs() < 1e-12);
    }
}
