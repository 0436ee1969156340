//! Studies: determinism across threads and shards, resume, and the baselines' sanity.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use deadzone::run::execute_all;
use deadzone::scenario::{CompensatorKind, Condition, MembershipKind, Scenario};
use deadzone::study::{
    self, compare, montecarlo, sweep, Metric, Shard, Start, StudyError, StudyFolder, StudyKind,
};

const MC: &str = r#"
name = "mc"
case = "flex"
condition = "dzcomp"
horizon = 18.0

[montecarlo]
runs = 6
seed = 42
keep_worst = 1

[[montecarlo.vary]]
field = "deadzone.d_plus"
uniform = [0.1, 0.3]

[[montecarlo.vary]]
field = "plant.ke"
normal = { mean = 10.0, sd = 0.01, min = 9.97, max = 10.03 }
"#;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dz-studies-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Every file under `dir`, by relative path, with its bytes.
fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

fn run_mc(dir: &Path, s: &Scenario, shard: Shard, threads: usize) {
    let jobs = montecarlo::plan(s).unwrap();
    let go = || {
        let folder = StudyFolder::open(dir, StudyKind::MonteCarlo, s, Start::Fresh).unwrap();
        let records = folder.run_jobs(&jobs, shard, &|_| {}).unwrap();
        if shard.count == 1 {
            montecarlo::write(dir, s, &records).unwrap();
        }
    };
    // Without the feature `parallel` every run is on this thread, whatever `threads` says.
    #[cfg(feature = "parallel")]
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(go);
    #[cfg(not(feature = "parallel"))]
    {
        let _ = threads;
        go();
    }
}

#[test]
fn monte_carlo_is_identical_across_threads_and_shards() {
    let s = Scenario::from_toml(MC).unwrap();
    let (one, two) = (tmp("one"), tmp("two"));
    run_mc(&one, &s, Shard::ALL, 1);
    run_mc(&two, &s, Shard::ALL, 2);
    let (a, b) = (files(&one), files(&two));
    assert!(a.len() > 10, "{:?}", a.keys());
    assert_eq!(a, b, "1 and 2 threads differ");

    let (s0, s1, merged) = (tmp("s0"), tmp("s1"), tmp("merged"));
    run_mc(&s0, &s, Shard::parse("0/2").unwrap(), 2);
    run_mc(&s1, &s, Shard::parse("1/2").unwrap(), 2);
    let m = study::merge(&merged, &[s0.clone(), s1.clone()]).unwrap();
    montecarlo::write(&merged, &m.scenario, &m.records).unwrap();
    drop(m);
    assert_eq!(files(&merged), a, "merged shards differ from one machine");
    // A missing shard is an error, not a partial summary.
    assert!(study::merge(&tmp("lone"), std::slice::from_ref(&s0))
        .unwrap_err()
        .to_string()
        .contains("of the study's 6 runs"));
    for d in [one, two, s0, s1, merged] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

fn open(dir: &Path, kind: StudyKind, s: &Scenario, start: Start) -> StudyFolder {
    StudyFolder::open(dir, kind, s, start).unwrap()
}

#[test]
fn resume_skips_recorded_runs_and_ignores_half_written_files() {
    let s = Scenario::from_toml(MC).unwrap();
    let jobs = montecarlo::plan(&s).unwrap();
    let (full, part) = (tmp("full"), tmp("part"));
    let all = open(&full, StudyKind::MonteCarlo, &s, Start::Fresh)
        .run_jobs(&jobs, Shard::ALL, &|_| {})
        .unwrap();
    // An interrupted study: some runs recorded, a temporary file left behind.
    open(&part, StudyKind::MonteCarlo, &s, Start::Fresh)
        .run_jobs(&jobs, Shard::parse("0/3").unwrap(), &|_| {})
        .unwrap();
    let leftover = study::record_path(&part, 1).with_extension("json.tmp-1");
    std::fs::write(&leftover, b"{ half").unwrap();
    // Mark a recorded run, so that we can see it is not run again.
    let p0 = study::record_path(&part, 0);
    let (id, mut r0) = study::RunRecord::from_json(&std::fs::read_to_string(&p0).unwrap()).unwrap();
    r0.values[0].0 = "marked".into();
    std::fs::write(&p0, r0.to_json(&id)).unwrap();
    let folder = open(&part, StudyKind::MonteCarlo, &s, Start::Resume);
    assert!(!leftover.exists(), "the leftover of another process stays");
    let resumed = folder.run_jobs(&jobs, Shard::ALL, &|_| {}).unwrap();
    assert_eq!(resumed[0].values[0].0, "marked");
    assert_eq!(resumed.len(), all.len());
    assert_eq!(resumed[1..], all[1..]);
    assert_eq!(study::read_records(&part, &id).unwrap().len(), all.len());
    drop(folder);
    std::fs::remove_dir_all(full).unwrap();
    std::fs::remove_dir_all(part).unwrap();
}

/// Issue 8: a grid point that cannot be set up has NaN widths; its record reads back, so
/// resume keeps it and merge joins it.
#[test]
fn failed_jobs_round_trip_through_resume_and_merge() {
    let s = Scenario::from_toml(
        "case = \"flex\"\ncondition = \"dz\"\nhorizon = 1.0\n[[sweep]]\nfield = \"plant.I\"\nvalues = [1.5, -1.0]\n",
    )
    .unwrap();
    let jobs = sweep::plan(&s).unwrap();
    let dir = tmp("failed");
    let folder = open(&dir, StudyKind::Sweep, &s, Start::Fresh);
    let records = folder.run_jobs(&jobs, Shard::ALL, &|_| {}).unwrap();
    assert!(records[1].d[0].is_nan() && !records[1].ok());
    let id = folder.identity().clone();
    drop(folder);
    let back = study::read_records(&dir, &id).unwrap();
    assert_eq!(back[0], records[0]);
    assert!(back[1].d.iter().all(|x| x.is_nan()) && back[1].failure == records[1].failure);
    // Resume does not run the failed job again.
    let p1 = study::record_path(&dir, 1);
    let (_, mut r1) = study::RunRecord::from_json(&std::fs::read_to_string(&p1).unwrap()).unwrap();
    r1.failure = Some("marked".into());
    std::fs::write(&p1, r1.to_json(&id)).unwrap();
    let resumed = open(&dir, StudyKind::Sweep, &s, Start::Resume)
        .run_jobs(&jobs, Shard::ALL, &|_| {})
        .unwrap();
    assert_eq!(resumed[1].failure.as_deref(), Some("marked"));
    let merged = tmp("failed-merged");
    let m = study::merge(&merged, std::slice::from_ref(&dir)).unwrap();
    assert_eq!(m.records.len(), 2);
    assert_eq!(m.records[1].failure.as_deref(), Some("marked"));
    drop(m);
    std::fs::remove_dir_all(dir).unwrap();
    std::fs::remove_dir_all(merged).unwrap();
}

/// Issue 3: records of another study (another seed) are refused, with `--resume` or
/// without, and by merge; naming the folder and both identities.
#[test]
fn records_of_another_study_are_refused() {
    let a = Scenario::from_toml(MC).unwrap();
    let mut b = a.clone();
    b.montecarlo.as_mut().unwrap().seed = 43;
    let dir = tmp("mixed");
    let folder = open(&dir, StudyKind::MonteCarlo, &a, Start::Fresh);
    let id_a = folder.identity().clone();
    folder
        .run_jobs(
            &montecarlo::plan(&a).unwrap(),
            Shard::parse("0/3").unwrap(),
            &|_| {},
        )
        .unwrap();
    drop(folder);
    let id_b = study::Identity::of(StudyKind::MonteCarlo, &b.to_toml());
    for start in [Start::Fresh, Start::Resume] {
        let e = StudyFolder::open(&dir, StudyKind::MonteCarlo, &b, start).unwrap_err();
        let text = e.to_string();
        assert!(matches!(e, StudyError::Foreign { .. }), "{e}");
        assert!(
            text.contains(&dir.display().to_string())
                && text.contains(id_a.as_str())
                && text.contains(id_b.as_str()),
            "{text}"
        );
    }
    // Even when the manifest says B (a folder from before manifests, or edited by hand).
    std::fs::copy(dir.join("manifest.json"), dir.join("a.json")).unwrap();
    let b_dir = tmp("mixed-b");
    drop(open(&b_dir, StudyKind::MonteCarlo, &b, Start::Fresh));
    std::fs::copy(b_dir.join("manifest.json"), dir.join("manifest.json")).unwrap();
    let e = StudyFolder::open(&dir, StudyKind::MonteCarlo, &b, Start::Resume).unwrap_err();
    assert!(e.to_string().contains("/runs/0000"), "{e}");
    let e = study::merge(&tmp("mixed-m"), &[b_dir.clone(), dir.clone()]).unwrap_err();
    assert!(
        e.to_string().contains("is not the study of manifest.json"),
        "{e}"
    );
    // Asked to, B replaces A.
    drop(open(&dir, StudyKind::MonteCarlo, &b, Start::Overwrite));
    assert!(!dir.join("runs").exists() && !dir.join("a.json").exists());
    for d in [dir, b_dir] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn a_failing_grid_point_is_recorded_and_the_sweep_goes_on() {
    let s = Scenario::from_toml(
        "case = \"flex\"\ncondition = \"dz\"\nhorizon = 18.0\n[[sweep]]\nfield = \"plant.I\"\nvalues = [1.5, -1.0, 2.0]\n",
    )
    .unwrap();
    let jobs = sweep::plan(&s).unwrap();
    let dir = tmp("sweep");
    let folder = open(&dir, StudyKind::Sweep, &s, Start::Fresh);
    let records = folder.run_jobs(&jobs, Shard::ALL, &|_| {}).unwrap();
    assert_eq!(records.len(), 3);
    assert!(records[0].ok() && records[2].ok());
    assert!(!records[1].ok() && records[1].failure.as_ref().unwrap().contains("plant.I"));
    let files = sweep::write(&dir, &s, &records, Metric::Rms).unwrap();
    assert!(files.iter().any(|f| f.ends_with("sweep_rms.png")));
    let csv = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4);
    drop(folder);
    std::fs::remove_dir_all(dir).unwrap();
    // A typo in a field is an error before anything runs.
    let bad =
        Scenario::from_toml("[[sweep]]\nfield = \"plant.inertia\"\nvalues = [1.0]\n").unwrap();
    assert!(sweep::plan(&bad)
        .unwrap_err()
        .to_string()
        .contains("plant.inertia"));
}

/// The fixed inverse with the true widths undoes the deadzone exactly (v = w ± d lands on the
/// outer branch, so u = w): it tracks like the run without deadzone, to rounding.
#[test]
fn fixed_true_inverse_matches_no_deadzone() {
    let runs = compare::compare(&Scenario::main(), &|_| {}).unwrap();
    for case in ["flex", "flexdamp"] {
        let get = |label: &str| {
            &runs
                .iter()
                .find(|r| r.outcome.spec.case() == case && r.label == label)
                .unwrap()
                .outcome
                .metrics
        };
        let (nodz, ideal) = (get("no deadzone"), get("fixed inverse, true widths"));
        for (a, b) in [
            (nodz.rms, ideal.rms),
            (nodz.max_abs, ideal.max_abs),
            (nodz.rms_last20, ideal.rms_last20),
        ] {
            // Measured: 2e-12 relative (v = w ± d and u = v ∓ d round once each per step).
            assert!((a - b).abs() <= 2e-11 * a, "{case}: {a:e} vs {b:e}");
        }
    }
}

/// The adaptive compensator with smooth (tanh) memberships converges on `main`.
#[test]
fn smooth_compensator_converges_on_main() {
    let mut s = Scenario::main();
    s.condition = vec![Condition::Dzcomp];
    s.compensator.membership = MembershipKind::Tanh;
    s.compensator.epsilon = 0.01;
    assert_eq!(s.compensator.kind, CompensatorKind::Adaptive);
    for o in execute_all(&s.runs().unwrap(), &|_| {}).unwrap() {
        let m = &o.metrics;
        assert!(o.failure.is_none());
        assert!(
            (m.final_dhat_plus - 0.2).abs() < 0.01 && (m.final_dhat_minus - 0.2).abs() < 0.01,
            "{m:?}"
        );
        let nodz = if o.spec.case() == "flex" {
            4.749e-5
        } else {
            1.654e-6
        };
        assert!(
            m.rms_last20 < 2.0 * nodz,
            "{}: {:e}",
            o.spec.case(),
            m.rms_last20
        );
    }
}
