//! The extended-state (total-disturbance) observer of the robust mode, on the output `y` and
//! its derivatives, discretized exactly for a held input.
//!
//! The plant seen from its output, with relative degree `ρ = N − 1`, is
//!
//! ```text
//! y^(ρ) = β̂(x) + α̂(x) û + f,        f = (β − β̂) + α u − α̂ û        (robust.md, (R1))
//! ```
//!
//! where `β̂`, `α̂` are the nominal model's `L_f^ρ h`, `L_g L_f^{ρ−1} h` (units of `y` per
//! `s^ρ`), `û` is the actuator output the controller predicts, and `f` the *total
//! disturbance*: every model error plus the part of the deadzone the compensator has not
//! cancelled. The observer's state `s = [y, ẏ, …, y^(ρ−1), f]` (`N = ρ + 1` components)
//! follows the extended chain of integrators `ṡ = A s + b_ρ μ` with `μ = β̂ + α̂ û` held
//! over each period and `ḟ = 0`. Its exact zero-order-hold discretization over `T_s` is
//!
//! ```text
//! s_{k+1} = Φ s_k + G μ_k,   Φ_ij = T_s^(j−i)/(j−i)! (j ≥ i),   G_i = T_s^(ρ−i)/(ρ−i)! (i < ρ), G_ρ = 0   (R2)
//! ```
//!
//! (no forward-Euler truncation: a polynomial output of degree `≤ ρ` with a constant `f` is
//! followed exactly). The estimator is the *current* (filter) form, which uses `y_k` in the
//! estimate of the same instant:
//!
//! ```text
//! predict:  s̄_k = Φ ŝ_{k−1} + G μ_{k−1}
//! correct:  ŝ_k = s̄_k + M (y_k − s̄_{k,0})                                  (R3)
//! ```
//!
//! Its error `e_k = s_k − ŝ_k` obeys `e_k = (I − M C) Φ e_{k−1} + (I − M C) δ_k`, `C = e₀ᵀ`,
//! with `δ_k` the change of `f` over the period. `M = Φ⁻¹ L` where `L` places every
//! eigenvalue of `Φ − L C` (the same as those of `(I − M C) Φ`) at `λ = e^(−ω_o T_s)`: the
//! discrete image of the continuous observer polynomial `(s + ω_o)^N`. `ω_o` \[rad/s\] is the
//! observer bandwidth (tuning rule in `docs/robust.md`: a few times the tracking poles).

use num_traits::Float;

use crate::Error;

/// The extended-state observer (R1)–(R3) of order `N = ρ + 1` (`N ≥ 2`).
///
/// ```
/// use deadzone_core::Eso;
/// // ρ = 1: ẏ = μ + f with f = 2 unknown; the estimate of f converges to 2.
/// let ts = 1e-3;
/// let mut eso = Eso::<f64, 2>::new(50.0, ts, [0.0; 2]).unwrap();
/// let mut y = 0.0;
/// for _ in 0..1000 {
///     eso.correct(y).unwrap();
///     eso.predict(0.0); // μ = 0
///     y += ts * 2.0;
/// }
/// assert!((eso.disturbance() - 2.0).abs() < 1e-9);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eso<T, const N: usize> {
    /// `Φ` of (R2), upper triangular.
    phi: [[T; N]; N],
    /// `G` of (R2).
    g: [T; N],
    /// The correction gain `M` of (R3).
    pub(crate) m: [T; N],
    /// `ŝ` after a correction, `s̄` after a prediction.
    s: [T; N],
    omega: T,
    ts: T,
}

impl<T: Float, const N: usize> Eso<T, N> {
    /// An observer of bandwidth `omega_o` \[rad/s\] (finite, `> 0`) for the period `ts` \[s\]
    /// (finite, `> 0`), starting from the estimate `s0 = [y, …, y^(ρ−1), f]` (finite).
    ///
    /// Errors: [`Error::InvalidParameter`] naming `N` (must be `≥ 2`), `omega_o`, `ts` or
    /// `s0`; also `omega_o*ts` when `e^(−ω_o T_s)` underflows to 0 or rounds to 1 in `T`
    /// (the gain computation would be singular).
    pub fn new(omega_o: T, ts: T, s0: [T; N]) -> Result<Self, Error> {
        if N < 2 {
            return Err(Error::InvalidParameter {
                field: "N",
                expected: "at least 2 (the observer order is rho + 1)",
                value: N as f64,
            });
        }
        Error::check_positive("omega_o", omega_o, false)?;
        Error::check_positive("ts", ts, false)?;
        if let Some(&v) = s0.iter().find(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                field: "s0",
                expected: "finite",
                value: crate::to_f64(v),
            });
        }
        let lambda = (-(omega_o * ts)).exp();
        if !(lambda > T::zero() && lambda < T::one()) {
            return Err(Error::InvalidParameter {
                field: "omega_o*ts",
                expected: "such that exp(-omega_o*ts) is in (0, 1) in this float type",
                value: crate::to_f64(omega_o * ts),
            });
        }
        let (phi, g) = chain_zoh::<T, N>(ts);
        let m = current_gain::<T, N>(lambda, ts).ok_or(Error::InvalidParameter {
            field: "omega_o*ts",
            expected: "a value for which the observer gain is finite",
            value: crate::to_f64(omega_o * ts),
        })?;
        Ok(Self {
            phi,
            g,
            m,
            s: s0,
            omega: omega_o,
            ts,
        })
    }

    /// The measurement update of (R3) with the output `y_k`: `ŝ_k = s̄_k + M (y_k − s̄_{k,0})`.
    /// Returns the new estimate.
    ///
    /// Errors (the estimate is left unchanged): [`Error::NonFinite`] (`"y"`) for a NaN or
    /// infinite `y`; [`Error::Overflow`] (`"eso_state"`) if the corrected estimate is not finite.
    #[inline]
    pub fn correct(&mut self, y: T) -> Result<[T; N], Error> {
        let innov = y - self.s[0];
        let mut next = self.s;
        for i in 0..N {
            next[i] = next[i] + self.m[i] * innov;
        }
        if !crate::all_finite(next) {
            return Err(Error::non_finite("y", &[y], false)
                .or_else(|| Error::overflow("eso_state", &next, true))
                .unwrap_or(Error::Overflow {
                    signal: "eso_state",
                    index: None,
                    value: f64::NAN,
                }));
        }
        self.s = next;
        Ok(next)
    }

    /// The time update of (R3) with the known input `μ_k = β̂ + α̂ û` held over the period:
    /// `s̄_{k+1} = Φ ŝ_k + G μ_k`. Unchecked (a NaN propagates into the state, and the next
    /// [`correct`](Self::correct) refuses it); the robust controller checks `μ` first.
    #[inline]
    pub fn predict(&mut self, mu: T) {
        self.s = self.propagate(&self.s, mu);
    }

    /// `Φ s + G μ` without changing the observer.
    #[inline]
    pub(crate) fn propagate(&self, s: &[T; N], mu: T) -> [T; N] {
        let mut out = [T::zero(); N];
        for i in 0..N {
            let mut acc = self.g[i] * mu;
            for j in i..N {
                acc = acc + self.phi[i][j] * s[j];
            }
            out[i] = acc;
        }
        out
    }

    /// The current estimate `[ŷ, …, ŷ^(ρ−1), f̂]`.
    pub fn state(&self) -> [T; N] {
        self.s
    }

    /// The estimate `f̂` of the total disturbance (the last component), units of `y^(ρ)`.
    pub fn disturbance(&self) -> T {
        self.s[N - 1]
    }

    /// Overwrites the estimate (e.g. at a restart). Fails, keeping the estimate, on a
    /// non-finite component ([`Error::InvalidParameter`], `field: "s"`).
    pub fn reset(&mut self, s: [T; N]) -> Result<(), Error> {
        if let Some(&v) = s.iter().find(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                field: "s",
                expected: "finite",
                value: crate::to_f64(v),
            });
        }
        self.s = s;
        Ok(())
    }

    /// The correction gain `M` of (R3).
    pub fn gain(&self) -> [T; N] {
        self.m
    }

    /// `Φ` of (R2).
    pub fn transition(&self) -> [[T; N]; N] {
        self.phi
    }

    /// `G` of (R2).
    pub fn input_gain(&self) -> [T; N] {
        self.g
    }

    /// The bandwidth `ω_o` \[rad/s\].
    pub fn bandwidth(&self) -> T {
        self.omega
    }

    /// The period `T_s` \[s\] the observer was discretized for.
    pub fn period(&self) -> T {
        self.ts
    }
}

/// `Φ` and `G` of (R2): the exact zero-order-hold discretization of the extended chain.
fn chain_zoh<T: Float, const N: usize>(ts: T) -> ([[T; N]; N], [T; N]) {
    let rho = N - 1;
    // pw[k] = ts^k / k!
    let mut pw = [T::one(); N];
    for k in 1..N {
        pw[k] = pw[k - 1] * ts / T::from(k).unwrap_or_else(T::one);
    }
    let mut phi = [[T::zero(); N]; N];
    for i in 0..N {
        phi[i][i..N].copy_from_slice(&pw[..(N - i)]);
    }
    let mut g = [T::zero(); N];
    for i in 0..rho {
        g[i] = pw[rho - i];
    }
    (phi, g)
}

/// The current-estimator gain `M = Φ⁻¹ L`, with `L` from Ackermann's formula
/// `L = p(Φ) O⁻¹ e_{N−1}`, `p(z) = (z − λ)^N`, `O` the observability matrix of `(Φ, e₀ᵀ)`.
///
/// Computed in the scaled coordinates `s̃_j = T_s^j s_j`, in which `Φ̃_ij = 1/(j−i)!` does not
/// depend on `T_s` (so `O` is well conditioned), and scaled back: `M_j = M̃_j / T_s^j`.
pub(crate) fn current_gain<T: Float, const N: usize>(lambda: T, ts: T) -> Option<[T; N]> {
    let (phi, _) = chain_zoh::<T, N>(T::one());
    // O: row i = e₀ᵀ Φ̃^i.
    let mut obs = [[T::zero(); N]; N];
    let mut row = [T::zero(); N];
    row[0] = T::one();
    for i in 0..N {
        obs[i] = row;
        row = row_times(&row, &phi);
    }
    // q = O⁻¹ e_{N−1}
    let mut rhs = [T::zero(); N];
    rhs[N - 1] = T::one();
    let q = solve(obs, rhs)?;
    // L̃ = p(Φ̃) q = (Φ̃ − λI)^N q
    let mut l = q;
    for _ in 0..N {
        let mut next = [T::zero(); N];
        for i in 0..N {
            let mut acc = -lambda * l[i];
            for j in i..N {
                acc = acc + phi[i][j] * l[j];
            }
            next[i] = acc;
        }
        l = next;
    }
    // M̃ = Φ̃⁻¹ L̃ (back substitution, Φ̃ unit upper triangular)
    let mut m = [T::zero(); N];
    for i in (0..N).rev() {
        let mut acc = l[i];
        for j in i + 1..N {
            acc = acc - phi[i][j] * m[j];
        }
        m[i] = acc;
    }
    let mut scale = T::one();
    for mj in m.iter_mut() {
        *mj = *mj / scale;
        scale = scale * ts;
    }
    crate::all_finite(m).then_some(m)
}

fn row_times<T: Float, const N: usize>(row: &[T; N], a: &[[T; N]; N]) -> [T; N] {
    let mut out = [T::zero(); N];
    for j in 0..N {
        let mut acc = T::zero();
        for i in 0..N {
            acc = acc + row[i] * a[i][j];
        }
        out[j] = acc;
    }
    out
}

/// Gaussian elimination with partial pivoting; `None` if singular.
pub(crate) fn solve<T: Float, const N: usize>(mut a: [[T; N]; N], mut b: [T; N]) -> Option<[T; N]> {
    for c in 0..N {
        let mut p = c;
        for r in c + 1..N {
            if a[r][c].abs() > a[p][c].abs() {
                p = r;
            }
        }
        if a[p][c] == T::zero() || !a[p][c].is_finite() {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..N {
            let f = a[r][c] / a[c][c];
            for k in c..N {
                a[r][k] = a[r][k] - f * a[c][k];
            }
            b[r] = b[r] - f * b[c];
        }
    }
    let mut x = [T::zero(); N];
    for i in (0..N).rev() {
        let mut acc = b[i];
        for j in i + 1..N {
            acc = acc - a[i][j] * x[j];
        }
        x[i] = acc / a[i][i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `(I − M C) Φ` has the characteristic polynomial `(z − λ)^N`: by Cayley–Hamilton,
    /// `((I − M C) Φ − λ I)^N = 0`, and `(I − MC)Φ − λI` is not 0 itself.
    fn error_matrix<const N: usize>(eso: &Eso<f64, N>) -> [[f64; N]; N] {
        let phi = eso.transition();
        let m = eso.gain();
        let mut a = phi;
        for i in 0..N {
            for j in 0..N {
                a[i][j] = phi[i][j] - m[i] * phi[0][j];
            }
        }
        a
    }

    fn check_poles<const N: usize>(omega: f64, ts: f64) {
        let eso = Eso::<f64, N>::new(omega, ts, [0.0; N]).unwrap();
        let lambda = (-omega * ts).exp();
        let mut a = error_matrix(&eso);
        for i in 0..N {
            a[i][i] -= lambda;
        }
        // Work in the scaled coordinates so that the entries are O(1).
        let d: [f64; N] = core::array::from_fn(|j| ts.powi(j as i32));
        let mut s = a;
        for i in 0..N {
            for j in 0..N {
                s[i][j] = a[i][j] * d[i] / d[j];
            }
        }
        let mut p = s;
        for _ in 1..N {
            let mut q = [[0.0; N]; N];
            for i in 0..N {
                for j in 0..N {
                    for k in 0..N {
                        q[i][j] += p[i][k] * s[k][j];
                    }
                }
            }
            p = q;
        }
        for row in p {
            for v in row {
                assert!(v.abs() < 1e-9, "N = {N}: residual {v:e}");
            }
        }
        assert!(s.iter().flatten().any(|v| v.abs() > 1e-3));
    }

    #[test]
    fn poles_are_placed() {
        check_poles::<2>(50.0, 1e-3);
        check_poles::<3>(150.0, 1e-3);
        check_poles::<4>(200.0, 1e-3);
        check_poles::<5>(300.0, 1e-3);
        check_poles::<6>(100.0, 1e-2);
    }

    /// (R2) is exact: the output `y = t³/6·c + t²/2·a + t` of `y''' = μ + f` with `μ = 1`,
    /// `f = 2` is followed from the true initial state to rounding (the rounding of `y`,
    /// about 1e-16, reaches `f̂` through `M_ρ ~ 1/T_s³`: hence 1e-6), over 5000 steps.
    /// With forward Euler's `Φ = I + A T_s`, `G = T_s b_ρ` the same test fails.
    #[test]
    fn exact_on_polynomial() {
        let ts = 1e-3;
        let (a, mu, f) = (0.5, 1.0, 2.0);
        let c = mu + f;
        let y = |t: f64| c * t * t * t / 6.0 + a * t * t / 2.0 + t;
        let mut eso = Eso::<f64, 4>::new(200.0, ts, [0.0, 1.0, a, f]).unwrap();
        for k in 0..5000 {
            let t = k as f64 * ts;
            let s = eso.correct(y(t)).unwrap();
            let truth = [y(t), 1.0 + a * t + c * t * t / 2.0, a + c * t, f];
            for i in 0..4 {
                assert!(
                    (s[i] - truth[i]).abs() < 1e-6 * (1.0 + truth[i].abs()),
                    "k = {k}, i = {i}: {} vs {}",
                    s[i],
                    truth[i]
                );
            }
            eso.predict(mu);
        }
    }

    /// From a wrong start the error shrinks as `λ^k` times a polynomial of degree `N − 1`
    /// in `k`: after `k` steps with `ω_o T_s k = 20` it is below `1e-4` of its start, and
    /// the estimate of a constant disturbance converges; with the correction's sign flipped
    /// it does not.
    #[test]
    fn converges_on_constant_disturbance() {
        let ts = 1e-3;
        let run = |flip: bool| {
            let mut eso = Eso::<f64, 3>::new(100.0, ts, [0.0; 3]).unwrap();
            if flip {
                eso.m = eso.m.map(|v| -v);
            }
            // ÿ = μ + f, f = −3, μ = 1 + 0.5 t: simulate the chain exactly (it is linear).
            let mut x = [0.1, -0.2, -3.0];
            for k in 0..200 {
                let mu = 1.0 + 0.5 * k as f64 * ts;
                let s = eso.correct(x[0]);
                if s.is_err() {
                    return f64::INFINITY;
                }
                eso.predict(mu);
                x = eso.propagate(&x, mu);
            }
            (eso.correct(x[0]).map(|s| s[2]).unwrap_or(f64::INFINITY) - -3.0).abs()
        };
        assert!(run(false) < 1e-3 * 3.0, "{}", run(false));
        let flipped = run(true);
        assert!(flipped.is_nan() || flipped >= 1.0, "flipped: {flipped}");
    }

    /// A ramp in `f` (`ḟ = c`) leaves the estimate a bounded, constant lag behind: the ISS
    /// gain of the observer is finite, and the lag scales as `1/ω_o` (the continuous
    /// observer's `N c / ω_o`).
    #[test]
    fn ramp_lag_is_bounded_and_shrinks_with_bandwidth() {
        let ts = 1e-3;
        let lag = |omega: f64| {
            let mut eso = Eso::<f64, 3>::new(omega, ts, [0.0; 3]).unwrap();
            let c = 10.0;
            // ÿ = f, f = c t: y = c t³/6.
            let mut worst: f64 = 0.0;
            let mut last = 0.0;
            for k in 0..4000 {
                let t = k as f64 * ts;
                let s = eso.correct(c * t * t * t / 6.0).unwrap();
                last = c * t - s[2];
                worst = worst.max(last.abs());
                eso.predict(0.0);
            }
            (worst, last)
        };
        let (w1, l1) = lag(50.0);
        let (w2, l2) = lag(200.0);
        assert!((l1 - 3.0 * 10.0 / 50.0).abs() < 0.05 * 0.6, "{l1}");
        assert!((l2 - 3.0 * 10.0 / 200.0).abs() < 0.05 * 0.15, "{l2}");
        assert!(w1 < 1.0 && w2 < 0.3, "{w1} {w2}");
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(Eso::<f64, 1>::new(10.0, 1e-3, [0.0]).is_err());
        assert!(Eso::<f64, 3>::new(-1.0, 1e-3, [0.0; 3]).is_err());
        assert!(Eso::<f64, 3>::new(10.0, 0.0, [0.0; 3]).is_err());
        assert!(Eso::<f64, 3>::new(10.0, 1e-3, [0.0, f64::NAN, 0.0]).is_err());
        assert!(Eso::<f64, 3>::new(1e6, 1.0, [0.0; 3]).is_err());
        assert!(Eso::<f32, 3>::new(1e-9, 1e-3, [0.0; 3]).is_err());
        let mut e = Eso::<f64, 3>::new(10.0, 1e-3, [0.0; 3]).unwrap();
        assert!(matches!(
            e.correct(f64::NAN),
            Err(Error::NonFinite { signal: "y", .. })
        ));
        assert_eq!(e.state(), [0.0; 3]);
    }
}
