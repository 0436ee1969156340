//! The heat map of a two-parameter sweep, with its colour bar.

use std::path::{Path, PathBuf};

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::builder;
use crate::output::OutputError;
use crate::plot::render::{
    draw_title, finite_range, font, invalid, render, tick_formatter, tight, Figure, Reason,
    DESC_SIZE, TICK_SIZE, X_LABEL_AREA, Y_LABEL_AREA,
};

/// Height of the heat map \[px\].
const HEAT_H: u32 = 1000;
/// Width of the colour-bar column of the heat map \[px\].
const BAR_W: u32 = 250;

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
    /// The colour bar's range, in `z` or in `log₁₀ z` ([`log`](Self::log)).
    z_range: (f64, f64),
    /// Whether the colours follow `log₁₀ z` (positive values spanning more than two decades).
    log: bool,
}

/// Positive values spanning more than two decades are coloured by their logarithm: a linear
/// scale would give every value but the largest one colour.
fn log_scale(lo: f64, hi: f64) -> bool {
    lo > 0.0 && hi / lo > 100.0
}

impl Figure for HeatMap<'_> {
    fn height(&self) -> u32 {
        HEAT_H
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = draw_title(root, self.title)?;
        let (left, right) = body.split_horizontally(crate::plot::WIDTH - BAR_W);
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
                let z = if self.log { z.log10() } else { z };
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
        let linear = tick_formatter(z0, z1, 10);
        let log = |v: &f64| crate::format::number(10f64.powf(*v));
        let fz: &dyn Fn(&f64) -> String = if self.log { &log } else { &linear };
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
/// the midpoints between centres; non-finite `z` values (failed or missing runs) are drawn grey,
/// ignored by the colour scale and named in its label. Positive values spanning more than two
/// decades are coloured by `log₁₀ z`, on a colour bar labelled with the values.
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
    let Some((lo, hi)) = finite_range(z.iter().copied()) else {
        return Err(invalid(stem, "heat map without finite values"));
    };
    let log = log_scale(lo, hi);
    let z_range = if log {
        (lo.log10(), hi.log10())
    } else {
        (lo, hi)
    };
    let mut label = z_label.to_string();
    if log {
        label += ", log scale";
    }
    if z.iter().any(|v| !v.is_finite()) {
        label += " (grey: a failed run)";
    }
    let fig = HeatMap {
        title,
        x_label,
        y_label,
        z_label: &label,
        xs,
        ys,
        x_edges: edges(xs),
        y_edges: edges(ys),
        z,
        z_range: tight(Some(z_range)),
        log,
    };
    render(stem, &fig)
}
