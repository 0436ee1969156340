//! Profiling driver: the `main` scenario's compensated run with the engine (or the
//! hand-coded normal form), repeated.
//!
//! `cargo run --release -p deadzone --example profile_engine -- [repeats] [engine|hand] [flex|flexdamp] [FILE]`
//!
//! With a scenario file `FILE` (e.g. `examples/arm_text.toml`), the run is its case of that
//! name (`arm` for the text arm) instead of the `main` scenario's.
//!
//! With `PROFILE_REUSE=1` each run records into the trajectory of the run before.
//!
//! Prints the time per run, the control steps per second, and a checksum of every recorded
//! value (bits), so two builds can be compared for identical results.
use deadzone::recording::Recording;
use deadzone::run::{execute, RunOptions};
use deadzone::scenario::{LinearizationKind, Scenario};

fn checksum(t: &deadzone::Trajectory) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let cols = [&t.t, &t.zm1, &t.w, &t.v, &t.u, &t.dhat[0], &t.dhat[1]]
        .into_iter()
        .chain(&t.x)
        .chain(&t.ztilde);
    for c in cols {
        for v in c {
            h = (h ^ v.to_bits()).wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

fn main() {
    let repeats: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(50);
    let kind = match std::env::args().nth(2).as_deref() {
        Some("hand") => LinearizationKind::Hand,
        _ => LinearizationKind::Engine,
    };
    let case = std::env::args().nth(3).unwrap_or_else(|| "flex".into());
    let mut s = match std::env::args().nth(4) {
        Some(file) => Scenario::from_toml(&std::fs::read_to_string(&file).unwrap()).unwrap(),
        None => Scenario::main(),
    };
    s.design.linearization = kind;
    let stem = format!("{case}_dzcomp");
    let spec = s
        .runs()
        .unwrap()
        .into_iter()
        .find(|r| r.stem() == stem)
        .unwrap();
    let mut last: Option<deadzone::run::RunOutcome> = None;
    let t = std::time::Instant::now();
    // PROFILE_REUSE=1: every run records into the trajectory of the one before (no fresh
    // memory after the first run: the cost of the loop without page faults).
    let reuse = std::env::var_os("PROFILE_REUSE").is_some_and(|v| v == "1");
    for _ in 0..repeats {
        // Without it, the outcome before is dropped after the run, as `execute` in a loop does.
        let buffer = if reuse {
            last.take().map(|out| out.trajectory).unwrap_or_default()
        } else {
            Default::default()
        };
        last = Some(std::hint::black_box(
            execute(&spec, Recording::full(buffer), &RunOptions::default()).unwrap(),
        ));
    }
    let per = t.elapsed().as_secs_f64() / repeats as f64;
    let sum = last.map_or(0, |out| checksum(&out.trajectory));
    println!(
        "{stem} {:?}: {:.3} ms per run, {:.2} M steps/s, checksum {sum:016x}",
        kind,
        per * 1e3,
        (spec.experiment.steps + 1) as f64 / per / 1e6
    );
}
