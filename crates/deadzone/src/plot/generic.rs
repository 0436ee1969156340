//! Generic figures for parameter studies: x–y lines, heat maps and histograms.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::envelope;
use super::render::{
    colour, columns, draw_legend, draw_title, finite_range, font, house_style, invalid, padded,
    render, tick_formatter, tight, Figure, Reason, Trace, DESC_SIZE, MARGIN_L, MARGIN_R, TICK_SIZE,
    X_LABEL_AREA, Y_LABEL_AREA,
};
use crate::output::OutputError;

/// Height of the line plot and the histogram \[px\].
const PLOT_H: u32 = 900;
/// Height of the heat map \[px\].
const HEAT_H: u32 = 1000;
/// Width of the colour-bar column of the heat map \[px\].
const BAR_W: u32 = 250;
/// Series with at most this many points also get a marker per point.
const MARKER_MAX: usize = 60;

/// A chart builder on `area` with the common margins and label areas.
fn builder<'a, 'b, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(area);
    b.margin_left(MARGIN_L)
        .margin_right(MARGIN_R)
        .margin_top(10)
        .margin_bottom(10)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA);
    b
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

/// Line plot of several labelled series (see [`line_plot`]).
struct LinePlot<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    series: &'a [(&'a str, &'a [f64], &'a [f64])],
    x_range: (f64, f64),
}

impl Figure for LinePlot<'_> {
    fn height(&self) -> u32 {
        PLOT_H
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = draw_title(root, self.title)?;
        let (x0, x1) = self.x_range;
        let cols = columns(&body);
        let traces: Vec<Trace> = self
            .series
            .iter()
            .map(|&(_, x, y)| {
                let n = x.len().min(y.len());
                let (x, y) = (&x[..n], &y[..n]);
                if non_decreasing(x) {
                    Trace::Envelope(envelope(x, y, x0, x1, cols))
                } else {
                    Trace::Line(
                        x.iter()
                            .zip(y)
                            .map(|(&a, &b)| (a, b))
                            .filter(|p| p.0.is_finite() && p.1.is_finite())
                            .collect(),
                    )
                }
            })
            .collect();
        let (y0, y1) = padded(finite_range(
            traces
                .iter()
                .filter_map(Trace::y_range)
                .flat_map(|(a, b)| [a, b]),
        ));
        let mut chart = builder(&body).build_cartesian_2d(x0..x1, y0..y1).reason()?;
        let fx = tick_formatter(x0, x1, 10);
        let fy = tick_formatter(y0, y1, 8);
        house_style(
            chart
                .configure_mesh()
                .x_labels(10)
                .y_labels(8)
                .x_label_formatter(&fx)
                .y_label_formatter(&fy)
                .x_desc(self.x_label)
                .y_desc(self.y_label),
        )
        .draw()
        .reason()?;
        let mut labelled = false;
        for (i, (&(label, _, _), trace)) in self.series.iter().zip(&traces).enumerate() {
            if trace.len() <= MARKER_MAX {
                let fill = colour(i).filled();
                chart
                    .draw_series(trace.points().into_iter().map(|p| Circle::new(p, 5, fill)))
                    .reason()?;
            }
            trace.draw(&mut chart, colour(i), 3, label)?;
            labelled |= !label.is_empty();
        }
        if labelled {
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    }
}

/// Writes `<stem>.png` and `<stem>.svg`: one line per labelled series of `(x, y)` pairs.
///
/// Series whose `x` never decreases (time series, sweeps) are drawn through their per-pixel
/// [`envelope`]; others are drawn point to point. Series of at most 60 points also get a
/// marker per point. Series with an empty label stay out of the legend; non-finite values
/// are skipped.
///
/// Fails with [`OutputError::Plot`] if no series holds a finite point.
pub fn line_plot(
    stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(&str, &[f64], &[f64])],
) -> Result<Vec<PathBuf>, OutputError> {
    let points = series.iter().flat_map(|&(_, x, y)| x.iter().zip(y));
    let x_range = finite_range(points.filter(|(_, y)| y.is_finite()).map(|(&x, _)| x));
    if x_range.is_none() {
        return Err(invalid(stem, "line plot without finite points"));
    }
    let fig = LinePlot {
        title,
        x_label,
        y_label,
        series,
        x_range: tight(x_range),
    };
    render(stem, &fig)
}

/// Perceptually uniform colour map (viridis anchors), `s` in `[0, 1]`.
pub(crate) fn viridis(s: f64) -> RGBColor {
    const ANCHORS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let s = if s.is_finite() {
        s.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = s * (ANCHORS.len() - 1) as f64;
    let i = (x.floor() as usize).min(ANCHORS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (ANCHORS[i], ANCHORS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + f * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Cell edges around increasing centres (midpoints; the outer cells mirrored). Halves are
/// taken before adding, `0.5 a + 0.5 b` (equal to `0.5 (a + b)` unless that overflows), so
/// centres near `±f64::MAX` give finite edges; the outer ones are kept within `±f64::MAX`.
fn edges(c: &[f64]) -> Vec<f64> {
    let finite = |v: f64| v.clamp(-f64::MAX, f64::MAX);
    match c.len() {
        0 => vec![],
        1 => vec![finite(c[0] - 0.5), finite(c[0] + 0.5)],
        n => {
            let mut e = Vec::with_capacity(n + 1);
            e.push(finite(c[0] - (0.5 * c[1] - 0.5 * c[0])));
            e.extend(c.windows(2).map(|w| 0.5 * w[0] + 0.5 * w[1]));
            e.push(finite(c[n - 1] + (0.5 * c[n - 1] - 0.5 * c[n - 2])));
            e
        }
    }
}

/// Heat map with colour bar (see [`heat_map`]).
struct HeatMap<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    z_label: &'a str,
    x_edges: Vec<f64>,
    y_edges: Vec<f64>,
    z: &'a [f64],
    z_range: (f64, f64),
}

impl Figure for HeatMap<'_> {
    fn height(&self) -> u32 {
        HEAT_H
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = draw_title(root, self.title)?;
        let (left, right) = body.split_horizontally(super::WIDTH - BAR_W);
        let (xe, ye) = (&self.x_edges, &self.y_edges);
        let (x0, x1) = tight(Some((xe[0], xe[xe.len() - 1])));
        let (y0, y1) = tight(Some((ye[0], ye[ye.len() - 1])));
        let mut chart = builder(&left).build_cartesian_2d(x0..x1, y0..y1).reason()?;
        let fx = tick_formatter(x0, x1, 10);
        let fy = tick_formatter(y0, y1, 10);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(10)
            .y_labels(10)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .label_style(font(TICK_SIZE))
            .axis_desc_style(font(DESC_SIZE))
            .draw()
            .reason()?;
        let (z0, z1) = self.z_range;
        let nx = xe.len() - 1;
        let missing = RGBColor(200, 200, 200);
        chart
            .draw_series(self.z.iter().enumerate().map(|(k, &z)| {
                let (i, j) = (k % nx, k / nx);
                let c = if z.is_finite() {
                    viridis((z - z0) / (z1 - z0))
                } else {
                    missing
                };
                Rectangle::new([(xe[i], ye[j]), (xe[i + 1], ye[j + 1])], c.filled())
            }))
            .reason()?;

        // Colour bar: labels and description on its right.
        let mut bar = ChartBuilder::on(&right)
            .margin_left(10)
            .margin_right(10)
            .margin_top(10)
            .margin_bottom(10 + X_LABEL_AREA)
            .right_y_label_area_size(Y_LABEL_AREA + 20)
            .build_cartesian_2d(0f64..1f64, z0..z1)
            .reason()?;
        let fz = tick_formatter(z0, z1, 10);
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(10)
            .y_label_formatter(&fz)
            .y_desc(self.z_label)
            .label_style(font(TICK_SIZE))
            .axis_desc_style(font(DESC_SIZE))
            .draw()
            .reason()?;
        const STEPS: usize = 256;
        bar.draw_series((0..STEPS).map(|k| {
            let a = z0 + (z1 - z0) * k as f64 / STEPS as f64;
            let b = z0 + (z1 - z0) * (k + 1) as f64 / STEPS as f64;
            let c = viridis((k as f64 + 0.5) / STEPS as f64);
            Rectangle::new([(0.0, a), (1.0, b)], c.filled())
        }))
        .reason()?;
        bar.draw_series(std::iter::once(Rectangle::new(
            [(0.0, z0), (1.0, z1)],
            BLACK.stroke_width(1),
        )))
        .reason()?;
        Ok(())
    }
}

/// Writes `<stem>.png` and `<stem>.svg`: a heat map of `z` over the grid `xs` × `ys` with a
/// colour bar labelled `z_label`.
///
/// `xs` and `ys` are the strictly increasing cell centres; `z` is row-major with `ys.len()`
/// rows of `xs.len()` values (`z[j * xs.len() + i]` belongs to `(xs[i], ys[j])`). Cells span
/// the midpoints between centres; non-finite `z` values are drawn grey and ignored by the
/// colour scale.
///
/// Fails with [`OutputError::Plot`] on an empty or non-increasing grid, a `z` of the wrong
/// length, or no finite `z`.
#[allow(clippy::too_many_arguments)]
pub fn heat_map(
    stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    xs: &[f64],
    ys: &[f64],
    z: &[f64],
    z_label: &str,
) -> Result<Vec<PathBuf>, OutputError> {
    if xs.is_empty() || ys.is_empty() {
        return Err(invalid(stem, "heat map with an empty grid"));
    }
    let increasing =
        |c: &[f64]| c.iter().all(|v| v.is_finite()) && c.windows(2).all(|w| w[1] > w[0]);
    if !increasing(xs) || !increasing(ys) {
        return Err(invalid(
            stem,
            "heat map grid must be finite and strictly increasing",
        ));
    }
    if z.len() != xs.len() * ys.len() {
        return Err(invalid(
            stem,
            format!(
                "heat map needs {} x {} = {} values, got {}",
                ys.len(),
                xs.len(),
                xs.len() * ys.len(),
                z.len()
            ),
        ));
    }
    let Some(z_range) = finite_range(z.iter().copied()) else {
        return Err(invalid(stem, "heat map without finite values"));
    };
    let fig = HeatMap {
        title,
        x_label,
        y_label,
        z_label,
        x_edges: edges(xs),
        y_edges: edges(ys),
        z,
        z_range: tight(Some(z_range)),
    };
    render(stem, &fig)
}

/// Histogram (see [`histogram`]).
struct Histogram<'a> {
    title: &'a str,
    x_label: &'a str,
    range: (f64, f64),
    counts: Vec<usize>,
}

impl Figure for Histogram<'_> {
    fn height(&self) -> u32 {
        PLOT_H
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = draw_title(root, self.title)?;
        let (x0, x1) = self.range;
        let top = self.counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.08;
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
        let w = (x1 - x0) / self.counts.len() as f64;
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
        Ok(())
    }
}

/// Writes `<stem>.png` and `<stem>.svg`: a histogram of the finite `values` in `bins` equal
/// bins spanning their range (a unit-wide range around the value if all are equal).
///
/// Fails with [`OutputError::Plot`] if `bins` is zero or no value is finite.
pub fn histogram(
    stem: &Path,
    title: &str,
    x_label: &str,
    values: &[f64],
    bins: usize,
) -> Result<Vec<PathBuf>, OutputError> {
    if bins == 0 {
        return Err(invalid(stem, "histogram with zero bins"));
    }
    let Some((lo, hi)) = finite_range(values.iter().copied()) else {
        return Err(invalid(stem, "histogram without finite values"));
    };
    let (lo, hi) = tight(Some(if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    }));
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
    };
    render(stem, &fig)
}
