//! Membership functions of the two-rule fuzzy precompensator, eqs. (14) and (19).
//!
//! A [`Membership`] maps the linearizing command `w` to the basis vector
//! `X(w) = [X₊(w), −X₋(w)]ᵀ` of eq. (19), with `X₊ + X₋ = 1`. The compensator and the
//! tuning law only see this vector, so smooth memberships plug in without touching them.

use num_traits::Float;

use crate::Error;

/// A pair of complementary membership functions `X₊(w)`, `X₋(w) = 1 − X₊(w)`.
pub trait Membership<T> {
    /// `X₊(w) ∈ [0, 1]`: the degree to which `w` is "positive".
    fn positive(&self, w: T) -> T;

    /// The fuzzy basis vector `X(w) = [X₊(w), −X₋(w)]ᵀ`, eq. (19).
    #[inline]
    fn basis(&self, w: T) -> [T; 2]
    where
        T: Float,
    {
        let xp = self.positive(w);
        [xp, xp - T::one()]
    }
}

/// The crisp indicators of eq. (14): `X₊(w) = 1` for `w ≥ 0` (so `X₊(0) = 1`), else `0`.
///
/// ```
/// use deadzone_core::{Crisp, Membership};
/// assert_eq!(Crisp.basis(0.0), [1.0, 0.0]);
/// assert_eq!(Crisp.basis(-1e-300), [0.0, -1.0]);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Crisp;

impl<T: Float> Membership<T> for Crisp {
    #[inline]
    fn positive(&self, w: T) -> T {
        if w >= T::zero() {
            T::one()
        } else {
            T::zero()
        }
    }

    #[inline]
    fn basis(&self, w: T) -> [T; 2] {
        if w >= T::zero() {
            [T::one(), T::zero()]
        } else {
            [T::zero(), -T::one()]
        }
    }
}

/// A smooth membership `X₊(w) = (1 + tanh(w/ε))/2`, with `ε > 0` in the units of `w`.
///
/// It removes the jump of `v` at `w = 0` (chattering that a real actuator cannot follow), at
/// the price of a throughput error of order `d` for `|w| ≲ ε`. As `ε → 0` it tends to [`Crisp`].
///
/// ```
/// use deadzone_core::{Membership, Tanh};
/// let m = Tanh::new(0.01).unwrap();
/// assert_eq!(m.basis(0.0), [0.5, -0.5]);
/// assert!(m.basis(1.0)[0] > 0.999_999);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tanh<T> {
    epsilon: T,
}

impl<T: Float> Tanh<T> {
    /// A tanh membership of width `ε > 0` (units of `w`).
    pub fn new(epsilon: T) -> Result<Self, Error> {
        Ok(Self {
            epsilon: Error::check_positive("epsilon", epsilon, false)?,
        })
    }

    /// The width `ε`.
    pub fn epsilon(&self) -> T {
        self.epsilon
    }
}

impl<T: Float> Membership<T> for Tanh<T> {
    #[inline]
    fn positive(&self, w: T) -> T {
        let half = T::one() / (T::one() + T::one());
        half + half * (w / self.epsilon).tanh()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn partition_of_unity(w in -10.0f64..10.0, eps in 1e-4f64..1.0) {
            for x in [Crisp.basis(w), Tanh::new(eps).unwrap().basis(w)] {
                // X₊ + X₋ = 1 with X = [X₊, −X₋]
                prop_assert!((x[0] - x[1] - 1.0).abs() < 1e-15);
                prop_assert!((0.0..=1.0).contains(&x[0]));
            }
        }

        #[test]
        fn tanh_tends_to_crisp(w in prop_oneof![-10.0f64..-1e-3, 1e-3f64..10.0]) {
            let smooth = Tanh::new(1e-6).unwrap().basis(w);
            let crisp = Crisp.basis(w);
            prop_assert!((smooth[0] - crisp[0]).abs() < 1e-12);
        }
    }

    #[test]
    fn crisp_is_f32_too() {
        assert_eq!(Crisp.basis(2.0f32), [1.0, 0.0]);
        assert!(Tanh::new(0.0f32).is_err());
    }
}
