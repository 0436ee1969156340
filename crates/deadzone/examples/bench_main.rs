//! Wall-clock benchmark of the `main` scenario, condition `dzcomp`, for the side-by-side
//! comparison with Python peers in `bench/run.py`.
//!
//! ```sh
//! cargo run --release -p deadzone --example bench_main -- [--repeats R] [--out DIR]
//! ```
//!
//! For each case (`flex`, `flexdamp`) and each linearization (`hand`, `engine`) it runs
//! `deadzone::run::execute` `R` times (default 20), keeps the best (minimum) wall time and
//! prints one JSON line:
//!
//! ```text
//! {"case":"flex","linearization":"hand","horizon":72,"steps":72001,"repeats":20,
//!  "wall_s":...,"steps_per_s":...,"rms":...,"final_dhat_plus":...,"final_dhat_minus":...}
//! ```
//!
//! `steps` counts control instants (`spec.experiment.steps + 1`). With `--out DIR` it also writes
//! `DIR/<case>_<lin>.csv` with columns `t,x1`, every 10th control instant, full precision.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use deadzone::run::{execute, RunOutcome};
use deadzone::scenario::{Case, Condition, LinearizationKind, Scenario};

/// Every how many control instants the x1 trajectory is written.
const CSV_EVERY: usize = 10;

fn usage() -> ! {
    eprintln!("usage: bench_main [--repeats R] [--out DIR]");
    std::process::exit(2)
}

fn main() {
    let mut repeats = 20usize;
    let mut out: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--repeats" | "-r" => {
                repeats = args
                    .next()
                    .and_then(|v| v.parse().ok())
                    .filter(|&r| r > 0)
                    .unwrap_or_else(|| usage())
            }
            "--out" => out = Some(args.next().unwrap_or_else(|| usage()).into()),
            "--help" | "-h" => usage(),
            _ => usage(),
        }
    }
    if let Some(dir) = &out {
        std::fs::create_dir_all(dir).expect("create the output directory");
    }

    for (kind, lin) in [
        (LinearizationKind::Hand, "hand"),
        (LinearizationKind::Engine, "engine"),
    ] {
        let mut scenario = Scenario::main();
        scenario.condition = vec![Condition::Dzcomp];
        scenario.design.linearization = kind;
        let specs = scenario.runs().expect("the main scenario resolves");
        for case in Case::ALL {
            // by file stem, `<case>_dzcomp`: independent of how RunSpec stores the case
            let stem = format!("{}_dzcomp", case.name());
            let spec = specs
                .iter()
                .find(|s| s.stem() == stem)
                .expect("both cases are in main");
            let mut best = f64::INFINITY;
            let mut last: Option<RunOutcome> = None;
            for _ in 0..repeats {
                let start = Instant::now();
                let outcome = execute(spec, &|_| {}).expect("the run starts");
                best = best.min(start.elapsed().as_secs_f64());
                last = Some(std::hint::black_box(outcome));
            }
            let outcome = last.expect("at least one repeat");
            if let Some(f) = &outcome.failure {
                eprintln!("{} {lin}: run failed: {f}", case.name());
                std::process::exit(1);
            }
            let steps = spec.experiment.steps + 1;
            let m = &outcome.metrics;
            println!(
                "{{\"case\":\"{}\",\"linearization\":\"{lin}\",\"horizon\":{},\"steps\":{steps},\
                 \"repeats\":{repeats},\"wall_s\":{best:e},\"steps_per_s\":{:e},\"rms\":{:e},\
                 \"final_dhat_plus\":{:e},\"final_dhat_minus\":{:e}}}",
                case.name(),
                spec.experiment.steps as f64 * spec.experiment.ts,
                steps as f64 / best,
                m.rms,
                m.final_dhat_plus,
                m.final_dhat_minus,
            );
            if let Some(dir) = &out {
                let tr = &outcome.trajectory;
                let mut csv = String::from("t,x1\n");
                for k in (0..tr.t.len()).step_by(CSV_EVERY) {
                    writeln!(csv, "{:e},{:e}", tr.t[k], tr.x[0][k]).expect("write to a String");
                }
                let path = dir.join(format!("{}_{lin}.csv", case.name()));
                std::fs::write(&path, csv).expect("write the trajectory CSV");
            }
        }
    }
}
