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
    // Decimated for people: every 8th of the 72 001 instants (the last, 72 000, is one).
    assert_eq!(csv.lines().count(), 9_002);
    let t: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!((t[1], t[9_000]), (0.008, 72.0));
    assert!(
        !dir.join("flex_dzcomp").exists(),
        "no .npy files unless asked"
    );
    std::fs::remove_dir_all(out).unwrap();
}

/// `--npy` streams every instant to one NumPy file per CSV column; `[output] csv_rows = 0`
/// writes the CSV at full rate; `csv_rows = 1` is refused, naming the field.
#[test]
fn npy_has_every_instant_and_csv_rows_sizes_the_csv() {
    let dir = tmp("npy");
    let f = dir.join("s.toml");
    std::fs::create_dir_all(&dir).unwrap();
    let base = "name = \"s\"\ncase = \"flex\"\ncondition = \"dzcomp\"\nhorizon = 3.0\n";
    std::fs::write(&f, format!("{base}[output]\ncsv_rows = 0\n")).unwrap();
    let o = deadzone(&[
        "run",
        f.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--npy",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let csv = std::fs::read_to_string(dir.join("s/flex_dzcomp.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3_002);
    for col in [
        "t",
        "x1",
        "x4",
        "y",
        "zm1",
        "w",
        "v",
        "u",
        "dhat_plus",
        "dhat_minus",
    ] {
        let bytes = std::fs::read(dir.join(format!("s/flex_dzcomp/{col}.npy"))).unwrap();
        assert_eq!(
            deadzone::output::npy::read_header(&bytes),
            Some(3_001),
            "{col}"
        );
        assert_eq!(bytes.len(), 128 + 8 * 3_001);
        // The last value of t.npy, and of every column, is the CSV's last row.
        let last = f64::from_le_bytes(bytes[bytes.len() - 8..].try_into().unwrap());
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let i = header.iter().position(|h| *h == col).unwrap();
        let want: f64 = csv
            .lines()
            .last()
            .unwrap()
            .split(',')
            .nth(i)
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(last.to_bits(), want.to_bits(), "{col}");
    }
    std::fs::write(&f, format!("{base}[output]\ncsv_rows = 1\n")).unwrap();
    let o = deadzone(&["run", f.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("output.csv_rows"),
        "{}",
        text(&o.stderr)
    );
    std::fs::remove_dir_all(dir).unwrap();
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

// ---- Issue 9.6 and 9.7: exit codes that say what happened, messages that say it once. ----

/// Writes `toml` as `dir/name.toml` and runs `deadzone run` on it into `dir`.
fn run_file(dir: &std::path::Path, name: &str, toml: &str) -> Output {
    let f = dir.join(format!("{name}.toml"));
    std::fs::write(&f, toml).unwrap();
    deadzone(&["run", f.to_str().unwrap(), "--out", dir.to_str().unwrap()])
}

fn code(o: &Output) -> i32 {
    o.status.code().expect("exited, not killed")
}

/// 0 ok, 2 bad input, 3 I/O, 4 a run that stopped; `--help` lists them.
#[test]
fn exit_codes_say_what_happened() {
    let dir = tmp("codes");
    let h = text(&deadzone(&["--help"]).stdout);
    assert!(
        h.contains("Exit codes:") && h.contains("2  bad input") && h.contains("4  a run diverged"),
        "{h}"
    );
    // Bad input: a scenario value, a clap usage error, a refused verdict.
    let o = run_file(&dir, "bad", "[plant]\nI = -1.5\n");
    assert_eq!(code(&o), 2, "{}", text(&o.stderr));
    assert_eq!(code(&deadzone(&["run"])), 2);
    assert_eq!(code(&deadzone(&["paper", "--scenario", "nope"])), 2);
    // A file that is not text does not parse: bad input, not I/O.
    let latin1 = dir.join("latin1.toml");
    std::fs::write(&latin1, b"name = \"caf\xe9\"\n").unwrap();
    let o = deadzone(&["run", latin1.to_str().unwrap()]);
    assert_eq!(code(&o), 2, "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("not UTF-8 text: the byte at offset 11"));
    // I/O: a file that cannot be read, an output folder that cannot be created.
    let o = deadzone(&["run", "/no/such/file.toml"]);
    assert_eq!(code(&o), 3, "{}", text(&o.stderr));
    let blocker = dir.join("a-file");
    std::fs::write(&blocker, "").unwrap();
    let f = dir.join("ok.toml");
    std::fs::write(
        &f,
        "name = \"ok\"\ncase = \"flex\"\ncondition = \"nodz\"\nhorizon = 0.01\n",
    )
    .unwrap();
    let o = deadzone(&[
        "run",
        f.to_str().unwrap(),
        "--out",
        blocker.join("sub").to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 3, "{}", text(&o.stderr));
    // The OS error once, not once per wrapper.
    let e = text(&o.stderr);
    assert_eq!(e.matches("Not a directory").count(), 1, "{e}");
    assert_eq!(
        e.lines().filter(|l| l.starts_with("error:")).count(),
        1,
        "{e}"
    );
    // A run that diverged.
    let o = run_file(
        &dir,
        "div",
        "name = \"div\"\ncase = \"flex\"\ncondition = \"nodz\"\n[sim]\nstate_bound = 0.5\n",
    );
    assert_eq!(code(&o), 4, "{}", text(&o.stderr));
    // Success.
    let o = deadzone(&["run", f.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", text(&o.stderr));
    std::fs::remove_dir_all(dir).unwrap();
}

/// The cart-pole's verdict "does not apply" binds: refused (exit 2) with the way out named,
/// and run with a warning when the file accepts it.
#[test]
fn a_verdict_of_not_applicable_binds_end_to_end() {
    let dir = tmp("verdict");
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/cartpole.toml");
    let accepted = std::fs::read_to_string(&file).unwrap();
    let refused: String = accepted
        .lines()
        .filter(|l| !l.starts_with("accept_not_applicable"))
        .map(|l| format!("{l}\n"))
        .collect();
    let o = run_file(&dir, "refused", &refused);
    let e = text(&o.stderr);
    assert_eq!(code(&o), 2, "{e}");
    assert!(
        e.contains("the method does not apply to cartpole")
            && e.contains("analysis.accept_not_applicable = true"),
        "{e}"
    );
    assert!(!dir.join("cartpole").exists(), "ran a refused plant");
    let o = run_file(&dir, "accepted", &accepted);
    let e = text(&o.stderr);
    assert_eq!(code(&o), 0, "{e}");
    assert!(
        e.contains("warning: cartpole: the method does not apply") && e.contains("running anyway"),
        "{e}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// A run that stops at its first step: its failure is the message (time, state by name,
/// cause), the figures that cannot be drawn are skipped with a note, CSV and JSON written.
#[test]
fn a_run_stopped_at_its_first_step_reports_its_failure() {
    let dir = tmp("step1");
    let o = run_file(
        &dir,
        "s",
        "name = \"s\"\ncase = \"flex\"\ncondition = \"nodz\"\n[sim]\nstate_bound = 1e-9\n",
    );
    let e = text(&o.stderr);
    assert_eq!(code(&o), 4, "{e}");
    assert!(
        !e.contains("cannot draw") && !e.contains("time span"),
        "{e}"
    );
    assert!(
        e.contains("simulation stopped at t = 0.001 s (control step 1): |zm3| = ")
            && e.contains("exceeds the bound 1e-9 (sim.state_bound)")
            && e.contains("x = [x1 = 0 rad, x2 = 0 rad/s"),
        "{e}"
    );
    assert!(e.contains("note: s flex: no figures"), "{e}");
    assert!(e.contains("1 of 1 runs stopped early"), "{e}");
    for f in ["flex_nodz.csv", "flex_nodz.json", "metrics.md"] {
        assert!(dir.join("s").join(f).is_file(), "{f}");
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// A sweep whose every run fails says so (count, first reason) and exits 4, instead of
/// "line plot without finite points"; some failures exit 0 unless `--max-failed-share`.
#[test]
fn a_study_whose_runs_fail_says_so_in_its_code() {
    let dir = tmp("swfail");
    let d = dir.to_str().unwrap();
    let sweep = |name: &str, values: &str, extra: &[&str]| {
        let f = dir.join(format!("{name}.toml"));
        std::fs::write(
            &f,
            format!("name = \"{name}\"\ncase = \"flex\"\ncondition = \"dz\"\nhorizon = 0.5\n[[sweep]]\nfield = \"plant.I\"\nvalues = {values}\n"),
        )
        .unwrap();
        let mut args = vec!["sweep", f.to_str().unwrap(), "--out", d];
        args.extend_from_slice(extra);
        deadzone(&args)
    };
    let o = sweep("all", "[-1.0, -2.0]", &[]);
    let e = text(&o.stderr);
    assert_eq!(code(&o), 4, "{e}");
    assert!(!e.contains("without finite points"), "{e}");
    assert!(
        e.contains("2 of 2 runs failed (every run)")
            && e.contains("plant.I: must be finite and > 0 (got -1)"),
        "{e}"
    );
    assert!(dir.join("all/sweep/summary.csv").is_file());
    let o = sweep("some", "[-1.0, 1.5, 1.6]", &[]);
    assert_eq!(code(&o), 0, "{}", text(&o.stderr));
    let o = sweep(
        "some",
        "[-1.0, 1.5, 1.6]",
        &["--overwrite", "--max-failed-share", "0.2"],
    );
    let e = text(&o.stderr);
    assert_eq!(code(&o), 4, "{e}");
    assert!(
        e.contains("1 of 3 runs failed, more than --max-failed-share = 0.2"),
        "{e}"
    );
    let o = sweep("some", "[1.5]", &["--max-failed-share", "2"]);
    assert_eq!(code(&o), 2, "{}", text(&o.stderr));
    std::fs::remove_dir_all(dir).unwrap();
}

/// The recipe's inputs are checked before any run, the message naming the input the user
/// wrote (not the derived k_e), once.
#[test]
fn design_inputs_are_named_before_any_run() {
    let dir = tmp("design");
    let cases = [
        (
            "[design]\nd_nom = 1e-320\n",
            "design.d_nom: must be a normal positive number",
            "1e-320",
        ),
        (
            "[design]\nkappa = 1e306\n",
            "design.kappa: k_e = kappa alpha F0/(p d_nom) = inf",
            "kappa = 1e306",
        ),
        (
            "[design]\nlambda = 1e308\n",
            "design.lambda: gamma = lambda p / alpha(x0)^2 = inf",
            "lambda = 1e308",
        ),
        (
            "[design]\np = 1e100\n",
            "design.p: 1e100 is too large for relative degree",
            "F = (s + p)^",
        ),
    ];
    for (i, (toml, reason, value)) in cases.iter().enumerate() {
        let o = run_file(&dir, &format!("d{i}"), &format!("name = \"d{i}\"\n{toml}"));
        let e = text(&o.stderr);
        assert_eq!(code(&o), 2, "{toml}: {e}");
        assert!(e.contains(reason) && e.contains(value), "{toml}: {e}");
        let field = reason.split(':').next().unwrap();
        assert_eq!(e.matches(field).count(), 1, "{toml}: said twice: {e}");
        assert!(!e.contains("k_e must be finite"), "{e}");
        assert!(!dir.join(format!("d{i}")).exists(), "{toml}: ran");
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// A misspelt case, condition or other choice lists the valid names and names the field.
#[test]
fn a_misspelt_choice_lists_the_valid_names() {
    let dir = tmp("enums");
    let cases = [
        (
            "case = \"stiff\"\n",
            "case: unknown variant `stiff`, expected `flex` or `flexdamp`",
        ),
        (
            "case = [\"flex\", \"stiff\"]\n",
            "case: unknown variant `stiff`, expected `flex` or `flexdamp`",
        ),
        (
            "condition = \"dzz\"\n",
            "condition: unknown variant `dzz`, expected one of `nodz`, `dz`, `dzcomp`",
        ),
        (
            "case = 3\n",
            "case: invalid type: integer `3`, expected a case name (flex, flexdamp)",
        ),
        (
            "[design]\nroute = \"sigmaa\"\n",
            "unknown variant `sigmaa`, expected `sigma` or `lyapunov`",
        ),
    ];
    for (i, (toml, expected)) in cases.iter().enumerate() {
        let o = run_file(&dir, &format!("e{i}"), toml);
        let e = text(&o.stderr);
        assert_eq!(code(&o), 2, "{toml}: {e}");
        assert!(e.contains(expected), "{toml}: {e}");
        assert!(!e.contains("untagged"), "{e}");
    }
    // A valid list still reads.
    let o = run_file(
        &dir,
        "ok",
        "name = \"ok\"\ncase = [\"flex\"]\ncondition = [\"nodz\"]\nhorizon = 0.01\n",
    );
    assert_eq!(code(&o), 0, "{}", text(&o.stderr));
    std::fs::remove_dir_all(dir).unwrap();
}

/// `analyze` prints numbers the way an engineer writes them: `33.3333`, `0`.
#[test]
fn analyze_prints_plain_numbers() {
    let o = deadzone(&["analyze", "flex"]);
    assert!(o.status.success());
    let t = text(&o.stdout);
    assert!(t.contains("alpha(x0)                33.3333\n"), "{t}");
    assert!(t.contains("beta(x0)                 0\n"), "{t}");
    assert!(t.contains("x0                       [0, 0, 0, 0]"), "{t}");
    // The analysis itself (Theorem 1's section after it has negative derivatives, -0.11).
    let (analysis, theorem) = t.split_once("Theorem 1").expect("the bound is printed");
    assert!(
        !analysis.contains("e0") && !analysis.contains("e1") && !analysis.contains("-0"),
        "{t}"
    );
    assert!(theorem.contains("bound |z~| <= B_z       2.04748e6"), "{t}");
}

#[test]
fn analyze_gives_a_verdict() {
    let o = deadzone(&["analyze", "flexdamp"]);
    assert!(o.status.success());
    let t = text(&o.stdout);
    assert!(
        t.contains("relative degree at x0    3") && t.contains("-142.857"),
        "{t}"
    );
    assert!(t.contains("verdict: the method applies: partial feedback linearization"));
}

/// `analyze --json`: every number to the bit and the verdict as data; a plant the method
/// does not apply to exits 2 (as a run of it would be refused), with the report printed.
#[test]
fn analyze_json_reads_back_and_a_verdict_gates() {
    let o = deadzone(&["analyze", "flexdamp", "--json"]);
    assert_eq!(code(&o), 0, "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let a = &v[0];
    assert_eq!(
        (a["plant"].as_str(), a["rho"].as_u64()),
        (Some("flexdamp"), Some(3))
    );
    // α(x0) with all its digits, not the report's six (0.233333).
    assert_eq!(a["alpha"].as_f64(), Some(0.23333333333333334));
    assert_eq!(a["verdict"]["applies"], true);
    assert_eq!(a["verdict"]["kind"], "partial_stable");
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/cartpole.toml");
    for json in [false, true] {
        let mut args = vec!["analyze", file.to_str().unwrap()];
        if json {
            args.push("--json");
        }
        let o = deadzone(&args);
        assert_eq!(code(&o), 2, "{}", text(&o.stderr));
        let e = text(&o.stderr);
        assert!(e.contains("cartpole: does not apply"), "{e}");
        if json {
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            assert_eq!(v[0]["verdict"]["kind"], "not_applicable");
            assert!(v[0]["verdict"]["reason"].is_string());
        } else {
            assert!(text(&o.stdout).contains("does not apply"));
        }
    }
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

/// The whole lines of the record file of the study folder `dir`.
fn records_in(dir: &std::path::Path) -> usize {
    std::fs::read(dir.join("runs/records.jsonl"))
        .map(|b| b.iter().filter(|&&c| c == b'\n').count())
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
    assert_eq!(
        records_in(&whole.join("k/montecarlo")),
        runs,
        "one line a run"
    );
    assert!(reference.len() > 10, "{:?}", reference.keys());
    // The percentile bands of the error over time are part of what must come out the same.
    let bands = String::from_utf8(reference[std::path::Path::new("bands.csv")].clone()).unwrap();
    assert!(bands.lines().count() > 100, "{bands}");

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
        std::fs::write(study.join("runs/records.jsonl.tmp-999999-0"), b"{ half").unwrap();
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

/// The index variables of the batch systems `--shard auto` reads.
const ARRAY_VARS: [&str; 12] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_ARRAY_TASK_COUNT",
    "SLURM_ARRAY_TASK_STEP",
    "SGE_TASK_ID",
    "SGE_TASK_FIRST",
    "SGE_TASK_LAST",
    "LSB_JOBINDEX",
    "LSB_JOBINDEX_END",
    "PBS_ARRAY_INDEX",
    "PBS_ARRAYID",
];

/// `deadzone` with the job array variables `vars` (and no other).
fn in_array(args: &[&str], vars: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_deadzone"));
    for v in ARRAY_VARS {
        c.env_remove(v);
    }
    c.args(args)
        .envs(vars.iter().copied())
        .output()
        .expect("runs")
}

/// Issue 12: `--shard auto` is the shard of the job array task (Slurm `--array=1-2` here),
/// the same as `--shard i/N`; outside an array, or with a bad variable, it is an error
/// before anything runs.
#[test]
fn shard_auto_reads_the_job_array() {
    let dir = tmp("auto");
    let f = study_file(&dir, 5, 4);
    let f = f.to_str().unwrap();
    for (task, i) in [("1", "0"), ("2", "1")] {
        let auto = dir.join(format!("auto{task}"));
        let slurm = [
            ("SLURM_ARRAY_TASK_ID", task),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
        ];
        let args = [
            "montecarlo",
            f,
            "--shard",
            "auto",
            "--out",
            auto.to_str().unwrap(),
        ];
        let o = in_array(&args, &slurm);
        assert!(o.status.success(), "{}", text(&o.stderr));
        assert!(
            text(&o.stderr).contains(&format!("shard {i}/2: ")),
            "{}",
            text(&o.stderr)
        );
        let explicit = dir.join(format!("explicit{i}"));
        let shard = format!("{i}/2");
        let args = [
            "montecarlo",
            f,
            "--shard",
            &shard,
            "--out",
            explicit.to_str().unwrap(),
        ];
        let o = in_array(&args, &[]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        assert_eq!(
            tree(&auto.join("k/montecarlo")),
            tree(&explicit.join("k/montecarlo"))
        );
    }
    // PBS gives the index only: auto/N.
    let pbs = dir.join("pbs");
    let args = [
        "montecarlo",
        f,
        "--shard",
        "auto/2",
        "--out",
        pbs.to_str().unwrap(),
    ];
    let o = in_array(&args, &[("PBS_ARRAY_INDEX", "1")]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(
        tree(&pbs.join("k/montecarlo")),
        tree(&dir.join("explicit1/k/montecarlo"))
    );
    let none = dir.join("none");
    for (shard, vars, says) in [
        (
            "auto",
            &[][..],
            "no job array index in the environment (none of SLURM_ARRAY_TASK_ID",
        ),
        (
            "auto",
            &[("SGE_TASK_ID", "x")][..],
            "SGE_TASK_ID=\"x\" is not a whole number",
        ),
        ("auto", &[("PBS_ARRAYID", "1")][..], "give it as auto/N"),
        (
            "auto/2",
            &[("PBS_ARRAYID", "2")][..],
            "PBS_ARRAYID=2 is not task 0..2",
        ),
        (
            "2/2",
            &[][..],
            "expected i/N with 0 <= i < N, auto or auto/N, got \"2/2\"",
        ),
    ] {
        let args = [
            "montecarlo",
            f,
            "--shard",
            shard,
            "--out",
            none.to_str().unwrap(),
        ];
        let o = in_array(&args, vars);
        assert_eq!(o.status.code(), Some(2), "{shard} {vars:?}");
        let e = text(&o.stderr);
        assert!(e.contains(says), "{shard} {vars:?}: {e}");
    }
    assert!(!none.exists(), "ran with a bad --shard");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn version_names_the_program_not_the_crate() {
    let o = deadzone(&["--version"]);
    assert!(o.status.success());
    assert_eq!(
        text(&o.stdout),
        format!("deadzone {}\n", env!("CARGO_PKG_VERSION"))
    );
}

/// Issue 31.1-2: a run folder is one complete set of runs. A second writer of the same name
/// is refused while the first runs; a run killed at any moment leaves the previous set whole
/// (its scenario.toml and its CSV together), and the next run replaces it whole.
#[test]
fn a_run_folder_is_one_set_of_runs() {
    let dir = tmp("runset");
    let file = |name: &str, toml: &str| {
        let f = dir.join(name);
        std::fs::write(&f, toml).unwrap();
        f
    };
    let short = file(
        "short.toml",
        "name = \"same\"\ncase = \"flex\"\ncondition = \"nodz\"\nhorizon = 0.5\n",
    );
    let long = file(
        "long.toml",
        "name = \"same\"\ncase = \"flex\"\ncondition = [\"nodz\", \"dz\"]\nhorizon = 2000.0\n",
    );
    let out = dir.join("out");
    let run = |f: &PathBuf| deadzone(&["run", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code(&run(&short)), 0);
    let set = |out: &PathBuf| {
        let mut v: Vec<String> = std::fs::read_dir(out.join("same"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    let first = set(&out);
    assert!(
        first.contains(&"flex_nodz.csv".to_string()) && !first.contains(&"flex_dz.csv".to_string())
    );
    for wait_ms in [100, 1500] {
        let mut writer = Command::new(env!("CARGO_BIN_EXE_deadzone"))
            .args([
                "run",
                long.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(wait_ms));
        let o = run(&short);
        assert_eq!(code(&o), 2, "{}", text(&o.stderr));
        assert!(
            text(&o.stderr).contains("another deadzone process"),
            "{}",
            text(&o.stderr)
        );
        writer.kill().unwrap();
        writer.wait().unwrap();
        // The previous set, whole: the short run's files and its scenario.
        assert_eq!(set(&out), first);
        let scenario = std::fs::read_to_string(out.join("same/scenario.toml")).unwrap();
        assert!(scenario.contains("horizon = 0.5"), "{scenario}");
    }
    // The next run cleans what the killed ones left and replaces the set whole.
    assert_eq!(code(&run(&short)), 0);
    assert_eq!(set(&out), first);
    let left: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, ["same"], "left beside the set");
    std::fs::remove_dir_all(dir).unwrap();
}

// ---- Issue 31: `deadzone run` fuzzed and killed. ----

/// SplitMix64: the fuzz's random numbers, the same for a seed on every machine.
struct Random(u64);

impl Random {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A number in `0..n` (`n > 0`).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Values that no numeric field takes, or that TOML does not parse.
const BAD_NUMBERS: [&str; 14] = [
    "-1", "0", "-0.0", "nan", "inf", "-inf", "1e308", "-1e308", "5e-324", "1e999", "\"one\"", "[]",
    "true", "0x10",
];

/// Strings that no name, case, condition or expression takes.
const BAD_STRINGS: [&str; 8] = [
    "\"\"",
    "\"stiff\"",
    "\"sin(\"",
    "\"x1 +\"",
    "\"../x\"",
    "\"関節_θ\"",
    "\"x9\"",
    "\"1e308 * x1\"",
];

/// Lines whose field, or whose table with the file's, is refused.
const BAD_LINES: [&str; 16] = [
    "horizon = 0",
    "horizon = -1",
    "horizon = 1e308",
    "x0 = []",
    "x0 = [1e308, 0, 0, 0]",
    "dhat0 = [-1, 0]",
    "case = []",
    "condition = [\"nodz\", \"stiff\"]",
    "name = \"a b\"",
    "[sim]\nts = 0",
    "[sim]\nsubsteps = 0",
    "[deadzone]\nd_plus = -1",
    "[design]\nlambda = -1",
    "[reference]\nperiod = 0",
    "[analysis]\nrel_tol = -1",
    "[model]\nf = [\"x2\"]\ng = [\"0\", \"1\"]\nh = \"x1\"",
];

/// `text` with one random edit that most often makes it a bad scenario.
fn bad_edit(text: &str, rng: &mut Random) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let at = rng.below(lines.len().max(1));
    match rng.below(7) {
        // A number (after a `=` or in a list) replaced.
        0 | 1 => {
            let numbered: Vec<usize> = (0..lines.len())
                .filter(|&i| {
                    let l = lines[i].trim_start();
                    let value = l.split_once('=').map_or("", |(_, v)| v);
                    !l.starts_with('#') && value.bytes().any(|b| b.is_ascii_digit())
                })
                .collect();
            if let Some(&i) = numbered.get(rng.below(numbered.len().max(1))) {
                let l = &lines[i];
                let start = l.find('=').unwrap() + 1;
                let digits: Vec<usize> = (start..l.len())
                    .filter(|&k| l.as_bytes()[k].is_ascii_digit())
                    .collect();
                let s = digits[rng.below(digits.len())];
                let e = (s..l.len())
                    .find(|&k| {
                        !(l.as_bytes()[k].is_ascii_alphanumeric()
                            || b".+-_".contains(&l.as_bytes()[k]))
                    })
                    .unwrap_or(l.len());
                let s = if s > 0 && l.as_bytes()[s - 1] == b'-' {
                    s - 1
                } else {
                    s
                };
                lines[i] = format!("{}{}{}", &l[..s], rng.pick(&BAD_NUMBERS), &l[e..]);
            }
        }
        // A key misspelt: an unknown field.
        2 => {
            let keyed: Vec<usize> = (0..lines.len())
                .filter(|&i| {
                    let l = lines[i].trim_start();
                    l.split('=').next().is_some_and(|k| {
                        let k = k.trim();
                        !k.is_empty()
                            && l.contains('=')
                            && k.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_')
                    })
                })
                .collect();
            if let Some(&i) = keyed.get(rng.below(keyed.len().max(1))) {
                let eq = lines[i].find('=').unwrap();
                let key = lines[i][..eq].trim_end().to_owned();
                lines[i] = format!("{key}x {}", &lines[i][eq..]);
            }
        }
        // A quoted string replaced.
        3 => {
            let quoted: Vec<usize> = (0..lines.len())
                .filter(|&i| {
                    !lines[i].trim_start().starts_with('#') && lines[i].matches('"').count() >= 2
                })
                .collect();
            if let Some(&i) = quoted.get(rng.below(quoted.len().max(1))) {
                let l = &lines[i];
                let s = l.find('"').unwrap();
                let e = s + 1 + l[s + 1..].find('"').unwrap() + 1;
                lines[i] = format!("{}{}{}", &l[..s], rng.pick(&BAD_STRINGS), &l[e..]);
            }
        }
        // A bad line inserted (in the table it lands in).
        4 => lines.insert(at, rng.pick(&BAD_LINES).to_string()),
        // A line deleted, or the file cut short.
        5 => {
            if !lines.is_empty() {
                lines.remove(at);
            }
        }
        _ => lines.truncate(at),
    }
    lines.join("\n") + "\n"
}

/// The shipped scenario files, by name.
fn example_files() -> Vec<(String, String)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&p).unwrap())
        })
        .collect()
}

/// What the library says of a scenario file's bytes before any run, as `deadzone run` checks
/// it (parse, the analysis verdict, the runs' resolution; for a plant of several inputs, its
/// design, `mimo::run_square`'s checks): the error, or `None` for a scenario that runs.
fn library_refusal(bytes: &[u8]) -> Option<deadzone::scenario::ScenarioError> {
    use deadzone::scenario::Scenario;
    let s = match Scenario::from_bytes(bytes) {
        Ok(s) => s,
        Err(e) => return Some(e),
    };
    if s.model.as_ref().is_some_and(|m| m.is_multi()) {
        return s.square_design().err();
    }
    s.check_applicable().and_then(|_| s.runs()).err()
}

/// Issue 31: random bad scenarios (the shipped examples with one to three edits: a number,
/// key or string replaced, a bad line inserted, a line deleted, the file cut short, a byte
/// that is not UTF-8) given to `deadzone run`: each exits 2 with one `error:` line, which says
/// what the library says (the field and why, or the line and column of the TOML error), and
/// writes nothing; never a panic, a signal or exit 1. `DEADZONE_FUZZ_CASES=N` and
/// `DEADZONE_FUZZ_SEED=S` run more (the default: 80 edited files, seed 31).
#[test]
fn run_fuzzed_bad_scenarios_are_one_error_naming_the_field() {
    use deadzone::scenario::ScenarioError;
    let env = |name: &str, default: u64| {
        std::env::var(name)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let cases = env("DEADZONE_FUZZ_CASES", 80);
    let mut rng = Random(env("DEADZONE_FUZZ_SEED", 31));
    let dir = tmp("runfuzz");
    let out = dir.join("out");
    let files = example_files();
    // Refusals by kind: a field's value, the parser's (syntax, unknown key, wrong type),
    // not text, the verdict.
    let mut kinds = [0usize; 4];
    for case in 0..cases {
        let (name, example) = rng.pick(&files);
        let mut edited = example.clone();
        for _ in 0..1 + rng.below(3) {
            edited = bad_edit(&edited, &mut rng);
        }
        let mut bytes = edited.into_bytes();
        if rng.below(20) == 0 {
            let at = rng.below(bytes.len() + 1);
            bytes.insert(at, 0xff);
        }
        let Some(refusal) = library_refusal(&bytes) else {
            continue; // still a scenario that runs: not this test's
        };
        let f = dir.join(format!("{case}.toml"));
        std::fs::write(&f, &bytes).unwrap();
        let o = deadzone(&["run", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let e = text(&o.stderr);
        let what = format!("case {case} ({name}, {}): {e}", f.display());
        assert_eq!(o.status.code(), Some(2), "{what}");
        assert!(!e.contains("panicked"), "{what}");
        // One error line (after the warnings the analysis may print).
        assert_eq!(
            e.lines().filter(|l| l.starts_with("error:")).count(),
            1,
            "{what}"
        );
        // The library's words, the field or the position first.
        let said = refusal.to_string();
        assert!(
            e.contains(said.trim_end()),
            "{what}\nthe library says: {said}"
        );
        match &refusal {
            ScenarioError::Invalid { field, .. } => {
                assert!(!field.to_string().is_empty(), "{what}");
                kinds[0] += 1;
            }
            ScenarioError::Parse(_) => {
                assert!(e.contains("TOML parse error at line"), "{what}");
                kinds[1] += 1;
            }
            ScenarioError::NotText { .. } => {
                assert!(e.contains("not UTF-8"), "{what}");
                kinds[2] += 1;
            }
            ScenarioError::NotApplicable { .. } => {
                assert!(e.contains("analysis.accept_not_applicable"), "{what}");
                kinds[3] += 1;
            }
        }
        // Refused before anything is written: no folder, no lock, no staging.
        let written: Vec<_> = std::fs::read_dir(&out)
            .map(|d| d.map(|e| e.unwrap().file_name()).collect())
            .unwrap_or_default();
        assert!(written.is_empty(), "{what}\nwrote {written:?}");
    }
    let bad: usize = kinds.iter().sum();
    println!(
        "{bad} of {cases} edited files refused: {} a field's value, {} by the parser, {} not \
         text, {} by the verdict",
        kinds[0], kinds[1], kinds[2], kinds[3]
    );
    // The edits reach both the fields' checks and the parser's.
    assert!(
        bad * 2 >= cases as usize && kinds[0] * 8 >= bad && kinds[1] * 8 >= bad,
        "{kinds:?} of {cases}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// Issue 31: `deadzone run` killed (SIGKILL) while it computes, as it starts writing, while it
/// writes and after it has written leaves `<out>/<name>` the previous set of runs, the new one
/// whole, or absent (visibly incomplete: the instant between the commit's two renames); never
/// files of both. The next run cleans up and replaces the set whole.
#[test]
fn run_killed_at_any_point_leaves_one_whole_set() {
    type Tree = std::collections::BTreeMap<PathBuf, Vec<u8>>;
    let dir = tmp("runkill");
    let file = |name: &str, toml: &str| {
        let f = dir.join(name);
        std::fs::write(&f, toml).unwrap();
        f
    };
    let short = file(
        "short.toml",
        "name = \"same\"\ncase = \"flex\"\ncondition = \"nodz\"\nhorizon = 0.5\n",
    );
    // Two runs of 200 000 instants with every one in the CSV (74 MB): about as long to
    // write as to compute in the test build.
    let long = file(
        "long.toml",
        "name = \"same\"\ncase = \"flex\"\ncondition = [\"nodz\", \"dz\"]\nhorizon = 200.0\n\
         [output]\ncsv_rows = 0\n",
    );
    let run = |f: &PathBuf, out: &PathBuf| {
        deadzone(&["run", f.to_str().unwrap(), "--out", out.to_str().unwrap()])
    };
    let whole = dir.join("whole");
    assert_eq!(code(&run(&long, &whole)), 0);
    let new: Tree = tree(&whole.join("same"));
    let out = dir.join("out");
    assert_eq!(code(&run(&short, &out)), 0);
    let previous: Tree = tree(&out.join("same"));
    assert!(new.len() > previous.len() && previous.len() > 3);
    // The files the writer has put in its staging folder so far.
    let staged = |out: &PathBuf| -> usize {
        std::fs::read_dir(out)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(".same.tmp-"))
            .filter_map(|e| std::fs::read_dir(e.path().join("same")).ok())
            .map(|d| d.count())
            .sum()
    };
    #[derive(Debug, Clone, Copy, PartialEq)]
    enum At {
        /// 300 ms after the start: the runs are computed.
        Computing,
        /// The first file of the set staged.
        FirstFile,
        /// Half of the set's files staged.
        Writing,
        /// The process has exited (killed after it wrote).
        Done,
    }
    let mut during_writing = 0;
    for at in [At::Computing, At::FirstFile, At::Writing, At::Done] {
        let mut writer = Command::new(env!("CARGO_BIN_EXE_deadzone"))
            .args([
                "run",
                long.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        loop {
            let reached = match at {
                At::Computing => start.elapsed().as_millis() >= 300,
                At::FirstFile => staged(&out) >= 1,
                At::Writing => staged(&out) >= new.len() / 2,
                At::Done => false,
            };
            if reached || writer.try_wait().unwrap().is_some() {
                break;
            }
            assert!(start.elapsed().as_secs() < 120, "{at:?} never reached");
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        let (files, finished) = (staged(&out), writer.try_wait().unwrap().is_some());
        let _ = writer.kill();
        writer.wait().unwrap();
        if files > 0 && !finished {
            during_writing += 1;
        }
        let same = out.join("same");
        let got = if same.exists() {
            tree(&same)
        } else {
            Tree::new()
        };
        let state = if got == previous {
            "the previous set"
        } else if got == new {
            "the new set"
        } else if !same.exists() {
            "absent"
        } else {
            let mixed: Vec<_> = got.keys().collect();
            panic!("killed at {at:?} ({files} files staged): a mix: {mixed:?}");
        };
        println!("killed at {at:?}, {files} files staged, finished {finished}: {state}");
        if at == At::Done {
            assert_eq!(state, "the new set");
        }
    }
    assert!(
        during_writing >= 1,
        "no kill landed while the set was written"
    );
    // The next run cleans what the killed ones left and replaces the set whole.
    assert_eq!(code(&run(&short, &out)), 0);
    assert_eq!(tree(&out.join("same")), previous);
    let left: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, ["same"], "left beside the set");
    std::fs::remove_dir_all(dir).unwrap();
}

/// Issue 32: `deadzone run` on a plant of several inputs (the two-link arm, 2 s) writes per
/// condition a CSV with every output's and input's signals named as the file names them, a
/// JSON with the metrics of every output by name and a summary, a figure, and `metrics.md`
/// with a row per output and condition; exit 0.
#[test]
fn run_of_a_plant_of_several_inputs_writes_every_channel() {
    let dir = tmp("square");
    let toml = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/two_link_arm.toml"),
    )
    .unwrap()
    .replace("horizon = 60.0", "horizon = 2.0");
    let f = dir.join("arm.toml");
    std::fs::write(&f, toml).unwrap();
    let out = dir.join("out");
    let o = deadzone(&["run", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", text(&o.stderr));
    let set = out.join("two_link_arm");
    let csv = std::fs::read_to_string(set.join("two_link_arm_dzcomp.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "t,q1,q2,w1,w2,theta1,theta2,zm1_theta1,zm1_theta2,w_tau1,w_tau2,v_tau1,v_tau2,tau1,tau2,\
         dhat_plus_tau1,dhat_minus_tau1,dhat_plus_tau2,dhat_minus_tau2"
    );
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(set.join("two_link_arm_dzcomp.json")).unwrap(),
    )
    .unwrap();
    assert!(json["outputs"]["theta2"]["metrics"]["rms_last20"].is_number());
    assert_eq!(
        json["inputs"]["tau1"]["true"],
        serde_json::json!([0.5, 0.3])
    );
    assert_eq!(json["summary"]["completed"], serde_json::json!(true));
    for c in ["nodz", "dz", "dzcomp"] {
        assert!(set.join(format!("two_link_arm_{c}.png")).exists(), "{c}");
    }
    let table = std::fs::read_to_string(set.join("metrics.md")).unwrap();
    assert_eq!(
        table
            .lines()
            .filter(|l| l.starts_with("| two_link_arm |"))
            .count(),
        6
    );
    assert!(text(&o.stdout).contains("| two_link_arm | dzcomp | theta2 [rad] |"));
    std::fs::remove_dir_all(dir).unwrap();
}
