//! The zoom on the commands `w`, `v`, `u` of a run around a sign change of `w`
//! ([`zoom_figure`]): where the deadzone and its inverse act.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::case_run::CaseRun;
use super::envelope;
use super::legend::{legend_size, place, Axes};
use super::render::{
    colour, columns, draw_legend, draw_title, finite_range, font, house_style, invalid, padded,
    render, step_path, tick_formatter, Figure, Frame, Pattern, Reason, Stroke, Trace, CAPTION_SIZE,
    TITLE_H, X_LABEL_AREA,
};
use super::runs::rows;
use crate::output::OutputError;
use crate::signals::Signals;

/// Height of the zoom figure \[px\].
const ZOOM_H: u32 = 900;

/// The commands of one run around a sign change of `w` (see [`zoom_figure`]).
struct ZoomPanel<'a> {
    label: &'a str,
    t: &'a [f64],
    series: [(&'static str, &'a [f64]); 3],
    hold: f64,
    crossing: Option<f64>,
}

/// The zoom on the commands of one run, or a panel a run (see [`zoom_figure`]).
struct ZoomFigure<'a> {
    title: &'a str,
    signals: &'a Signals,
    panels: Vec<ZoomPanel<'a>>,
}

impl Figure for ZoomFigure<'_> {
    fn height(&self) -> u32 {
        match self.panels.len() {
            1 => ZOOM_H,
            n => TITLE_H + n as u32 * (ZOOM_H - TITLE_H),
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let mut rest = draw_title(root, self.title)?;
        if let [panel] = self.panels.as_slice() {
            return self.draw_panel(&rest, panel);
        }
        for (i, panel) in self.panels.iter().enumerate() {
            let (area, below) = rest.split_vertically(ZOOM_H - TITLE_H);
            let letter = (b'a' + (i % 26) as u8) as char;
            let area = area
                .titled(&format!("({letter}) {}", panel.label), font(CAPTION_SIZE))
                .reason()?;
            self.draw_panel(&area, panel)?;
            rest = below;
        }
        Ok(())
    }
}

impl ZoomFigure<'_> {
    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        panel: &ZoomPanel<'_>,
    ) -> Result<(), String> {
        let t = panel.t;
        let (t0, t1) = (t[0], t[t.len() - 1] + panel.hold);
        let (t0, t1) = if t1 > t0 {
            (t0, t1)
        } else {
            padded(Some((t0, t0)))
        };
        let frame = Frame {
            top: 10,
            bottom: 10,
            x_label: X_LABEL_AREA,
        };
        let cols = columns(area);
        // Raw held samples when they fit the pixel columns, else their envelope.
        let traces: Vec<Trace> = panel
            .series
            .iter()
            .map(|&(_, y)| {
                if t.len() <= cols {
                    Trace::Line(step_path(t, y, panel.hold))
                } else {
                    Trace::Envelope(envelope(t, y, t0, t1, cols))
                }
            })
            .collect();
        let (y0, y1) = padded(finite_range(
            traces
                .iter()
                .filter_map(Trace::y_range)
                .flat_map(|(a, b)| [a, b]),
        ));
        let mut labels: Vec<&str> = Vec::new();
        let mut data: Vec<(f64, f64, f64)> = Vec::new();
        if let Some(tc) = panel.crossing {
            labels.push("sign change of w");
            data.push((tc, y0, y1));
        }
        labels.extend(panel.series.iter().map(|s| s.0));
        data.extend(traces.iter().flat_map(Trace::samples));
        let axes = Axes {
            x: (t0, t1),
            y: (y0, y1),
            px: frame.plot_px(area),
        };
        let legend = place(&data, &axes, legend_size(&labels));
        let (y0, y1) = legend.y;
        let mut chart = frame
            .builder(area)
            .build_cartesian_2d(t0..t1, y0..y1)
            .reason()?;
        let fy = tick_formatter(y0, y1, 8);
        let ft = tick_formatter(t0, t1, 10);
        house_style(
            chart
                .configure_mesh()
                .x_labels(10)
                .y_labels(8)
                .x_label_formatter(&ft)
                .y_label_formatter(&fy)
                .x_desc(self.signals.time.label())
                .y_desc(format!("command {}", self.signals.input.unit_label())),
        )
        .draw()
        .reason()?;
        if let Some(tc) = panel.crossing {
            let grey = Stroke {
                colour: RGBColor(140, 140, 140),
                width: 2,
                pattern: Pattern::Dashed { dash: 10, gap: 8 },
            };
            grey.draw_line(&mut chart, vec![(tc, y0), (tc, y1)], "sign change of w")?;
        }
        // Thinner on top of thicker, so coinciding commands stay visible.
        let widths = [5, 3, 2];
        for (i, ((name, _), trace)) in panel.series.iter().zip(&traces).enumerate() {
            trace.draw(&mut chart, Stroke::solid(colour(i), widths[i]), name)?;
        }
        draw_legend(&mut chart, legend.corner)
    }
}

/// Index of the first sign change of `w` at or after `from` (`w[k−1]`, `w[k]` on different
/// sides of zero, zero counting as positive), if any.
pub(crate) fn first_sign_change(w: &[f64], from: usize) -> Option<usize> {
    (from.max(1)..w.len()).find(|&k| {
        let (a, b) = (w[k - 1], w[k]);
        a.is_finite() && b.is_finite() && (a < 0.0) != (b < 0.0)
    })
}

/// Writes `<stem>.png` and `<stem>.svg`: the commands `w`, `v` and `u` around a sign change
/// of `w`, as held (step) signals, of every run that estimates the widths
/// ([`CaseRun::estimates_widths`]; the last run when none does), a panel each when there are
/// several.
///
/// A run's window is centred on the first sign change of its `w` after the first 5 % of the
/// run (to skip the start transient), or on the middle of the run if there is none, and
/// spans ±0.2 % of the run (at least ±50 samples). The crossing is marked by a dashed line.
/// Should the window hold more samples than the plot has pixel columns, their [`envelope`] is
/// drawn instead of the raw steps.
///
/// Fails with [`OutputError::Plot`] if there is no run or a run has no samples.
pub fn zoom_figure(
    stem: &Path,
    title: &str,
    signals: &Signals,
    runs: &[CaseRun<'_>],
) -> Result<Vec<PathBuf>, OutputError> {
    if runs.is_empty() {
        return Err(invalid(stem, "zoom figure without runs"));
    }
    let panels = CaseRun::drawn(runs)
        .into_iter()
        .map(|r| panel(stem, r))
        .collect::<Result<_, _>>()?;
    let fig = ZoomFigure {
        title,
        signals,
        panels,
    };
    render(stem, &fig)
}

/// The window of `run` around its first sign change of `w` (see [`zoom_figure`]).
fn panel<'a>(stem: &Path, run: &CaseRun<'a>) -> Result<ZoomPanel<'a>, OutputError> {
    let traj = run.trajectory;
    let n = rows(stem, run.label, traj, &[&traj.w, &traj.v, &traj.u])?;
    let w = &traj.w[..n];
    let crossing = first_sign_change(w, n / 20);
    let centre = crossing.unwrap_or(n / 2);
    let half = ((0.002 * n as f64).ceil() as usize).max(50);
    let lo = centre.saturating_sub(half);
    let hi = (centre + half + 1).min(n);
    let hold = if traj.ts > 0.0 {
        traj.ts
    } else if n > 1 {
        (traj.t[n - 1] - traj.t[0]) / (n - 1) as f64
    } else {
        0.0
    };
    Ok(ZoomPanel {
        label: run.label,
        t: &traj.t[lo..hi],
        series: [
            ("w (linearizing command)", &traj.w[lo..hi]),
            ("v (actuator command)", &traj.v[lo..hi]),
            ("u (plant input)", &traj.u[lo..hi]),
        ],
        hold,
        crossing: crossing.map(|k| traj.t[k]),
    })
}
