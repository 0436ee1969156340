//! The closed loop of a run: its plant (the arm in one of its cases, or a text plant) chosen
//! at run time and linearized, wired with its controller ([`law`](super::law)), reference
//! model, reference tape, actuator and observers into the simulator, and run.
//!
//! Sizes known only at run time are carried at run time where they do not cost the hot loop:
//! a text plant of `n` states runs in an array of [`MAX_STATES`] ([`ControlAffine::n`]), and
//! only the relative degree `ρ` selects a compiled loop ([`dispatch_rho!`]). A new part of
//! the loop (a sensor model, an estimator, several inputs) enters as a field of the spec
//! resolved from the file and as one more value wired here, not as a new dimension of
//! compiled copies.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use deadzone_core::{dispatch_rho, Deadzone, ReferenceModel, MAX_RELATIVE_DEGREE};

use super::law::{law, RunLaw, RunMembership};
use super::{RunError, RunRecorder};
use crate::normal_form::Engine;
use crate::plant::model::MAX_STATES;
use crate::plant::{ControlAffine, FlexArm, Linearization, ModelPlant, Remembering};
use crate::robust::{Degree, ObserverOrder, ParamModel};
use crate::scenario::{Case, Channel, Estimator, LinearizationKind, PlantSpec, RunSpec};
use crate::sensing::{
    Ahead, ChannelFunctions, DifferenceEstimator, Ekf, EkfSettings, Estimate, HighGainEstimator,
    HighGainSettings, Joint, JointModel, Measured, Sensed, SensingError, Sensors, StateEstimator,
    MAX_JOINT_STATES,
};
use crate::sim::{
    Cancel, Claim, Linear, Progress, ReferenceTape, SimBuilder, SimError, Simulation, Sine,
};

/// The result of a closed loop: the recorder, or the error that stopped the run (with the
/// recorder inside).
type Ran<Rec> = Result<Rec, SimError<deadzone_core::Error, Rec>>;

/// The progress callback of a run.
type Watcher<'a> = &'a (dyn Fn(u64) + Sync);

/// What a run shares with its caller: the progress callback, the cancellation flag, and
/// its claim on the reference tape of the runs it belongs to.
#[derive(Clone, Copy)]
pub(super) struct Context<'a> {
    pub(super) progress: Watcher<'a>,
    pub(super) cancel: &'a AtomicBool,
    pub(super) tape: &'a Claim<'a>,
}

/// Runs `spec` into `recorder`: its plant, and the plant its controller is designed for
/// (the same unless the run has model error), dispatched to their compiled loop.
pub(super) fn run<Rec: RunRecorder>(
    spec: &RunSpec,
    recorder: Rec,
    ctx: Context<'_>,
) -> Result<Ran<Rec>, RunError> {
    match (&spec.plant, spec.nominal_plant()) {
        (PlantSpec::Arm { case, params }, PlantSpec::Arm { params: nom, .. }) => {
            let (arm, nom) = (FlexArm::new(*params)?, FlexArm::new(*nom)?);
            match case {
                Case::Flex => run_arm::<Rec, 4>(spec, &arm, &nom, recorder, ctx),
                Case::Flexdamp => run_arm::<Rec, 3>(spec, &arm, &nom, recorder, ctx),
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
            let unsupported = RunError::Dimensions {
                n: spec.n(),
                rho: spec.rho(),
            };
            if spec.n() > MAX_STATES {
                return Err(unsupported);
            }
            dispatch_rho!(
                spec.rho(),
                Err(unsupported),
                run_model[Rec](spec, &plant, nom.as_ref(), recorder, ctx)
            )
        }
        _ => Err(RunError::NominalMismatch),
    }
}

/// `v` as an array. The spec's lengths are checked against `n` and `ρ` when it is made, and
/// the simulator is chosen by those, so this cannot fail for a spec: it is an error, not a
/// panic, all the same.
pub(super) fn array<const K: usize>(v: &[f64], n: usize, rho: usize) -> Result<[f64; K], RunError> {
    v.try_into().map_err(|_| RunError::Dimensions { n, rho })
}

/// The state `x` of a plant of `n ≤ N` states in the loop's array of `N`, the rest 0
/// ([`ControlAffine::n`]).
pub(super) fn state<const N: usize>(x: &[f64], n: usize, rho: usize) -> Result<[f64; N], RunError> {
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
) -> Result<Ran<Rec>, RunError>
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
) -> Result<Ran<Rec>, RunError>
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
) -> Result<Ran<Rec>, RunError>
where
    P: ControlAffine<N>,
    Q: ControlAffine<N>,
    L: Linearization<N, R>,
    Degree<R>: ObserverOrder<R>,
{
    let law: RunLaw<'_, Q, RunMembership, N, R> = law(spec, nominal, lin)?;
    let law = Sensed::new(law, measured(spec, nominal, lin)?);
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

/// What stands between the plant and the controller of `spec` (its sensors, estimator and
/// drive), or `None` for the exact state and an ideal drive: the sensors on the true plant,
/// the estimator on `nominal` (the plant the controller is designed for) and its normal form
/// `lin`.
fn measured<'a, Q, L, const N: usize, const R: usize>(
    spec: &RunSpec,
    nominal: &'a Q,
    lin: &'a L,
) -> Result<Option<Measured<'a, L, N>>, RunError>
where
    Q: ControlAffine<N>,
    L: Linearization<N, R>,
{
    let s = &spec.sensing;
    if s.is_default() {
        return Ok(None);
    }
    let (n, rho, ts) = (spec.n(), spec.rho(), spec.experiment.ts);
    let sensors = Sensors::new(&s.channels, &spec.plant.text_model(), s.seed)?;
    let estimator = match &s.estimator {
        Estimator::Exact => StateEstimator::Exact,
        Estimator::Difference { omega_f } => {
            StateEstimator::Difference(DifferenceEstimator::new(&s.channels, *omega_f, ts)?)
        }
        Estimator::Ekf {
            input_sd,
            disturbance_sd,
            param_rel,
            params: estimated,
            state_sd,
            p0,
        } => {
            let functions = ChannelFunctions::new(&s.channels, &spec.nominal_plant().text_model())?;
            let settings = EkfSettings {
                x0: state::<N>(&spec.experiment.x0, n, rho)?,
                p0_sd: state::<N>(p0, n, rho)?,
                input_sd: *input_sd,
                disturbance_sd: *disturbance_sd,
                param_rel: *param_rel,
                state_sd: state::<N>(state_sd, n, rho)?,
                ts,
                substeps: spec.experiment.substeps,
            };
            let text = spec.nominal_plant().text_model();
            StateEstimator::Model(if estimated.is_empty() {
                let params = (*param_rel > 0.0)
                    .then(|| ParamModel::new(&text, None))
                    .transpose()?;
                kalman(nominal, functions, &s.channels, params, &settings, rho)?
            } else {
                joint(
                    JointModel::new(&text, estimated)?,
                    functions,
                    &s.channels,
                    &settings,
                )?
            })
        }
        Estimator::HighGain {
            epsilon,
            bounds,
            channel,
        } => {
            let settings = HighGainSettings {
                epsilon: *epsilon,
                bounds: array::<R>(bounds, n, rho)?,
                channel: *channel,
                x0: state::<N>(&spec.experiment.x0, n, rho)?,
                ts,
            };
            StateEstimator::Model(Box::new(HighGainEstimator::new(nominal, lin, &settings)?))
        }
    };
    let measured = Measured::new(lin, sensors, estimator, s.drive()?);
    Ok(Some(if s.predict {
        let mut f = [0.0; MAX_RELATIVE_DEGREE];
        f[..rho].copy_from_slice(&spec.design.f[..rho]);
        measured.ahead(Ahead {
            f,
            reference: spec.reference(),
            substeps: spec.experiment.substeps,
        })
    } else {
        measured
    }))
}

/// The extended Kalman filter of `N` states and the input disturbance: `N + 1` entries, a
/// size stable Rust cannot write from `N`, so chosen here for the loop's two sizes (the arm's
/// 4 states, a text plant's array of [`MAX_STATES`]).
fn kalman<'a, Q: ControlAffine<N>, const N: usize>(
    nominal: &'a Q,
    functions: ChannelFunctions,
    channels: &[Channel],
    params: Option<ParamModel>,
    settings: &EkfSettings<N>,
    rho: usize,
) -> Result<Box<dyn Estimate<N> + 'a>, RunError> {
    Ok(match N {
        4 => Box::new(Ekf::<&Q, N, 5>::new(
            nominal, functions, channels, params, settings,
        )?),
        MAX_STATES => Box::new(Ekf::<&Q, N, { MAX_STATES + 1 }>::new(
            nominal, functions, channels, params, settings,
        )?),
        n => return Err(RunError::Dimensions { n, rho }),
    })
}

/// The joint Kalman filter of `[x; θ]` ([`JointModel`]) for a plant of `N` states (in an
/// array of `N`), of a size chosen here: a joint state of at most 7 entries (the arm and the
/// three parameters of its link), 9 (the arm and its five uncertain parameters) or
/// [`MAX_JOINT_STATES`]; the entries past the plant's and the parameters stay 0 (inert).
/// The estimated parameters start at their nominal values with standard deviation
/// `param_rel · |θ̄|` (so a parameter of nominal 0, the undamped arm's `b`, stays 0), and
/// are constants of the model (no process noise).
fn joint<'a, const N: usize>(
    model: JointModel,
    functions: ChannelFunctions,
    channels: &[Channel],
    s: &EkfSettings<N>,
) -> Result<Box<dyn Estimate<N> + 'a>, RunError> {
    fn filter<'a, const N: usize, const K: usize, const E: usize>(
        model: JointModel,
        functions: ChannelFunctions,
        channels: &[Channel],
        s: &EkfSettings<N>,
    ) -> Result<Box<dyn Estimate<N> + 'a>, RunError> {
        let n = model.plant_states();
        let (mut x0, mut p0_sd, mut state_sd) = ([0.0; K], [0.0; K], [0.0; K]);
        x0[..n].copy_from_slice(&s.x0[..n]);
        p0_sd[..n].copy_from_slice(&s.p0_sd[..n]);
        state_sd[..n].copy_from_slice(&s.state_sd[..n]);
        for (j, &theta) in model.nominal().iter().enumerate() {
            x0[n + j] = theta;
            p0_sd[n + j] = s.param_rel * theta.abs();
        }
        let settings = EkfSettings {
            x0,
            p0_sd,
            state_sd,
            input_sd: s.input_sd,
            disturbance_sd: s.disturbance_sd,
            param_rel: 0.0,
            ts: s.ts,
            substeps: s.substeps,
        };
        let ekf = Ekf::<_, K, E>::new(model, functions, channels, None, &settings)?;
        Ok(Box::new(Joint::<_, K>::new(ekf, n)))
    }
    let size = model.plant_states() + model.nominal().len();
    if size <= 7 {
        filter::<N, 7, 8>(model, functions, channels, s)
    } else if size <= 9 {
        filter::<N, 9, 10>(model, functions, channels, s)
    } else if size <= MAX_JOINT_STATES {
        filter::<N, MAX_JOINT_STATES, { MAX_JOINT_STATES + 1 }>(model, functions, channels, s)
    } else {
        Err(SensingError::JointTooLarge(size).into())
    }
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
