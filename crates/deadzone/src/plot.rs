//! Figures: PNG (1600 px wide) and SVG renderings of runs and parameter studies.
//!
//! Every public function writes both `<stem>.png` and `<stem>.svg`, each of which appears
//! under its final name only once complete, and returns their paths. All text uses the
//! bundled DejaVu Sans (registered once as the `"sans-serif"` family), so no system fonts are
//! needed.
//!
//! Long series are never decimated by skipping samples: they are reduced to a min/max
//! [`envelope`] per pixel column and drawn as a vertical stroke per column joined into one
//! line, so a single-sample spike still shows.
//!
//! - [`case_figure`]: tracking comparison of several runs (paper Fig. 4/5).
//! - [`zoom_figure`]: the commands `w`, `v`, `u` around a sign change of `w`.
//! - [`line_plot`], [`log_line_plot`], [`heat_map`], [`histogram`], [`histogram_marked`]:
//!   generic figures for studies.
//!
//! Every legend sits in the corner of its chart where it covers no data (or, when every
//! corner holds data, above the data on a raised y axis); overlaid series differ in colour
//! and dash pattern, and a series equal to another to one pixel says so in the legend.

mod generic;
mod legend;
mod render;
mod runs;

pub use generic::{heat_map, histogram, histogram_marked, line_plot, log_line_plot, LOG_FLOOR};
pub use render::WIDTH;
pub use runs::{case_figure, zoom_figure};

/// Min/max envelope of the samples `(t[k], y[k])` with `t[k]` in `[t0, t1]`, one bucket per
/// pixel column.
///
/// The window is cut into `columns` equal time buckets; every non-empty bucket gives
/// `(bucket centre time, min y, max y)`, in time order. When fewer samples than `columns` lie
/// in the window, they are returned unchanged as `(t, y, y)`. Samples with a non-finite `y`
/// (or `t`) are skipped; only the common length of `t` and `y` is used. With `t1 <= t0` all
/// samples at `t0` fall into one bucket.
pub fn envelope(t: &[f64], y: &[f64], t0: f64, t1: f64, columns: usize) -> Vec<(f64, f64, f64)> {
    if columns == 0 {
        return Vec::new();
    }
    let inside = |k: usize| t[k] >= t0 && t[k] <= t1 && y[k].is_finite();
    let n = t.len().min(y.len());
    let count = (0..n).filter(|&k| inside(k)).count();
    if count < columns {
        return (0..n)
            .filter(|&k| inside(k))
            .map(|k| (t[k], y[k], y[k]))
            .collect();
    }
    let span = t1 - t0;
    let mut lo = vec![f64::INFINITY; columns];
    let mut hi = vec![f64::NEG_INFINITY; columns];
    for k in (0..n).filter(|&k| inside(k)) {
        let b = if span > 0.0 {
            (((t[k] - t0) / span * columns as f64) as usize).min(columns - 1)
        } else {
            0
        };
        lo[b] = lo[b].min(y[k]);
        hi[b] = hi[b].max(y[k]);
    }
    let width = span.max(0.0) / columns as f64;
    (0..columns)
        .filter(|&b| lo[b] <= hi[b])
        .map(|b| (t0 + (b as f64 + 0.5) * width, lo[b], hi[b]))
        .collect()
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::*;
    use crate::output::OutputError;
    use crate::Trajectory;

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
    fn case_figure_writes_png_and_svg() {
        let dir = temp_dir("case");
        let nodz = synthetic(3000, 1e-3, 0.0);
        let dz = synthetic(3000, 0.2, 0.5);
        let comp = synthetic(3000, 0.01, 0.5);
        let runs = [
            ("no deadzone", &nodz),
            ("deadzone", &dz),
            ("deadzone + adaptive fuzzy compensator", &comp),
        ];
        let paths = case_figure(
            &dir.join("case"),
            "Case figure test",
            &arm(),
            &runs,
            [0.55, 0.45],
        )
        .unwrap();
        check_files(&paths, "Case figure test");
        let svg = std::fs::read_to_string(&paths[1]).unwrap();
        for text in [
            "(a) no deadzone",
            "(c) deadzone + adaptive",
            "t [s]",
            "width [N m]",
            "y (plant output)",
            "estimated d+",
            "estimated d-",
            "true widths",
        ] {
            assert!(svg.contains(text), "SVG lacks {text:?}");
        }
        // The nodz run tracks to 1e-3 of a unit swing: y and zm1 are one curve at plotting
        // resolution, and its legend says so; the deadzone run's 0.2 does not.
        let note = "zm1 (reference model, dashed; equal to y within 1 px)";
        assert_eq!(svg.matches(note).count(), 1, "{note:?}");
        assert_eq!(svg.matches("zm1 (reference model, dashed)").count(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn long_titles_shrink_to_fit() {
        let dir = temp_dir("title");
        let tr = synthetic(500, 0.01, 0.5);
        let title = "worst run 17: flex, dzcomp \u{2014} d+ = 0.248878 N m, d- = 0.285938 N m, \
                     plant.I = 1.49845 kg m^2, plant.J = 0.200298 kg m^2, plant.ke = 9.96405 N m/rad";
        let paths =
            case_figure(&dir.join("t"), title, &arm(), &[("run", &tr)], [0.5, 0.5]).unwrap();
        check_files(&paths, title);
        let svg = std::fs::read_to_string(&paths[1]).unwrap();
        // The title is set smaller than a short one.
        let size = |svg: &str, title: &str| {
            svg_texts(svg)
                .into_iter()
                .find(|(_, t)| t == title)
                .unwrap()
                .0
        };
        let short =
            case_figure(&dir.join("s"), "short", &arm(), &[("run", &tr)], [0.5, 0.5]).unwrap();
        let short_svg = std::fs::read_to_string(&short[1]).unwrap();
        let (long, normal) = (size(&svg, title), size(&short_svg, "short"));
        assert!(
            long < 0.9 * normal && long >= 0.5 * normal,
            "{long} vs {normal}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn zoom_figure_writes_png_and_svg() {
        let dir = temp_dir("zoom");
        let tr = synthetic(5000, 0.01, 0.5);
        let paths = zoom_figure(&dir.join("zoom"), "Zoom figure test", &arm(), &tr).unwrap();
        check_files(&paths, "Zoom figure test");
        // Without any sign change (w > 0 throughout), the middle is shown.
        let mut flat = synthetic(100, 0.01, 0.5);
        flat.w.iter_mut().for_each(|w| *w = w.abs() + 0.1);
        let paths = zoom_figure(&dir.join("flat"), "Zoom without crossing", &arm(), &flat).unwrap();
        check_files(&paths, "Zoom without crossing");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn generic_figures_write_png_and_svg() {
        let dir = temp_dir("generic");
        let x: Vec<f64> = (0..200).map(|k| k as f64 * 0.05).collect();
        let y1: Vec<f64> = x.iter().map(|x| x.sin()).collect();
        let y2: Vec<f64> = x.iter().map(|x| 1e-4 * x.cos()).collect();
        let xs = [0.0, 0.5, 1.0, 1.5];
        let ys = [0.1, 0.2, 0.3];
        let sweep = [0.3, 0.2, 0.25, 0.1];
        let series: [(&str, &[f64], &[f64]); 3] = [
            ("sin", &x, &y1),
            ("small cos", &x, &y2),
            ("sweep", &xs, &sweep),
        ];
        let paths = line_plot(
            &dir.join("line"),
            "Line plot test",
            "x [1]",
            "y [1]",
            &series,
        )
        .unwrap();
        check_files(&paths, "Line plot test");
        let svg = std::fs::read_to_string(&paths[1]).unwrap();
        for text in ["sin", "small cos", "sweep"] {
            assert!(has_text(&svg, text), "legend lacks {text:?}");
        }

        // Two series equal to a pixel: the second says so; a third, apart, does not.
        let y3: Vec<f64> = y1.iter().map(|v| v + 1e-9).collect();
        let y4: Vec<f64> = y1.iter().map(|v| v + 0.5).collect();
        let twins: [(&str, &[f64], &[f64]); 3] =
            [("first", &x, &y1), ("second", &x, &y3), ("third", &x, &y4)];
        let paths = line_plot(&dir.join("twins"), "Twins", "x", "y", &twins).unwrap();
        let svg = std::fs::read_to_string(&paths[1]).unwrap();
        assert!(has_text(&svg, "second (equal to first within 1 px)"));
        assert!(has_text(&svg, "third"));
        assert!(has_text(&svg, "first"));
        // A dashed series is a dashed path, the first is solid: the SVG holds dash arrays
        // only if the backend draws dashes as separate segments, so count the segments.
        let polylines = svg.matches("<polyline").count();
        assert!(
            polylines > 3,
            "dashed series are many segments, got {polylines}"
        );

        // The log plot of |y|: ticks as powers of ten, the zeros at the floor.
        let e1: Vec<f64> = x.iter().map(|x| 1e-2 * x.sin()).collect();
        let e2: Vec<f64> = x.iter().map(|x| 1e-5 * x.cos()).collect();
        let zero = vec![0.0; x.len()];
        let errs: [(&str, &[f64], &[f64]); 3] =
            [("big", &x, &e1), ("small", &x, &e2), ("zero", &x, &zero)];
        let paths = log_line_plot(
            &dir.join("log"),
            "Log plot test",
            "t [s]",
            "|e| [rad]",
            &errs,
        )
        .unwrap();
        check_files(&paths, "Log plot test");
        let svg = std::fs::read_to_string(&paths[1]).unwrap();
        for tick in ["1e-2", "1e-5", "1e-10", "1e-18"] {
            assert!(has_text(&svg, tick), "log axis lacks {tick:?}");
        }
        assert!(is_plot_error(log_line_plot(
            &stem_of(&dir),
            "t",
            "x",
            "y",
            &[]
        )));

        let z: Vec<f64> = (0..12)
            .map(|k| if k == 5 { f64::NAN } else { k as f64 })
            .collect();
        let paths = heat_map(
            &dir.join("heat"),
            "Heat map test",
            "a [1]",
            "b [1]",
            &xs,
            &ys,
            &z,
            "RMS error [rad]",
        )
        .unwrap();
        check_files(&paths, "Heat map test");
        // Ticks at the cell centres, labelled with the swept values (not the edges).
        let svg = std::fs::read_to_string(&paths[1]).unwrap();
        for label in ["0", "0.5", "1.5", "0.1", "0.2", "0.3"] {
            assert!(
                has_text(&svg, label),
                "heat map lacks the centre label {label:?}"
            );
        }
        for edge in ["-0.25", "1.75", "0.05", "0.35"] {
            assert!(!has_text(&svg, edge), "heat map labels the edge {edge:?}");
        }

        let values: Vec<f64> = (0..1000)
            .map(|k| ((k * 7919) % 1000) as f64 / 100.0)
            .collect();
        let paths = histogram(
            &dir.join("hist"),
            "Histogram test",
            "value [1]",
            &values,
            25,
        )
        .unwrap();
        check_files(&paths, "Histogram test");
        // The threshold: a legend entry, and the bins reach out to it.
        let paths = histogram_marked(
            &dir.join("hist_marked"),
            "Histogram with threshold",
            "value [1]",
            &values,
            25,
            Some((12.5, "converged within 5 %")),
        )
        .unwrap();
        check_files(&paths, "Histogram with threshold");
        let svg = std::fs::read_to_string(&paths[1]).unwrap();
        assert!(has_text(&svg, "converged within 5 %"));
        assert!(
            has_text(&svg, "12"),
            "the x axis reaches the threshold at 12.5"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn empty_input_is_an_error() {
        let dir = temp_dir("empty");
        let empty = Trajectory::with_capacity(4, 2, 0.01, 0);
        let full = synthetic(100, 0.01, 0.5);
        let stem = dir.join("x");
        assert!(is_plot_error(case_figure(
            &stem,
            "t",
            &arm(),
            &[],
            [0.1, 0.1]
        )));
        assert!(is_plot_error(case_figure(
            &stem,
            "t",
            &arm(),
            &[("e", &empty)],
            [0.1, 0.1]
        )));
        assert!(is_plot_error(case_figure(
            &stem,
            "t",
            &arm(),
            &[("f", &full), ("e", &empty)],
            [0.1, 0.1]
        )));
        assert!(is_plot_error(case_figure(
            &stem,
            "t",
            &arm(),
            &[("d", &Trajectory::default())],
            [0.1, 0.1]
        )));
        assert!(is_plot_error(zoom_figure(&stem, "t", &arm(), &empty)));
        assert!(is_plot_error(zoom_figure(
            &stem,
            "t",
            &arm(),
            &Trajectory::default()
        )));
        assert!(is_plot_error(line_plot(&stem, "t", "x", "y", &[])));
        assert!(is_plot_error(line_plot(
            &stem,
            "t",
            "x",
            "y",
            &[("a", &[], &[])]
        )));
        assert!(is_plot_error(heat_map(
            &stem,
            "t",
            "x",
            "y",
            &[],
            &[],
            &[],
            "z"
        )));
        assert!(is_plot_error(heat_map(
            &stem,
            "t",
            "x",
            "y",
            &[1.0, 2.0],
            &[1.0],
            &[1.0],
            "z"
        )));
        assert!(is_plot_error(heat_map(
            &stem,
            "t",
            "x",
            "y",
            &[2.0, 1.0],
            &[1.0],
            &[1.0, 2.0],
            "z"
        )));
        assert!(is_plot_error(histogram(&stem, "t", "x", &[], 10)));
        assert!(is_plot_error(histogram(&stem, "t", "x", &[1.0], 0)));
        assert!(is_plot_error(histogram(&stem, "t", "x", &[f64::NAN], 10)));
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        std::fs::remove_dir_all(&dir).unwrap();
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
        assert_eq!(runs::first_sign_change(&w, 0), Some(1));
        assert_eq!(runs::first_sign_change(&w, 2), Some(4));
        assert_eq!(runs::first_sign_change(&w, 5), None);
    }
}
