//! The bare loop of `examples/common/bare_loop.rs` is the simulator's discrete map bit for
//! bit, so that `bench_main` times the two on the same work: the last state, model state and
//! width estimates of a run are equal to the last row of `run::execute`'s trajectory.

#[path = "../examples/common/bare_loop.rs"]
mod bare;

use deadzone::recording::Recording;
use deadzone::run::{execute, RunOptions, RunOutcome};
use deadzone::scenario::{Case, Condition, LinearizationKind, RunSpec, Scenario};

fn spec(case: Case, horizon: f64) -> RunSpec {
    let mut scenario = Scenario::main();
    scenario.condition = vec![Condition::Dzcomp];
    scenario.design.linearization = LinearizationKind::Hand;
    scenario.horizon = horizon;
    let stem = format!("{}_dzcomp", case.name());
    scenario
        .runs()
        .expect("the main scenario resolves")
        .into_iter()
        .find(|s| s.stem() == stem)
        .expect("the case is in main")
}

fn bits<const K: usize>(v: [f64; K]) -> [u64; K] {
    v.map(f64::to_bits)
}

/// The bare run's end against the last row of the run `outcome` of `spec`, bit for bit.
fn check<const R: usize>(
    case: Case,
    spec: &RunSpec,
    outcome: &RunOutcome,
    bare: bare::BareEnd<R>,
    what: &str,
) {
    let tr = &outcome.trajectory;
    let last = tr.t.len() - 1;
    assert_eq!(last, spec.experiment.steps);
    let x: [f64; 4] = core::array::from_fn(|i| tr.x[i][last]);
    let dhat = [tr.dhat[0][last], tr.dhat[1][last]];
    let name = format!("{} ({what})", case.name());
    assert_eq!(bits(bare.x), bits(x), "{name}: x");
    assert_eq!(bare.zm[0].to_bits(), tr.zm1[last].to_bits(), "{name}: zm1");
    assert_eq!(bits(bare.dhat), bits(dhat), "{name}: d̂");
    assert!(
        bare.dhat[0] > 0.05 && bare.dhat[1] > 0.05,
        "{name}: {:?}",
        bare.dhat
    );
    let rms = (bare.sum_e2 / (last + 1) as f64).sqrt();
    let rel = (rms - outcome.metrics.rms).abs() / outcome.metrics.rms;
    assert!(rel < 1e-12, "{name}: rms {rms} vs {}", outcome.metrics.rms);
}

fn both<const R: usize>(case: Case, spec: &RunSpec)
where
    deadzone::plant::FlexArm: deadzone::plant::Linearization<4, R>,
{
    let outcome =
        execute(spec, Recording::default(), &RunOptions::default()).expect("the run starts");
    assert!(outcome.failure.is_none(), "{:?}", outcome.failure);
    check(case, spec, &outcome, bare::run::<R>(spec), "single run");
    let tape = bare::tape::<R>(spec);
    check(
        case,
        spec,
        &outcome,
        bare::run_taped::<R>(spec, &tape),
        "taped",
    );
}

#[test]
fn the_bare_loop_is_the_simulators_map() {
    for case in Case::ALL {
        // 20 s: past the first sign changes of w, so both estimates have moved
        let spec = spec(case, 20.0);
        match spec.rho() {
            4 => both::<4>(case, &spec),
            3 => both::<3>(case, &spec),
            r => panic!("relative degree {r}"),
        }
    }
}
