//! Square control-affine plants, `ẋ = f(x) + Σ_j g_j(x) u_j`, `y_i = h_i(x)`, `i, j < m`
//! ([`SquarePlant`]), and the single-input single-output plant one output and one input of
//! it make ([`Channel`]): `ẋ = f(x) + g_j(x) u_j`, `y = h_i(x)`, a
//! [`ControlAffine`](crate::plant::ControlAffine) plant, so the exact Lie machinery of
//! [`crate::lie`] gives `L_{g_j} L_f^k h_i` without code of its own.

use crate::plant::ControlAffine;
use crate::scalar::Scalar;

/// The most inputs (and outputs) a square plant may have.
pub const MAX_INPUTS: usize = 4;

/// A square control-affine plant with `N` states and `M` inputs and outputs:
/// `ẋ = f(x) + Σ_{j<m} g_j(x) u_j`, `y_i = h_i(x)` for `i < m`.
///
/// As [`ControlAffine`], written once over any [`Scalar`], so the same code is evaluated in
/// `f64` and differentiated exactly. A plant whose sizes are known only at run time (a text
/// plant) is carried in arrays of `N` states and answers its own `n ≤ N` and `m ≤ M`.
pub trait SquarePlant<const N: usize, const M: usize> {
    /// The drift `f(x)`.
    fn f<D: Scalar>(&self, x: &[D; N]) -> [D; N];
    /// The input field of input `j`, `g_j(x)` (column `j` of `G(x) = [g_1 … g_m]`).
    fn g<D: Scalar>(&self, x: &[D; N], j: usize) -> [D; N];
    /// Output `i`, `y_i = h_i(x)`.
    fn h<D: Scalar>(&self, x: &[D; N], i: usize) -> D;

    /// The number of states `n ≤ N` that are the plant's ([`ControlAffine::n`]).
    #[inline]
    fn n(&self) -> usize {
        N
    }

    /// The number of inputs, and of outputs, `m ≤ M`.
    #[inline]
    fn m(&self) -> usize {
        M
    }

    /// The state derivative `ẋ = f(x) + Σ_j g_j(x) u_j` in `f64` (`u` one entry per input),
    /// summed in that order. Plants may override it with a faster form of the same
    /// arithmetic.
    #[inline]
    fn dynamics(&self, x: &[f64; N], u: &[f64]) -> [f64; N] {
        let mut d = self.f(x);
        for (j, uj) in u.iter().enumerate() {
            for (di, gi) in d.iter_mut().zip(self.g(x, j)) {
                *di += gi * uj;
            }
        }
        d
    }
}

/// Output `i` and input `j` of a square plant as a single-input single-output plant:
/// `ẋ = f(x) + g_j(x) u`, `y = h_i(x)`. Its Lie derivatives are those of the square plant:
/// `L_f^k h` of the channel is `L_f^k h_i`, `L_g L_f^k h` is `L_{g_j} L_f^k h_i`.
/// `M` is the square plant's input count ([`SquarePlant`]'s second size).
#[derive(Debug, Clone, Copy)]
pub struct Channel<'a, P, const M: usize> {
    /// The square plant.
    pub plant: &'a P,
    /// The output `i`.
    pub output: usize,
    /// The input `j`.
    pub input: usize,
}

impl<'a, P, const M: usize> Channel<'a, P, M> {
    /// Output `output` and input `input` of `plant`.
    pub fn new(plant: &'a P, output: usize, input: usize) -> Self {
        Self {
            plant,
            output,
            input,
        }
    }
}

impl<P: SquarePlant<N, M>, const N: usize, const M: usize> ControlAffine<N> for Channel<'_, P, M> {
    #[inline]
    fn f<D: Scalar>(&self, x: &[D; N]) -> [D; N] {
        self.plant.f(x)
    }
    #[inline]
    fn g<D: Scalar>(&self, x: &[D; N]) -> [D; N] {
        self.plant.g(x, self.input)
    }
    #[inline]
    fn h<D: Scalar>(&self, x: &[D; N]) -> D {
        self.plant.h(x, self.output)
    }
    #[inline]
    fn n(&self) -> usize {
        SquarePlant::n(self.plant)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lie::{lie_g_lie_f, Output};

    /// `ẋ₁ = x₂ + u₁ + 2u₂`, `ẋ₂ = −x₁ + x₁ u₂`, `y₁ = x₁`, `y₂ = x₂`.
    struct Pair;
    impl SquarePlant<2, 2> for Pair {
        fn f<D: Scalar>(&self, x: &[D; 2]) -> [D; 2] {
            [x[1], -x[0]]
        }
        fn g<D: Scalar>(&self, x: &[D; 2], j: usize) -> [D; 2] {
            match j {
                0 => [D::from(1.0), D::from(0.0)],
                _ => [D::from(2.0), x[0]],
            }
        }
        fn h<D: Scalar>(&self, x: &[D; 2], i: usize) -> D {
            x[i]
        }
    }

    /// Each channel is its output and input: `L_{g_j} h_i` is entry `(i, j)` of `G`, and
    /// swapping output and input gives the transposed entry, which differs.
    #[test]
    fn a_channel_is_one_output_and_one_input() {
        let x = [0.7, -0.4];
        let lg = |i, j| {
            let c = Channel::<_, 2>::new(&Pair, i, j);
            lie_g_lie_f(&c, &Output(&c), &x, 0).1[0]
        };
        assert_eq!(
            [lg(0, 0), lg(0, 1), lg(1, 0), lg(1, 1)],
            [1.0, 2.0, 0.0, 0.7]
        );
        assert_eq!(ControlAffine::<2>::n(&Channel::<_, 2>::new(&Pair, 1, 0)), 2);
        assert_eq!(SquarePlant::m(&Pair), 2);
    }
}
