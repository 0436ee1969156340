//! Running resolved scenarios: one [`RunSpec`] into a recorder ([`execute`]), or many in
//! parallel ([`execute_all`]), with the [`RunOptions`] of the caller.
//!
//! - [`outcome`]: what a run gives back ([`RunOutcome`], [`Status`], [`RunReport`]);
//! - [`error`]: why it cannot start ([`RunError`]);
//! - `law`: the controller of its condition, chosen at run time;
//! - `closed_loop`: its plant dispatched to a compiled loop and wired to the controller,
//!   reference model, tape, actuator and observers.
//!
//! What a run records into decides what it gives back ([`RunRecorder`]): a [`Recording`]
//! (every instant or a bounded number of rows, `.npy` files) gives a [`RunOutcome`]; a
//! study's recorder (metrics and error profile only) gives itself back with the failure.
//!
//! A run takes a flag that another thread may set to stop it (Ctrl-C in the Python package,
//! [`RunOptions::cancel`]): a run under way stops within
//! [`PROGRESS_EVERY`](crate::sim::PROGRESS_EVERY) control steps with
//! [`Failure::Cancelled`](crate::sim::Failure::Cancelled) and keeps its rows; one not yet
//! started is not started ([`RunError::Cancelled`]).

mod closed_loop;
pub mod error;
mod law;
pub mod outcome;

use std::sync::atomic::{AtomicBool, Ordering};

pub use error::RunError;
pub use outcome::{RunOutcome, RunReport, Status};

use crate::recording::Recording;
use crate::scenario::RunSpec;
use crate::sim::{Recorder, SimError, TapeKey, Tapes};
use crate::trajectory::Trajectory;

/// What a run records into, and what it gives back with it: a [`Recording`] (its
/// [`RunOutcome`]) or the recorder of a study (implemented beside it, in `study`). The
/// simulator is compiled for these two only.
pub trait RunRecorder: Recorder + Send + Sized {
    /// What a run gives back.
    type Outcome: Send;

    /// Before the run of `spec` (nothing by default; a [`Recording`] adds Theorem 1's
    /// monitor).
    fn prepare(&mut self, spec: &RunSpec) {
        let _ = spec;
    }

    /// The outcome of the run of `spec` recorded here; `failure` if it stopped early (its
    /// partial trajectory is then in the recorder).
    fn finish(self, spec: &RunSpec, failure: Option<SimError>) -> Result<Self::Outcome, RunError>;
}

/// A flag nobody sets: the runs without a cancellation flag of their own.
pub(crate) static NEVER: AtomicBool = AtomicBool::new(false);

/// The progress callback of the runs without one.
static NO_PROGRESS: fn(u64) = |_| {};

/// How a run is carried out, beside what it runs and records: who hears its progress, the
/// flag that stops it, and the reference tapes of the runs it belongs to. The default: no
/// progress, never stopped, no tape.
#[derive(Clone, Copy)]
pub struct RunOptions<'a> {
    /// Receives the number of control steps done, as they are done.
    pub progress: &'a (dyn Fn(u64) + Sync),
    /// Stops the run when set (from another thread; see the module).
    pub cancel: &'a AtomicBool,
    /// The reference tapes of the runs this one belongs to ([`Tapes`], [`tape_key`]): the
    /// run reads its reference model's trajectory from one when there is one (the same
    /// results, bit for bit). [`execute_all`] plans its own.
    pub tapes: Option<&'a Tapes>,
}

impl Default for RunOptions<'_> {
    fn default() -> Self {
        Self {
            progress: &NO_PROGRESS,
            cancel: &NEVER,
            tapes: None,
        }
    }
}

impl<'a> RunOptions<'a> {
    /// With the progress callback `progress`.
    pub fn progress(self, progress: &'a (dyn Fn(u64) + Sync)) -> Self {
        Self { progress, ..self }
    }

    /// Stopped when `cancel` is set.
    pub fn cancel(self, cancel: &'a AtomicBool) -> Self {
        Self { cancel, ..self }
    }

    /// Reading the reference model's trajectory from `tapes` where they have it.
    pub fn tapes(self, tapes: &'a Tapes) -> Self {
        Self {
            tapes: Some(tapes),
            ..self
        }
    }
}

/// Runs `spec` into `recorder` (a [`Recording`], or a study's recorder) and gives what the
/// recorder gives back ([`RunRecorder::finish`]): a run that stops early (diverged, a
/// singular `α`, cancelled) is an outcome with its failure, not an error; an error is a run
/// that could not start.
pub fn execute<Rec: RunRecorder>(
    spec: &RunSpec,
    recorder: Rec,
    options: &RunOptions<'_>,
) -> Result<Rec::Outcome, RunError> {
    let none = Tapes::none();
    // Claimed first, whatever happens next: the tape is dropped after its last run.
    let claim = options.tapes.unwrap_or(&none).claim(&tape_key(spec));
    if options.cancel.load(Ordering::Relaxed) {
        return Err(RunError::Cancelled);
    }
    let ctx = closed_loop::Context {
        progress: options.progress,
        cancel: options.cancel,
        tape: &claim,
    };
    let mut recorder = recorder;
    recorder.prepare(spec);
    match closed_loop::run(spec, recorder, ctx)? {
        Ok(rec) => rec.finish(spec, None),
        // The recorder moves out; the error keeps when, where and why.
        Err(e) => {
            let (rec, e) = e.split(Trajectory::default());
            rec.finish(spec, Some(e))
        }
    }
}

/// Runs every spec, each into the recorder `recorder` makes for it, in parallel with the
/// feature `parallel` (results in the order of `specs`). Specs with the same reference model
/// trajectory (the conditions of a case) read it from one tape ([`Tapes`]): the results are
/// those of running each alone, bit for bit. When `options.cancel` is set, the runs under
/// way stop, those not started are skipped, and the result is [`RunError::Cancelled`].
pub fn execute_all<Rec: RunRecorder>(
    specs: &[RunSpec],
    recorder: &(dyn Fn(&RunSpec) -> Result<Rec, RunError> + Sync),
    options: &RunOptions<'_>,
) -> Result<Vec<Rec::Outcome>, RunError> {
    let tapes = Tapes::plan(specs.iter().map(tape_key));
    let options = options.tapes(&tapes);
    let outcomes = crate::parallel::try_map(specs, |s| execute(s, recorder(s)?, &options))?;
    if options.cancel.load(Ordering::Relaxed) {
        return Err(RunError::Cancelled);
    }
    Ok(outcomes)
}

/// Every instant of each run in memory: the recorder of [`execute_all`] for tests and
/// small scripts.
pub fn full(_: &RunSpec) -> Result<Recording, RunError> {
    Ok(Recording::default())
}

/// What identifies the reference model trajectory of `spec` (to plan a study's [`Tapes`]).
pub fn tape_key(spec: &RunSpec) -> TapeKey {
    let (design, reference) = (&spec.design, spec.reference());
    TapeKey::new(&design.f, &design.zm0, &reference, &spec.sim_config())
}

/// [`execute_all`] with each run recorded into the [`Recording`]
/// `recording` gives it ([`full`], [`Recording::bounded`], …): every run
/// of `specs`, in parallel, each with its [`RunOutcome`].
///
/// Not generic: the simulator it runs is compiled here, in this crate, once. A crate that
/// calls `execute_all` itself compiles the whole simulator again for its own use (generic
/// code is monomorphized where it is called, and an optimized build does not share the
/// copies of another crate): the Python extension calls this instead, which takes that copy
/// off its build.
pub fn execute_recorded(
    specs: &[RunSpec],
    recording: &(dyn Fn(&RunSpec) -> Result<Recording, RunError> + Sync),
    options: &RunOptions<'_>,
) -> Result<Vec<RunOutcome>, RunError> {
    execute_all(specs, recording, options)
}
