//! `deadzone-core`: the controller of adaptive fuzzy-logic deadzone compensation with
//! feedback linearization, for microcontrollers and simulators alike.
//!
//! `#![no_std]`, no allocation, generic over `f32` and `f64` (any [`num_traits::Float`]).
//! Nothing here knows the plant: the caller supplies the normal-form coordinates
//! `ξ = T(x)`, `α(x) = L_g L_f^{ρ-1} h` and `β(x) = L_f^ρ h` at each control instant.
//!
//! Equation numbers refer to the seed paper; the corrected forms are those of its errata
//! (E4 for the saturation form of the deadzone, E5/E6 for the throughput and the tuning law).
//!
//! | module | concept | paper |
//! |---|---|---|
//! | [`deadzone`] | actuator deadzone `u = N(v)` | (10)-(12) |
//! | [`membership`] | fuzzy basis `X(w) = [X₊(w), −X₋(w)]` | (14), (19) |
//! | [`compensator`] | precompensator `v = w + d̂ᵀX(w)` | (16)-(21) |
//! | [`adaptation`] | width estimator `d̂` (corrected tuning law) | (34), E6 |
//! | [`tracking`] | reference model, tracking law `r = −Fξ + r_d`, `w = (r − β)/α` | (27), (31), (32) |
//! | [`controller`] | one step per control period | Fig. 2 |
//! | [`rk4`] | classical Runge–Kutta step on fixed arrays | — |
//! | [`clock`] | time as an integer count of control periods (firmware) | — |
//! | [`degree`] | the relative degree from run time to const generics ([`dispatch_rho!`]) | — |
//! | [`any_degree`] | a controller of a relative degree chosen at run time ([`AnyDegree`]) | Fig. 2 |
//! | [`observer`] | extended-state observer on `y` and its derivatives, exact ZOH | robust.md (R1)-(R3) |
//! | [`regression`] | width identification from the input equation (RLS, projection) | robust.md (R4), (R5) |
//! | [`robust`] | the robust mode: observer + tracking + compensator + identification | robust.md (R6) |
//! | [`lu`] | LU with partial pivoting of a small square matrix | — |
//! | [`square`] | the controller of a square plant: `w = A(x)⁻¹(r − b)`, one compensator and law per input | mimo.md |
//!
//! ```
//! use deadzone_core::{Controller, Measurement, Mode, WidthEstimator, Crisp};
//! // Relative degree 1 plant, ẏ = u, with a deadzone in front of it.
//! let estimator = WidthEstimator::new([1.0, 1.0], 0.0).unwrap();
//! let mut ctl = Controller::<f64, 1, _>::builder([5.0], [1.0])
//!     .mode(Mode::Adaptive(estimator))
//!     .membership(Crisp)
//!     .build()
//!     .unwrap();
//! let m = Measurement { xi: [0.1], zm: [0.0], alpha: 1.0, beta: 0.0, r_d: 0.0 };
//! let step = ctl.step(&m, 1e-3).unwrap();
//! assert_eq!(step.w, -0.5); // w = (r − β)/α with r = −F ξ + r_d
//! assert_eq!(step.v, -0.5); // d̂ starts at zero
//! // σ = z̃ᵀPb = 0.1 > 0 on the negative side: the law raises d̂₋ (E6).
//! assert!(ctl.dhat()[1] > 0.0 && ctl.dhat()[0] == 0.0);
//! ```
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]
// Index loops mirror the equations (`Σ_i F_i ξ_i`); iterator chains would hide them.
#![allow(clippy::needless_range_loop)]

pub use num_traits;

pub mod adaptation;
pub mod any_degree;
pub mod clock;
pub mod compensator;
pub mod controller;
pub mod deadzone;
pub mod degree;
pub mod drive;
mod error;
pub mod estimator;
pub mod lu;
pub mod membership;
pub mod observer;
pub mod regression;
pub mod rk4;
pub mod robust;
pub mod square;
pub mod tracking;

pub use adaptation::WidthEstimator;
pub use any_degree::AnyDegree;
pub use clock::TickClock;
pub use compensator::{FuzzyCompensator, Precompensation};
pub use controller::{Controller, ControllerBuilder, Measurement, Mode, Step};
pub use deadzone::Deadzone;
pub use degree::MAX_RELATIVE_DEGREE;
pub use drive::{Drive, MAX_DRIVE_DELAY};
pub use error::Error;
pub use membership::{Crisp, Membership, Tanh};
pub use observer::Eso;
pub use regression::InputRegression;
pub use robust::{RobustBuilder, RobustController, RobustMeasurement, RobustStep};
pub use square::{SquareBuilder, SquareController, SquareMeasurement, SquareStep};
pub use tracking::{linearizing_input, tracking_input, ReferenceModel};

/// Euclidean dot product `aᵀb` of two fixed-size vectors, summed in ascending index order.
#[inline]
pub fn dot<T: num_traits::Float, const N: usize>(a: &[T; N], b: &[T; N]) -> T {
    let mut s = T::zero();
    for i in 0..N {
        s = s + a[i] * b[i];
    }
    s
}

/// Euclidean norm `‖a‖ = √(aᵀa)`.
#[inline]
pub fn norm<T: num_traits::Float, const N: usize>(a: &[T; N]) -> T {
    dot(a, a).sqrt()
}

/// Whether every component of `v` is finite, with one comparison: `x − x` is `+0` for every
/// finite `x` and NaN for NaN and `±∞`, and a sum of such terms is `0` exactly when all are.
/// Branch-free; the caller finds the culprit in a `#[cold]` function only when this fails.
#[inline(always)]
#[allow(clippy::eq_op)] // `x - x` is the point: it is not 0 for NaN and infinities
pub(crate) fn all_finite<T: num_traits::Float, const K: usize>(v: [T; K]) -> bool {
    let mut s = T::zero();
    for x in v {
        s = s + (x - x);
    }
    s == T::zero()
}

/// Lossy conversion of a scalar to `f64`, for error reports.
#[inline]
pub(crate) fn to_f64<T: num_traits::Float>(x: T) -> f64 {
    x.to_f64().unwrap_or(f64::NAN)
}
