//! Square plants of several inputs and outputs, `ẋ = f(x) + Σ_j g_j(x) u_j`, `y_i = h_i(x)`
//! (`m` of each, `1 ≤ m ≤ 4`): the plant and its exact normal form, and whether the method
//! applies (docs/mimo.md), its controller's design and its closed-loop runs.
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
//! - `scenario`: a scenario's square plant and its analysis;
//! - `design`: the design of its runs from a scenario ([`SquareDesign`]);
//! - `compiled`: the normal form from native programs, one per channel;
//! - `sim`: the closed loop of one condition ([`simulate`]);
//! - `run`: the runs of a scenario and their metrics ([`run_square`]);
//! - [`output`]: their files ([`output::write_square`]).

mod analysis;
mod compiled;
mod design;
pub mod json;
mod normal_form;
pub mod output;
mod plant;
mod run;
mod scenario;
mod sim;
mod text;
mod verdict;

pub use analysis::{analyze, Refusal, SquareAnalysis, SquareRegion, SquareVerdict, ZeroDynamics};
pub use compiled::CompiledNormalForm;
pub use design::{InputDesign, OutputDesign, SquareDesign};
pub use json::SquareAnalysisJson;
pub use normal_form::{
    condition, coordinates, normal_form, normal_form_into, singular_values, vector_degree,
    vector_degree_near, DegreeError, SquareNormalForm,
};
pub use plant::{Channel, SquarePlant, MAX_INPUTS};
pub use run::{run_square, simulate_m, SquareRun, SquareRuns};
pub use sim::{simulate, SquareSimError, SquareTrajectory};
pub use text::TextSquarePlant;
