//! The figure calls of the reports and studies in a build without the cargo feature
//! `figures` (no plotters, no bundled font: the library then builds for `wasm32`).
//!
//! Each function has the signature of its namesake in `plot` and writes nothing: it returns
//! no files, so a report or a study writes its CSV, JSON and Markdown and no figure. The
//! module is private; the public `plot` exists only with `figures`. A change of a signature
//! in `plot` must be made here too (CI builds without default features, so a mismatch fails).

// Without `scenario-files` there are no studies, the main callers of these functions.
#![cfg_attr(not(feature = "scenario-files"), allow(dead_code))]

use std::path::{Path, PathBuf};

#[path = "plot/case_run.rs"]
mod case_run;
pub use case_run::CaseRun;

use crate::output::OutputError;
use crate::signals::Signals;

/// The floor of the log plots, as in `plot` (only its value is used without figures).
pub const LOG_FLOOR: f64 = 1e-16;

/// No figure: no files.
pub fn line_plot(
    _stem: &Path,
    _title: &str,
    _x_label: &str,
    _y_label: &str,
    _series: &[(&str, &[f64], &[f64])],
) -> Result<Vec<PathBuf>, OutputError> {
    Ok(Vec::new())
}

/// No figure: no files.
pub fn log_line_plot(
    _stem: &Path,
    _title: &str,
    _x_label: &str,
    _y_label: &str,
    _series: &[(&str, &[f64], &[f64])],
) -> Result<Vec<PathBuf>, OutputError> {
    Ok(Vec::new())
}

/// No figure: no files.
pub fn bands_plot(
    _stem: &Path,
    _title: &str,
    _x_label: &str,
    _y_label: &str,
    _t: &[f64],
    _q: &[[f64; 5]],
    _labels: [&str; 3],
) -> Result<Vec<PathBuf>, OutputError> {
    Ok(Vec::new())
}

/// No figure: no files.
#[allow(clippy::too_many_arguments)]
pub fn heat_map(
    _stem: &Path,
    _title: &str,
    _x_label: &str,
    _y_label: &str,
    _xs: &[f64],
    _ys: &[f64],
    _z: &[f64],
    _z_label: &str,
) -> Result<Vec<PathBuf>, OutputError> {
    Ok(Vec::new())
}

/// No figure: no files.
pub fn histogram(
    _stem: &Path,
    _title: &str,
    _x_label: &str,
    _values: &[f64],
    _bins: usize,
) -> Result<Vec<PathBuf>, OutputError> {
    Ok(Vec::new())
}

/// No figure: no files.
pub fn histogram_marked(
    _stem: &Path,
    _title: &str,
    _x_label: &str,
    _values: &[f64],
    _bins: usize,
    _marker: Option<(f64, &str)>,
) -> Result<Vec<PathBuf>, OutputError> {
    Ok(Vec::new())
}

/// No figure: no files.
pub fn case_figure(
    _stem: &Path,
    _title: &str,
    _signals: &Signals,
    _runs: &[CaseRun<'_>],
    _d_true: [f64; 2],
) -> Result<Vec<PathBuf>, OutputError> {
    Ok(Vec::new())
}

/// No figure: no files.
pub fn zoom_figure(
    _stem: &Path,
    _title: &str,
    _signals: &Signals,
    _runs: &[CaseRun<'_>],
) -> Result<Vec<PathBuf>, OutputError> {
    Ok(Vec::new())
}

/// No figure: no files.
pub fn square_figure(
    _stem: &Path,
    _title: &str,
    _outputs: &[(&Signals, CaseRun<'_>)],
    _inputs: &[(&Signals, CaseRun<'_>, [f64; 2])],
) -> Result<Vec<PathBuf>, OutputError> {
    Ok(Vec::new())
}
