//! Shared machinery: the bundled font, the figure trait, PNG + SVG rendering with atomic
//! output, the colour palette, tick-label formatting, axis ranges and envelope drawing.

use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::output::{write_atomic, AtomicFile, OutputError};

/// Width of every figure, in pixels.
pub const WIDTH: u32 = 1600;

/// The font family used for all text (registered from the bundled DejaVu Sans).
pub(crate) const FAMILY: &str = "sans-serif";

/// Font sizes \[px\].
pub(crate) const TITLE_SIZE: u32 = 34;
pub(crate) const CAPTION_SIZE: u32 = 26;
pub(crate) const DESC_SIZE: u32 = 22;
pub(crate) const TICK_SIZE: u32 = 18;
pub(crate) const LEGEND_SIZE: u32 = 19;

/// Space left of every plot for tick labels and the rotated axis description \[px\].
pub(crate) const Y_LABEL_AREA: u32 = 110;
/// Space under a plot for tick labels and the axis description \[px\].
pub(crate) const X_LABEL_AREA: u32 = 62;

/// Height reserved for a figure title \[px\].
pub(crate) const TITLE_H: u32 = 64;

/// Left chart margin \[px\].
pub(crate) const MARGIN_L: u32 = 20;
/// Right chart margin \[px\].
pub(crate) const MARGIN_R: u32 = 40;

/// Pixel columns of the plotting area of a chart built on `area` with the usual margins.
pub(crate) fn columns<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>) -> usize {
    let w = area.dim_in_pixel().0;
    w.saturating_sub(MARGIN_L + MARGIN_R + Y_LABEL_AREA).max(1) as usize
}

/// Colour-blind-safe palette (Okabe–Ito), in drawing order.
pub(crate) const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(0, 0, 0),       // black
];

/// The `i`-th palette colour (cycling).
pub(crate) fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

static FONT_OK: OnceLock<bool> = OnceLock::new();

/// Registers the bundled font as [`FAMILY`] once; whether that succeeded.
fn ensure_font() -> bool {
    *FONT_OK.get_or_init(|| {
        plotters::style::register_font(
            FAMILY,
            FontStyle::Normal,
            include_bytes!("../../assets/DejaVuSans.ttf"),
        )
        .is_ok()
    })
}

/// A text style of the given size in [`FAMILY`], black.
pub(crate) fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font()).color(&BLACK)
}

/// Converts any displayable error into the `reason` string of [`OutputError::Plot`].
pub(crate) trait Reason<T> {
    /// The result with its error rendered as text.
    fn reason(self) -> Result<T, String>;
}

impl<T, E: Display> Reason<T> for Result<T, E> {
    fn reason(self) -> Result<T, String> {
        self.map_err(|e| e.to_string())
    }
}

/// A figure that can be drawn on any plotters backend.
pub(crate) trait Figure {
    /// Height of the figure \[px\] for the fixed [`WIDTH`].
    fn height(&self) -> u32;
    /// Draws the whole figure on `root` (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// `stem` with `.ext` appended (an existing dot in the stem is kept).
pub(crate) fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut name = stem.as_os_str().to_owned();
    name.push(".");
    name.push(ext);
    PathBuf::from(name)
}

/// An [`OutputError::Plot`] for the PNG of `stem`.
pub(crate) fn invalid(stem: &Path, reason: impl Into<String>) -> OutputError {
    OutputError::Plot {
        path: with_ext(stem, "png"),
        reason: reason.into(),
    }
}

/// Draws `fig` into `<stem>.png` and `<stem>.svg`, each appearing only when complete.
///
/// The SVG is rendered into memory and written with [`write_atomic`]. The PNG encoder of
/// plotters picks the format from the file extension, so it draws into the temporary
/// `<stem>.tmp-<pid>-<n>.png` of an [`AtomicFile`], which is synced and renamed into place
/// (and removed on every error).
pub(crate) fn render(stem: &Path, fig: &impl Figure) -> Result<Vec<PathBuf>, OutputError> {
    let png = with_ext(stem, "png");
    let svg = with_ext(stem, "svg");
    let plot_err = |path: &Path, reason: String| OutputError::Plot {
        path: path.to_path_buf(),
        reason,
    };
    if !ensure_font() {
        return Err(plot_err(
            &png,
            "the bundled font DejaVuSans.ttf is invalid".into(),
        ));
    }
    let size = (WIDTH, fig.height());

    let mut svg_text = String::new();
    {
        let root = SVGBackend::with_string(&mut svg_text, size).into_drawing_area();
        root.fill(&WHITE)
            .reason()
            .and_then(|()| fig.draw(&root))
            .and_then(|()| root.present().reason())
            .map_err(|r| plot_err(&svg, r))?;
    }

    let file = AtomicFile::create_keeping_extension(&png)?;
    {
        let root = BitMapBackend::new(file.tmp_path(), size).into_drawing_area();
        root.fill(&WHITE)
            .reason()
            .and_then(|()| fig.draw(&root))
            .and_then(|()| root.present().reason())
            .map_err(|r| plot_err(&png, r))?;
    }
    let png = file.commit_written()?;

    let svg = write_atomic(&svg, svg_text.as_bytes())?;
    Ok(vec![png, svg])
}

/// Minimum and maximum of the finite values, if any.
pub(crate) fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// The largest magnitude an axis end may have, `f64::MAX / 128` (about `1.4e306`).
/// plotters computes its ticks from `10^⌊log₁₀(hi − lo)⌋` and ten times that, which
/// overflow (and its tick loop then never ends) for spans near `f64::MAX`; with both ends
/// within this limit every such quantity stays finite. A value beyond it (at most 128 times
/// the limit) lies at most a few hundred plot heights off the axis, so its pixel coordinate
/// still fits the `i32` plotters maps it to.
const AXIS_LIMIT: f64 = f64::MAX / 128.0;
/// The smallest magnitude below which a degenerate range is treated as 0: plotters divides
/// its tick step by 10 a few times, which must stay a normal number.
const AXIS_TINY: f64 = 1e-200;

/// `[lo, hi]` with both ends (infinite ones too) clamped to `±AXIS_LIMIT`, if neither is
/// NaN and `lo ≤ hi`.
fn clamped(range: Option<(f64, f64)>) -> Option<(f64, f64)> {
    let (lo, hi) = range?;
    (lo <= hi).then(|| {
        (
            lo.clamp(-AXIS_LIMIT, AXIS_LIMIT),
            hi.clamp(-AXIS_LIMIT, AXIS_LIMIT),
        )
    })
}

/// Whether `[lo, hi]` (finite, within `±AXIS_LIMIT`) spans more than `1e-12` of its
/// magnitude, so its ticks are distinct numbers.
fn spans(lo: f64, hi: f64) -> bool {
    hi - lo > 1e-12 * lo.abs().max(hi.abs()).max(AXIS_TINY)
}

/// An axis range around `[lo, hi]` with 5 % padding, `(lo − 0.05 (hi − lo), hi + 0.05 (hi − lo))`.
///
/// The one place the figures make axis ranges (with [`tight`]); the result is always finite
/// with `lo < hi`, whatever the input: the ends are first clamped to `±f64::MAX / 128` (so the span
/// and the padding stay finite); a degenerate range (span below `1e-12` of the magnitude)
/// becomes `lo ± 10 %`, or `(-1, 1)` around 0 (below `1e-200`); no range, a NaN end or
/// `lo > hi` becomes `(-1, 1)`.
pub(crate) fn padded(range: Option<(f64, f64)>) -> (f64, f64) {
    match clamped(range) {
        None => (-1.0, 1.0),
        Some((lo, hi)) if spans(lo, hi) => {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        }
        Some((lo, _)) if lo.abs() < AXIS_TINY => (-1.0, 1.0),
        Some((lo, _)) => (lo - 0.1 * lo.abs(), lo + 0.1 * lo.abs()),
    }
}

/// An axis range exactly spanning `[lo, hi]`, with the same guarantees as [`padded`]
/// (clamped to `±f64::MAX / 128`, and as [`padded`] if degenerate or not finite).
pub(crate) fn tight(range: Option<(f64, f64)>) -> (f64, f64) {
    match clamped(range) {
        Some((lo, hi)) if spans(lo, hi) => (lo, hi),
        other => padded(other),
    }
}

/// Decimals needed to tell apart ticks `step` apart.
fn decimals(step: f64) -> usize {
    if !(step.is_finite() && step > 0.0) {
        return 2;
    }
    (-step.log10().floor()).clamp(0.0, 8.0) as usize + 1
}

/// Drops trailing zeros (and a trailing point) from a decimal mantissa.
fn trim(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// A tick-label formatter for an axis spanning `[lo, hi]` with about `ticks` labels:
/// plain decimals normally, scientific notation (`2.5e-4`) for very small or large values.
pub(crate) fn tick_formatter(lo: f64, hi: f64, ticks: usize) -> impl Fn(&f64) -> String {
    let mag = lo.abs().max(hi.abs());
    let span = (hi - lo).abs();
    let step = span / ticks.max(1) as f64;
    let sci = mag > 0.0 && !(1e-2..1e4).contains(&mag);
    let exp = if mag > 0.0 { mag.log10().floor() } else { 0.0 };
    move |v: &f64| {
        let v = *v;
        if v == 0.0 || v.abs() < span * 1e-9 {
            return "0".into();
        }
        if sci {
            let d = decimals(step / 10f64.powf(exp));
            let s = format!("{v:.d$e}");
            match s.split_once('e') {
                Some((m, e)) => format!("{}e{e}", trim(m)),
                None => s,
            }
        } else {
            let d = decimals(step);
            trim(&format!("{v:.d$}"))
        }
    }
}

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
            Trace::Line(p) => super::legend::line_samples(p),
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

/// A light grey for the grid.
pub(crate) fn grid_light() -> RGBAColor {
    BLACK.mix(0.06)
}

/// The house style of every chart's mesh: tick and axis-title fonts and the grid greys.
pub(crate) fn house_style<'a, 'b, 'c, DB: DrawingBackend>(
    mesh: &'c mut plotters::chart::MeshStyle<'a, 'b, RangedCoordf64, RangedCoordf64, DB>,
) -> &'c mut plotters::chart::MeshStyle<'a, 'b, RangedCoordf64, RangedCoordf64, DB> {
    mesh.label_style(font(TICK_SIZE))
        .axis_desc_style(font(DESC_SIZE))
        .light_line_style(grid_light())
        .bold_line_style(grid_bold())
}

/// A darker grey for the main grid lines.
pub(crate) fn grid_bold() -> RGBAColor {
    BLACK.mix(0.15)
}

/// Inner margin of the legend box \[px\].
pub(crate) const LEGEND_MARGIN: u32 = 12;
/// Width reserved in the legend box for the line samples \[px\].
pub(crate) const LEGEND_SAMPLE: u32 = 36;

/// The legend box style used by every chart, drawn in `corner` (see [`super::legend`]).
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    corner: super::legend::Corner,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(corner.position())
        .margin(LEGEND_MARGIN)
        .legend_area_size(LEGEND_SAMPLE)
        .label_font(font(LEGEND_SIZE))
        .background_style(WHITE.mix(0.88))
        .border_style(BLACK.mix(0.4))
        .draw()
        .reason()
}

/// Margins and label areas of a chart: the one description from which both the chart is
/// built and the size of its plotting area is known beforehand (to place the legend).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frame {
    /// Margin above the plotting area \[px\].
    pub top: u32,
    /// Margin under the x label area \[px\].
    pub bottom: u32,
    /// Height of the x label area (0: no x labels) \[px\].
    pub x_label: u32,
}

impl Frame {
    /// A chart builder on `area` with [`MARGIN_L`], [`MARGIN_R`], [`Y_LABEL_AREA`] and this frame.
    pub(crate) fn builder<'a, 'b, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
    ) -> ChartBuilder<'a, 'b, DB> {
        let mut b = ChartBuilder::on(area);
        b.margin_left(MARGIN_L)
            .margin_right(MARGIN_R)
            .margin_top(self.top)
            .margin_bottom(self.bottom)
            .x_label_area_size(self.x_label)
            .y_label_area_size(Y_LABEL_AREA);
        b
    }

    /// Width and height of the plotting area a chart built by [`Frame::builder`] on `area`
    /// gets \[px\] (plotters splits the margins and label areas off exactly so).
    pub(crate) fn plot_px<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> (u32, u32) {
        let (w, h) = area.dim_in_pixel();
        (
            w.saturating_sub(MARGIN_L + MARGIN_R + Y_LABEL_AREA).max(1),
            h.saturating_sub(self.top + self.bottom + self.x_label)
                .max(1),
        )
    }
}

/// The smallest title font size \[px\] a long title is shrunk to.
const TITLE_MIN: u32 = 18;

/// Draws `title` centred in the top [`TITLE_H`] pixels of `root` and returns the rest. A
/// title wider than the figure (less 40 px) is set in a smaller font, `TITLE_SIZE × available
/// / width`, down to 18 px, so long titles (a Monte Carlo run's drawn values) stay whole.
pub(crate) fn draw_title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, String> {
    let (head, body) = root.split_vertically(TITLE_H);
    let room = head.dim_in_pixel().0.saturating_sub(40).max(1);
    let width = head
        .estimate_text_size(title, &font(TITLE_SIZE))
        .map_or(0, |(w, _)| w);
    let size = if width > room {
        ((TITLE_SIZE as u64 * room as u64 / width as u64) as u32).max(TITLE_MIN)
    } else {
        TITLE_SIZE
    };
    let style = font(size).pos(Pos::new(HPos::Center, VPos::Center));
    let x = head.dim_in_pixel().0 as i32 / 2;
    head.draw_text(title, &style, (x, TITLE_H as i32 / 2 + 4))
        .reason()?;
    Ok(body)
}

/// A short legend sample in `style`: a 30 px line, solid or in `pattern` (a solid one is a
/// single dash longer than the sample, so both are the same element type).
pub(crate) fn legend_sample(
    style: ShapeStyle,
    pattern: Pattern,
) -> impl Fn((i32, i32)) -> DashedPathElement<std::array::IntoIter<(i32, i32), 2>, i32> + 'static {
    let (dash, gap) = match pattern {
        Pattern::Solid => (40, 1),
        Pattern::Dashed { dash, gap } => (dash as i32, gap as i32),
    };
    move |(x, y)| DashedPathElement::new([(x, y), (x + 30, y)], dash, gap, style)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whatever the range, the axis is finite, increasing, and its span times 10 (what
    /// plotters' tick search computes) is finite and a normal number; ordinary ranges keep
    /// their 5 % padding exactly.
    #[test]
    fn axis_ranges_are_always_drawable() {
        let values = [
            0.0,
            -0.0,
            1.0,
            -3.5,
            1e17,
            1e300,
            f64::MAX,
            -f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            -1e-310,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for &a in &values {
            for &b in &values {
                for range in [Some((a, b)), Some((b, a)), None] {
                    for (name, (lo, hi)) in [("padded", padded(range)), ("tight", tight(range))] {
                        let span = hi - lo;
                        assert!(
                            lo.is_finite() && hi.is_finite() && hi > lo,
                            "{name}({range:?}) = ({lo}, {hi})"
                        );
                        assert!(
                            (10.0 * span).is_finite() && span.is_normal(),
                            "{name}({range:?}) = ({lo}, {hi})"
                        );
                    }
                }
            }
        }
        assert_eq!(padded(Some((1.0, 3.0))), (1.0 - 0.1, 3.0 + 0.1));
        assert_eq!(tight(Some((1.0, 3.0))), (1.0, 3.0));
        assert_eq!(padded(Some((0.0, 0.0))), (-1.0, 1.0));
        assert_eq!(padded(Some((2.0, 2.0))), (1.8, 2.2));
        assert_eq!(padded(None), (-1.0, 1.0));
    }
}
