//! Histograms, optionally with a marked value.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{builder, FRAME, PLOT_H};
use crate::output::OutputError;
use crate::plot::legend::{legend_size, line_samples, place, Axes};
use crate::plot::render::{
    colour, draw_legend, draw_title, finite_range, house_style, invalid, render, tick_formatter,
    tight, Figure, Pattern, Reason, Stroke,
};

/// Histogram (see [`histogram`]).
struct Histogram<'a> {
    title: &'a str,
    x_label: &'a str,
    range: (f64, f64),
    counts: Vec<usize>,
    marker: Option<(f64, &'a str)>,
}

impl Figure for Histogram<'_> {
    fn height(&self) -> u32 {
        PLOT_H
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = draw_title(root, self.title)?;
        let (x0, x1) = self.range;
        let top = self.counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.08;
        let w = (x1 - x0) / self.counts.len() as f64;
        let mut data: Vec<(f64, f64, f64)> = Vec::new();
        for (k, &c) in self.counts.iter().enumerate().filter(|(_, &c)| c > 0) {
            let a = x0 + w * k as f64;
            data.extend((0..=8).map(|s| (a + w * s as f64 / 8.0, 0.0, c as f64)));
        }
        let labels: Vec<&str> = self.marker.iter().map(|m| m.1).collect();
        if let Some((m, _)) = self.marker {
            data.extend(line_samples(&[(m, 0.0), (m, top)]));
        }
        let axes = Axes {
            x: (x0, x1),
            y: (0.0, top),
            px: FRAME.plot_px(&body),
        };
        let legend = place(&data, &axes, legend_size(&labels));
        let top = legend.y.1;
        let mut chart = builder(&body)
            .build_cartesian_2d(x0..x1, 0f64..top)
            .reason()?;
        let fx = tick_formatter(x0, x1, 10);
        let fy = |v: &f64| {
            if v.fract() == 0.0 {
                format!("{v:.0}")
            } else {
                String::new()
            }
        };
        house_style(
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(10)
                .y_labels(8)
                .x_label_formatter(&fx)
                .y_label_formatter(&fy)
                .x_desc(self.x_label)
                .y_desc("count"),
        )
        .draw()
        .reason()?;
        let fill = colour(0).mix(0.85).filled();
        let edge = colour(0).stroke_width(1);
        for style in [fill, edge] {
            chart
                .draw_series(self.counts.iter().enumerate().filter(|(_, &c)| c > 0).map(
                    |(k, &c)| {
                        let a = x0 + w * k as f64;
                        Rectangle::new([(a, 0.0), (a + w, c as f64)], style)
                    },
                ))
                .reason()?;
        }
        if let Some((m, label)) = self.marker {
            let stroke = Stroke {
                colour: colour(1),
                width: 3,
                pattern: Pattern::Dashed { dash: 14, gap: 8 },
            };
            stroke.draw_line(&mut chart, vec![(m, 0.0), (m, top)], label)?;
            draw_legend(&mut chart, legend.corner)?;
        }
        Ok(())
    }
}

/// Writes `<stem>.png` and `<stem>.svg`: a histogram of the finite `values` in `bins` equal
/// bins spanning their range. If all are equal, the range is `v ± 10 %` (`± 0.5` for 0)
/// and the title says that every value is `v`.
///
/// Fails with [`OutputError::Plot`] if `bins` is zero or no value is finite.
pub fn histogram(
    stem: &Path,
    title: &str,
    x_label: &str,
    values: &[f64],
    bins: usize,
) -> Result<Vec<PathBuf>, OutputError> {
    histogram_marked(stem, title, x_label, values, bins, None)
}

/// Like [`histogram`], with `marker = Some((x, label))` drawn as a vertical dashed line at
/// `x` with the legend entry `label` (a threshold, say); the bins then span the values and
/// `x` together, so the line is always on the plot. A non-finite `x` is left out.
///
/// Fails with [`OutputError::Plot`] if `bins` is zero or no value is finite.
pub fn histogram_marked(
    stem: &Path,
    title: &str,
    x_label: &str,
    values: &[f64],
    bins: usize,
    marker: Option<(f64, &str)>,
) -> Result<Vec<PathBuf>, OutputError> {
    if bins == 0 {
        return Err(invalid(stem, "histogram with zero bins"));
    }
    let Some((lo, hi)) = finite_range(values.iter().copied()) else {
        return Err(invalid(stem, "histogram without finite values"));
    };
    let marker = marker.filter(|m| m.0.is_finite());
    let (lo, hi) = match marker {
        Some((m, _)) => (lo.min(m), hi.max(m)),
        None => (lo, hi),
    };
    let equal = (hi == lo).then_some(lo);
    let (lo, hi) = tight(Some(match equal {
        None => (lo, hi),
        Some(v) => {
            let half = if v == 0.0 { 0.5 } else { 0.1 * v.abs() };
            (v - half, v + half)
        }
    }));
    let title = match equal {
        Some(v) => format!(
            "{title} (all {} values {})",
            values.iter().filter(|v| v.is_finite()).count(),
            crate::format::number(v)
        ),
        None => title.to_string(),
    };
    let title = title.as_str();
    let mut counts = vec![0usize; bins];
    for &v in values.iter().filter(|v| v.is_finite()) {
        let k = ((v - lo) / (hi - lo) * bins as f64) as usize;
        counts[k.min(bins - 1)] += 1;
    }
    let fig = Histogram {
        title,
        x_label,
        range: (lo, hi),
        counts,
        marker,
    };
    render(stem, &fig)
}
