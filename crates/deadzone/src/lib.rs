//! `deadzone`: plants, linear design, sampled-data simulation and output for adaptive
//! fuzzy-logic deadzone compensation of feedback-linearizable plants.
//!
//! The controller itself lives in [`deadzone_core`] (`no_std`), re-exported as [`core`].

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
pub mod plot;
pub mod report;
pub mod run;
pub mod scalar;
pub mod scenario;
pub mod signals;
pub mod study;
