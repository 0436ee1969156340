//! What the controller's view of the plant costs (docs/sensing.md, "Cost"): one whole run of
//! the arm (case flex, 72 001 control instants, robust mode and the paper's method) with the
//! exact state, the difference estimator, the extended Kalman filter on the nominal model and
//! the joint filter that estimates `I`, `M`, `b` with the state, 16-bit encoders on
//! the link and the motor and one period of delay. The ratios, measured side by side in one
//! run, are the estimator's share of a step.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use deadzone::recording::Recording;
use deadzone::run::{execute, RunOptions};
use deadzone::scenario::Scenario;
use std::hint::black_box;

const ENCODERS: &str = r#"
case = "flex"
condition = ["dzcomp", "robust"]
[[sensors.channel]]
name = "link encoder"
of = "x1"
counts = 65536
rate = "x2"
[[sensors.channel]]
name = "motor encoder"
of = "x3"
counts = 65536
rate = "x4"
[actuator]
delay = 1
[robust]
"#;

fn estimators(c: &mut Criterion) {
    let mut g = c.benchmark_group("sensing_flex");
    g.sample_size(10);
    for (label, estimator) in [
        ("exact", "kind = \"exact\""),
        ("difference", "kind = \"difference\""),
        ("ekf", "kind = \"ekf\""),
        (
            "ekf_joint",
            "kind = \"ekf\"\nparam_rel = 0.05\nparams = [\"I\", \"M\", \"b\"]",
        ),
    ] {
        let text = format!("{ENCODERS}[estimator]\n{estimator}\n");
        let specs = Scenario::from_toml(&text).unwrap().runs().unwrap();
        for spec in &specs {
            g.throughput(Throughput::Elements(spec.experiment.steps as u64 + 1));
            g.bench_function(format!("{}_{label}", spec.condition), |b| {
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

criterion_group!(benches, estimators);
criterion_main!(benches);
