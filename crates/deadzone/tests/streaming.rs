//! Streaming runs: a bounded recording, its `.npy` files and a study's metrics-only record
//! give exactly what the full trajectory gives, for complete runs and for runs that stop
//! early.

use std::path::PathBuf;

use deadzone::output::npy::{read_header, HEADER_LEN};
use deadzone::recording::{decimated::stride, NpyStreams, Recording};
use deadzone::run::{execute, RunOptions, RunOutcome};
use deadzone::scenario::{RunSpec, Scenario};
use deadzone::study::{self, ErrorProfile, Job};
use deadzone::{Metrics, Trajectory};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dz-streaming-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The runs of `main` over 7.2 s; with `bound`, a state bound that stops the runs early.
fn specs(bound: Option<f64>) -> Vec<RunSpec> {
    let mut s = Scenario::main();
    s.horizon = 7.2;
    if let Some(b) = bound {
        s.sim.state_bound = b;
    }
    s.runs().unwrap()
}

/// The columns of the CSV, in its order, of row `k` of `t`.
fn columns(t: &Trajectory) -> Vec<&Vec<f64>> {
    let mut c = vec![&t.t];
    c.extend(t.x.iter());
    c.extend([&t.y, &t.zm1, &t.w, &t.v, &t.u, &t.dhat[0], &t.dhat[1]]);
    c
}

fn read_npy(path: &std::path::Path) -> Vec<f64> {
    let bytes = std::fs::read(path).unwrap();
    let rows = read_header(&bytes).expect("an npy 1.0 header") as usize;
    assert_eq!(bytes.len(), HEADER_LEN + 8 * rows, "{}", path.display());
    bytes[HEADER_LEN..]
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect()
}

/// The bounded recording keeps rows `0, m, 2m, …` and the last, equal to the full run's;
/// its metrics and its `.npy` columns are those of every instant, bit for bit.
fn check_against_full(spec: &RunSpec, dir: &std::path::Path, stops: bool) {
    let full: RunOutcome = execute(spec, Recording::default(), &RunOptions::default()).unwrap();
    assert_eq!(full.failure.is_some(), stops, "{}", spec.stem());
    let limit = 500;
    let npy = NpyStreams::create(&dir.join(spec.stem()), &spec.signals).unwrap();
    let rec = Recording::with_limit(limit).with_npy(npy);
    let got = execute(spec, rec, &RunOptions::default()).unwrap();
    assert_eq!(
        got.metrics.to_bits(),
        full.metrics.to_bits(),
        "{}",
        spec.stem()
    );
    assert_eq!(
        got.metrics.to_bits(),
        Metrics::of(&full.trajectory).to_bits()
    );
    let n = full.trajectory.len();
    let m = stride(spec.experiment.steps + 1, limit);
    assert_eq!(got.every, m);
    let mut ks: Vec<usize> = (0..n).step_by(m).collect();
    if ks.last() != Some(&(n - 1)) {
        ks.push(n - 1);
    }
    assert!(ks.len() <= limit);
    let (g, f) = (columns(&got.trajectory), columns(&full.trajectory));
    for (gc, fc) in g.iter().zip(&f) {
        let want: Vec<u64> = ks.iter().map(|&k| fc[k].to_bits()).collect();
        let have: Vec<u64> = gc.iter().map(|v| v.to_bits()).collect();
        assert_eq!(have, want, "{}", spec.stem());
    }
    // Every instant in the .npy files, named as the CSV's columns.
    assert_eq!(got.npy.len(), f.len());
    let header = deadzone::output::csv::header(&spec.signals);
    for ((path, name), fc) in got.npy.iter().zip(header.split(',')).zip(&f) {
        assert_eq!(path.file_name().unwrap(), format!("{name}.npy").as_str());
        let have: Vec<u64> = read_npy(path).iter().map(|v| v.to_bits()).collect();
        let want: Vec<u64> = fc.iter().map(|v| v.to_bits()).collect();
        assert_eq!(have, want, "{}", path.display());
    }
}

#[test]
fn bounded_recording_and_npy_equal_the_full_run() {
    let dir = tmp("complete");
    for spec in specs(None) {
        check_against_full(&spec, &dir, false);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs that leave a state bound of 0.5 stop early: the recording ends where they stopped
/// and the `.npy` files hold exactly the instants recorded.
#[test]
fn stopped_runs_keep_what_they_recorded() {
    let dir = tmp("stopped");
    let mut stopped = 0;
    for spec in specs(Some(0.5)) {
        let full = execute(&spec, Recording::default(), &RunOptions::default()).unwrap();
        stopped += usize::from(full.failure.is_some());
        check_against_full(&spec, &dir, full.failure.is_some());
    }
    assert!(stopped > 0, "some runs stop at the bound");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A study's record (metrics and error profile computed online, no trajectory) equals the
/// metrics and profile of the full trajectory, for complete and stopped runs.
#[test]
fn study_records_equal_the_full_trajectory() {
    for spec in specs(None).into_iter().chain(specs(Some(0.5))) {
        let full = execute(&spec, Recording::default(), &RunOptions::default()).unwrap();
        let job = Job {
            index: 3,
            values: Vec::new(),
            labels: (spec.case().to_string(), spec.condition),
            spec: Ok(spec.clone()),
        };
        let r = study::record(&job, &|_| {});
        assert_eq!(
            r.metrics.unwrap().to_bits(),
            Metrics::of(&full.trajectory).to_bits()
        );
        let want = ErrorProfile::of(
            full.trajectory.error(),
            spec.experiment.steps,
            spec.experiment.ts,
        );
        let got = r.profile.unwrap();
        assert_eq!(got.horizon.to_bits(), want.horizon.to_bits());
        let b = |p: &ErrorProfile| p.rms.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(b(&got), b(&want), "{}", spec.stem());
        assert_eq!(r.failure.is_some(), full.failure.is_some());
    }
}

/// A run killed while it streamed its `.npy` files leaves their temporary files behind
/// (`x1.npy.tmp-<pid>-<n>`, as large as what it had written); the next run into the same
/// folder removes them, and keeps files that are not temporaries.
#[test]
fn a_killed_runs_npy_temporaries_are_removed_by_the_next_run() {
    let dir = tmp("stale-npy");
    let spec = Scenario::main().runs().unwrap().remove(0);
    let run_dir = dir.join(spec.stem());
    std::fs::create_dir_all(&run_dir).unwrap();
    // A process id above Linux's pid_max, so never a live process.
    let stale = run_dir.join("x1.npy.tmp-4194305-1");
    std::fs::write(&stale, b"half a column").unwrap();
    // Killed an hour ago (a temporary file written in the last seconds may be a live
    // writer's that has not locked it yet, and is left).
    std::fs::File::options()
        .write(true)
        .open(&stale)
        .unwrap()
        .set_modified(std::time::SystemTime::now() - std::time::Duration::from_secs(3600))
        .unwrap();
    let kept = run_dir.join("notes.txt");
    std::fs::write(&kept, b"mine").unwrap();
    let npy = NpyStreams::create(&run_dir, &spec.signals).unwrap();
    assert!(!stale.exists(), "the stale temporary is still there");
    assert!(kept.exists());
    drop(npy);
    let _ = std::fs::remove_dir_all(&dir);
}
