//! SCENARIO.md's acceptance table for the `main` scenario, to the digits it gives.

use deadzone::run::execute_all;
use deadzone::scenario::{Case, Condition, Scenario};

/// (case, condition, RMS e, RMS e last 20 %, max |e|, final d̂₊, final d̂₋)
const TABLE: [(Case, Condition, f64, f64, f64, f64, f64); 6] = [
    (
        Case::Flex,
        Condition::Nodz,
        5.285e-05,
        4.749e-05,
        8.608e-05,
        0.0,
        0.0,
    ),
    (
        Case::Flex,
        Condition::Dz,
        1.01e-02,
        1.03e-02,
        1.07e-02,
        0.0,
        0.0,
    ),
    (
        Case::Flex,
        Condition::Dzcomp,
        1.161e-03,
        3.610e-05,
        6.423e-03,
        0.1982,
        0.1989,
    ),
    (
        Case::Flexdamp,
        Condition::Nodz,
        1.825e-06,
        1.654e-06,
        2.964e-06,
        0.0,
        0.0,
    ),
    (
        Case::Flexdamp,
        Condition::Dz,
        3.574e-04,
        3.633e-04,
        3.755e-04,
        0.0,
        0.0,
    ),
    (
        Case::Flexdamp,
        Condition::Dzcomp,
        4.106e-05,
        1.154e-06,
        2.379e-04,
        0.1985,
        0.1988,
    ),
];

/// `value` rounds to `expected` at the number of significant digits `expected` is written with.
fn agrees(value: f64, expected: f64, digits: i32) -> bool {
    if expected == 0.0 {
        return value == 0.0;
    }
    let scale = 10f64.powi(expected.abs().log10().floor() as i32 - (digits - 1));
    (value / scale).round() == (expected / scale).round()
}

#[test]
fn main_scenario_matches_the_acceptance_table() {
    let outcomes = execute_all(&Scenario::main().runs().unwrap(), &|_| {}).unwrap();
    let mut report = String::new();
    let mut ok = true;
    for (o, row) in outcomes.iter().zip(TABLE) {
        assert_eq!(
            (o.spec.case.as_str(), o.spec.condition),
            (row.0.name(), row.1)
        );
        assert!(o.failure.is_none(), "{:?}", o.failure);
        let m = &o.metrics;
        // The flex/dz row is given to 3 significant digits, the rest to 4.
        let d = if (row.0, row.1) == (Case::Flex, Condition::Dz) {
            3
        } else {
            4
        };
        let checks = [
            ("rms", m.rms, row.2, d),
            ("rms_last20", m.rms_last20, row.3, d),
            ("max_abs", m.max_abs, row.4, d),
            ("dhat_plus", m.final_dhat_plus, row.5, 4),
            ("dhat_minus", m.final_dhat_minus, row.6, 4),
        ];
        for (name, v, e, digits) in checks {
            let good = agrees(v, e, digits);
            ok &= good;
            report += &format!(
                "{} {} {name}: {v:.6e} vs {e:e} {}\n",
                row.0.name(),
                row.1.name(),
                if good { "ok" } else { "MISMATCH" }
            );
        }
        // "min |w_k| >= 2.9e-4 in every run", to the two digits it is given with.
        let good = m.min_abs_w >= 2.85e-4;
        ok &= good;
        report += &format!(
            "  min |w| = {:.4e} {}\n",
            m.min_abs_w,
            if good { "ok" } else { "MISMATCH" }
        );
    }
    assert!(ok, "\n{report}");
}

/// The engine (automatic Lie derivatives) gives the same table as the hand-coded arm.
#[test]
fn engine_gives_the_same_table() {
    let hand = execute_all(&Scenario::main().runs().unwrap(), &|_| {}).unwrap();
    let mut s = Scenario::main();
    s.design.linearization = deadzone::scenario::LinearizationKind::Engine;
    let engine = execute_all(&s.runs().unwrap(), &|_| {}).unwrap();
    for (h, e) in hand.iter().zip(&engine) {
        let (a, b) = (&h.metrics, &e.metrics);
        for (name, x, y) in [
            ("rms", a.rms, b.rms),
            ("rms_last20", a.rms_last20, b.rms_last20),
            ("max_abs", a.max_abs, b.max_abs),
            ("dhat_plus", a.final_dhat_plus, b.final_dhat_plus),
            ("dhat_minus", a.final_dhat_minus, b.final_dhat_minus),
        ] {
            assert!(
                (x - y).abs() <= 1e-6 * x.abs().max(1e-300),
                "{} {}: hand {x:e}, engine {y:e}",
                h.spec.stem(),
                name
            );
        }
    }
}
