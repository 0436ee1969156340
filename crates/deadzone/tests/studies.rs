//! Studies: determinism across threads and shards, resume, and the baselines' sanity.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use deadzone::run::{self, execute_all, RunOptions};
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

/// Replaces the line of `r.index` in the record file of `dir` by `r`.
fn replace_line(dir: &Path, id: &study::Identity, r: &study::RunRecord) {
    let path = study::record_path(dir);
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            let (_, old) = study::RunRecord::from_json(l).unwrap();
            if old.index == r.index {
                r.to_json(id)
            } else {
                l.to_string()
            }
        })
        .collect();
    assert!(lines.iter().any(|l| l.contains("marked")));
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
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
    let leftover = study::record_path(&part).with_extension("jsonl.tmp-1-0");
    std::fs::write(&leftover, b"{ half").unwrap();
    // Mark a recorded run, so that we can see it is not run again.
    let id = study::Identity::of(StudyKind::MonteCarlo, &s.to_toml());
    let mut r0 = study::read_records(&part, &id).unwrap()[0].clone();
    r0.values[0].0 = "marked".into();
    replace_line(&part, &id, &r0);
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
    let mut r1 = back[1].clone();
    r1.failure = Some("marked".into());
    replace_line(&dir, &id, &r1);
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
    assert!(
        e.to_string().contains("the record on line 1 of ")
            && e.to_string().contains("runs/records.jsonl"),
        "{e}"
    );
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
    for o in execute_all(&s.runs().unwrap(), &run::full, &RunOptions::default()).unwrap() {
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

/// A short Monte Carlo study of `runs` draws.
fn short_mc(runs: usize) -> Scenario {
    let mut s = Scenario::from_toml(MC).unwrap();
    s.horizon = 2.0;
    s.montecarlo.as_mut().unwrap().runs = runs;
    s
}

/// Issue 12: a record file chopped in the middle of a line (a kill while a record was being
/// written) resumes into the folder of an uninterrupted run, byte for byte; the torn line is
/// cut away before anything is appended.
#[test]
fn a_torn_last_line_is_cut_away_and_resumed() {
    let s = short_mc(8);
    let (full, part) = (tmp("torn-full"), tmp("torn-part"));
    run_mc(&full, &s, Shard::ALL, 2);
    let reference = files(&full);
    let lines: Vec<String> = std::fs::read_to_string(study::record_path(&full))
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(lines.len(), 8, "one line a run");
    // Five runs finished out of order, the sixth half written.
    drop(open(&part, StudyKind::MonteCarlo, &s, Start::Fresh));
    let order = [6, 1, 4, 0, 3];
    let mut text: String = order.iter().map(|&k| format!("{}\n", lines[k])).collect();
    let whole = text.len() as u64;
    text += &lines[5][..lines[5].len() / 2];
    std::fs::create_dir_all(part.join("runs")).unwrap();
    std::fs::write(study::record_path(&part), &text).unwrap();
    let id = study::Identity::of(StudyKind::MonteCarlo, &s.to_toml());
    let read = study::read_records(&part, &id).unwrap();
    assert_eq!(
        read.iter().map(|r| r.index).collect::<Vec<_>>(),
        [0, 1, 3, 4, 6]
    );
    let folder = open(&part, StudyKind::MonteCarlo, &s, Start::Resume);
    let len = std::fs::metadata(study::record_path(&part)).unwrap().len();
    assert_eq!(len, whole, "the torn line is not cut away");
    let jobs = montecarlo::plan(&s).unwrap();
    let records = folder.run_jobs(&jobs, Shard::ALL, &|_| {}).unwrap();
    assert_eq!(records.len(), 8);
    montecarlo::write(&part, &s, &records).unwrap();
    drop(folder);
    assert_eq!(files(&part), reference);
    for d in [full, part] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// A malformed line that is not the last, and a line of another study, are errors that name
/// the file and the line.
#[test]
fn a_bad_line_is_an_error_naming_file_and_line() {
    let s = short_mc(4);
    let dir = tmp("bad-line");
    run_mc(&dir, &s, Shard::ALL, 1);
    let path = study::record_path(&dir);
    let good = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = good.lines().collect();
    let id = study::Identity::of(StudyKind::MonteCarlo, &s.to_toml());
    // Line 2 cut short (with its newline): not a torn last line.
    let chopped = format!("{}\n{}\n{}\n", lines[0], &lines[1][..40], lines[2]);
    std::fs::write(&path, chopped).unwrap();
    for start in [Start::Fresh, Start::Resume] {
        let e = StudyFolder::open(&dir, StudyKind::MonteCarlo, &s, start).unwrap_err();
        assert!(
            matches!(e, StudyError::NotARecordLine { line: 2, .. }),
            "{e}"
        );
        let text = e.to_string();
        assert!(
            text.starts_with(&format!("{}, line 2: not a run record", path.display())),
            "{text}"
        );
    }
    assert!(study::read_records(&dir, &id).is_err());
    // Line 3 of another study (another seed).
    let other = study::Identity::of(StudyKind::MonteCarlo, "another");
    let foreign = lines[2].replace(id.as_str(), other.as_str());
    std::fs::write(&path, format!("{}\n{}\n{foreign}\n", lines[0], lines[1])).unwrap();
    let e = StudyFolder::open(&dir, StudyKind::MonteCarlo, &s, Start::Resume).unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, StudyError::Foreign { .. }), "{e}");
    assert!(
        text.contains(&format!("the record on line 3 of {}", path.display()))
            && text.contains(other.as_str()),
        "{text}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// Issue 12: 64 short runs as 16 shards: 16 record files, merged byte-identical to one
/// machine's run of the whole study (records in index order, summary, CSV, figures).
#[test]
fn sixteen_shards_merge_into_one_machines_folder() {
    let s = short_mc(64);
    let one = tmp("64-one");
    run_mc(&one, &s, Shard::ALL, 2);
    let reference = files(&one);
    let shards: Vec<PathBuf> = (0..16).map(|i| tmp(&format!("64-s{i}"))).collect();
    for (i, d) in shards.iter().enumerate() {
        run_mc(
            d,
            &s,
            Shard {
                index: i,
                count: 16,
            },
            2,
        );
        let runs: Vec<_> = std::fs::read_dir(d.join("runs"))
            .unwrap()
            .flatten()
            .collect();
        assert_eq!(runs.len(), 1, "one record file a shard");
        let text = std::fs::read_to_string(study::record_path(d)).unwrap();
        assert_eq!(text.lines().count(), 4);
    }
    let merged = tmp("64-merged");
    let m = study::merge(&merged, &shards).unwrap();
    assert_eq!(m.records.len(), 64);
    montecarlo::write(&merged, &m.scenario, &m.records).unwrap();
    drop(m);
    let got = files(&merged);
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        reference.keys().collect::<Vec<_>>()
    );
    for (k, v) in &reference {
        assert!(got[k] == *v, "{} differs", k.display());
    }
    let text = String::from_utf8(reference[Path::new("runs/records.jsonl")].clone()).unwrap();
    let indices: Vec<usize> = text
        .lines()
        .map(|l| study::RunRecord::from_json(l).unwrap().1.index)
        .collect();
    assert_eq!(indices, (0..64).collect::<Vec<_>>());
    for d in shards.into_iter().chain([one, merged]) {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// The runs of a study read their reference model's trajectory from a tape computed once
/// for the runs that share it (`sim::Tapes`): their records are those of runs that integrate
/// it themselves, bit for bit, for the paper's controller, the robust mode and PID, at one
/// and at two RK4 sub-steps, and for a plant written as text.
#[test]
fn shared_reference_tapes_change_no_bit() {
    let arm = MC
        .replace("case = \"flex\"", "case = [\"flex\", \"flexdamp\"]")
        .replace(
            "condition = \"dzcomp\"",
            "condition = [\"dzcomp\", \"robust\", \"pid\"]",
        );
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../bench/montecarlo_text.toml"
    ))
    .unwrap();
    for (toml, substeps) in [(&arm, 1), (&arm, 2), (&text, 1)] {
        let mut s = Scenario::from_toml(toml).unwrap();
        s.horizon = 1.5;
        s.sim.substeps = substeps;
        s.montecarlo.as_mut().unwrap().runs = 3;
        let jobs = montecarlo::plan(&s).unwrap();
        let tapes = study::tapes_for(&jobs);
        let never = std::sync::atomic::AtomicBool::new(false);
        let shared: Vec<_> = jobs
            .iter()
            .map(|j| study::record_shared(j, &|_| {}, &never, &tapes).unwrap())
            .collect();
        let cases = if toml == &text { 1 } else { 2 };
        assert_eq!(
            tapes.made(),
            cases,
            "one tape a case, shared by its draws and conditions"
        );
        assert_eq!(
            tapes.live_bytes(),
            0,
            "every tape dropped after its last run"
        );
        let alone: Vec<_> = jobs.iter().map(|j| study::record(j, &|_| {})).collect();
        assert!(alone.iter().all(|r| r.metrics.is_some()));
        assert_eq!(format!("{shared:?}"), format!("{alone:?}"));
    }
}

/// The two encoders of the arm (issue 29), short runs through the Kalman filter and a delay.
const ENCODERS: &str = r#"
name = "res"
case = "flex"
condition = "dzcomp"
horizon = 0.5

[[sensors.channel]]
name = "link encoder"
of = "x1"
counts = 65536
rate = "x2"

[[sensors.channel]]
name = "motor encoder"
of = "x3"
counts = 65536
rate = "x4"

[actuator]
delay = 1

[estimator]
kind = "ekf"
"#;

/// Runs the sweep of `text` into a fresh folder: the summary's header and rows (split at
/// commas: the columns read here come before any quoted text), and the files written.
fn resolution_sweep(name: &str, text: &str) -> (Vec<String>, Vec<Vec<String>>, Vec<PathBuf>) {
    let s = Scenario::from_toml(text).unwrap();
    let jobs = sweep::plan(&s).unwrap();
    let dir = tmp(name);
    let folder = open(&dir, StudyKind::Sweep, &s, Start::Fresh);
    let records = folder.run_jobs(&jobs, Shard::ALL, &|_| {}).unwrap();
    assert!(records.iter().all(|r| r.ok()), "{records:?}");
    let files = sweep::write(&dir, &s, &records, Metric::RmsLast20).unwrap();
    let csv = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    let mut lines = csv
        .lines()
        .map(|l| l.split(',').map(String::from).collect());
    let header: Vec<String> = lines.next().unwrap();
    let rows = lines.collect();
    drop(folder);
    std::fs::remove_dir_all(&dir).unwrap();
    let names = files
        .iter()
        .map(|f| f.strip_prefix(&dir).unwrap().into())
        .collect();
    (header, rows, names)
}

/// Issue 29: a sweep over both encoders' counts on one axis sets both fields (a column
/// each) and writes the link encoder's floor `q/√12`, `q = 2π/counts` (x1 is the output), in
/// `summary.csv`, with the log–log figures that draw it; a sweep of the motor encoder alone
/// has no floor and says why; with a second axis the heat maps and a floor figure per case
/// and condition are written.
#[test]
fn a_resolution_sweep_writes_the_quantization_floor() {
    let col = |h: &[String], name: &str| h.iter().position(|c| c == name).unwrap();
    let floor_of = |counts: f64| 2.0 * std::f64::consts::PI / counts / 12f64.sqrt();
    let linked = format!(
        "{ENCODERS}[[sweep]]\nfield = [\"sensors.channel[0].counts\", \"sensors.channel[1].counts\"]\nvalues = [1024, 65536]\n"
    );
    let s = Scenario::from_toml(&linked).unwrap();
    assert_eq!(
        sweep::axis_label(&s, 0),
        "sensors.channel[0].counts = sensors.channel[1].counts [counts/rev]"
    );
    let floor = sweep::SweepFloor::of(&s).unwrap();
    assert_eq!(floor.at(65536.0), Some(floor_of(65536.0)));
    assert!(floor.drawn_for(Metric::RmsLast20).is_ok());
    let why = floor.drawn_for(Metric::MaxAbs).unwrap_err();
    assert!(why.contains("max_abs is not an RMS of e"), "{why}");
    let (h, rows, files) = resolution_sweep("res-linked", &linked);
    let (link, motor) = (
        col(&h, "sensors.channel[0].counts"),
        col(&h, "sensors.channel[1].counts"),
    );
    let (floor, source) = (
        col(&h, "quantization_floor"),
        col(&h, "quantization_floor_of"),
    );
    assert_eq!(h.last().unwrap(), "failure");
    assert_eq!(rows.len(), 2);
    for (row, counts) in rows.iter().zip([1024.0, 65536.0]) {
        assert_eq!(row[link].parse::<f64>().unwrap(), counts);
        assert_eq!(row[motor], row[link]);
        let f: f64 = row[floor].parse().unwrap();
        assert!((f / floor_of(counts) - 1.0).abs() < 1e-15, "{f}");
        assert!(
            row[source].contains("sensors.channel[0] (link encoder)"),
            "{row:?}"
        );
    }
    assert!((rows[1][floor].parse::<f64>().unwrap() - 2.7676e-5).abs() < 1e-9);
    for f in ["sweep_rms_last20.png", "sweep_rms_last20_flex_log.svg"] {
        assert!(files.iter().any(|p| p.ends_with(f)), "{f}: {files:?}");
    }
    // The motor encoder measures x3, not the output: no floor, and why.
    let motor_only =
        format!("{ENCODERS}[[sweep]]\nfield = \"sensors.channel[1].counts\"\nvalues = [1024]\n");
    let (h, rows, _) = resolution_sweep("res-motor", &motor_only);
    assert_eq!(rows[0][col(&h, "quantization_floor")], "");
    let why = rows[0][col(&h, "quantization_floor")..].join(",");
    assert!(
        why.contains("none: sensors.channel[1] (motor encoder) measures x3, not the output y = x1"),
        "{why}"
    );
    // Two axes: the floor follows the resolution axis, whichever it is.
    let two = format!(
        "{ENCODERS}[[sweep]]\nfield = \"deadzone.d_plus\"\nvalues = [0.1, 0.2]\n[[sweep]]\nfield = [\"sensors.channel[0].counts\", \"sensors.channel[1].counts\"]\nvalues = [1024, 65536]\n"
    );
    let (h, rows, files) = resolution_sweep("res-two", &two);
    assert_eq!(rows.len(), 4);
    for row in &rows {
        let counts: f64 = row[col(&h, "sensors.channel[0].counts")].parse().unwrap();
        let f: f64 = row[col(&h, "quantization_floor")].parse().unwrap();
        assert!((f / floor_of(counts) - 1.0).abs() < 1e-15);
    }
    for f in [
        "sweep_rms_last20_flex_dzcomp.png",
        "sweep_rms_last20_flex_dzcomp_log.png",
    ] {
        assert!(files.iter().any(|p| p.ends_with(f)), "{f}: {files:?}");
    }
}

/// A list of fields on one axis is checked by name: empty, a field twice, a field of
/// another axis, and a misspelt one are refused, naming the entry.
#[test]
fn linked_sweep_fields_are_checked_by_name() {
    let axis = |fields: &str| format!("{ENCODERS}[[sweep]]\nfield = {fields}\nvalues = [1024]\n");
    let parse = |t: &str| Scenario::from_toml(t).map(|_| ()).unwrap_err().to_string();
    assert!(parse(&axis("[]")).contains("names no field"));
    let e = parse(&axis(
        "[\"sensors.channel[0].counts\", \"sensors.channel[0].counts\"]",
    ));
    assert!(e.contains("listed twice"), "{e}");
    let plan = |t: &str| {
        sweep::plan(&Scenario::from_toml(t).unwrap())
            .unwrap_err()
            .to_string()
    };
    let e = plan(&axis(
        "[\"sensors.channel[0].counts\", \"sensors.channel[1].count\"]",
    ));
    assert!(
        e.starts_with("sweep[0].field[1]: ") && e.contains("counts"),
        "{e}"
    );
    let e = plan(&format!(
        "{}[[sweep]]\nfield = \"sensors.channel[1].counts\"\nvalues = [2048]\n",
        axis("[\"sensors.channel[0].counts\", \"sensors.channel[1].counts\"]")
    ));
    assert!(
        e.starts_with("sweep[1].field: ") && e.contains("already swept by sweep[0].field[1]"),
        "{e}"
    );
}
