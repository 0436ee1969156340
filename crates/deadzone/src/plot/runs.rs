//! The tracking comparison of closed-loop runs (paper Fig. 4/5), [`case_figure`].

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::case_run::CaseRun;
use super::envelope;
use super::legend::{legend_size, line_samples, place, Axes};
use super::render::{
    colour, columns, columns_of, draw_envelope, draw_legend, draw_title, finite_range, font,
    house_style, invalid, padded, pattern, render, tick_formatter, Figure, Frame, Pattern, Reason,
    Stroke, Trace, CAPTION_SIZE, TITLE_H, WIDTH, X_LABEL_AREA,
};
use crate::output::OutputError;
use crate::signals::Signals;
use crate::Trajectory;

/// Height of the tracking plot of one run \[px\].
const MAIN_H: u32 = 330;
/// Height of the error plot under it \[px\].
const ERR_H: u32 = 185;
/// Height of the width-estimate panel \[px\].
pub(super) const WIDTH_H: u32 = 420;
/// Height of a run's panel, its tracking plot and its error plot \[px\].
pub(super) const RUN_H: u32 = MAIN_H + ERR_H;

/// Rows of a trajectory usable for plotting: the common length of `t` and `cols`.
pub(super) fn rows(
    stem: &Path,
    label: &str,
    traj: &Trajectory,
    cols: &[&[f64]],
) -> Result<usize, OutputError> {
    let n = cols.iter().fold(traj.t.len(), |n, c| n.min(c.len()));
    if n == 0 {
        return Err(invalid(
            stem,
            format!("run \"{label}\" has no samples to plot"),
        ));
    }
    Ok(n)
}

/// The finite `(min, max)` over several envelopes.
fn env_range<'a>(envs: impl IntoIterator<Item = &'a [(f64, f64, f64)]>) -> Option<(f64, f64)> {
    finite_range(
        envs.into_iter()
            .flat_map(|e| e.iter().flat_map(|&(_, lo, hi)| [lo, hi])),
    )
}

/// A series' [`envelope`] over the figure's time window, for the pixel columns of a panel as
/// wide as the figure. Both renderings (SVG and PNG) have the same size, so it is computed
/// once, when the figure is prepared.
type Envelope = Vec<(f64, f64, f64)>;

/// One run of the case figure, ready to draw: the envelopes of the output `y`, the reference
/// `zm1` and the error `e = y − zm1`.
struct Run<'a> {
    label: &'a str,
    y: Envelope,
    zm1: Envelope,
    e: Envelope,
}

/// Paper-style tracking comparison (see [`case_figure`]).
pub(super) struct CaseFigure<'a> {
    title: &'a str,
    /// The letter of its first panel, from `a` (a figure of several channels continues the
    /// letters of the one before, [`square_figure`](super::square_figure)).
    letter0: usize,
    signals: &'a Signals,
    runs: Vec<Run<'a>>,
    /// The envelopes of `d̂₊`, `d̂₋` of every run that estimates the widths (or of the last
    /// run, if none does), each with its run's name.
    dhat: Vec<(&'a str, Envelope, Envelope)>,
    /// The label of the one run whose estimates are drawn (the caption names it).
    width_label: &'a str,
    d_true: [f64; 2],
    t_range: (f64, f64),
}

impl CaseFigure<'_> {
    /// Draws its first run's panel (output and error) into `area`, as tall as
    /// [`RUN_H`].
    pub(super) fn draw_first_run<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), String> {
        match self.runs.first() {
            Some(run) => self.draw_run(area, 0, run),
            None => Ok(()),
        }
    }

    fn draw_run<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        index: usize,
        run: &Run<'_>,
    ) -> Result<(), String> {
        let (t0, t1) = self.t_range;
        let (top, bottom) = area.split_vertically(MAIN_H);
        let letter = (b'a' + ((self.letter0 + index) % 26) as u8) as char;

        // Tracking: the output y = h(x) against zm1, the reference dashed on top of the
        // thicker output so that both show where they coincide.
        debug_assert_eq!(
            columns(area),
            columns_of(WIDTH),
            "a panel as wide as the figure"
        );
        let output = &self.signals.output;
        let (ex, ez) = (&run.y, &run.zm1);
        let frame = Frame {
            top: 8,
            bottom: 0,
            x_label: 0,
        };
        let top = top
            .titled(&format!("({letter}) {}", run.label), font(CAPTION_SIZE))
            .reason()?;
        let px = frame.plot_px(&top);
        let (y0, y1) = padded(env_range([&ex[..], &ez[..]]));
        let one_px = (y1 - y0) / px.1 as f64;
        let same = Trace::Envelope(ex.clone()).coincides(&Trace::Envelope(ez.clone()), one_px);
        let labels = [
            format!("{} (plant output)", output.name),
            if same {
                format!(
                    "zm1 (reference model, dashed; equal to {} within 1 px)",
                    output.name
                )
            } else {
                "zm1 (reference model, dashed)".to_string()
            },
        ];
        let data: Vec<_> = ex.iter().chain(ez).copied().collect();
        let x = (t0, t1);
        let legend = place(&data, &Axes { x, y: (y0, y1), px }, legend_size(&labels));
        let (y0, y1) = legend.y;
        let mut chart = frame
            .builder(&top)
            .build_cartesian_2d(t0..t1, y0..y1)
            .reason()?;
        let fy = tick_formatter(y0, y1, 6);
        house_style(
            chart
                .configure_mesh()
                .x_labels(10)
                .y_labels(6)
                .y_label_formatter(&fy)
                .y_desc(output.label()),
        )
        .draw()
        .reason()?;
        draw_envelope(&mut chart, ex, Stroke::solid(colour(0), 5), &labels[0])?;
        let dashed = Stroke::solid(colour(1), 2).with(Pattern::Dashed { dash: 12, gap: 8 });
        draw_envelope(&mut chart, ez, dashed, &labels[1])?;
        draw_legend(&mut chart, legend.corner)?;

        // Tracking error, on its own axis right under it: a short panel, so four ticks at
        // most and a label as tall as the panel holds; the error's definition is its legend.
        let ee = &run.e;
        let frame = Frame {
            top: 14,
            bottom: 10,
            x_label: X_LABEL_AREA,
        };
        let px = frame.plot_px(&bottom);
        let label = [format!("e = {} - zm1", output.name)];
        let legend = place(
            ee,
            &Axes {
                x: (t0, t1),
                y: padded(env_range([&ee[..]])),
                px,
            },
            legend_size(&label),
        );
        let (e0, e1) = legend.y;
        let mut chart = frame
            .builder(&bottom)
            .build_cartesian_2d(t0..t1, e0..e1)
            .reason()?;
        let fe = tick_formatter(e0, e1, 4);
        let ft = tick_formatter(t0, t1, 10);
        house_style(
            chart
                .configure_mesh()
                .x_labels(10)
                .y_labels(4)
                .x_label_formatter(&ft)
                .y_label_formatter(&fe)
                .x_desc(self.signals.time.label())
                .y_desc(format!("e {}", output.unit_label())),
        )
        .draw()
        .reason()?;
        draw_envelope(&mut chart, ee, Stroke::solid(colour(2), 2), &label[0])?;
        draw_legend(&mut chart, legend.corner)
    }

    pub(super) fn draw_widths<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), String> {
        let (t0, t1) = self.t_range;
        let letter = (b'a' + ((self.letter0 + self.runs.len()) % 26) as u8) as char;
        let caption = match self.dhat.as_slice() {
            [_] => format!("({letter}) width estimates, {}", self.width_label),
            many => {
                let names: Vec<&str> = many.iter().map(|(name, ..)| *name).collect();
                format!("({letter}) width estimates of {}", names.join(", "))
            }
        };
        debug_assert_eq!(
            columns(area),
            columns_of(WIDTH),
            "a panel as wide as the figure"
        );
        let truth = self.d_true;
        let range = env_range(self.dhat.iter().flat_map(|(_, ep, em)| [&ep[..], &em[..]]));
        let range = finite_range(
            range
                .into_iter()
                .flat_map(|(a, b)| [a, b])
                .chain(truth.iter().copied()),
        );
        let frame = Frame {
            top: 0,
            bottom: 10,
            x_label: X_LABEL_AREA,
        };
        let area = area.titled(&caption, font(CAPTION_SIZE)).reason()?;
        let px = frame.plot_px(&area);
        let (y0, y1) = padded(range);
        let finite_truth: Vec<f64> = truth.iter().copied().filter(|d| d.is_finite()).collect();
        // One run: d+ and d- in two colours; several: a colour a run, d+ solid, d- dashed.
        let one = self.dhat.len() == 1;
        let mut labels = Vec::new();
        for (name, ..) in &self.dhat {
            if one {
                labels.extend(["estimated d+".to_string(), "estimated d-".to_string()]);
            } else {
                labels.extend([format!("d+ ({name})"), format!("d- ({name})")]);
            }
        }
        if !finite_truth.is_empty() {
            labels.push("true widths".into());
        }
        let mut data: Vec<_> = (self.dhat.iter())
            .flat_map(|(_, ep, em)| ep.iter().chain(em))
            .copied()
            .collect();
        for &d in &finite_truth {
            data.extend(line_samples(&[(t0, d), (t1, d)]));
        }
        let legend = place(
            &data,
            &Axes {
                x: (t0, t1),
                y: (y0, y1),
                px,
            },
            legend_size(&labels),
        );
        let (y0, y1) = legend.y;
        let mut chart = frame
            .builder(&area)
            .build_cartesian_2d(t0..t1, y0..y1)
            .reason()?;
        let fy = tick_formatter(y0, y1, 6);
        let ft = tick_formatter(t0, t1, 10);
        house_style(
            chart
                .configure_mesh()
                .x_labels(10)
                .y_labels(6)
                .x_label_formatter(&ft)
                .y_label_formatter(&fy)
                .x_desc(self.signals.time.label())
                .y_desc(format!("width {}", self.signals.input.unit_label())),
        )
        .draw()
        .reason()?;
        // d+ solid, d- dashed: the two estimates converge to nearly the same value.
        for (j, (_, ep, em)) in self.dhat.iter().enumerate() {
            for (i, env) in [ep, em].into_iter().enumerate() {
                let c = if one { colour(i) } else { colour(j) };
                let stroke = Stroke::solid(c, 3).with(pattern(i));
                draw_envelope(&mut chart, env, stroke, &labels[2 * j + i])?;
            }
        }
        // The true widths on top, dashed black (one legend entry).
        let truth_stroke = Stroke {
            colour: RGBColor(64, 64, 64),
            width: 2,
            pattern: Pattern::Dashed { dash: 14, gap: 9 },
        };
        for (i, &d) in finite_truth.iter().enumerate() {
            let label = if i == 0 {
                labels[2 * self.dhat.len()].as_str()
            } else {
                ""
            };
            truth_stroke.draw_line(&mut chart, vec![(t0, d), (t1, d)], label)?;
        }
        draw_legend(&mut chart, legend.corner)
    }
}

impl Figure for CaseFigure<'_> {
    fn height(&self) -> u32 {
        TITLE_H + self.runs.len() as u32 * (MAIN_H + ERR_H) + WIDTH_H
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let mut rest = draw_title(root, self.title)?;
        for (i, run) in self.runs.iter().enumerate() {
            let (panel, below) = rest.split_vertically(MAIN_H + ERR_H);
            self.draw_run(&panel, i, run)?;
            rest = below;
        }
        self.draw_widths(&rest)
    }
}

/// Writes `<stem>.png` and `<stem>.svg`: the tracking comparison of the paper's Fig. 4/5.
///
/// For every labelled run, a panel (a), (b), (c), … shows the plant output `y = h(x)`
/// (`trajectory.y`) and the reference-model output `zm1` against time, with the tracking
/// error `e = y − zm1` on its own axis right under it; axes and legends take the names and
/// units of `signals`. A last panel shows the width estimates `d̂₊`, `d̂₋` of every run that
/// estimates them ([`CaseRun::estimates_widths`]; the last run's when none does) with the true
/// widths `d_true = [d₊, d₋]` as dashed lines (non-finite entries are skipped). All runs share one time axis; every series is drawn
/// through its per-pixel [`envelope`], so no excursion is lost to decimation.
///
/// Fails with [`OutputError::Plot`] if `runs` is empty, a run has no samples, or the runs
/// together span no time.
pub fn case_figure(
    stem: &Path,
    title: &str,
    signals: &Signals,
    runs: &[CaseRun<'_>],
    d_true: [f64; 2],
) -> Result<Vec<PathBuf>, OutputError> {
    render(stem, &prepare(stem, title, signals, runs, d_true, 0)?)
}

/// The [`case_figure`] of `runs`, ready to draw, its panels lettered from `letter0`.
pub(super) fn prepare<'a>(
    stem: &Path,
    title: &'a str,
    signals: &'a Signals,
    runs: &[CaseRun<'a>],
    d_true: [f64; 2],
    letter0: usize,
) -> Result<CaseFigure<'a>, OutputError> {
    if runs.is_empty() {
        return Err(invalid(stem, "case figure without runs"));
    }
    let mut lengths = Vec::with_capacity(runs.len());
    for r in runs {
        let traj = r.trajectory;
        lengths.push(rows(stem, r.label, traj, &[&traj.y, &traj.zm1])?);
    }
    let estimating = CaseRun::drawn(runs);
    let mut widths = Vec::with_capacity(estimating.len());
    for r in &estimating {
        let traj = r.trajectory;
        widths.push(rows(stem, r.label, traj, &[&traj.dhat[0], &traj.dhat[1]])?);
    }
    let t_range = finite_range(
        runs.iter()
            .zip(&lengths)
            .flat_map(|(r, &n)| r.trajectory.t[..n].iter().copied()),
    );
    let Some(t_range) = t_range.filter(|(a, b)| b > a) else {
        return Err(invalid(
            stem,
            "case figure needs a time span of positive length",
        ));
    };
    // Every panel is as wide as the figure.
    let cols = columns_of(WIDTH);
    let env = |t: &[f64], y: &[f64]| envelope(t, y, t_range.0, t_range.1, cols);
    let prepared = runs
        .iter()
        .zip(&lengths)
        .map(|(r, &n)| {
            let (label, traj) = (r.label, r.trajectory);
            let (t, y, zm1) = (&traj.t[..n], &traj.y[..n], &traj.zm1[..n]);
            let e: Vec<f64> = y.iter().zip(zm1).map(|(y, z)| y - z).collect();
            Run {
                label,
                y: env(t, y),
                zm1: env(t, zm1),
                e: env(t, &e),
            }
        })
        .collect();
    let dhat = estimating
        .iter()
        .zip(&widths)
        .map(|(r, &n)| {
            let (t, d) = (&r.trajectory.t[..n], &r.trajectory.dhat);
            (r.name, env(t, &d[0][..n]), env(t, &d[1][..n]))
        })
        .collect();
    Ok(CaseFigure {
        title,
        letter0,
        signals,
        runs: prepared,
        dhat,
        width_label: estimating[0].label,
        d_true,
        t_range,
    })
}
