//! Cancellation: a flag set from another thread (Ctrl-C in the Python package) stops a run
//! within `PROGRESS_EVERY` control steps, keeping the rows computed until then; a run or a
//! study job not yet started does not start, and a cancelled study job writes no record.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use deadzone::recording::Recording;
use deadzone::run::{self, execute, execute_all, RunError, RunOptions, RunOutcome};
use deadzone::scenario::{RunSpec, Scenario};
use deadzone::sim::{Failure, PROGRESS_EVERY};
use deadzone::study::{self, compare, Shard, Start, StudyError, StudyFolder, StudyKind};

fn flex_dzcomp() -> RunSpec {
    Scenario::main()
        .runs()
        .unwrap()
        .into_iter()
        .find(|s| s.stem() == "flex_dzcomp")
        .unwrap()
}

/// Runs `spec`, setting the flag at the `after`-th progress report (as another thread would).
fn cancelled_after(spec: &RunSpec, after: u64) -> RunOutcome {
    let cancel = AtomicBool::new(false);
    let reports = AtomicU64::new(0);
    let progress = |_: u64| {
        if reports.fetch_add(1, Ordering::Relaxed) + 1 == after {
            cancel.store(true, Ordering::Relaxed);
        }
    };
    execute(
        spec,
        Recording::default(),
        &RunOptions::default().progress(&progress).cancel(&cancel),
    )
    .unwrap()
}

#[test]
fn a_cancelled_run_stops_at_the_next_check_and_keeps_its_rows() {
    let spec = flex_dzcomp();
    assert!(
        spec.experiment.steps > 3 * PROGRESS_EVERY,
        "the run is long enough"
    );
    let full = execute(&spec, Recording::default(), &RunOptions::default()).unwrap();
    let cut = cancelled_after(&spec, 2);
    let e = cut.failure.as_ref().expect("stopped");
    assert!(matches!(e.failure, Failure::Cancelled), "{e}");
    // Stopped at the second check: rows 0 .. 2 PROGRESS_EVERY - 1 were recorded.
    assert_eq!(e.step, 2 * PROGRESS_EVERY);
    assert_eq!(cut.trajectory.len(), 2 * PROGRESS_EVERY);
    // What it kept is the uncancelled run's, bit for bit.
    let n = cut.trajectory.len();
    assert_eq!(cut.trajectory.t[..], full.trajectory.t[..n]);
    assert_eq!(cut.trajectory.v[..], full.trajectory.v[..n]);
    assert_eq!(cut.trajectory.dhat[0][..], full.trajectory.dhat[0][..n]);
    assert_eq!(cut.trajectory.x[3][..], full.trajectory.x[3][..n]);
    assert!(e.to_string().contains("cancelled by the caller"), "{e}");
    // The report says so, with the failure.
    assert!(cut
        .report()
        .failure
        .is_some_and(|f| f.contains("cancelled")));
}

#[test]
fn a_flag_set_before_the_start_starts_nothing() {
    let spec = flex_dzcomp();
    let cancel = AtomicBool::new(true);
    let steps = AtomicU64::new(0);
    let progress = |n: u64| {
        steps.fetch_add(n, Ordering::Relaxed);
    };
    let r = execute(
        &spec,
        Recording::default(),
        &RunOptions::default().progress(&progress).cancel(&cancel),
    );
    assert!(matches!(r, Err(RunError::Cancelled)));
    let all = execute_all(
        &Scenario::main().runs().unwrap(),
        &run::full,
        &RunOptions::default().progress(&progress).cancel(&cancel),
    );
    assert!(matches!(all, Err(RunError::Cancelled)));
    assert_eq!(steps.load(Ordering::Relaxed), 0, "no step was taken");
    // An unset flag changes nothing: the same run as without one.
    let free = AtomicBool::new(false);
    let a = execute(
        &spec,
        Recording::default(),
        &RunOptions::default().progress(&|_| {}).cancel(&free),
    )
    .unwrap();
    let b = execute(&spec, Recording::default(), &RunOptions::default()).unwrap();
    assert!(a.failure.is_none());
    assert_eq!(a.metrics, b.metrics);
}

#[test]
fn a_cancelled_study_writes_no_record_of_the_cancelled_runs() {
    let s: Scenario = Scenario::from_toml(
        r#"
name = "cancel"
case = "flex"
condition = "dzcomp"
horizon = 72.0
[montecarlo]
runs = 4
seed = 1
[[montecarlo.vary]]
field = "deadzone.d_plus"
uniform = [0.1, 0.3]
"#,
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("dz-cancel-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let jobs = StudyKind::MonteCarlo.plan(&s).unwrap();
    let folder = StudyFolder::open(&dir, StudyKind::MonteCarlo, &s, Start::Fresh).unwrap();
    // Cancelled at the first progress report of any run: every run stops mid-way.
    let cancel = AtomicBool::new(false);
    let progress = |_: u64| cancel.store(true, Ordering::Relaxed);
    let r = folder.run_jobs_cancellable(&jobs, Shard::ALL, &progress, &cancel);
    assert!(matches!(r, Err(StudyError::Cancelled)), "{r:?}");
    let records = study::read_records(&dir, folder.identity()).unwrap();
    assert!(records.is_empty(), "a cancelled run is not a finished one");
    // Resumed without the flag, the study completes.
    drop(folder);
    let folder = StudyFolder::open(&dir, StudyKind::MonteCarlo, &s, Start::Resume).unwrap();
    let done = folder.run_jobs(&jobs, Shard::ALL, &|_| {}).unwrap();
    assert_eq!(done.len(), 4);
    assert!(done.iter().all(|r| r.ok()));
    let _ = std::fs::remove_dir_all(&dir);
    // A comparison stops the same way.
    let cancel = AtomicBool::new(true);
    let c = compare::compare_cancellable(&s, &|_| {}, &cancel);
    assert!(matches!(c, Err(StudyError::Cancelled)));
}
