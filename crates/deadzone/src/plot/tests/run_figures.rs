//! The figures of runs: `case_figure`, `zoom_figure`, long titles.

use super::*;

#[test]
fn case_figure_writes_png_and_svg() {
    let dir = temp_dir("case");
    let nodz = synthetic(3000, 1e-3, 0.0);
    let dz = synthetic(3000, 0.2, 0.5);
    let comp = synthetic(3000, 0.01, 0.5);
    let runs = [
        run("no deadzone", "nodz", &nodz, false),
        run("deadzone", "dz", &dz, false),
        run(
            "deadzone + adaptive fuzzy compensator",
            "dzcomp",
            &comp,
            true,
        ),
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
        // The error panel's label fits it; the error's definition is its legend.
        "e [rad]",
        "e = y - zm1",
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

/// Every run that estimates the widths has its estimates in the width panel, each named, not
/// only the last run's (the paper's method beside the robust mode).
#[test]
fn every_estimating_run_has_its_widths_drawn() {
    let dir = temp_dir("widths");
    let dz = synthetic(3000, 0.2, 0.5);
    let comp = synthetic(3000, 0.01, 0.5);
    let robust = synthetic(3000, 0.02, 0.4);
    let runs = [
        run("deadzone", "dz", &dz, false),
        run(
            "deadzone + adaptive fuzzy compensator",
            "dzcomp",
            &comp,
            true,
        ),
        run("deadzone + robust mode", "robust", &robust, true),
    ];
    let paths = case_figure(
        &dir.join("w"),
        "two estimators",
        &arm(),
        &runs,
        [0.55, 0.45],
    )
    .unwrap();
    let svg = std::fs::read_to_string(&paths[1]).unwrap();
    for text in [
        "width estimates of dzcomp, robust",
        "d+ (dzcomp)",
        "d- (dzcomp)",
        "d+ (robust)",
        "d- (robust)",
        "true widths",
    ] {
        assert!(svg.contains(text), "SVG lacks {text:?}");
    }
    assert!(!svg.contains("d+ (dz)"), "a run without estimates drawn");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn long_titles_shrink_to_fit() {
    let dir = temp_dir("title");
    let tr = synthetic(500, 0.01, 0.5);
    let title = "worst run 17: flex, dzcomp \u{2014} d+ = 0.248878 N m, d- = 0.285938 N m, \
                 plant.I = 1.49845 kg m^2, plant.J = 0.200298 kg m^2, plant.ke = 9.96405 N m/rad";
    let paths = case_figure(
        &dir.join("t"),
        title,
        &arm(),
        &[run("run", "run", &tr, true)],
        [0.5, 0.5],
    )
    .unwrap();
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
    let short = case_figure(
        &dir.join("s"),
        "short",
        &arm(),
        &[run("run", "run", &tr, true)],
        [0.5, 0.5],
    )
    .unwrap();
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
    let paths = zoom_figure(
        &dir.join("zoom"),
        "Zoom figure test",
        &arm(),
        &[run("r", "r", &tr, true)],
    )
    .unwrap();
    check_files(&paths, "Zoom figure test");
    // Two runs that estimate the widths: a panel each, captioned; a third that does not
    // estimate them is not drawn.
    let other = synthetic(5000, 0.02, 0.4);
    let runs = [
        run("deadzone", "dz", &tr, false),
        run("deadzone + adaptive fuzzy compensator", "dzcomp", &tr, true),
        run("deadzone + robust mode", "robust", &other, true),
    ];
    let paths = zoom_figure(&dir.join("zoom2"), "Two zooms", &arm(), &runs).unwrap();
    let svg = std::fs::read_to_string(&paths[1]).unwrap();
    assert!(
        svg.contains("(a) deadzone + adaptive fuzzy compensator"),
        "{svg}"
    );
    assert!(svg.contains("(b) deadzone + robust mode"));
    assert!(!svg.contains("(c) "));
    // Without any sign change (w > 0 throughout), the middle is shown.
    let mut flat = synthetic(100, 0.01, 0.5);
    flat.w.iter_mut().for_each(|w| *w = w.abs() + 0.1);
    let paths = zoom_figure(
        &dir.join("flat"),
        "Zoom without crossing",
        &arm(),
        &[run("f", "f", &flat, true)],
    )
    .unwrap();
    check_files(&paths, "Zoom without crossing");
    std::fs::remove_dir_all(&dir).unwrap();
}
