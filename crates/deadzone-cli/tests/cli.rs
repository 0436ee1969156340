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
