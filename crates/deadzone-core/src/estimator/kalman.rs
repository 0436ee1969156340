//! The numerics of a discrete extended Kalman filter (docs/sensing.md, "The extended Kalman
//! filter"): the model's prediction and Jacobians are the caller's.
//!
//! Written here rather than taken from `adskalman` or `kfilter`: both need `nalgebra` in the
//! firmware build, `adskalman`'s process model has no control input, and both invert the
//! innovation covariance as a matrix. With independent channels (a diagonal `R`, which is
//! what separate encoders give), sequential scalar updates are the same estimate with no
//! inverse at all, `O(N²)` a channel, in `f32` or `f64`, without allocation.

use num_traits::Float;

use crate::Error;

/// The estimate `x̂` of `N` states and its covariance `P` (symmetric, `N × N`).
///
/// A step of the filter, at each control instant `k`:
///
/// ```text
/// predict:  x̂⁻ = F(x̂, u)            (the model over one period, by the caller)
///           P⁻ = Φ P Φᵀ + Q          Φ = ∂F/∂x at x̂
/// update:   for each channel i, in order, with r_i > 0, H_i = ∂c_i/∂x at x̂⁻:
///           ν_i = (m_i − c_i(x̂⁻)) − H_i (x̂ − x̂⁻)        (against the channels before i)
///           s = H_i P H_iᵀ + r_i,  k = P H_iᵀ / s
///           x̂ ← x̂ + k ν_i,  P ← (I − k H_i) P (I − k H_i)ᵀ + k r_i kᵀ   (Joseph form)
/// ```
///
/// The sequential update equals the batch update `K = P⁻Hᵀ(HP⁻Hᵀ + R)⁻¹` with `R` diagonal.
/// The Joseph form is computed as `P − k gᵀ − g kᵀ + s k kᵀ` with `g = P H_iᵀ`, the same
/// matrix for a symmetric `P`, and symmetric by construction.
///
/// States past the plant's own (a plant of `n < N` states in an array of `N`) stay at 0
/// with zero covariance when `P₀`, `Φ` and `Q` are zero there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kalman<T, const N: usize> {
    x: [T; N],
    p: [[T; N]; N],
}

impl<T: Float, const N: usize> Kalman<T, N> {
    /// The filter at `x̂₀` with covariance `P₀` (finite, its variances `P₀,ii ≥ 0`).
    pub fn new(x0: [T; N], p0: [[T; N]; N]) -> Result<Self, Error> {
        if let Some(e) = Error::non_finite("x0", &x0, true) {
            return Err(e);
        }
        for row in &p0 {
            if let Some(e) = Error::non_finite("p0", row, true) {
                return Err(e);
            }
        }
        for i in 0..N {
            Error::check_positive("p0", p0[i][i], true)?;
        }
        Ok(Self { x: x0, p: p0 })
    }

    /// The estimate `x̂`.
    pub fn state(&self) -> &[T; N] {
        &self.x
    }

    /// Its covariance `P`.
    pub fn covariance(&self) -> &[[T; N]; N] {
        &self.p
    }

    /// The prediction: `x̂⁻ = x_pred` (the model's step from `x̂`), `P⁻ = Φ P Φᵀ + Q`.
    /// Unchecked: a NaN in `x_pred`, `Φ` or `Q` propagates into the filter (use
    /// [`try_predict`](Self::try_predict) for inputs from outside).
    pub fn predict(&mut self, x_pred: [T; N], phi: &[[T; N]; N], q: &[[T; N]; N]) {
        // A = Φ P, then P⁻ = A Φᵀ + Q.
        let mut a = [[T::zero(); N]; N];
        for i in 0..N {
            for j in 0..N {
                let mut s = T::zero();
                for l in 0..N {
                    s = s + phi[i][l] * self.p[l][j];
                }
                a[i][j] = s;
            }
        }
        for i in 0..N {
            for j in 0..N {
                let mut s = q[i][j];
                for l in 0..N {
                    s = s + a[i][l] * phi[j][l];
                }
                self.p[i][j] = s;
            }
        }
        self.x = x_pred;
    }

    /// [`predict`](Self::predict) after checking its inputs: every entry of `x_pred`, `Φ`
    /// and `Q` finite ([`Error::NonFinite`]: `"x_pred"`, `"phi"`, `"q"`, the index that of the
    /// row-major entry `i N + j`), the variances `Q_ii ≥ 0` ([`Error::InvalidParameter`],
    /// `"q"`), and a finite `P⁻` ([`Error::Overflow`], `"p"`). A refused prediction leaves the
    /// filter unchanged.
    pub fn try_predict(
        &mut self,
        x_pred: [T; N],
        phi: &[[T; N]; N],
        q: &[[T; N]; N],
    ) -> Result<(), Error> {
        if let Some(e) = Error::non_finite("x_pred", &x_pred, true) {
            return Err(e);
        }
        for (signal, m) in [("phi", phi), ("q", q)] {
            for (i, row) in m.iter().enumerate() {
                if let Some(Error::NonFinite { index, value, .. }) =
                    Error::non_finite(signal, row, true)
                {
                    return Err(Error::NonFinite {
                        signal,
                        index: index.map(|j| i * N + j),
                        value,
                    });
                }
            }
        }
        for i in 0..N {
            Error::check_positive("q", q[i][i], true)?;
        }
        let before = *self;
        self.predict(x_pred, phi, q);
        for (i, row) in self.p.iter().enumerate() {
            if let Some(Error::Overflow { index, value, .. }) = Error::overflow("p", row, true) {
                *self = before;
                return Err(Error::Overflow {
                    signal: "p",
                    index: index.map(|j| i * N + j),
                    value,
                });
            }
        }
        Ok(())
    }

    /// The update with `M` scalar channels: `residual[i] = m_i − c_i(x̂⁻)` at the predicted
    /// `x̂⁻` (the current estimate), `h[i] = ∂c_i/∂x` there, `r[i] > 0` the channel's
    /// variance. A refused update (a non-positive `r`, a non-finite result) leaves the filter
    /// unchanged.
    pub fn update<const M: usize>(
        &mut self,
        residual: &[T; M],
        h: &[[T; N]; M],
        r: &[T; M],
    ) -> Result<(), Error> {
        self.update_channels(residual, h, r)
    }

    /// [`update`](Self::update) with the channels as slices of one length `M` (a count known
    /// at run time): the same arithmetic. Refused, leaving the filter unchanged, when the
    /// lengths differ ([`Error::WrongLength`], `"h"` or `"r"`, with `rho` the length of
    /// `residual`), when an input is not finite ([`Error::NonFinite`]: `"residual"`, `"h"`
    /// with the row-major index `i N + j`, `"r"`), for a variance `r_i ≤ 0`
    /// ([`Error::InvalidParameter`], `"r"`), or when the result is not finite
    /// ([`Error::Overflow`], `"x_hat"` or `"p"`).
    pub fn update_channels(&mut self, residual: &[T], h: &[[T; N]], r: &[T]) -> Result<(), Error> {
        let m = residual.len();
        for (field, len) in [("h", h.len()), ("r", r.len())] {
            if len != m {
                return Err(Error::WrongLength { field, len, rho: m });
            }
        }
        if let Some(e) = Error::non_finite("residual", residual, true) {
            return Err(e);
        }
        for (i, row) in h.iter().enumerate() {
            if let Some(Error::NonFinite { value, index, .. }) = Error::non_finite("h", row, true) {
                return Err(Error::NonFinite {
                    signal: "h",
                    index: index.map(|j| i * N + j),
                    value,
                });
            }
        }
        let (prior, mut x, mut p) = (self.x, self.x, self.p);
        for i in 0..m {
            Error::check_positive("r", r[i], false)?;
            let hi = &h[i];
            let mut nu = residual[i];
            for j in 0..N {
                nu = nu - hi[j] * (x[j] - prior[j]);
            }
            let mut g = [T::zero(); N];
            for j in 0..N {
                let mut s = T::zero();
                for l in 0..N {
                    s = s + p[j][l] * hi[l];
                }
                g[j] = s;
            }
            let mut s = r[i];
            for j in 0..N {
                s = s + hi[j] * g[j];
            }
            let k = g.map(|gj| gj / s);
            for j in 0..N {
                x[j] = x[j] + k[j] * nu;
            }
            for j in 0..N {
                for l in 0..N {
                    p[j][l] = p[j][l] - k[j] * g[l] - g[j] * k[l] + s * k[j] * k[l];
                }
            }
        }
        if let Some(e) = Error::overflow("x_hat", &x, true) {
            return Err(e);
        }
        for (i, row) in p.iter().enumerate() {
            if let Some(Error::Overflow { index, value, .. }) = Error::overflow("p", row, true) {
                return Err(Error::Overflow {
                    signal: "p",
                    index: index.map(|j| i * N + j),
                    value,
                });
            }
        }
        self.x = x;
        self.p = p;
        Ok(())
    }

    /// Restarts at `x̂₀`, `P₀`.
    pub fn reset(&mut self, x0: [T; N], p0: [[T; N]; N]) {
        self.x = x0;
        self.p = p0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn identity<const N: usize>(d: f64) -> [[f64; N]; N] {
        core::array::from_fn(|i| core::array::from_fn(|j| if i == j { d } else { 0.0 }))
    }

    /// One scalar state, one channel: the textbook numbers `k = p/(p + r)`,
    /// `x̂ = x̂⁻ + k (m − x̂⁻)`, `p = (1 − k) p`. A flipped sign in the gain, the innovation or
    /// the covariance update changes them.
    #[test]
    fn scalar_update_is_the_textbook_one() {
        let mut kf = Kalman::new([1.0], [[4.0]]).unwrap();
        kf.predict([1.0], &[[1.0]], &[[0.0]]);
        kf.update(&[3.0 - 1.0], &[[1.0]], &[1.0]).unwrap();
        let k = 4.0 / 5.0;
        assert!((kf.state()[0] - (1.0 + k * 2.0)).abs() < 1e-15);
        assert!((kf.covariance()[0][0] - (1.0 - k) * 4.0).abs() < 1e-15);
    }

    /// Sequential scalar updates equal the batch update with a diagonal `R`, computed here
    /// with the 2×2 inverse written out.
    #[test]
    fn sequential_equals_batch() {
        let p0 = [[2.0, 0.3, 0.1], [0.3, 1.0, -0.2], [0.1, -0.2, 0.5]];
        let h = [[1.0, 0.5, 0.0], [0.0, -1.0, 2.0]];
        let (res, r) = ([0.4, -0.3], [0.2, 0.1]);
        let mut kf = Kalman::new([0.0; 3], p0).unwrap();
        kf.update(&res, &h, &r).unwrap();
        // Batch: S = H P Hᵀ + R, K = P Hᵀ S⁻¹.
        let pht: [[f64; 2]; 3] = core::array::from_fn(|i| {
            core::array::from_fn(|c| (0..3).map(|l| p0[i][l] * h[c][l]).sum())
        });
        let mut s = [[0.0; 2]; 2];
        for a in 0..2 {
            for b in 0..2 {
                s[a][b] = (0..3).map(|l| h[a][l] * pht[l][b]).sum::<f64>()
                    + if a == b { r[a] } else { 0.0 };
            }
        }
        let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
        let si = [
            [s[1][1] / det, -s[0][1] / det],
            [-s[1][0] / det, s[0][0] / det],
        ];
        let k: [[f64; 2]; 3] = core::array::from_fn(|i| {
            core::array::from_fn(|c| (0..2).map(|b| pht[i][b] * si[b][c]).sum())
        });
        for i in 0..3 {
            let xi: f64 = (0..2).map(|c| k[i][c] * res[c]).sum();
            assert!((kf.state()[i] - xi).abs() < 1e-14, "x[{i}]");
            for j in 0..3 {
                let kh: f64 = (0..2).map(|c| k[i][c] * pht[j][c]).sum();
                assert!(
                    (kf.covariance()[i][j] - (p0[i][j] - kh)).abs() < 1e-14,
                    "P[{i}][{j}]"
                );
            }
        }
    }

    /// `P⁻ = Φ P Φᵀ + Q` for a known Φ.
    #[test]
    fn prediction_propagates_the_covariance() {
        let mut kf = Kalman::new([0.0; 2], identity(1.0)).unwrap();
        let phi = [[1.0, 0.1], [0.0, 1.0]];
        kf.predict([5.0, 6.0], &phi, &identity(0.5));
        assert_eq!(kf.state(), &[5.0, 6.0]);
        let p = kf.covariance();
        assert!((p[0][0] - (1.0 + 0.01 + 0.5)).abs() < 1e-15);
        assert!((p[0][1] - 0.1).abs() < 1e-15 && (p[1][0] - 0.1).abs() < 1e-15);
        assert!((p[1][1] - 1.5).abs() < 1e-15);
    }

    /// A constant-velocity target seen through noisy positions: the velocity is estimated.
    #[test]
    fn estimates_an_unmeasured_velocity() {
        let ts = 1e-2f32;
        let mut kf = Kalman::new([0.0f32; 2], [[1.0, 0.0], [0.0, 10.0]]).unwrap();
        let phi = [[1.0, ts], [0.0, 1.0]];
        let q = [[0.0, 0.0], [0.0, 1e-6]];
        for k in 1..500 {
            let x = *kf.state();
            kf.predict([x[0] + ts * x[1], x[1]], &phi, &q);
            let m = 3.0 * k as f32 * ts;
            kf.update(&[m - kf.state()[0]], &[[1.0, 0.0]], &[1e-4])
                .unwrap();
        }
        assert!((kf.state()[1] - 3.0).abs() < 1e-2, "{:?}", kf.state());
    }

    #[test]
    fn refuses_a_non_positive_variance_and_keeps_its_state() {
        let mut kf = Kalman::new([1.0, 2.0], identity(1.0)).unwrap();
        let before = kf;
        assert!(kf.update(&[1.0], &[[1.0, 0.0]], &[0.0]).is_err());
        assert_eq!(kf, before);
        assert!(Kalman::new([f64::NAN, 0.0], identity(1.0)).is_err());
    }

    /// `try_predict` computes what `predict` does, and refuses a NaN, a negative variance and
    /// an overflow, each leaving the filter as it was.
    #[test]
    fn try_predict_checks_and_keeps_the_filter() {
        let phi = [[1.0, 0.1], [0.0, 1.0]];
        let mut a = Kalman::new([0.0; 2], identity(1.0)).unwrap();
        let mut b = a;
        a.predict([5.0, 6.0], &phi, &identity(0.5));
        b.try_predict([5.0, 6.0], &phi, &identity(0.5)).unwrap();
        assert_eq!(a, b);
        let before = b;
        let mut bad_phi = phi;
        bad_phi[1][0] = f64::NAN;
        let e = b
            .try_predict([0.0; 2], &bad_phi, &identity(0.5))
            .unwrap_err();
        assert!(
            matches!(
                e,
                Error::NonFinite {
                    signal: "phi",
                    index: Some(2),
                    ..
                }
            ),
            "{e}"
        );
        let e = b.try_predict([0.0; 2], &phi, &identity(-0.5)).unwrap_err();
        assert!(
            matches!(e, Error::InvalidParameter { field: "q", .. }),
            "{e}"
        );
        let e = b
            .try_predict([f64::INFINITY, 0.0], &phi, &identity(0.5))
            .unwrap_err();
        assert!(matches!(
            e,
            Error::NonFinite {
                signal: "x_pred",
                index: Some(0),
                ..
            }
        ));
        let e = b
            .try_predict([0.0; 2], &identity(1e200), &identity(0.0))
            .unwrap_err();
        assert!(matches!(e, Error::Overflow { signal: "p", .. }), "{e}");
        assert_eq!(b, before);
        assert!(Kalman::new([0.0; 2], identity(-1.0)).is_err());
    }

    /// The update of channels given as slices is the const-generic one, bit for bit, and
    /// refuses lengths that differ and non-finite inputs without changing the filter.
    #[test]
    fn update_channels_is_update() {
        let p0 = [[2.0f32, 0.3, 0.1], [0.3, 1.0, -0.2], [0.1, -0.2, 0.5]];
        let h = [[1.0, 0.5, 0.0], [0.0, -1.0, 2.0]];
        let (res, r) = ([0.4, -0.3], [0.2, 0.1]);
        let mut a = Kalman::new([0.1, 0.2, 0.3], p0).unwrap();
        let mut b = a;
        a.update(&res, &h, &r).unwrap();
        b.update_channels(&res, &h, &r).unwrap();
        assert_eq!(a, b);
        let before = b;
        let e = b.update_channels(&res, &h[..1], &r).unwrap_err();
        assert!(
            matches!(
                e,
                Error::WrongLength {
                    field: "h",
                    len: 1,
                    rho: 2
                }
            ),
            "{e}"
        );
        let mut bad = h;
        bad[1][2] = f32::NAN;
        let e = b.update_channels(&res, &bad, &r).unwrap_err();
        assert!(
            matches!(
                e,
                Error::NonFinite {
                    signal: "h",
                    index: Some(5),
                    ..
                }
            ),
            "{e}"
        );
        let e = b.update_channels(&[f32::NAN, 0.0], &h, &r).unwrap_err();
        assert!(
            matches!(
                e,
                Error::NonFinite {
                    signal: "residual",
                    ..
                }
            ),
            "{e}"
        );
        assert!(b.update_channels(&res, &h, &[0.2, -0.1]).is_err());
        assert_eq!(b, before);
    }
}
