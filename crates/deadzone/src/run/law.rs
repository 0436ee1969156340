//! The controller of a run, chosen at run time from its condition: the paper's adaptive fuzzy
//! compensator or one of the robust family (robust mode, ADRC, PID), behind one type
//! ([`RunLaw`]) with one membership type ([`RunMembership`]), so that the simulator is
//! compiled once per plant and recorder.

use deadzone_core::{Controller, Crisp, Membership, Tanh};

use super::closed_loop::{array, state};
use super::RunError;
use crate::plant::{ControlAffine, Linearization};
use crate::robust::{Degree, InputRegressor, ObserverOrder, PidLaw, RobustLaw};
use crate::scenario::{Condition, MembershipKind, RunSpec};
use crate::sim::{Command, ControlLaw, Sample};

/// The controller of `spec`'s condition: the paper's, or one of the robust family on the
/// normal form `lin` of the plant `nominal` it is designed for.
pub(super) fn law<'a, Q, L, const N: usize, const R: usize>(
    spec: &RunSpec,
    nominal: &'a Q,
    lin: &L,
) -> Result<RunLaw<'a, Q, RunMembership, N, R>, RunError>
where
    Q: ControlAffine<N>,
    L: Linearization<N, R>,
    Degree<R>: ObserverOrder<R>,
{
    let membership = match spec.design.compensator.membership {
        MembershipKind::Crisp => RunMembership::Crisp(Crisp),
        MembershipKind::Tanh => RunMembership::Tanh(Tanh::new(spec.design.compensator.epsilon)?),
    };
    if spec.condition.is_robust_family() {
        robust_family::<Q, L, _, N, R>(spec, nominal, lin, membership)
    } else {
        paper_law::<Q, _, N, R>(spec, membership)
    }
}

/// The membership of a run, chosen at run time: one type for both, so the simulator is
/// compiled once per plant dimension, recorder and controller instead of once per membership
/// as well. The same values as the membership itself.
#[derive(Debug, Clone, Copy)]
pub(super) enum RunMembership {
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

/// The paper's controller for `spec`'s condition (`nodz`, `dz`, `dzcomp`, with any compensator).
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
    let sens = rd.sensitivity(spec.nominal_plant())?;
    let xi0 = lin.normal_form(&x0).xi;
    let mut cfg = rd.config(f, exp.ts, spec.dhat0(), design.alpha_min, xi0, &sens);
    cfg.drive = spec.sensing.law_drive()?;
    let core = <Degree<R> as ObserverOrder<R>>::build(&cfg, membership)?;
    let regressor = rd.identify.then(|| InputRegressor::new(sens));
    Ok(RunLaw::Robust(RobustLaw::new(nominal, core, regressor)))
}

/// The controller of a run, chosen at run time: one type for the paper's controller and the
/// baselines, so that the simulator is compiled once per plant and recorder instead of once
/// per controller as well. Each step is that controller's step, the same values.
pub(super) enum RunLaw<'a, Q, M, const N: usize, const R: usize>
where
    M: Membership<f64> + Clone,
    Degree<R>: ObserverOrder<R>,
{
    /// The paper's adaptive fuzzy compensator (conditions `nodz`, `dz` and `dzcomp`, with any compensator).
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
