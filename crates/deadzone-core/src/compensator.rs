//! The fuzzy-logic deadzone precompensator, eqs. (16)-(21).

use num_traits::Float;

use crate::{dot, Membership};

/// The two-rule precompensator
///
/// ```text
/// if w is positive then w_F = d̂₊          (16)
/// if w is negative then w_F = −d̂₋
/// w_F = d̂ᵀX(w)                            (18)
/// v   = w + w_F                           (21)
/// ```
///
/// With crisp memberships, `v = w + d̂₊` for `w ≥ 0` and `v = w − d̂₋` for `w < 0`.
///
/// ```
/// use deadzone_core::{Crisp, FuzzyCompensator};
/// let c = FuzzyCompensator::new(Crisp);
/// let p = c.compensate(-0.5, &[0.2, 0.1]);
/// assert_eq!(p.basis, [0.0, -1.0]);
/// assert_eq!(p.w_f, -0.1);
/// assert_eq!(p.v, -0.6);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FuzzyCompensator<M> {
    membership: M,
}

/// The result of one precompensation: the basis, the rule base's output and the command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Precompensation<T> {
    /// `X(w) = [X₊(w), −X₋(w)]`, eq. (19).
    pub basis: [T; 2],
    /// The rule base's output `w_F = d̂ᵀX(w)`, eq. (18), units of `w`.
    pub w_f: T,
    /// The actuator command `v = w + w_F`, eq. (21), units of `w`.
    pub v: T,
}

impl<M> FuzzyCompensator<M> {
    /// A precompensator with the given membership functions.
    pub const fn new(membership: M) -> Self {
        Self { membership }
    }

    /// The membership functions.
    pub fn membership(&self) -> &M {
        &self.membership
    }

    /// `v = w + d̂ᵀX(w)` for width estimates `d̂ = [d̂₊, d̂₋]`.
    #[inline]
    pub fn compensate<T: Float>(&self, w: T, dhat: &[T; 2]) -> Precompensation<T>
    where
        M: Membership<T>,
    {
        let basis = self.membership.basis(w);
        let w_f = dot(dhat, &basis);
        Precompensation {
            basis,
            w_f,
            v: w + w_f,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Crisp, Deadzone};
    use proptest::prelude::*;

    proptest! {
        /// docs/errata.md E5: whenever v lies on the outer branch that matches the sign of w, the
        /// throughput is u = w − d̃ᵀX(w) with d̃ = d − d̂ (the paper's (22) has +).
        #[test]
        fn throughput_on_matching_branch(
            w in -3.0f64..3.0,
            dp in 0.0f64..1.0, dm in 0.0f64..1.0,
            hp in -1.0f64..2.0, hm in -1.0f64..2.0,
        ) {
            let dz = Deadzone::new(dp, dm).unwrap();
            let p = FuzzyCompensator::new(Crisp).compensate(w, &[hp, hm]);
            let on_matching_branch = (w >= 0.0 && p.v >= dp) || (w < 0.0 && p.v < -dm);
            prop_assume!(on_matching_branch);
            let dtilde = [dp - hp, dm - hm];
            let expected = w - dot(&dtilde, &p.basis);
            prop_assert!((dz.apply(p.v) - expected).abs() < 1e-12);
        }

        /// With d̂ ≥ d the branch always matches (docs/errata.md E5), so the compensated
        /// deadzone is the identity when d̂ = d.
        #[test]
        fn exact_widths_invert(w in -3.0f64..3.0, dp in 0.0f64..1.0, dm in 0.0f64..1.0) {
            let dz = Deadzone::new(dp, dm).unwrap();
            let p = FuzzyCompensator::new(Crisp).compensate(w, &[dp, dm]);
            prop_assert!((dz.apply(p.v) - w).abs() < 1e-12);
        }

        /// Off the matching branch, u = w − (1 − θ) d̃ᵀX(w) with θ ∈ \[0, 1\] (δ = −θX).
        #[test]
        fn mismatch_is_bounded(
            w in -3.0f64..3.0,
            dp in 0.0f64..1.0, dm in 0.0f64..1.0,
            hp in 0.0f64..1.0, hm in 0.0f64..1.0,
        ) {
            let dz = Deadzone::new(dp, dm).unwrap();
            let p = FuzzyCompensator::new(Crisp).compensate(w, &[hp, hm]);
            let dx = dot(&[dp - hp, dm - hm], &p.basis);
            prop_assume!(dx.abs() > 1e-9);
            let theta = 1.0 - (w - dz.apply(p.v)) / dx;
            prop_assert!((-1e-9..=1.0 + 1e-9).contains(&theta), "theta = {}", theta);
        }
    }
}
