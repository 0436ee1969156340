//! The generic figures of studies and their refusals.

use super::*;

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
        &[run("e", "e", &empty, true)],
        [0.1, 0.1]
    )));
    assert!(is_plot_error(case_figure(
        &stem,
        "t",
        &arm(),
        &[run("f", "f", &full, true), run("e", "e", &empty, true)],
        [0.1, 0.1]
    )));
    assert!(is_plot_error(case_figure(
        &stem,
        "t",
        &arm(),
        &[run("d", "d", &Trajectory::default(), true)],
        [0.1, 0.1]
    )));
    assert!(is_plot_error(zoom_figure(
        &stem,
        "t",
        &arm(),
        &[run("e", "e", &empty, true)]
    )));
    assert!(is_plot_error(zoom_figure(&stem, "t", &arm(), &[])));
    assert!(is_plot_error(zoom_figure(
        &stem,
        "t",
        &arm(),
        &[run("d", "d", &Trajectory::default(), true)]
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

/// A sweep's heat map hides nothing: a failed cell is grey and said so, not a colour of the
/// scale, and metrics spanning decades are coloured by their logarithm (issue 31.5).
#[test]
fn heat_maps_mark_failed_cells_and_span_decades() {
    let dir = temp_dir("heat31");
    let (xs, ys) = ([1.0, 2.0, 3.0], [0.1, 0.2]);
    // Five results from 1e-5 to 5e-2, and a failed run.
    let z = [1e-5, 3e-4, 2e-3, f64::NAN, 1e-2, 5e-2];
    let paths = heat_map(
        &dir.join("h"),
        "decades",
        "a",
        "b",
        &xs,
        &ys,
        &z,
        "RMS [rad]",
    )
    .unwrap();
    let svg = std::fs::read_to_string(&paths[1]).unwrap();
    assert!(
        has_text(&svg, "RMS [rad], log scale (grey: a failed run)"),
        "{svg}"
    );
    // The colour bar is labelled with the values, not their logarithms.
    assert!(
        has_text(&svg, "1e-4") || has_text(&svg, "0.0001"),
        "no decade on the bar"
    );
    // Within two decades: a linear scale, and no grey cell named.
    let z = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    let paths = heat_map(
        &dir.join("l"),
        "linear",
        "a",
        "b",
        &xs,
        &ys,
        &z,
        "RMS [rad]",
    )
    .unwrap();
    let svg = std::fs::read_to_string(&paths[1]).unwrap();
    assert!(has_text(&svg, "RMS [rad]") && !svg.contains("log scale") && !svg.contains("grey"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Equal values: a histogram around the value with a scale, its title saying so.
#[test]
fn a_histogram_of_equal_values_says_so() {
    let dir = temp_dir("hist31");
    let values = vec![2.5e-5; 200];
    let paths = histogram(&dir.join("h"), "widths", "error", &values, 30).unwrap();
    let svg = std::fs::read_to_string(&paths[1]).unwrap();
    assert!(has_text(&svg, "widths (all 200 values 2.5e-5)"), "{svg}");
    std::fs::remove_dir_all(&dir).unwrap();
}
