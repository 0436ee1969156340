//! Theorem 1's guarantee, computed: the radii outside which `V̇ < 0` (eqs. (41)–(43) with the
//! corrections E7–E8 of docs/errata.md), every quantity they come from, their sensitivity to
//! the gains, and the measurement of a run beside them. The derivation is docs/theorem.md.
//!
//! - [`lyapunov`]: `Q = −(P A_c + A_cᵀ P)/2`, `Q_min`, `λ(P)`, `‖Pb‖` of a design;
//! - [`mismatch`]: the bounds `δ_M` and `ε_M` of the throughput mismatch, per membership;
//! - [`radii`]: the two radii `‖z̃‖ ≤ B_z`, `‖d̃‖ ≤ B_d`, the ultimate bound and the
//!   derivatives with respect to `k_e` and `Γ`;
//! - [`monitor`]: `‖z̃(t)‖`, `‖d̃(t)‖`, `V(t)` of a run, online in bounded memory.
//!
//! Pure: numbers in, numbers out.

pub mod lyapunov;
pub mod mismatch;
pub mod monitor;
pub mod radii;

pub use lyapunov::LyapunovData;
pub use mismatch::Mismatch;
pub use monitor::{Measured, TheoremMonitor};
pub use radii::{Radii, RadiiInputs, Sensitivity};

/// Why a bound cannot be computed: an input out of range, named.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TheoremError {
    /// An input is not finite, or out of its range.
    #[error("{field}: expected {expected}, got {value}")]
    Invalid {
        /// The input's name.
        field: &'static str,
        /// What it must be.
        expected: &'static str,
        /// What it is.
        value: f64,
    },
    /// A matrix has the wrong shape.
    #[error("{field}: expected {expected}x{expected}, got {rows} rows")]
    Shape {
        /// The matrix's name.
        field: &'static str,
        /// `ρ`.
        expected: usize,
        /// The rows it has (or a row's length where that is wrong).
        rows: usize,
    },
    /// `Q = −(P A_c + A_cᵀ P)/2` is not positive definite: `V` is no Lyapunov function.
    #[error("Q = -(P Ac + Acᵀ P)/2 is not positive definite (its smallest eigenvalue is {q_min}): the design gives no Lyapunov function")]
    NotPositiveDefinite {
        /// The smallest eigenvalue of `Q`.
        q_min: f64,
    },
}

/// `value` if it is finite and `> 0` (`≥ 0` with `zero_ok`), else [`TheoremError::Invalid`].
pub(crate) fn check(field: &'static str, value: f64, zero_ok: bool) -> Result<f64, TheoremError> {
    let ok = value.is_finite() && (value > 0.0 || (zero_ok && value == 0.0));
    if ok {
        Ok(value)
    } else {
        Err(TheoremError::Invalid {
            field,
            expected: if zero_ok {
                "finite and >= 0"
            } else {
                "finite and > 0"
            },
            value,
        })
    }
}
