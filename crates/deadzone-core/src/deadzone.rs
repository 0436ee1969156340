//! The actuator deadzone `u = N(v)`, eqs. (10)-(12) with docs/errata.md E4.

use num_traits::Float;

use crate::Error;

/// A non-symmetric deadzone with breakpoints `−d₋` and `+d₊` (both widths ≥ 0), eq. (10):
///
/// ```text
///          ⎧ v + d₋   v < −d₋
/// N(v) =   ⎨ 0        −d₋ ≤ v < d₊
///          ⎩ v − d₊   d₊ ≤ v
/// ```
///
/// Units are those of the actuator command (N·m for the paper's arm).
///
/// ```
/// use deadzone_core::Deadzone;
/// let dz = Deadzone::new(0.2f64, 0.1).unwrap();
/// assert_eq!(dz.apply(0.5), 0.3);
/// assert_eq!(dz.apply(0.15), 0.0);
/// assert!((dz.apply(-0.3) - -0.2).abs() < 1e-15);
/// assert!(Deadzone::new(-0.2, 0.1).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deadzone<T> {
    d_plus: T,
    d_minus: T,
}

impl<T: Float> Deadzone<T> {
    /// A deadzone of widths `d₊` (right) and `d₋` (left), both finite and `≥ 0`.
    pub fn new(d_plus: T, d_minus: T) -> Result<Self, Error> {
        Ok(Self {
            d_plus: Error::check_positive("d_plus", d_plus, true)?,
            d_minus: Error::check_positive("d_minus", d_minus, true)?,
        })
    }

    /// The widths `d = [d₊, d₋]`.
    pub fn widths(&self) -> [T; 2] {
        [self.d_plus, self.d_minus]
    }

    /// `u = N(v)`, eq. (10).
    #[inline]
    pub fn apply(&self, v: T) -> T {
        if v < -self.d_minus {
            v + self.d_minus
        } else if v < self.d_plus {
            T::zero()
        } else {
            v - self.d_plus
        }
    }

    /// The non-symmetric saturation `sat_d(v)` of eq. (12), with its middle branch `v`
    /// (docs/errata.md E4), so that `N(v) = v − sat_d(v)` (11).
    #[inline]
    pub fn saturation(&self, v: T) -> T {
        if v < -self.d_minus {
            -self.d_minus
        } else if v < self.d_plus {
            v
        } else {
            self.d_plus
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn branches_and_breakpoints() {
        let dz = Deadzone::new(0.2, 0.3).unwrap();
        assert_eq!(dz.apply(0.2), 0.0); // v = d₊ lies on the right branch: v − d₊ = 0
        assert_eq!(dz.apply(0.19), 0.0);
        assert_eq!(dz.apply(-0.3), 0.0); // −d₋ is inside the band
        assert!((dz.apply(-0.31) - -0.01).abs() < 1e-15);
        assert!((dz.apply(1.0) - 0.8).abs() < 1e-15);
    }

    #[test]
    fn rejects_bad_widths() {
        for (p, m) in [
            (-0.1, 0.1),
            (0.1, -1e-9),
            (f64::NAN, 0.1),
            (0.1, f64::INFINITY),
        ] {
            assert!(Deadzone::new(p, m).is_err(), "{p} {m}");
        }
        let e = Deadzone::new(0.1, -1.0).unwrap_err();
        assert!(matches!(
            e,
            Error::InvalidParameter {
                field: "d_minus",
                ..
            }
        ));
        assert!(Deadzone::new(0.0f32, 0.0).is_ok());
    }

    proptest! {
        /// (11) with the corrected (12) reproduces (10) everywhere.
        #[test]
        fn saturation_form_matches(v in -5.0f64..5.0, dp in 0.0f64..2.0, dm in 0.0f64..2.0) {
            let dz = Deadzone::new(dp, dm).unwrap();
            prop_assert!((dz.apply(v) - (v - dz.saturation(v))).abs() <= 1e-15 * (1.0 + v.abs()));
        }

        /// N is monotone non-decreasing with slope ≤ 1 and |N(v)| ≤ |v|.
        #[test]
        fn monotone_contraction(a in -5.0f64..5.0, b in -5.0f64..5.0, dp in 0.0f64..2.0, dm in 0.0f64..2.0) {
            let dz = Deadzone::new(dp, dm).unwrap();
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            prop_assert!(dz.apply(lo) <= dz.apply(hi));
            prop_assert!(dz.apply(hi) - dz.apply(lo) <= hi - lo + 1e-12);
            prop_assert!(dz.apply(a).abs() <= a.abs());
        }
    }
}
