//! The scalar types plants and expressions are evaluated over: `f64` for simulation and
//! (nested) dual numbers of `num-dual` for exact derivatives (the Lie derivatives of
//! [`crate::lie`]). The lowest layer: [`crate::expr`], [`crate::plant`], [`crate::lie`] and
//! [`crate::normal_form`] all import it, and it imports none of them.

use num_dual::DualNum;

/// A scalar a plant can be evaluated in: `f64` or a (nested) dual number over `f64`.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}
impl<D: DualNum<Primitive = f64> + Copy> Scalar for D {}
