//! Tests of the figures: the shared fixtures and checks, the envelope, tick labels; the
//! figures of runs and of studies in the submodules.

mod run_figures;
mod study_figures;

use std::path::PathBuf;

use super::*;
use crate::output::OutputError;
use crate::Trajectory;

/// A run of a case figure.
fn run<'a>(label: &'a str, name: &'a str, tr: &'a Trajectory, estimates: bool) -> CaseRun<'a> {
    CaseRun {
        label,
        name,
        trajectory: tr,
        estimates_widths: estimates,
    }
}

/// A fresh, empty folder under the system temp dir.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dz-plot-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A synthetic run of `n` samples; `gap` scales the tracking error, `dz` the deadzone.
fn arm() -> crate::signals::Signals {
    crate::signals::Signals::arm()
}

fn synthetic(n: usize, gap: f64, dz: f64) -> Trajectory {
    let ts = 0.01;
    let mut tr = Trajectory::with_capacity(4, 2, ts, n);
    for k in 0..n {
        let t = k as f64 * ts;
        let zm1 = (0.5 * t).sin();
        let e = gap * (1.0 - (-0.2 * t).exp()) * (3.0 * t).sin() + 1e-4 * (-t).exp();
        let x1 = zm1 + e;
        let w = 2.0 * (0.5 * t).cos() + 0.3 * (7.0 * t).sin();
        let v = w + dz * w.signum() * (1.0 - (-t).exp());
        let u = if v > dz {
            v - dz
        } else if v < -dz {
            v + dz
        } else {
            0.0
        };
        tr.t.push(t);
        for (i, c) in tr.x.iter_mut().enumerate() {
            c.push(x1 * (i + 1) as f64);
        }
        tr.y.push(x1);
        tr.zm1.push(zm1);
        tr.w.push(w);
        tr.v.push(v);
        tr.u.push(u);
        tr.dhat[0].push(dz * 1.1 * (1.0 - (-0.5 * t).exp()));
        tr.dhat[1].push(dz * 0.9 * (1.0 - (-0.3 * t).exp()));
        for c in tr.ztilde.iter_mut() {
            c.push(e);
        }
    }
    tr
}

/// Checks the PNG and SVG written for a figure titled `title`.
fn check_files(paths: &[PathBuf], title: &str) {
    assert_eq!(paths.len(), 2);
    let png = paths
        .iter()
        .find(|p| p.extension().unwrap() == "png")
        .unwrap();
    let svg = paths
        .iter()
        .find(|p| p.extension().unwrap() == "svg")
        .unwrap();
    let bytes = std::fs::read(png).unwrap();
    assert!(bytes.len() > 1000, "PNG too small: {} bytes", bytes.len());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let text = std::fs::read_to_string(svg).unwrap();
    assert!(text.contains("<svg"));
    assert!(text.contains(title), "SVG lacks the title {title:?}");
    // No temporary files left behind.
    let dir = png.parent().unwrap();
    for entry in std::fs::read_dir(dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains("tmp"), "left over: {name}");
    }
}

/// The `(font size, text)` of every `<text>` element of an SVG, the text trimmed.
fn svg_texts(svg: &str) -> Vec<(f64, String)> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let (tag, rest) = t.split_once('>')?;
            let body = rest.split("</text>").next()?;
            let size = tag
                .split("font-size=\"")
                .nth(1)?
                .split('"')
                .next()?
                .parse()
                .ok()?;
            Some((size, body.trim().to_string()))
        })
        .collect()
}

/// Whether the SVG has a text element reading exactly `text`.
fn has_text(svg: &str, text: &str) -> bool {
    svg_texts(svg).iter().any(|(_, t)| t == text)
}

fn stem_of(dir: &std::path::Path) -> PathBuf {
    dir.join("x")
}

fn is_plot_error<T: std::fmt::Debug>(r: Result<T, OutputError>) -> bool {
    matches!(r, Err(OutputError::Plot { .. }))
}

#[test]
fn envelope_keeps_a_single_spike() {
    let n = 1_000_000;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
    let mut y: Vec<f64> = t.iter().map(|t| (0.01 * t).sin()).collect();
    y[654_321] = 50.0;
    y[123_457] = -40.0;
    let env = envelope(&t, &y, t[0], t[n - 1], 1400);
    assert!(env.len() <= 1400);
    assert!(env.iter().all(|&(_, lo, hi)| lo <= hi));
    let top = env.iter().map(|e| e.2).fold(f64::NEG_INFINITY, f64::max);
    let bottom = env.iter().map(|e| e.1).fold(f64::INFINITY, f64::min);
    assert_eq!(top, 50.0);
    assert_eq!(bottom, -40.0);
    // The spike lands in the bucket around its time.
    let spike = env.iter().find(|e| e.2 == 50.0).unwrap();
    assert!((spike.0 - t[654_321]).abs() <= (t[n - 1] - t[0]) / 1400.0);
    // Centres increase.
    assert!(env.windows(2).all(|w| w[1].0 > w[0].0));
}

#[test]
fn envelope_bucket_count_and_window() {
    let t: Vec<f64> = (0..10_000).map(|k| k as f64).collect();
    let y: Vec<f64> = t.iter().map(|t| (t * 0.37).sin()).collect();
    for columns in [1, 7, 100, 999] {
        let env = envelope(&t, &y, 2000.0, 3000.0, columns);
        assert!(!env.is_empty() && env.len() <= columns);
        assert!(env
            .iter()
            .all(|&(tc, lo, hi)| lo <= hi && (2000.0..=3000.0).contains(&tc)));
    }
    assert!(envelope(&t, &y, 0.0, 1.0, 0).is_empty());
    assert!(envelope(&[], &[], 0.0, 1.0, 10).is_empty());
}

#[test]
fn envelope_returns_raw_points_when_sparse() {
    let t = [0.0, 1.0, 2.0, 3.0, 4.0];
    let y = [1.0, -1.0, f64::NAN, 2.0, 5.0];
    let env = envelope(&t, &y, 0.5, 4.0, 100);
    assert_eq!(
        env,
        vec![(1.0, -1.0, -1.0), (3.0, 2.0, 2.0), (4.0, 5.0, 5.0)]
    );
}

#[test]
fn tick_labels_switch_to_scientific() {
    let f = render::tick_formatter(-2e-4, 3e-4, 5);
    assert_eq!(f(&1e-4), "1e-4");
    assert_eq!(f(&0.0), "0");
    let g = render::tick_formatter(0.0, 2.0, 5);
    assert_eq!(g(&0.5), "0.5");
    assert_eq!(g(&1.0), "1");
}

#[test]
fn sign_change_after_transient() {
    let w = [1.0, -1.0, -1.0, -1.0, 2.0, 3.0];
    assert_eq!(zoom::first_sign_change(&w, 0), Some(1));
    assert_eq!(zoom::first_sign_change(&w, 2), Some(4));
    assert_eq!(zoom::first_sign_change(&w, 5), None);
}
