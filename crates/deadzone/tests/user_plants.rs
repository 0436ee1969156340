//! A user's own plant gets a product of its own: the tracking error is the output's
//! `e = h(x) − z_m1` (not the first state's), names and units come from the scenario, the
//! relative degree is checked on a neighbourhood of `x0`, the analysis verdict binds, and a
//! run stops when `α` changes sign. Each test here failed before these were built.

use deadzone::analysis::Verdict;
use deadzone::recording::Recording;
use deadzone::run::{self, execute, execute_all, RunOptions, RunOutcome};
use deadzone::scenario::{Condition, Scenario, ScenarioError};
use deadzone::sim::Failure;

fn load(name: &str) -> Scenario {
    let path = format!("{}/../../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scenario::from_toml(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

fn run(s: &Scenario) -> Vec<RunOutcome> {
    execute_all(&s.runs().unwrap(), &run::full, &RunOptions::default()).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

/// The DC motor with its two states swapped (`[omega, theta]`, same `h = theta`) is the same
/// plant: the same metrics to rounding. The first-state error gave RMS 0.9666 here instead of
/// 4.431e-5.
#[test]
fn a_state_permutation_gives_the_same_metrics() {
    let plain = load("dc_motor");
    let mut swapped = plain.clone();
    let m = swapped.model.as_mut().unwrap();
    m.states = Some(vec!["omega".into(), "theta".into()]);
    m.f.reverse();
    match &mut m.g {
        deadzone::plant::model::InputField::One(g) => g.reverse(),
        other => panic!("dc_motor has one input, got {other:?}"),
    }
    for v in [&mut swapped.analysis.lo, &mut swapped.analysis.hi] {
        v.as_mut().unwrap().reverse();
    }
    for (a, b) in run(&plain).iter().zip(&run(&swapped)) {
        assert!(a.failure.is_none() && b.failure.is_none());
        let (p, q) = (&a.metrics, &b.metrics);
        for (x, y) in [
            (p.rms, q.rms),
            (p.rms_last20, q.rms_last20),
            (p.max_abs, q.max_abs),
            (p.iae, q.iae),
            (p.final_dhat_plus, q.final_dhat_plus),
            (p.final_dhat_minus, q.final_dhat_minus),
        ] {
            assert!(rel(x, y) < 1e-9, "{}: {x} vs {y}", a.spec.stem());
        }
    }
}

/// The two-tank plant's output is the lower level, its second state. Its metrics are those of
/// `y − z_m1`, computed from the recorded `y`; the first state's error (1.566e-2 for every
/// condition) is not what is reported.
#[test]
fn metrics_are_of_the_output_not_the_first_state() {
    let out = run(&load("two_tank"));
    for o in &out {
        assert!(o.failure.is_none(), "{}: {:?}", o.spec.stem(), o.failure);
        let t = &o.trajectory;
        assert_eq!(t.y, t.x[1], "y = h(x) = h2");
        let n = t.len() as f64;
        let rms =
            (t.y.iter()
                .zip(&t.zm1)
                .map(|(y, z)| (y - z).powi(2))
                .sum::<f64>()
                / n)
                .sqrt();
        assert_eq!(o.metrics.rms, rms);
        let first = (t.x[0]
            .iter()
            .zip(&t.zm1)
            .map(|(x, z)| (x - z).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        assert!(rel(first, rms) > 0.5, "the first state's error differs");
    }
    let by = |c| out.iter().find(|o| o.spec.condition == c).unwrap();
    let (nodz, dz, comp) = (
        by(Condition::Nodz).metrics,
        by(Condition::Dz).metrics,
        by(Condition::Dzcomp).metrics,
    );
    assert!(nodz.rms < 1e-6, "{nodz:?}");
    assert!(dz.rms_last20 > 1e-3, "{dz:?}");
    assert!(comp.rms_last20 < 1e-7, "{comp:?}");
    assert!(rel(comp.final_dhat_plus, 1.0) < 1e-3, "{comp:?}");
}

/// Names and units come from `[model]` and `[model.units]`: the JSON report carries them and
/// a failure names the state.
#[test]
fn names_and_units_come_from_the_scenario() {
    let s = load("two_tank");
    let spec = &s.runs().unwrap()[0];
    let sig = &spec.signals;
    assert_eq!(sig.output.label(), "level [m]");
    assert_eq!(sig.input.label(), "pump [V]");
    assert_eq!(sig.states[0].label(), "h1 [m]");
    let json = serde_json::to_string(spec).unwrap();
    assert!(
        json.contains(r#""output":{"name":"level","unit":"m"}"#),
        "{json}"
    );

    // A bound the upper level crosses: the failure names h1, in metres.
    let mut tight = s.clone();
    tight.condition = vec![Condition::Nodz];
    tight.sim.state_bound = 0.21;
    let o = execute(
        &tight.runs().unwrap()[0],
        Recording::default(),
        &RunOptions::default(),
    )
    .unwrap();
    let e = o.failure.expect("the bound stops the run");
    let words = e.describe(&o.spec.signals);
    assert!(words.contains("|h1| = "), "{words}");
    assert!(words.contains("h1 = 0.21"), "{words}");
    assert!(words.contains(" m, h2 = "), "{words}");

    // Units must match the states; the output cannot take a state's name.
    let bad = |edit: &dyn Fn(&mut Scenario)| {
        let mut b = s.clone();
        edit(&mut b);
        b.runs().unwrap_err().to_string()
    };
    let e = bad(&|b| {
        b.model
            .as_mut()
            .unwrap()
            .units
            .states
            .pop()
            .map(drop)
            .unwrap()
    });
    assert!(
        e.starts_with("model.units.states: needs one unit per state (2), got 1"),
        "{e}"
    );
    let e = bad(&|b| b.model.as_mut().unwrap().output = Some("h1".into()));
    assert!(
        e.starts_with("model.output: \"h1\" is the name of a state"),
        "{e}"
    );
}

/// A plant without units gets no invented ones.
#[test]
fn no_units_are_invented() {
    let spec = &load("dc_motor").runs().unwrap()[0];
    assert_eq!(spec.signals.output.label(), "y (no unit given)");
    assert_eq!(spec.signals.states[0].label(), "theta (no unit given)");
}

const POINT_ONLY: &str = r#"
name = "point_only"
x0 = [0.0, 0.0]
[model]
f = ["x2", "-x1 - x2"]
g = ["x1", "1"]
h = "x1"
[analysis]
samples = 0
"#;

/// `L_g h = x1` vanishes at `x0 = 0` and nowhere near it: the relative degree is 1
/// arbitrarily close to `x0`, so it is not defined there. It was reported as 2 ("applies:
/// full") and the run diverged at t = 15.673 s.
#[test]
fn a_relative_degree_that_holds_at_one_point_is_not_defined() {
    let s = Scenario::from_toml(POINT_ONLY).unwrap();
    let a = s.analyze().unwrap().remove(0).1;
    assert_eq!(a.rho, None);
    let Verdict::NotApplicable(why) = &a.verdict else {
        panic!("{:?}", a.verdict)
    };
    assert!(
        why.contains("not defined at x0") && why.contains("L_g L_f^0 h vanishes there"),
        "{why}"
    );
    let e = s.runs().unwrap_err().to_string();
    assert!(e.contains("not defined at x0"), "{e}");
    assert!(matches!(
        s.check_applicable(),
        Err(ScenarioError::NotApplicable { .. })
    ));
}

const BALL_AND_BEAM: &str = r#"
name = "ball_beam"
horizon = 10.0
x0 = [0.0, 0.0, 0.0, 0.0]
condition = "nodz"
[model]
name = "ball_beam"
states = ["r", "rd", "th", "thd"]
f = ["rd", "B*(r*thd^2 - G*sin(th))", "thd", "0"]
g = ["0", "0", "0", "1"]
h = "r"
[model.params]
B = 0.7143
G = 9.81
[reference]
period = 2.0
a = 1.0
[analysis]
samples = 0
"#;

/// The ball and beam: `L_g L_f² h = 2B r θ̇` vanishes at the origin only, so the relative
/// degree is 3 at points arbitrarily close and not defined there (it was reported as 4).
#[test]
fn ball_and_beam_relative_degree_is_not_defined_at_the_origin() {
    let s = Scenario::from_toml(BALL_AND_BEAM).unwrap();
    let a = s.analyze().unwrap().remove(0).1;
    let Verdict::NotApplicable(why) = &a.verdict else {
        panic!("{:?}", a.verdict)
    };
    assert!(why.contains("L_g L_f^2 h vanishes there"), "{why}");
    assert!(s.runs().is_err());
}

/// Accepted anyway at its point degree 4, the ball-and-beam run drives `α` through zero: the
/// run stops at the first sign change (it used to end "ok" after 20-33 crossings, |w| up to
/// 1422).
#[test]
fn a_run_stops_when_alpha_changes_sign() {
    let mut s = Scenario::from_toml(BALL_AND_BEAM).unwrap();
    s.analysis.accept_not_applicable = true;
    let spec = &s.runs().unwrap()[0];
    assert_eq!(spec.rho(), 4);
    let o = execute(spec, Recording::default(), &RunOptions::default()).unwrap();
    let e = o.failure.expect("alpha changes sign");
    assert!(
        matches!(e.failure, Failure::AlphaSignChange { alpha, alpha0 } if alpha * alpha0 <= 0.0),
        "{e}"
    );
    assert!(e.t > 0.0 && e.t < 10.0);
    assert_eq!(
        o.trajectory.len(),
        e.step,
        "the rows before the stop are kept"
    );
    let words = e.describe(&o.spec.signals);
    assert!(
        words.contains("alpha changed sign") && words.contains("r = "),
        "{words}"
    );
}

/// `|α|` falling below the configured share of `|α(x0)|` stops a run too; 0 disarms that
/// part of the guard (the sign test stays).
#[test]
fn a_run_stops_when_alpha_becomes_small() {
    // Two tanks: α ∝ 1/√h1 shrinks as the upper tank fills. A ratio just under 1 trips it.
    let mut s = load("two_tank");
    s.condition = vec![Condition::Nodz];
    s.design.alpha_ratio_min = 0.999;
    let o = execute(
        &s.runs().unwrap()[0],
        Recording::default(),
        &RunOptions::default(),
    )
    .unwrap();
    let e = o.failure.expect("alpha shrinks");
    assert!(matches!(e.failure, Failure::AlphaSmall { .. }), "{e}");
    s.design.alpha_ratio_min = 1.0;
    assert!(s
        .runs()
        .unwrap_err()
        .to_string()
        .starts_with("design.alpha_ratio_min: must be in [0, 1)"));
}

/// A plant the method does not apply to is refused by every command unless the scenario
/// accepts it explicitly: the cart-pole's file does.
#[test]
fn the_verdict_binds_unless_accepted() {
    let mut s = load("cartpole");
    assert!(s.analysis.accept_not_applicable);
    let warnings = s.check_applicable().unwrap();
    assert!(
        warnings[0].contains("zero dynamics are unstable"),
        "{warnings:?}"
    );
    s.analysis.accept_not_applicable = false;
    let e = s.check_applicable().unwrap_err().to_string();
    assert!(
        e.starts_with("the method does not apply to cartpole: the zero dynamics are unstable"),
        "{e}"
    );
    for name in [
        "main",
        "dc_motor",
        "dc_motor_inductance",
        "maglev",
        "two_tank",
        "arm_text",
    ] {
        assert_eq!(
            load(name).check_applicable().unwrap(),
            Vec::<String>::new(),
            "{name}"
        );
    }
}

/// The maglev's states are `y, yd, i`: its CSV header names every column once (the default
/// output name gives way to the state `y`); a state named like another column is refused.
#[test]
fn csv_columns_are_unique_whatever_the_states_are_called() {
    for name in ["maglev", "two_tank", "dc_motor", "main"] {
        for spec in load(name).runs().unwrap() {
            let h = deadzone::output::csv::header(&spec.signals);
            let cols: Vec<&str> = h.split(',').collect();
            let mut unique = cols.clone();
            unique.sort();
            unique.dedup();
            assert_eq!(unique.len(), cols.len(), "{name}: {h}");
        }
    }
    let spec = &load("maglev").runs().unwrap()[0];
    assert_eq!(
        deadzone::output::csv::header(&spec.signals),
        "t,y,yd,i,output,zm1,w,v,u,dhat_plus,dhat_minus"
    );
    let clash = "name = \"clash\"\nhorizon = 1.0\ncondition = \"nodz\"\n[model]\nname = \"clash\"\nstates = [\"t\", \"w\"]\nf = [\"w\", \"-t\"]\ng = [\"0\", \"1\"]\nh = \"t\"\n";
    let e = Scenario::from_toml(clash)
        .unwrap()
        .runs()
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("model.states[0]: \"t\" names another column of the run's files"),
        "{e}"
    );
    let mut s = load("two_tank");
    s.model.as_mut().unwrap().output = Some("zm1".into());
    let e = s.runs().unwrap_err().to_string();
    assert!(
        e.starts_with("model.output: \"zm1\" names another signal"),
        "{e}"
    );
}
