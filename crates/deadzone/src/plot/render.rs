//! Shared machinery: the bundled font, the figure trait, PNG + SVG rendering with atomic
//! output, the colour palette, tick-label formatting, axis ranges and envelope drawing.

use std::fmt::Display;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::output::{write_atomic, OutputError};

mod axes;
mod chrome;
mod trace;

pub(crate) use axes::{finite_range, padded, tick_formatter, tight};
pub(crate) use chrome::{
    draw_caption, draw_legend, draw_title, house_style, legend_sample, Frame, LEGEND_MARGIN,
    LEGEND_SAMPLE,
};
pub(crate) use trace::{draw_envelope, pattern, step_path, Pattern, Stroke, Trace};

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
    columns_of(area.dim_in_pixel().0)
}

/// Pixel columns of the plotting area of a chart `width` px wide with the usual margins
/// (for a chart as wide as the figure: `columns_of(WIDTH)`).
pub(crate) fn columns_of(width: u32) -> usize {
    width
        .saturating_sub(MARGIN_L + MARGIN_R + Y_LABEL_AREA)
        .max(1) as usize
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

/// Draws `fig` into `<stem>.png` and `<stem>.svg`, each appearing only when complete, and
/// neither if either cannot be drawn.
///
/// The two renderings are drawn side by side ([`crate::parallel::join`]) into memory (the
/// SVG as text, the PNG as pixels encoded by [`encode_png`]), then written with
/// [`write_atomic`].
pub(crate) fn render(stem: &Path, fig: &(impl Figure + Sync)) -> Result<Vec<PathBuf>, OutputError> {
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
    let (svg_text, png_bytes) = crate::parallel::join(
        || draw_svg(fig).map_err(|r| plot_err(&svg, r)),
        || draw_png(fig).map_err(|r| plot_err(&png, r)),
    );
    let (svg_text, png_bytes) = (svg_text?, png_bytes?);
    let png = write_atomic(&png, &png_bytes)?;
    let svg = write_atomic(&svg, svg_text.as_bytes())?;
    Ok(vec![png, svg])
}

/// `fig` as SVG text.
fn draw_svg(fig: &impl Figure) -> Result<String, String> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (WIDTH, fig.height())).into_drawing_area();
        root.fill(&WHITE).reason()?;
        fig.draw(&root)?;
        root.present().reason()?;
    }
    Ok(text)
}

/// `fig` as the bytes of a PNG file.
fn draw_png(fig: &impl Figure) -> Result<Vec<u8>, String> {
    let size = (WIDTH, fig.height());
    let mut rgb = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        root.fill(&WHITE).reason()?;
        fig.draw(&root)?;
        root.present().reason()?;
    }
    let mut bytes = Vec::new();
    encode_png(&mut bytes, size, &rgb).reason()?;
    Ok(bytes)
}

/// Encodes the 8-bit RGB pixels `rgb` of an image of `size = (width, height)` px as PNG into
/// `out`: fast deflate with the Paeth filter on every row.
///
/// A figure is mostly flat colour with thin lines, where Paeth alone compresses as well as
/// the encoder's adaptive choice of filter per row (within 3 % in size, measured on the
/// paper's figures) in about half the time; the pixels are the same either way.
pub(crate) fn encode_png<W: Write>(
    out: W,
    size: (u32, u32),
    rgb: &[u8],
) -> Result<(), png::EncodingError> {
    let mut encoder = png::Encoder::new(out, size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::FilterType::Paeth);
    encoder.set_adaptive_filter(png::AdaptiveFilterType::NonAdaptive);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()
}
