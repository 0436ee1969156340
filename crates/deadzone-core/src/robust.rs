//! The robust mode: disturbance observer + tracking law + fuzzy compensator + width
//! identification, for a plant known only approximately (`docs/robust.md`).
//!
//! At each control instant `t_k`, with the nominal model's `β̂(x_k)`, `α̂(x_k)`:
//!
//! ```text
//! c_k  = regression update with (v_{k−1}, φ_{k−1})                      (R5)
//! ŝ_k  = observer correction with y_k;  ξ̂ = ŝ_{0..ρ}, f̂ = ŝ_ρ             (R3)
//! r_k  = −F ξ̂_k − k_I q_k + r_d(t_k)                                   (31) + integral
//! w_k  = (r_k − β̂(x_k) − f̂_k) / α̂(x_k)                                (R6)
//! v_k  = w_k + d̂_kᵀ X(w_k)                                              (21)
//! û_k  = N_{d̂_k}(v_k)    (the deadzone with the estimated widths)
//! observer prediction with μ_k = β̂(x_k) + α̂(x_k) û_k                     (R3)
//! q_{k+1} = q_k + T_s (y_k − z_m1,k)
//! ```
//!
//! With `f̂ = f` and `ξ̂ = ξ` (R6) gives `y^(ρ) = r` whatever `β − β̂`, `α − α̂` and `d̃`
//! are: the observer cancels the model error and whatever deadzone error the compensator
//! leaves; the widths are identified apart from it, from the input equation (R4), so the
//! observer cannot absorb them.

use num_traits::Float;

use crate::{Crisp, Deadzone, Drive, Error, Eso, FuzzyCompensator, InputRegression, Membership};

/// What the robust controller reads at `t_k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustMeasurement<T, const R: usize, const P: usize> {
    /// The measured output `y_k = h(x_k)`.
    pub y: T,
    /// The nominal `α̂(x_k) = L_g L_f^{R−1} h`.
    pub alpha: T,
    /// The nominal `β̂(x_k) = L_f^R h`.
    pub beta: T,
    /// The reference model's state `z_m,k`.
    pub zm: [T; R],
    /// `r_d(t_k)`.
    pub r_d: T,
    /// The input-equation regressor `φ_{k−1}` of the hold interval `[t_{k−1}, t_k)` (R4);
    /// ignored at the first step.
    pub phi_prev: [T; P],
}

/// What one robust step computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustStep<T, const R: usize> {
    /// `r = −F ξ̂ − k_I q + r_d`.
    pub r: T,
    /// `w = (r − β̂ − f̂)/α̂`, (R6).
    pub w: T,
    /// `v = w + d̂ᵀX(w)`, (21).
    pub v: T,
    /// The predicted actuator output `û = N_{d̂}(v)` fed to the observer.
    pub u_hat: T,
    /// The observer's `ξ̂ = [ŷ, …, ŷ^(R−1)]`.
    pub xi_hat: [T; R],
    /// The observer's total disturbance `f̂`.
    pub f_hat: T,
    /// The width estimates `d̂_k` used in this step.
    pub dhat: [T; 2],
}

/// The robust controller: `R` is the relative degree, `N = R + 1` the observer order and
/// `P` the number of plant coefficients of the input equation (R4). Build with
/// [`RobustController::builder`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustController<T, const R: usize, const N: usize, const P: usize, M = Crisp> {
    f: [T; R],
    k_i: T,
    eso: Eso<T, N>,
    id: InputRegression<T, P>,
    identify: bool,
    compensator: FuzzyCompensator<M>,
    q: T,
    /// The command applied over the period that ended at this step's instant.
    v_prev: Option<T>,
    /// The model of the drive the commands go through.
    drive: Drive<T>,
    ts: T,
    alpha_min: T,
}

/// Builder of a [`RobustController`].
#[derive(Debug, Clone, Copy)]
pub struct RobustBuilder<T, const R: usize, const N: usize, const P: usize, M> {
    f: [T; R],
    omega_o: T,
    ts: T,
    k_i: T,
    id: InputRegression<T, P>,
    identify: bool,
    membership: M,
    s0: Option<[T; N]>,
    alpha_min: T,
    drive: Drive<T>,
}

impl<T: Float, const R: usize, const N: usize, const P: usize> RobustController<T, R, N, P, Crisp> {
    /// Starts a robust controller with tracking gains `F` (ascending coefficients of the
    /// closed-loop polynomial, as for [`crate::Controller`]), observer bandwidth `omega_o`
    /// \[rad/s\], control period `ts` \[s\] and the width identifier `id` (its bounds are the
    /// projection of `d̂`). Defaults: no integral action, identification on, crisp
    /// memberships, observer started at 0, `α_min = ε`.
    pub fn builder(
        f: [T; R],
        omega_o: T,
        ts: T,
        id: InputRegression<T, P>,
    ) -> RobustBuilder<T, R, N, P, Crisp> {
        RobustBuilder {
            f,
            omega_o,
            ts,
            k_i: T::zero(),
            id,
            identify: true,
            membership: Crisp,
            s0: None,
            alpha_min: T::epsilon(),
            drive: Drive::ideal(),
        }
    }
}

impl<T: Float, const R: usize, const N: usize, const P: usize, M> RobustBuilder<T, R, N, P, M> {
    /// Integral action `k_I ≥ 0` on `y − z_m1` (units of `r` per unit of `y·s`). The
    /// polynomial `s^{R+1} + F_{R−1} s^R + … + F₀ s + k_I` must be Hurwitz (the designer's
    /// business, as for `F`).
    pub fn integral(mut self, k_i: T) -> Self {
        self.k_i = k_i;
        self
    }

    /// Whether the widths are identified (default) or held at the identifier's initial
    /// values (a fixed inverse with an observer: ADRC with a nominal deadzone inverse).
    pub fn identify(mut self, on: bool) -> Self {
        self.identify = on;
        self
    }

    /// The observer's initial estimate `[y, …, y^(R−1), f]` (default 0).
    pub fn observer_start(mut self, s0: [T; N]) -> Self {
        self.s0 = Some(s0);
        self
    }

    /// The smallest admissible `|α̂(x)|`.
    pub fn alpha_min(mut self, alpha_min: T) -> Self {
        self.alpha_min = alpha_min;
        self
    }

    /// The drive the commands go through (default [`Drive::ideal`]): the observer predicts,
    /// and the identifier regresses, with the command the drive applies (saturated, and
    /// delayed), not the one computed.
    pub fn drive(mut self, drive: Drive<T>) -> Self {
        self.drive = drive;
        self
    }

    /// The membership functions of the precompensator.
    pub fn membership<M2: Membership<T>>(self, membership: M2) -> RobustBuilder<T, R, N, P, M2> {
        RobustBuilder {
            f: self.f,
            omega_o: self.omega_o,
            ts: self.ts,
            k_i: self.k_i,
            id: self.id,
            identify: self.identify,
            membership,
            s0: self.s0,
            alpha_min: self.alpha_min,
            drive: self.drive,
        }
    }

    /// Checks the parameters and builds the controller.
    ///
    /// Errors: [`Error::InvalidParameter`] for `N ≠ R + 1` (`"N"`), a non-finite `F`, a
    /// `k_I` not finite and `≥ 0`, an `α_min` not finite and `≥ 0`, and those of
    /// [`Eso::new`].
    pub fn build(self) -> Result<RobustController<T, R, N, P, M>, Error> {
        if N != R + 1 {
            return Err(Error::InvalidParameter {
                field: "N",
                expected: "R + 1 (the observer order is the relative degree plus one)",
                value: N as f64,
            });
        }
        if let Some(&v) = self.f.iter().find(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                field: "F",
                expected: "finite",
                value: crate::to_f64(v),
            });
        }
        Error::check_positive("k_i", self.k_i, true)?;
        Error::check_positive("alpha_min", self.alpha_min, true)?;
        let eso = Eso::new(self.omega_o, self.ts, self.s0.unwrap_or([T::zero(); N]))?;
        Ok(RobustController {
            f: self.f,
            k_i: self.k_i,
            eso,
            id: self.id,
            identify: self.identify,
            compensator: FuzzyCompensator::new(self.membership),
            q: T::zero(),
            v_prev: None,
            drive: self.drive,
            ts: self.ts,
            alpha_min: self.alpha_min,
        })
    }
}

impl<T: Float, const R: usize, const N: usize, const P: usize, M: Membership<T>>
    RobustController<T, R, N, P, M>
{
    /// One control step (see the module documentation for the equations).
    ///
    /// Errors, with the controller left exactly as it was: [`Error::NonFinite`] for a
    /// measurement (`y`, `alpha`, `beta`, `zm[i]`, `r_d`, `phi[i]`), [`Error::SingularAlpha`]
    /// when `|α̂| < α_min`, [`Error::Overflow`] when finite inputs give a non-finite signal.
    pub fn step(&mut self, m: &RobustMeasurement<T, R, P>) -> Result<RobustStep<T, R>, Error> {
        if let Some(e) = Error::non_finite("y", &[m.y], false)
            .or_else(|| Error::non_finite("alpha", &[m.alpha], false))
            .or_else(|| Error::non_finite("beta", &[m.beta], false))
            .or_else(|| Error::non_finite("zm", &m.zm, true))
            .or_else(|| Error::non_finite("r_d", &[m.r_d], false))
            .or_else(|| Error::non_finite("phi", &m.phi_prev, true))
        {
            return Err(e);
        }
        if m.alpha.abs() < self.alpha_min {
            return Err(Error::SingularAlpha {
                alpha: crate::to_f64(m.alpha),
                alpha_min: crate::to_f64(self.alpha_min),
            });
        }
        let (mut id, mut eso) = (self.id, self.eso);
        if let (true, Some(v_prev)) = (self.identify, self.v_prev) {
            id.update(v_prev, m.phi_prev)?;
        }
        let s = eso.correct(m.y)?;
        let mut xi_hat = [T::zero(); R];
        xi_hat.copy_from_slice(&s[..R]);
        let f_hat = s[R];
        let r = crate::tracking_input(&self.f, &xi_hat, m.r_d) - self.k_i * self.q;
        let w = (r - m.beta - f_hat) / m.alpha;
        let dhat = id.dhat();
        let p = self.compensator.compensate(w, &dhat);
        let model = Deadzone::new(dhat[0], dhat[1])?;
        let (mut drive, applied) = (self.drive, p.v);
        let applied = drive.command(applied);
        let u_hat = model.apply(applied);
        let mu = m.beta + m.alpha * u_hat;
        let q = self.q + self.ts * (m.y - m.zm[0]);
        if !crate::all_finite([r, w, p.v, u_hat, mu, q]) {
            let named = [
                ("r", r),
                ("w", w),
                ("v", p.v),
                ("u_hat", u_hat),
                ("mu", mu),
                ("q", q),
            ];
            let (signal, value) = named
                .into_iter()
                .find(|(_, v)| !v.is_finite())
                .unwrap_or(("mu", mu));
            return Err(Error::Overflow {
                signal,
                index: None,
                value: crate::to_f64(value),
            });
        }
        eso.predict(mu);
        self.eso = eso;
        self.id = id;
        self.q = q;
        self.drive = drive;
        self.v_prev = Some(applied);
        Ok(RobustStep {
            r,
            w,
            v: p.v,
            u_hat,
            xi_hat,
            f_hat,
            dhat,
        })
    }

    /// The current width estimates (those the next step will use).
    pub fn dhat(&self) -> [T; 2] {
        self.id.dhat()
    }

    /// The width identifier (its coefficient estimates and covariance).
    pub fn identifier(&self) -> &InputRegression<T, P> {
        &self.id
    }

    /// The observer.
    pub fn observer(&self) -> &Eso<T, N> {
        &self.eso
    }

    /// The integral of `y − z_m1` [units of `y`·s].
    pub fn integral_state(&self) -> T {
        self.q
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A double integrator with an unknown gain and damping, `ÿ = 1.1 u + 0.5 ẏ` (the
    /// acceleration held over each period), behind a deadzone of widths 0.3/0.1; the
    /// nominal model is `ÿ = u`. The input equation is `u = (Δẏ/T_s − 0.5 ẏ)/1.1`, so with
    /// `φ = [Δẏ/T_s, −ẏ]` the coefficients are `c = [1/1.1, 0.5/1.1]`. (A constant term,
    /// `φ = −1`, would be collinear with `X(v)` and leave `d₊ − d₋` undetermined.) The
    /// controller tracks a sine and identifies the widths.
    fn run(k_i: f64, identify: bool, flip_observer: bool) -> (f64, [f64; 2]) {
        run_through(k_i, identify, flip_observer, Drive::ideal(), Drive::ideal())
    }

    /// [`run`] with the plant's drive `plant` and the controller's model of it `known`.
    fn run_through(
        k_i: f64,
        identify: bool,
        flip_observer: bool,
        mut plant: Drive<f64>,
        known: Drive<f64>,
    ) -> (f64, [f64; 2]) {
        let ts = 1e-3;
        let f = [25.0, 10.0]; // (s + 5)²
        let id = InputRegression::new([1.0, 0.0], [0.0, 0.0], [0.5, 0.5])
            .unwrap()
            .covariance([1e4, 1e4], [1e4, 1e4])
            .unwrap();
        let mut c = RobustController::<f64, 2, 3, 2>::builder(f, 60.0, ts, id)
            .integral(k_i)
            .identify(identify)
            .drive(known)
            .build()
            .unwrap();
        if flip_observer {
            let g = c.eso.gain().map(|v| -v);
            c.eso.m = g;
        }
        let dz = Deadzone::new(0.3, 0.1).unwrap();
        let (mut y, mut yd) = (0.0, 0.0);
        let mut zm = [0.0f64; 2];
        let mut phi_prev = [0.0, 0.0];
        let mut worst_late: f64 = 0.0;
        for k in 0..20_000 {
            let t = k as f64 * ts;
            let r_d = 25.0 * 0.5 * (2.0 * t).sin();
            let m = RobustMeasurement {
                y,
                alpha: 1.0,
                beta: 0.0,
                zm,
                r_d,
                phi_prev,
            };
            let s = match c.step(&m) {
                Ok(s) => s,
                Err(_) => return (f64::INFINITY, [f64::NAN; 2]),
            };
            if !y.is_finite() || y.abs() > 1e3 {
                return (f64::INFINITY, [f64::NAN; 2]);
            }
            if k > 15_000 {
                worst_late = worst_late.max((y - zm[0]).abs());
            }
            let u = dz.apply(plant.command(s.v));
            let acc = 1.1 * u + 0.5 * yd;
            phi_prev = [acc, -yd];
            // Exact for a held acceleration.
            y += ts * yd + 0.5 * ts * ts * acc;
            yd += ts * acc;
            // Reference model, exact enough with small steps.
            for _ in 0..10 {
                let h = ts / 10.0;
                let a = -f[0] * zm[0] - f[1] * zm[1] + r_d;
                zm = [zm[0] + h * zm[1] + 0.5 * h * h * a, zm[1] + h * a];
            }
        }
        (worst_late, c.dhat())
    }

    #[test]
    fn tracks_and_identifies_on_a_mismatched_plant() {
        let (e, d) = run(0.0, true, false);
        assert!(e < 2e-3, "late error {e}");
        assert!(
            (d[0] - 0.3).abs() < 1e-3 && (d[1] - 0.1).abs() < 1e-3,
            "{d:?}"
        );
        // Without identification the widths stay at their initial 0.
        let (e0, d0) = run(0.0, false, false);
        assert_eq!(d0, [0.0, 0.0]);
        assert!(e0.is_finite());
    }

    /// A drive that delays the command by 3 periods and saturates it: known to the
    /// controller, the observer predicts and the identifier regresses with the applied
    /// command and the widths are found; unknown, they are not.
    #[test]
    fn identifies_through_a_known_drive() {
        let drive = Drive::new(Some(2.0), 3).unwrap();
        let (e, d) = run_through(0.0, true, false, drive, drive);
        assert!(e < 5e-3, "late error {e}");
        assert!(
            (d[0] - 0.3).abs() < 1e-5 && (d[1] - 0.1).abs() < 1e-5,
            "{d:?}"
        );
        let (_, wrong) = run_through(0.0, true, false, drive, Drive::ideal());
        assert!(
            !((wrong[0] - 0.3).abs() < 1e-5 && (wrong[1] - 0.1).abs() < 1e-5),
            "{wrong:?}"
        );
    }

    /// The observer's correction sign matters: flipped, the loop diverges.
    #[test]
    fn flipped_observer_diverges() {
        let (e, _) = run(0.0, true, true);
        assert!(e.is_nan() || e >= 1.0, "{e}");
    }

    /// Integral action: `q` integrates `y − z_m1` and enters `r` with a minus sign
    /// (`r = −Fξ̂ − k_I q + r_d`). The first step has `q = 0`, so both controllers agree up
    /// to the second, whose `r` differs by exactly `−k_I T_s (y − z_m1)`.
    #[test]
    fn integral_sign() {
        let id = InputRegression::<f64, 1>::new([1.0], [0.0; 2], [0.5; 2]).unwrap();
        let build = |k_i| {
            RobustController::<f64, 2, 3, 1>::builder([4.0, 4.0], 50.0, 1e-3, id)
                .integral(k_i)
                .build()
                .unwrap()
        };
        let (mut a, mut b) = (build(0.0), build(10.0));
        let m = RobustMeasurement {
            y: 1.0,
            alpha: 2.0,
            beta: 0.5,
            zm: [0.25, 0.0],
            r_d: 0.1,
            phi_prev: [0.0],
        };
        let (a1, b1) = (a.step(&m).unwrap(), b.step(&m).unwrap());
        assert_eq!(a1, b1);
        assert_eq!(b.integral_state(), 1e-3 * 0.75);
        let (a2, b2) = (a.step(&m).unwrap(), b.step(&m).unwrap());
        assert!(
            (b2.r - a2.r - -10.0 * 1e-3 * 0.75).abs() < 1e-12,
            "{} {}",
            a2.r,
            b2.r
        );
        assert!(b2.w < a2.w);
    }

    /// (R6): the disturbance estimate is cancelled, `w = (r − β̂ − f̂)/α̂`: an observer
    /// started with `f̂ = 1` instead of 0 (the same output, so the correction does not
    /// move `f̂`'s difference) gives `w` lower by exactly `1/α̂`. A `+f̂` fails it.
    #[test]
    fn disturbance_estimate_is_cancelled_with_a_minus_sign() {
        let id = InputRegression::<f64, 1>::new([1.0], [0.0; 2], [0.5; 2]).unwrap();
        let build = |f0: f64| {
            RobustController::<f64, 2, 3, 1>::builder([4.0, 4.0], 50.0, 1e-3, id)
                .identify(false)
                .observer_start([0.0, 0.0, f0])
                .build()
                .unwrap()
        };
        let m = RobustMeasurement {
            y: 0.0,
            alpha: 2.0,
            beta: 0.5,
            zm: [0.0; 2],
            r_d: 0.1,
            phi_prev: [0.0],
        };
        let (a, b) = (build(0.0).step(&m).unwrap(), build(1.0).step(&m).unwrap());
        assert_eq!(b.f_hat - a.f_hat, 1.0);
        assert!((b.w - a.w - -0.5).abs() < 1e-12, "{} {}", a.w, b.w);
        // ADRC: no inverse, v = w and û = w with d̂ = 0.
        assert_eq!((a.v, a.u_hat, a.dhat), (a.w, a.w, [0.0; 2]));
    }

    /// The same loop in `f32` and `f64`: both track and identify, and agree to the `f32`
    /// rounding amplified by the observer (`M_ρ ≈ 390` here).
    #[test]
    fn f32_agrees_with_f64() {
        fn go<T: Float>() -> (f64, [f64; 2]) {
            let c = |v: f64| T::from(v).unwrap();
            let ts = c(1e-3);
            let f = [c(25.0), c(10.0)];
            let id = InputRegression::new([c(1.0), c(0.0)], [c(0.0); 2], [c(0.5); 2])
                .unwrap()
                .covariance([c(1e4); 2], [c(1e4); 2])
                .unwrap();
            let mut ctl = RobustController::<T, 2, 3, 2>::builder(f, c(60.0), ts, id)
                .build()
                .unwrap();
            let dz = Deadzone::new(c(0.3), c(0.1)).unwrap();
            let (mut y, mut yd) = (c(0.0), c(0.0));
            let mut zm = [c(0.0); 2];
            let mut phi_prev = [c(0.0); 2];
            let mut worst = 0.0f64;
            for k in 0..20_000 {
                let t = c(k as f64 * 1e-3);
                let r_d = c(12.5) * (c(2.0) * t).sin();
                let m = RobustMeasurement {
                    y,
                    alpha: c(1.0),
                    beta: c(0.0),
                    zm,
                    r_d,
                    phi_prev,
                };
                let s = ctl.step(&m).unwrap();
                if k > 15_000 {
                    worst = worst.max((y - zm[0]).abs().to_f64().unwrap());
                }
                let u = dz.apply(s.v);
                let acc = c(1.1) * u + c(0.5) * yd;
                phi_prev = [acc, -yd];
                y = y + ts * yd + c(0.5) * ts * ts * acc;
                yd = yd + ts * acc;
                for _ in 0..10 {
                    let h = ts / c(10.0);
                    let a = -f[0] * zm[0] - f[1] * zm[1] + r_d;
                    zm = [zm[0] + h * zm[1] + c(0.5) * h * h * a, zm[1] + h * a];
                }
            }
            let d = ctl.dhat();
            (worst, [d[0].to_f64().unwrap(), d[1].to_f64().unwrap()])
        }
        let (e64, d64) = go::<f64>();
        let (e32, d32) = go::<f32>();
        assert!(
            e64 < 2e-3 && e32 < 2e-3,
            "late errors {e64} (f64), {e32} (f32)"
        );
        for i in 0..2 {
            assert!((d32[i] - d64[i]).abs() < 1e-3, "{d32:?} against {d64:?}");
        }
        assert!((d64[0] - 0.3).abs() < 1e-3 && (d64[1] - 0.1).abs() < 1e-3);
    }

    #[test]
    fn rejects_bad_build_and_inputs() {
        let id = InputRegression::<f64, 1>::new([1.0], [0.0; 2], [0.5; 2]).unwrap();
        assert!(
            RobustController::<f64, 2, 4, 1>::builder([1.0, 2.0], 50.0, 1e-3, id)
                .build()
                .is_err()
        );
        assert!(
            RobustController::<f64, 2, 3, 1>::builder([1.0, 2.0], 50.0, 1e-3, id)
                .integral(-1.0)
                .build()
                .is_err()
        );
        let mut c = RobustController::<f64, 2, 3, 1>::builder([1.0, 2.0], 50.0, 1e-3, id)
            .build()
            .unwrap();
        let before = c;
        let mut m = RobustMeasurement {
            y: 0.0,
            alpha: 0.0,
            beta: 0.0,
            zm: [0.0; 2],
            r_d: 0.0,
            phi_prev: [0.0],
        };
        assert!(matches!(c.step(&m), Err(Error::SingularAlpha { .. })));
        m.alpha = 1.0;
        m.zm[1] = f64::NAN;
        assert!(matches!(
            c.step(&m),
            Err(Error::NonFinite {
                signal: "zm",
                index: Some(1),
                ..
            })
        ));
        assert_eq!(c, before);
    }
}
