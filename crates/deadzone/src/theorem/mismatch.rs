//! The throughput mismatch of the compensator plus deadzone, and its bounds (docs/theorem.md
//! §2).
//!
//! With `v = w + d̂ᵀX(w)` and `u = N(v)` the throughput is (E5)
//!
//! ```text
//! u = w − d̃ᵀX(w) − m,        m = sat_d(v) − dᵀX(w)        (22), corrected
//! ```
//!
//! (`m = d̃ᵀδ` in the paper's notation). Since `sat_d` is 1-Lipschitz and `‖X(w)‖ ≤ 1`,
//! `|m| ≤ δ_M ‖d̃‖ + ε_M` with `δ_M = 1` and `ε_M = sup_w |m*(w)|`, `m*` the mismatch at
//! `d̂ = d`: 0 for the crisp memberships (14), and for the smooth ones
//! `X₊ = (1 + tanh(w/ε))/2` the largest `min(|w|, s X₋(|w|))`, `s = d₊ + d₋`.

use super::{check, TheoremError};

/// The bounds of the mismatch `|m| ≤ δ_M ‖d̃‖ + ε_M` (units: `δ_M` none, `ε_M` units of `u`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mismatch {
    /// `δ_M`: the Lipschitz bound in `d̃` (1 for both memberships, E5).
    pub delta_m: f64,
    /// `ε_M`: the mismatch at `d̂ = d` (0 for the crisp memberships).
    pub eps_m: f64,
}

impl Mismatch {
    /// The crisp memberships (14): `δ_M = 1`, `ε_M = 0` (docs/errata.md E5).
    pub fn crisp() -> Self {
        Self {
            delta_m: 1.0,
            eps_m: 0.0,
        }
    }

    /// The tanh memberships of width `epsilon > 0` (units of `w`), for widths with
    /// `d₊ + d₋ ≤ s_max` (units of `u`): `δ_M = 1`, `ε_M =` [`tanh_residual`].
    pub fn tanh(epsilon: f64, s_max: f64) -> Result<Self, TheoremError> {
        Ok(Self {
            delta_m: 1.0,
            eps_m: tanh_residual(
                check("epsilon", epsilon, false)?,
                check("s_max", s_max, true)?,
            ),
        })
    }

    /// This bound with the sampled loop's hold error `eps_s ≥ 0` added to `ε_M`
    /// (docs/theorem.md §3).
    pub fn with_hold(self, eps_s: f64) -> Self {
        Self {
            eps_m: self.eps_m + eps_s.max(0.0),
            ..self
        }
    }
}

/// `sup_{w ≥ 0} min(w, s (1 − tanh(w/ε))/2)`: the largest mismatch `|m*(w)|` of the tanh
/// memberships at `d̂ = d` (docs/theorem.md §2), for `d₊ + d₋ = s`.
///
/// The first argument of the `min` grows and the second falls, so the supremum is where they
/// cross, `w* = s (1 − tanh(w*/ε))/2`: found by bisection on `[0, s/2]` to the last bit.
pub fn tanh_residual(epsilon: f64, s: f64) -> f64 {
    let gap = |w: f64| w - s * 0.5 * (1.0 - (w / epsilon).tanh());
    let (mut lo, mut hi) = (0.0f64, 0.5 * s);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if gap(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// The mismatch `m = sat_d(v) − dᵀX(w)` of one sample, with the basis `X(w) = [X₊, −X₋]`
/// and `v = w + d̂ᵀX(w)` (eq. (22) corrected): what the bounds above bound.
pub fn mismatch(d: [f64; 2], dhat: [f64; 2], basis: [f64; 2], w: f64) -> f64 {
    let v = w + dhat[0] * basis[0] + dhat[1] * basis[1];
    let sat = v.clamp(-d[1], d[0]);
    sat - (d[0] * basis[0] + d[1] * basis[1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use deadzone_core::{Crisp, Deadzone, Membership, Tanh};

    /// `u = w − d̃ᵀX − m` is the throughput of the compensator and the deadzone, and
    /// `|m| ≤ δ_M ‖d̃‖ + ε_M`, for both memberships, on a grid of `w`, `d̂` (negative ones too).
    #[test]
    fn the_bound_holds_on_a_grid() {
        let d = [0.2, 0.35];
        let dz = Deadzone::new(d[0], d[1]).unwrap();
        let tanh = Tanh::new(0.05).unwrap();
        let smooth = Mismatch::tanh(0.05, d[0] + d[1]).unwrap();
        let mut worst_star = 0.0f64;
        for i in -400..=400 {
            let w = i as f64 * 2.5e-3;
            for dh in [
                [0.0, 0.0],
                [0.1, 0.5],
                [0.2, 0.35],
                [-0.3, 0.9],
                [0.6, -0.1],
            ] {
                let dt = [d[0] - dh[0], d[1] - dh[1]];
                let norm = dt[0].hypot(dt[1]);
                for (basis, bound) in [(Crisp.basis(w), Mismatch::crisp()), (tanh.basis(w), smooth)]
                {
                    let m = mismatch(d, dh, basis, w);
                    let v = w + dh[0] * basis[0] + dh[1] * basis[1];
                    let u = w - (dt[0] * basis[0] + dt[1] * basis[1]) - m;
                    assert!((u - dz.apply(v)).abs() < 1e-12, "w = {w}, d̂ = {dh:?}");
                    assert!(m.abs() <= bound.delta_m * norm + bound.eps_m + 1e-12);
                }
                if dh == d {
                    worst_star = worst_star.max(mismatch(d, dh, tanh.basis(w), w).abs());
                    // Crisp and exact estimates: no mismatch at all.
                    assert_eq!(mismatch(d, dh, Crisp.basis(w), w), 0.0);
                }
            }
        }
        // The bisection's ε_M is the supremum the grid approaches from below.
        assert!(worst_star <= smooth.eps_m && worst_star > 0.9 * smooth.eps_m);
    }

    /// `ε_M` grows with `ε` and with `s`, and vanishes as `ε → 0`.
    #[test]
    fn tanh_residual_is_monotone() {
        let r = |e, s| tanh_residual(e, s);
        assert!(r(0.01, 0.4) < r(0.02, 0.4) && r(0.01, 0.4) < r(0.01, 0.8));
        assert!(r(1e-9, 0.4) < 1e-8);
        // Crossing: w = s(1 − tanh(w/ε))/2.
        let w = r(0.01, 0.4);
        assert!((w - 0.2 * (1.0 - (w / 0.01).tanh())).abs() < 1e-15);
        assert!(Mismatch::tanh(0.0, 0.4).is_err());
    }
}
