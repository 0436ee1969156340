//! Studies: determinism across threads and shards, resume, and the baselines' sanity.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use deadzone::run::execute_all;
use deadzone::scenario::{CompensatorKind, Condition, MembershipKind, Scenario};
use deadzone::study::{self, compare, montecarlo, sweep, Shard};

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
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        study::write_definition(dir, s, false).unwrap();
        let records = study::run_jobs(dir, &jobs, shard, false, &|_| {}).unwrap();
        if shard.count == 1 {
            montecarlo::write(dir, s, &records).unwrap();
        }
    });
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
    let (sc, records) = study::merge(&merged, &[s0.clone(), s1.clone()]).unwrap();
    montecarlo::write(&merged, &sc, &records).unwrap();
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

#[test]
fn resume_skips_recorded_runs_and_ignores_half_written_files() {
    let s = Scenario::from_toml(MC).unwrap();
    let jobs = montecarlo::plan(&s).unwrap();
    let (full, part) = (tmp("full"), tmp("part"));
    let all = study::run_jobs(&full, &jobs, Shard::ALL, false, &|_| {}).unwrap();
    // An interrupted study: some runs recorded, a temporary file left behind.
    study::run_jobs(&part, &jobs, Shard::parse("0/3").unwrap(), false, &|_| {}).unwrap();
    std::fs::write(
        study::record_path(&part, 1).with_extension("json.tmp-1"),
        b"{ half",
    )
    .unwrap();
    // Mark a recorded run, so that we can see it is not run again.
    let p0 = study::record_path(&part, 0);
    let mut r0: study::RunRecord = serde_json::from_slice(&std::fs::read(&p0).unwrap()).unwrap();
    r0.values[0].0 = "marked".into();
    std::fs::write(&p0, serde_json::to_vec(&r0).unwrap()).unwrap();
    let resumed = study::run_jobs(&part, &jobs, Shard::ALL, true, &|_| {}).unwrap();
    assert_eq!(resumed[0].values[0].0, "marked");
    assert_eq!(resumed.len(), all.len());
    assert_eq!(resumed[1..], all[1..]);
    assert_eq!(study::read_records(&part).unwrap().len(), all.len());
    std::fs::remove_dir_all(full).unwrap();
    std::fs::remove_dir_all(part).unwrap();
}

#[test]
fn a_failing_grid_point_is_recorded_and_the_sweep_goes_on() {
    let s = Scenario::from_toml(
        "case = \"flex\"\ncondition = \"dz\"\nhorizon = 18.0\n[[sweep]]\nfield = \"plant.I\"\nvalues = [1.5, -1.0, 2.0]\n",
    )
    .unwrap();
    let jobs = sweep::plan(&s).unwrap();
    let dir = tmp("sweep");
    let records = study::run_jobs(&dir, &jobs, Shard::ALL, false, &|_| {}).unwrap();
    assert_eq!(records.len(), 3);
    assert!(records[0].ok() && records[2].ok());
    assert!(!records[1].ok() && records[1].failure.as_ref().unwrap().contains("plant.I"));
    let files = sweep::write(&dir, &s, &records, "rms").unwrap();
    assert!(files.iter().any(|f| f.ends_with("sweep_rms.png")));
    let csv = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4);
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
                .find(|r| r.outcome.spec.case == case && r.label == label)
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
            assert!((a - b).abs() <= 1e-6 * a, "{case}: {a:e} vs {b:e}");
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
        let nodz = if o.spec.case == "flex" {
            4.749e-5
        } else {
            1.654e-6
        };
        assert!(
            m.rms_last20 < 2.0 * nodz,
            "{}: {:e}",
            o.spec.case,
            m.rms_last20
        );
    }
}
