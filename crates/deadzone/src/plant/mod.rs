//! Control-affine SISO plants `ẋ = f(x) + g(x)u`, `y = h(x)`, and their normal forms.
//!
//! A plant's `f`, `g` and `h` are written once, generically over the scalar type
//! ([`Scalar`]: `f64` or any nested dual number of `num-dual`), so the same code is
//! simulated in `f64` and differentiated exactly for Lie derivatives.

pub mod flex_arm;
pub mod model;

pub use flex_arm::{ArmParams, FlexArm};
pub(crate) use model::Remembering;
pub use model::{ModelError, ModelPlant, ModelSpec, UnitsSpec};

pub use crate::scalar::Scalar;

/// A single-input single-output control-affine plant with `N` states,
/// `ẋ = f(x) + g(x) u`, `y = h(x)` (paper eq. (4)).
pub trait ControlAffine<const N: usize> {
    /// The drift vector field `f(x)`.
    fn f<D: Scalar>(&self, x: &[D; N]) -> [D; N];
    /// The input vector field `g(x)`.
    fn g<D: Scalar>(&self, x: &[D; N]) -> [D; N];
    /// The output `y = h(x)`.
    fn h<D: Scalar>(&self, x: &[D; N]) -> D;

    /// The number of states `n ≤ N` that are the plant's. `N` for a plant written in Rust;
    /// fewer for one whose size is known only at run time (a text plant), carried in an
    /// array of [`MAX_STATES`](model::MAX_STATES): its `f` and `g` leave the components from
    /// `n` on at 0, so that they stay 0 along a run and never enter the plant's own, which
    /// are computed with the same operations as in an array of length `n`.
    #[inline]
    fn n(&self) -> usize {
        N
    }

    /// `(f(x), g(x))` in `f64`, the base point of the normal form's chain
    /// ([`lie_f_and_g`](crate::lie::lie_f_and_g)). Plants may override it with one evaluation
    /// of both, giving the same values.
    #[inline]
    fn fields(&self, x: &[f64; N]) -> ([f64; N], [f64; N]) {
        (self.f(x), self.g(x))
    }

    /// The state derivative `ẋ = f(x) + g(x) u` in `f64`. Plants may override it with a
    /// faster form of the same equations.
    #[inline]
    fn dynamics(&self, x: &[f64; N], u: f64) -> [f64; N] {
        let f = self.f(x);
        let g = self.g(x);
        core::array::from_fn(|i| f[i] + g[i] * u)
    }

    /// Told the fields `f(x)`, `g(x)` at `x` that a linearization computed on the way (the
    /// normal form [compiled](crate::normal_form::Engine::compiled) from a text plant
    /// outputs them): a plant may remember them, for a [`dynamics`](ControlAffine::dynamics)
    /// at that state. The default forgets them.
    #[inline]
    fn fields_known(&self, _x: &[f64; N], _f: &[f64; N], _g: &[f64; N]) {}
}

impl<P: ControlAffine<N>, const N: usize> ControlAffine<N> for &P {
    #[inline]
    fn f<D: Scalar>(&self, x: &[D; N]) -> [D; N] {
        (**self).f(x)
    }
    #[inline]
    fn g<D: Scalar>(&self, x: &[D; N]) -> [D; N] {
        (**self).g(x)
    }
    #[inline]
    fn h<D: Scalar>(&self, x: &[D; N]) -> D {
        (**self).h(x)
    }
    #[inline]
    fn n(&self) -> usize {
        (**self).n()
    }
    #[inline]
    fn fields(&self, x: &[f64; N]) -> ([f64; N], [f64; N]) {
        (**self).fields(x)
    }
    #[inline]
    fn dynamics(&self, x: &[f64; N], u: f64) -> [f64; N] {
        (**self).dynamics(x, u)
    }
    #[inline]
    fn fields_known(&self, x: &[f64; N], f: &[f64; N], g: &[f64; N]) {
        (**self).fields_known(x, f, g)
    }
}

/// Zero-dynamics coordinates `η(x) ∈ ℝ^{n−ρ}` chosen by the user for a plant with `ρ < n`.
pub trait InternalCoordinates<const N: usize> {
    /// `n − ρ`.
    fn count(&self) -> usize;
    /// `η_j(x)`.
    fn eta<D: Scalar>(&self, x: &[D; N], j: usize) -> D;
}

/// The normal-form quantities at a state: `ξ = T(x)`, `α(x)`, `β(x)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalForm<const R: usize> {
    /// `ξ = [h, L_f h, …, L_f^{R−1} h]`.
    pub xi: [f64; R],
    /// `α(x) = L_g L_f^{R−1} h(x)`.
    pub alpha: f64,
    /// `β(x) = L_f^R h(x)`.
    pub beta: f64,
}

/// A map from plant states to the normal form of relative degree `R`: hand-coded for a
/// known plant, or computed by automatic differentiation for any plant.
pub trait Linearization<const N: usize, const R: usize> {
    /// `ξ = T(x)`, `α(x)`, `β(x)` at `x`.
    fn normal_form(&self, x: &[f64; N]) -> NormalForm<R>;
}

/// Errors in a plant's definition.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// A physical parameter is out of range.
    #[error("plant.{field}: {reason} (got {value})")]
    Parameter {
        /// The parameter's name.
        field: &'static str,
        /// Why it is rejected.
        reason: &'static str,
        /// The value given.
        value: f64,
    },
}
