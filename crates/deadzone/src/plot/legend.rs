//! Legend placement, one rule for every chart: the legend goes into the corner of the
//! plotting area whose legend box covers the fewest drawn samples; when every corner box
//! covers data, the y axis is extended upward until the data lie under the legend box, which
//! then sits in an empty upper corner. So the legend never hides data.
//!
//! The data are given in chart coordinates as columns `(x, min, max)` (an envelope column,
//! or a point as `(x, y, y)`); a column is under a box when its x lies in the box's x span
//! and its `[min, max]` meets the box's y span, both widened by [`CLEARANCE`] pixels for the
//! line width. The box is the one plotters draws: [`legend_size`] measures it with the same
//! font and margins as [`super::render::draw_legend`], inset 5 px from the corner.

use plotters::element::MultiLineText;
use plotters::prelude::*;

use super::render::{font, LEGEND_MARGIN, LEGEND_SAMPLE, LEGEND_SIZE};

/// Pixels around the legend box that count as covered (half the widest line, plus a gap).
pub(crate) const CLEARANCE: f64 = 6.0;
/// The inset of the legend box from the plotting area's corner, as plotters draws it \[px\].
const INSET: f64 = 5.0;
/// Points per segment when a polyline is turned into columns by [`line_samples`].
const PER_SEGMENT: usize = 48;

/// A corner of the plotting area.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Corner {
    /// Top right.
    UpperRight,
    /// Top left.
    UpperLeft,
    /// Bottom right.
    LowerRight,
    /// Bottom left.
    LowerLeft,
}

impl Corner {
    /// The corners in order of preference when several are equally empty.
    pub(crate) const ALL: [Corner; 4] = [
        Corner::UpperRight,
        Corner::UpperLeft,
        Corner::LowerRight,
        Corner::LowerLeft,
    ];

    /// The plotters position of a legend in this corner.
    pub(crate) fn position(self) -> SeriesLabelPosition {
        match self {
            Corner::UpperRight => SeriesLabelPosition::UpperRight,
            Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
            Corner::LowerRight => SeriesLabelPosition::LowerRight,
            Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
        }
    }

    fn upper(self) -> bool {
        matches!(self, Corner::UpperRight | Corner::UpperLeft)
    }

    fn right(self) -> bool {
        matches!(self, Corner::UpperRight | Corner::LowerRight)
    }
}

/// A chart's axes: the x and y ranges and the plotting area's size in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Axes {
    /// `(x0, x1)`, left to right.
    pub x: (f64, f64),
    /// `(y0, y1)`, bottom to top.
    pub y: (f64, f64),
    /// Width and height of the plotting area \[px\].
    pub px: (u32, u32),
}

/// Width and height \[px\] of the legend box plotters draws for `labels`: the widest label
/// plus the sample area and two margins, by the label lines (1.25 line height) plus two
/// margins. Falls back to 0.6 em per character should the font not measure.
pub(crate) fn legend_size<S: AsRef<str>>(labels: &[S]) -> (u32, u32) {
    let style = font(LEGEND_SIZE);
    let mut text = MultiLineText::<_, &str>::new((0, 0), &style);
    for l in labels {
        text.push_line(l.as_ref());
    }
    let (w, h) = text.estimate_dimension().unwrap_or_else(|_| {
        let chars = labels
            .iter()
            .map(|l| l.as_ref().chars().count())
            .max()
            .unwrap_or(0);
        let size = LEGEND_SIZE as f64;
        (
            (0.6 * size * chars as f64) as i32,
            (1.25 * size * labels.len() as f64) as i32,
        )
    });
    (
        w.max(0) as u32 + LEGEND_SAMPLE + 2 * LEGEND_MARGIN,
        h.max(0) as u32 + 2 * LEGEND_MARGIN,
    )
}

/// The legend box at `corner` in pixels from the plotting area's top left,
/// `(left, top, right, bottom)`, widened by [`CLEARANCE`].
fn legend_box(axes: &Axes, legend: (u32, u32), corner: Corner) -> (f64, f64, f64, f64) {
    let (w, h) = (axes.px.0 as f64, axes.px.1 as f64);
    let (bw, bh) = (legend.0 as f64, legend.1 as f64);
    let left = if corner.right() {
        w - INSET - bw
    } else {
        INSET
    };
    let top = if corner.upper() {
        INSET
    } else {
        h - INSET - bh
    };
    (
        left - CLEARANCE,
        top - CLEARANCE,
        left + bw + CLEARANCE,
        top + bh + CLEARANCE,
    )
}

/// How many of the columns `(x, min, max)` lie (partly) under the legend box at `corner`.
/// Columns with a non-finite value are not drawn and not counted.
pub(crate) fn covered(
    data: &[(f64, f64, f64)],
    axes: &Axes,
    legend: (u32, u32),
    corner: Corner,
) -> usize {
    let (x0, x1) = axes.x;
    let (y0, y1) = axes.y;
    let (w, h) = (axes.px.0 as f64, axes.px.1 as f64);
    let (left, top, right, bottom) = legend_box(axes, legend, corner);
    data.iter()
        .filter(|&&(x, lo, hi)| {
            if !(x.is_finite() && lo.is_finite() && hi.is_finite()) {
                return false;
            }
            let px = (x - x0) / (x1 - x0) * w;
            let py_top = (y1 - hi.max(lo)) / (y1 - y0) * h;
            let py_bottom = (y1 - lo.min(hi)) / (y1 - y0) * h;
            (left..=right).contains(&px) && py_top <= bottom && py_bottom >= top
        })
        .count()
}

/// The corner whose legend box covers the fewest columns, with that count; ties go to the
/// first of [`Corner::ALL`].
pub(crate) fn emptiest_corner(
    data: &[(f64, f64, f64)],
    axes: &Axes,
    legend: (u32, u32),
) -> (Corner, usize) {
    Corner::ALL
        .iter()
        .map(|&c| (c, covered(data, axes, legend, c)))
        .min_by_key(|&(c, n)| (n, Corner::ALL.iter().position(|&a| a == c)))
        .expect("four corners")
}

/// Where the legend goes and the y range to build the chart with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Placement {
    /// The legend's corner.
    pub corner: Corner,
    /// The y axis range: `axes.y`, or extended upward to make room for the legend.
    pub y: (f64, f64),
}

/// The legend rule of every chart (see the module docs): the [`emptiest_corner`]; if even
/// that one covers data, the top of the y axis is raised to
/// `y1' = (y_max − f y0) / (1 − f)` with `f = (inset + box height + 2 clearance) / plot height`,
/// which puts the largest drawn value `y_max` just under the legend box, and the emptiest
/// corner is chosen again (an upper one, then empty). When the box is taller than 3/4 of the
/// plot, no headroom can help and the emptiest corner is kept.
pub(crate) fn place(data: &[(f64, f64, f64)], axes: &Axes, legend: (u32, u32)) -> Placement {
    let (corner, count) = emptiest_corner(data, axes, legend);
    let keep = Placement { corner, y: axes.y };
    if count == 0 {
        return keep;
    }
    let f = (INSET + legend.1 as f64 + 2.0 * CLEARANCE) / axes.px.1 as f64;
    let top = data
        .iter()
        .filter(|c| c.0.is_finite() && c.1.is_finite() && c.2.is_finite())
        .map(|c| c.1.max(c.2))
        .fold(f64::NEG_INFINITY, f64::max);
    let (y0, y1) = axes.y;
    if !(f < 0.75 && top.is_finite()) {
        return keep;
    }
    let raised = (top - f * y0) / (1.0 - f);
    if !(raised.is_finite() && raised > y1) {
        return keep;
    }
    let axes = Axes {
        y: (y0, raised),
        ..*axes
    };
    let (corner, _) = emptiest_corner(data, &axes, legend);
    Placement { corner, y: axes.y }
}

/// A polyline as columns `(x, y, y)`, each segment sampled at [`PER_SEGMENT`] points, so that
/// a straight segment crossing a legend box counts even with no vertex inside it.
pub(crate) fn line_samples(points: &[(f64, f64)]) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::with_capacity(points.len() * PER_SEGMENT + 1);
    if let Some(&(x, y)) = points.first() {
        out.push((x, y, y));
    }
    for w in points.windows(2) {
        let ((xa, ya), (xb, yb)) = (w[0], w[1]);
        out.extend((1..=PER_SEGMENT).map(|k| {
            let s = k as f64 / PER_SEGMENT as f64;
            let y = ya + s * (yb - ya);
            (xa + s * (xb - xa), y, y)
        }));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const AXES: Axes = Axes {
        x: (0.0, 10.0),
        y: (0.0, 1.0),
        px: (1000, 500),
    };
    const BOX: (u32, u32) = (300, 100);

    /// Columns every 0.01 over `[a, b]` at height `y`.
    fn flat(a: f64, b: f64, y: f64) -> Vec<(f64, f64, f64)> {
        let n = ((b - a) / 0.01).round() as usize;
        (0..=n).map(|k| (a + k as f64 * 0.01, y, y)).collect()
    }

    #[test]
    fn each_corner_is_chosen_when_it_alone_is_empty() {
        // A curve high on the right and low on the left leaves the upper left and lower
        // right free; the preference order picks the upper left.
        let mut data = flat(0.0, 5.0, 0.05);
        data.extend(flat(5.0, 10.0, 0.95));
        assert_eq!(emptiest_corner(&data, &AXES, BOX), (Corner::UpperLeft, 0));
        // High everywhere: both lower corners are free, lower right first.
        let data = flat(0.0, 10.0, 0.9);
        assert_eq!(emptiest_corner(&data, &AXES, BOX), (Corner::LowerRight, 0));
        // High everywhere and low at the far left too: the lower right alone is free.
        let mut data = flat(0.0, 10.0, 0.9);
        data.extend(flat(0.0, 1.0, 0.1));
        assert_eq!(emptiest_corner(&data, &AXES, BOX), (Corner::LowerRight, 0));
        // Low everywhere except high at the far right: the upper left is free.
        let mut data = flat(0.0, 10.0, 0.1);
        data.extend(flat(9.0, 10.0, 0.9));
        assert_eq!(emptiest_corner(&data, &AXES, BOX), (Corner::UpperLeft, 0));
        // Nothing at all: the preferred corner.
        assert_eq!(emptiest_corner(&[], &AXES, BOX), (Corner::UpperRight, 0));
    }

    #[test]
    fn counts_envelope_columns_through_the_box() {
        // One column spanning the whole height on the right edge crosses the upper-right and
        // lower-right boxes, not the left ones.
        let data = [(9.9, 0.0, 1.0)];
        assert_eq!(covered(&data, &AXES, BOX, Corner::UpperRight), 1);
        assert_eq!(covered(&data, &AXES, BOX, Corner::LowerRight), 1);
        assert_eq!(covered(&data, &AXES, BOX, Corner::UpperLeft), 0);
        assert_eq!(covered(&data, &AXES, BOX, Corner::LowerLeft), 0);
        // The box of the upper right spans x in about [6.8, 10] and y in about [0.78, 1].
        assert_eq!(
            covered(&[(6.5, 0.9, 0.9)], &AXES, BOX, Corner::UpperRight),
            0
        );
        assert_eq!(
            covered(&[(7.0, 0.9, 0.9)], &AXES, BOX, Corner::UpperRight),
            1
        );
        assert_eq!(
            covered(&[(7.0, 0.7, 0.7)], &AXES, BOX, Corner::UpperRight),
            0
        );
        // Non-finite columns are not drawn, so they do not count.
        assert_eq!(
            covered(&[(9.9, f64::NAN, 1.0)], &AXES, BOX, Corner::UpperRight),
            0
        );
    }

    #[test]
    fn fewest_points_wins_when_no_corner_is_empty() {
        // Corners covered by 101, 51, 21 and 11 columns: the lower left wins.
        let mut data = flat(8.0, 9.0, 0.9);
        data.extend(flat(1.0, 1.5, 0.9));
        data.extend(flat(8.0, 8.2, 0.1));
        data.extend(flat(1.0, 1.1, 0.1));
        let counts: Vec<usize> = Corner::ALL
            .iter()
            .map(|&c| covered(&data, &AXES, BOX, c))
            .collect();
        assert_eq!(counts, [101, 51, 21, 11]);
        assert_eq!(emptiest_corner(&data, &AXES, BOX), (Corner::LowerLeft, 11));
    }

    #[test]
    fn headroom_when_every_corner_is_covered() {
        // A sine filling the whole plot: every corner holds data, so the axis top is raised
        // until the data clear an upper box.
        let data: Vec<(f64, f64, f64)> = (0..=1000)
            .map(|k| {
                let x = k as f64 * 0.01;
                let y = 0.5 + 0.45 * (x * 2.0).sin();
                (x, y, y)
            })
            .collect();
        assert!(Corner::ALL
            .iter()
            .all(|&c| covered(&data, &AXES, BOX, c) > 0));
        let p = place(&data, &AXES, BOX);
        assert!(p.y.1 > AXES.y.1 && p.y.0 == AXES.y.0, "{p:?}");
        assert_eq!(p.corner, Corner::UpperRight);
        let raised = Axes { y: p.y, ..AXES };
        assert_eq!(covered(&data, &raised, BOX, p.corner), 0);
        // The largest value sits right under the box: no more headroom than needed.
        let f = (INSET + BOX.1 as f64 + 2.0 * CLEARANCE) / AXES.px.1 as f64;
        let top_px = (p.y.1 - 0.95) / (p.y.1 - p.y.0) * AXES.px.1 as f64;
        assert!((top_px - f * AXES.px.1 as f64).abs() < 0.5, "{top_px}");
        // An empty corner keeps the range as it is.
        let low = flat(0.0, 10.0, 0.1);
        assert_eq!(
            place(&low, &AXES, BOX),
            Placement {
                corner: Corner::UpperRight,
                y: AXES.y
            }
        );
    }

    #[test]
    fn line_samples_cover_the_segments() {
        let s = line_samples(&[(0.0, 0.0), (10.0, 1.0)]);
        assert_eq!(s.len(), PER_SEGMENT + 1);
        assert_eq!(s[0], (0.0, 0.0, 0.0));
        assert_eq!(*s.last().unwrap(), (10.0, 1.0, 1.0));
        assert!(covered(&s, &AXES, BOX, Corner::UpperRight) > 0);
        assert!(covered(&s, &AXES, BOX, Corner::LowerLeft) > 0);
        // A segment crossing the upper-right box with neither vertex inside it counts.
        let seg = [(5.0, 1.0), (10.0, 0.5)];
        let vertices = seg.map(|(x, y)| (x, y, y));
        assert_eq!(covered(&vertices, &AXES, BOX, Corner::UpperRight), 0);
        assert!(covered(&line_samples(&seg), &AXES, BOX, Corner::UpperRight) > 0);
        assert!(line_samples(&[]).is_empty());
    }
}
