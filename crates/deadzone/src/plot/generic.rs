//! Generic figures for parameter studies: x–y lines, heat maps and histograms.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::render::{Frame, X_LABEL_AREA};

mod bands;
mod heat;
mod histogram;
mod lines;

pub use bands::bands_plot;
pub use heat::heat_map;
pub use histogram::{histogram, histogram_marked};
pub use lines::{line_plot, log_line_plot, log_log_plot, LOG_FLOOR};

/// Height of the line plot and the histogram \[px\].
const PLOT_H: u32 = 900;

/// Series with at most this many points also get a marker per point.
const MARKER_MAX: usize = 60;

/// The frame of the line plot and the histogram.
const FRAME: Frame = Frame {
    top: 10,
    bottom: 10,
    x_label: X_LABEL_AREA,
};

/// A chart builder on `area` with the common margins and label areas.
fn builder<'a, 'b, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
) -> ChartBuilder<'a, 'b, DB> {
    FRAME.builder(area)
}

/// Whether the finite values of `x` never decrease.
fn non_decreasing(x: &[f64]) -> bool {
    let mut prev = f64::NEG_INFINITY;
    x.iter().filter(|v| v.is_finite()).all(|&v| {
        let ok = v >= prev;
        prev = v;
        ok
    })
}
