//! Closed-loop throughput on the `main` scenario: one whole compensated run per case
//! (72 001 control instants each: controller step, deadzone, one RK4 step of plant and
//! reference model, recording), and the Lyapunov solve of the design; the simulator's steps
//! of the flexible joint beside those of the two-link arm (`sim_steps`).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use deadzone::recording::Recording;
use deadzone::run::{execute, RunOptions};
use deadzone::scenario::{Case, Condition, LinearizationKind, Scenario};
use nalgebra::DMatrix;
use std::hint::black_box;

fn main_runs(c: &mut Criterion) {
    let mut g = c.benchmark_group("closed_loop_main");
    g.sample_size(20);
    for (kind, label) in [
        (LinearizationKind::Hand, "hand_coded"),
        (LinearizationKind::Engine, "engine"),
    ] {
        let mut scenario = Scenario::main();
        scenario.design.linearization = kind;
        let specs = scenario.runs().unwrap();
        for case in Case::ALL {
            let spec = specs
                .iter()
                .find(|s| s.case() == case.name() && s.condition == Condition::Dzcomp)
                .unwrap();
            g.throughput(Throughput::Elements(spec.experiment.steps as u64 + 1));
            g.bench_function(format!("{}_dzcomp_{label}", case.name()), |b| {
                b.iter(|| {
                    black_box(
                        execute(
                            black_box(spec),
                            Recording::default(),
                            &RunOptions::default(),
                        )
                        .unwrap(),
                    )
                })
            });
        }
    }
    g.finish();
}

fn lyapunov(c: &mut Criterion) {
    let ac = deadzone::design::closed_loop(&[625.0, 500.0, 150.0, 20.0]);
    let q = DMatrix::identity(4, 4) * 2.0;
    c.bench_function("lyapunov_solve_4x4", |b| {
        b.iter(|| black_box(deadzone::design::solve_lyapunov(black_box(&ac), &q).unwrap()))
    });
}

fn normal_forms(c: &mut Criterion) {
    use deadzone::normal_form::Engine;
    use deadzone::plant::{ArmParams, FlexArm, Linearization};
    let x = [0.3, -0.2, 0.1, 0.5];
    let flex = black_box(FlexArm::new(ArmParams::paper(0.0)).unwrap());
    let damp = black_box(FlexArm::new(ArmParams::paper(0.07)).unwrap());
    let mut g = c.benchmark_group("normal_form");
    g.bench_function("flex_hand", |b| {
        b.iter(|| Linearization::<4, 4>::normal_form(&flex, black_box(&x)))
    });
    let e4 = Engine::<_, 4, 4>::new(flex);
    g.bench_function("flex_engine", |b| b.iter(|| e4.normal_form(black_box(&x))));
    g.bench_function("flexdamp_hand", |b| {
        b.iter(|| Linearization::<4, 3>::normal_form(&damp, black_box(&x)))
    });
    let e3 = Engine::<_, 4, 3>::new(damp);
    g.bench_function("flexdamp_engine", |b| {
        b.iter(|| e3.normal_form(black_box(&x)))
    });
    g.finish();
}

/// The simulator alone (no scenario resolution, no metrics), 2 000 control steps of the
/// compensated arm with the deadzone: the cost of one closed-loop step (normal form,
/// controller, deadzone, RK4 of plant and reference model, recording), hand-coded against
/// the engine. The simulation is built once and run again in every iteration (each run
/// resets the controller).
fn sim_steps(c: &mut Criterion) {
    use deadzone::core::{Controller, Deadzone, Mode, ReferenceModel, WidthEstimator};
    use deadzone::design::sigma_design;
    use deadzone::normal_form::Engine;
    use deadzone::plant::{ArmParams, FlexArm, Linearization};
    use deadzone::sim::{LyapunovFunction, LyapunovRecorder, SimConfig, Simulation, Sine};

    fn bench<L: Linearization<4, R>, const R: usize>(
        g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
        name: &str,
        arm: &FlexArm,
        lin: &L,
    ) {
        const STEPS: usize = 2_000;
        let design = sigma_design(5.0, R).unwrap().fixed::<R>().unwrap();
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
        let dz = Deadzone::new(0.2, 0.2).unwrap();
        let config = SimConfig {
            ts: 1e-3,
            steps: STEPS - 1,
            ..SimConfig::default()
        };
        let mut sim = Simulation::builder(arm, lin, controller, model, reference)
            .actuator(dz)
            .config(config)
            .build()
            .unwrap();
        g.throughput(Throughput::Elements(STEPS as u64));
        g.bench_function(name, |b| {
            b.iter(|| black_box(black_box(&mut sim).run().unwrap()))
        });
        // With V(t) recorded by its observer: the work the loop did before the builder
        // (it computed V at every step), to compare like with like.
        let v = LyapunovFunction::of_design(&design, [1.0; 2], [0.2; 2]);
        let mut with_v = Simulation::builder(arm, lin, controller, model, reference)
            .actuator(dz)
            .config(config)
            .observer(LyapunovRecorder::new(v))
            .build()
            .unwrap();
        g.bench_function(format!("{name}_with_v"), |b| {
            b.iter(|| black_box(black_box(&mut with_v).run().unwrap()))
        });
    }

    let flex = FlexArm::new(ArmParams::paper(0.0)).unwrap();
    let damp = FlexArm::new(ArmParams::paper(0.07)).unwrap();
    let mut g = c.benchmark_group("sim_steps");
    bench::<_, 4>(&mut g, "flex_hand", &flex, &flex);
    bench::<_, 4>(&mut g, "flex_engine", &flex, &Engine::<_, 4, 4>::new(flex));
    bench::<_, 3>(&mut g, "flexdamp_hand", &damp, &damp);
    bench::<_, 3>(
        &mut g,
        "flexdamp_engine",
        &damp,
        &Engine::<_, 4, 3>::new(damp),
    );
    #[cfg(feature = "scenario-files")]
    two_link_arm(&mut g);
    g.finish();
}

/// 2 000 control steps of the two-link arm (`examples/two_link_arm.toml`, `m = 2`, `n = 4`,
/// `ρ = (2, 2)`) under `dzcomp`, beside the flexible joint's above (issue 32, acceptance 5:
/// at most 3x `flex`'s): the text plant through `mimo::simulate_m`, as `deadzone run` runs it
/// (normal form, controller with the LU of `A(x)`, deadzones, RK4, recording).
#[cfg(feature = "scenario-files")]
fn two_link_arm(g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>) {
    use deadzone::mimo::simulate_m;
    use deadzone::scenario::{Condition, Scenario};
    use deadzone::sim::SimConfig;
    const STEPS: usize = 2_000;
    let text = include_str!("../../../examples/two_link_arm.toml");
    let scenario = Scenario::from_toml(text).unwrap();
    let (plant, _analysis, design) = scenario.square_design().unwrap();
    let config = SimConfig {
        ts: scenario.sim.ts,
        steps: STEPS - 1,
        substeps: scenario.sim.substeps,
        state_bound: scenario.sim.state_bound,
        ..SimConfig::default()
    };
    g.throughput(Throughput::Elements(STEPS as u64));
    g.bench_function("two_link_arm", |b| {
        b.iter(|| {
            black_box(simulate_m(black_box(&plant), &design, Condition::Dzcomp, &config).unwrap())
        })
    });
}

criterion_group!(benches, main_runs, lyapunov, normal_forms, sim_steps);
criterion_main!(benches);
