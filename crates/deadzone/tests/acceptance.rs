//! docs/scenario.md's acceptance table for the `main` scenario, to the digits it gives.

use deadzone::acceptance::{mismatches, TABLE};
use deadzone::run::{self, execute_all, RunOptions};
use deadzone::scenario::{LinearizationKind, Scenario};

#[test]
fn main_scenario_matches_the_acceptance_table() {
    let outcomes = execute_all(
        &Scenario::main().runs().unwrap(),
        &run::full,
        &RunOptions::default(),
    )
    .unwrap();
    assert_eq!(outcomes.len(), TABLE.len());
    let bad = mismatches(&outcomes);
    assert!(bad.is_empty(), "{bad:#?}");
    // "min |w_k| >= 2.9e-4 in every run", to the two digits it is given with.
    for o in &outcomes {
        assert!(
            o.metrics.min_abs_w >= 2.85e-4,
            "{}: {}",
            o.spec.stem(),
            o.metrics.min_abs_w
        );
    }
}

/// The engine (automatic Lie derivatives) gives the same table as the hand-coded arm.
#[test]
fn engine_gives_the_same_table() {
    let hand = execute_all(
        &Scenario::main().runs().unwrap(),
        &run::full,
        &RunOptions::default(),
    )
    .unwrap();
    let mut s = Scenario::main();
    s.design.linearization = LinearizationKind::Engine;
    let engine = execute_all(&s.runs().unwrap(), &run::full, &RunOptions::default()).unwrap();
    assert!(mismatches(&engine).is_empty());
    for (h, e) in hand.iter().zip(&engine) {
        let (a, b) = (&h.metrics, &e.metrics);
        for (name, x, y) in [
            ("rms", a.rms, b.rms),
            ("rms_last20", a.rms_last20, b.rms_last20),
            ("max_abs", a.max_abs, b.max_abs),
            ("dhat_plus", a.final_dhat_plus, b.final_dhat_plus),
            ("dhat_minus", a.final_dhat_minus, b.final_dhat_minus),
        ] {
            // Measured: 9e-13 relative (the engine's jets round differently from the
            // hand-coded forms); 1e-11 is what rounding over 72 000 steps explains.
            assert!(
                (x - y).abs() <= 1e-11 * x.abs().max(1e-300),
                "{} {}: hand {x:e}, engine {y:e}",
                h.spec.stem(),
                name
            );
        }
    }
}

/// A run that differs is reported, so the check can fail.
#[test]
fn a_different_run_is_reported() {
    let mut s = Scenario::main();
    s.deadzone.d_plus = 0.21;
    let outcomes = execute_all(&s.runs().unwrap(), &run::full, &RunOptions::default()).unwrap();
    assert!(!mismatches(&outcomes).is_empty());
}
