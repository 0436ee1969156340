//! Profiling driver: the `main` scenario's flex/dzcomp run with the engine, repeated.
//! `cargo run --release -p deadzone --example profile_engine -- [repeats]`
use deadzone::run::execute;
use deadzone::scenario::{LinearizationKind, Scenario};

fn main() {
    let repeats: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(50);
    let kind = match std::env::args().nth(2).as_deref() {
        Some("hand") => LinearizationKind::Hand,
        _ => LinearizationKind::Engine,
    };
    let mut s = Scenario::main();
    s.design.linearization = kind;
    let spec = s
        .runs()
        .unwrap()
        .into_iter()
        .find(|r| r.stem() == "flex_dzcomp")
        .unwrap();
    let t = std::time::Instant::now();
    for _ in 0..repeats {
        std::hint::black_box(execute(&spec, &|_| {}).unwrap());
    }
    let per = t.elapsed().as_secs_f64() / repeats as f64;
    println!(
        "{:?}: {:.3} ms per run, {:.2} M steps/s",
        kind,
        per * 1e3,
        (spec.steps + 1) as f64 / per / 1e6
    );
}
