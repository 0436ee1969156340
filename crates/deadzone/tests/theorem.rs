//! Theorem 1's bound beside the runs (docs/theorem.md §6): the paper's two cases and every
//! example that runs the paper's adaptive compensator keep `‖z̃‖` below `B_z` after the
//! transient. The tolerance of the sampled loop is the bound with the hold error `ε_s`
//! measured in the run added to `ε_M` (§3); a run that needs it, or a case whose
//! assumptions fail, is reported, not hidden. Horizons are cut to keep the test short at
//! opt-level 0 (the transient is the first half of what is run).

use deadzone::run::{execute_all, full, RunOptions};
use deadzone::scenario::{Condition, Scenario};

/// A run beside its bound: `(stem, B_z, max ‖z̃‖ after the transient, within B_z, within
/// the sampled bound, the assumptions that fail)`.
type Beside = (String, f64, f64, bool, bool, Vec<&'static str>);

/// The runs of `s` (condition `dzcomp` only, horizon at most `horizon`) beside their bound:
/// `(stem, B_z, max ‖z̃‖ after the transient, within B_z, within the sampled bound, the
/// assumptions that fail)`.
fn beside(mut s: Scenario, horizon: f64) -> Vec<Beside> {
    s.condition = vec![Condition::Dzcomp];
    s.horizon = (s.horizon.min(horizon) / s.sim.ts).round() * s.sim.ts;
    let g = s.guarantees().unwrap();
    let out = execute_all(&s.runs().unwrap(), &full, &RunOptions::default()).unwrap();
    out.iter()
        .map(|o| {
            assert!(o.failure.is_none(), "{}: {:?}", o.spec.stem(), o.failure);
            let t = o.theorem_beside(&g).unwrap();
            let case = g.iter().find(|g| g.plant == o.spec.case()).unwrap();
            let failing = (case.assumptions.iter())
                .filter(|a| a.holds == Some(false))
                .map(|a| a.name)
                .collect();
            (
                format!("{}/{}", s.name, o.spec.stem()),
                t.b_z.unwrap().0,
                t.z_max_after.0,
                t.within.unwrap(),
                t.within_sampled.unwrap(),
                failing,
            )
        })
        .collect()
}

/// The paper's cases (the `main` scenario's design, one period of the reference): below the
/// bound, with the conservatism the docs report.
#[test]
fn the_paper_cases_stay_below_the_bound() {
    let rows = beside(Scenario::main(), 18.0);
    assert_eq!(rows.len(), 2);
    for (stem, b_z, z, within, sampled, failing) in &rows {
        eprintln!(
            "{stem}: B_z = {b_z:.3e}, max |z~| after = {z:.3e}, ratio {:.3e}",
            z / b_z
        );
        assert!(failing.is_empty(), "{stem}: {failing:?}");
        assert!(*within && *sampled, "{stem}: {z} > {b_z}");
        // The theorem is conservative by orders of magnitude here, not by a factor.
        assert!(z / b_z < 1e-3, "{stem}: ratio {}", z / b_z);
    }
}

/// Every example that runs the paper's compensator: below the bound where the theorem's
/// assumptions hold (exact state and model among them).
#[test]
fn the_examples_stay_below_the_bound() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples");
    let mut names: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    let mut checked = 0;
    for path in names {
        let s = Scenario::from_toml(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let paper = s.condition.contains(&Condition::Dzcomp);
        if !paper || s.name == "paper" || s.check_applicable().is_err() {
            continue;
        }
        for (stem, b_z, z, within, sampled, failing) in beside(s, 4.0) {
            eprintln!(
                "{stem}: B_z = {b_z:.3e}, max |z~| after = {z:.3e}, ratio {:.3e}, failing {failing:?}",
                z / b_z
            );
            if failing.is_empty() {
                assert!(within || sampled, "{stem}: {z} > {b_z}");
                checked += 1;
            }
        }
    }
    assert!(checked >= 4, "only {checked} runs checked");
}
