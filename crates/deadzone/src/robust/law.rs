//! The robust mode and the ADRC baseline as simulator controllers ([`ControlLaw`]): the
//! core's [`RobustController`] of observer order `ρ + 1`, fed the measured output, the
//! nominal model's `α̂`, `β̂`, and (robust mode) the input-equation regressor (R7) of the
//! nominal plant.

use deadzone_core::{
    Drive, Error, InputRegression, Membership, RobustController, RobustMeasurement, RobustStep,
};

use super::regressor::{InputRegressor, REGRESSORS};
use crate::plant::ControlAffine;
use crate::sim::{Command, ControlLaw, Sample};

/// What a robust or ADRC controller is built from (all in `f64`, the simulator's type).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustConfig<const R: usize> {
    /// Tracking gains `F` (ascending coefficients of `(s + p)^ρ`).
    pub f: [f64; R],
    /// Observer bandwidth `ω_o` \[rad/s\].
    pub omega_o: f64,
    /// Control period `T_s` \[s\].
    pub ts: f64,
    /// Integral gain `k_I ≥ 0`.
    pub k_i: f64,
    /// Identify the widths (robust) or hold them at `d0` (ADRC: `d0 = 0`, no inverse).
    pub identify: bool,
    /// Initial width estimates \[units of `u`\].
    pub d0: [f64; 2],
    /// Projection bounds of `d̂` \[units of `u`\], `> 0`.
    pub d_max: [f64; 2],
    /// Samples with `|v| < margin` are not used by the identifier.
    pub margin: f64,
    /// Prior variances of the regression coefficients `c` (entry 0: `c₀`).
    pub prior_c: [f64; REGRESSORS],
    /// Prior variances of the widths.
    pub prior_d: [f64; 2],
    /// Smallest admissible `|α̂|`.
    pub alpha_min: f64,
    /// The observer's initial `[y, …, y^(ρ−1)]` (`f̂(0) = 0`).
    pub xi0: [f64; R],
    /// The drive the commands go through (its saturation and delay), as the controller
    /// knows it.
    pub drive: Drive<f64>,
}

/// The core controller of one relative degree, whatever its observer order.
pub trait RobustCore<const R: usize>: Clone {
    /// One step of the core (`RobustController::step`).
    fn step(
        &mut self,
        m: &RobustMeasurement<f64, R, REGRESSORS>,
    ) -> Result<RobustStep<f64, R>, Error>;
    /// The current width estimates.
    fn dhat(&self) -> [f64; 2];
}

impl<M: Membership<f64> + Clone, const R: usize, const O: usize> RobustCore<R>
    for RobustController<f64, R, O, REGRESSORS, M>
{
    #[inline]
    fn step(
        &mut self,
        m: &RobustMeasurement<f64, R, REGRESSORS>,
    ) -> Result<RobustStep<f64, R>, Error> {
        RobustController::step(self, m)
    }
    fn dhat(&self) -> [f64; 2] {
        RobustController::dhat(self)
    }
}

/// The relative degree `R` as a type, to name the observer order `R + 1` (a const
/// expression a generic `R` cannot name on stable Rust).
#[derive(Debug, Clone, Copy)]
pub struct Degree<const R: usize>;

/// The core robust controller of relative degree `R` (observer order `R + 1`), for the
/// degrees the simulator supports (1 to 6).
pub trait ObserverOrder<const R: usize> {
    /// The core controller.
    type Core<M: Membership<f64> + Clone>: RobustCore<R>;
    /// Builds it from `cfg` with the precompensator's memberships.
    fn build<M: Membership<f64> + Clone>(
        cfg: &RobustConfig<R>,
        membership: M,
    ) -> Result<Self::Core<M>, Error>;
}

macro_rules! observer_order {
    ($($r:literal => $o:literal),*) => {$(
        impl ObserverOrder<$r> for Degree<$r> {
            type Core<M: Membership<f64> + Clone> = RobustController<f64, $r, $o, REGRESSORS, M>;
            fn build<M: Membership<f64> + Clone>(cfg: &RobustConfig<$r>, membership: M) -> Result<Self::Core<M>, Error> {
                let c0 = core::array::from_fn(|j| if j == 0 { 1.0 } else { 0.0 });
                let id = InputRegression::new(c0, cfg.d0, cfg.d_max)?
                    .covariance(cfg.prior_c, cfg.prior_d)?
                    .margin(cfg.margin)?;
                let mut s0 = [0.0; $o];
                s0[..$r].copy_from_slice(&cfg.xi0);
                RobustController::<f64, $r, $o, REGRESSORS>::builder(cfg.f, cfg.omega_o, cfg.ts, id)
                    .integral(cfg.k_i)
                    .identify(cfg.identify)
                    .observer_start(s0)
                    .alpha_min(cfg.alpha_min)
                    .drive(cfg.drive)
                    .membership(membership)
                    .build()
            }
        }
    )*};
}
observer_order!(1 => 2, 2 => 3, 3 => 4, 4 => 5, 5 => 6, 6 => 7);

/// The robust mode (`identify = true`) or ADRC (`identify = false`, `d0 = 0`) on a plant
/// whose nominal model is `nominal`: at `t_k` the regressor of `[t_{k−1}, t_k)` from the
/// measured states, then the core step with `y = ξ₁` (the nominal `h(x)`), `α̂`, `β̂` of the
/// sample.
#[derive(Debug, Clone)]
pub struct RobustLaw<'a, Q, C, const N: usize, const R: usize> {
    nominal: &'a Q,
    core: C,
    initial: C,
    regressor: Option<InputRegressor<N>>,
}

impl<'a, Q: ControlAffine<N>, C: RobustCore<R>, const N: usize, const R: usize>
    RobustLaw<'a, Q, C, N, R>
{
    /// A law from its core controller; `regressor` is `None` when the widths are not
    /// identified (ADRC), so no regressor is computed.
    pub fn new(nominal: &'a Q, core: C, regressor: Option<InputRegressor<N>>) -> Self {
        Self {
            nominal,
            initial: core.clone(),
            core,
            regressor,
        }
    }

    /// The core controller (after a run: its state at the end).
    pub fn core(&self) -> &C {
        &self.core
    }
}

impl<Q: ControlAffine<N>, C: RobustCore<R>, const N: usize, const R: usize> ControlLaw<N, R>
    for RobustLaw<'_, Q, C, N, R>
{
    type Output = Command;
    type Error = Error;

    #[inline]
    fn step(&mut self, s: &Sample<'_, N, R>) -> Result<Command, Error> {
        let phi_prev = match &mut self.regressor {
            Some(r) => r.observe(self.nominal, s.x, s.ts, s.k)?,
            None => [0.0; REGRESSORS],
        };
        let m = RobustMeasurement {
            y: s.xi[0],
            alpha: s.alpha,
            beta: s.beta,
            zm: s.zm,
            r_d: s.r_d,
            phi_prev,
        };
        let st = self.core.step(&m)?;
        Ok(Command {
            v: st.v,
            w: st.w,
            dhat: st.dhat,
        })
    }

    fn reset(&mut self) {
        self.core = self.initial.clone();
        if let Some(r) = &mut self.regressor {
            r.reset();
        }
    }
}
