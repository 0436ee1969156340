//! The named choices of a scenario: cases, conditions, and how the design, the compensator
//! and the linearization are chosen.

use serde::{Deserialize, Serialize};

/// The plant case of the paper's experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Case {
    /// `b = 0`: flexible joint, relative degree 4.
    Flex,
    /// `b > 0`: flexible joint with damping, relative degree 3.
    Flexdamp,
}

impl Case {
    /// All cases, in report order.
    pub const ALL: [Case; 2] = [Case::Flex, Case::Flexdamp];

    /// The name used in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Case::Flex => "flex",
            Case::Flexdamp => "flexdamp",
        }
    }

    /// The relative degree of the arm in this case.
    pub fn rho(self) -> usize {
        match self {
            Case::Flex => 4,
            Case::Flexdamp => 3,
        }
    }
}

/// The experimental condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Condition {
    /// No deadzone: `u = v = w`.
    Nodz,
    /// Deadzone, no compensation: `u = N(w)`.
    Dz,
    /// Deadzone and the adaptive fuzzy compensator: `u = N(w + d̂ᵀX(w))`.
    Dzcomp,
    /// Deadzone and the robust mode (docs/robust.md): extended-state observer, widths
    /// identified from the input equation, fuzzy compensator with `d̂ ∈ [0, d_max]`.
    Robust,
    /// Deadzone and ADRC: the robust mode's observer and linear feedback, no inverse.
    Adrc,
    /// Deadzone and PID-type computed torque with a fixed inverse at the nominal widths.
    Pid,
}

impl Condition {
    /// The paper's conditions, in report order (the default of a scenario).
    pub const ALL: [Condition; 3] = [Condition::Nodz, Condition::Dz, Condition::Dzcomp];

    /// Every condition: the paper's and the robust mode with its baselines (opt-in).
    pub const EVERY: [Condition; 6] = [
        Condition::Nodz,
        Condition::Dz,
        Condition::Dzcomp,
        Condition::Robust,
        Condition::Adrc,
        Condition::Pid,
    ];

    /// The name used in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Condition::Nodz => "nodz",
            Condition::Dz => "dz",
            Condition::Dzcomp => "dzcomp",
            Condition::Robust => "robust",
            Condition::Adrc => "adrc",
            Condition::Pid => "pid",
        }
    }

    /// A label for figures.
    pub fn label(self) -> &'static str {
        match self {
            Condition::Nodz => "no deadzone",
            Condition::Dz => "deadzone",
            Condition::Dzcomp => "deadzone + adaptive fuzzy compensator",
            Condition::Robust => "deadzone + robust mode (observer, identified widths)",
            Condition::Adrc => "deadzone + ADRC (observer, no inverse)",
            Condition::Pid => "deadzone + PID, fixed inverse at nominal widths",
        }
    }

    /// Whether the actuator has the deadzone.
    pub fn has_deadzone(self) -> bool {
        self != Condition::Nodz
    }

    /// Whether the controller estimates the widths (`dzcomp`, `robust`): Monte Carlo counts
    /// how often its final estimates are within `montecarlo.converged_within` of the truth.
    pub fn estimates_widths(self) -> bool {
        matches!(self, Condition::Dzcomp | Condition::Robust)
    }

    /// Whether the condition is one of the robust mode and its baselines (`robust`, `adrc`,
    /// `pid`), which read the `[robust]` and `[pid]` tables.
    pub fn is_robust_family(self) -> bool {
        matches!(self, Condition::Robust | Condition::Adrc | Condition::Pid)
    }
}

impl std::fmt::Display for Condition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::fmt::Display for Case {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How `P` is designed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Route {
    /// The σ-design of docs/scenario.md (`Pb` = coefficients of `(s + p)^(ρ−1)`).
    Sigma,
    /// The paper's route: `P A_c + A_cᵀ P = −2Q` with `Q = q I`.
    Lyapunov,
}

/// What compensates the deadzone in condition `dzcomp` (the baselines of a comparison).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CompensatorKind {
    /// The adaptive fuzzy compensator (the paper's method).
    #[default]
    Adaptive,
    /// A fixed inverse with the true widths: the ideal that adaptation should approach.
    FixedTrue,
    /// A fixed inverse with the nominal (wrong) widths `compensator.nominal`.
    FixedNominal,
    /// No compensation.
    None,
}

/// The membership functions of the precompensator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MembershipKind {
    /// The crisp indicators of (14).
    #[default]
    Crisp,
    /// `X₊ = (1 + tanh(w/ε))/2`: no switching of `v` at `w = 0`.
    Tanh,
}

/// How `ξ = T(x)`, `α` and `β` are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinearizationKind {
    /// Hand-coded where the plant has it (the built-in arm), the engine otherwise.
    #[default]
    Auto,
    /// The hand-coded forms of docs/errata.md part B (built-in arm only).
    Hand,
    /// The engine: Lie derivatives of the plant by automatic differentiation.
    Engine,
}
