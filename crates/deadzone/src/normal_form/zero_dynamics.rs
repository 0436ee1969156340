//! The coordinates `Φ(x) = [ξ; η]` of the normal form and the zero dynamics for `ρ < n`
//! (paper Section 2, eqs. (5)-(9)): the Jacobian `∂Φ/∂x`, its determinant and condition,
//! `L_g η` (which must vanish), `η̇ = q(ξ, η) = L_f η` and its linearization `∂q/∂η`
//! ([`coordinates`]), whose [`eigenvalues`] are the poles of the zero dynamics. The internal
//! coordinates `η` are the plant's ([`InternalCoordinates`]), or none for `ρ = n`
//! ([`NoInternal`]).

use nalgebra::{Complex, DMatrix};

use crate::lie::{lie_f, lie_f_jacobian, Output, ScalarField, MAX_ORDER};
use crate::plant::{ControlAffine, InternalCoordinates};
use crate::scalar::Scalar;

struct Eta<'a, Z>(&'a Z, usize);

impl<Z: InternalCoordinates<N>, const N: usize> ScalarField<N> for Eta<'_, Z> {
    fn eval<D: Scalar>(&self, x: &[D; N]) -> D {
        self.0.eta(x, self.1)
    }
}

/// The coordinates `Φ(x) = [ξ; η]`, their Jacobian, and the zero dynamics at a state.
#[derive(Debug, Clone, PartialEq)]
pub struct Coordinates {
    /// `Φ(x) = [ξ; η]`.
    pub phi: Vec<f64>,
    /// `∂Φ/∂x` (n × n).
    pub jacobian: DMatrix<f64>,
    /// `det ∂Φ/∂x`.
    pub det: f64,
    /// The 2-norm condition number of `∂Φ/∂x` (∞ if singular).
    pub condition: f64,
    /// `L_g η_j(x)` (must vanish); for several inputs `L_{g_l} η_j(x)`, every input `l`
    /// of `η_1`, then of `η_2`, ….
    pub lg_eta: Vec<f64>,
    /// `η̇ = q(ξ, η) = L_f η(x)` at this state.
    pub eta_dot: Vec<f64>,
    /// `∂q/∂η` ((n−ρ) × (n−ρ)): the linearization of the internal dynamics.
    pub q_eta: DMatrix<f64>,
}

/// `Φ(x) = [ξ; η]`, `∂Φ/∂x`, `L_g η`, `L_f η` and `∂q/∂η` at `x` for relative degree `rho`.
///
/// `∂q/∂η = ∇ₓ(L_f η) · (∂Φ/∂x)⁻¹[:, ρ..n]` by the inverse-function theorem (`η̇ = L_f η` as
/// `L_g η = 0`). With `ρ = n`, `η` is empty and `q_eta` is 0 × 0.
pub fn coordinates<P, Z, const N: usize>(
    plant: &P,
    eta: &Z,
    x: &[f64; N],
    rho: usize,
) -> Coordinates
where
    P: ControlAffine<N>,
    Z: InternalCoordinates<N>,
{
    assert!((1..=MAX_ORDER).contains(&rho));
    let out = Output(plant);
    let phi_chain = lie_f(plant, &out, x, rho - 1);
    let rows = lie_f_jacobian(plant, &out, x, rho - 1);
    coordinates_of(
        plant,
        eta,
        x,
        phi_chain[..rho].to_vec(),
        rows,
        &[plant.g(x)],
    )
}

/// [`coordinates`] from `ξ` and its Jacobian rows `∇ξ_k` (any number `r = ξ.len()` of
/// them: one output's chain, or the chains of several outputs one after another) and the
/// input fields `g_l` (`L_{g_l} η_j` for every `η_j` and every `g_l`, in that order).
///
/// `∂q/∂η = ∇ₓ(L_f η) · (∂Φ/∂x)⁻¹[:, r..n]` with `Φ = [ξ; η]` (`η̇ = L_f η` as every
/// `L_{g_l} η = 0`).
pub(crate) fn coordinates_of<P, Z, const N: usize>(
    plant: &P,
    eta: &Z,
    x: &[f64; N],
    xi: Vec<f64>,
    mut rows: Vec<[f64; N]>,
    inputs: &[[f64; N]],
) -> Coordinates
where
    P: ControlAffine<N>,
    Z: InternalCoordinates<N>,
{
    let rho = xi.len();
    let m = eta.count();
    let mut phi = xi;
    let mut lg_eta = Vec::new();
    let mut eta_dot = Vec::new();
    let mut grad_lf_eta = Vec::new();
    for j in 0..m {
        let e = Eta(eta, j);
        let r = lie_f_jacobian(plant, &e, x, 1);
        let c = lie_f(plant, &e, x, 1);
        phi.push(c[0]);
        eta_dot.push(c[1]);
        for g in inputs {
            lg_eta.push(r[0].iter().zip(g).map(|(a, b)| a * b).sum());
        }
        rows.push(r[0]);
        grad_lf_eta.push(r[1]);
    }
    let n = plant.n();
    let jac = DMatrix::from_fn(rows.len(), n, |i, k| rows[i][k]);
    let (det, condition, q_eta) = if jac.nrows() == n {
        let det = jac.determinant();
        let sv = jac.clone().svd(false, false).singular_values;
        let (smax, smin) = (sv.max(), sv.min());
        let condition = if smin > 0.0 {
            smax / smin
        } else {
            f64::INFINITY
        };
        let q = match jac.clone().try_inverse() {
            Some(inv) => {
                let gl = DMatrix::from_fn(m, n, |j, k| grad_lf_eta[j][k]);
                gl * inv.columns(rho, m)
            }
            None => DMatrix::from_element(m, m, f64::NAN),
        };
        (det, condition, q)
    } else {
        (
            f64::NAN,
            f64::INFINITY,
            DMatrix::from_element(m, m, f64::NAN),
        )
    };
    Coordinates {
        phi,
        jacobian: jac,
        det,
        condition,
        lg_eta,
        eta_dot,
        q_eta,
    }
}

/// No internal coordinates (for `ρ = n`).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoInternal;

impl<const N: usize> InternalCoordinates<N> for NoInternal {
    fn count(&self) -> usize {
        0
    }
    fn eta<D: Scalar>(&self, _x: &[D; N], _j: usize) -> D {
        unreachable!("no internal coordinates")
    }
}

/// Eigenvalues of a square matrix (complex, unsorted).
pub fn eigenvalues(m: &DMatrix<f64>) -> Vec<Complex<f64>> {
    if m.nrows() == 0 {
        return Vec::new();
    }
    m.complex_eigenvalues().iter().copied().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::normal_form::tests_common::rel;
    use crate::plant::{ArmParams, FlexArm};

    struct MotorAngle;
    impl InternalCoordinates<4> for MotorAngle {
        fn count(&self) -> usize {
            1
        }
        fn eta<D: Scalar>(&self, x: &[D; 4], _j: usize) -> D {
            x[2]
        }
    }

    /// The engine reproduces docs/errata.md part B's determinants and the zero dynamics' pole −k_e/b.
    #[test]
    fn arm_coordinates() {
        let x = [0.4, -0.3, 0.2, 0.1];
        let a = FlexArm::new(ArmParams::paper(0.0)).unwrap();
        let c = coordinates(&a, &NoInternal, &x, 4);
        assert!(rel(c.det, (10.0f64 / 1.5).powi(2)) < 1e-12);
        let a = FlexArm::new(ArmParams::paper(0.07)).unwrap();
        let c = coordinates(&a, &MotorAngle, &x, 3);
        assert!(rel(c.det, -0.07 / 1.5) < 1e-12, "{}", c.det);
        assert!(c.lg_eta[0].abs() < 1e-15);
        assert!((c.eta_dot[0] - x[3]).abs() < 1e-15);
        assert!(rel(c.q_eta[(0, 0)], -10.0 / 0.07) < 1e-10, "{}", c.q_eta);
        let xi = [c.phi[0], c.phi[1], c.phi[2]];
        assert!((a.zero_dynamics(&xi, c.phi[3]) - c.eta_dot[0]).abs() < 1e-12);
    }
}
