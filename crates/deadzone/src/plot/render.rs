//! Shared machinery: the bundled font, the figure trait, PNG + SVG rendering with atomic
//! output, the colour palette, tick-label formatting, axis ranges and envelope drawing.

use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::output::{write_atomic, AtomicFile, OutputError};

mod axes;
mod chrome;
mod trace;

pub(crate) use axes::{finite_range, padded, tick_formatter, tight};
pub(crate) use chrome::{
    draw_legend, draw_title, house_style, legend_sample, Frame, LEGEND_MARGIN, LEGEND_SAMPLE,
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
