//! Planning a Monte Carlo study: `examples/montecarlo.toml` (five variables, two cases) with
//! 10 000 draws, every draw set into the scenario and resolved into its runs (20 000 run
//! specifications); no run is simulated. Planning 100 000 draws takes ten times as long.
//!
//! `cargo bench -p deadzone --bench study_plan`

use criterion::{criterion_group, criterion_main, Criterion};
use deadzone::scenario::Scenario;
use deadzone::study::montecarlo;

fn plan_montecarlo(c: &mut Criterion) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/montecarlo.toml"
    );
    let text = std::fs::read_to_string(path).expect("examples/montecarlo.toml");
    let mut s = Scenario::from_toml(&text).expect("a scenario");
    s.montecarlo.as_mut().expect("a [montecarlo] table").runs = 10_000;
    let mut g = c.benchmark_group("study_plan");
    g.sample_size(10);
    g.bench_function("montecarlo_10k_draws", |b| {
        b.iter(|| montecarlo::plan(&s).expect("a plan").len())
    });
    g.finish();
}

criterion_group!(benches, plan_montecarlo);
criterion_main!(benches);
