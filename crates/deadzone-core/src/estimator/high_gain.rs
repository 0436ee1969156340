//! Khalil's high-gain observer of the output chain, discretized exactly for the control
//! period, its estimate saturated against peaking.

use num_traits::Float;

use crate::Error;

/// The high-gain observer of the chain of `R = ρ` integrators from the output `y`:
///
/// ```text
/// ξ̇_i = ξ_{i+1}  (i < ρ − 1),   ξ̇_{ρ−1} = μ + δ,   y = ξ_0,     μ = β̂(x̂) + α̂(x̂) û
/// ```
///
/// (0-based: `ξ = [y, ẏ, …, y^(ρ−1)]`), with `μ` the nominal model's `L_f^ρ h + L_g L_f^{ρ−1} h û`
/// for the input `û` believed applied, and `δ` what the model misses. The continuous observer
/// (Khalil) is
///
/// ```text
/// dξ̂/dt = A ξ̂ + b μ + H (y − ξ̂_0),   H_i = a_{i+1} / ε^{i+1},   a_j = C(ρ, j)
/// ```
///
/// with `a_j` the coefficients of the Hurwitz polynomial `(s + 1)^ρ = s^ρ + a_1 s^{ρ−1} + … + a_ρ`,
/// so that the error `e = ξ − ξ̂` obeys `ė = (A − H C) e + b δ` with
/// `det(sI − A + H C) = (s + 1/ε)^ρ`: every pole at `−1/ε`, and an initial error peaks in
/// `ξ̂_i` like `1/ε^i` before it decays.
///
/// **Discretization.** Over one period with `μ` held (zero-order hold) the chain is exact:
///
/// ```text
/// ξ_{k+1} = Φ ξ_k + G μ_k,   Φ_ij = T_s^(j−i)/(j−i)!  (j ≥ i),   G_i = T_s^(ρ−i)/(ρ−i)!
/// ```
///
/// and the observer is its current (filter) form, which uses `y_k` in the estimate of instant
/// `k`:
///
/// ```text
/// predict:   ξ̄_k = Φ ξ̂_{k−1} + G μ_{k−1}
/// correct:   ξ̂_k = ξ̄_k + K (y_k − ξ̄_{k,0})
/// saturate:  ξ̂ˢ_{k,i} = min(max(ξ̂_{k,i}, −M_i), M_i)
/// ```
///
/// Its error obeys `e_k = (I − K C) Φ e_{k−1}` (for `δ = 0`); `K = Φ⁻¹ L` with `L` placing
/// every eigenvalue of `Φ − L C` (those of `(I − K C) Φ`) at `λ = e^{−T_s/ε}`. The discrete
/// error dynamics then have the characteristic polynomial `(z − e^{−T_s/ε})^ρ` of
/// `e^{(A − H C) T_s}`, the exact zero-order-hold discretization of the continuous error
/// dynamics (the matrices themselves cannot be equal: a correction by samples changes `Φ` by
/// the rank-one `L C` only). So the discrete observer is stable for every `ε > 0` and
/// `T_s > 0` (`0 ≤ λ < 1`), is exact on a polynomial output of degree `< ρ + 1` with `δ = 0`,
/// and `K → T_s H` for `T_s ≪ ε`; forward Euler, `ξ̂_{k+1} = ξ̂_k + T_s (A ξ̂_k + b μ_k + H ·)`,
/// has every pole at `1 − T_s/ε` and diverges for `ε < T_s/2`. For `ε ≪ T_s`, `λ → 0`: the
/// deadbeat observer (finite differences of the last `ρ` samples), the highest gain a sampled
/// observer has.
///
/// **Saturation** (Khalil's construction against peaking): the estimate handed out is
/// saturated at `±M_i`, bounds above the largest `|ξ_i|` of the region the loop works in, so
/// the peaking of `ξ̂` never reaches the controller. The observer's own state `ξ̂` is not
/// saturated: its error dynamics stay the linear ones above.
///
/// ```
/// use deadzone_core::estimator::HighGain;
/// // ÿ = μ = 2 from y(0) = 1, ẏ(0) = 0.5; the observer starts at 0 and finds the velocity.
/// let ts = 1e-3;
/// let mut hg = HighGain::<f64, 2>::new(0.01, ts, [10.0, 10.0], [0.0; 2]).unwrap();
/// let mut xi = [1.0, 0.5];
/// for _ in 0..500 {
///     hg.correct(xi[0]).unwrap();
///     hg.predict(2.0);
///     xi = [xi[0] + ts * xi[1] + ts * ts, xi[1] + 2.0 * ts];
/// }
/// assert!((hg.correct(xi[0]).unwrap()[1] - xi[1]).abs() < 1e-9);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HighGain<T, const R: usize> {
    /// `Φ`, upper triangular.
    phi: [[T; R]; R],
    /// `G`.
    g: [T; R],
    /// The correction gain `K`.
    pub(crate) k: [T; R],
    /// The saturation bounds `M_i`.
    bounds: [T; R],
    /// `ξ̂` after a correction, `ξ̄` after a prediction (unsaturated).
    s: [T; R],
    epsilon: T,
    ts: T,
}

impl<T: Float, const R: usize> HighGain<T, R> {
    /// The observer of `ε` \[s\] at the period `T_s` \[s\], with the saturation bounds `M_i`
    /// (units of `y^(i)`) and the initial estimate `ξ̂₀` (unsaturated), before its first
    /// sample.
    ///
    /// Errors ([`Error::InvalidParameter`]): `R` must be at least 1; `epsilon` and `ts`
    /// finite and `> 0`; `bounds` finite and `> 0`; `xi0` finite; and `epsilon`, when
    /// `e^{−T_s/ε}` rounds to 1 in `T` (the correction vanishes and the discrete observer
    /// is not asymptotically stable), or when the gain is not finite in `T`.
    pub fn new(epsilon: T, ts: T, bounds: [T; R], xi0: [T; R]) -> Result<Self, Error> {
        if R == 0 {
            return Err(Error::InvalidParameter {
                field: "R",
                expected: "at least 1 (the relative degree)",
                value: 0.0,
            });
        }
        Error::check_positive("epsilon", epsilon, false)?;
        Error::check_positive("ts", ts, false)?;
        for &m in &bounds {
            Error::check_positive("bounds", m, false)?;
        }
        if let Some(&v) = xi0.iter().find(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                field: "xi0",
                expected: "finite",
                value: crate::to_f64(v),
            });
        }
        let unstable = Error::InvalidParameter {
            field: "epsilon",
            expected: "small enough against ts that exp(-ts/epsilon) < 1 in this float type (a stable discrete observer)",
            value: crate::to_f64(epsilon),
        };
        let lambda = (-(ts / epsilon)).exp();
        if !(lambda >= T::zero() && lambda < T::one()) {
            return Err(unstable);
        }
        let (phi, g) = chain::<T, R>(ts);
        let k = crate::observer::current_gain::<T, R>(lambda, ts).ok_or(unstable)?;
        Ok(Self {
            phi,
            g,
            k,
            bounds,
            s: xi0,
            epsilon,
            ts,
        })
    }

    /// The correction with the output `y_k`: `ξ̂_k = ξ̄_k + K (y_k − ξ̄_{k,0})`. Returns the
    /// saturated estimate `ξ̂ˢ_k`.
    ///
    /// Errors (the observer is left unchanged): [`Error::NonFinite`] (`"y"`) for a NaN or
    /// infinite `y`; [`Error::Overflow`] (`"xi_hat"`) if the corrected estimate is not
    /// finite.
    #[inline]
    pub fn correct(&mut self, y: T) -> Result<[T; R], Error> {
        if let Some(e) = Error::non_finite("y", &[y], false) {
            return Err(e);
        }
        let innovation = y - self.s[0];
        let mut next = self.s;
        for i in 0..R {
            next[i] = next[i] + self.k[i] * innovation;
        }
        if let Some(e) = Error::overflow("xi_hat", &next, true) {
            return Err(e);
        }
        self.s = next;
        Ok(self.estimate())
    }

    /// The prediction with `μ_k = β̂ + α̂ û` held over the period: `ξ̄_{k+1} = Φ ξ̂_k + G μ_k`.
    /// Unchecked: a NaN `μ` propagates into the state, and the next
    /// [`correct`](Self::correct) refuses it.
    #[inline]
    pub fn predict(&mut self, mu: T) {
        let mut out = [T::zero(); R];
        for i in 0..R {
            let mut acc = self.g[i] * mu;
            for j in i..R {
                acc = acc + self.phi[i][j] * self.s[j];
            }
            out[i] = acc;
        }
        self.s = out;
    }

    /// The saturated estimate `ξ̂ˢ_i = min(max(ξ̂_i, −M_i), M_i)`: what a controller reads.
    #[inline]
    pub fn estimate(&self) -> [T; R] {
        let mut out = self.s;
        for i in 0..R {
            out[i] = out[i].max(-self.bounds[i]).min(self.bounds[i]);
        }
        out
    }

    /// The observer's own state `ξ̂` (unsaturated).
    pub fn state(&self) -> [T; R] {
        self.s
    }

    /// Restarts at `ξ̂₀`. Fails, keeping the state, on a non-finite component
    /// ([`Error::InvalidParameter`], `field: "xi0"`).
    pub fn reset(&mut self, xi0: [T; R]) -> Result<(), Error> {
        if let Some(&v) = xi0.iter().find(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                field: "xi0",
                expected: "finite",
                value: crate::to_f64(v),
            });
        }
        self.s = xi0;
        Ok(())
    }

    /// The discrete correction gain `K`.
    pub fn gain(&self) -> [T; R] {
        self.k
    }

    /// The continuous gains `H_i = C(ρ, i + 1) / ε^(i + 1)` the discrete observer stands for.
    pub fn continuous_gain(&self) -> [T; R] {
        let mut h = [T::zero(); R];
        let (mut binomial, mut power) = (T::one(), T::one());
        for i in 0..R {
            // C(ρ, i + 1) = C(ρ, i) (ρ − i) / (i + 1)
            binomial = binomial * T::from(R - i).unwrap_or_else(T::one)
                / T::from(i + 1).unwrap_or_else(T::one);
            power = power * self.epsilon;
            h[i] = binomial / power;
        }
        h
    }

    /// The discrete pole `λ = e^{−T_s/ε}` (of multiplicity `ρ`).
    pub fn pole(&self) -> T {
        (-(self.ts / self.epsilon)).exp()
    }

    /// `Φ`.
    pub fn transition(&self) -> [[T; R]; R] {
        self.phi
    }

    /// `G`.
    pub fn input_gain(&self) -> [T; R] {
        self.g
    }

    /// The saturation bounds `M_i`.
    pub fn bounds(&self) -> [T; R] {
        self.bounds
    }

    /// `ε` \[s\].
    pub fn epsilon(&self) -> T {
        self.epsilon
    }

    /// The period `T_s` \[s\] it was discretized for.
    pub fn period(&self) -> T {
        self.ts
    }
}

/// `Φ` and `G` of the chain of `R` integrators with its input held over `ts`.
fn chain<T: Float, const R: usize>(ts: T) -> ([[T; R]; R], [T; R]) {
    let mut phi = [[T::zero(); R]; R];
    let mut g = [T::zero(); R];
    let mut p = T::one(); // ts^j / j!
    for j in 0..=R {
        if j > 0 {
            p = p * ts / T::from(j).unwrap_or_else(T::one);
        }
        for i in 0..R {
            if i + j < R {
                phi[i][i + j] = p;
            } else if i + j == R {
                g[i] = p;
            }
        }
    }
    (phi, g)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `(I − K C) Φ` has the characteristic polynomial `(z − λ)^R`: by Cayley–Hamilton
    /// `((I − K C) Φ − λ I)^R = 0` (in the scaled coordinates `ξ_j T_s^j`, where the entries
    /// are of order 1), and `(I − K C) Φ − λ I` is not 0 itself.
    fn check_poles<const R: usize>(epsilon: f64, ts: f64) {
        let hg = HighGain::<f64, R>::new(epsilon, ts, [1.0; R], [0.0; R]).unwrap();
        let (phi, k, lambda) = (hg.transition(), hg.gain(), hg.pole());
        let d: [f64; R] = core::array::from_fn(|j| ts.powi(j as i32));
        let s: [[f64; R]; R] = core::array::from_fn(|i| {
            core::array::from_fn(|j| {
                let a = phi[i][j] - k[i] * phi[0][j] - if i == j { lambda } else { 0.0 };
                a * d[i] / d[j]
            })
        });
        let mut p = s;
        for _ in 1..R {
            p = core::array::from_fn(|i| {
                core::array::from_fn(|j| (0..R).map(|l| p[i][l] * s[l][j]).sum())
            });
        }
        for v in p.iter().flatten() {
            assert!(
                v.abs() < 1e-9,
                "R = {R}, epsilon = {epsilon}: residual {v:e}"
            );
        }
        if R > 1 {
            assert!(s.iter().flatten().any(|v| v.abs() > 1e-3));
        }
    }

    #[test]
    fn poles_are_placed() {
        check_poles::<1>(0.01, 1e-3);
        check_poles::<2>(0.005, 1e-3);
        check_poles::<3>(0.02, 1e-3);
        check_poles::<4>(0.01, 1e-3);
        check_poles::<4>(1e-4, 1e-3);
        check_poles::<5>(0.05, 1e-2);
    }

    /// For `T_s ≪ ε` the discrete gain is the continuous one times the period, `K_i → T_s H_i`
    /// with `H_i = C(ρ, i + 1)/ε^(i + 1)`: a gain of the wrong sign or power fails this.
    #[test]
    fn the_gain_tends_to_the_continuous_one() {
        let (epsilon, ts) = (1.0, 1e-4);
        let hg = HighGain::<f64, 4>::new(epsilon, ts, [1.0; 4], [0.0; 4]).unwrap();
        assert_eq!(hg.continuous_gain(), [4.0, 6.0, 4.0, 1.0]);
        for (k, h) in hg.gain().iter().zip(hg.continuous_gain()) {
            assert!((k / (ts * h) - 1.0).abs() < 1e-3, "{k} against {}", ts * h);
        }
        let hg = HighGain::<f32, 3>::new(0.5, 1e-3, [1.0; 3], [0.0; 3]).unwrap();
        let h = hg.continuous_gain();
        assert_eq!(h, [6.0, 12.0, 8.0]);
        for (k, h) in hg.gain().iter().zip(h) {
            assert!(
                (k / (1e-3 * h) - 1.0).abs() < 1e-2,
                "{k} against {}",
                1e-3 * h
            );
        }
    }

    /// The chain `y''' = μ` with `μ = 2` from `ξ(0) = [0.3, −0.2, 1]`, the observer from 0:
    /// the output is the cubic `y(t)`, and the estimate of every derivative converges to its
    /// value (exactly, as the discretization is exact on it), in `f64` and `f32`.
    #[test]
    fn a_known_chain_is_estimated() {
        let (ts, mu, x0) = (1e-3, 2.0, [0.3, -0.2, 1.0]);
        let truth = |t: f64| {
            [
                x0[0] + x0[1] * t + x0[2] * t * t / 2.0 + mu * t * t * t / 6.0,
                x0[1] + x0[2] * t + mu * t * t / 2.0,
                x0[2] + mu * t,
            ]
        };
        let mut hg = HighGain::<f64, 3>::new(0.01, ts, [1e3; 3], [0.0; 3]).unwrap();
        let mut hg32 = HighGain::<f32, 3>::new(0.01, ts as f32, [1e3; 3], [0.0; 3]).unwrap();
        for k in 0..=1000 {
            let x = truth(k as f64 * ts);
            let (e, e32) = (
                hg.correct(x[0]).unwrap(),
                hg32.correct(x[0] as f32).unwrap(),
            );
            if k == 1000 {
                for i in 0..3 {
                    assert!(
                        (e[i] - x[i]).abs() < 1e-8,
                        "f64 xi[{i}]: {} vs {}",
                        e[i],
                        x[i]
                    );
                    let err = (f64::from(e32[i]) - x[i]).abs();
                    assert!(err < [1e-5, 2e-3, 0.3][i], "f32 xi[{i}]: {err:e}");
                }
            }
            hg.predict(mu);
            hg32.predict(mu as f32);
        }
    }

    /// A sinusoid `y = sin(ω t)` of the chain `ÿ = −ω² y`, `μ` sampled and held: the velocity is
    /// estimated to the hold's error; with the correction's sign flipped the estimate diverges.
    #[test]
    fn a_flipped_gain_diverges() {
        let (ts, w) = (1e-3, 3.0);
        let run = |flip: bool| {
            let mut hg = HighGain::<f64, 2>::new(0.02, ts, [1e300; 2], [0.0; 2]).unwrap();
            if flip {
                hg.k = hg.k.map(|v| -v);
            }
            let mut worst: f64 = 0.0;
            for k in 0..3000 {
                let t = k as f64 * ts;
                let Ok(e) = hg.correct((w * t).sin()) else {
                    return f64::INFINITY;
                };
                if k > 500 {
                    worst = worst.max((e[1] - w * (w * t).cos()).abs());
                }
                hg.predict(-w * w * (w * t).sin());
            }
            worst
        };
        let ok = run(false);
        assert!(ok < 0.02, "{ok}");
        let flipped = run(true);
        assert!(flipped.is_nan() || flipped > 1e6, "flipped: {flipped}");
    }

    /// From an initial error at small `ε` the estimate peaks (`ξ̂_i` of order `1/T_s^i` in the
    /// first steps); the saturated estimate stays within `±M_i` at every step, and once the
    /// observer has converged the saturation is inactive.
    fn check_saturation<T: Float + core::fmt::Debug>() {
        let c = |v: f64| T::from(v).unwrap();
        let ts = c(1e-3);
        let bounds = [c(2.0), c(5.0), c(50.0)];
        let mut hg = HighGain::<T, 3>::new(c(2e-3), ts, bounds, [T::zero(); 3]).unwrap();
        let mut peak = [T::zero(); 3];
        for k in 0..200 {
            // y = 1 from t = 0: ξ = [1, 0, 0], the observer starts at 0.
            let sat = hg.correct(T::one()).unwrap();
            let raw = hg.state();
            for i in 0..3 {
                peak[i] = peak[i].max(raw[i].abs());
                assert!(sat[i].abs() <= bounds[i], "k = {k}: {sat:?}");
            }
            if k >= 100 {
                assert_eq!(sat, raw, "k = {k}");
                assert!((sat[0] - T::one()).abs() < c(1e-4) && sat[2].abs() < c(1e-2));
            }
            hg.predict(T::zero());
        }
        assert!(
            peak[1] > c(100.0) && peak[2] > c(1e4),
            "no peaking: {peak:?}"
        );
    }

    #[test]
    fn saturation_bounds_the_peaking() {
        check_saturation::<f64>();
        check_saturation::<f32>();
    }

    #[test]
    fn refuses_bad_parameters() {
        let b = [1.0f64; 3];
        let field = |r: Result<HighGain<f64, 3>, Error>| match r {
            Err(Error::InvalidParameter { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(field(HighGain::new(0.0, 1e-3, b, [0.0; 3])), "epsilon");
        assert_eq!(field(HighGain::new(f64::NAN, 1e-3, b, [0.0; 3])), "epsilon");
        assert_eq!(field(HighGain::new(0.01, -1e-3, b, [0.0; 3])), "ts");
        assert_eq!(
            field(HighGain::new(0.01, 1e-3, [1.0, 0.0, 1.0], [0.0; 3])),
            "bounds"
        );
        assert_eq!(
            field(HighGain::new(0.01, 1e-3, b, [0.0, f64::NAN, 0.0])),
            "xi0"
        );
        // exp(−T_s/ε) rounds to 1: no correction, not a stable observer.
        assert_eq!(field(HighGain::new(1e20, 1e-3, b, [0.0; 3])), "epsilon");
        assert!(matches!(
            HighGain::<f32, 2>::new(1e6, 1e-3, [1.0; 2], [0.0; 2]),
            Err(Error::InvalidParameter {
                field: "epsilon",
                ..
            })
        ));
        assert!(HighGain::<f64, 0>::new(0.01, 1e-3, [], []).is_err());
        // ε ≪ T_s is the deadbeat observer, stable.
        assert_eq!(
            HighGain::<f64, 3>::new(1e-9, 1e-3, b, [0.0; 3])
                .unwrap()
                .pole(),
            0.0
        );
        let mut hg = HighGain::<f64, 3>::new(0.01, 1e-3, b, [0.5; 3]).unwrap();
        assert!(matches!(
            hg.correct(f64::NAN),
            Err(Error::NonFinite { signal: "y", .. })
        ));
        assert_eq!(hg.state(), [0.5; 3]);
        assert!(hg.reset([f64::INFINITY; 3]).is_err());
        assert_eq!(hg.state(), [0.5; 3]);
    }
}
