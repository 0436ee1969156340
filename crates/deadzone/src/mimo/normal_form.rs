//! The exact normal form of a square plant: the vector relative degree `(ρ_1, …, ρ_m)`
//! ([`vector_degree`], [`vector_degree_near`]), the decoupling matrix `A(x)`, `b(x)` and the
//! coordinates `ξ` ([`normal_form`]), and `Φ = [ξ; η]` with the zero dynamics
//! ([`coordinates`]). Every derivative is a channel's ([`Channel`]) through [`crate::lie`]:
//!
//! - `ρ_i` is the smallest `k` with `L_{g_j} L_f^{k−1} h_i ≠ 0` for some input `j`;
//! - `A_ij(x) = L_{g_j} L_f^{ρ_i−1} h_i(x)`, `b_i(x) = L_f^{ρ_i} h_i(x)`, so that
//!   `y_i^{(ρ_i)} = b_i(x) + Σ_j A_ij(x) u_j`;
//! - `ξ = (h_1, L_f h_1, …, L_f^{ρ_1−1} h_1, …, h_m, …, L_f^{ρ_m−1} h_m)`, and `n − Σρ_i`
//!   zero-dynamics coordinates `η` with `L_{g_j} η = 0` for every `j`.

use nalgebra::DMatrix;

use crate::lie::{lie_f, lie_f_jacobian, lie_g_lie_f, Output};
use crate::normal_form::{
    coordinates_of, is_nonzero, neighbours, Coordinates, InternalCoordinates,
};
use deadzone_core::MAX_RELATIVE_DEGREE;

use super::plant::{Channel, SquarePlant};

/// Why the vector relative degree is not defined at a point.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DegreeError {
    /// No input reaches output `i` through orders below `checked`.
    #[error(
        "model.h[{output}]: the relative degree of output {output} is not defined at x = {}: \
         L_gj L_f^k h_{output} = 0 for every input j and every k < {checked} (no input reaches \
         this output, or only through order > {max})",
        crate::format::vector(x),
        max = MAX_RELATIVE_DEGREE
    )]
    Undefined {
        /// The output.
        output: usize,
        /// The state.
        x: Vec<f64>,
        /// How many orders were checked.
        checked: usize,
    },
    /// A term `L_{g_j} L_f^k h_i`, `k < ρ_i − 1`, vanishes at `x0` but not nearby: the
    /// degree of output `i` is lower arbitrarily close to `x0`.
    #[error(
        "model.h[{output}]: the relative degree of output {output} is not defined at x0 = {}: \
         L_g{input} L_f^{k} h_{output} vanishes there but is {} at x = {} nearby (the input \
         reaches the output at order {order} arbitrarily close to x0)",
        crate::format::vector(x0), crate::format::number(*value), crate::format::vector(at),
        order = k + 1
    )]
    NotDefinedNear {
        /// The output `i`.
        output: usize,
        /// The input `j`.
        input: usize,
        /// The order `k`.
        k: usize,
        /// The state.
        x0: Vec<f64>,
        /// A state nearby where the term does not vanish.
        at: Vec<f64>,
        /// The term there.
        value: f64,
    },
}

/// `(L_{g_j} L_f^k h_i(x), Σ_l |∂_l(L_f^k h_i) g_{j,l}|)` for `k < count`, per input `j`
/// (`terms[k][j]`): one Jacobian of the chain of `h_i` for every input.
fn terms<P: SquarePlant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    x: &[f64; N],
    output: usize,
    count: usize,
) -> Vec<Vec<(f64, f64)>> {
    if count == 0 {
        return Vec::new();
    }
    let ch = Channel::<P, M>::new(plant, output, 0);
    let rows = lie_f_jacobian(&ch, &Output(&ch), x, count - 1);
    let gs: Vec<[f64; N]> = (0..plant.m()).map(|j| plant.g(x, j)).collect();
    rows.iter()
        .map(|row| {
            gs.iter()
                .map(|g| {
                    let value: f64 = row.iter().zip(g).map(|(a, b)| a * b).sum();
                    let size: f64 = row.iter().zip(g).map(|(a, b)| (a * b).abs()).sum();
                    (value, size)
                })
                .collect()
        })
        .collect()
}

/// The vector relative degree at `x`: for each output `i`, the first `ρ_i` with
/// `|L_{g_j} L_f^{ρ_i−1} h_i| > rel_tol · Σ_l |∂_l(L_f^{ρ_i−1} h_i) g_{j,l}|` for some `j`
/// (the relative zero test of [`relative_degree`](crate::normal_form::relative_degree)).
pub fn vector_degree<P: SquarePlant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    x: &[f64; N],
    rel_tol: f64,
) -> Result<Vec<usize>, DegreeError> {
    let n = plant.n();
    let kmax = n.min(MAX_RELATIVE_DEGREE);
    (0..plant.m())
        .map(|i| {
            terms(plant, x, i, kmax)
                .iter()
                .position(|row| row.iter().any(|&(v, s)| is_nonzero(v, s, rel_tol)))
                .map(|k| k + 1)
                .ok_or_else(|| DegreeError::Undefined {
                    output: i,
                    x: x[..n].to_vec(),
                    checked: kmax,
                })
        })
        .collect()
}

/// The vector relative degree at `x0`, defined only when it holds on a neighbourhood: every
/// term `L_{g_j} L_f^k h_i` with `k < ρ_i − 1` vanishes at the points around `x0` too (the
/// points of [`relative_degree_near`](crate::normal_form::relative_degree_near)). Points
/// where the plant is not finite are skipped.
pub fn vector_degree_near<P: SquarePlant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    x0: &[f64; N],
    scale: &[f64; N],
    rel_tol: f64,
) -> Result<Vec<usize>, DegreeError> {
    let rho = vector_degree(plant, x0, rel_tol)?;
    let n = plant.n();
    for x in neighbours(x0, scale, n) {
        for (i, &r) in rho.iter().enumerate() {
            for (k, row) in terms(plant, &x, i, r - 1).iter().enumerate() {
                for (j, &(value, size)) in row.iter().enumerate() {
                    if value.is_finite() && size.is_finite() && is_nonzero(value, size, rel_tol) {
                        return Err(DegreeError::NotDefinedNear {
                            output: i,
                            input: j,
                            k,
                            x0: x0[..n].to_vec(),
                            at: x[..n].to_vec(),
                            value,
                        });
                    }
                }
            }
        }
    }
    Ok(rho)
}

/// The normal form of a square plant at a state, for the vector relative degree `ρ`.
#[derive(Debug, Clone, PartialEq)]
pub struct SquareNormalForm {
    /// `ξ_i = (h_i, L_f h_i, …, L_f^{ρ_i−1} h_i)` per output.
    pub xi: Vec<Vec<f64>>,
    /// The decoupling matrix, `A_ij = L_{g_j} L_f^{ρ_i−1} h_i` (`m × m`).
    pub a: DMatrix<f64>,
    /// `b_i = L_f^{ρ_i} h_i`.
    pub b: Vec<f64>,
}

/// `ξ`, `A(x)` and `b(x)` at `x` for the vector relative degree `rho` (each `ρ_i ≥ 1`):
/// `y_i^{(ρ_i)} = b_i(x) + Σ_j A_ij(x) u_j`.
///
/// # Panics
/// If `rho` does not have `m` entries or an entry is 0 or above [`crate::lie::MAX_ORDER`].
pub fn normal_form<P: SquarePlant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    x: &[f64; N],
    rho: &[usize],
) -> SquareNormalForm {
    let m = plant.m();
    assert_eq!(rho.len(), m, "one relative degree per output");
    let mut xi = vec![0.0; rho.iter().sum()];
    let mut b = vec![0.0; m];
    let mut a = DMatrix::zeros(m, m);
    normal_form_into(plant, x, rho, &mut xi, &mut b, |i, j, v| a[(i, j)] = v);
    let mut start = 0;
    let xi = rho
        .iter()
        .map(|&r| {
            start += r;
            xi[start - r..start].to_vec()
        })
        .collect();
    SquareNormalForm { xi, a, b }
}

/// [`normal_form`] into the caller's storage, allocating nothing (the simulator's form):
/// the stacked `ξ` into `xi[..Σρ_i]`, `b_i` into `b[i]`, and `A_ij` through `a(i, j, A_ij)`.
///
/// # Panics
/// If an entry of `rho` is 0 or above [`crate::lie::MAX_ORDER`], or `xi`, `b` are short.
pub fn normal_form_into<P: SquarePlant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    x: &[f64; N],
    rho: &[usize],
    xi: &mut [f64],
    b: &mut [f64],
    mut a: impl FnMut(usize, usize, f64),
) {
    let mut start = 0;
    for (i, &r) in rho.iter().enumerate() {
        assert!(r >= 1, "relative degrees are at least 1");
        let ch = Channel::<P, M>::new(plant, i, 0);
        let chain = lie_f(&ch, &Output(&ch), x, r);
        xi[start..start + r].copy_from_slice(&chain[..r]);
        b[i] = chain[r];
        for j in 0..rho.len() {
            let ch = Channel::<P, M>::new(plant, i, j);
            a(i, j, lie_g_lie_f(&ch, &Output(&ch), x, r - 1).1[r - 1]);
        }
        start += r;
    }
}

/// `Φ(x) = [ξ; η]`, `∂Φ/∂x`, `L_{g_j} η`, `L_f η` and the zero dynamics' `∂q/∂η` at `x`
/// (as [`crate::normal_form::coordinates`], with the chains of every output stacked and
/// `L_{g_j} η_k` for every input: `lg_eta[k m + j]`).
///
/// # Panics
/// As [`normal_form`].
pub fn coordinates<P, const N: usize, const M: usize>(
    plant: &P,
    x: &[f64; N],
    rho: &[usize],
) -> Coordinates
where
    P: SquarePlant<N, M> + InternalCoordinates<N>,
{
    let mut xi = Vec::new();
    let mut rows = Vec::new();
    for (i, &r) in rho.iter().enumerate() {
        assert!(r >= 1, "relative degrees are at least 1");
        let ch = Channel::<P, M>::new(plant, i, 0);
        xi.extend_from_slice(&lie_f(&ch, &Output(&ch), x, r - 1)[..r]);
        rows.extend(lie_f_jacobian(&ch, &Output(&ch), x, r - 1));
    }
    let gs: Vec<[f64; N]> = (0..plant.m()).map(|j| plant.g(x, j)).collect();
    coordinates_of(&Channel::<P, M>::new(plant, 0, 0), plant, x, xi, rows, &gs)
}

/// The singular values of `A`, largest first (empty for an `A` that is not finite).
pub fn singular_values(a: &DMatrix<f64>) -> Vec<f64> {
    if a.iter().any(|v| !v.is_finite()) {
        return Vec::new();
    }
    let mut s: Vec<f64> = a
        .clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    s.sort_by(|p, q| q.total_cmp(p));
    s
}

/// The 2-norm condition number `σ_max / σ_min` of `A` (∞ where `σ_min = 0` or `A` is not
/// finite).
pub fn condition(a: &DMatrix<f64>) -> f64 {
    match singular_values(a).as_slice() {
        [] => f64::INFINITY,
        s => {
            let (max, min) = (s[0], s[s.len() - 1]);
            if min > 0.0 {
                max / min
            } else {
                f64::INFINITY
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::Scalar;

    /// `ẋ₁ = u₁`, `ẋ₂ = x₃ + x₁ u₁`, `ẋ₃ = u₂`, `y = (x₁, x₂)`: output 2 meets input 1 at
    /// order 1 through `x₁`, which vanishes at `x₁ = 0` only, and input 2 at order 2.
    struct Glancing;
    impl SquarePlant<3, 2> for Glancing {
        fn f<D: Scalar>(&self, x: &[D; 3]) -> [D; 3] {
            [D::from(0.0), x[2], D::from(0.0)]
        }
        fn g<D: Scalar>(&self, x: &[D; 3], j: usize) -> [D; 3] {
            match j {
                0 => [D::from(1.0), x[0], D::from(0.0)],
                _ => [D::from(0.0), D::from(0.0), D::from(1.0)],
            }
        }
        fn h<D: Scalar>(&self, x: &[D; 3], i: usize) -> D {
            x[i]
        }
    }

    /// Away from `x₁ = 0` the degrees are (1, 1) and `A = [[1, 0], [x₁, 0]]`; at `x₁ = 0` the
    /// point alone says (1, 2), which does not hold on any neighbourhood.
    #[test]
    fn a_degree_that_holds_at_the_point_only_is_not_defined() {
        let scale = [1.0; 3];
        let x = [0.4, 0.1, -0.2];
        assert_eq!(
            vector_degree_near(&Glancing, &x, &scale, 1e-9),
            Ok(vec![1, 1])
        );
        let nf = normal_form(&Glancing, &x, &[1, 1]);
        assert_eq!(
            nf.a.as_slice(),
            &[1.0, 0.4, 0.0, 0.0],
            "column-major: A_21 = x1"
        );
        assert_eq!(nf.b, vec![0.0, -0.2]);
        assert_eq!(condition(&nf.a), f64::INFINITY);
        let x0 = [0.0, 0.1, -0.2];
        assert_eq!(vector_degree(&Glancing, &x0, 1e-9), Ok(vec![1, 2]));
        match vector_degree_near(&Glancing, &x0, &scale, 1e-9) {
            Err(DegreeError::NotDefinedNear {
                output: 1,
                input: 0,
                k: 0,
                ..
            }) => {}
            other => panic!("{other:?}"),
        }
        let nf = normal_form(&Glancing, &x0, &[1, 2]);
        assert_eq!(nf.a.as_slice(), &[1.0, 0.0, 0.0, 1.0]);
        assert_eq!(nf.xi, vec![vec![0.0], vec![0.1, -0.2]]);
    }
}
