//! The relative degree `ρ` of a plant (paper Section 2, eqs. (5)-(9)): the first `k + 1` with
//! `L_g L_f^k h ≠ 0`, at one state ([`relative_degree`]) and on a neighbourhood of it
//! ([`relative_degree_near`], at points of a Halton sequence), each term against a tolerance
//! relative to the size of its sum, and why it is not defined ([`RelativeDegreeError`]).

use crate::lie::{lie_f_jacobian, Output};
use crate::plant::{ControlAffine, ModelPlant};
use deadzone_core::MAX_RELATIVE_DEGREE;

/// Why the relative degree is not defined at a point.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RelativeDegreeError {
    /// `L_g L_f^k h` vanishes for every `k < min(n, MAX_RELATIVE_DEGREE)`.
    #[error(
        "the relative degree is not defined at x = {}: L_g L_f^k h = 0 for every k < {checked} \
         (the input does not reach the output there, or only through order > {max})",
        crate::format::vector(x),
        max = MAX_RELATIVE_DEGREE
    )]
    Undefined {
        /// The state.
        x: Vec<f64>,
        /// How many orders were checked.
        checked: usize,
    },
    /// A lower term `L_g L_f^k h` (`k < ρ − 1`) vanishes at `x0` but not at a point nearby: the
    /// relative degree is `k + 1` arbitrarily close to `x0`, so it is not defined at `x0`.
    #[error(
        "the relative degree is not defined at x0 = {}: L_g L_f^{k} h vanishes there but is {} at x = {} nearby, so the input reaches the output at order {order} arbitrarily close to x0 (the linearizing law is singular at x0)",
        crate::format::vector(x0), crate::format::number(*value), crate::format::vector(at),
        order = k + 1
    )]
    NotDefinedNear {
        /// The state.
        x0: Vec<f64>,
        /// The order `k` of the term that vanishes only at `x0`.
        k: usize,
        /// A nearby state where it does not vanish.
        at: Vec<f64>,
        /// `L_g L_f^k h` there.
        value: f64,
    },
}

/// The neighbourhood [`relative_degree_near`] checks: `x0 ± NEIGHBOURHOOD · scale`.
pub const NEIGHBOURHOOD: f64 = 1e-3;

/// How many points around `x0` [`relative_degree_near`] checks.
pub const NEIGHBOURS: usize = 16;

/// The relative degree at one state.
#[derive(Debug, Clone, PartialEq)]
pub struct PointDegree {
    /// `ρ`: the first `k + 1` with `L_g L_f^k h ≠ 0`.
    pub rho: usize,
    /// `L_g L_f^k h(x)` for `k < ρ` (the last one is `α(x)`).
    pub lg_lf: Vec<f64>,
    /// The size of the terms `|∂(L_f^k h)/∂x_i g_i|` summed, per `k`, against which a value
    /// counts as zero (relative tolerance).
    pub scale: Vec<f64>,
}

/// The relative degree at `x`: the first `ρ` with `|L_g L_f^{ρ−1} h| > rel_tol · Σᵢ|∂ᵢ(L_f^{ρ−1} h) gᵢ|`.
///
/// The tolerance is relative to the terms of the sum, so a value that is zero up to rounding
/// (a cancellation) counts as zero.
pub fn relative_degree<P: ControlAffine<N>, const N: usize>(
    plant: &P,
    x: &[f64; N],
    rel_tol: f64,
) -> Result<PointDegree, RelativeDegreeError> {
    let n = plant.n();
    let kmax = n.min(MAX_RELATIVE_DEGREE);
    let mut lg_lf = Vec::new();
    let mut scale = Vec::new();
    for (k, (value, size)) in lg_lf_terms(plant, x, kmax).into_iter().enumerate() {
        lg_lf.push(value);
        scale.push(size);
        if is_nonzero(value, size, rel_tol) {
            return Ok(PointDegree {
                rho: k + 1,
                lg_lf,
                scale,
            });
        }
    }
    Err(RelativeDegreeError::Undefined {
        x: x[..n].to_vec(),
        checked: kmax,
    })
}

/// `(L_g L_f^k h(x), Σᵢ|∂ᵢ(L_f^k h) gᵢ|)` for `k < count`.
fn lg_lf_terms<P: ControlAffine<N>, const N: usize>(
    plant: &P,
    x: &[f64; N],
    count: usize,
) -> Vec<(f64, f64)> {
    if count == 0 {
        return Vec::new();
    }
    let rows = lie_f_jacobian(plant, &Output(plant), x, count - 1);
    let g = plant.g(x);
    rows.iter()
        .map(|row| {
            let value: f64 = row.iter().zip(&g).map(|(a, b)| a * b).sum();
            let size: f64 = row.iter().zip(&g).map(|(a, b)| (a * b).abs()).sum();
            (value, size)
        })
        .collect()
}

/// Whether `value` is nonzero beyond rounding of terms of total size `size`.
pub(crate) fn is_nonzero(value: f64, size: f64, rel_tol: f64) -> bool {
    size > 0.0 && value.abs() > rel_tol * size
}

/// The relative degree at `x0`, which is defined only when it holds on a neighbourhood: the
/// terms `L_g L_f^k h`, `k < ρ − 1`, that vanish at `x0` must vanish at the points around it
/// too ([`NEIGHBOURS`] points of `x0 ± NEIGHBOURHOOD · scale`, every component perturbed).
/// A term that vanishes only at the point (`L_g h = x₁` at `x₁ = 0`) gives
/// [`RelativeDegreeError::NotDefinedNear`]; at such a point the test at one state alone
/// ([`relative_degree`]) reports a relative degree that is too high. Points where the plant
/// does not evaluate to finite numbers are skipped.
pub fn relative_degree_near<P: ControlAffine<N>, const N: usize>(
    plant: &P,
    x0: &[f64; N],
    scale: &[f64; N],
    rel_tol: f64,
) -> Result<PointDegree, RelativeDegreeError> {
    let at = relative_degree(plant, x0, rel_tol)?;
    let n = plant.n();
    for x in neighbours(x0, scale, n) {
        for (k, (value, size)) in lg_lf_terms(plant, &x, at.rho - 1).into_iter().enumerate() {
            if value.is_finite() && size.is_finite() && is_nonzero(value, size, rel_tol) {
                return Err(RelativeDegreeError::NotDefinedNear {
                    x0: x0[..n].to_vec(),
                    k,
                    at: x[..n].to_vec(),
                    value,
                });
            }
        }
    }
    Ok(at)
}

/// [`NEIGHBOURS`] points `x0 + NEIGHBOURHOOD · scale ∘ s_j`: `s_j` from the Halton sequence,
/// with every component's size in `[0.5, 1]` (so that products of components, as in
/// `L_g L_f² h = 2B x₁x₄`, are nonzero) and both signs. Components from the plant's `n` on
/// stay 0 ([`ControlAffine::n`]).
pub(crate) fn neighbours<const N: usize>(
    x0: &[f64; N],
    scale: &[f64; N],
    n: usize,
) -> impl Iterator<Item = [f64; N]> {
    const PRIMES: [u64; 8] = [2, 3, 5, 7, 11, 13, 17, 19];
    let (x0, scale) = (*x0, *scale);
    (1..=NEIGHBOURS as u64).map(move |j| {
        core::array::from_fn(|i| {
            if i >= n {
                return 0.0;
            }
            let u = radical_inverse(j, PRIMES[i % PRIMES.len()]) - 0.5;
            let s = u.signum() * (0.5 + u.abs());
            let delta = NEIGHBOURHOOD * scale[i].abs().max(x0[i].abs()).max(f64::MIN_POSITIVE);
            x0[i] + delta * s
        })
    })
}

/// The van der Corput radical inverse of `j` in `base`, in `[0, 1)`.
fn radical_inverse(mut j: u64, base: u64) -> f64 {
    let (mut inv, mut f) = (0.0, 1.0 / base as f64);
    while j > 0 {
        inv += (j % base) as f64 * f;
        j /= base;
        f /= base as f64;
    }
    inv
}

impl ModelPlant {
    /// The relative degree at `x`, checked on the neighbourhood `x ± NEIGHBOURHOOD · scale`
    /// (see [`relative_degree_near`]), or at the point alone with `None`.
    ///
    /// # Panics
    /// If `x` or `scale` does not have `n` entries.
    pub fn relative_degree_at(
        &self,
        x: &[f64],
        scale: Option<&[f64]>,
        rel_tol: f64,
    ) -> Result<PointDegree, RelativeDegreeError> {
        assert_eq!(x.len(), self.n(), "x must have n entries");
        let x = self.state(x);
        match scale {
            Some(scale) => {
                assert_eq!(scale.len(), self.n(), "scale must have n entries");
                relative_degree_near(self, &x, &self.state(scale), rel_tol)
            }
            None => relative_degree(self, &x, rel_tol),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{ArmParams, FlexArm};
    use crate::scalar::Scalar;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(100))]

        /// Relative degree 4 without damping and 3 with, at any state.
        #[test]
        fn arm_relative_degree(x in prop::array::uniform4(-3.0f64..3.0)) {
            let a = FlexArm::new(ArmParams::paper(0.0)).unwrap();
            prop_assert_eq!(relative_degree(&a, &x, 1e-9).unwrap().rho, 4);
            let a = FlexArm::new(ArmParams::paper(0.07)).unwrap();
            prop_assert_eq!(relative_degree(&a, &x, 1e-9).unwrap().rho, 3);
        }
    }

    /// h = x₃ has no input path through orders < 4 in a chain of 3 integrators fed... here:
    /// a plant whose input never reaches the output.
    #[test]
    fn undefined_relative_degree() {
        struct Blind;
        impl ControlAffine<2> for Blind {
            fn f<D: Scalar>(&self, x: &[D; 2]) -> [D; 2] {
                [-x[0], x[0] - x[1]]
            }
            fn g<D: Scalar>(&self, _x: &[D; 2]) -> [D; 2] {
                [D::from(0.0), D::from(1.0)]
            }
            fn h<D: Scalar>(&self, x: &[D; 2]) -> D {
                x[0]
            }
        }
        assert!(matches!(
            relative_degree(&Blind, &[0.3, 0.2], 1e-9),
            Err(RelativeDegreeError::Undefined { checked: 2, .. })
        ));
    }
}
