//! Square plants of several inputs and outputs, `ẋ = f(x) + Σ_j g_j(x) u_j`, `y_i = h_i(x)`
//! (`m` of each, `1 ≤ m ≤ 4`): the plant and its exact normal form, and whether the method
//! applies (docs/mimo.md). The controller is not built yet: a run refuses such a plant.
//!
//! One concept a file:
//!
//! - `plant`: [`SquarePlant`], and the [`Channel`] from input `j` to output `i`, a
//!   single-input plant for the Lie machinery of [`crate::lie`];
//! - `text`: [`TextSquarePlant`], a square plant written in a scenario file, compiled by the
//!   single-input compiler;
//! - `normal_form`: the vector relative degree, `A(x)`, `b(x)`, `ξ`, `[ξ; η]` and the zero
//!   dynamics;
//! - `analysis`: the region and the condition of `A(x)` ([`analyze`]);
//! - `verdict`: the verdict ([`SquareVerdict`]) and its refusals ([`Refusal`]);
//! - `json`: the analysis as JSON;
//! - `scenario`: a scenario's square plant and its analysis.

mod analysis;
pub mod json;
mod normal_form;
mod plant;
mod scenario;
mod text;
mod verdict;

pub use analysis::{analyze, Refusal, SquareAnalysis, SquareRegion, SquareVerdict, ZeroDynamics};
pub use json::SquareAnalysisJson;
pub use normal_form::{
    condition, coordinates, normal_form, singular_values, vector_degree, vector_degree_near,
    DegreeError, SquareNormalForm,
};
pub use plant::{Channel, SquarePlant, MAX_INPUTS};
pub use text::TextSquarePlant;
