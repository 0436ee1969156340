//! The adaptive estimator of the deadzone widths: the corrected tuning law (34) of
//! docs/errata.md E6, discretized by forward Euler per control period.

use num_traits::Float;

use crate::Error;

/// The robust width-tuning law (docs/errata.md E6, docs/scenario.md):
///
/// ```text
/// d̂̇ = −α(x) Γ X(w) σ − Γ k_e ‖z̃‖ d̂,      σ = z̃ᵀPb
/// d̂_{k+1} = d̂_k + T_s ( −α Γ X(w_k) σ_k − Γ k_e ‖z̃_k‖ d̂_k )
/// ```
///
/// `Γ = diag(γ₊, γ₋)` (units: width² per (error·s) so that `d̃ᵀΓ⁻¹d̃` is an energy of
/// `z̃ᵀPz̃`'s units), `k_e ≥ 0` is the e-modification gain (`k_e = k α ‖Pb‖` in the paper's
/// notation); `k_e = 0` gives the ideal law, for which `V̇ = −z̃ᵀQz̃`. Optional bounds project
/// `d̂` onto `[0, d_max]` after each step.
///
/// ```
/// use deadzone_core::WidthEstimator;
/// let est = WidthEstimator::new([2.0, 2.0], 0.0).unwrap();
/// // w ≥ 0 (X = [1, 0]) with the output lagging (σ < 0): d̂₊ grows.
/// let d = est.update([0.0, 0.0], [1.0, 0.0], -0.5, 0.5, 1.0, 0.01).unwrap();
/// assert_eq!(d, [0.01, 0.0]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WidthEstimator<T> {
    gamma: [T; 2],
    k_e: T,
    d_max: Option<[T; 2]>,
}

impl<T: Float> WidthEstimator<T> {
    /// An estimator with adaptation gains `Γ = diag(gamma)` (`> 0`) and e-modification gain
    /// `k_e ≥ 0`, without bounds.
    pub fn new(gamma: [T; 2], k_e: T) -> Result<Self, Error> {
        Error::check_positive("gamma[0]", gamma[0], false)?;
        Error::check_positive("gamma[1]", gamma[1], false)?;
        Error::check_positive("k_e", k_e, true)?;
        Ok(Self {
            gamma,
            k_e,
            d_max: None,
        })
    }

    /// Adds the projection of `d̂` onto `[0, d_max]` after each update (`d_max > 0`).
    pub fn with_bounds(mut self, d_max: [T; 2]) -> Result<Self, Error> {
        Error::check_positive("d_max[0]", d_max[0], false)?;
        Error::check_positive("d_max[1]", d_max[1], false)?;
        self.d_max = Some(d_max);
        Ok(self)
    }

    /// The adaptation gains `Γ = diag(γ₊, γ₋)`.
    pub fn gamma(&self) -> [T; 2] {
        self.gamma
    }

    /// The e-modification gain `k_e`.
    pub fn k_e(&self) -> T {
        self.k_e
    }

    /// The projection bounds, if any.
    pub fn bounds(&self) -> Option<[T; 2]> {
        self.d_max
    }

    /// The continuous-time rate `d̂̇ = −α Γ X σ − Γ k_e ‖z̃‖ d̂` (corrected (34)).
    ///
    /// `basis` is `X(w)`, `sigma = z̃ᵀPb`, `ztilde_norm = ‖z̃‖`, `alpha = α(x)`.
    #[inline]
    pub fn rate(&self, dhat: [T; 2], basis: [T; 2], sigma: T, ztilde_norm: T, alpha: T) -> [T; 2] {
        let mut r = [T::zero(); 2];
        for i in 0..2 {
            r[i] = -alpha * self.gamma[i] * basis[i] * sigma
                - self.gamma[i] * self.k_e * ztilde_norm * dhat[i];
        }
        r
    }

    /// One forward-Euler step of [`rate`](Self::rate) over `ts` seconds, then the projection
    /// onto `[0, d_max]` if bounds are set:
    ///
    /// ```text
    /// d̂_{k+1} = proj( d̂_k + T_s (−α Γ X(w_k) σ_k − Γ k_e ‖z̃_k‖ d̂_k) )
    /// ```
    ///
    /// Refuses the update (the caller keeps `d̂_k`) with
    /// - [`Error::NonFinite`] naming the first non-finite input, in the order `dhat[i]`,
    ///   `basis[i]`, `sigma`, `ztilde_norm`, `alpha`;
    /// - [`Error::InvalidParameter`] (`field: "ts"`) when `ts` is not finite and `> 0`;
    /// - [`Error::Overflow`] (`signal: "dhat_next"`) when finite inputs give a non-finite
    ///   `d̂_{k+1}`. This is checked before the projection, which would otherwise turn a NaN
    ///   into `0` and an infinity into `d_max` without a trace.
    ///
    /// ```
    /// use deadzone_core::{Error, WidthEstimator};
    /// let est = WidthEstimator::new([1e300, 1e300], 0.0).unwrap();
    /// let e = est.update([0.0; 2], [1.0, 0.0], -1e300, 1.0, 1.0, 1e-3).unwrap_err();
    /// assert!(matches!(e, Error::Overflow { signal: "dhat_next", index: Some(0), .. }));
    /// ```
    #[inline]
    pub fn update(
        &self,
        dhat: [T; 2],
        basis: [T; 2],
        sigma: T,
        ztilde_norm: T,
        alpha: T,
        ts: T,
    ) -> Result<[T; 2], Error> {
        let next = self.euler(dhat, basis, sigma, ztilde_norm, alpha, ts);
        // Every input reaches both components of `next` through products and sums, so a
        // non-finite input makes `next` non-finite: one test covers inputs and overflow.
        if crate::all_finite(next) & (ts > T::zero()) {
            Ok(self.project(next))
        } else {
            Err(update_error(
                dhat,
                basis,
                sigma,
                ztilde_norm,
                alpha,
                ts,
                next,
            ))
        }
    }

    /// `d̂_k + T_s · rate`, before the projection (no check).
    #[inline]
    pub(crate) fn euler(
        &self,
        dhat: [T; 2],
        basis: [T; 2],
        sigma: T,
        ztilde_norm: T,
        alpha: T,
        ts: T,
    ) -> [T; 2] {
        let r = self.rate(dhat, basis, sigma, ztilde_norm, alpha);
        [dhat[0] + ts * r[0], dhat[1] + ts * r[1]]
    }

    /// The projection onto `[0, d_max]` (the identity without bounds).
    #[inline]
    pub(crate) fn project(&self, mut next: [T; 2]) -> [T; 2] {
        if let Some(max) = self.d_max {
            for i in 0..2 {
                next[i] = next[i].max(T::zero()).min(max[i]);
            }
        }
        next
    }
}

/// Why [`WidthEstimator::update`] refused: the first bad input, else the overflow.
#[cold]
#[inline(never)]
fn update_error<T: Float>(
    dhat: [T; 2],
    basis: [T; 2],
    sigma: T,
    ztilde_norm: T,
    alpha: T,
    ts: T,
    next: [T; 2],
) -> Error {
    Error::non_finite("dhat", &dhat, true)
        .or_else(|| Error::non_finite("basis", &basis, true))
        .or_else(|| Error::non_finite("sigma", &[sigma], false))
        .or_else(|| Error::non_finite("ztilde_norm", &[ztilde_norm], false))
        .or_else(|| Error::non_finite("alpha", &[alpha], false))
        .or_else(|| Error::check_positive("ts", ts, false).err())
        .unwrap_or_else(|| next_overflow(next))
}

/// [`Error::Overflow`] of `d̂_{k+1}`, for a caller whose every other check passed (so a
/// component of `next` is not finite): the first such component.
pub(crate) fn next_overflow<T: Float>(next: [T; 2]) -> Error {
    let i = usize::from(next[0].is_finite());
    Error::Overflow {
        signal: "dhat_next",
        index: Some(i),
        value: crate::to_f64(next[i]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_gains() {
        assert!(WidthEstimator::new([0.0, 1.0], 0.0).is_err());
        assert!(WidthEstimator::new([1.0, f64::NAN], 0.0).is_err());
        assert!(WidthEstimator::new([1.0, 1.0], -1.0).is_err());
        let e = WidthEstimator::new([1.0, 1.0], 0.0).unwrap();
        assert!(e.with_bounds([0.0, 1.0]).is_err());
    }

    /// The sign that makes the parameter loop stable (E6): with u = w − d̃ᵀX(w), a positive
    /// d̃₊ (widths underestimated) drives z̃ negative, so σ < 0, and the law must raise d̂₊.
    #[test]
    fn gradient_sign_is_corrected() {
        let e = WidthEstimator::new([1.0, 1.0], 0.0).unwrap();
        let r = e.rate([0.0, 0.0], [1.0, 0.0], -1.0, 1.0, 3.0);
        assert_eq!(r, [3.0, 0.0]);
        // w < 0: X = [0, −1], the output overshoots downward (σ > 0): d̂₋ must grow.
        let r = e.rate([0.0, 0.0], [0.0, -1.0], 1.0, 1.0, 3.0);
        assert_eq!(r, [0.0, 3.0]);
    }

    /// The leakage pulls d̂ towards zero with rate Γ k_e ‖z̃‖, and is not sign-flipped (E6).
    #[test]
    fn leakage_shrinks() {
        let e = WidthEstimator::new([2.0, 0.5], 0.1).unwrap();
        let r = e.rate([1.0, 1.0], [1.0, 0.0], 0.0, 3.0, 1.0);
        assert!((r[0] - -0.6).abs() < 1e-15 && (r[1] - -0.15).abs() < 1e-15);
    }

    #[test]
    fn projection_clamps() {
        let e = WidthEstimator::new([1.0, 1.0], 0.0)
            .unwrap()
            .with_bounds([0.5, 0.5])
            .unwrap();
        assert_eq!(
            e.update([0.4, 0.1], [1.0, 0.0], -100.0, 1.0, 1.0, 0.1),
            Ok([0.5, 0.1])
        );
        assert_eq!(
            e.update([0.4, 0.1], [0.0, -1.0], -100.0, 1.0, 1.0, 0.1),
            Ok([0.4, 0.0])
        );
    }
}
