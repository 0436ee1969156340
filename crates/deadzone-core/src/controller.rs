//! The discrete controller: one step per control period, composing the tracking law, the
//! feedback-linearizing command, the fuzzy precompensator and the width estimator (Fig. 2).

use num_traits::Float;

use crate::{
    dot, linearizing_input, norm, tracking_input, Crisp, Error, FuzzyCompensator, Membership,
    WidthEstimator,
};

/// How the controller compensates the deadzone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode<T> {
    /// No compensation: `v = w`, `d̂` is neither used nor updated.
    Off,
    /// A fixed inverse: `v = w + d̂ᵀX(w)` with `d̂` held at its initial value.
    Fixed,
    /// The adaptive fuzzy compensator: `v = w + d̂ᵀX(w)` and `d̂` tuned by the estimator.
    Adaptive(WidthEstimator<T>),
}

/// What the controller reads at a control instant `t_k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement<T, const R: usize> {
    /// Normal-form coordinates `ξ = T(x) = [h, L_f h, …, L_f^{R−1} h]` of the plant.
    pub xi: [T; R],
    /// Reference-model state `z_m`.
    pub zm: [T; R],
    /// `α(x) = L_g L_f^{R−1} h(x)`.
    pub alpha: T,
    /// `β(x) = L_f^R h(x)`.
    pub beta: T,
    /// Reference input `r_d(t_k)`.
    pub r_d: T,
}

/// What one controller step computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step<T> {
    /// The linear command `r = −Fξ + r_d`, eq. (31).
    pub r: T,
    /// The linearizing command `w = (r − β)/α`, eq. (27).
    pub w: T,
    /// The basis `X(w)`, eq. (19).
    pub basis: [T; 2],
    /// The rule base's output `w_F = d̂ᵀX(w)` (0 with [`Mode::Off`]).
    pub w_f: T,
    /// The actuator command `v = w + w_F`, eq. (21).
    pub v: T,
    /// The filtered tracking error `σ = z̃ᵀPb`.
    pub sigma: T,
    /// `‖z̃‖`, with `z̃ = ξ − z_m`.
    pub ztilde_norm: T,
    /// The width estimates `d̂_k` used in this step (before the update).
    pub dhat: [T; 2],
}

/// The adaptive fuzzy deadzone compensator with feedback linearization, as one discrete
/// step per control period `T_s` (docs/scenario.md steps 2–7):
///
/// ```text
/// r_k = −F ξ_k + r_d(t_k)              (31)
/// w_k = (r_k − β(x_k)) / α(x_k)        (27)
/// v_k = w_k + d̂_kᵀ X(w_k)              (21)
/// z̃_k = ξ_k − z_m,k,   σ_k = z̃_kᵀ Pb
/// d̂_{k+1} = d̂_k + T_s(−α Γ X(w_k) σ_k − Γ k_e ‖z̃_k‖ d̂_k)   (34), docs/errata.md E6
/// ```
///
/// ```
/// use deadzone_core::{Controller, Measurement, Mode};
/// let mut ctl = Controller::<f32, 2>::builder([4.0, 4.0], [2.0, 1.0])
///     .mode(Mode::Fixed)
///     .dhat0([0.1, 0.2])
///     .build()
///     .unwrap();
/// let m = Measurement { xi: [0.0, 0.0], zm: [0.0, 0.0], alpha: 2.0, beta: -1.0, r_d: 1.0 };
/// let s = ctl.step(&m, 1e-3).unwrap();
/// assert_eq!((s.w, s.v), (1.0, 1.1));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controller<T, const R: usize, M = Crisp> {
    f: [T; R],
    pb: [T; R],
    compensator: FuzzyCompensator<M>,
    mode: Mode<T>,
    dhat: [T; 2],
    dhat0: [T; 2],
    alpha_min: T,
}

/// Builder of a [`Controller`]; see [`Controller::builder`].
#[derive(Debug, Clone, Copy)]
pub struct ControllerBuilder<T, const R: usize, M> {
    f: [T; R],
    pb: [T; R],
    membership: M,
    mode: Mode<T>,
    dhat0: [T; 2],
    alpha_min: T,
}

impl<T: Float, const R: usize> Controller<T, R, Crisp> {
    /// Starts a controller with tracking gains `F` (ascending coefficients of the closed-loop
    /// polynomial) and `Pb` (the last column of the Lyapunov matrix `P`). Defaults: crisp
    /// memberships, [`Mode::Off`], `d̂(0) = 0`, `α_min = ε` of `T`.
    pub fn builder(f: [T; R], pb: [T; R]) -> ControllerBuilder<T, R, Crisp> {
        ControllerBuilder {
            f,
            pb,
            membership: Crisp,
            mode: Mode::Off,
            dhat0: [T::zero(); 2],
            alpha_min: T::epsilon(),
        }
    }
}

impl<T: Float, const R: usize, M> ControllerBuilder<T, R, M> {
    /// The membership functions of the precompensator.
    pub fn membership<M2: Membership<T>>(self, membership: M2) -> ControllerBuilder<T, R, M2> {
        ControllerBuilder {
            f: self.f,
            pb: self.pb,
            membership,
            mode: self.mode,
            dhat0: self.dhat0,
            alpha_min: self.alpha_min,
        }
    }

    /// The compensation mode.
    pub fn mode(mut self, mode: Mode<T>) -> Self {
        self.mode = mode;
        self
    }

    /// The initial width estimates `d̂(0) = [d̂₊, d̂₋]` (units of the actuator command).
    pub fn dhat0(mut self, dhat0: [T; 2]) -> Self {
        self.dhat0 = dhat0;
        self
    }

    /// The smallest admissible `|α(x)|`; below it a step fails with [`Error::SingularAlpha`].
    pub fn alpha_min(mut self, alpha_min: T) -> Self {
        self.alpha_min = alpha_min;
        self
    }

    /// Checks the parameters and builds the controller.
    pub fn build(self) -> Result<Controller<T, R, M>, Error> {
        let finite = |field, v: &[T]| {
            v.iter().try_for_each(|x| {
                if x.is_finite() {
                    Ok(())
                } else {
                    Err(Error::InvalidParameter {
                        field,
                        expected: "finite",
                        value: crate::to_f64(*x),
                    })
                }
            })
        };
        finite("F", &self.f)?;
        finite("Pb", &self.pb)?;
        finite("dhat0", &self.dhat0)?;
        // Every coefficient of a Hurwitz s^ρ + F_{ρ−1} s^{ρ−1} + … + F_0 is positive (the
        // tracking error's dynamics (A − bF) are stable only then): gains left at 0 are refused.
        if let Some(&f) = self.f.iter().find(|f| **f <= T::zero()) {
            return Err(Error::InvalidParameter {
                field: "F",
                expected:
                    "> 0 (every coefficient of a stable s^rho + F[rho-1] s^(rho-1) + ... + F[0])",
                value: crate::to_f64(f),
            });
        }
        check_widths("dhat0", self.dhat0, bounds(&self.mode))?;
        Error::check_positive("alpha_min", self.alpha_min, true)?;
        Ok(Controller {
            f: self.f,
            pb: self.pb,
            compensator: FuzzyCompensator::new(self.membership),
            mode: self.mode,
            dhat: self.dhat0,
            dhat0: self.dhat0,
            alpha_min: self.alpha_min,
        })
    }
}

/// The projection bounds of `mode`'s estimator, if it has them.
pub(crate) fn bounds<T: Float>(mode: &Mode<T>) -> Option<[T; 2]> {
    match mode {
        Mode::Adaptive(est) => est.bounds(),
        Mode::Off | Mode::Fixed => None,
    }
}

/// Width estimates `d` are `≥ 0` and within `bounds` (`[0, d_max]`) where there are bounds.
pub(crate) fn check_widths<T: Float>(
    field: &'static str,
    d: [T; 2],
    bounds: Option<[T; 2]>,
) -> Result<(), Error> {
    for (i, &v) in d.iter().enumerate() {
        let expected = if v < T::zero() {
            ">= 0 (a width)"
        } else if bounds.is_some_and(|m| v > m[i]) {
            "<= d_max (the estimator's bounds)"
        } else {
            continue;
        };
        return Err(Error::InvalidParameter {
            field,
            expected,
            value: crate::to_f64(v),
        });
    }
    Ok(())
}

impl<T: Float, const R: usize, M: Membership<T>> Controller<T, R, M> {
    /// One control step at `t_k` with period `ts` seconds: returns `w_k`, `v_k` and the
    /// `d̂_k` used, and advances the estimates to `d̂_{k+1}` (in [`Mode::Adaptive`]).
    ///
    /// Every input is validated, and on an error the controller is left exactly as it was
    /// (bit for bit: `d̂`, mode, gains), so the caller may output a safe command and carry on
    /// with the next sample. The checks, in the order in which the error is chosen:
    ///
    /// 1. [`Error::NonFinite`] when a measurement is NaN or `±∞`, naming the first one in the
    ///    order `xi[i]`, `zm[i]` (with the component `i`), `alpha`, `beta`, `r_d`;
    /// 2. [`Error::InvalidParameter`] (`field: "ts"`) when `ts` is not finite and `> 0`;
    /// 3. [`Error::SingularAlpha`] when `|α| < α_min`;
    /// 4. [`Error::Overflow`] when finite inputs give a non-finite `w`, `v`, `σ`, `‖z̃‖`,
    ///    `X(w)` or (adaptive) `d̂_{k+1}` (checked before the projection onto the bounds).
    ///
    /// So a step that returns `Ok` has every field of its [`Step`] finite, and the new
    /// `d̂` too. The checks add no rounding: a step that succeeds computes exactly what the
    /// equations of [`Controller`] say, in the same order as without them
    /// (`tests/arithmetic_pin.rs`).
    ///
    /// How it stays cheap: a NaN or `±∞` propagates through every product and sum (even
    /// `0·∞` is NaN), so instead of testing each input the step tests, branch-free and in
    /// one comparison, the few computed signals that every input reaches: in
    /// [`Mode::Adaptive`] `v` (reached by `ξ`, `β`, `r_d`, `X(w)` through `w` and `d̂ᵀX`) and
    /// the unprojected `d̂_{k+1}` (reached by `ξ`, `z_m` through `σ` and `‖z̃‖`, by `α`, `T_s`
    /// and `X(w)`); with [`Mode::Fixed`] `v`, `σ`, `‖z̃‖`, `α` and `T_s` (which the outputs
    /// do not reach: `α = ∞` gives `w = 0`); with [`Mode::Off`] those and `X(w)`. Overflow
    /// shows in the same signals. Only when the test fails does a `#[cold]` function look
    /// for the culprit, in the order above. `tests/step_validation.rs` feeds NaN and `±∞`
    /// to every input in every mode, and random mixtures of finite, huge and non-finite
    /// values, to hold this argument to account.
    #[inline(always)]
    pub fn step(&mut self, m: &Measurement<T, R>, ts: T) -> Result<Step<T>, Error> {
        let s = self.outputs(m);
        let ranges = (ts > T::zero()) & (m.alpha.abs() >= self.alpha_min);
        // Which computed signals are enough to test depends on the mode (see above).
        match &self.mode {
            Mode::Adaptive(est) => {
                let next = est.euler(s.dhat, s.basis, s.sigma, s.ztilde_norm, m.alpha, ts);
                if !(ranges & crate::all_finite([s.v, next[0], next[1]])) {
                    return Err(self.step_error(m, ts));
                }
                self.dhat = est.project(next);
            }
            Mode::Fixed => {
                if !(ranges & crate::all_finite([m.alpha, ts, s.v, s.sigma, s.ztilde_norm])) {
                    return Err(self.step_error(m, ts));
                }
            }
            Mode::Off => {
                let [b0, b1] = s.basis;
                if !(ranges & crate::all_finite([m.alpha, ts, s.v, s.sigma, s.ztilde_norm, b0, b1]))
                {
                    return Err(self.step_error(m, ts));
                }
            }
        }
        Ok(s)
    }

    /// The outputs of a step, unchecked (no update of `d̂`).
    #[inline(always)]
    fn outputs(&self, m: &Measurement<T, R>) -> Step<T> {
        let r = tracking_input(&self.f, &m.xi, m.r_d);
        let w = linearizing_input(r, m.alpha, m.beta);
        let dhat = self.dhat;
        let (basis, w_f, v) = match self.mode {
            Mode::Off => (self.compensator.membership().basis(w), T::zero(), w),
            Mode::Fixed | Mode::Adaptive(_) => {
                let p = self.compensator.compensate(w, &dhat);
                (p.basis, p.w_f, p.v)
            }
        };
        let mut ztilde = m.xi;
        for (z, zm) in ztilde.iter_mut().zip(m.zm.iter()) {
            *z = *z - *zm;
        }
        let sigma = dot(&ztilde, &self.pb);
        let ztilde_norm = norm(&ztilde);
        Step {
            r,
            w,
            basis,
            w_f,
            v,
            sigma,
            ztilde_norm,
            dhat,
        }
    }

    /// Why [`step`](Self::step) refused, in the order its documentation lists. Recomputes
    /// the outputs (the same arithmetic, so the same values) rather than receiving them,
    /// which would keep them in memory on the hot path.
    #[cold]
    #[inline(never)]
    fn step_error(&self, m: &Measurement<T, R>, ts: T) -> Error {
        let s = self.outputs(m);
        Error::non_finite("xi", &m.xi, true)
            .or_else(|| Error::non_finite("zm", &m.zm, true))
            .or_else(|| Error::non_finite("alpha", &[m.alpha], false))
            .or_else(|| Error::non_finite("beta", &[m.beta], false))
            .or_else(|| Error::non_finite("r_d", &[m.r_d], false))
            .or_else(|| Error::check_positive("ts", ts, false).err())
            .or_else(|| {
                (m.alpha.abs() < self.alpha_min).then(|| Error::SingularAlpha {
                    alpha: crate::to_f64(m.alpha),
                    alpha_min: crate::to_f64(self.alpha_min),
                })
            })
            .or_else(|| Error::overflow("w", &[s.w], false))
            .or_else(|| Error::overflow("v", &[s.v], false))
            .or_else(|| Error::overflow("sigma", &[s.sigma], false))
            .or_else(|| Error::overflow("ztilde_norm", &[s.ztilde_norm], false))
            .or_else(|| Error::overflow("basis", &s.basis, true))
            .unwrap_or_else(|| {
                // Everything else passed, so the update failed its check: it overflows.
                let next = match &self.mode {
                    Mode::Adaptive(est) => {
                        est.euler(s.dhat, s.basis, s.sigma, s.ztilde_norm, m.alpha, ts)
                    }
                    Mode::Off | Mode::Fixed => [T::nan(); 2],
                };
                crate::adaptation::next_overflow(next)
            })
    }

    /// The current width estimates `d̂ = [d̂₊, d̂₋]` (those the next step will use).
    pub fn dhat(&self) -> [T; 2] {
        self.dhat
    }

    /// Overwrites the width estimates (e.g. on a restart from stored values).
    ///
    /// Fails with [`Error::InvalidParameter`] (`field: "dhat"`), keeping the current
    /// estimates, when a component is not finite, is negative (a negative width turns the
    /// inverse the wrong way: `v = d̂₊ < 0` at `w = 0`), or exceeds the estimator's bounds
    /// `d_max` where it has them.
    pub fn set_dhat(&mut self, dhat: [T; 2]) -> Result<(), Error> {
        if let Some(&value) = dhat.iter().find(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                field: "dhat",
                expected: "finite",
                value: crate::to_f64(value),
            });
        }
        check_widths("dhat", dhat, bounds(&self.mode))?;
        self.dhat = dhat;
        Ok(())
    }

    /// Back to the state it was built in: `d̂ = d̂(0)` of the builder (the only state a
    /// controller has; gains and mode are unchanged). For a restart from the beginning of a
    /// run, as against [`set_dhat`](Self::set_dhat), which continues from stored values.
    pub fn reset(&mut self) {
        self.dhat = self.dhat0;
    }

    /// The tracking gains `F`.
    pub fn gains(&self) -> &[T; R] {
        &self.f
    }

    /// `Pb`.
    pub fn pb(&self) -> &[T; R] {
        &self.pb
    }

    /// The compensation mode.
    pub fn mode(&self) -> &Mode<T> {
        &self.mode
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meas(alpha: f64) -> Measurement<f64, 2> {
        Measurement {
            xi: [0.1, 0.0],
            zm: [0.0, 0.0],
            alpha,
            beta: 0.0,
            r_d: 0.0,
        }
    }

    #[test]
    fn singular_alpha_is_an_error_and_keeps_state() {
        let est = WidthEstimator::new([1.0, 1.0], 0.0).unwrap();
        let mut c = Controller::builder([1.0, 2.0], [1.0, 1.0])
            .mode(Mode::Adaptive(est))
            .dhat0([0.3, 0.3])
            .alpha_min(1e-9)
            .build()
            .unwrap();
        assert!(matches!(
            c.step(&meas(1e-12), 1e-3),
            Err(Error::SingularAlpha { .. })
        ));
        assert!(matches!(
            c.step(&meas(f64::NAN), 1e-3),
            Err(Error::NonFinite {
                signal: "alpha",
                ..
            })
        ));
        assert_eq!(c.dhat(), [0.3, 0.3]);
        assert!(c.step(&meas(1.0), 1e-3).is_ok());
        assert_ne!(c.dhat(), [0.3, 0.3]);
    }

    /// `reset` restores the builder's `d̂(0)` after steps and after `set_dhat`; nothing else
    /// changes, so the controller equals a freshly built one.
    #[test]
    fn reset_restores_the_initial_estimates() {
        let est = WidthEstimator::new([1.0, 1.0], 0.0).unwrap();
        let build = || {
            Controller::builder([1.0, 2.0], [1.0, 1.0])
                .mode(Mode::Adaptive(est))
                .dhat0([0.3, 0.2])
                .build()
                .unwrap()
        };
        let mut c = build();
        c.step(&meas(1.0), 1e-3).unwrap();
        c.set_dhat([1.0, 1.0]).unwrap();
        c.step(&meas(1.0), 1e-3).unwrap();
        c.reset();
        assert_eq!(c, build());
    }

    #[test]
    fn modes() {
        let build = |mode| {
            Controller::builder([1.0, 2.0], [1.0, 1.0])
                .mode(mode)
                .dhat0([0.3, 0.2])
                .build()
                .unwrap()
        };
        // w = −F ξ / α = −0.1
        let s = build(Mode::Off).step(&meas(1.0), 1e-3).unwrap();
        assert_eq!((s.w, s.v, s.w_f), (-0.1, -0.1, 0.0));
        let mut fixed = build(Mode::Fixed);
        let s = fixed.step(&meas(1.0), 1e-3).unwrap();
        assert!((s.v - -0.3).abs() < 1e-15);
        assert_eq!(fixed.dhat(), [0.3, 0.2]);
        assert!((s.sigma - 0.1).abs() < 1e-15 && (s.ztilde_norm - 0.1).abs() < 1e-15);
    }

    /// The same controller in `f32` follows the `f64` one to single precision over many
    /// steps, both rules and the adaptation included (what a microcontroller would run).
    #[test]
    fn f32_follows_f64() {
        let est64 = WidthEstimator::new([0.0045f64; 2], 208.33).unwrap();
        let est32 = WidthEstimator::new([0.0045f32; 2], 208.33).unwrap();
        let f = [625.0, 500.0, 150.0, 20.0];
        let pb = [125.0, 75.0, 15.0, 1.0];
        let mut c64 = Controller::<f64, 4>::builder(f, pb)
            .mode(Mode::Adaptive(est64))
            .build()
            .unwrap();
        let mut c32 = Controller::<f32, 4>::builder(f.map(|v| v as f32), pb.map(|v| v as f32))
            .mode(Mode::Adaptive(est32))
            .build()
            .unwrap();
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            let xi = [
                0.01 * t.sin(),
                0.01 * t.cos(),
                -0.01 * t.sin(),
                -0.01 * t.cos(),
            ];
            let zm = [
                0.29 * t.sin(),
                0.3 * t.cos(),
                -0.3 * t.sin(),
                -0.31 * t.cos(),
            ];
            let m64 = Measurement {
                xi,
                zm,
                alpha: 33.3,
                beta: 1.0,
                r_d: 40.0 * (3.0 * t).sin(),
            };
            let m32 = Measurement {
                xi: xi.map(|v| v as f32),
                zm: zm.map(|v| v as f32),
                alpha: 33.3,
                beta: 1.0,
                r_d: m64.r_d as f32,
            };
            let (a, b) = (c64.step(&m64, 1e-3).unwrap(), c32.step(&m32, 1e-3).unwrap());
            assert!(
                (a.v - b.v as f64).abs() < 1e-4 * (1.0 + a.v.abs()),
                "step {k}: {} vs {}",
                a.v,
                b.v
            );
        }
        let (d64, d32) = (c64.dhat(), c32.dhat());
        assert!(
            d64[0] != 0.0 && d64[1] != 0.0,
            "both rules adapted: {d64:?}"
        );
        for i in 0..2 {
            assert!(
                (d64[i] - d32[i] as f64).abs() < 1e-4 * (1.0 + d64[i].abs()),
                "{d64:?} {d32:?}"
            );
        }
    }

    #[test]
    fn rejects_non_finite_gains() {
        assert!(Controller::builder([f64::NAN], [1.0]).build().is_err());
        assert!(Controller::builder([1.0], [1.0])
            .alpha_min(-1.0)
            .build()
            .is_err());
    }

    /// Gains left at 0 and widths that are no widths are refused where they are given, and
    /// a refused `set_dhat` keeps the estimates.
    #[test]
    fn gains_and_widths_are_checked() {
        let est = || WidthEstimator::new([1.0, 1.0], 0.1).unwrap();
        let bad_f = Controller::<f64, 3>::builder([6.0, 0.0, 0.0], [0.1; 3]).build();
        assert!(matches!(
            bad_f,
            Err(Error::InvalidParameter { field: "F", .. })
        ));
        let negative = Controller::<f64, 2>::builder([25.0, 10.0], [0.1, 0.2])
            .dhat0([-0.1, 0.0])
            .build();
        assert!(matches!(
            negative,
            Err(Error::InvalidParameter { field: "dhat0", .. })
        ));
        let bounded = Mode::Adaptive(est().with_bounds([0.4, 0.4]).unwrap());
        let beyond = Controller::<f64, 2>::builder([25.0, 10.0], [0.1, 0.2])
            .mode(bounded)
            .dhat0([0.5, 0.0])
            .build();
        assert!(matches!(
            beyond,
            Err(Error::InvalidParameter { field: "dhat0", .. })
        ));
        let mut c = Controller::<f64, 2>::builder([25.0, 10.0], [0.1, 0.2])
            .mode(bounded)
            .dhat0([0.1, 0.1])
            .build()
            .unwrap();
        for bad in [[-5.0, -5.0], [0.5, 0.1], [0.1, 0.41]] {
            assert!(matches!(
                c.set_dhat(bad),
                Err(Error::InvalidParameter { field: "dhat", .. })
            ));
            assert_eq!(c.dhat(), [0.1, 0.1]);
        }
        c.set_dhat([0.4, 0.0]).unwrap();
        assert_eq!(c.dhat(), [0.4, 0.0]);
    }
}
