//! Running resolved scenarios: one [`RunSpec`] to one [`RunOutcome`], and a whole scenario
//! in parallel. The `_cancellable` entry points take a flag that another thread may set to
//! stop the runs (Ctrl-C in the Python package): a run under way stops within
//! [`PROGRESS_EVERY`](crate::sim::PROGRESS_EVERY) control steps with
//! [`Failure::Cancelled`](crate::sim::Failure::Cancelled) and keeps its rows; one not yet
//! started is not started ([`RunError::Cancelled`]).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use deadzone_core::{dispatch_rho, Controller, Crisp, Deadzone, Membership, ReferenceModel, Tanh};
use serde::{Deserialize, Serialize};

use crate::metrics::Metrics;
use crate::normal_form::Engine;
use crate::plant::model::MAX_STATES;
use crate::plant::{ControlAffine, FlexArm, Linearization, ModelPlant, Remembering};
use crate::recording::Recording;
use crate::robust::{
    Degree, InputRegressor, ObserverOrder, ParamModel, PidLaw, RobustConfig, RobustLaw, REGRESSORS,
};
use crate::scenario::{Case, Condition, LinearizationKind, MembershipKind, PlantSpec, RunSpec};
use crate::sim::{
    BuildError, Cancel, Claim, Command, ControlLaw, Linear, Progress, Recorder, ReferenceTape,
    Sample, SimBuilder, SimError, Simulation, Sine, TapeKey, Tapes,
};
use crate::trajectory::Trajectory;

/// The result of one run: what was kept of its trajectory (complete, or up to the failure)
/// and the metrics of every control instant.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// What was run.
    pub spec: RunSpec,
    /// The rows kept: every control instant ([`execute`], [`execute_all`]: `every = 1`), or
    /// those of a bounded [`Recording`] ([`execute_recording`]): instants
    /// `0, every, 2·every, …` and the last one recorded.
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
        }
    }
}

/// Errors that keep a run from starting. Each says its cause once: the wrapped errors are
/// transparent (their message is this error's message, and their source its source).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// A controller parameter was rejected by the core.
    #[error(transparent)]
    Core(#[from] deadzone_core::Error),
    /// The plant was rejected.
    #[error(transparent)]
    Plant(#[from] crate::plant::PlantError),
    /// A model plant was rejected.
    #[error(transparent)]
    Model(#[from] crate::plant::ModelError),
    /// The simulator refused the run's settings.
    #[error(transparent)]
    Sim(#[from] BuildError),
    /// The nominal plant is not of the same kind as the true plant.
    #[error("the nominal plant must be of the same kind as the plant")]
    NominalMismatch,
    /// The caller cancelled the run before it started (see the module's doc).
    #[error("cancelled by the caller before the run started")]
    Cancelled,
    /// A run of condition `robust`, `adrc` or `pid` whose spec has no resolved `[robust]`
    /// design (a spec made by hand without it).
    #[error("condition {0} needs the resolved robust design (RunSpec design.robust); resolve the scenario to get it")]
    MissingRobust(Condition),
    /// The run's full-rate `.npy` files could not be written.
    #[error("cannot write {path}: {reason}")]
    Output {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        reason: String,
    },
    /// No monomorphized simulator exists for these dimensions.
    #[error("n = {n} states with relative degree {rho} is not supported (n <= 8, rho <= 6)")]
    Dimensions {
        /// States.
        n: usize,
        /// Relative degree.
        rho: usize,
    },
}

/// Runs one resolved scenario run, keeping every control instant. `progress` receives
/// control steps as they are done.
pub fn execute(spec: &RunSpec, progress: &(dyn Fn(u64) + Sync)) -> Result<RunOutcome, RunError> {
    execute_into(spec, progress, Trajectory::default())
}

/// As [`execute`], recording into `buffer` (see [`Simulation::run_into`]): pass back the
/// trajectory of an earlier outcome to run many runs without fresh memory.
pub fn execute_into(
    spec: &RunSpec,
    progress: &(dyn Fn(u64) + Sync),
    buffer: Trajectory,
) -> Result<RunOutcome, RunError> {
    execute_cancellable(spec, progress, &NEVER, buffer)
}

/// What the runs of this module record into: one type for the runs people look at (a
/// [`Recording`], bounded or full) and the recorder of a study (implemented beside it, in
/// `study`), so that the simulator is monomorphized for these two only.
pub trait RunRecorder: Recorder {}
impl RunRecorder for Recording {}

/// A flag nobody sets: the runs of the entry points without one.
pub(crate) static NEVER: AtomicBool = AtomicBool::new(false);

/// As [`execute_into`], stopped when `cancel` is set (see the module's doc): before the run
/// starts, with [`RunError::Cancelled`]; during it, with an outcome whose failure is
/// [`Failure::Cancelled`](crate::sim::Failure::Cancelled) and whose trajectory holds the
/// rows computed until then.
pub fn execute_cancellable(
    spec: &RunSpec,
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
    buffer: Trajectory,
) -> Result<RunOutcome, RunError> {
    execute_recording(spec, progress, cancel, Recording::full(buffer))
}

/// As [`execute_cancellable`], recording into `recording`: a bounded one keeps at most
/// [`Recording::LIMIT`] rows in memory (and may stream every instant to `.npy` files), while
/// the metrics are those of every instant.
pub fn execute_recording(
    spec: &RunSpec,
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
    recording: Recording,
) -> Result<RunOutcome, RunError> {
    recording_shared(spec, progress, cancel, recording, &Tapes::none())
}

/// As [`execute_recording`], with the reference tapes of the runs it belongs to.
fn recording_shared(
    spec: &RunSpec,
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
    recording: Recording,
    tapes: &Tapes,
) -> Result<RunOutcome, RunError> {
    let (mut rec, failure) = execute_shared(spec, progress, cancel, recording, tapes)?;
    let npy = rec.take_npy().map_err(|e| match e {
        crate::output::OutputError::Io { path, source } => RunError::Output {
            path,
            reason: source.to_string(),
        },
        crate::output::OutputError::Plot { path, reason } => RunError::Output { path, reason },
    })?;
    Ok(RunOutcome {
        spec: spec.clone(),
        metrics: rec.metrics(),
        every: rec.every(),
        trajectory: rec.take_trajectory(),
        failure,
        npy,
    })
}

/// Runs `spec` into `recorder` and returns it with the failure, if the run stopped early
/// (its `partial` is then an empty trajectory: what was recorded is in the recorder).
/// Stopped when `cancel` is set, as [`execute_cancellable`].
pub fn execute_with<Rec: RunRecorder>(
    spec: &RunSpec,
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
    recorder: Rec,
) -> Result<(Rec, Option<SimError>), RunError> {
    execute_shared(spec, progress, cancel, recorder, &Tapes::none())
}

/// As [`execute_with`], reading the reference model's trajectory from `tapes` when it has
/// one for this run (a study's runs share them, [`tape_key`]): the same results bit for bit.
pub fn execute_shared<Rec: RunRecorder>(
    spec: &RunSpec,
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
    recorder: Rec,
    tapes: &Tapes,
) -> Result<(Rec, Option<SimError>), RunError> {
    // Claimed first, whatever happens next: the tape is dropped after its last run.
    let claim = tapes.claim(&tape_key(spec));
    if cancel.load(Ordering::Relaxed) {
        return Err(RunError::Cancelled);
    }
    let buffer = recorder;
    let ctx = Context {
        progress,
        cancel,
        tape: &claim,
    };
    // The controller is designed for `nominal_plant` when it differs from the true plant.
    let nominal = spec.nominal_plant();
    let result = match (&spec.plant, nominal) {
        (PlantSpec::Arm { case, params }, PlantSpec::Arm { params: nom, .. }) => {
            let (arm, nom) = (FlexArm::new(*params)?, FlexArm::new(*nom)?);
            match case {
                Case::Flex => run_arm::<Rec, 4>(spec, &arm, &nom, buffer, ctx),
                Case::Flexdamp => run_arm::<Rec, 3>(spec, &arm, &nom, buffer, ctx),
            }
        }
        (PlantSpec::Model(model), PlantSpec::Model(nom)) => {
            // Without model error the controller's plant is the simulated one: one object,
            // whose normal form at x_k hands RK4's first stage f(x_k), g(x_k) (Remembering).
            let plant = ModelPlant::new(model)?;
            let nom = if nom == model {
                None
            } else {
                Some(ModelPlant::new(nom)?)
            };
            // A text plant's n is known only at run time: it runs in an array of MAX_STATES
            // (ControlAffine::n), so the loop is compiled once a relative degree.
            if spec.n() > MAX_STATES {
                return Err(RunError::Dimensions {
                    n: spec.n(),
                    rho: spec.rho(),
                });
            }
            dispatch_rho!(
                spec.rho(),
                Err(RunError::Dimensions {
                    n: spec.n(),
                    rho: spec.rho()
                }),
                run_model[Rec](spec, &plant, nom.as_ref(), buffer, ctx)
            )
        }
        _ => Err(RunError::NominalMismatch),
    }?;
    Ok(match result {
        Ok(rec) => (rec, None),
        // The recorder moves out; the error keeps when, where and why.
        Err(e) => {
            let (rec, e) = e.split(Trajectory::default());
            (rec, Some(e))
        }
    })
}

/// Runs every spec, in parallel with the feature `parallel` (results in the order of `specs`).
/// Specs with the same reference model trajectory (the conditions of a case) read it from
/// one tape ([`Tapes`]): the results are those of running each alone, bit for bit.
pub fn execute_all(
    specs: &[RunSpec],
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<RunOutcome>, RunError> {
    execute_all_cancellable(specs, progress, &NEVER)
}

/// As [`execute_all`], stopped when `cancel` is set: the runs under way stop within
/// [`PROGRESS_EVERY`](crate::sim::PROGRESS_EVERY) steps, those not started are skipped, and
/// the result is [`RunError::Cancelled`].
pub fn execute_all_cancellable(
    specs: &[RunSpec],
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
) -> Result<Vec<RunOutcome>, RunError> {
    let tapes = Tapes::plan(specs.iter().map(tape_key));
    let outcomes = crate::parallel::try_map(specs, |s| {
        let recording = Recording::full(Trajectory::default());
        recording_shared(s, progress, cancel, recording, &tapes)
    })?;
    if cancel.load(Ordering::Relaxed) {
        return Err(RunError::Cancelled);
    }
    Ok(outcomes)
}

/// As [`execute_all_cancellable`], each run recorded into the [`Recording`] that `recording`
/// makes for it (bounded, with or without `.npy` files): what the command line's `run` and
/// `paper` do, and `compare`.
pub fn execute_all_recording(
    specs: &[RunSpec],
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
    recording: &(dyn Fn(&RunSpec) -> Result<Recording, RunError> + Sync),
) -> Result<Vec<RunOutcome>, RunError> {
    let tapes = Tapes::plan(specs.iter().map(tape_key));
    let outcomes = crate::parallel::try_map(specs, |s| {
        recording_shared(s, progress, cancel, recording(s)?, &tapes)
    })?;
    if cancel.load(Ordering::Relaxed) {
        return Err(RunError::Cancelled);
    }
    Ok(outcomes)
}

/// The progress callback of a run.
type Watcher<'a> = &'a (dyn Fn(u64) + Sync);

/// What a run shares with its caller: the progress callback, the cancellation flag, and
/// its claim on the reference tape of the runs it belongs to.
#[derive(Clone, Copy)]
struct Context<'a> {
    progress: Watcher<'a>,
    cancel: &'a AtomicBool,
    tape: &'a Claim<'a>,
}

/// `v` as an array. The spec's lengths are checked against `n` and `ρ` when it is made, and
/// the simulator is chosen by those, so this cannot fail for a spec: it is an error, not a
/// panic, all the same.
fn array<const K: usize>(v: &[f64], n: usize, rho: usize) -> Result<[f64; K], RunError> {
    v.try_into().map_err(|_| RunError::Dimensions { n, rho })
}

/// The state `x` of a plant of `n ≤ N` states in the loop's array of `N`, the rest 0
/// ([`ControlAffine::n`]).
fn state<const N: usize>(x: &[f64], n: usize, rho: usize) -> Result<[f64; N], RunError> {
    let mut out = [0.0; N];
    out.get_mut(..x.len())
        .filter(|_| x.len() == n)
        .ok_or(RunError::Dimensions { n, rho })?
        .copy_from_slice(x);
    Ok(out)
}

/// The arm `arm` controlled through the normal form of `nominal` (the same arm unless a
/// study perturbs the true plant).
fn run_arm<Rec: RunRecorder, const R: usize>(
    spec: &RunSpec,
    arm: &FlexArm,
    nominal: &FlexArm,
    buffer: Rec,
    ctx: Context<'_>,
) -> Result<Result<Rec, SimError<deadzone_core::Error, Rec>>, RunError>
where
    FlexArm: Linearization<4, R>,
    Degree<R>: ObserverOrder<R>,
{
    match spec.design.linearization {
        LinearizationKind::Engine => run_plant::<Rec, _, _, _, 4, R>(
            spec,
            arm,
            nominal,
            &Engine::<_, 4, R>::new(*nominal),
            buffer,
            ctx,
        ),
        LinearizationKind::Hand | LinearizationKind::Auto => {
            run_plant::<Rec, _, _, _, 4, R>(spec, arm, nominal, nominal, buffer, ctx)
        }
    }
}

/// A text plant's run: the true plant `plant` linearized as `nominal`, or as `plant` itself
/// when the run has no model error (`None`), which lets RK4's first stage reuse the normal
/// form's `f(x_k)`, `g(x_k)` ([`Remembering`]). Its `n` states run in an array of
/// [`MAX_STATES`] ([`ControlAffine::n`]).
fn run_model<Rec: RunRecorder, const R: usize>(
    spec: &RunSpec,
    plant: &ModelPlant,
    nominal: Option<&ModelPlant>,
    buffer: Rec,
    ctx: Context<'_>,
) -> Result<Result<Rec, SimError<deadzone_core::Error, Rec>>, RunError>
where
    Degree<R>: ObserverOrder<R>,
{
    const N: usize = MAX_STATES;
    let truth = Remembering::<N>::new(plant);
    let other = nominal.map(Remembering::<N>::new);
    let nominal = other.as_ref().unwrap_or(&truth);
    run_plant::<Rec, _, _, _, N, R>(
        spec,
        &truth,
        nominal,
        &Engine::<_, N, R>::compiled(nominal),
        buffer,
        ctx,
    )
}

/// Builds the controller of `spec`'s condition (the paper's, or one of the robust family),
/// its reference model and actuator, and runs the closed loop of `plant` linearized by `lin`
/// (the normal form of `nominal`, the plant the controller is designed for).
fn run_plant<Rec: RunRecorder, P, Q, L, const N: usize, const R: usize>(
    spec: &RunSpec,
    plant: &P,
    nominal: &Q,
    lin: &L,
    buffer: Rec,
    ctx: Context<'_>,
) -> Result<Result<Rec, SimError<deadzone_core::Error, Rec>>, RunError>
where
    P: ControlAffine<N>,
    Q: ControlAffine<N>,
    L: Linearization<N, R>,
    Degree<R>: ObserverOrder<R>,
{
    let membership = match spec.design.compensator.membership {
        MembershipKind::Crisp => RunMembership::Crisp(Crisp),
        MembershipKind::Tanh => RunMembership::Tanh(Tanh::new(spec.design.compensator.epsilon)?),
    };
    let law = if spec.condition.is_robust_family() {
        robust_family::<Q, L, _, N, R>(spec, nominal, lin, membership)?
    } else {
        paper_law::<Q, _, N, R>(spec, membership)?
    };
    // The reference model (shared from a tape when the runs it belongs to share one), and
    // the deadzone of the condition: `None` for `nodz` (one actuator type for both, so the
    // loop is compiled once).
    let model = ReferenceModel::new(array::<R>(&spec.design.f, spec.n(), spec.rho())?)?;
    let tape = shared_tape(spec, &model, ctx)?;
    let sim = builder(spec, plant, lin, law, model, ctx, tape.as_deref())?;
    let d = &spec.experiment.d;
    let actuator = if spec.condition.has_deadzone() {
        Some(Deadzone::new(d[0], d[1])?)
    } else {
        None
    };
    Ok(sim.actuator(actuator).build()?.run_into(buffer))
}

/// The membership of a run, chosen at run time: one type for both, so the simulator is
/// compiled once per plant dimension, recorder and controller instead of once per membership
/// as well. The same values as the membership itself.
#[derive(Debug, Clone, Copy)]
enum RunMembership {
    Crisp(Crisp),
    Tanh(Tanh<f64>),
}

impl Membership<f64> for RunMembership {
    #[inline(always)]
    fn positive(&self, w: f64) -> f64 {
        match self {
            RunMembership::Crisp(m) => m.positive(w),
            RunMembership::Tanh(m) => m.positive(w),
        }
    }

    #[inline(always)]
    fn basis(&self, w: f64) -> [f64; 2] {
        match self {
            RunMembership::Crisp(m) => m.basis(w),
            RunMembership::Tanh(m) => m.basis(w),
        }
    }
}

/// The paper's controller for `spec`'s condition (`nodz`, `dz`, `dzcomp`, `fixed`).
fn paper_law<'a, Q, M, const N: usize, const R: usize>(
    spec: &RunSpec,
    membership: M,
) -> Result<RunLaw<'a, Q, M, N, R>, RunError>
where
    M: Membership<f64> + Clone,
    Degree<R>: ObserverOrder<R>,
{
    let design = &spec.design;
    let arr = |v: &[f64]| array::<R>(v, spec.n(), spec.rho());
    let controller = Controller::builder(arr(&design.f)?, arr(&design.pb)?)
        .membership(membership)
        .mode(spec.mode()?)
        .dhat0(spec.dhat0())
        .alpha_min(design.alpha_min)
        .build()?;
    Ok(RunLaw::Paper(controller))
}

/// The tape of `spec`'s reference model trajectory, if the runs it belongs to share one
/// ([`Tapes`]).
fn shared_tape<const R: usize>(
    spec: &RunSpec,
    model: &ReferenceModel<f64, R>,
    ctx: Context<'_>,
) -> Result<Option<Arc<ReferenceTape<Sine, R>>>, RunError> {
    let zm0 = array::<R>(&spec.design.zm0, spec.n(), spec.rho())?;
    let (sine, config) = (spec.reference(), spec.sim_config());
    Ok(ctx.tape.tape(model, &sine, &zm0, &config, ctx.cancel))
}

/// What identifies the reference model trajectory of `spec` (to plan a study's [`Tapes`]).
pub fn tape_key(spec: &RunSpec) -> TapeKey {
    let (design, reference) = (&spec.design, spec.reference());
    TapeKey::new(&design.f, &design.zm0, &reference, &spec.sim_config())
}

/// The simulation of `spec` with the controller `law`, before its actuator: `x0`, `zm0`,
/// sampling and limits of the spec, the caller's progress and cancellation, and the shared
/// tape of its reference model, if any.
#[allow(clippy::type_complexity)]
fn builder<'a, P, L, C, const N: usize, const R: usize>(
    spec: &RunSpec,
    plant: &'a P,
    lin: &'a L,
    law: C,
    model: ReferenceModel<f64, R>,
    ctx: Context<'a>,
    tape: Option<&'a ReferenceTape<Sine, R>>,
) -> Result<
    SimBuilder<'a, P, L, C, Sine, Linear, (Progress<Watcher<'a>>, Cancel<'a>), N, R>,
    RunError,
> {
    let (n, rho) = (spec.n(), spec.rho());
    let sim = Simulation::builder(plant, lin, law, model, spec.reference())
        .x0(state::<N>(&spec.experiment.x0, n, rho)?)
        .zm0(array::<R>(&spec.design.zm0, n, rho)?)
        .config(spec.sim_config())
        .observer((Progress(ctx.progress), Cancel(ctx.cancel)));
    Ok(match tape {
        Some(tape) => sim.tape(tape),
        None => sim,
    })
}

/// The conditions `robust`, `adrc` (the core's robust controller with or without width
/// identification, its observer of order `ρ + 1`) and `pid` (computed torque with PID gains
/// and a fixed inverse), on the normal form `lin` of the nominal plant `nominal`.
fn robust_family<'a, Q, L, M, const N: usize, const R: usize>(
    spec: &RunSpec,
    nominal: &'a Q,
    lin: &L,
    membership: M,
) -> Result<RunLaw<'a, Q, M, N, R>, RunError>
where
    Q: ControlAffine<N>,
    L: Linearization<N, R>,
    M: Membership<f64> + Clone,
    Degree<R>: ObserverOrder<R>,
{
    let (design, exp) = (&spec.design, &spec.experiment);
    let rd = design
        .robust
        .as_ref()
        .ok_or(RunError::MissingRobust(spec.condition))?;
    let f = array::<R>(&design.f, spec.n(), spec.rho())?;
    if spec.condition == Condition::Pid {
        let law = PidLaw::new(rd.pid_p, f, spec.dhat0(), membership, design.alpha_min)?;
        return Ok(RunLaw::Pid(law));
    }
    let x0 = state::<N>(&exp.x0, spec.n(), spec.rho())?;
    let params = match spec.nominal_plant() {
        PlantSpec::Arm { params, .. } => crate::robust::arm_model(params),
        PlantSpec::Model(m) => m.clone(),
    };
    let sens = ParamModel::new(&params, rd.params.as_deref())?;
    // Prior variances: c₀ = γ̄/γ around 1, c_j = −c₀(θ_j − θ̄_j) around 0, both with the
    // relative standard deviation `prior` (absolute where θ̄_j = 0).
    let mut prior_c = [rd.prior * rd.prior; REGRESSORS];
    for (j, v) in sens.chosen_values().enumerate() {
        let scale = if v == 0.0 { 1.0 } else { v.abs() };
        prior_c[1 + j] = (rd.prior * scale).powi(2);
    }
    let cfg = RobustConfig {
        f,
        omega_o: rd.omega_o,
        ts: exp.ts,
        k_i: rd.k_i,
        identify: rd.identify,
        d0: spec.dhat0(),
        d_max: rd.d_max,
        margin: rd.margin,
        prior_c,
        prior_d: [rd.prior_d; 2],
        alpha_min: design.alpha_min,
        xi0: lin.normal_form(&x0).xi,
    };
    let core = <Degree<R> as ObserverOrder<R>>::build(&cfg, membership)?;
    let regressor = rd.identify.then(|| InputRegressor::new(sens));
    Ok(RunLaw::Robust(RobustLaw::new(nominal, core, regressor)))
}

/// The controller of a run, chosen at run time: one type for the paper's controller and the
/// baselines, so that the simulator is compiled once per plant and recorder instead of once
/// per controller as well. Each step is that controller's step, the same values.
enum RunLaw<'a, Q, M, const N: usize, const R: usize>
where
    M: Membership<f64> + Clone,
    Degree<R>: ObserverOrder<R>,
{
    /// The paper's adaptive fuzzy compensator (conditions `nodz`, `dz`, `dzcomp`, `fixed`).
    Paper(Controller<f64, R, M>),
    /// The PID baseline (`pid`).
    Pid(PidLaw<M, R>),
    /// The robust mode and ADRC (`robust`, `adrc`).
    Robust(RobustLaw<'a, Q, <Degree<R> as ObserverOrder<R>>::Core<M>, N, R>),
}

impl<Q, M, const N: usize, const R: usize> ControlLaw<N, R> for RunLaw<'_, Q, M, N, R>
where
    Q: ControlAffine<N>,
    M: Membership<f64> + Clone,
    Degree<R>: ObserverOrder<R>,
{
    type Output = Command;
    type Error = deadzone_core::Error;

    #[inline(always)]
    fn step(&mut self, sample: &Sample<'_, N, R>) -> Result<Command, deadzone_core::Error> {
        match self {
            RunLaw::Paper(c) => ControlLaw::<N, R>::step(c, sample).map(|s| Command {
                v: s.v,
                w: s.w,
                dhat: s.dhat,
            }),
            RunLaw::Pid(c) => c.step(sample),
            RunLaw::Robust(c) => c.step(sample),
        }
    }

    fn reset(&mut self) {
        match self {
            RunLaw::Paper(c) => ControlLaw::<N, R>::reset(c),
            RunLaw::Pid(c) => ControlLaw::<N, R>::reset(c),
            RunLaw::Robust(c) => c.reset(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use deadzone_core::WidthEstimator;

    /// Issue 9.7: a wrapped error is said once. With `#[error("{0}")]` and `#[from]` the core's
    /// message was both this error's text and its source, so `{e:#}` printed it twice.
    #[test]
    fn wrapped_errors_say_their_message_once() {
        let core = WidthEstimator::<f64>::new([1.0; 2], f64::INFINITY).unwrap_err();
        let e = RunError::from(core);
        assert_eq!(e.to_string(), core.to_string());
        let source = std::error::Error::source(&e).map(|s| s.to_string());
        assert_ne!(
            source,
            Some(core.to_string()),
            "the message again as its source"
        );
    }
}
