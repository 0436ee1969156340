//! The industrial baseline: PID-type computed torque on the nominal model with a fixed
//! deadzone inverse at the nominal widths (docs/robust.md, section 5).
//!
//! With `e = ξ − z_m` (the output's error and its first `ρ − 1` derivatives through the
//! nominal `T̂(x)`), `q = ∫ e₁ dt` and the reference model's `z_m^(ρ) = −F z_m + r_d` (32):
//!
//! ```text
//! r = −F z_m + r_d − Σ_{i<ρ} K_{i+1} e_i − K₀ q,     s^{ρ+1} + K_ρ s^ρ + … + K₁ s + K₀ = (s + p)^{ρ+1}
//! w = (r − β̂(x))/α̂(x),   v = w + d_nomᵀ X(w),   q_{k+1} = q_k + T_s e_{1,k}
//! ```
//!
//! On the nominal model without deadzone `e^(ρ) = r − z_m^(ρ)` gives the error dynamics
//! `e^(ρ) + K_ρ e^(ρ−1) + … + K₁ e + K₀ ∫e = 0`, all poles at `−p`. For `ρ = 2` this is a
//! PID on the output (P = `K₁`, I = `K₀`, D = `K₂`) with feedforward; for higher `ρ` it adds
//! the derivatives the chain of integrators needs.

use deadzone_core::{Error, FuzzyCompensator, Membership};

use crate::sim::{Command, ControlLaw, Sample};

/// The PID baseline of relative degree `R`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidLaw<M, const R: usize> {
    /// `K₁ … K_ρ`: the gains on `e, ė, …, e^(ρ−1)`.
    k: [f64; R],
    /// `K₀`: the gain on `∫e₁`.
    k0: f64,
    /// The reference model's `F` (for its `z_m^(ρ)`).
    f: [f64; R],
    d_nom: [f64; 2],
    compensator: FuzzyCompensator<M>,
    alpha_min: f64,
    q: f64,
}

impl<M: Membership<f64>, const R: usize> PidLaw<M, R> {
    /// Gains from `(s + p)^(ρ+1)`, `p > 0`; `f` the reference model's gains, `d_nom` the
    /// widths of the fixed inverse (`≥ 0`).
    ///
    /// Errors: [`Error::InvalidParameter`] for `p` not finite and `> 0` (`"pid.p"`), a
    /// non-finite gain (`"pid gains"`), `d_nom` not finite and `≥ 0`.
    pub fn new(
        p: f64,
        f: [f64; R],
        d_nom: [f64; 2],
        membership: M,
        alpha_min: f64,
    ) -> Result<Self, Error> {
        if !(p.is_finite() && p > 0.0) {
            return Err(Error::InvalidParameter {
                field: "pid.p",
                expected: "finite and > 0",
                value: p,
            });
        }
        let c = crate::design::repeated_root(p, R + 1);
        if !c.iter().all(|v| v.is_finite()) {
            return Err(Error::InvalidParameter {
                field: "pid gains",
                expected: "finite: (s + p)^(rho+1) overflows",
                value: p,
            });
        }
        for v in d_nom {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidParameter {
                    field: "compensator.nominal",
                    expected: "finite and >= 0",
                    value: v,
                });
            }
        }
        Ok(Self {
            k: core::array::from_fn(|i| c[i + 1]),
            k0: c[0],
            f,
            d_nom,
            compensator: FuzzyCompensator::new(membership),
            alpha_min,
            q: 0.0,
        })
    }

    /// `[K₀, K₁, …, K_ρ]`.
    pub fn gains(&self) -> (f64, [f64; R]) {
        (self.k0, self.k)
    }
}

impl<M: Membership<f64>, const N: usize, const R: usize> ControlLaw<N, R> for PidLaw<M, R> {
    type Output = Command;
    type Error = Error;

    #[inline]
    fn step(&mut self, s: &Sample<'_, N, R>) -> Result<Command, Error> {
        for (signal, v) in [("alpha", s.alpha), ("beta", s.beta), ("r_d", s.r_d)] {
            if !v.is_finite() {
                return Err(Error::NonFinite {
                    signal,
                    index: None,
                    value: v,
                });
            }
        }
        if s.alpha.abs() < self.alpha_min {
            return Err(Error::SingularAlpha {
                alpha: s.alpha,
                alpha_min: self.alpha_min,
            });
        }
        let mut r = s.r_d - self.k0 * self.q;
        for i in 0..R {
            r -= self.f[i] * s.zm[i] + self.k[i] * (s.xi[i] - s.zm[i]);
        }
        let w = (r - s.beta) / s.alpha;
        let v = self.compensator.compensate(w, &self.d_nom).v;
        if !(w.is_finite() && v.is_finite()) {
            return Err(Error::Overflow {
                signal: if w.is_finite() { "v" } else { "w" },
                index: None,
                value: if w.is_finite() { v } else { w },
            });
        }
        self.q += s.ts * (s.xi[0] - s.zm[0]);
        Ok(Command {
            v,
            w,
            dhat: self.d_nom,
        })
    }

    fn reset(&mut self) {
        self.q = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use deadzone_core::Crisp;

    fn sample<'a>(x: &'a [f64; 2], xi: [f64; 2], zm: [f64; 2]) -> Sample<'a, 2, 2> {
        Sample {
            k: 0,
            t: 0.0,
            ts: 1e-3,
            x,
            xi,
            zm,
            alpha: 2.0,
            beta: 0.5,
            r_d: 1.0,
        }
    }

    /// Each sign of the law: a positive error lowers `w` by `K₁ e/α`, a positive `ė` by
    /// `K₂ ė/α`, the integral by `K₀ q/α` at the next step, and `β` enters with `−1/α`.
    #[test]
    fn signs_of_the_law() {
        let f = [25.0, 10.0];
        let mut pid = PidLaw::new(5.0, f, [0.0; 2], Crisp, 1e-9).unwrap();
        assert_eq!(pid.gains(), (125.0, [75.0, 15.0]));
        let x = [0.0; 2];
        let base =
            ControlLaw::<2, 2>::step(&mut pid.clone(), &sample(&x, [0.0; 2], [0.0; 2])).unwrap();
        assert_eq!(base.w, (1.0 - 0.5) / 2.0);
        let e1 =
            ControlLaw::<2, 2>::step(&mut pid.clone(), &sample(&x, [0.1, 0.0], [0.0; 2])).unwrap();
        assert!((e1.w - (base.w - 75.0 * 0.1 / 2.0)).abs() < 1e-12);
        let e2 =
            ControlLaw::<2, 2>::step(&mut pid.clone(), &sample(&x, [0.0, 0.1], [0.0; 2])).unwrap();
        assert!((e2.w - (base.w - 15.0 * 0.1 / 2.0)).abs() < 1e-12);
        // The reference model's own z_m^(ρ) = −F z_m + r_d is fed forward: with ξ = z_m
        // the error terms vanish and r = −F z_m + r_d.
        let zm = [0.1, 0.2];
        let ff = ControlLaw::<2, 2>::step(&mut pid.clone(), &sample(&x, zm, zm)).unwrap();
        assert!((ff.w - ((1.0 - 25.0 * 0.1 - 10.0 * 0.2) - 0.5) / 2.0).abs() < 1e-12);
        ControlLaw::<2, 2>::step(&mut pid, &sample(&x, [0.1, 0.0], [0.0; 2])).unwrap();
        let i = ControlLaw::<2, 2>::step(&mut pid, &sample(&x, [0.0; 2], [0.0; 2])).unwrap();
        assert!((i.w - (base.w - 125.0 * 1e-3 * 0.1 / 2.0)).abs() < 1e-12);
        ControlLaw::<2, 2>::reset(&mut pid);
        let again = ControlLaw::<2, 2>::step(&mut pid, &sample(&x, [0.0; 2], [0.0; 2])).unwrap();
        assert_eq!(again, base);
    }

    /// The fixed inverse adds `+d₊` for `w ≥ 0` and `−d₋` for `w < 0`.
    #[test]
    fn fixed_inverse_at_the_nominal_widths() {
        let mut pid = PidLaw::new(5.0, [25.0, 10.0], [0.2, 0.3], Crisp, 1e-9).unwrap();
        let x = [0.0; 2];
        let pos =
            ControlLaw::<2, 2>::step(&mut pid.clone(), &sample(&x, [0.0; 2], [0.0; 2])).unwrap();
        assert!((pos.v - (pos.w + 0.2)).abs() < 1e-15 && pos.dhat == [0.2, 0.3]);
        let neg = ControlLaw::<2, 2>::step(&mut pid, &sample(&x, [1.0, 0.0], [0.0; 2])).unwrap();
        assert!(neg.w < 0.0 && (neg.v - (neg.w - 0.3)).abs() < 1e-15);
    }

    /// On a double integrator (the nominal model exact) the closed loop has all poles at −p:
    /// the error from a step offset decays, and with the sign of `K₁` flipped it grows.
    #[test]
    fn closes_a_stable_loop_and_not_with_a_flipped_gain() {
        let run = |flip: bool| {
            let mut pid = PidLaw::new(5.0, [25.0, 10.0], [0.0; 2], Crisp, 1e-9).unwrap();
            if flip {
                pid.k[0] = -pid.k[0];
            }
            let (mut y, mut yd, ts) = (0.5f64, 0.0f64, 1e-3);
            for k in 0..10_000 {
                let x = [y, yd];
                let s = Sample {
                    k,
                    t: k as f64 * ts,
                    ts,
                    x: &x,
                    xi: x,
                    zm: [0.0; 2],
                    alpha: 1.0,
                    beta: 0.0,
                    r_d: 0.0,
                };
                let c = ControlLaw::<2, 2>::step(&mut pid, &s).unwrap();
                y += ts * yd + 0.5 * ts * ts * c.v;
                yd += ts * c.v;
                if !y.is_finite() || y.abs() > 1e6 {
                    return f64::INFINITY;
                }
            }
            y.abs()
        };
        assert!(run(false) < 1e-6, "{}", run(false));
        assert!(run(true) > 1.0);
    }
}
