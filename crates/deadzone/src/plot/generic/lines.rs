//! Line plots of labelled series, on a linear or a log10 y axis.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{builder, non_decreasing, FRAME, MARKER_MAX, PLOT_H};
use crate::output::OutputError;
use crate::plot::envelope;
use crate::plot::legend::{legend_size, place, Axes};
use crate::plot::render::{
    colour, columns, draw_caption, draw_legend, draw_title, finite_range, house_style, invalid,
    padded, pattern, render, tick_formatter, tight, Figure, Pattern, Reason, Stroke, Trace,
};

/// The labelled `(x, y)` series of a line plot.
type Series<'a> = [(&'a str, &'a [f64], &'a [f64])];

/// Line plot of several labelled series (see [`line_plot`]).
struct LinePlot<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    series: &'a Series<'a>,
    x_range: (f64, f64),
    /// `Some(floor)`: draw `log10(max(|y|, floor))` per column maximum, see [`log_line_plot`].
    log_floor: Option<f64>,
    /// The x values are `log10` of the data's: ticks read as powers of ten ([`log_log_plot`]).
    log_x: bool,
    /// Reference lines, drawn black and dashed after the series, point to point.
    references: &'a Series<'a>,
    /// A line of text under the title (empty: none).
    caption: &'a str,
}

/// The dash pattern of a reference line: long dashes, unlike any series'.
const REFERENCE: Pattern = Pattern::Dashed { dash: 12, gap: 7 };

/// `log10(max(v, floor))`.
fn log_of(v: f64, floor: f64) -> f64 {
    v.max(floor).log10()
}

/// Tick labels of a log10 axis: the power of ten the tick stands for, `1e-5`, or two
/// significant digits between decades (`3.2e-3`).
pub(super) fn decade_label(v: &f64) -> String {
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
        let body = if self.caption.is_empty() {
            body
        } else {
            draw_caption(&body, self.caption)?
        };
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
            .chain(self.references.iter().map(|&(_, x, y)| {
                Trace::Line(
                    x.iter()
                        .zip(y)
                        .map(|(&a, &b)| (a, b))
                        .filter(|p| p.0.is_finite() && p.1.is_finite())
                        .collect(),
                )
            }))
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
            .chain(self.references.iter().map(|r| r.0.to_string()))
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
        let fx: &dyn Fn(&f64) -> String = if self.log_x { &decade_label } else { &fx };
        // A log–log figure labels at least 5 ticks an axis, so that a range under a decade
        // still reads (`6.3e-5`, `1e-4`).
        let fewest = if self.log_x { 5 } else { 2 };
        let x_labels = if self.log_x {
            ((x1 - x0).ceil() as usize + 1).clamp(fewest, 20)
        } else {
            10
        };
        let fy = tick_formatter(y0, y1, 8);
        let fy: &dyn Fn(&f64) -> String = if self.log_floor.is_some() {
            &decade_label
        } else {
            &fy
        };
        // On the log axis up to 20 labels, so that every decade is labelled up to 20 decades.
        let y_labels = if self.log_floor.is_some() {
            ((y1 - y0).ceil() as usize + 1).clamp(fewest, 20)
        } else {
            8
        };
        let mut mesh = chart.configure_mesh();
        house_style(
            mesh.x_labels(x_labels)
                .y_labels(y_labels)
                .x_label_formatter(&fx)
                .y_label_formatter(&fy)
                .x_desc(self.x_label)
                .y_desc(self.y_label),
        );
        // On log axes in x and y the even minor lines would stand for no value (not 2, 3, …
        // times a decade): the decades' lines alone.
        if self.log_x {
            mesh.light_line_style(TRANSPARENT);
        }
        mesh.draw().reason()?;
        let n = self.series.len();
        for (i, (label, trace)) in labels.iter().zip(&traces).enumerate() {
            if i >= n {
                let stroke = Stroke::solid(BLACK, 2).with(REFERENCE);
                trace.draw(&mut chart, stroke, label)?;
                continue;
            }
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
        log_x: false,
        references: &[],
        caption: "",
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
        log_x: false,
        references: &[],
        caption: "",
    };
    render(stem, &fig)
}

/// Writes `<stem>.png` and `<stem>.svg`: the series on log10 axes in x and in y (a study
/// against a resolution, a gain), with `references` (a floor, a bound) as black dashed
/// lines in the legend after the series, and `caption` as a line under the title (empty:
/// none).
///
/// Points with `x ≤ 0` are left out; `|y|` is drawn as by [`log_line_plot`], with its floor
/// taken over the series and the references. Ticks read as powers of ten on both axes; the x
/// axis has 5 % room on either side, so the end markers show whole.
///
/// Fails with [`OutputError::Plot`] if no series holds a finite point at `x > 0`.
pub fn log_log_plot(
    stem: &Path,
    title: &str,
    caption: &str,
    x_label: &str,
    y_label: &str,
    series: &Series<'_>,
    references: &Series<'_>,
) -> Result<Vec<PathBuf>, OutputError> {
    let log_x = |x: &[f64]| -> Vec<f64> {
        x.iter()
            .map(|&v| if v > 0.0 { v.log10() } else { f64::NAN })
            .collect()
    };
    let xs: Vec<Vec<f64>> = series.iter().map(|s| log_x(s.1)).collect();
    let rxs: Vec<Vec<f64>> = references.iter().map(|s| log_x(s.1)).collect();
    let series: Vec<(&str, &[f64], &[f64])> = (series.iter().zip(&xs))
        .map(|(s, x)| (s.0, x.as_slice(), s.2))
        .collect();
    let references: Vec<(&str, &[f64], &[f64])> = (references.iter().zip(&rxs))
        .map(|(s, x)| (s.0, x.as_slice(), s.2))
        .collect();
    let x_range = series_x_range(stem, &series)?;
    let top = series
        .iter()
        .chain(&references)
        .flat_map(|&(_, _, y)| y.iter())
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let floor = if top > 0.0 { LOG_FLOOR * top } else { 1.0 };
    let fig = LinePlot {
        title,
        x_label,
        y_label,
        series: &series,
        x_range: padded(x_range),
        log_floor: Some(floor),
        log_x: true,
        references: &references,
        caption,
    };
    render(stem, &fig)
}
