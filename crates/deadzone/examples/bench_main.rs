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
//! With `hand` it also times, alternating with each run, the bare loop of
//! `common/bare_loop.rs` (linearization `"bare"`): the same discrete map through the same
//! functions, bit for bit, without recording, metrics, progress or guards; the floor of the
//! simulator's loop.
//!
//! `steps` counts control instants (`spec.experiment.steps + 1`). With `--out DIR` it also writes
//! `DIR/<case>_<lin>.csv` with columns `t,x1`, every 10th control instant, full precision.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

#[path = "common/bare_loop.rs"]
mod bare;

use std::sync::atomic::AtomicBool;

use deadzone::recording::Recording;
use deadzone::run::{self, execute, RunOutcome};
use deadzone::scenario::{Case, Condition, LinearizationKind, RunSpec, Scenario};
use deadzone::sim::Tapes;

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
            let mut extra = Extra::new(spec, repeats);
            for _ in 0..repeats {
                let start = Instant::now();
                let outcome = execute(spec, &|_| {}).expect("the run starts");
                best = best.min(start.elapsed().as_secs_f64());
                last = Some(std::hint::black_box(outcome));
                if kind == LinearizationKind::Hand {
                    extra.repeat(spec);
                }
            }
            let outcome = last.expect("at least one repeat");
            if let Some(f) = &outcome.failure {
                eprintln!("{} {lin}: run failed: {f}", case.name());
                std::process::exit(1);
            }
            let m = &outcome.metrics;
            let dhat = [m.final_dhat_plus, m.final_dhat_minus];
            line(spec, lin, repeats, best, m.rms, dhat);
            if kind == LinearizationKind::Hand {
                extra.print(spec, repeats);
            }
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

/// Prints one JSON line of results.
fn line(spec: &RunSpec, lin: &str, repeats: usize, wall: f64, rms: f64, dhat: [f64; 2]) {
    let steps = spec.experiment.steps + 1;
    println!(
        "{{\"case\":\"{}\",\"linearization\":\"{lin}\",\"horizon\":{},\"steps\":{steps},\
         \"repeats\":{repeats},\"wall_s\":{wall:e},\"steps_per_s\":{:e},\"rms\":{:e},\
         \"final_dhat_plus\":{:e},\"final_dhat_minus\":{:e}}}",
        spec.case(),
        spec.experiment.steps as f64 * spec.experiment.ts,
        steps as f64 / wall,
        rms,
        dhat[0],
        dhat[1],
    );
}

/// What is timed beside the hand-coded run, alternating with it, on the same spec:
/// - `bare`: the bare loop of `common/bare_loop.rs`, the same map without the harness;
/// - `metrics`: the run as a study's run makes it (metrics online and two rows kept, the
///   reference model read from a shared tape), through `run::execute_shared`;
/// - `bare_taped`: the bare loop reading the same tape.
struct Extra {
    tapes: Tapes,
    bare_tape: Option<BareTapes>,
    best: [f64; 3],
    ends: [Option<(f64, [f64; 2])>; 3],
}

enum BareTapes {
    Four(bare::BareTape<4>),
    Three(bare::BareTape<3>),
}

impl Extra {
    fn new(spec: &RunSpec, repeats: usize) -> Self {
        let key = run::tape_key(spec);
        Self {
            // one claim a repeat, and one more so the tape outlives the last of them
            tapes: Tapes::plan(std::iter::repeat_n(key, repeats + 1)),
            bare_tape: None,
            best: [f64::INFINITY; 3],
            ends: [None; 3],
        }
    }

    fn repeat(&mut self, spec: &RunSpec) {
        let spec = std::hint::black_box(spec);
        if self.bare_tape.is_none() {
            self.bare_tape = Some(match spec.rho() {
                4 => BareTapes::Four(bare::tape(spec)),
                _ => BareTapes::Three(bare::tape(spec)),
            });
        }
        let (tapes, tape) = (&self.tapes, self.bare_tape.as_ref().expect("made above"));
        let timed: [&dyn Fn() -> (f64, [f64; 2]); 3] = [
            &|| match spec.rho() {
                4 => end(bare::run::<4>(spec)),
                _ => end(bare::run::<3>(spec)),
            },
            &|| {
                let never = AtomicBool::new(false);
                let recording = Recording::with_limit(2);
                let (rec, failure) = run::execute_shared(spec, &|_| {}, &never, recording, tapes)
                    .expect("the run starts");
                assert!(
                    failure.is_none(),
                    "the metrics-only run failed: {failure:?}"
                );
                let m = rec.metrics();
                (m.rms, [m.final_dhat_plus, m.final_dhat_minus])
            },
            &|| match tape {
                BareTapes::Four(t) => end(bare::run_taped(spec, t)),
                BareTapes::Three(t) => end(bare::run_taped(spec, t)),
            },
        ];
        let mut results = [(f64::INFINITY, None); 3];
        for (f, r) in timed.into_iter().zip(&mut results) {
            let start = Instant::now();
            let e = std::hint::black_box(f());
            *r = (start.elapsed().as_secs_f64(), Some(e));
        }
        for (i, (wall, e)) in results.into_iter().enumerate() {
            self.best[i] = self.best[i].min(wall);
            self.ends[i] = e;
        }
    }

    fn print(&self, spec: &RunSpec, repeats: usize) {
        for (i, lin) in ["bare", "metrics", "bare_taped"].into_iter().enumerate() {
            let (rms, dhat) = self.ends[i].expect("at least one repeat");
            line(spec, lin, repeats, self.best[i], rms, dhat);
        }
    }
}

/// The RMS error and final `d̂` of a bare run.
fn end<const R: usize>(e: bare::BareEnd<R>) -> (f64, [f64; 2]) {
    ((e.sum_e2 / e.instants as f64).sqrt(), e.dhat)
}
