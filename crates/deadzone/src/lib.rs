//! `deadzone`: plants, linear design, sampled-data simulation and output for adaptive
//! fuzzy-logic deadzone compensation of feedback-linearizable plants.
//!
//! The controller itself lives in [`deadzone_core`] (`no_std`), re-exported as [`core`].
//!
//! # Cargo features
//!
//! | feature | default | what |
//! |---|---|---|
//! | `figures` | on | the module `plot` (plotters and the bundled DejaVu Sans font): reports and studies draw their PNG/SVG figures. Off: they write their CSV, JSON and Markdown only, and the library builds for `wasm32-unknown-unknown`. |
//! | `parallel` | on | the runs of a scenario or a study and the files of a report on rayon's thread pool ([`parallel`]). Off: one after another, with the same results bit for bit. |

#![forbid(unsafe_code)]
// Index loops mirror the equations (`Σ_i P_ij z_j`); iterator chains would hide them.
#![allow(clippy::needless_range_loop)]

pub use deadzone_core as core;

#[macro_use]
mod dispatch;

pub mod acceptance;
pub mod design;
pub mod format;
pub mod metrics;
pub mod plant;
pub mod sim;
pub mod trajectory;

pub use metrics::Metrics;
pub use trajectory::Trajectory;
pub mod analysis;
pub mod expr;
pub mod lie;
pub mod normal_form;
pub mod output;
pub mod parallel;
#[cfg(feature = "figures")]
pub mod plot;
#[cfg(not(feature = "figures"))]
#[path = "no_figures.rs"]
mod plot;
pub mod report;
pub mod run;
pub mod scenario;
pub mod signals;
pub mod study;
