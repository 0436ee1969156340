//! What a run gives back: its [`RunOutcome`] (the rows kept, the metrics, the failure), its
//! [`Status`] and its JSON [`RunReport`].

use serde::{Deserialize, Serialize};

use super::{RunError, RunRecorder};
use crate::guarantee::{Guarantee, RunTheorem};
use crate::metrics::Metrics;
use crate::recording::Recording;
use crate::scenario::RunSpec;
use crate::sim::SimError;
use crate::theorem::{Measured, TheoremMonitor};
use crate::trajectory::Trajectory;

/// The result of one run: what was kept of its trajectory (complete, or up to the failure)
/// and the metrics of every control instant.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// What was run.
    pub spec: RunSpec,
    /// The rows kept: every control instant (a [`Recording::full`]: `every = 1`), or those
    /// of a bounded [`Recording`]: instants `0, every, 2·every, …` and the last one recorded.
    pub trajectory: Trajectory,
    /// The stride of [`trajectory`](Self::trajectory) (1: every instant).
    pub every: usize,
    /// Metrics of every instant recorded (not only those kept).
    pub metrics: Metrics,
    /// Why the run stopped early, if it did (its `partial` trajectory is moved to
    /// [`trajectory`](Self::trajectory)).
    pub failure: Option<SimError>,
    /// The full-rate `.npy` files streamed by the run (none unless its [`Recording`] had
    /// them).
    pub npy: Vec<std::path::PathBuf>,
    /// `‖z̃‖`, `‖d̃‖`, `V` of every instant, beside Theorem 1's bound (docs/theorem.md).
    pub theorem: Option<Measured>,
}

/// Whether a run completed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Every control step was taken.
    Ok,
    /// The run stopped early, or could not start.
    Failed,
}

impl Status {
    /// `ok` or `failed`, as in reports and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Failed => "failed",
        }
    }

    /// [`Failed`](Self::Failed) if there is a failure, [`Ok`](Self::Ok) otherwise.
    pub fn of<T>(failure: Option<&T>) -> Self {
        if failure.is_some() {
            Status::Failed
        } else {
            Status::Ok
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The JSON report of a run: the full resolved scenario, its metrics, and any failure.
#[derive(Debug, Serialize)]
pub struct RunReport<'a> {
    /// What was run.
    pub spec: &'a RunSpec,
    /// Metrics over the recorded control instants.
    pub metrics: &'a Metrics,
    /// `"ok"` or `"failed"`.
    pub status: Status,
    /// The failure, in words.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
    /// The measurement beside Theorem 1's bound ([`report_with`](RunOutcome::report_with)).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub theorem: Option<RunTheorem>,
}

impl RunOutcome {
    /// The JSON report.
    pub fn report(&self) -> RunReport<'_> {
        RunReport {
            spec: &self.spec,
            metrics: &self.metrics,
            status: Status::of(self.failure.as_ref()),
            failure: self
                .failure
                .as_ref()
                .map(|e| e.describe(&self.spec.signals)),
            theorem: None,
        }
    }

    /// The JSON report with the measurement beside the guarantee of its case, from `g` (the
    /// guarantees of the scenario's cases).
    pub fn report_with(&self, g: &[Guarantee]) -> RunReport<'_> {
        RunReport {
            theorem: self.theorem_beside(g),
            ..self.report()
        }
    }

    /// The measurement of the run beside the guarantee of its case in `g`.
    pub fn theorem_beside(&self, g: &[Guarantee]) -> Option<RunTheorem> {
        let case = g.iter().find(|g| g.plant == self.spec.case());
        (self.theorem.as_ref()).map(|m| RunTheorem::of(&self.spec, m, case))
    }
}

/// A run recorded into a [`Recording`] gives its [`RunOutcome`]: the rows kept, the metrics
/// and the `.npy` files streamed.
impl RunRecorder for Recording {
    type Outcome = RunOutcome;

    /// Measures for Theorem 1 unless the caller chose already: `P`, `Γ` and the widths of
    /// `spec` (zero without a deadzone).
    fn prepare(&mut self, spec: &RunSpec) {
        if !self.has_theorem() {
            let d = if spec.condition.has_deadzone() {
                spec.d()
            } else {
                [0.0; 2]
            };
            let gamma = [spec.design.gamma; 2];
            let monitor = TheoremMonitor::new(&spec.design.p, gamma, d);
            *self = std::mem::take(self).with_theorem(monitor);
        }
    }

    fn finish(mut self, spec: &RunSpec, failure: Option<SimError>) -> Result<RunOutcome, RunError> {
        let npy = self.take_npy().map_err(|e| match e {
            crate::output::OutputError::Io { path, source } => RunError::Output {
                path,
                reason: source.to_string(),
            },
            crate::output::OutputError::Plot { path, reason } => RunError::Output { path, reason },
        })?;
        Ok(RunOutcome {
            spec: spec.clone(),
            metrics: self.metrics(),
            every: self.every(),
            trajectory: self.take_trajectory(),
            failure,
            npy,
            theorem: self.theorem(),
        })
    }
}
