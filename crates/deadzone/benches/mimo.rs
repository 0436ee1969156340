//! A closed-loop step of the two-link arm (`examples/two_link_arm.toml`, `m = 2`, `n = 4`,
//! `ρ = (2, 2)`) beside one of the single flexible joint (`flex`, `ρ = 4`), in one run
//! (issue 32, acceptance 5: the arm's step at most 3x the flexible joint's).
//!
//! Each is 2 000 control steps of the compensated run with its deadzones (`dzcomp`): the
//! normal form at `x_k`, the controller step, the deadzone, RK4 of plant and reference
//! models, recording. The arm runs through `deadzone::mimo::simulate_m` (the text plant
//! compiled, the LU of `A(x)`), as `deadzone run` does; the flexible joint through
//! `Simulation` with the hand-coded normal form and with the engine's (automatic Lie
//! derivatives), as in `closed_loop`'s `sim_steps`.
//!
//! `cargo bench -p deadzone --bench mimo`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use deadzone::core::{Controller, Deadzone, Mode, ReferenceModel, WidthEstimator};
use deadzone::design::sigma_design;
use deadzone::mimo::simulate_m;
use deadzone::normal_form::Engine;
use deadzone::plant::{ArmParams, FlexArm, Linearization};
use deadzone::scenario::{Condition, Scenario};
use deadzone::sim::{SimConfig, Simulation, Sine};
use std::hint::black_box;

const STEPS: usize = 2_000;
const ARM: &str = include_str!("../../../examples/two_link_arm.toml");

fn flex<L: Linearization<4, 4>>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    arm: &FlexArm,
    lin: &L,
) {
    let design = sigma_design(5.0, 4).unwrap().fixed::<4>().unwrap();
    let controller = Controller::builder(design.f, design.pb)
        .mode(Mode::Adaptive(WidthEstimator::new([1.0; 2], 0.1).unwrap()))
        .build()
        .unwrap();
    let reference = Sine {
        amp: design.f[0],
        omega: 2.0 * std::f64::consts::PI / 6.0,
        bias: 0.0,
    };
    let model = ReferenceModel::new(design.f).unwrap();
    let config = SimConfig {
        ts: 1e-3,
        steps: STEPS - 1,
        ..SimConfig::default()
    };
    let mut sim = Simulation::builder(arm, lin, controller, model, reference)
        .actuator(Deadzone::new(0.2, 0.2).unwrap())
        .config(config)
        .build()
        .unwrap();
    g.bench_function(name, |b| {
        b.iter(|| black_box(black_box(&mut sim).run().unwrap()))
    });
}

fn steps(c: &mut Criterion) {
    let mut g = c.benchmark_group("mimo_step");
    g.throughput(Throughput::Elements(STEPS as u64));
    let arm = FlexArm::new(ArmParams::paper(0.0)).unwrap();
    flex(&mut g, "flex_hand", &arm, &arm);
    flex(&mut g, "flex_engine", &arm, &Engine::<_, 4, 4>::new(arm));

    let scenario = Scenario::from_toml(ARM).unwrap();
    let (plant, _analysis, design) = scenario.square_design().unwrap();
    let config = SimConfig {
        ts: scenario.sim.ts,
        steps: STEPS - 1,
        substeps: scenario.sim.substeps,
        state_bound: scenario.sim.state_bound,
        ..SimConfig::default()
    };
    g.bench_function("two_link_arm", |b| {
        b.iter(|| {
            black_box(
                simulate_m(
                    black_box(&plant),
                    &design,
                    Condition::Dzcomp,
                    black_box(&config),
                )
                .unwrap(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, steps);
criterion_main!(benches);
