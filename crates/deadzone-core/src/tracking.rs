//! The linear part of the design: the tracking law (31), the linearizing input (27) and the
//! reference model (32), for a chain of `R` integrators (the Brunovsky form of relative
//! degree `R`).

use num_traits::Float;

use crate::{dot, rk4::rk4_step, Error};

/// The tracking law `r = −F ξ + r_d`, eq. (31), with `F = [F₀, …, F_{R−1}]` the ascending
/// coefficients of the closed-loop characteristic polynomial `s^R + F_{R−1}s^{R−1} + … + F₀`.
#[inline]
pub fn tracking_input<T: Float, const R: usize>(f: &[T; R], xi: &[T; R], r_d: T) -> T {
    -dot(f, xi) + r_d
}

/// The feedback-linearizing command `w = (r − β(x)) / α(x)`, eq. (27).
#[inline]
pub fn linearizing_input<T: Float>(r: T, alpha: T, beta: T) -> T {
    (r - beta) / alpha
}

/// The reference model `ż_m = (A − bF) z_m + b r_d`, eq. (32), in Brunovsky form: the model
/// the feedback-linearized plant is made to follow. Its DC gain from `r_d` to `z_m1` is `1/F₀`.
///
/// ```
/// use deadzone_core::ReferenceModel;
/// let m = ReferenceModel::new([2.0, 3.0]).unwrap(); // (s + 1)(s + 2)
/// assert_eq!(m.derivative(&[1.0, 0.5], 4.0), [0.5, 4.0 - 2.0 - 1.5]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceModel<T, const R: usize> {
    f: [T; R],
}

impl<T: Float, const R: usize> ReferenceModel<T, R> {
    /// A reference model with feedback gains `F` (all finite; Hurwitz stability is the
    /// designer's business, see the `deadzone` crate's `design` module).
    pub fn new(f: [T; R]) -> Result<Self, Error> {
        for v in f {
            if !v.is_finite() {
                return Err(Error::InvalidParameter {
                    field: "F",
                    expected: "finite",
                    value: crate::to_f64(v),
                });
            }
        }
        Ok(Self { f })
    }

    /// The gains `F`.
    pub fn gains(&self) -> &[T; R] {
        &self.f
    }

    /// `ż_m = A z_m + b (−F z_m + r_d)`.
    #[inline]
    pub fn derivative(&self, zm: &[T; R], r_d: T) -> [T; R] {
        let mut d = [T::zero(); R];
        d[..R - 1].copy_from_slice(&zm[1..]);
        d[R - 1] = tracking_input(&self.f, zm, r_d);
        d
    }

    /// One classical RK4 step over `h` with `r_d` sampled at `t`, `t + h/2` and `t + h`.
    ///
    /// Unchecked: a NaN or `±∞` in `zm`, `h` or `r_d` propagates into the result. For a
    /// caller that checks its own state (the simulator bounds `z_m` after every step);
    /// otherwise use [`try_rk4_step`](Self::try_rk4_step).
    #[inline]
    pub fn rk4_step(&self, zm: &[T; R], t: T, h: T, r_d: impl Fn(T) -> T) -> [T; R] {
        rk4_step(|t, z| self.derivative(z, r_d(t)), t, zm, h)
    }

    /// [`rk4_step`](Self::rk4_step) with its inputs and result checked: the same result
    /// bit for bit when it succeeds; otherwise an error and nothing to commit, in the order
    /// - [`Error::NonFinite`] for `zm[i]`, then `t`;
    /// - [`Error::InvalidParameter`] (`field: "h"`) when `h` is not finite and `> 0`;
    /// - [`Error::NonFinite`] (`signal: "r_d"`) when a sample `r_d(t)`, `r_d(t + h/2)` or
    ///   `r_d(t + h)` is not finite;
    /// - [`Error::Overflow`] (`signal: "zm_next"`) when finite inputs give a non-finite step.
    ///
    /// Every `zm[i]` and every sample of `r_d` reach the result through sums and products,
    /// so one branch-free test of the result (with `t` and `h`) covers them all.
    ///
    /// ```
    /// use deadzone_core::{Error, ReferenceModel};
    /// let m = ReferenceModel::new([2.0, 3.0]).unwrap();
    /// let ok = m.try_rk4_step(&[0.0, 0.0], 0.0, 1e-3, |t| t).unwrap();
    /// assert_eq!(ok, m.rk4_step(&[0.0, 0.0], 0.0, 1e-3, |t| t));
    /// let e = m.try_rk4_step(&[0.0, 0.0], 0.0, 1e-3, |t| 1.0 / t).unwrap_err();
    /// assert!(matches!(e, Error::NonFinite { signal: "r_d", index: None, .. }));
    /// ```
    #[inline]
    pub fn try_rk4_step(
        &self,
        zm: &[T; R],
        t: T,
        h: T,
        r_d: impl Fn(T) -> T,
    ) -> Result<[T; R], Error> {
        let next = self.rk4_step(zm, t, h, &r_d);
        if crate::all_finite(next) & crate::all_finite([t, h]) & (h > T::zero()) {
            Ok(next)
        } else {
            Err(rk4_error(zm, t, h, &r_d, &next))
        }
    }
}

/// Why [`ReferenceModel::try_rk4_step`] refused, in the order its documentation lists.
#[cold]
#[inline(never)]
fn rk4_error<T: Float, const R: usize>(
    zm: &[T; R],
    t: T,
    h: T,
    r_d: &impl Fn(T) -> T,
    next: &[T; R],
) -> Error {
    let half = h / (T::one() + T::one());
    Error::non_finite("zm", zm, true)
        .or_else(|| Error::non_finite("t", &[t], false))
        .or_else(|| Error::check_positive("h", h, false).err())
        .or_else(|| Error::non_finite("r_d", &[r_d(t), r_d(t + half), r_d(t + h)], false))
        .unwrap_or_else(|| {
            // Everything else passed, so `next` failed the check: the step overflows.
            let i = next.iter().position(|v| !v.is_finite()).unwrap_or(0);
            Error::Overflow {
                signal: "zm_next",
                index: Some(i),
                value: crate::to_f64(next[i]),
            }
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracking_and_linearizing() {
        assert_eq!(tracking_input(&[2.0, 3.0], &[1.0, -1.0], 0.5), 1.5);
        assert_eq!(linearizing_input(1.0, 2.0, -1.0), 1.0);
    }

    /// A step r_d = F₀ settles z_m1 at 1 (DC gain 1/F₀), for relative degree 4.
    #[test]
    fn dc_gain() {
        let f = [625.0, 500.0, 150.0, 20.0]; // (s + 5)^4
        let m = ReferenceModel::new(f).unwrap();
        let mut z = [0.0; 4];
        let h = 1e-3;
        for k in 0..10_000 {
            z = m.rk4_step(&z, k as f64 * h, h, |_| 625.0);
        }
        assert!((z[0] - 1.0).abs() < 1e-9 && z[3].abs() < 1e-9, "{z:?}");
    }

    #[test]
    fn rejects_nan() {
        assert!(ReferenceModel::new([1.0, f64::NAN]).is_err());
    }
}
