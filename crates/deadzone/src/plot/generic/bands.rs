//! Percentile bands over time on a log10 axis: the outer band, the inner band and the median.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::lines::decade_label;
use super::{builder, FRAME, PLOT_H};
use crate::output::OutputError;
use crate::plot::legend::{legend_size, place, Axes};
use crate::plot::render::{
    colour, draw_legend, draw_title, finite_range, house_style, invalid, padded, render,
    tick_formatter, tight, Figure, Reason, Stroke,
};

/// The band figure (see [`bands_plot`]).
struct BandsPlot<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    /// `(t, [q_lo, q_inner_lo, median, q_inner_hi, q_hi])` in log10, bins with all five finite.
    points: Vec<(f64, [f64; 5])>,
    labels: [&'a str; 3],
    x_range: (f64, f64),
}

impl Figure for BandsPlot<'_> {
    fn height(&self) -> u32 {
        PLOT_H
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = draw_title(root, self.title)?;
        let (x0, x1) = self.x_range;
        let (y0, y1) = padded(finite_range(
            self.points.iter().flat_map(|(_, q)| [q[0], q[4]]),
        ));
        let data: Vec<(f64, f64, f64)> =
            self.points.iter().map(|(t, q)| (*t, q[0], q[4])).collect();
        let axes = Axes {
            x: (x0, x1),
            y: (y0, y1),
            px: FRAME.plot_px(&body),
        };
        let legend = place(&data, &axes, legend_size(&self.labels));
        let (y0, y1) = legend.y;
        let mut chart = builder(&body).build_cartesian_2d(x0..x1, y0..y1).reason()?;
        let fx = tick_formatter(x0, x1, 10);
        house_style(
            chart
                .configure_mesh()
                .x_labels(10)
                .y_labels(((y1 - y0).ceil() as usize + 1).clamp(2, 20))
                .x_label_formatter(&fx)
                .y_label_formatter(&decade_label)
                .x_desc(self.x_label)
                .y_desc(self.y_label),
        )
        .draw()
        .reason()?;
        // The band between percentiles `lo` and `hi`: up along `hi`, back along `lo`.
        let band = |lo: usize, hi: usize| -> Vec<(f64, f64)> {
            let up = self.points.iter().map(|(t, q)| (*t, q[hi]));
            let down = self.points.iter().rev().map(|(t, q)| (*t, q[lo]));
            up.chain(down).collect()
        };
        for (k, (lo, hi, alpha)) in [(0, 4, 0.22), (1, 3, 0.5)].into_iter().enumerate() {
            let fill = colour(0).mix(alpha).filled();
            chart
                .draw_series(std::iter::once(Polygon::new(band(lo, hi), fill)))
                .reason()?
                .label(self.labels[k])
                .legend(move |(x, y)| Rectangle::new([(x, y - 8), (x + 30, y + 8)], fill));
        }
        let median: Vec<(f64, f64)> = self.points.iter().map(|(t, q)| (*t, q[2])).collect();
        Stroke::solid(colour(1), 3).draw_line(&mut chart, median, self.labels[2])?;
        draw_legend(&mut chart, legend.corner)?;
        Ok(())
    }
}

/// Writes `<stem>.png` and `<stem>.svg`: percentile bands of a positive quantity over time
/// on a log10 axis. `q[i]` holds, at time `t[i]`, five increasing percentiles (for example
/// 5, 25, 50, 75 and 95 %): the band between the first and the last is filled light, the one
/// between the second and the fourth darker, and the middle one is a line. `labels` name the
/// outer band, the inner band and the line in the legend. Values are drawn as
/// `log10(max(v, floor))`, `floor =` [`super::LOG_FLOOR`] `×` the largest value; times whose
/// five values are not all finite are left out. Ticks read as powers of ten.
///
/// Fails with [`OutputError::Plot`] if no time has five finite values.
pub fn bands_plot(
    stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    t: &[f64],
    q: &[[f64; 5]],
    labels: [&str; 3],
) -> Result<Vec<PathBuf>, OutputError> {
    let ok: Vec<(f64, [f64; 5])> = t
        .iter()
        .zip(q)
        .filter(|(t, q)| t.is_finite() && q.iter().all(|v| v.is_finite()))
        .map(|(t, q)| (*t, *q))
        .collect();
    let top = ok
        .iter()
        .flat_map(|(_, q)| q.iter())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if ok.is_empty() {
        return Err(invalid(stem, "percentile bands without finite values"));
    }
    let floor = if top > 0.0 {
        super::LOG_FLOOR * top
    } else {
        1.0
    };
    let points = ok
        .iter()
        .map(|(t, q)| (*t, q.map(|v| v.abs().max(floor).log10())))
        .collect();
    let x_range = tight(finite_range(ok.iter().map(|p| p.0)));
    render(
        stem,
        &BandsPlot {
            title,
            x_label,
            y_label,
            points,
            labels,
            x_range,
        },
    )
}
