//! The chrome around the data: the grid and mesh style, the legend box and samples, the
//! chart frame and the title.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    font, Pattern, Reason, DESC_SIZE, LEGEND_SIZE, MARGIN_L, MARGIN_R, TICK_SIZE, TITLE_H,
    TITLE_SIZE, Y_LABEL_AREA,
};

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

/// The legend box style used by every chart, drawn in `corner` (see [`crate::plot::legend`]).
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    corner: crate::plot::legend::Corner,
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

/// Height of a caption line under a title \[px\].
pub(crate) const CAPTION_H: u32 = 36;

/// Draws `caption` centred in the top [`CAPTION_H`] pixels of `area`, in the axis titles'
/// font (smaller, down to 14 px, if it is wider than the figure less 40 px), and returns the
/// rest.
pub(crate) fn draw_caption<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
) -> Result<DrawingArea<DB, Shift>, String> {
    let (head, body) = area.split_vertically(CAPTION_H);
    let room = head.dim_in_pixel().0.saturating_sub(40).max(1);
    let width = head
        .estimate_text_size(caption, &font(DESC_SIZE))
        .map_or(0, |(w, _)| w);
    let size = if width > room {
        ((DESC_SIZE as u64 * room as u64 / width as u64) as u32).max(14)
    } else {
        DESC_SIZE
    };
    let style = font(size).pos(Pos::new(HPos::Center, VPos::Center));
    let x = head.dim_in_pixel().0 as i32 / 2;
    head.draw_text(caption, &style, (x, CAPTION_H as i32 / 2))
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
