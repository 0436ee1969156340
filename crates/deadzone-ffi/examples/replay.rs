//! The host side of the target tests (`.ci/run` calls it; see `tests/common/sequence.rs`
//! for the formats):
//!
//! ```text
//! cargo run -p deadzone-ffi --example replay -- record FILE [STEPS]   # sequence.bin
//! cargo run -p deadzone-ffi --example replay -- check LABEL OUTPUT    # judge a target's output
//! cargo run -p deadzone-ffi --example replay -- expected [STEPS]      # what a target must print
//! cargo run -p deadzone-ffi --example replay -- record-counts FILE [STEPS]   # counts.bin
//! cargo run -p deadzone-ffi --example replay -- check-counts LABEL OUTPUT
//! cargo run -p deadzone-ffi --example replay -- expected-counts [STEPS]
//! cargo run -p deadzone-ffi --example replay -- record-counts-ekf FILE [STEPS]   # counts_ekf.bin
//! cargo run -p deadzone-ffi --example replay -- check-counts-ekf LABEL OUTPUT
//! cargo run -p deadzone-ffi --example replay -- expected-counts-ekf [STEPS]
//! ```
//!
//! `check` exits 1 unless every `v`, `u`, `d̂` equals the host's `f32` controller bit for
//! bit and follows the host's `f64` simulation within the single-precision bound;
//! `check-counts` the same for the replay of encoder counts (`tests/common/counts.rs`): the
//! estimator, the arm's forms, the controller and the drive; the `-ekf` forms the same for the
//! run with the Kalman filter (`[estimator] kind = "ekf"`), judged against the host's `f64`
//! filter.

#[path = "../tests/common/counts.rs"]
mod counts;
#[path = "../tests/common/sequence.rs"]
mod sequence;

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let steps = |i: usize| -> usize {
        args.get(i)
            .map(|s| s.parse().expect("STEPS is a whole number"))
            .unwrap_or(sequence::DEFAULT_STEPS)
    };
    match args.first().map(String::as_str) {
        Some("record") if args.len() >= 2 => {
            let rec = sequence::record();
            let n = steps(2);
            std::fs::write(&args[1], rec.to_bytes(n)).expect("write the sequence");
            println!("{}: {n} steps of main/flex_dzcomp (rho = 4), f32", args[1]);
            ExitCode::SUCCESS
        }
        Some(cmd @ ("record-counts" | "record-counts-ekf")) if args.len() >= 2 => {
            let ekf = cmd.ends_with("-ekf");
            let rec = record_counts(ekf);
            let n = steps(2);
            std::fs::write(&args[1], rec.to_bytes(n)).expect("write the counts");
            println!(
                "{}: {n} steps of main/flex_dzcomp through two 16-bit encoders (rho = 4, \
                 estimator {}), counter registers and f32",
                args[1],
                if ekf { "ekf" } else { "difference" }
            );
            ExitCode::SUCCESS
        }
        Some(cmd @ ("expected-counts" | "expected-counts-ekf")) => {
            let rec = record_counts(cmd.ends_with("-ekf"));
            print!("{}", counts::expected_text(&rec, steps(1)));
            ExitCode::SUCCESS
        }
        Some(cmd @ ("check-counts" | "check-counts-ekf")) if args.len() == 3 => {
            let ekf = cmd.ends_with("-ekf");
            let (label, path) = (&args[1], &args[2]);
            let lines = match std::fs::read_to_string(path)
                .map_err(|e| format!("cannot read {path}: {e}"))
                .and_then(|t| counts::parse(&t).map_err(|e| format!("{path}: {e}")))
            {
                Ok(l) => l,
                Err(e) => {
                    eprintln!("FAILED {label}: {e}");
                    return ExitCode::FAILURE;
                }
            };
            let v = counts::judge(&record_counts(ekf), &lines);
            let worst: Vec<String> = v
                .worst_f64
                .iter()
                .zip(counts::NAMES)
                .map(|((d, k), n)| format!("{n} {d:.1e} (step {k})"))
                .collect();
            if v.passed() {
                println!(
                    "{label}: {} steps from encoder counts ({}), {} equal the host's f32 path \
                     (embedded/src/arm.rs) bit for bit; against the host's f64 simulation, \
                     max |a-b|/(1+|a|): {} (bound {:e})",
                    v.steps,
                    if ekf { "ekf" } else { "difference" },
                    counts::NAMES.join(", "),
                    worst.join(", "),
                    sequence::F32_BOUND
                );
                ExitCode::SUCCESS
            } else {
                eprintln!(
                    "FAILED {label}: {} of {} steps differ from the host's f32 path; \
                     against f64: {} (bound {:e})",
                    v.mismatch_count,
                    v.steps,
                    worst.join(", "),
                    sequence::F32_BOUND
                );
                for m in &v.mismatches {
                    eprintln!("  {m}");
                }
                ExitCode::FAILURE
            }
        }
        Some("expected") => {
            let rec = sequence::record();
            print!("{}", sequence::expected_text(&rec, steps(1)));
            ExitCode::SUCCESS
        }
        Some("check") if args.len() == 3 => {
            let (label, path) = (&args[1], &args[2]);
            let text = match std::fs::read_to_string(path) {
                Ok(t) => t,
                Err(e) => {
                    eprintln!("FAILED {label}: cannot read {path}: {e}");
                    return ExitCode::FAILURE;
                }
            };
            let lines = match sequence::parse(&text) {
                Ok(l) => l,
                Err(e) => {
                    eprintln!("FAILED {label}: {path}: {e}");
                    return ExitCode::FAILURE;
                }
            };
            let rec = sequence::record();
            let v = sequence::judge(&rec, &lines);
            let names = ["v", "u", "dhat+", "dhat-"];
            let worst: Vec<String> = v
                .worst_f64
                .iter()
                .zip(names)
                .map(|((d, k), n)| format!("{n} {d:.1e} (step {k})"))
                .collect();
            if v.passed() {
                println!(
                    "{label}: {} steps, v, u, dhat equal the host's f32 controller bit for bit; \
                     against the host's f64 simulation, max |a-b|/(1+|a|): {} (bound {:e})",
                    v.steps,
                    worst.join(", "),
                    sequence::F32_BOUND
                );
                ExitCode::SUCCESS
            } else {
                eprintln!(
                    "FAILED {label}: {} of {} steps differ from the host's f32 controller; \
                     against f64: {} (bound {:e})",
                    v.mismatch_count,
                    v.steps,
                    worst.join(", "),
                    sequence::F32_BOUND
                );
                for m in &v.mismatches {
                    eprintln!("  {m}");
                }
                ExitCode::FAILURE
            }
        }
        _ => {
            eprintln!(
                "usage: replay record FILE [STEPS] | expected [STEPS] | check LABEL OUTPUT \
                 | record-counts FILE [STEPS] | expected-counts [STEPS] \
                 | check-counts LABEL OUTPUT | record-counts-ekf FILE [STEPS] \
                 | expected-counts-ekf [STEPS] | check-counts-ekf LABEL OUTPUT"
            );
            ExitCode::from(2)
        }
    }
}

/// The recorded run with the difference estimator, or with the Kalman filter (`ekf`).
fn record_counts(ekf: bool) -> counts::Counts {
    if ekf {
        counts::record_ekf()
    } else {
        counts::record()
    }
}
