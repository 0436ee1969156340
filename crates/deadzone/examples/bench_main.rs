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
//! With `hand` it also times, alternating with each run and on the same spec (each a JSON line
//! of its own, `linearization` naming it; see [`Floors`]):
//! - `"bare"`: the bare loop of `common/bare_loop.rs`, the same discrete map through the same
//!   functions, bit for bit, without recording, metrics, progress or guards: the floor of the
//!   simulator's loop;
//! - `"metrics"`: the run as a study makes it, metrics and error profile online
//!   (`study::JobRecorder`, reused from run to run) and the reference model from a shared tape;
//! - `"bare_taped"`: the bare loop reading the same tape, the floor of `"metrics"`.
//!
//! `steps` counts control instants (`spec.experiment.steps + 1`). With `--out DIR` it also writes
//! `DIR/<case>_<lin>.csv` with columns `t,x1`, every 10th control instant, full precision.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[path = "common/bare_loop.rs"]
mod bare;

use std::cell::RefCell;

use deadzone::plant::{FlexArm, Linearization};
use deadzone::recording::Recording;
use deadzone::run::{self, execute, RunOptions, RunOutcome};
use deadzone::scenario::{Case, Condition, LinearizationKind, RunSpec, Scenario};
use deadzone::sim::Tapes;
use deadzone::study::JobRecorder;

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
            match spec.rho() {
                4 => bench_case::<4>(spec, kind, lin, repeats, out.as_deref()),
                3 => bench_case::<3>(spec, kind, lin, repeats, out.as_deref()),
                r => panic!("relative degree {r}"),
            }
        }
    }
}

/// Times `repeats` runs of `spec` (relative degree `R`) with its linearization `kind`, and
/// with `hand` its floors beside them ([`Floors`]); prints the JSON lines, and with `out`
/// writes the trajectory CSV.
fn bench_case<const R: usize>(
    spec: &RunSpec,
    kind: LinearizationKind,
    lin: &str,
    repeats: usize,
    out: Option<&Path>,
) where
    FlexArm: Linearization<4, R>,
{
    let mut best = f64::INFINITY;
    let mut last: Option<RunOutcome> = None;
    let mut floors = (kind == LinearizationKind::Hand).then(|| Floors::<R>::new(spec, repeats));
    for _ in 0..repeats {
        let start = Instant::now();
        let outcome =
            execute(spec, Recording::default(), &RunOptions::default()).expect("the run starts");
        best = best.min(start.elapsed().as_secs_f64());
        last = Some(std::hint::black_box(outcome));
        if let Some(floors) = &mut floors {
            floors.repeat(spec);
        }
    }
    let outcome = last.expect("at least one repeat");
    if let Some(f) = &outcome.failure {
        eprintln!("{} {lin}: run failed: {f}", spec.case());
        std::process::exit(1);
    }
    let m = &outcome.metrics;
    line(
        spec,
        lin,
        repeats,
        best,
        m.rms,
        [m.final_dhat_plus, m.final_dhat_minus],
    );
    if let Some(floors) = &floors {
        floors.print(spec, repeats);
    }
    if let Some(dir) = out {
        let tr = &outcome.trajectory;
        let mut csv = String::from("t,x1\n");
        for k in (0..tr.t.len()).step_by(CSV_EVERY) {
            writeln!(csv, "{:e},{:e}", tr.t[k], tr.x[0][k]).expect("write to a String");
        }
        let path = dir.join(format!("{}_{lin}.csv", spec.case()));
        std::fs::write(&path, csv).expect("write the trajectory CSV");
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
/// - `metrics`: the run as a study's run makes it, through `run::execute` with the
///   recorder a study keeps (`study::JobRecorder`: metrics and error profile online, reused
///   from run to run as each study thread does) and the reference model read from a shared
///   tape;
/// - `bare_taped`: the bare loop reading the same tape (made here, untimed).
struct Floors<const R: usize> {
    tapes: Tapes,
    recorder: RefCell<JobRecorder>,
    bare_tape: bare::BareTape<R>,
    best: [f64; 3],
    ends: [Option<(f64, [f64; 2])>; 3],
}

impl<const R: usize> Floors<R>
where
    FlexArm: Linearization<4, R>,
{
    const NAMES: [&str; 3] = ["bare", "metrics", "bare_taped"];

    fn new(spec: &RunSpec, repeats: usize) -> Self {
        let key = run::tape_key(spec);
        Self {
            // one claim a repeat, and one more so the tape outlives the last of them
            tapes: Tapes::plan(std::iter::repeat_n(key, repeats + 1)),
            recorder: RefCell::default(),
            bare_tape: bare::tape(spec),
            best: [f64::INFINITY; 3],
            ends: [None; 3],
        }
    }

    fn repeat(&mut self, spec: &RunSpec) {
        let spec = std::hint::black_box(spec);
        let (tapes, tape, recorder) = (&self.tapes, &self.bare_tape, &self.recorder);
        let timed: [&dyn Fn() -> (f64, [f64; 2]); 3] = [
            &|| end(bare::run::<R>(spec)),
            &|| {
                let options = RunOptions::default().tapes(tapes);
                let (rec, failure) =
                    execute(spec, recorder.take(), &options).expect("the run starts");
                assert!(
                    failure.is_none(),
                    "the metrics-only run failed: {failure:?}"
                );
                let m = rec.0.metrics();
                recorder.replace(rec);
                (m.rms, [m.final_dhat_plus, m.final_dhat_minus])
            },
            &|| end(bare::run_taped(spec, tape)),
        ];
        for (i, f) in timed.into_iter().enumerate() {
            let start = Instant::now();
            let e = std::hint::black_box(f());
            self.best[i] = self.best[i].min(start.elapsed().as_secs_f64());
            self.ends[i] = Some(e);
        }
    }

    fn print(&self, spec: &RunSpec, repeats: usize) {
        for (i, lin) in Self::NAMES.into_iter().enumerate() {
            let (rms, dhat) = self.ends[i].expect("at least one repeat");
            line(spec, lin, repeats, self.best[i], rms, dhat);
        }
    }
}

/// The RMS error and final `d̂` of a bare run.
fn end<const R: usize>(e: bare::BareEnd<R>) -> (f64, [f64; 2]) {
    ((e.sum_e2 / e.instants as f64).sqrt(), e.dhat)
}
