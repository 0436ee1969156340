//! The command line as a user meets it: outputs, exit codes and error messages.

use std::path::PathBuf;
use std::process::{Command, Output};

fn deadzone(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_deadzone"))
        .args(args)
        .output()
        .expect("runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dz-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(o: &[u8]) -> String {
    String::from_utf8_lossy(o).into_owned()
}

#[test]
fn help_lists_every_command() {
    let o = deadzone(&["--help"]);
    assert!(o.status.success());
    let h = text(&o.stdout);
    // The command names as clap lists them: the first word of a line of the Commands section
    // (a bare substring test would find "run" in any sentence about runs).
    let listed: Vec<&str> = h
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    for c in [
        "paper",
        "run",
        "analyze",
        "compare",
        "sweep",
        "montecarlo",
        "merge",
    ] {
        assert!(listed.contains(&c), "{c} missing from {listed:?} in\n{h}");
    }
    let o = deadzone(&["paper", "--help"]);
    assert!(text(&o.stdout).contains("--scenario"));
}

#[test]
fn paper_writes_csv_json_figures_and_metrics() {
    let out = tmp("paper");
    let o = deadzone(&["paper", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let dir = out.join("main");
    for f in [
        "flex_nodz.csv",
        "flexdamp_dzcomp.json",
        "flex.png",
        "flex.svg",
        "flexdamp_zoom.png",
        "metrics.md",
        "scenario.toml",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let table = text(&o.stdout);
    assert!(
        table.contains("| main | flex | dzcomp | 1.161e-3 | 3.610e-5 | 6.423e-3 |"),
        "{table}"
    );
    let csv = std::fs::read_to_string(dir.join("flex_dzcomp.csv")).unwrap();
    assert!(csv.starts_with("t,x1,x2,x3,x4,y,zm1,w,v,u,dhat_plus,dhat_minus\n"));
    assert_eq!(csv.lines().count(), 72_002);
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn bad_input_is_one_clear_error() {
    let dir = tmp("bad");
    let cases = [
        ("[plant]\nI = -1.5\n", "plant.I: must be finite and > 0"),
        ("[sim]\nts = 0.0\n", "sim.ts"),
        ("horizon = 71.5005\n", "not a whole number of sim.ts"),
        ("[plant]\ninertia = 1.0\n", "unknown field `inertia`"),
        (
            "[model]\nf = [\"x2\", \"-sin(x1\"]\ng = [\"0\", \"1\"]\nh = \"x1\"\n",
            "model.f[1]: column",
        ),
    ];
    for (i, (toml, expected)) in cases.iter().enumerate() {
        let f = dir.join(format!("{i}.toml"));
        std::fs::write(&f, toml).unwrap();
        let o = deadzone(&["run", f.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
        assert!(!o.status.success());
        let e = text(&o.stderr);
        assert!(
            e.contains(expected) && e.starts_with("error:"),
            "{toml}: {e}"
        );
        assert!(!e.contains("panicked"), "{e}");
    }
    let o = deadzone(&["run", "/no/such/file.toml"]);
    assert!(!o.status.success() && text(&o.stderr).contains("cannot read scenario file"));
    std::fs::remove_dir_all(dir).unwrap();
}

/// A run that leaves the state bound stops with the time and the state, keeps its partial
/// trajectory, and the command exits non-zero.
#[test]
fn divergence_is_reported_with_time_and_partial_output() {
    let dir = tmp("div");
    let f = dir.join("div.toml");
    std::fs::write(
        &f,
        "name = \"div\"\ncase = \"flex\"\ncondition = \"nodz\"\n[sim]\nstate_bound = 0.5\n",
    )
    .unwrap();
    let o = deadzone(&["run", f.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(
        e.contains("simulation stopped at t = ") && e.contains("exceeds the bound"),
        "{e}"
    );
    let csv = std::fs::read_to_string(dir.join("div/flex_nodz.csv")).unwrap();
    let rows = csv.lines().count();
    assert!(rows > 10 && rows < 72_000, "{rows}");
    let json = std::fs::read_to_string(dir.join("div/flex_nodz.json")).unwrap();
    assert!(json.contains("\"status\": \"failed\""));
    std::fs::remove_dir_all(dir).unwrap();
}

/// α(x) = x1 − 1 vanishes when the output reaches 1: the run stops there, saying so.
#[test]
fn singular_alpha_is_reported() {
    let dir = tmp("sing");
    let f = dir.join("sing.toml");
    std::fs::write(
        &f,
        "name = \"sing\"\ncondition = \"nodz\"\nhorizon = 6.0\n[reference]\nperiod = 6.0\na = 2.0\n[design]\nalpha_min = 1e-3\n[model]\nf = [\"0\"]\ng = [\"x1 - 1\"]\nh = \"x1\"\n",
    )
    .unwrap();
    let o = deadzone(&["run", f.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(
        e.contains("singular") && e.contains("simulation stopped at t = "),
        "{e}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn analyze_gives_a_verdict() {
    let o = deadzone(&["analyze", "flexdamp"]);
    assert!(o.status.success());
    let t = text(&o.stdout);
    assert!(
        t.contains("relative degree at x0    3") && t.contains("-142.857143"),
        "{t}"
    );
    assert!(t.contains("verdict: the method applies: partial feedback linearization"));
}

// ---- Study folders: records that round-trip, identity, lock, temp files, kills. ----

/// A short Monte Carlo study whose draws of `plant.I` are sometimes negative, so that some
/// jobs fail at set-up (NaN widths in their records).
fn study_file(dir: &std::path::Path, seed: u64, runs: usize) -> PathBuf {
    let f = dir.join(format!("mc-{seed}-{runs}.toml"));
    std::fs::write(
        &f,
        format!(
            "name = \"k\"\ncase = \"flex\"\ncondition = \"dzcomp\"\nhorizon = 1.0\n\
             [montecarlo]\nruns = {runs}\nseed = {seed}\nkeep_worst = 1\n\
             [[montecarlo.vary]]\nfield = \"deadzone.d_plus\"\nuniform = [0.1, 0.3]\n\
             [[montecarlo.vary]]\nfield = \"plant.I\"\nuniform = [-0.5, 2.0]\n"
        ),
    )
    .unwrap();
    f
}

/// Every file under `dir`, by relative path, with its bytes.
fn tree(dir: &std::path::Path) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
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

fn records_in(dir: &std::path::Path) -> usize {
    std::fs::read_dir(dir.join("runs"))
        .map(|d| {
            d.flatten()
                .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
                .count()
        })
        .unwrap_or(0)
}

/// Issue 8: a job whose set-up fails is recorded with NaN widths; its record reads back, so
/// `merge` joins it and `--resume` does not run it again.
#[test]
fn failed_jobs_survive_merge_and_resume() {
    let dir = tmp("failed");
    let f = study_file(&dir, 3, 8);
    let (f, d) = (f.to_str().unwrap(), dir.to_str().unwrap());
    let study = dir.join("k/montecarlo");
    let o = deadzone(&["montecarlo", f, "--out", d]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let summary = text(&o.stdout);
    assert!(summary.contains("Failed runs"), "no failed job: {summary}");
    // Shards and merge.
    for i in ["0", "1"] {
        let out = dir.join(format!("shard{i}"));
        let o = deadzone(&[
            "montecarlo",
            f,
            "--out",
            out.to_str().unwrap(),
            "--shard",
            &format!("{i}/2"),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
    }
    let merged = dir.join("merged");
    let o = deadzone(&[
        "merge",
        "--out",
        merged.to_str().unwrap(),
        dir.join("shard0/k/montecarlo").to_str().unwrap(),
        dir.join("shard1/k/montecarlo").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "merge: {}", text(&o.stderr));
    for name in ["summary.csv", "stats.csv", "summary.md"] {
        assert_eq!(
            std::fs::read(merged.join(name)).unwrap(),
            std::fs::read(study.join(name)).unwrap(),
            "{name}"
        );
    }
    // Resume runs nothing again: every record, failed ones included, stays as it is.
    let before = tree(&study.join("runs"));
    let stamp = |p: &std::path::Path| std::fs::metadata(p).unwrap().modified().unwrap();
    let times: Vec<_> = before
        .keys()
        .map(|k| stamp(&study.join("runs").join(k)))
        .collect();
    let o = deadzone(&["montecarlo", f, "--out", d, "--resume"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let after: Vec<_> = before
        .keys()
        .map(|k| stamp(&study.join("runs").join(k)))
        .collect();
    assert_eq!(times, after, "--resume rewrote records");
    assert_eq!(text(&o.stdout), summary);
    std::fs::remove_dir_all(dir).unwrap();
}

/// Issue 3: study B run into the folder of a finished study A (different seed) must not mix
/// their records, neither at its start nor on `--resume`.
#[test]
fn a_folder_of_another_study_is_refused() {
    let dir = tmp("foreign");
    let (a, b) = (study_file(&dir, 1, 6), study_file(&dir, 2, 6));
    let d = dir.to_str().unwrap();
    let o = deadzone(&["montecarlo", a.to_str().unwrap(), "--out", d]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // B, partly run (one shard) into A's folder, then resumed.
    let o = deadzone(&[
        "montecarlo",
        b.to_str().unwrap(),
        "--out",
        d,
        "--shard",
        "0/2",
    ]);
    assert!(!o.status.success(), "B ran into A's folder");
    let e = text(&o.stderr);
    assert!(
        e.contains("another study") && e.contains("--overwrite"),
        "{e}"
    );
    let o = deadzone(&["montecarlo", b.to_str().unwrap(), "--out", d, "--resume"]);
    assert!(!o.status.success(), "B resumed from A's records");
    let e = text(&o.stderr);
    assert!(
        e.contains("another study") && e.contains("k/montecarlo"),
        "{e}"
    );
    // Asked explicitly, B replaces A.
    let o = deadzone(&["montecarlo", b.to_str().unwrap(), "--out", d, "--overwrite"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let fresh = dir.join("fresh");
    let o = deadzone(&[
        "montecarlo",
        b.to_str().unwrap(),
        "--out",
        fresh.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(
        tree(&dir.join("k/montecarlo")),
        tree(&fresh.join("k/montecarlo"))
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// Issue 4: two studies into the same folder at once: one writes, the other refuses.
#[test]
fn two_writers_at_once_one_is_refused() {
    let dir = tmp("race");
    let f = study_file(&dir, 4, 200);
    let spawn = || {
        Command::new(env!("CARGO_BIN_EXE_deadzone"))
            .args([
                "montecarlo",
                f.to_str().unwrap(),
                "--out",
                dir.to_str().unwrap(),
            ])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (p, q) = (spawn(), spawn());
    let (p, q) = (p.wait_with_output().unwrap(), q.wait_with_output().unwrap());
    let ok = [&p, &q].iter().filter(|o| o.status.success()).count();
    assert_eq!(ok, 1, "{}\n{}", text(&p.stderr), text(&q.stderr));
    let loser = if p.status.success() { &q } else { &p };
    let e = text(&loser.stderr);
    assert!(
        e.contains("another deadzone process (pid ") && e.contains("is writing to"),
        "{e}"
    );
    assert!(!dir.join("k/montecarlo/.lock").exists());
    std::fs::remove_dir_all(dir).unwrap();
}

/// `--metric` is checked before anything runs, and the error lists the valid names.
#[test]
fn a_metric_typo_fails_before_any_run() {
    let dir = tmp("metric");
    let f = dir.join("s.toml");
    std::fs::write(
        &f,
        "name = \"s\"\ncase = \"flex\"\ncondition = \"dz\"\nhorizon = 1.0\n[[sweep]]\nfield = \"deadzone.d_plus\"\nvalues = [0.1, 0.2]\n",
    )
    .unwrap();
    let d = dir.to_str().unwrap();
    let o = deadzone(&[
        "sweep",
        f.to_str().unwrap(),
        "--out",
        d,
        "--metric",
        "rms_lsat20",
    ]);
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(e.contains("rms_lsat20") && e.contains("rms_last20"), "{e}");
    assert!(!dir.join("s").exists(), "ran before checking --metric");
    let o = deadzone(&["merge", "--out", d, "--metric", "nope", d]);
    assert!(!o.status.success() && text(&o.stderr).contains("nope"));
    std::fs::remove_dir_all(dir).unwrap();
}

/// Acceptance: killed at any moment (SIGKILL) and resumed, a study leaves a folder
/// byte-identical to an uninterrupted run, with no temporary file and no lock.
#[test]
fn killed_and_resumed_equals_uninterrupted() {
    let dir = tmp("kill");
    let runs = 40;
    let f = study_file(&dir, 9, runs);
    let f = f.to_str().unwrap();
    let whole = dir.join("whole");
    let o = deadzone(&["montecarlo", f, "--out", whole.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let reference = tree(&whole.join("k/montecarlo"));
    assert!(reference.len() > runs, "{:?}", reference.keys());

    // Kill after 0 records, after some, after all (while the summary is written).
    for (i, at) in [0, 1, runs / 3, 2 * runs / 3, runs].into_iter().enumerate() {
        let out = dir.join(format!("killed{i}"));
        let study = out.join("k/montecarlo");
        let mut child = Command::new(env!("CARGO_BIN_EXE_deadzone"))
            .args(["montecarlo", f, "--out", out.to_str().unwrap()])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        loop {
            let started = study.join("runs").exists() || study.join("study.toml").exists();
            if started && records_in(&study) >= at {
                break;
            }
            if child.try_wait().unwrap().is_some() {
                break;
            }
            assert!(start.elapsed().as_secs() < 20, "never reached {at} records");
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        let finished = child.try_wait().unwrap().is_some();
        let _ = child.kill();
        child.wait().unwrap();
        println!(
            "kill {i}: wanted {at}, killed at {} records{}",
            records_in(&study),
            if finished { " (had finished)" } else { "" }
        );
        // A leftover of another killed process, too.
        std::fs::create_dir_all(study.join("runs")).unwrap();
        std::fs::write(study.join("runs/000001.json.tmp-999999"), b"{ half").unwrap();
        let o = deadzone(&["montecarlo", f, "--out", out.to_str().unwrap(), "--resume"]);
        assert!(o.status.success(), "kill {i}: {}", text(&o.stderr));
        let got = tree(&study);
        let extra: Vec<_> = got.keys().filter(|k| !reference.contains_key(*k)).collect();
        let missing: Vec<_> = reference.keys().filter(|k| !got.contains_key(*k)).collect();
        assert!(
            extra.is_empty() && missing.is_empty(),
            "kill {i} at {at}: extra {extra:?}, missing {missing:?}"
        );
        for (k, v) in &reference {
            assert!(got[k] == *v, "kill {i} at {at}: {} differs", k.display());
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}
