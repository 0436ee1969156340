//! The robust mode and its baselines as scenario conditions (docs/robust.md, issue 11): they
//! run on the arm and on text plants, beat or match the paper's method where they should,
//! and every field of `[robust]` and `[pid]` is checked with an error that names it.

use deadzone::recording::Recording;
use deadzone::run::{execute, RunOptions, RunOutcome};
use deadzone::scenario::{Condition, Scenario};

fn scenario(extra: &str) -> Scenario {
    Scenario::from_toml(extra).unwrap()
}

fn run_all(s: &Scenario) -> Vec<RunOutcome> {
    s.runs()
        .unwrap()
        .iter()
        .map(|spec| execute(spec, Recording::default(), &RunOptions::default()).unwrap())
        .collect()
}

fn outcome<'a>(runs: &'a [RunOutcome], case: &str, c: Condition) -> &'a RunOutcome {
    runs.iter()
        .find(|o| o.spec.case() == case && o.spec.condition == c)
        .unwrap()
}

/// With the nominal model (no model error) and the canonical widths, the robust mode is no
/// worse than the paper's method on `main` (docs/robust.md, section 4: 74x and 35x better
/// in the prototype), identifies both widths, and the paper's rows are the acceptance
/// table's (its arithmetic is untouched).
#[test]
fn robust_mode_is_no_worse_than_the_paper_on_main() {
    let s = scenario("condition = [\"dzcomp\", \"robust\"]");
    let runs = run_all(&s);
    for case in ["flex", "flexdamp"] {
        let paper = outcome(&runs, case, Condition::Dzcomp);
        let robust = outcome(&runs, case, Condition::Robust);
        assert!(robust.failure.is_none(), "{:?}", robust.failure);
        let (p, r) = (&paper.metrics, &robust.metrics);
        assert!(
            r.rms_last20 <= p.rms_last20,
            "{case}: robust {:e} against the paper's {:e}",
            r.rms_last20,
            p.rms_last20
        );
        for (got, want) in [(r.final_dhat_plus, 0.2), (r.final_dhat_minus, 0.2)] {
            assert!((got - want).abs() < 0.02, "{case}: d̂ = {got}");
        }
    }
    let want = [("flex", 3.610e-5), ("flexdamp", 1.154e-6)];
    for (case, last20) in want {
        let m = &outcome(&runs, case, Condition::Dzcomp).metrics;
        assert!(
            (m.rms_last20 / last20 - 1.0).abs() < 1e-3,
            "{case}: {:e}",
            m.rms_last20
        );
    }
}

/// The baselines run stably on both arm cases with the nominal model and the deadzone:
/// PID with the fixed nominal inverse, ADRC without any inverse (its d̂ is 0 throughout).
#[test]
fn baselines_are_stable_on_both_arm_cases() {
    let s = scenario("condition = [\"pid\", \"adrc\"]\nhorizon = 36.0");
    let runs = run_all(&s);
    for case in ["flex", "flexdamp"] {
        let pid = outcome(&runs, case, Condition::Pid);
        let adrc = outcome(&runs, case, Condition::Adrc);
        for o in [pid, adrc] {
            assert!(
                o.failure.is_none(),
                "{case} {}: {:?}",
                o.spec.condition,
                o.failure
            );
            assert!(
                o.metrics.max_abs < 0.05,
                "{case} {}: {:e}",
                o.spec.condition,
                o.metrics.max_abs
            );
        }
        assert_eq!(pid.metrics.final_dhat_plus, 0.2);
        assert_eq!(adrc.metrics.final_dhat_plus, 0.0);
        // The CSV's w and v: the PID's fixed inverse adds ±0.2, ADRC has v = w.
        let t = &adrc.trajectory;
        assert!(t.w.iter().zip(&t.v).all(|(w, v)| w == v));
        let t = &pid.trajectory;
        assert!(t
            .w
            .iter()
            .zip(&t.v)
            .all(|(w, v)| ((v - w).abs() - 0.2).abs() < 1e-12));
    }
}

/// A text plant: the arm written as text runs the robust mode through the engine's
/// regressor (R7) and identifies the widths as the built-in arm does.
#[test]
fn robust_mode_runs_on_a_text_plant() {
    let path = format!(
        "{}/../../examples/arm_text.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(path).unwrap();
    let mut s = Scenario::from_toml(&text).unwrap();
    s.condition = vec![Condition::Robust];
    s.horizon = 18.0;
    let text_run = &run_all(&s)[0];
    let builtin = &run_all(&scenario(
        "case = \"flexdamp\"\ncondition = \"robust\"\nhorizon = 18.0",
    ))[0];
    for o in [text_run, builtin] {
        assert!(o.failure.is_none(), "{:?}", o.failure);
        let m = &o.metrics;
        for d in [m.final_dhat_plus, m.final_dhat_minus] {
            assert!((d - 0.2).abs() < 0.01, "{}: d̂ = {d}", o.spec.case());
        }
    }
    let (a, b) = (text_run.metrics.rms, builtin.metrics.rms);
    assert!((a / b - 1.0).abs() < 0.05, "text {a:e}, built-in {b:e}");
}

fn error_of(text: &str) -> String {
    match Scenario::from_toml(text) {
        Err(e) => e.to_string(),
        Ok(s) => s
            .runs()
            .map(|_| String::new())
            .unwrap_or_else(|e| e.to_string()),
    }
}

#[test]
fn every_field_is_checked_and_named() {
    let base = "condition = [\"robust\"]\n";
    for (table, want) in [
        ("[robust]\nomega_o = -1.0", "robust.omega_o"),
        ("[robust]\nomega_o = 600.0", "omega_o*sim.ts = 0.6 > 0.5"),
        ("[robust]\nk_i = -1.0", "robust.k_i"),
        ("[robust]\nk_i = 2000.0", "robust.k_i: 2000 makes"),
        ("[robust]\nd_max = [0.5, -0.1]", "robust.d_max[1]"),
        ("[robust]\nmargin = -0.1", "robust.margin"),
        ("[robust]\nprior = 0.0", "robust.prior"),
        ("[robust]\nprior_d = nan", "robust.prior_d"),
        ("[robust]\nparams = [\"J\", \"q\"]", "robust.params"),
        ("[robust]\nomega = 3.0", "omega"),
        ("[pid]\np = 0.0", "pid.p"),
    ] {
        let e = error_of(&format!("{base}{table}"));
        assert!(e.contains(want), "{table}: {e}");
    }
    // A table is checked even when no condition uses it.
    assert!(error_of("[robust]\nk_i = -1.0").contains("robust.k_i"));
    // The default bandwidth keeps ω_o T_s at 0.25 where 50 p would exceed it (p = 12 at
    // T_s = 1 ms: 600 rad/s, 0.6), so a fast design resolves with ω_o = 250.
    let s = scenario("condition = [\"robust\"]\n[design]\np = 12.0");
    let r = s.runs().unwrap()[0].design.robust.clone().unwrap();
    assert_eq!(r.omega_o, 250.0);
    // Valid tables resolve.
    assert_eq!(
        error_of("condition = [\"robust\", \"pid\"]\n[robust]\nk_i = 100.0\n[pid]\np = 4.0"),
        ""
    );
}

/// Scenarios without the new conditions resolve to runs without a robust design, so their
/// JSON is what it was (scripts/checksums.sh pins the files).
#[test]
fn paper_runs_carry_no_robust_design() {
    for spec in Scenario::main().runs().unwrap() {
        assert!(spec.design.robust.is_none());
        let json = serde_json::to_string(&spec).unwrap();
        assert!(!json.contains("omega_o"));
    }
    let s = scenario("condition = [\"robust\"]");
    let spec = &s.runs().unwrap()[0];
    let r = spec.design.robust.as_ref().unwrap();
    assert_eq!(
        (r.omega_o, r.identify, r.d_max, r.margin),
        (250.0, true, [0.5; 2], 0.5)
    );
    let back: deadzone::scenario::RunSpec =
        serde_json::from_str(&serde_json::to_string(spec).unwrap()).unwrap();
    assert_eq!(&back, spec);
}
