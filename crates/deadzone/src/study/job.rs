//! One planned run of a study ([`Job`]) and its recording: the run under a study's recorder
//! ([`JobRecorder`], metrics and error profile only), with the reference tapes the jobs share
//! ([`tapes_for`]), into a [`RunRecord`]; the steps of a shard's jobs ([`total_steps`]) and
//! the runs of a scenario at given study values ([`runs_with`]).

use std::sync::atomic::AtomicBool;

use crate::metrics::OnlineMetrics;
use crate::run::{execute, RunError, RunOptions, Status};
use crate::scenario::{with_values, Condition, RunSpec, Scenario, Variable};
use crate::sim::{Failure, Tapes};

use super::error::StudyError;
use super::profile;
use super::record::RunRecord;
use super::shard::Shard;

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
