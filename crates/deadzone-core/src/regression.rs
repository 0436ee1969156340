//! Identification of the deadzone widths from the actuator's input equation, apart from the
//! disturbance observer: recursive least squares on
//!
//! ```text
//! v_k = φ_kᵀ c + dᵀ X(v_k),     X(v) = [1, 0] (v ≥ 0), [0, −1] (v < 0)            (R4)
//! ```
//!
//! which holds whenever `|v_k| ≥ m` with `m` at least the largest possible width: then `v`
//! is outside the band, `u_k = N(v_k) = v_k − dᵀX(v_k)`, and `u_k = φ_kᵀ c` is the plant's
//! input equation, linear in its coefficients `c` (for the arm's motor side over one hold
//! interval, `u_k = J (x₄,k+1 − x₄,k)/T_s − k_e δ̄_k − b ε̄_k` with `δ = x₁ − x₃`,
//! `ε = x₂ − x₄` averaged by the trapezoid rule: `φ = [Δx₄/T_s, −δ̄, −ε̄]`, `c = [J, k_e, b]`).
//! Samples with `|v_k| < m`, where `u` may be 0, are skipped. The width estimates never see
//! the observer's estimate, so the observer cannot absorb them (robust.md, section 3).
//!
//! With `θ = [c; d]`, `ψ_k = [φ_k; X(v_k)]` and forgetting factor `λ ∈ (0, 1]`:
//!
//! ```text
//! ε_k = v_k − ψ_kᵀ θ̂_k,   K_k = S_k ψ_k / (λ + ψ_kᵀ S_k ψ_k)
//! θ̂_{k+1} = θ̂_k + K_k ε_k,   S_{k+1} = (S_k − K_k ψ_kᵀ S_k) / λ                     (R5)
//! d̂_k = proj_[0, d_max](θ̂_{k,d})
//! ```
//!
//! The projection acts on what the compensator receives, not inside the recursion: clipping
//! `θ̂` itself would leave a bias that least squares removes only as `k₀/k`.
//!
//! `S` is stored in blocks (`c`–`c`, `c`–`d`, `d`–`d`) so that `P` (the number of plant
//! coefficients) is the only dimension the caller names.

use num_traits::Float;

use crate::Error;

/// The recursive least-squares width identifier (R4)–(R5) with `P` plant coefficients.
///
/// ```
/// use deadzone_core::InputRegression;
/// // u = 2·φ (one plant coefficient, c = 2), widths 0.3 / 0.1, bounds 0.5; a wide initial
/// // covariance, so that the prior c = 1, d = 0 biases the estimates by about 1e-8 only.
/// let mut id = InputRegression::<f64, 1>::new([1.0], [0.0, 0.0], [0.5, 0.5])
///     .unwrap()
///     .covariance([1e6], [1e6, 1e6])
///     .unwrap();
/// for k in 0..200 {
///     let phi = (k as f64 * 0.1).sin();
///     let u = 2.0 * phi;
///     let v = if u >= 0.0 { u + 0.3 } else { u - 0.1 };
///     id.update(v, [phi]).unwrap();
/// }
/// assert!((id.dhat()[0] - 0.3).abs() < 1e-6 && (id.dhat()[1] - 0.1).abs() < 1e-6);
/// assert!((id.coefficients()[0] - 2.0).abs() < 1e-6);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputRegression<T, const P: usize> {
    c: [T; P],
    d: [T; 2],
    s_cc: [[T; P]; P],
    s_cd: [[T; 2]; P],
    s_dd: [[T; 2]; 2],
    d_max: [T; 2],
    margin: T,
    forgetting: T,
}

impl<T: Float, const P: usize> InputRegression<T, P> {
    /// An identifier starting from the nominal coefficients `c0` and widths `d0` (reported
    /// projected onto the bounds), with the projection bounds `d_max` (`> 0`). Defaults: the margin `m`
    /// is `max(d_max)`, no forgetting (`λ = 1`), initial covariance `S₀ = I`.
    ///
    /// Errors: [`Error::InvalidParameter`] for a non-finite `c0[i]` or `d0[i]` (`"c0"`,
    /// `"d0"`), or a `d_max[i]` not finite and `> 0`.
    pub fn new(c0: [T; P], d0: [T; 2], d_max: [T; 2]) -> Result<Self, Error> {
        finite("c0", &c0)?;
        finite("d0", &d0)?;
        Error::check_positive("d_max[0]", d_max[0], false)?;
        Error::check_positive("d_max[1]", d_max[1], false)?;
        let mut s_cc = [[T::zero(); P]; P];
        for (i, row) in s_cc.iter_mut().enumerate() {
            row[i] = T::one();
        }
        Ok(Self {
            c: c0,
            d: d0,
            s_cc,
            s_cd: [[T::zero(); 2]; P],
            s_dd: [[T::one(), T::zero()], [T::zero(), T::one()]],
            d_max,
            margin: d_max[0].max(d_max[1]),
            forgetting: T::one(),
        })
    }

    /// The initial covariance `S₀ = diag(s_c, s_d)`: the prior variance of each coefficient
    /// and each width (units²; all finite and `> 0`).
    pub fn covariance(mut self, s_c: [T; P], s_d: [T; 2]) -> Result<Self, Error> {
        for v in s_c {
            Error::check_positive("covariance.c", v, false)?;
        }
        for v in s_d {
            Error::check_positive("covariance.d", v, false)?;
        }
        self.s_cc = [[T::zero(); P]; P];
        for i in 0..P {
            self.s_cc[i][i] = s_c[i];
        }
        self.s_cd = [[T::zero(); 2]; P];
        self.s_dd = [[s_d[0], T::zero()], [T::zero(), s_d[1]]];
        Ok(self)
    }

    /// The margin `m`: samples with `|v| < m` are skipped. It must be at least the largest
    /// true width for (R4) to hold; [`new`](Self::new) sets `max(d_max)`. Finite, `≥ 0`.
    pub fn margin(mut self, m: T) -> Result<Self, Error> {
        self.margin = Error::check_positive("margin", m, true)?;
        Ok(self)
    }

    /// The forgetting factor `λ ∈ (0, 1]` of (R5) (1: ordinary least squares).
    pub fn forgetting(mut self, lambda: T) -> Result<Self, Error> {
        if !(lambda > T::zero() && lambda <= T::one()) {
            return Err(Error::InvalidParameter {
                field: "forgetting",
                expected: "in (0, 1]",
                value: crate::to_f64(lambda),
            });
        }
        self.forgetting = lambda;
        Ok(self)
    }

    /// One step of (R5) with the command `v_k` and the plant regressor `φ_k` of the same
    /// hold interval. Returns `Ok(false)` (nothing changed) when `|v_k| < m`.
    ///
    /// Errors (nothing changed): [`Error::NonFinite`] for `v` or `phi[i]`;
    /// [`Error::Overflow`] (`"regression"`) when the update is not finite.
    pub fn update(&mut self, v: T, phi: [T; P]) -> Result<bool, Error> {
        if let Some(e) =
            Error::non_finite("v", &[v], false).or_else(|| Error::non_finite("phi", &phi, true))
        {
            return Err(e);
        }
        if v.abs() < self.margin {
            return Ok(false);
        }
        let x = if v >= T::zero() {
            [T::one(), T::zero()]
        } else {
            [T::zero(), -T::one()]
        };
        // g = S ψ, in blocks.
        let mut g_c = [T::zero(); P];
        for i in 0..P {
            let mut acc = T::zero();
            for j in 0..P {
                acc = acc + self.s_cc[i][j] * phi[j];
            }
            g_c[i] = acc + self.s_cd[i][0] * x[0] + self.s_cd[i][1] * x[1];
        }
        let mut g_d = [T::zero(); 2];
        for a in 0..2 {
            let mut acc = self.s_dd[a][0] * x[0] + self.s_dd[a][1] * x[1];
            for j in 0..P {
                acc = acc + self.s_cd[j][a] * phi[j];
            }
            g_d[a] = acc;
        }
        let den = self.forgetting + crate::dot(&phi, &g_c) + crate::dot(&x, &g_d);
        let eps = v - crate::dot(&phi, &self.c) - crate::dot(&x, &self.d);
        let mut next = *self;
        for i in 0..P {
            next.c[i] = self.c[i] + g_c[i] / den * eps;
        }
        let mut d = self.d;
        for a in 0..2 {
            d[a] = d[a] + g_d[a] / den * eps;
        }
        let lam = self.forgetting;
        for i in 0..P {
            for j in 0..P {
                next.s_cc[i][j] = (self.s_cc[i][j] - g_c[i] * g_c[j] / den) / lam;
            }
            for a in 0..2 {
                next.s_cd[i][a] = (self.s_cd[i][a] - g_c[i] * g_d[a] / den) / lam;
            }
        }
        for a in 0..2 {
            for b in 0..2 {
                next.s_dd[a][b] = (self.s_dd[a][b] - g_d[a] * g_d[b] / den) / lam;
            }
        }
        let ok = crate::all_finite(next.c)
            & crate::all_finite(d)
            & next.s_cc.iter().all(|r| crate::all_finite(*r))
            & next.s_cd.iter().all(|r| crate::all_finite(*r))
            & next.s_dd.iter().all(|r| crate::all_finite(*r));
        if !ok {
            return Err(Error::Overflow {
                signal: "regression",
                index: None,
                value: crate::to_f64(den),
            });
        }
        next.d = d;
        *self = next;
        Ok(true)
    }

    /// The width estimates `d̂ = [d̂₊, d̂₋]`, projected onto `[0, d_max]`.
    pub fn dhat(&self) -> [T; 2] {
        project(self.d, self.d_max)
    }

    /// The least-squares widths before the projection.
    pub fn dhat_unprojected(&self) -> [T; 2] {
        self.d
    }

    /// The estimates `ĉ` of the plant's input-equation coefficients.
    pub fn coefficients(&self) -> [T; P] {
        self.c
    }

    /// The projection bounds `d_max`.
    pub fn bounds(&self) -> [T; 2] {
        self.d_max
    }

    /// The diagonal of the covariance of `d̂` (how well the widths are determined so far).
    pub fn width_variance(&self) -> [T; 2] {
        [self.s_dd[0][0], self.s_dd[1][1]]
    }
}

fn finite<T: Float>(field: &'static str, v: &[T]) -> Result<(), Error> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(&x) => Err(Error::InvalidParameter {
            field,
            expected: "finite",
            value: crate::to_f64(x),
        }),
        None => Ok(()),
    }
}

/// The projection onto `[0, d_max]`, componentwise.
#[inline]
pub(crate) fn project<T: Float>(d: [T; 2], d_max: [T; 2]) -> [T; 2] {
    [
        d[0].max(T::zero()).min(d_max[0]),
        d[1].max(T::zero()).min(d_max[1]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(k: usize) -> (f64, [f64; 2]) {
        let t = k as f64 * 0.01;
        let phi = [(0.7 * t).sin() * 3.0, (1.9 * t).cos()];
        (0.8 * phi[0] - 2.0 * phi[1], phi)
    }

    /// Exact data identify the widths and the coefficients; a flipped sign of the basis
    /// (`X₋ = +1`) would give `d̂₋` the opposite sign and be projected to 0.
    #[test]
    fn identifies_exact_data() {
        let mut id = InputRegression::<f64, 2>::new([0.0, 0.0], [0.0; 2], [0.5, 0.5])
            .unwrap()
            .covariance([1e6, 1e6], [1e6, 1e6])
            .unwrap();
        let mut used = 0;
        for k in 0..2000 {
            let (u, phi) = data(k);
            let v = if u >= 0.0 { u + 0.35 } else { u - 0.07 };
            used += usize::from(id.update(v, phi).unwrap());
        }
        assert!(used > 1000 && used < 2000, "{used}");
        let d = id.dhat();
        assert!(
            (d[0] - 0.35).abs() < 1e-6 && (d[1] - 0.07).abs() < 1e-6,
            "{d:?}"
        );
        let c = id.coefficients();
        assert!(
            (c[0] - 0.8).abs() < 1e-6 && (c[1] + 2.0).abs() < 1e-6,
            "{c:?}"
        );
    }

    /// The least-squares Lyapunov function `V_k = θ̃_kᵀ S_k⁻¹ θ̃_k` (with `θ̃ = θ − θ̂`)
    /// does not grow on exact data: `V_{k+1} = V_k − (ψ_kᵀθ̃_k)²/(1 + ψ_kᵀS_kψ_k)` for
    /// `λ = 1` (with the sign of `ε` flipped, the estimate walks away and `V` grows).
    #[test]
    fn lyapunov_function_does_not_grow() {
        let lyap = |id: &InputRegression<f64, 1>| {
            let theta = [0.8, 0.35, 0.07];
            let est = [id.c[0], id.d[0], id.d[1]];
            let e: [f64; 3] = core::array::from_fn(|i| theta[i] - est[i]);
            let s = [
                [id.s_cc[0][0], id.s_cd[0][0], id.s_cd[0][1]],
                [id.s_cd[0][0], id.s_dd[0][0], id.s_dd[0][1]],
                [id.s_cd[0][1], id.s_dd[1][0], id.s_dd[1][1]],
            ];
            // S⁻¹ e by solving S z = e.
            let z = crate::observer::solve(s, e).unwrap();
            crate::dot(&e, &z)
        };
        let mut id = InputRegression::<f64, 1>::new([0.0], [0.0; 2], [0.5, 0.5])
            .unwrap()
            .covariance([10.0], [1.0, 1.0])
            .unwrap();
        let v0 = lyap(&id);
        let mut v_prev = v0;
        for k in 0..300 {
            let phi = 3.0 * (k as f64 * 0.05).sin();
            let u = 0.8 * phi;
            let v = if u >= 0.0 { u + 0.35 } else { u - 0.07 };
            id.update(v, [phi]).unwrap();
            let now = lyap(&id);
            assert!(
                now <= v_prev * (1.0 + 1e-9) + 1e-15,
                "k = {k}: {v_prev} -> {now}"
            );
            v_prev = now;
        }
        // With exact data θ̃_k = S_k S₀⁻¹ θ̃₀, so V decays like 1/k.
        assert!(v_prev < 0.05 * v0, "{v0} -> {v_prev}");
    }

    /// The projection keeps `d̂` in `[0, d_max]` whatever the data say.
    #[test]
    fn projection_bounds() {
        let mut id = InputRegression::<f64, 2>::new([0.0, 0.0], [0.9, -1.0], [0.5, 0.3]).unwrap();
        assert_eq!(id.dhat(), [0.5, 0.0]);
        for k in 0..500 {
            let (u, phi) = data(k);
            // Widths the bounds do not admit: 1.0 and −0.4.
            let v = if u >= 0.0 { u + 1.0 } else { u + 0.4 };
            id.update(v, phi).unwrap();
            let d = id.dhat();
            assert!(
                (0.0..=0.5).contains(&d[0]) && (0.0..=0.3).contains(&d[1]),
                "{d:?}"
            );
        }
        assert_eq!(id.dhat(), [0.5, 0.0]);
    }

    /// Samples inside the margin are skipped, and bad inputs are refused without change.
    #[test]
    fn margin_and_errors() {
        let mut id = InputRegression::<f64, 1>::new([1.0], [0.1, 0.1], [0.5, 0.5]).unwrap();
        let before = id;
        assert_eq!(id.update(0.49, [1.0]), Ok(false));
        assert_eq!(id, before);
        assert!(matches!(
            id.update(f64::NAN, [1.0]),
            Err(Error::NonFinite { signal: "v", .. })
        ));
        assert!(matches!(
            id.update(1.0, [f64::INFINITY]),
            Err(Error::NonFinite {
                signal: "phi",
                index: Some(0),
                ..
            })
        ));
        assert_eq!(id, before);
        assert!(InputRegression::<f64, 1>::new([1.0], [0.1, 0.1], [0.0, 0.5]).is_err());
        assert!(id.forgetting(1.5).is_err() && id.margin(-1.0).is_err());
        assert!(id.covariance([0.0], [1.0, 1.0]).is_err());
    }
}
