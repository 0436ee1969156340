//! The plants under `examples/`: each file is analysed (verdict), run in closed loop with the
//! deadzone compensator, and compared where an independent answer exists. Bad plant files
//! get one clear error each.

use deadzone::analysis::Verdict;
use deadzone::run::{self, execute_all, RunOptions, RunOutcome};
use deadzone::scenario::{Condition, Scenario};

fn load(name: &str) -> Scenario {
    let path = format!("{}/../../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scenario::from_toml(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

fn run(s: &Scenario) -> Vec<RunOutcome> {
    let out = execute_all(&s.runs().unwrap(), &run::full, &RunOptions::default()).unwrap();
    for o in &out {
        assert!(o.failure.is_none(), "{}: {:?}", o.spec.stem(), o.failure);
    }
    out
}

fn by(out: &[RunOutcome], c: Condition) -> &RunOutcome {
    out.iter().find(|o| o.spec.condition == c).unwrap()
}

/// The compensator removes the deadzone's error: the last 20 % are back within a factor of
/// `slack` of the no-deadzone run, and the excited widths are learned to `tol`.
fn compensates(out: &[RunOutcome], slack: f64, learned: [Option<f64>; 2], tol: f64) {
    let (nodz, dz, comp) = (
        &by(out, Condition::Nodz).metrics,
        &by(out, Condition::Dz).metrics,
        &by(out, Condition::Dzcomp).metrics,
    );
    assert!(
        comp.rms_last20 < slack * nodz.rms_last20.max(1e-12),
        "{comp:?} vs {nodz:?}"
    );
    assert!(comp.rms_last20 < dz.rms_last20 / 10.0);
    for (est, truth) in [comp.final_dhat_plus, comp.final_dhat_minus]
        .iter()
        .zip(learned)
    {
        if let Some(d) = truth {
            assert!((est - d).abs() < tol * d, "estimate {est} vs width {d}");
        }
    }
}

fn verdict(s: &Scenario) -> Verdict {
    s.analyze().unwrap().remove(0).1.verdict
}

#[test]
fn arm_as_text_equals_the_built_in_arm() {
    let text = run(&load("arm_text"));
    let mut builtin = Scenario::main();
    builtin.case = vec![deadzone::scenario::Case::Flexdamp];
    let hand = run(&builtin);
    for (t, h) in text.iter().zip(&hand) {
        let (a, b) = (&t.metrics, &h.metrics);
        for (x, y) in [
            (a.rms, b.rms),
            (a.max_abs, b.max_abs),
            (a.final_dhat_plus, b.final_dhat_plus),
            (a.final_dhat_minus, b.final_dhat_minus),
        ] {
            assert!((x - y).abs() <= 1e-8 * y.abs(), "{x} vs {y}");
        }
    }
    assert_eq!(verdict(&load("arm_text")), Verdict::PartialStable);
}

#[test]
fn dc_motor() {
    let s = load("dc_motor");
    assert_eq!(verdict(&s), Verdict::Full);
    compensates(&run(&s), 3.0, [Some(0.5), Some(0.4)], 0.02);
}

#[test]
fn dc_motor_with_inductance() {
    let s = load("dc_motor_inductance");
    assert_eq!(verdict(&s), Verdict::Full);
    compensates(&run(&s), 3.0, [Some(0.5), Some(0.4)], 0.02);
}

#[test]
fn maglev() {
    let s = load("maglev");
    let a = s.analyze().unwrap().remove(0).1;
    assert_eq!(a.verdict, Verdict::Full);
    assert!(a.alpha < 0.0, "alpha = -2ki/(mLy^2) < 0");
    // Along the closed-loop trajectory the ball stays near 10 mm: alpha stays near alpha(x0).
    let along = s.analyze_along_trajectory().unwrap().remove(0).1;
    assert_eq!(
        along.region.rho_counts.get(&3).copied(),
        Some(along.region.samples)
    );
    let (lo, hi) = along.region.alpha_range;
    assert!(
        lo > 1.5 * a.alpha && hi < 0.5 * a.alpha,
        "{lo} {hi} vs {}",
        a.alpha
    );
    // The current never reverses: only d_plus is excited.
    compensates(&run(&s), 3.0, [Some(0.1), None], 0.02);
}

#[test]
fn cartpole_has_unstable_zero_dynamics() {
    let s = load("cartpole");
    let a = s.analyze().unwrap().remove(0).1;
    assert!(
        matches!(a.verdict, Verdict::NotApplicable(ref why) if why.contains("zero dynamics are unstable"))
    );
    let g_over_l: f64 = 9.81 / 0.5;
    let mut re: Vec<f64> = a.zero_dynamics.iter().map(|z| z.re).collect();
    re.sort_by(f64::total_cmp);
    assert!((re[0] + g_over_l.sqrt()).abs() < 1e-9 && (re[1] - g_over_l.sqrt()).abs() < 1e-9);
    // In closed loop the cart tracks while the pole falls.
    let mut s = s;
    s.condition = vec![Condition::Nodz];
    let out = run(&s);
    let traj = &out[0].trajectory;
    assert!(out[0].metrics.max_abs < 1e-3);
    assert!(traj.x[2].iter().any(|th| th.abs() > 1.0));
}

fn error_of(text: &str) -> String {
    match Scenario::from_toml(text).and_then(|s| s.runs()) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

const GOOD: &str = r#"
[model]
f = ["x2", "-sin(x1) - c*x2"]
g = ["0", "1"]
h = "x1"
[model.params]
c = 0.5
"#;

#[test]
fn a_good_model_runs() {
    let s = Scenario::from_toml(GOOD).unwrap();
    assert_eq!(s.runs().unwrap()[0].rho(), 2);
}

/// Non-differentiable points inside the analysed region are said, not silently differentiated.
#[test]
fn nonsmooth_points_in_the_region_are_reported() {
    let s = Scenario::from_toml(&format!(
        "x0 = [0.5, 0.0]\n{}",
        GOOD.replace("-sin(x1) - c*x2", "-abs(x1) - c*x2")
    ))
    .unwrap();
    let a = s.analyze().unwrap().remove(0).1;
    let (count, examples) = &a.region.nonsmooth;
    assert!(
        *count > 0 && examples[0].contains("model.f[1]") && examples[0].contains("abs"),
        "{examples:?}"
    );
    assert!(a.to_string().contains("not differentiable at"));
}

#[test]
fn bad_plant_files_get_one_clear_error() {
    let e = error_of(&GOOD.replace("-sin(x1) - c*x2", "-sin(x1 - c*x2"));
    assert!(
        e.starts_with("model.f[1]: column") && e.contains("expected"),
        "{e}"
    );
    let e = error_of(&GOOD.replace(r#"g = ["0", "1"]"#, r#"g = ["1"]"#));
    assert!(e.starts_with("model.g: needs 2 entries"), "{e}");
    let e = error_of(&GOOD.replace("c*x2", "d*x2"));
    assert!(
        e.contains("model.f[1]") && e.contains("unknown symbol 'd'"),
        "{e}"
    );
    // The input never reaches the output: g enters x2, h = x3 is driven by x3 only.
    let e = error_of(
        r#"
[model]
f = ["x2", "-x1", "-x3"]
g = ["0", "1", "0"]
h = "x3"
"#,
    );
    assert!(e.contains("relative degree is not defined"), "{e}");
    let e = error_of(&GOOD.replace("-sin(x1) - c*x2", "-abs(x1)"));
    assert!(e.contains("model.f[1]") && e.contains("abs"), "{e}");
    let e = error_of(&format!("x0 = [0.0]\n{GOOD}"));
    assert!(e.starts_with("x0: the model has 2 states"), "{e}");
    let e = error_of(&format!("case = \"flex\"\n{GOOD}"));
    assert!(e.starts_with("case:"), "{e}");
}
