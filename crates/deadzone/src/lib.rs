//! `deadzone`: plants, linear design, sampled-data simulation and output for adaptive
//! fuzzy-logic deadzone compensation of feedback-linearizable plants.
//!
//! The controller itself lives in [`deadzone_core`] (`no_std`), re-exported as [`core`].
//!
//! # From a scenario file to a study: the layers
//!
//! Each layer imports only the layers above it (`python3 scripts/module_cycles.py .`
//! lists any cycle among the top-level modules):
//!
//! | layer | module | what |
//! |---|---|---|
//! | schema | [`scenario::schema`], [`scenario::kinds`], [`scenario::studies`] | the serde types of a scenario file, the study tables (`[[sweep]]`, `[montecarlo]`) with them |
//! | validation | `scenario::validate` | every field checked, errors naming the field ([`scenario::FieldPath`]) |
//! | resolution | `scenario::resolve` ([`scenario::Scenario::runs`]) | the design of each case and condition, into a typed [`scenario::RunSpec`] |
//! | run specification | [`scenario::spec`] | true plant, controller design, experiment; lengths checked once against `n` and `ρ` |
//! | run | [`run`] | one spec to one [`run::RunOutcome`] through the simulator ([`sim`]) |
//! | sensing | [`sensing`] | what the controller sees and drives: sensors, state estimators, the drive |
//! | applicability | [`applicability`] | the analyses of a scenario that resolve or run it (`check_applicable`, `analyze_along_trajectory`) |
//! | studies | [`study`] | compare, sweep, Monte Carlo: many runs, recorded run by run |
//! | output | [`report`], [`output`], [`plot`] | files and figures of runs and studies |
//!
//! Below them: the plants ([`plant`]), their Lie derivatives and normal form ([`lie`],
//! [`normal_form`]), the linear design ([`design`]), the analysis of a plant ([`analysis`])
//! and the simulator ([`sim`]); beside them, plants of several inputs and outputs, their
//! normal form and analysis ([`mimo`], docs/mimo.md; no controller yet).
//!
//! # Cargo features
//!
//! | feature | default | what |
//! |---|---|---|
//! | `figures` | on | the module `plot` (plotters and the bundled DejaVu Sans font): reports and studies draw their PNG/SVG figures. Off: they write their CSV, JSON and Markdown only, and the library builds for `wasm32-unknown-unknown`. |
//! | `parallel` | on | the runs of a scenario or a study and the files of a report on rayon's thread pool ([`parallel`]). Off: one after another, with the same results bit for bit. |
//! | `scenario-files` | on | scenario files in TOML ([`scenario::Scenario::from_toml`], `to_toml`) and the studies defined in them ([`study`]). Off: scenarios are built in Rust; a report writes `scenario.json` instead of `scenario.toml`. |

#![forbid(unsafe_code)]
// Index loops mirror the equations (`Σ_i P_ij z_j`); iterator chains would hide them.
#![allow(clippy::needless_range_loop)]

pub use deadzone_core as core;

pub mod acceptance;
pub mod design;
pub mod format;
pub mod guarantee;
pub mod metrics;
pub mod mimo;
pub mod plant;
pub mod recording;
pub mod sim;
pub mod trajectory;
pub mod tuning;

pub use metrics::Metrics;
pub use trajectory::Trajectory;
pub mod analysis;
pub mod applicability;
pub mod expr;
pub mod learning;
pub mod lie;
pub mod margin;
pub mod normal_form;
pub mod output;
pub mod parallel;
#[cfg(feature = "figures")]
pub mod plot;
#[cfg(not(feature = "figures"))]
#[path = "no_figures.rs"]
mod plot;
pub mod report;
pub mod robust;
pub mod run;
#[cfg(feature = "scenario-files")]
pub mod run_folder;
pub mod scalar;
pub mod scenario;
pub mod sensing;
pub mod signals;
#[cfg(feature = "scenario-files")]
pub mod study;
pub mod theorem;
