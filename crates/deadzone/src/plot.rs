//! Figures: PNG (1600 px wide) and SVG renderings of runs and parameter studies.
//!
//! Every public function writes both `<stem>.png` and `<stem>.svg`, each of which appears
//! under its final name only once complete, and returns their paths. All text uses the
//! bundled DejaVu Sans (registered once as the `"sans-serif"` family), so no system fonts are
//! needed.
//!
//! Long series are never decimated by skipping samples: they are reduced to a min/max
//! [`envelope`] per pixel column and drawn as a vertical stroke per column joined into one
//! line, so a single-sample spike still shows.
//!
//! - [`case_figure`]: tracking comparison of several runs (paper Fig. 4/5).
//! - [`square_figure`]: a run of a plant of several inputs, a panel per output and input.
//! - [`zoom_figure`]: the commands `w`, `v`, `u` around a sign change of `w`.
//! - [`line_plot`], [`log_line_plot`], [`log_log_plot`], [`heat_map`], [`histogram`], [`histogram_marked`],
//!   [`bands_plot`]: generic figures for studies.
//!
//! Every legend sits in the corner of its chart where it covers no data (or, when every
//! corner holds data, above the data on a raised y axis); overlaid series differ in colour
//! and dash pattern, and a series equal to another to one pixel says so in the legend.

mod case_run;
mod generic;
mod legend;
mod render;
mod runs;
mod square;
mod zoom;

pub use case_run::CaseRun;
pub use generic::{
    bands_plot, heat_map, histogram, histogram_marked, line_plot, log_line_plot, log_log_plot,
    LOG_FLOOR,
};
pub use render::WIDTH;
pub use runs::case_figure;
pub use square::square_figure;
pub use zoom::zoom_figure;

/// Min/max envelope of the samples `(t[k], y[k])` with `t[k]` in `[t0, t1]`, one bucket per
/// pixel column.
///
/// The window is cut into `columns` equal time buckets; every non-empty bucket gives
/// `(bucket centre time, min y, max y)`, in time order. When fewer samples than `columns` lie
/// in the window, they are returned unchanged as `(t, y, y)`. Samples with a non-finite `y`
/// (or `t`) are skipped; only the common length of `t` and `y` is used. With `t1 <= t0` all
/// samples at `t0` fall into one bucket.
pub fn envelope(t: &[f64], y: &[f64], t0: f64, t1: f64, columns: usize) -> Vec<(f64, f64, f64)> {
    if columns == 0 {
        return Vec::new();
    }
    let n = t.len().min(y.len());
    let (t, y) = (&t[..n], &y[..n]);
    let inside = |&(&t, &y): &(&f64, &f64)| t >= t0 && t <= t1 && y.is_finite();
    // One pass bins the samples and counts them; the raw samples are gathered in a second
    // pass only when too few lie in the window.
    let span = t1 - t0;
    let mut lo = vec![f64::INFINITY; columns];
    let mut hi = vec![f64::NEG_INFINITY; columns];
    let mut count = 0;
    for (&t, &y) in t.iter().zip(y).filter(inside) {
        count += 1;
        let b = if span > 0.0 {
            (((t - t0) / span * columns as f64) as usize).min(columns - 1)
        } else {
            0
        };
        lo[b] = lo[b].min(y);
        hi[b] = hi[b].max(y);
    }
    if count < columns {
        return t
            .iter()
            .zip(y)
            .filter(inside)
            .map(|(&t, &y)| (t, y, y))
            .collect();
    }
    let width = span.max(0.0) / columns as f64;
    (0..columns)
        .filter(|&b| lo[b] <= hi[b])
        .map(|b| (t0 + (b as f64 + 0.5) * width, lo[b], hi[b]))
        .collect()
}

#[cfg(test)]
mod tests;
