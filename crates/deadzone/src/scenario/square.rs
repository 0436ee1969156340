//! `[mimo]`: what a plant of several inputs and outputs adds to a scenario (docs/mimo.md):
//! a reference and a pole per output, an adaptation gain and initial estimates per input,
//! each table naming its output or input. Absent, every output takes `[reference]` and
//! `design.p`, every input the recipe's gain and `d̂(0) = 0`.

use serde::{Deserialize, Serialize};

/// `[mimo]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SquareSpec {
    /// `[[mimo.output]]`: one table per output that differs from the common settings.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub output: Vec<SquareOutput>,
    /// `[[mimo.input]]`: one table per input that differs from the recipe.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub input: Vec<SquareInput>,
    /// The e-modification gain `k_e` in place of the recipe's `κ a_M F₀ / (p d_nom)`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k_e: Option<f64>,
    /// The smallest admissible pivot of `A(x)`'s elimination (absent: `design.alpha_min`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pivot_min: Option<f64>,
}

/// `[[mimo.output]]`: the reference model and pole of one output; a field left out is the
/// common one (`[reference]`, `design.p`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SquareOutput {
    /// The output's name (`model.outputs`).
    pub output: String,
    /// The period of its reference sine \[s\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub period: Option<f64>,
    /// The amplitude of its `z_m1` (units of the output).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub a: Option<f64>,
    /// Its operating point (units of the output): `r_d` gains `F₀·offset`, `z_m` starts there.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub offset: Option<f64>,
    /// Its closed-loop pole `−p` of multiplicity `ρ_i` \[1/s\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p: Option<f64>,
}

/// `[[mimo.input]]`: the adaptation of one input's widths.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SquareInput {
    /// The input's name (`model.inputs`).
    pub input: String,
    /// `γ_j` in place of the recipe's `λ / Σ_i (A_ij(x0)² / p_i)`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
    /// `d̂_j(0) = [d̂₊, d̂₋]` (units of the input; absent: 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dhat0: Option<[f64; 2]>,
}
