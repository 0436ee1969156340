//! How series are stroked and drawn: line patterns, strokes, envelopes, traces and
//! zero-order-hold paths.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::{finite_range, legend_sample, Reason};

/// A line pattern: solid, or dashes of `dash` px separated by `gap` px.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Pattern {
    /// A continuous line.
    Solid,
    /// `dash` px drawn, `gap` px left out.
    Dashed { dash: u32, gap: u32 },
}

/// The patterns of overlaid series, in drawing order: the first solid (drawn first, so
/// underneath), the others dashed with distinct dash and gap lengths, so that series lying
/// on top of each other still show each other through the gaps.
pub(crate) const PATTERNS: [Pattern; 6] = [
    Pattern::Solid,
    Pattern::Dashed { dash: 18, gap: 8 },
    Pattern::Dashed { dash: 6, gap: 6 },
    Pattern::Dashed { dash: 28, gap: 6 },
    Pattern::Dashed { dash: 3, gap: 6 },
    Pattern::Dashed { dash: 12, gap: 12 },
];

/// The `i`-th pattern of [`PATTERNS`] (cycling).
pub(crate) fn pattern(i: usize) -> Pattern {
    PATTERNS[i % PATTERNS.len()]
}

/// How a trace is stroked: colour, width \[px\] and pattern.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stroke {
    /// The colour.
    pub colour: RGBColor,
    /// Line width \[px\].
    pub width: u32,
    /// Solid or dashed.
    pub pattern: Pattern,
}

impl Stroke {
    /// A solid line.
    pub(crate) fn solid(colour: RGBColor, width: u32) -> Self {
        Self {
            colour,
            width,
            pattern: Pattern::Solid,
        }
    }

    /// The same stroke with `pattern`.
    pub(crate) fn with(self, pattern: Pattern) -> Self {
        Self { pattern, ..self }
    }

    /// Draws the polyline through `points` and registers a legend entry (a short sample in the
    /// same pattern) unless `label` is empty.
    pub(crate) fn draw_line<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
        points: Vec<(f64, f64)>,
        label: &str,
    ) -> Result<(), String> {
        let style = self.colour.stroke_width(self.width);
        let anno = match self.pattern {
            Pattern::Solid => chart.draw_series(LineSeries::new(points, style)),
            Pattern::Dashed { dash, gap } => chart.draw_series(DashedLineSeries::new(
                points,
                dash as i32,
                gap as i32,
                style,
            )),
        }
        .reason()?;
        if !label.is_empty() {
            anno.label(label).legend(legend_sample(style, self.pattern));
        }
        Ok(())
    }
}

/// Draws an envelope `(t, min, max)` as a band filled between the per-column minima and
/// maxima, plus a line through the column midpoints in `stroke`; registers a legend entry
/// unless `label` is empty. A steady signal is thus a plain line, a fast oscillation a solid
/// band, and a single-sample spike a peak.
pub(crate) fn draw_envelope<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    env: &[(f64, f64, f64)],
    stroke: Stroke,
    label: &str,
) -> Result<(), String> {
    if env.iter().any(|&(_, lo, hi)| hi > lo) {
        let band: Vec<(f64, f64)> = env
            .iter()
            .map(|&(t, _, hi)| (t, hi))
            .chain(env.iter().rev().map(|&(t, lo, _)| (t, lo)))
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(band, stroke.colour.filled())))
            .reason()?;
    }
    let mid = env
        .iter()
        .map(|&(t, lo, hi)| (t, 0.5 * (lo + hi)))
        .collect();
    stroke.draw_line(chart, mid, label)
}

/// A series prepared for drawing: a plain polyline or a per-column envelope.
pub(crate) enum Trace {
    /// Points joined in order.
    Line(Vec<(f64, f64)>),
    /// `(t, min, max)` per pixel column, see [`draw_envelope`].
    Envelope(Vec<(f64, f64, f64)>),
}

impl Trace {
    /// The finite `(min, max)` of the drawn values.
    pub(crate) fn y_range(&self) -> Option<(f64, f64)> {
        match self {
            Trace::Line(p) => finite_range(p.iter().map(|p| p.1)),
            Trace::Envelope(e) => finite_range(e.iter().flat_map(|e| [e.1, e.2])),
        }
    }

    /// Number of points (or columns).
    pub(crate) fn len(&self) -> usize {
        match self {
            Trace::Line(p) => p.len(),
            Trace::Envelope(e) => e.len(),
        }
    }

    /// The drawn points (column midpoints for an envelope).
    pub(crate) fn points(&self) -> Vec<(f64, f64)> {
        match self {
            Trace::Line(p) => p.clone(),
            Trace::Envelope(e) => e.iter().map(|&(t, lo, hi)| (t, 0.5 * (lo + hi))).collect(),
        }
    }

    /// The drawn data as columns `(x, min, max)` for [`super::legend`]: an envelope as it is,
    /// a polyline sampled densely along its segments.
    pub(crate) fn samples(&self) -> Vec<(f64, f64, f64)> {
        match self {
            Trace::Line(p) => crate::plot::legend::line_samples(p),
            Trace::Envelope(e) => e.clone(),
        }
    }

    /// Whether `self` and `other` are the same curve to within `tol` in y (the same columns
    /// or points, every minimum and maximum within `tol`): equal at plotting resolution when
    /// `tol` is one pixel.
    pub(crate) fn coincides(&self, other: &Trace, tol: f64) -> bool {
        let (a, b) = (self.samples_raw(), other.samples_raw());
        !a.is_empty()
            && a.len() == b.len()
            && a.iter()
                .zip(&b)
                .all(|(p, q)| p.0 == q.0 && (p.1 - q.1).abs() <= tol && (p.2 - q.2).abs() <= tol)
    }

    /// The drawn values as `(x, min, max)` without densifying.
    fn samples_raw(&self) -> Vec<(f64, f64, f64)> {
        match self {
            Trace::Line(p) => p.iter().map(|&(x, y)| (x, y, y)).collect(),
            Trace::Envelope(e) => e.clone(),
        }
    }

    /// Draws the trace in `stroke`; a legend entry unless `label` is empty.
    pub(crate) fn draw<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
        stroke: Stroke,
        label: &str,
    ) -> Result<(), String> {
        match self {
            Trace::Envelope(e) => draw_envelope(chart, e, stroke, label),
            Trace::Line(p) => stroke.draw_line(chart, p.clone(), label),
        }
    }
}

/// A zero-order-hold polyline through `(t_k, y_k)`, each value held until `t_{k+1}`
/// (the last one for `hold`).
pub(crate) fn step_path(t: &[f64], y: &[f64], hold: f64) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    let mut pts = Vec::with_capacity(2 * n);
    for k in 0..n {
        let end = if k + 1 < n { t[k + 1] } else { t[k] + hold };
        pts.push((t[k], y[k]));
        pts.push((end, y[k]));
    }
    pts
}
