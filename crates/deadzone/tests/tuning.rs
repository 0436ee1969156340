//! The tuning a user does not have to guess (docs/tuning.md): the plant-scaled adaptation rate
//! breaks a stuck joint free within three reversals, and the robustness margin that
//! `analyze` prints is where a sweep of the parameter finds the loop losing stability.

use deadzone::learning::learned;
use deadzone::run::{execute_all, full, RunOptions};
use deadzone::scenario::{Condition, Scenario, TruthSpec};

fn joint() -> Scenario {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/robot_joint.toml"
    );
    Scenario::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The joint's `dzcomp` run: when both widths were learned within 10 % (`None`: not by the
/// end), in reversals of the reference.
fn reversals_to_learn(s: &Scenario) -> Option<usize> {
    let mut s = s.clone();
    s.condition = vec![Condition::Dzcomp];
    let out = execute_all(&s.runs().unwrap(), &full, &RunOptions::default()).unwrap();
    let o = &out[0];
    assert!(o.failure.is_none(), "{:?}", o.failure);
    learned(&o.trajectory, o.spec.d(), 0.1, s.reference.period).map(|l| l.reversals)
}

/// The joint: `α = 5.6e3`, widths 0.6/0.4 V. With the recipe's `λ = 1` it is still
/// stuck at the end of 24 s (the widths grow by 0.04 V a half period); the default scales
/// `λ` to the cap `2p = 10` and learns both within 3 reversals.
#[test]
fn the_default_rate_breaks_a_stuck_joint_free_within_three_reversals() {
    let s = joint();
    assert_eq!(s.design.lambda, None);
    let t = &s.tunings().unwrap()[0];
    assert!(t.rate.auto);
    assert_eq!(t.rate.lambda, 10.0);
    assert!(
        (t.rate.lambda_b - 11.7267).abs() < 1e-3,
        "{}",
        t.rate.lambda_b
    );
    let n = reversals_to_learn(&s).expect("learned");
    assert!(n <= 3, "{n} reversals");
    let mut recipe = s.clone();
    recipe.design.lambda = Some(1.0);
    assert_eq!(reversals_to_learn(&recipe), None);
}

/// The joint's robustness margin on `R` (0.72 % below; none above) and the loop at rest with
/// a small initial error, swept across it: decaying at half the margin (slowly: the pole that crosses is near the axis), growing at twice
/// it, and decaying (slowly) at +50 %.
#[test]
fn the_margin_is_where_a_sweep_loses_stability() {
    let s = joint();
    let t = &s.tunings().unwrap()[0];
    let margins = t.margins.as_ref().unwrap();
    let r = margins.iter().find(|m| m.name == "R").unwrap();
    let below = r.below.unwrap();
    assert!((below - 0.0072).abs() < 2e-4, "{below}");
    assert_eq!(r.above, None);
    assert_eq!(r.margin(), Some(below));
    // At rest: no reference, the link 0.01 rad off, 3 s without deadzone.
    let growth = |rel: f64| {
        let mut s = s.clone();
        s.condition = vec![Condition::Nodz];
        s.reference.amplitude = deadzone::scenario::Amplitude::OfOutput(0.0);
        s.x0 = Some(vec![0.01, 0.0, 0.0]);
        s.horizon = 3.0;
        let mut truth = TruthSpec::default();
        truth.rel.insert("R".into(), rel);
        s.truth = Some(truth);
        let out = execute_all(&s.runs().unwrap(), &full, &RunOptions::default()).unwrap();
        let e = &out[0].trajectory;
        let last = e.y.last().unwrap().abs();
        (out[0].failure.is_some(), last / 0.01)
    };
    // Half the margin leaves the slowest pole near the axis: a slow decay, but a decay.
    let (stopped, g) = growth(-0.5 * below);
    assert!(!stopped && g < 0.8, "{g}");
    let (stopped, g) = growth(-2.0 * below);
    assert!(stopped || g > 10.0, "{g}");
    // More resistance over-damps the electrical pole, `s³ + (F₂ + ΔR/L_a) s² + F₁ s + F₀`
    // with `ΔR/L_a = 1000`: stable, with a slow lightly damped pair, so a slow decay.
    let (stopped, g) = growth(0.5);
    assert!(!stopped && g < 0.8, "{g}");
}
