//! Generic figures for parameter studies: x–y lines, heat maps and histograms.

use std::path::{Path, PathBuf};

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::envelope;
use super::legend::{legend_size, line_samples, place, Axes};
use super::render::{
    colour, columns, draw_legend, draw_title, finite_range, font, house_style, invalid, padded,
    pattern, render, tick_formatter, tight, Figure, Frame, Pattern, Reason, Stroke, Trace,
    DESC_SIZE, TICK_SIZE, X_LABEL_AREA, Y_LABEL_AREA,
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

/// Line plot of several labelled series (see [`line_plot`]).
struct LinePlot<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    series: &'a [(&'a str, &'a [f64], &'a [f64])],
    x_range: (f64, f64),
    /// `Some(floor)`: draw `log10(max(|y|, floor))` per column maximum, see [`log_line_plot`].
    log_floor: Option<f64>,
}

/// `log10(max(v, floor))`.
fn log_of(v: f64, floor: f64) -> f64 {
    v.max(floor).log10()
}

/// Tick labels of a log10 axis: the power of ten the tick stands for, `1e-5`, or two
/// significant digits between decades (`3.2e-3`).
fn decade_label(v: &f64) -> String {
    let p = 10f64.powf(*v);
    if (v - v.round()).abs() < 1e-9 {
        format!("1e{}", v.round() as i64)
    } else {
        let s = format!("{p:.1e}");
        s.replace(".0e", "e")
    }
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
        let traces: Vec<Trace> = match self.log_floor {
            None => traces,
            Some(floor) => traces
                .into_iter()
                .map(|t| match t {
                    Trace::Envelope(e) => Trace::Line(
                        e.iter()
                            .map(|&(x, lo, hi)| (x, log_of(lo.abs().max(hi.abs()), floor)))
                            .collect(),
                    ),
                    Trace::Line(p) => Trace::Line(
                        p.iter()
                            .map(|&(x, y)| (x, log_of(y.abs(), floor)))
                            .collect(),
                    ),
                })
                .collect(),
        };
        let (y0, y1) = padded(finite_range(
            traces
                .iter()
                .filter_map(Trace::y_range)
                .flat_map(|(a, b)| [a, b]),
        ));
        let px = FRAME.plot_px(&body);
        // A series equal to an earlier one to one pixel says so in its legend entry.
        let one_px = (y1 - y0) / px.1 as f64;
        let labels: Vec<String> = self
            .series
            .iter()
            .enumerate()
            .map(|(j, &(label, _, _))| {
                let twin = (0..j).find(|&i| {
                    !self.series[i].0.is_empty() && traces[i].coincides(&traces[j], one_px)
                });
                match twin {
                    Some(i) if !label.is_empty() => {
                        format!("{label} (equal to {} within 1 px)", self.series[i].0)
                    }
                    _ => label.to_string(),
                }
            })
            .collect();
        let shown: Vec<&String> = labels.iter().filter(|l| !l.is_empty()).collect();
        let data: Vec<(f64, f64, f64)> = traces.iter().flat_map(Trace::samples).collect();
        let axes = Axes {
            x: (x0, x1),
            y: (y0, y1),
            px,
        };
        let legend = place(&data, &axes, legend_size(&shown));
        let (y0, y1) = legend.y;
        let mut chart = builder(&body).build_cartesian_2d(x0..x1, y0..y1).reason()?;
        let fx = tick_formatter(x0, x1, 10);
        let fy = tick_formatter(y0, y1, 8);
        let fy: &dyn Fn(&f64) -> String = if self.log_floor.is_some() {
            &decade_label
        } else {
            &fy
        };
        // On the log axis up to 20 labels, so that every decade is labelled up to 20 decades.
        let y_labels = if self.log_floor.is_some() {
            ((y1 - y0).ceil() as usize + 1).clamp(2, 20)
        } else {
            8
        };
        house_style(
            chart
                .configure_mesh()
                .x_labels(10)
                .y_labels(y_labels)
                .x_label_formatter(&fx)
                .y_label_formatter(&fy)
                .x_desc(self.x_label)
                .y_desc(self.y_label),
        )
        .draw()
        .reason()?;
        for (i, (label, trace)) in labels.iter().zip(&traces).enumerate() {
            if trace.len() <= MARKER_MAX {
                let fill = colour(i).filled();
                chart
                    .draw_series(trace.points().into_iter().map(|p| Circle::new(p, 5, fill)))
                    .reason()?;
            }
            let stroke = Stroke::solid(colour(i), 3).with(pattern(i));
            trace.draw(&mut chart, stroke, label)?;
        }
        if !shown.is_empty() {
            draw_legend(&mut chart, legend.corner)?;
        }
        Ok(())
    }
}

/// Writes `<stem>.png` and `<stem>.svg`: one line per labelled series of `(x, y)` pairs.
///
/// Series whose `x` never decreases (time series, sweeps) are drawn through their per-pixel
/// [`envelope`]; others are drawn point to point. Series of at most 60 points also get a
/// marker per point. Series `i` has colour and dash pattern `i` (the first solid, the others
/// dashed, so overlaid series show through each other); a series equal to an earlier one to
/// one pixel of the y axis says so in its legend entry (`… (on <earlier> to 1 px)`). The
/// legend goes where it covers no data (the rule of the private `plot::legend` module).
/// Series with an empty label stay out of the legend; non-finite values are skipped.
///
/// Fails with [`OutputError::Plot`] if no series holds a finite point.
pub fn line_plot(
    stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(&str, &[f64], &[f64])],
) -> Result<Vec<PathBuf>, OutputError> {
    let x_range = series_x_range(stem, series)?;
    let fig = LinePlot {
        title,
        x_label,
        y_label,
        series,
        x_range: tight(x_range),
        log_floor: None,
    };
    render(stem, &fig)
}

/// The range of `x` over the points of `series` whose `y` is finite (the x axis of both line
/// plots); an error if there is none.
fn series_x_range(
    stem: &Path,
    series: &[(&str, &[f64], &[f64])],
) -> Result<Option<(f64, f64)>, OutputError> {
    let points = series.iter().flat_map(|&(_, x, y)| x.iter().zip(y));
    let x_range = finite_range(points.filter(|(_, y)| y.is_finite()).map(|(&x, _)| x));
    if x_range.is_none() {
        return Err(invalid(stem, "line plot without finite points"));
    }
    Ok(x_range)
}

/// The floor of [`log_line_plot`], relative to the largest `|y|`.
pub const LOG_FLOOR: f64 = 1e-16;

/// Writes `<stem>.png` and `<stem>.svg`: like [`line_plot`], with the magnitude `|y|` on a
/// log10 axis, so that 1e-5 and 1e-2 read apart.
///
/// Per pixel column the largest `|y|` of the column's samples is drawn (the per-column
/// envelope's `max(|min|, |max|)`; series that are not time series point by point), as
/// `log10(max(|y|, floor))` with `floor =` [`LOG_FLOOR`] `×` the largest finite `|y|` of all
/// series (1 when that is 0): zeros and values under the floor are drawn at the floor.
/// Ticks read as powers of ten (`1e-5`). The y label should say `|y|`.
///
/// Fails with [`OutputError::Plot`] if no series holds a finite point.
pub fn log_line_plot(
    stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(&str, &[f64], &[f64])],
) -> Result<Vec<PathBuf>, OutputError> {
    let x_range = series_x_range(stem, series)?;
    let top = series
        .iter()
        .flat_map(|&(_, _, y)| y.iter())
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let floor = if top > 0.0 { LOG_FLOOR * top } else { 1.0 };
    let fig = LinePlot {
        title,
        x_label,
        y_label,
        series,
        x_range: tight(x_range),
        log_floor: Some(floor),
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

/// Tick marks and labels at the cell centres `xs` (under the x axis at `y0`) and `ys` (left
/// of the y axis at `x0`), each label the centre's value as [`crate::format::number`] writes
/// it, drawn on `area`, the area the chart was built on.
fn centre_ticks<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    xs: &[f64],
    ys: &[f64],
    (x0, y0): (f64, f64),
) -> Result<(), String> {
    let (bx, by) = area.get_base_pixel();
    let at = |x: f64, y: f64| {
        let (px, py) = chart.backend_coord(&(x, y));
        (px - bx, py - by)
    };
    let mark = BLACK.stroke_width(1);
    let below = font(TICK_SIZE).pos(Pos::new(HPos::Center, VPos::Top));
    for &x in xs {
        let (px, py) = at(x, y0);
        area.draw(&PathElement::new(vec![(px, py), (px, py + 6)], mark))
            .reason()?;
        area.draw_text(&crate::format::number(x), &below, (px, py + 10))
            .reason()?;
    }
    let left = font(TICK_SIZE).pos(Pos::new(HPos::Right, VPos::Center));
    for &y in ys {
        let (px, py) = at(x0, y);
        area.draw(&PathElement::new(vec![(px - 6, py), (px, py)], mark))
            .reason()?;
        area.draw_text(&crate::format::number(y), &left, (px - 10, py))
            .reason()?;
    }
    Ok(())
}

/// Heat map with colour bar (see [`heat_map`]).
struct HeatMap<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    z_label: &'a str,
    xs: &'a [f64],
    ys: &'a [f64],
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
        // No automatic ticks: the axes are ticked below at the cell centres.
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(0)
            .y_labels(0)
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .label_style(font(TICK_SIZE))
            .axis_desc_style(font(DESC_SIZE))
            .draw()
            .reason()?;
        centre_ticks(&left, &chart, self.xs, self.ys, (x0, y0))?;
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
/// The axes are ticked at the cell centres and labelled with the values `xs`, `ys` (as
/// [`crate::format::number`] writes them); `x_label`, `y_label` name the swept fields (with
/// their units, where they have one). `xs` and `ys` are the strictly increasing cell centres; `z` is row-major with `ys.len()`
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
        xs,
        ys,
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
        marker,
    };
    render(stem, &fig)
}
