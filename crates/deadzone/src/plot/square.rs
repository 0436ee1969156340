//! The figure of a run of a plant of several inputs and outputs, [`square_figure`]: the case
//! figure's panels, one per output and one per input, in one column.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::case_run::CaseRun;
use super::render::{draw_title, invalid, render, Figure, TITLE_H};
use super::runs::{prepare, CaseFigure, RUN_H, WIDTH_H};
use crate::output::OutputError;
use crate::signals::Signals;

/// The panels of each output, then of each input.
struct SquareFigure<'a> {
    title: &'a str,
    outputs: Vec<CaseFigure<'a>>,
    inputs: Vec<CaseFigure<'a>>,
}

impl Figure for SquareFigure<'_> {
    fn height(&self) -> u32 {
        TITLE_H + self.outputs.len() as u32 * RUN_H + self.inputs.len() as u32 * WIDTH_H
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let mut rest = draw_title(root, self.title)?;
        for f in &self.outputs {
            let (panel, below) = rest.split_vertically(RUN_H);
            f.draw_first_run(&panel)?;
            rest = below;
        }
        for f in &self.inputs {
            let (panel, below) = rest.split_vertically(WIDTH_H);
            f.draw_widths(&panel)?;
            rest = below;
        }
        Ok(())
    }
}

/// Writes `<stem>.png` and `<stem>.svg`: for every output `(signals_i, run_i)` a panel (a),
/// (b), … of its output `y_i` against `z_m1,i` with the error `e_i = y_i − z_m1,i` under it
/// (as a [`case_figure`](super::case_figure) draws a run: `run_i.trajectory.y`, `.zm1`), then
/// for every input `(signals_j, run_j, d_true_j)` a panel of its width estimates
/// (`run_j.trajectory.dhat`) against its true widths. Names and units are those of each
/// channel's `signals`; every series is drawn through its per-pixel envelope.
///
/// Fails with [`OutputError::Plot`] if there are no outputs, or a run has no samples or
/// spans no time.
pub fn square_figure(
    stem: &Path,
    title: &str,
    outputs: &[(&Signals, CaseRun<'_>)],
    inputs: &[(&Signals, CaseRun<'_>, [f64; 2])],
) -> Result<Vec<PathBuf>, OutputError> {
    if outputs.is_empty() {
        return Err(invalid(stem, "square figure without outputs"));
    }
    let m = outputs.len();
    let mut figure = SquareFigure {
        title,
        outputs: Vec::with_capacity(m),
        inputs: Vec::with_capacity(inputs.len()),
    };
    for (i, (signals, run)) in outputs.iter().enumerate() {
        let f = prepare(
            stem,
            title,
            signals,
            std::slice::from_ref(run),
            [f64::NAN; 2],
            i,
        )?;
        figure.outputs.push(f);
    }
    // A width panel's letter follows its figure's one run: start one before.
    for (j, (signals, run, d)) in inputs.iter().enumerate() {
        let f = prepare(
            stem,
            title,
            signals,
            std::slice::from_ref(run),
            *d,
            m + j - 1,
        )?;
        figure.inputs.push(f);
    }
    render(stem, &figure)
}
