//! The sampled-data closed-loop simulator: zero-order hold at the control period `T_s`,
//! classical RK4 (with optional sub-steps) for the plant and the reference model between
//! control instants, in the exact order of SCENARIO.md:
//!
//! ```text
//! at t_k = k T_s, k = 0..N:
//!   1. ξ_k = T(x_k), z̃_k = ξ_k − z_m,k
//!   2. r_k = −F ξ_k + r_d(t_k)
//!   3. w_k = (r_k − β(x_k)) / α(x_k)
//!   4. X_k = X(w_k)
//!   5. v_k = w_k + d̂_kᵀX_k          (compensated; otherwise v_k = w_k)
//!   6. u_k = N(v_k)                  (deadzone; otherwise u_k = v_k)
//!   7. d̂_{k+1} from d̂_k, X_k, z̃_k    (adaptive; otherwise held)
//!   8. RK4 of s = [x; z_m] over [t_k, t_{k+1}] with u_k held and r_d at the stage times
//! ```
//!
//! The plant and the reference model are integrated by separate RK4 steps: their equations
//! are decoupled (the model sees only `r_d`), so this is the same arithmetic as one step of
//! the stacked state.

use deadzone_core::{
    rk4::rk4_step, Controller, Deadzone, Measurement, Membership, ReferenceModel, Step,
};

use crate::plant::{ControlAffine, Linearization};
use crate::trajectory::Trajectory;

/// The actuator between the command `v` and the plant input `u`.
pub trait Actuator {
    /// `u` for the command `v`; `step` gives the controller's other signals of this period.
    fn apply(&self, v: f64, step: &Step<f64>) -> f64;
}

/// An ideal actuator, `u = v`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Linear;

impl Actuator for Linear {
    #[inline]
    fn apply(&self, v: f64, _step: &Step<f64>) -> f64 {
        v
    }
}

impl Actuator for Deadzone<f64> {
    #[inline]
    fn apply(&self, v: f64, _step: &Step<f64>) -> f64 {
        Deadzone::apply(self, v)
    }
}

/// The reference input `r_d(t)` of the reference model (32). It must be a function of `t`
/// alone: [`simulate`] evaluates it once per distinct time and reuses the value.
pub trait Reference {
    /// `r_d(t)`.
    fn r_d(&self, t: f64) -> f64;
}

/// `r_d(t) = amp · sin(ω t) + bias`, computed exactly in that form (`bias = F₀ · offset`
/// holds `z_m1` around an operating point; it is 0 in the paper's scenarios).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sine {
    /// Amplitude of `r_d` (units of `ξ_ρ`'s derivative; `z_m1` has amplitude `amp/F₀` at low
    /// frequency).
    pub amp: f64,
    /// Angular frequency `ω = 2π/period` \[rad/s\].
    pub omega: f64,
    /// Constant part of `r_d`.
    pub bias: f64,
}

impl Reference for Sine {
    #[inline]
    fn r_d(&self, t: f64) -> f64 {
        self.amp * (self.omega * t).sin() + self.bias
    }
}

/// Sampling, horizon and safety limits of one simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Control period `T_s` \[s\].
    pub ts: f64,
    /// Number of control periods `N` (the run has `N + 1` control instants).
    pub steps: usize,
    /// RK4 sub-steps per control period (`h = T_s / substeps`).
    pub substeps: usize,
    /// A state component beyond `±state_bound` stops the run as diverged.
    pub state_bound: f64,
    /// The run stops when `α(x_k)` changes sign or `|α(x_k)| < alpha_ratio_min · |α(x_0)|`
    /// (the linearizing law `w = (r − β)/α` passes through a singularity there); 0 keeps only
    /// the sign test.
    pub alpha_ratio_min: f64,
}

impl Default for SimConfig {
    /// `T_s` = 1 ms, one RK4 step a period, 0 periods, bound 1e6, `α` ratio 1e-3.
    fn default() -> Self {
        Self {
            ts: 1e-3,
            steps: 0,
            substeps: 1,
            state_bound: 1e6,
            alpha_ratio_min: DEFAULT_ALPHA_RATIO_MIN,
        }
    }
}

/// The default of [`SimConfig::alpha_ratio_min`]: a run stops when `|α|` falls below a
/// thousandth of `|α(x_0)|` (along their runs the shipped plants stay above 0.85).
pub const DEFAULT_ALPHA_RATIO_MIN: f64 = 1e-3;

/// The Lyapunov function `V = ½(z̃ᵀPz̃ + d̃ᵀΓ⁻¹d̃)` (36), with `d̃ = d − d̂`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LyapunovFunction<const R: usize> {
    /// `P`.
    pub p: [[f64; R]; R],
    /// The diagonal of `Γ`.
    pub gamma: [f64; 2],
    /// The true widths `d` (zero where there is no deadzone).
    pub d: [f64; 2],
}

impl<const R: usize> LyapunovFunction<R> {
    /// `V` for the `P` of a design (see [`crate::design::LinearDesign`]).
    ///
    /// # Panics
    /// If `p` is not `R × R`.
    pub fn from_matrix(p: &nalgebra::DMatrix<f64>, gamma: [f64; 2], d: [f64; 2]) -> Self {
        assert_eq!(p.shape(), (R, R), "P must be {R} x {R}");
        Self {
            p: core::array::from_fn(|i| core::array::from_fn(|j| p[(i, j)])),
            gamma,
            d,
        }
    }

    /// `V(z̃, d̂)`.
    #[inline]
    pub fn value(&self, ztilde: &[f64; R], dhat: &[f64; 2]) -> f64 {
        let mut quad = 0.0;
        for i in 0..R {
            let mut row = 0.0;
            for j in 0..R {
                row += self.p[i][j] * ztilde[j];
            }
            quad += ztilde[i] * row;
        }
        let mut par = 0.0;
        for i in 0..2 {
            let dt = self.d[i] - dhat[i];
            par += dt * dt / self.gamma[i];
        }
        0.5 * (quad + par)
    }
}

/// Everything one closed-loop run needs.
#[derive(Debug, Clone)]
pub struct ClosedLoop<'a, P, L, A, Rf, M, const N: usize, const R: usize> {
    /// The plant `ẋ = f(x) + g(x)u`.
    pub plant: &'a P,
    /// Its normal form `ξ = T(x)`, `α`, `β`.
    pub linearization: &'a L,
    /// The actuator `u = A(v)`.
    pub actuator: &'a A,
    /// The reference input `r_d(t)`.
    pub reference: &'a Rf,
    /// The controller, in its initial state.
    pub controller: Controller<f64, R, M>,
    /// The Lyapunov function recorded along the run.
    pub lyapunov: LyapunovFunction<R>,
    /// `x(0)`.
    pub x0: [f64; N],
    /// `z_m(0)`.
    pub zm0: [f64; R],
    /// Sampling and limits.
    pub config: SimConfig,
}

impl<'a, P, L, A, Rf, M, const N: usize, const R: usize> ClosedLoop<'a, P, L, A, Rf, M, N, R> {
    /// The same loop with another actuator.
    pub fn with_actuator<A2>(self, actuator: &'a A2) -> ClosedLoop<'a, P, L, A2, Rf, M, N, R> {
        ClosedLoop {
            plant: self.plant,
            linearization: self.linearization,
            actuator,
            reference: self.reference,
            controller: self.controller,
            lyapunov: self.lyapunov,
            x0: self.x0,
            zm0: self.zm0,
            config: self.config,
        }
    }
}

/// A component of the simulated state: of the plant or of the reference model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Component {
    /// Plant state `x_i` (index from 0).
    State(usize),
    /// Reference-model state `z_m,i` (index from 0).
    Model(usize),
}

impl Component {
    /// Its name: the plant state's from `states` (`x{i+1}` past them), or `zm{i+1}`.
    pub fn name(self, signals: &crate::signals::Signals) -> String {
        match self {
            Component::State(i) => signals.state_name(i),
            Component::Model(i) => format!("zm{}", i + 1),
        }
    }
}

impl core::fmt::Display for Component {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Component::State(i) => write!(f, "x{}", i + 1),
            Component::Model(i) => write!(f, "zm{}", i + 1),
        }
    }
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Failure {
    /// The controller could not take a step (singular `α`, non-finite `w`).
    #[error("controller: {0}")]
    Controller(#[from] deadzone_core::Error),
    /// A state component became NaN or infinite.
    #[error("{component} = {value} is not finite")]
    NonFinite {
        /// Which component.
        component: Component,
        /// Its value.
        value: f64,
    },
    /// A state component left `±state_bound`.
    #[error("|{component}| = {value:e} exceeds the bound {bound:e}")]
    Diverged {
        /// Which component.
        component: Component,
        /// Its value.
        value: f64,
        /// The bound.
        bound: f64,
    },
    /// `α(x)` changed sign: the linearizing law crossed a singular surface `α = 0`.
    #[error(
        "alpha changed sign: alpha = {} against alpha(x0) = {} (the linearizing law w = (r - beta)/alpha is singular between them)",
        crate::format::number(*alpha), crate::format::number(*alpha0)
    )]
    AlphaSignChange {
        /// `α(x_k)`.
        alpha: f64,
        /// `α(x_0)`.
        alpha0: f64,
    },
    /// `|α(x)|` fell below `alpha_ratio_min · |α(x_0)|`.
    #[error(
        "|alpha| = {} fell below {} |alpha(x0)| = {} (design.alpha_ratio_min): the linearizing law is near-singular",
        crate::format::number(alpha.abs()), crate::format::number(*ratio_min),
        crate::format::number(ratio_min * alpha0.abs())
    )]
    AlphaSmall {
        /// `α(x_k)`.
        alpha: f64,
        /// `α(x_0)`.
        alpha0: f64,
        /// The ratio that was crossed.
        ratio_min: f64,
    },
}

impl Failure {
    /// The failure in words, with states named as in `signals`.
    pub fn describe(&self, signals: &crate::signals::Signals) -> String {
        use crate::format::number;
        match self {
            Failure::NonFinite { component, value } => {
                format!("{} = {value} is not finite", component.name(signals))
            }
            Failure::Diverged {
                component,
                value,
                bound,
            } => format!(
                "|{}| = {} exceeds the bound {} (sim.state_bound)",
                component.name(signals),
                number(*value),
                number(*bound)
            ),
            other => other.to_string(),
        }
    }
}

/// A run that stopped early: when, where, why, and all it computed before.
#[derive(Debug, Clone, thiserror::Error)]
#[error("simulation stopped at t = {} s (control step {step}): {failure}; x = {x:?}", crate::format::time(*t))]
pub struct SimError {
    /// The control step `k` at which it stopped.
    pub step: usize,
    /// `t_k` \[s\].
    pub t: f64,
    /// The state at `t_k`.
    pub x: Vec<f64>,
    /// Why.
    pub failure: Failure,
    /// The rows `0..k` recorded before the failure.
    pub partial: Box<Trajectory>,
}

impl SimError {
    /// When, why and where, with the states named and in the units of `signals`.
    pub fn describe(&self, signals: &crate::signals::Signals) -> String {
        format!(
            "simulation stopped at t = {} s (control step {}): {}; x = {}",
            crate::format::time(self.t),
            self.step,
            self.failure.describe(signals),
            signals.describe_state(&self.x)
        )
    }
}

/// How many control steps pass between two progress reports.
pub const PROGRESS_EVERY: usize = 1 << 14;

/// Runs the closed loop over `N` control periods and records every control instant.
///
/// `progress` is called with the number of control steps done since its last call, about
/// every [`PROGRESS_EVERY`] steps and once at the end.
pub fn simulate<P, L, A, Rf, M, const N: usize, const R: usize>(
    lp: ClosedLoop<'_, P, L, A, Rf, M, N, R>,
    progress: &dyn Fn(u64),
) -> Result<Trajectory, SimError>
where
    P: ControlAffine<N>,
    L: Linearization<N, R>,
    A: Actuator,
    Rf: Reference,
    M: Membership<f64>,
{
    simulate_into(lp, Trajectory::default(), progress)
}

/// As [`simulate`], recording into `buffer` (cleared first): a buffer kept from an earlier
/// run of the same length is reused without allocating or touching fresh memory, which is
/// what studies of many runs do.
pub fn simulate_into<P, L, A, Rf, M, const N: usize, const R: usize>(
    lp: ClosedLoop<'_, P, L, A, Rf, M, N, R>,
    buffer: Trajectory,
    progress: &dyn Fn(u64),
) -> Result<Trajectory, SimError>
where
    P: ControlAffine<N>,
    L: Linearization<N, R>,
    A: Actuator,
    Rf: Reference,
    M: Membership<f64>,
{
    let ClosedLoop {
        plant,
        linearization,
        actuator,
        reference,
        mut controller,
        lyapunov,
        x0,
        zm0,
        config,
    } = lp;
    let model = ReferenceModel::new(*controller.gains()).expect("controller gains are finite");
    let ts = config.ts;
    let substeps = config.substeps.max(1);
    let h = ts / substeps as f64;
    let mut traj = buffer.reset(N, R, ts, config.steps + 1);
    let mut x = x0;
    let mut zm = zm0;
    let mut since_report = 0usize;
    // r_d is evaluated once per distinct time: the measurement at t_k is RK4's first stage,
    // the two mid stages share t + h/2, and the last stage is usually bit-equal to t_{k+1}.
    let r_d = LastValue::new(reference);
    // α's sign and size at x_0: the guard against a singular linearizing law along the run.
    // (An unusable α(x_0) disarms it; the controller then refuses the first step itself.)
    let alpha0 = linearization.normal_form(&x).alpha;
    let (alpha_sign, alpha_floor) = if alpha0.is_finite() && alpha0 != 0.0 {
        (alpha0.signum(), config.alpha_ratio_min * alpha0.abs())
    } else {
        (1.0, f64::NEG_INFINITY)
    };
    for k in 0..=config.steps {
        let t = k as f64 * ts;
        let nf = linearization.normal_form(&x);
        // One comparison covers both: a sign change makes the product negative. A NaN α fails
        // it too and is left to the controller, which names it.
        if nf.alpha * alpha_sign <= alpha_floor && nf.alpha.is_finite() {
            let failure = alpha_failure(nf.alpha, alpha0, config.alpha_ratio_min);
            return Err(fail(traj, k, t, &x, failure, progress, since_report));
        }
        let m = Measurement {
            xi: nf.xi,
            zm,
            alpha: nf.alpha,
            beta: nf.beta,
            r_d: r_d.at(t),
        };
        let step = match controller.step(&m, ts) {
            Ok(s) => s,
            Err(e) => {
                return Err(fail(
                    traj,
                    k,
                    t,
                    &x,
                    Failure::Controller(e),
                    progress,
                    since_report,
                ))
            }
        };
        let u = actuator.apply(step.v, &step);
        let ztilde: [f64; R] = core::array::from_fn(|i| nf.xi[i] - zm[i]);
        let v_lyap = lyapunov.value(&ztilde, &step.dhat);
        traj.push(t, &x, plant.h(&x), zm[0], &step, u, &ztilde, v_lyap);
        if k == config.steps {
            break;
        }
        // 8. hold u over [t_k, t_{k+1}]
        for j in 0..substeps {
            let tj = t + j as f64 * h;
            x = rk4_step(|_, x| plant.dynamics(x, u), tj, &x, h);
            zm = model.rk4_step(&zm, tj, h, |t| r_d.at(t));
        }
        if !(within(&x, config.state_bound) && within(&zm, config.state_bound)) {
            if let Some(failure) = check(&x, Component::State, config.state_bound)
                .or_else(|| check(&zm, Component::Model, config.state_bound))
            {
                let t1 = (k + 1) as f64 * ts;
                return Err(fail(traj, k + 1, t1, &x, failure, progress, since_report));
            }
        }
        since_report += 1;
        if since_report == PROGRESS_EVERY {
            progress(since_report as u64);
            since_report = 0;
        }
    }
    progress(since_report as u64);
    Ok(traj)
}

/// `r_d` with the value at the last time asked for kept: asking again for the same time (bit
/// for bit) returns it without evaluating `r_d`, so the results are those of evaluating it
/// every time (`r_d` is a function of `t`).
struct LastValue<'a, Rf> {
    reference: &'a Rf,
    last: core::cell::Cell<(f64, f64)>,
}

impl<'a, Rf: Reference> LastValue<'a, Rf> {
    fn new(reference: &'a Rf) -> Self {
        Self {
            reference,
            last: core::cell::Cell::new((f64::NAN, f64::NAN)),
        }
    }

    #[inline(always)]
    fn at(&self, t: f64) -> f64 {
        let (tl, rl) = self.last.get();
        if t == tl {
            rl
        } else {
            let r = self.reference.r_d(t);
            self.last.set((t, r));
            r
        }
    }
}

/// Whether every component is finite and within `±bound` (the fast path of [`check`]; a NaN
/// fails the comparison).
#[inline(always)]
fn within<const K: usize>(s: &[f64; K], bound: f64) -> bool {
    let mut ok = true;
    for &v in s {
        ok &= v.abs() <= bound && v.abs() < f64::INFINITY;
    }
    ok
}

#[cold]
#[inline(never)]
fn check<const K: usize>(
    s: &[f64; K],
    component: fn(usize) -> Component,
    bound: f64,
) -> Option<Failure> {
    for (i, &value) in s.iter().enumerate() {
        if !value.is_finite() {
            return Some(Failure::NonFinite {
                component: component(i),
                value,
            });
        }
        if value.abs() > bound {
            return Some(Failure::Diverged {
                component: component(i),
                value,
                bound,
            });
        }
    }
    None
}

#[cold]
#[inline(never)]
fn alpha_failure(alpha: f64, alpha0: f64, ratio_min: f64) -> Failure {
    if alpha * alpha0.signum() <= 0.0 {
        Failure::AlphaSignChange { alpha, alpha0 }
    } else {
        Failure::AlphaSmall {
            alpha,
            alpha0,
            ratio_min,
        }
    }
}

#[cold]
#[inline(never)]
fn fail(
    traj: Trajectory,
    step: usize,
    t: f64,
    x: &[f64],
    failure: Failure,
    progress: &dyn Fn(u64),
    since_report: usize,
) -> SimError {
    progress(since_report as u64);
    SimError {
        step,
        t,
        x: x.to_vec(),
        failure,
        partial: Box::new(traj),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `V = ½(z̃ᵀPz̃ + d̃ᵀΓ⁻¹d̃)` with `d̃ = d − d̂`, from a design's matrix.
    #[test]
    fn lyapunov_value() {
        let p = nalgebra::DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 1.0, 4.0]);
        let v = LyapunovFunction::<2>::from_matrix(&p, [2.0, 0.5], [0.3, 0.1]);
        // With z̃ = [1, −1]: z̃ᵀPz̃ = 2 − 1 − 1 + 4 = 4; d̃ = [0.2, −0.1].
        let expected = 0.5 * (4.0 + 0.04 / 2.0 + 0.01 / 0.5);
        assert!((v.value(&[1.0, -1.0], &[0.1, 0.2]) - expected).abs() < 1e-15);
    }
}
