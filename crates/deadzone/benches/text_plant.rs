//! The arm written as text (`examples/arm_text.toml`) against the same arm written in Rust
//! (`FlexArm`), both through the engine (automatic Lie derivatives), side by side (issue 12:
//! the text plant within 1.5x of the Rust plant per step).
//!
//! - `closed_loop`: one whole compensated run of 72 s (72 001 control instants: normal form,
//!   controller, deadzone, RK4 of plant and reference model, recording, metrics), the case
//!   `flexdamp` (`rho = 3`) through `Engine` for both plants.
//! - `normal_form`: `Engine::normal_form` alone at one state (`rho = 3`); for the text arm
//!   compiled (`Engine::compiled`, as a run makes it) and over the jets (`Engine::new`).
//! - `dynamics`: the `f64` state derivative `f(x) + g(x) u` alone (what RK4 evaluates).
//!
//! `cargo bench -p deadzone --bench text_plant`; the text arm's programs run as native code
//! (`deadzone-jit`) on x86-64, and `DEADZONE_JIT=off cargo bench -p deadzone --bench text_plant`
//! measures them interpreted, side by side in the same build.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use deadzone::normal_form::Engine;
use deadzone::plant::{ArmParams, ControlAffine, FlexArm, Linearization, ModelPlant};
use deadzone::recording::Recording;
use deadzone::run::{execute, RunOptions};
use deadzone::scenario::{LinearizationKind, Scenario};
use std::hint::black_box;

const ARM_TEXT: &str = include_str!("../../../examples/arm_text.toml");

/// The text arm as a plant.
fn text_arm() -> ModelPlant {
    let s = Scenario::from_toml(ARM_TEXT).unwrap();
    ModelPlant::new(s.model.as_ref().unwrap()).unwrap()
}

fn closed_loop(c: &mut Criterion) {
    let mut rust = Scenario::main();
    rust.design.linearization = LinearizationKind::Engine;
    let rust = rust
        .runs()
        .unwrap()
        .into_iter()
        .find(|r| r.stem() == "flexdamp_dzcomp")
        .unwrap();
    let text = Scenario::from_toml(ARM_TEXT)
        .unwrap()
        .runs()
        .unwrap()
        .into_iter()
        .find(|r| r.stem() == "arm_dzcomp")
        .unwrap();
    let mut g = c.benchmark_group("text_plant_closed_loop");
    g.sample_size(20);
    for (name, spec) in [("rust_arm", &rust), ("text_arm", &text)] {
        g.throughput(Throughput::Elements(spec.experiment.steps as u64 + 1));
        g.bench_function(name, |b| {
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
    g.finish();
}

fn parts(c: &mut Criterion) {
    let x = [0.3, -0.2, 0.1, 0.5];
    let rust = FlexArm::new(ArmParams::paper(0.07)).unwrap();
    let text = text_arm();
    let mut g = c.benchmark_group("text_plant_parts");
    let er = Engine::<_, 4, 3>::new(rust);
    g.bench_function("normal_form_rust_arm", |b| {
        b.iter(|| er.normal_form(black_box(&x)))
    });
    let et = Engine::<_, 4, 3>::compiled(&text);
    assert!(et.is_compiled());
    g.bench_function("normal_form_text_arm", |b| {
        b.iter(|| et.normal_form(black_box(&x)))
    });
    let jets = Engine::<_, 4, 3>::new(&text);
    g.bench_function("normal_form_text_arm_over_jets", |b| {
        b.iter(|| jets.normal_form(black_box(&x)))
    });
    g.bench_function("dynamics_rust_arm", |b| {
        b.iter(|| rust.dynamics(black_box(&x), black_box(0.3)))
    });
    g.bench_function("dynamics_text_arm", |b| {
        b.iter(|| ControlAffine::<4>::dynamics(&text, black_box(&x), black_box(0.3)))
    });
    g.finish();
}

criterion_group!(benches, closed_loop, parts);
criterion_main!(benches);
