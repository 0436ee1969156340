//! The high-gain observer of `[estimator] kind = "high_gain"`: Khalil's observer of the
//! output chain ([`deadzone_core::estimator::HighGain`]) on the nominal model, its estimate
//! taken back to the state by Newton's method on `T(x) = ξ̂`.

use deadzone_core::estimator::HighGain;

use super::channels::MAX_CHANNELS;
use super::ekf::Estimate;
use crate::lie::{lie_f, lie_f_along, Output};
use crate::plant::{ControlAffine, Linearization};

/// The most Newton iterations of a step.
pub const NEWTON_ITERATIONS: usize = 8;

/// The settings of a [`HighGainEstimator`] of a plant of `N` states and relative degree `R`.
#[derive(Debug, Clone, Copy)]
pub struct HighGainSettings<const N: usize, const R: usize> {
    /// `ε` \[s\].
    pub epsilon: f64,
    /// The saturation bounds `M_i` of `ξ̂_i` (units of `y^(i)`).
    pub bounds: [f64; R],
    /// The channel that measures the output `y = h(x)`.
    pub channel: usize,
    /// The state `x̂₀` the estimate starts from (the observer from `ξ̂₀ = T(x̂₀)`).
    pub x0: [f64; N],
    /// `T_s` \[s\].
    pub ts: f64,
}

/// The high-gain observer of a fully linearizable plant (`ρ = n`) as a state estimator. At
/// each control instant `k`, from the reading `y_k` of the output's channel and the input
/// `û_{k−1}` believed applied over `[t_{k−1}, t_k)`:
///
/// ```text
/// predict   ξ̄_k = Φ ξ̂_{k−1} + G μ_{k−1},   μ_{k−1} = β̂(x̂_{k−1}) + α̂(x̂_{k−1}) û_{k−1}   (not at k = 0)
/// correct   ξ̂ˢ_k = sat_M(ξ̄_k + K (y_k − ξ̄_{k,0}))                               (HighGain)
/// invert    x̂_k: T(x) = ξ̂ˢ_k by Newton from x̂_{k−1},
///           x ← x − (∂T/∂x)⁻¹ (T(x) − ξ̂ˢ_k),   T = [h, L_f h, …, L_f^{n−1} h]
/// ```
///
/// with `α̂ = L_g L_f^{n−1} h`, `β̂ = L_f^n h` of the nominal model at the estimate (its
/// normal form, the one the controller evaluates), and `∂T/∂x` exact (dual numbers along
/// each state). For `ρ = n`, `T` is a local diffeomorphism wherever `α ≠ 0`: the rows of
/// `∂T/∂x` times the fields `g, ad_f g, …` form a triangular matrix with `±α` on its
/// antidiagonal. Newton stops when every step is below `1e-12 (1 + |x_i|)`, after
/// [`NEWTON_ITERATIONS`] at most (the last iterate is taken; the next instant starts from
/// it). The observer starts from `ξ̂₀ = T(x̂₀)`.
#[derive(Debug, Clone)]
pub struct HighGainEstimator<'a, Q, L, const N: usize, const R: usize> {
    model: &'a Q,
    linearization: &'a L,
    observer: HighGain<f64, R>,
    channel: usize,
    x: [f64; N],
    x0: [f64; N],
    xi0: [f64; R],
    started: bool,
}

impl<'a, Q, L, const N: usize, const R: usize> HighGainEstimator<'a, Q, L, N, R>
where
    Q: ControlAffine<N>,
    L: Linearization<N, R>,
{
    /// The estimator on `model` (the nominal plant), whose normal form is `linearization`.
    ///
    /// Errors ([`deadzone_core::Error::InvalidParameter`]): `R` must be the plant's number of
    /// states `n` (the output chain sees the whole state only then), `channel` one of the
    /// channels; and whatever [`HighGain::new`] refuses.
    pub fn new(
        model: &'a Q,
        linearization: &'a L,
        s: &HighGainSettings<N, R>,
    ) -> Result<Self, deadzone_core::Error> {
        if model.n() != R {
            return Err(deadzone_core::Error::InvalidParameter {
                field: "R",
                expected: "the number of states n (the output chain sees the whole state)",
                value: R as f64,
            });
        }
        if s.channel >= MAX_CHANNELS {
            return Err(deadzone_core::Error::InvalidParameter {
                field: "channel",
                expected: "one of the channels",
                value: s.channel as f64,
            });
        }
        let xi0 = linearization.normal_form(&s.x0).xi;
        Ok(Self {
            model,
            linearization,
            observer: HighGain::new(s.epsilon, s.ts, s.bounds, xi0)?,
            channel: s.channel,
            x: s.x0,
            x0: s.x0,
            xi0,
            started: false,
        })
    }

    /// The observer.
    pub fn observer(&self) -> &HighGain<f64, R> {
        &self.observer
    }

    /// `x` with `T(x) = xi`, by Newton's method from the last estimate.
    fn invert(&self, xi: &[f64; R]) -> Result<[f64; N], deadzone_core::Error> {
        let mut x = self.x;
        for _ in 0..NEWTON_ITERATIONS {
            // Row k of ∂T/∂x is ∇(L_f^k h); T(x) comes with the first column.
            let mut jacobian = [[0.0; R]; R];
            let mut residual = [0.0; R];
            for j in 0..R {
                let e: [f64; N] = core::array::from_fn(|i| f64::from(u8::from(i == j)));
                let (t, d) = lie_f_along(self.model, &Output(self.model), &x, R - 1, &e);
                for k in 0..R {
                    jacobian[k][j] = d[k];
                    if j == 0 {
                        residual[k] = t[k] - xi[k];
                    }
                }
            }
            let Some(step) = solve(jacobian, residual) else {
                return Err(deadzone_core::Error::SingularAlpha {
                    alpha: self.linearization.normal_form(&x).alpha,
                    alpha_min: 0.0,
                });
            };
            let mut converged = true;
            for j in 0..R {
                x[j] -= step[j];
                converged &= step[j].abs() <= 1e-12 * (1.0 + x[j].abs());
            }
            if let Some(j) = x.iter().position(|v| !v.is_finite()) {
                return Err(deadzone_core::Error::Overflow {
                    signal: "x_hat",
                    index: Some(j),
                    value: x[j],
                });
            }
            if converged {
                break;
            }
        }
        Ok(x)
    }
}

impl<Q, L, const N: usize, const R: usize> Estimate<N> for HighGainEstimator<'_, Q, L, N, R>
where
    Q: ControlAffine<N>,
    L: Linearization<N, R>,
{
    fn estimate(
        &mut self,
        m: &[f64; MAX_CHANNELS],
        u_prev: f64,
    ) -> Result<[f64; N], deadzone_core::Error> {
        if self.started {
            let nf = self.linearization.normal_form(&self.x);
            self.observer.predict(nf.beta + nf.alpha * u_prev);
        }
        self.started = true;
        let xi = self.observer.correct(m[self.channel])?;
        self.x = self.invert(&xi)?;
        Ok(self.x)
    }

    fn reset(&mut self) {
        // ξ̂₀ was accepted by the observer when it was built: the reset cannot fail.
        let _ = self.observer.reset(self.xi0);
        self.x = self.x0;
        self.started = false;
    }
}

/// `A z = b` by Gaussian elimination with partial pivoting; `None` when `A` is singular.
fn solve<const R: usize>(mut a: [[f64; R]; R], mut b: [f64; R]) -> Option<[f64; R]> {
    for c in 0..R {
        let p = (c..R).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c] == 0.0 || !a[p][c].is_finite() {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..R {
            let f = a[r][c] / a[c][c];
            for k in c..R {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut z = [0.0; R];
    for i in (0..R).rev() {
        let mut acc = b[i];
        for j in i + 1..R {
            acc -= a[i][j] * z[j];
        }
        z[i] = acc / a[i][i];
    }
    Some(z)
}

/// The largest `|ξ_i| = |L_f^i h|`, `i < ρ`, of the nominal plant `plant` over `points`
/// (the default saturation bounds of the high-gain observer are twice these).
pub fn chain_peaks<P: ControlAffine<N>, const N: usize>(
    plant: &P,
    rho: usize,
    points: &[Vec<f64>],
) -> Vec<f64> {
    let n = plant.n();
    let mut peak = vec![0.0f64; rho];
    for p in points {
        let mut x = [0.0; N];
        x[..n].copy_from_slice(&p[..n]);
        let chain = lie_f(plant, &Output(plant), &x, rho - 1);
        for (k, v) in peak.iter_mut().enumerate() {
            *v = v.max(chain[k].abs());
        }
    }
    peak
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{ArmParams, FlexArm};
    use deadzone_core::rk4::rk4_step;

    fn arm() -> FlexArm {
        FlexArm::new(ArmParams::paper(0.0)).unwrap()
    }

    fn settings(x0: [f64; 4]) -> HighGainSettings<4, 4> {
        HighGainSettings {
            epsilon: 0.01,
            bounds: [1e3; 4],
            channel: 1,
            x0,
            ts: 1e-3,
        }
    }

    /// Newton's method on `T(x) = ξ` gives the arm's exact inverse `T⁻¹` (written out in
    /// [`FlexArm::inverse_undamped`]), from a start far from the solution.
    #[test]
    fn newton_inverts_the_normal_form() {
        let arm = arm();
        let est = HighGainEstimator::<_, _, 4, 4>::new(&arm, &arm, &settings([0.0; 4])).unwrap();
        for x in [[0.3, -0.5, 0.8, 1.2], [-1.0, 2.0, -0.7, 0.1]] {
            let xi = Linearization::<4, 4>::normal_form(&arm, &x).xi;
            let got = est.invert(&xi).unwrap();
            let exact = arm.inverse_undamped(&xi);
            for i in 0..4 {
                assert!((got[i] - exact[i]).abs() < 1e-12, "{got:?} vs {exact:?}");
                assert!((got[i] - x[i]).abs() < 1e-12, "{got:?} vs {x:?}");
            }
        }
    }

    /// The arm driven by `u = sin 3t` from `x(0) ≠ x̂₀`, its link angle read exactly (channel
    /// 1 of the readings): after 1 s (100 ε) the estimate of every state is within 1e-3 of the
    /// truth (measured: 1e-9 on `x₁`, 7e-4 on the motor velocity `x₄`, the observer's lag
    /// `~ ε dμ/dt` behind `μ = β + α u`, which changes within and across periods). With the
    /// input's sign flipped in the observer (`μ = β̂ − α̂ u`) it exceeds 0.1 (0.38 measured).
    #[test]
    fn estimates_the_state_from_the_link_angle() {
        let arm = arm();
        let ts = 1e-3;
        let run = |sign: f64| {
            let mut est =
                HighGainEstimator::<_, _, 4, 4>::new(&arm, &arm, &settings([0.0; 4])).unwrap();
            let mut x = [0.05, -0.1, 0.02, 0.1];
            let mut u_prev = 0.0;
            let mut worst: f64 = 0.0;
            for k in 0..2000 {
                let mut m = [0.0; MAX_CHANNELS];
                m[1] = x[0];
                let x_hat = est.estimate(&m, sign * u_prev).unwrap();
                if k >= 1000 {
                    for i in 0..4 {
                        worst = worst.max((x_hat[i] - x[i]).abs());
                    }
                }
                let u = (3.0 * k as f64 * ts).sin();
                x = rk4_step(|_, x| arm.dynamics(x, u), 0.0, &x, ts);
                u_prev = u;
            }
            worst
        };
        let good = run(1.0);
        assert!(good < 1e-3, "{good:e}");
        let flipped = run(-1.0);
        assert!(flipped > 0.1, "{flipped:e}");
    }

    #[test]
    fn refuses_a_chain_shorter_than_the_state() {
        let damped = FlexArm::new(ArmParams::paper(0.07)).unwrap();
        let s = HighGainSettings {
            epsilon: 0.01,
            bounds: [1.0; 3],
            channel: 0,
            x0: [0.0; 4],
            ts: 1e-3,
        };
        assert!(matches!(
            HighGainEstimator::<_, _, 4, 3>::new(&damped, &damped, &s),
            Err(deadzone_core::Error::InvalidParameter { field: "R", .. })
        ));
    }

    /// The arm's chain over `[−1, 1]⁴`: `|ξ_0| = |x₁| ≤ 1`, and `ξ_2 = −(MgL/I) sin x₁ −
    /// (k_e/I)(x₁ − x₃)` reaches nearly `(MgL/I) sin 1 + 2 k_e/I` at a corner.
    #[test]
    fn peaks_of_the_arms_chain() {
        let arm = arm();
        let mut points = crate::analysis::halton_box(&[-1.0; 4], &[1.0; 4], 500);
        points.push(vec![1.0, 0.0, -1.0, 0.0]);
        let p = chain_peaks(&arm, 4, &points);
        assert!(p[0] <= 1.0 && p[0] > 0.99, "{p:?}");
        let corner = 9.8 / 1.5 * 1f64.sin() + 2.0 * 10.0 / 1.5;
        assert!((p[2] - corner).abs() < 1e-12, "{p:?}");
    }
}
