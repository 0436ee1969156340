//! The whole `deadzone paper --scenario all` job: both scenarios (11.2 M control steps), all
//! CSV, JSON, figures and tables, as the CLI runs it (one parallel batch, then the outputs).

use criterion::{criterion_group, criterion_main, Criterion};
use deadzone::report::write_scenario;
use deadzone::run::{self, execute_all, RunOptions};
use deadzone::scenario::Scenario;

fn paper_all(c: &mut Criterion) {
    let scenarios = [Scenario::main(), Scenario::paper()];
    let specs: Vec<_> = scenarios.iter().flat_map(|s| s.runs().unwrap()).collect();
    let dir = std::env::temp_dir().join(format!("dz-bench-paper-{}", std::process::id()));
    let mut g = c.benchmark_group("paper");
    g.sample_size(10);
    g.bench_function("scenario_all", |b| {
        b.iter(|| {
            let mut outcomes = execute_all(&specs, &run::full, &RunOptions::default()).unwrap();
            let rest = outcomes.split_off(6);
            write_scenario(&dir, &scenarios[0], &outcomes).unwrap();
            write_scenario(&dir, &scenarios[1], &rest).unwrap();
        })
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, paper_all);
criterion_main!(benches);
