//! Feedback linearization computed from the plant itself: relative degree, the normal form
//! `ξ = T(x)`, `α(x) = L_g L_f^{ρ−1} h`, `β(x) = L_f^ρ h`, the Jacobian `∂T/∂x`, and the zero
//! dynamics for `ρ < n` (paper Section 2, eqs. (5)-(9)). Nothing is derived by hand: every
//! quantity comes from [`crate::lie`].
//!
//! One concept a file:
//!
//! - `engine`: [`Engine`], the [`Linearization`](crate::plant::Linearization) of relative
//!   degree `R` of any plant: `ξ`, `β` and `α` over dual numbers or from one compiled program;
//! - `degree`: the relative degree at a state ([`relative_degree`]) and on a neighbourhood of
//!   it ([`relative_degree_near`]), and why it is not defined ([`RelativeDegreeError`]);
//! - `zero_dynamics`: the coordinates `Φ(x) = [ξ; η]`, their Jacobian and the zero dynamics
//!   ([`coordinates`]), and the [`eigenvalues`] of their linearization.
//!
//! The files import [`crate::lie`] and [`crate::plant`], not one another (only the engine's tests
//! use `degree`); `tests_common` holds what the tests share, and `mod.rs` only declares and
//! re-exports.

mod degree;
mod engine;
#[cfg(test)]
mod tests_common;
mod zero_dynamics;

pub use crate::plant::InternalCoordinates;
pub(crate) use degree::{is_nonzero, neighbours};
pub use degree::{
    relative_degree, relative_degree_near, PointDegree, RelativeDegreeError, NEIGHBOURHOOD,
    NEIGHBOURS,
};
pub use engine::Engine;
pub(crate) use zero_dynamics::coordinates_of;
pub use zero_dynamics::{coordinates, eigenvalues, Coordinates, NoInternal};

/// The highest relative degree the engine linearizes: the core's.
pub use deadzone_core::MAX_RELATIVE_DEGREE;
