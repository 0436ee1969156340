//! The verdict on a square plant ([`SquareVerdict`]) and why the method does not apply
//! ([`Refusal`]), each refusal in words that start with the field it comes from (`x0`,
//! `model.g`, `model.h[i]`, `model.eta`, `analysis`).

use std::fmt;

use crate::analysis::list;
use crate::format::number;

use super::normal_form::DegreeError;

/// How the method applies to a square plant.
#[derive(Debug, Clone, PartialEq)]
pub enum SquareVerdict {
    /// `Σρ_i = n` and `A(x)` nonsingular over the region: full input-output linearization.
    Full,
    /// `Σρ_i < n`, `A(x)` nonsingular, exponentially stable zero dynamics at the equilibrium.
    PartialStable,
    /// The method does not apply.
    NotApplicable(Refusal),
    /// The analysis cannot decide, with the reason.
    Undetermined(String),
}

/// Why the method does not apply to a square plant; each names the field it comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Refusal {
    /// A `ρ_i` is not defined at `x0` (or not on a neighbourhood of it).
    Degree(DegreeError),
    /// `Σρ_i > n`: `A(x)` cannot be nonsingular.
    DegreeTooHigh {
        /// `ρ`.
        rho: Vec<usize>,
        /// `n`.
        n: usize,
    },
    /// `A(x0)` is singular, but not around `x0`.
    SingularAtX0 {
        /// The singular values of `A(x0)`, largest first.
        sigma: Vec<f64>,
    },
    /// `A(x)` is singular at `x0` and everywhere it was evaluated around it, with every
    /// `ρ_i` defined: the plant needs a dynamic extension (integrators in front of inputs)
    /// before it can be decoupled.
    DynamicExtension {
        /// The rank of `A(x0)`.
        rank: usize,
        /// `m`.
        m: usize,
    },
    /// The vector relative degree is not the same over the region.
    DegreeVaries(String),
    /// `A(x)` is singular at samples of the region.
    SingularOnRegion {
        /// How many samples.
        count: usize,
        /// The first of them.
        at: Vec<f64>,
    },
    /// `det A(x)` changes sign over the region: `A` is singular on a surface inside it.
    DetSignChange {
        /// The smallest `det A` over the samples.
        lo: f64,
        /// The largest.
        hi: f64,
    },
    /// `∂[ξ; η]/∂x` is singular at `x0`.
    CoordinatesSingular,
    /// The given `η` are not internal coordinates: `max |L_{g_j} η_k| ≠ 0`.
    NotInternal {
        /// `max |L_{g_j} η_k(x0)|`.
        lg_eta: f64,
    },
    /// The zero dynamics are unstable at the equilibrium.
    UnstableZeroDynamics {
        /// The largest real part of their eigenvalues.
        re_max: f64,
    },
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Degree(e) => write!(f, "{e}"),
            Self::DegreeTooHigh { rho, n } => write!(
                f,
                "model.h: the relative degrees {rho:?} sum to {} > n = {n}: the decoupling \
                 matrix A(x) cannot be nonsingular",
                rho.iter().sum::<usize>()
            ),
            Self::SingularAtX0 { sigma } => write!(
                f,
                "x0: the decoupling matrix A(x0) is singular (singular values {}): the \
                 linearizing law u = A(x)^-1 (r - b(x)) does not exist there",
                list(sigma)
            ),
            Self::DynamicExtension { rank, m } => write!(
                f,
                "model.g: the decoupling matrix A(x) has rank {rank} < m = {m} at x0 and \
                 around it, with every relative degree defined: the plant needs dynamic \
                 extension (integrators in front of some inputs) before it can be decoupled"
            ),
            Self::DegreeVaries(why) => write!(
                f,
                "analysis: the vector relative degree is not the same over the region ({why}): \
                 the linearizing law is singular there"
            ),
            Self::SingularOnRegion { count, at } => write!(
                f,
                "analysis: the decoupling matrix A(x) is singular at {count} samples of the \
                 region (e.g. x = {})",
                list(at)
            ),
            Self::DetSignChange { lo, hi } => write!(
                f,
                "analysis: det A(x) changes sign over the region ({} .. {}): A is singular on \
                 a surface inside it",
                number(*lo),
                number(*hi)
            ),
            Self::CoordinatesSingular => {
                f.write_str("x0: the Jacobian of [xi; eta] is singular at x0")
            }
            Self::NotInternal { lg_eta } => write!(
                f,
                "model.eta: the given eta are not internal coordinates: max |L_gj eta_k| = {} != 0",
                number(*lg_eta)
            ),
            Self::UnstableZeroDynamics { re_max } => write!(
                f,
                "model.eta: the zero dynamics are unstable at the equilibrium (eigenvalue with \
                 real part {}): keeping the outputs on their references lets the internal \
                 state diverge",
                number(*re_max)
            ),
        }
    }
}

impl SquareVerdict {
    /// Whether the method applies.
    pub fn applies(&self) -> bool {
        matches!(self, Self::Full | Self::PartialStable)
    }
}

impl fmt::Display for SquareVerdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Full => f.write_str(
                "applies: full input-output linearization (sum of the relative degrees = n)",
            ),
            Self::PartialStable => f.write_str(
                "applies: partial input-output linearization with exponentially stable zero dynamics",
            ),
            Self::NotApplicable(r) => write!(f, "does not apply: {r}"),
            Self::Undetermined(why) => write!(f, "undetermined: {why}"),
        }
    }
}
