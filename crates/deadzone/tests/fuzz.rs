//! No input makes the scenario parser, the resolution, the expression parser/compiler/
//! evaluator or the figures panic, abort, overflow the stack or hang (issue 9).
//!
//! Every call runs through [`guarded`]: in a thread with a 2 MiB stack (like a rayon worker),
//! under `catch_unwind`, with a time bound. A stack overflow still aborts the whole test
//! process (it cannot be caught), which fails `cargo test` just as loudly.
//!
//! Three parts:
//! - reproductions of the defects of issue 9 (flat chains of 100 000 terms, deep nesting,
//!   a model that big, a figure of a signal at 1.7e308);
//! - `corpus_*`: every file under `tests/fuzz-corpus/` is replayed (`*.toml` through
//!   [`Scenario::from_toml`] and `runs()`, `*.expr` through every expression target). Every
//!   input that ever failed goes there;
//! - property tests over generated inputs (token soups, grammar-aware mutations of the
//!   shipped `examples/*.toml` and of expressions), with a bounded number of cases so the whole
//!   file takes well under 30 s in a debug build. `PROPTEST_CASES=N` runs more.

use std::panic::AssertUnwindSafe;
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::Duration;

use deadzone::expr::{parse, ExprError, Program};
use deadzone::plant::{ModelPlant, ModelSpec};
use deadzone::scenario::Scenario;
#[cfg(feature = "figures")]
use deadzone::Trajectory;
use num_dual::{Dual, Dual64};

/// The stack of a rayon worker thread.
const STACK: usize = 2 << 20;

/// Runs `f` in a thread with a [`STACK`]-byte stack under `catch_unwind` and returns its
/// result; panics (failing the test) with `what` if `f` panicked or did not return within
/// `limit`. A thread that did not return is left running; the test process ends it.
fn guarded<T: Send + 'static>(
    what: &str,
    limit: Duration,
    f: impl FnOnce() -> T + Send + 'static,
) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::Builder::new()
        .name(format!("guarded: {}", clip(what)))
        .stack_size(STACK)
        .spawn(move || {
            let r = std::panic::catch_unwind(AssertUnwindSafe(f));
            let _ = tx.send(r);
        })
        .expect("spawn a thread");
    match rx.recv_timeout(limit) {
        Ok(Ok(v)) => v,
        Ok(Err(p)) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            panic!("{}: panicked: {msg}", clip(what))
        }
        Err(_) => panic!("{}: did not return within {limit:?}", clip(what)),
    }
}

/// At most 80 characters of `s`, for test messages.
fn clip(s: &str) -> String {
    if s.chars().count() <= 80 {
        s.to_owned()
    } else {
        format!("{}…", s.chars().take(80).collect::<String>())
    }
}

const VARS: [&str; 3] = ["x1", "x2", "x3"];
const PARAMS: [&str; 2] = ["M", "g"];

/// Every expression target on `src`: parse, then (if it parsed) compile with the parameter
/// values (alone, and twice together, which shares the second copy whole), evaluate in
/// `f64`, in first- and second-order dual numbers, `check_smooth`, print and re-parse, at a
/// few states. Returns the parse error's message, or the `f64` value at the first state.
fn expression_targets(src: &str) -> Result<f64, String> {
    let e = parse(src, &VARS, &PARAMS).map_err(|e| e.to_string())?;
    let params = [1.5, 9.81];
    let one = Program::new(&[&e], &params).expect("as many values as parameter names");
    let two = Program::new(&[&e, &e], &params).expect("as many values as parameter names");
    let mut first = None;
    for x in [[0.3, -1.2, 2.0], [0.0; 3], [1e308, -1e-308, f64::NAN]] {
        let mut v = [f64::NAN];
        one.eval(&x, &mut v);
        let v = v[0];
        first.get_or_insert(v);
        let mut d = [Dual64::from(0.0)];
        one.eval(&x.map(|v| Dual64::new(v, 1.0)), &mut d);
        let mut dd = [Dual::<Dual64>::from(0.0)];
        one.eval(
            &x.map(|v| Dual::new(Dual64::new(v, 1.0), Dual64::new(1.0, 0.0))),
            &mut dd,
        );
        // Dual values are not compared with `v`: num-dual computes some functions (`tan`,
        // powers of negative bases) differently from `f64`, by an ulp or a zero's sign.
        let _ = (d, dd);
        let mut both = [f64::NAN; 2];
        two.eval(&x, &mut both);
        for b in both {
            assert!(
                b.to_bits() == v.to_bits() || (b.is_nan() && v.is_nan()),
                "{}: compiled twice {b} vs {v}",
                clip(src)
            );
        }
        let (c1, c2) = (one.check_smooth(&x), two.check_smooth(&x));
        // Compared as text: a non-finite value (NaN) is not equal to itself.
        assert_eq!(
            format!("{:?}", c1.map_err(|(_, ns)| ns)),
            format!("{:?}", c2.map_err(|(_, ns)| ns)),
            "{}: checked twice",
            clip(src)
        );
    }
    // Printing gives text that parses back to the same values (or is nested too deeply:
    // each sign prints its own parentheses, so the text can be up to twice as deep).
    let printed = e.to_string();
    let again = match parse(&printed, &VARS, &PARAMS) {
        Ok(again) => again,
        Err(ExprError::TooDeep { .. }) => return Ok(first.expect("one state")),
        Err(err) => panic!("{}: printed {} fails: {err}", clip(src), clip(&printed)),
    };
    let again = Program::new(&[&again], &params).expect("as many values as parameter names");
    let x = [0.3, -1.2, 2.0];
    let (mut a, mut b) = ([0.0f64], [0.0f64]);
    one.eval(&x, &mut a);
    again.eval(&x, &mut b);
    let (a, b) = (a[0], b[0]);
    assert!(
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
        "{}: reparsed {b} vs {a}",
        clip(src)
    );
    Ok(first.expect("one state"))
}

/// A flat chain `t op t op … t` of `n` terms.
fn chain(term: &str, op: &str, n: usize) -> String {
    vec![term; n].join(op)
}

/// The expressions of issue 9 and their relatives: 100 000 terms or 100 000 levels.
fn huge_expressions() -> Vec<(&'static str, String)> {
    const N: usize = 100_000;
    vec![
        ("x1+x1+…", chain("x1", "+", N)),
        ("x1-x1-…", chain("x1", "-", N)),
        ("x1*x1*…", chain("x1", "*", N)),
        ("x1/x1/…", chain("x1", "/", N)),
        ("1+1+… (constant)", chain("1", "+", N)),
        ("M*M*… (parameter)", chain("M", "*", N)),
        ("x1*x2+x3*x1-…", chain("x1*x2+x3", "*", N / 3)),
        ("x1^x1^…", chain("x1", "^", N)),
        (
            "-(-(-…)))",
            format!("{}x1{}", "-(".repeat(N), ")".repeat(N)),
        ),
        ("- - - …x1", format!("{}x1", "- ".repeat(N))),
        (
            "((((x1))))",
            format!("{}x1{}", "(".repeat(N), ")".repeat(N)),
        ),
        (
            "sin(sin(…))",
            format!("{}x1{}", "sin(".repeat(N), ")".repeat(N)),
        ),
        (
            "x1+(x1+(…))",
            format!("{}x1{}", "x1+(".repeat(N), ")".repeat(N)),
        ),
        ("unclosed ((((", "(".repeat(N)),
        ("x1+x1+… +", format!("{}+", chain("x1", "+", N))),
    ]
}

/// Issue 9.1: a flat chain (or deep nesting) of 100 000 terms is parsed, compiled, evaluated
/// and differentiated, or rejected with an error, in a 2 MiB stack; it never overflows it.
#[test]
fn huge_expressions_in_a_small_stack() {
    for (name, src) in huge_expressions() {
        let what = format!("expression {name}");
        let out = guarded(&what, Duration::from_secs(60), move || {
            expression_targets(&src)
        });
        if let Err(msg) = &out {
            assert!(
                msg.chars().count() < 300,
                "{name}: long message: {}",
                clip(msg)
            );
        }
    }
    // A flat sum of 100 000 terms is a valid expression and evaluates as one.
    let src = chain("x1", "+", 100_000);
    let v = guarded("x1+x1+… value", Duration::from_secs(60), move || {
        expression_targets(&src)
    });
    let v = v.expect("a flat sum parses");
    assert!((v - 30_000.0).abs() < 1e-6, "{v}");
}

/// A model whose `f`, `g` and `h` are each a flat chain of `n` terms.
fn huge_model_toml(n: usize) -> String {
    let sum = chain("x1", "+", n);
    let product = chain("x2", "*", n);
    format!(
        "name = \"huge\"\n\
         condition = [\"nodz\"]\n\
         x0 = [0.5, 1.0]\n\
         [model]\n\
         f = [\"x2\", \"-x1 + 1e-9*({sum})\"]\n\
         g = [\"0\", \"1 + 1e-9*({product})\"]\n\
         h = \"x1 + 1e-12*({sum})\"\n"
    )
}

/// Issue 9.1 through the scenario: `ModelPlant::new` and `Scenario::from_toml(..).runs()` on a
/// model with 100 000-term expressions, in a 2 MiB stack.
#[test]
fn huge_model_in_a_small_stack() {
    // Each expression a few terms short of the limit of 100 000 (the wrapper adds some).
    let text = huge_model_toml(deadzone::expr::MAX_TERMS - 10);
    let spec_text = text.clone();
    guarded("ModelPlant::new", Duration::from_secs(60), move || {
        let s = Scenario::from_toml(&spec_text).expect("the scenario parses");
        let spec: ModelSpec = s.model.clone().expect("a model");
        ModelPlant::new(&spec)
            .map(|_| ())
            .map_err(|e| e.to_string())
    })
    .expect("a 100 000-term model is a valid model");
    let runs = guarded("runs()", Duration::from_secs(120), move || {
        Scenario::from_toml(&text)
            .map_err(|e| e.to_string())?
            .runs()
            .map_err(|e| e.to_string())
    })
    .expect("the 100 000-term model resolves");
    assert_eq!(runs.len(), 1);
    assert_eq!(runs[0].rho(), 2);
}

/// Issue 9.7 (part): errors quote at most about 60 characters of a long expression.
#[test]
fn errors_quote_a_short_excerpt() {
    let bad = format!("{} $ x1", "(".repeat(50_000));
    let text = format!("[model]\nf = [\"x2\", \"{bad}\"]\ng = [\"0\", \"1\"]\nh = \"x1\"\n",);
    let err = guarded("deep model", Duration::from_secs(30), move || {
        Scenario::from_toml(&text)
            .unwrap()
            .runs()
            .unwrap_err()
            .to_string()
    });
    assert!(err.starts_with("model.f[1]: "), "{}", clip(&err));
    assert!(
        err.chars().count() < 200,
        "message of {} chars: {}",
        err.len(),
        clip(&err)
    );
    assert!(err.contains('…'), "{err}");
}

/// A trajectory of `n` samples whose signals are all `value` (and `t` = k·1 ms).
#[cfg(feature = "figures")]
fn flat_trajectory(n: usize, value: f64) -> Trajectory {
    let mut tr = Trajectory::with_capacity(2, 2, 1e-3, n);
    for k in 0..n {
        tr.t.push(k as f64 * 1e-3);
        for c in tr.x.iter_mut() {
            c.push(value);
        }
        tr.y.push(value);
        tr.zm1.push(0.0);
        tr.w.push(if k % 2 == 0 { value } else { -value });
        tr.v.push(value);
        tr.u.push(-value);
        tr.dhat[0].push(value);
        tr.dhat[1].push(0.0);
        for c in tr.ztilde.iter_mut() {
            c.push(value);
        }
    }
    tr
}

/// A fresh, empty folder under the system temp dir.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dz-fuzz-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The extreme values a signal may take.
#[cfg(feature = "figures")]
const EXTREMES: [f64; 9] = [
    f64::MAX,
    -f64::MAX,
    1.7e308,
    1e300,
    5e-324,
    -5e-324,
    1e-310,
    1e17,
    0.0,
];

/// Issue 9.2: every figure of a trajectory whose signals sit at (or reach) extreme values
/// returns, within a time bound (it used to hang in plotters on an infinite axis).
#[cfg(feature = "figures")]
#[test]
fn figures_of_extreme_signals_return() {
    let dir = temp_dir("extreme");
    for (k, &value) in EXTREMES.iter().enumerate() {
        let dir = dir.clone();
        let what = format!("figures of a signal at {value:e}");
        guarded(&what, Duration::from_secs(60), move || {
            let tr = flat_trajectory(400, value);
            let mut span = flat_trajectory(400, 0.0);
            *span.dhat[0].last_mut().unwrap() = value;
            *span.x[0].last_mut().unwrap() = value;
            *span.y.last_mut().unwrap() = value;
            let stem = |s: &str| dir.join(format!("{k}_{s}"));
            let names = deadzone::signals::Signals::unnamed(2);
            for (name, t) in [("flat", &tr), ("span", &span)] {
                deadzone::plot::case_figure(
                    &stem(name),
                    "t",
                    &names,
                    &[deadzone::plot::CaseRun {
                        label: "a",
                        name: "a",
                        trajectory: t,
                        estimates_widths: true,
                    }],
                    [0.2, 0.2],
                )
                .unwrap();
                let one = [deadzone::plot::CaseRun {
                    label: "a",
                    name: "a",
                    trajectory: t,
                    estimates_widths: true,
                }];
                deadzone::plot::zoom_figure(&stem(&format!("{name}_zoom")), "t", &names, &one)
                    .unwrap();
            }
            let xs: Vec<f64> = vec![0.0, value, 1.0];
            let pts = [("a", &xs[..], &xs[..])];
            let _ = deadzone::plot::line_plot(&stem("line"), "t", "x", "y", &pts);
            let _ = deadzone::plot::histogram(&stem("hist"), "t", "x", &xs, 10);
            let _ = deadzone::plot::histogram(&stem("hist1"), "t", "x", &[value], 10);
            let (gx, gy) = ([-value, 0.0, value.abs().max(1.0)], [0.0, 1.0]);
            let z = [value, 0.0, -value, 1.0, 2.0, 3.0];
            let _ = deadzone::plot::heat_map(&stem("heat"), "t", "x", "y", &gx, &gy, &z, "z");
        });
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue 9.2 as reported: the whole run of `dhat0 = [0, 1.7976931348623157e308]` with its
/// figures returns (its CSV/JSON were written, then the figure hung).
#[test]
fn run_with_huge_initial_estimate_returns() {
    let out = temp_dir("huge-dhat0");
    let o = out.clone();
    guarded(
        "run of dhat0 = [0, MAX]",
        Duration::from_secs(120),
        move || {
            let mut s = Scenario::from_toml(
                "name = \"huge-dhat0\"\ncase = [\"flex\"]\ncondition = [\"dzcomp\"]\n\
             horizon = 2.0\ndhat0 = [0, 1.7976931348623157e308]\n",
            )
            .unwrap();
            s.sim.csv_every = 10;
            let runs = s.runs().unwrap();
            let outcomes =
                deadzone::run::execute_all(&runs, &deadzone::run::full, &Default::default())
                    .unwrap();
            deadzone::report::write_scenario(&o, &s, &outcomes).map(|_| ())
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let _ = std::fs::remove_dir_all(&out);
}

// ---------------------------------------------------------------------------------------
// Corpus: every input that ever failed, replayed
// ---------------------------------------------------------------------------------------

/// The corpus folder.
fn corpus_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-corpus")
}

/// A corpus file's text with every `⟪N×TEXT⟫` expanded to `TEXT` repeated `N` times (so a
/// 300 kB reproduction is stored as one line; nested repetitions are expanded too).
fn expand(text: &str) -> String {
    let mut out = text.to_owned();
    while let Some(open) = out.rfind('⟪') {
        let close = open + out[open..].find('⟫').expect("a ⟪ without ⟫ in the corpus");
        let inner = &out[open + '⟪'.len_utf8()..close];
        let (n, body) = inner.split_once('×').expect("⟪N×TEXT⟫");
        let n: usize = n.parse().expect("N in ⟪N×TEXT⟫");
        out = format!(
            "{}{}{}",
            &out[..open],
            body.repeat(n),
            &out[close + '⟫'.len_utf8()..]
        );
    }
    out
}

/// The corpus files with extension `ext`, sorted, expanded.
fn corpus(ext: &str) -> Vec<(String, String)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(corpus_dir())
        .expect("tests/fuzz-corpus exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, expand(&std::fs::read_to_string(&p).unwrap()))
        })
        .collect()
}

/// Every scenario target on `text`: parse, resolve (no simulation), and for a model the
/// plant, its smoothness and relative degree at `x0`.
fn scenario_targets(text: &str) -> Result<usize, String> {
    let s = Scenario::from_toml(text).map_err(|e| e.to_string())?;
    let _ = s.to_toml();
    if let Some(model) = &s.model {
        if let Ok(plant) = ModelPlant::new(model) {
            let n = plant.n();
            let x0 =
                s.x0.clone()
                    .filter(|x| x.len() == n)
                    .unwrap_or(vec![0.5; n]);
            let _ = plant.check_smooth(&x0);
            let _ = plant.relative_degree_at(&x0, None, 1e-9);
            let _ = plant.relative_degree_at(&x0, Some(&vec![1.0; n]), 1e-9);
        }
    }
    let runs = s.runs().map_err(|e| e.to_string())?;
    Ok(runs.len())
}

/// Whether an error message is short: a long input is quoted by an excerpt only.
fn short_message(msg: &str) -> bool {
    msg.chars().count() <= 2_000
}

/// Whether a scenario's error message is short where it must be: errors of the model's
/// fields quote expressions by an excerpt. (TOML syntax errors quote the offending line
/// whole, and other fields their value; those are not checked.)
fn short_scenario_message(msg: &str) -> bool {
    !msg.starts_with("model") || short_message(msg)
}

#[test]
fn corpus_scenarios() {
    let files = corpus("toml");
    assert!(files.len() >= 5, "the corpus has {} scenarios", files.len());
    for (name, text) in files {
        let out = guarded(&name, Duration::from_secs(60), move || {
            scenario_targets(&text)
        });
        if let Err(msg) = out {
            assert!(
                short_scenario_message(&msg),
                "{name}: message of {} chars",
                msg.len()
            );
        }
    }
}

#[test]
fn corpus_expressions() {
    let files = corpus("expr");
    assert!(
        files.len() >= 5,
        "the corpus has {} expressions",
        files.len()
    );
    for (name, text) in files {
        // One expression a file; a trailing newline is part of the editor, not the input.
        let src = text.strip_suffix('\n').unwrap_or(&text).to_owned();
        let out = guarded(&name, Duration::from_secs(60), move || {
            expression_targets(&src)
        });
        if let Err(msg) = out {
            assert!(
                short_message(&msg),
                "{name}: message of {} chars",
                msg.len()
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// Property tests over generated inputs
// ---------------------------------------------------------------------------------------

use proptest::prelude::*;
use proptest::test_runner::Config;

/// Cases per property: `PROPTEST_CASES` if set, else `default` (sized so this whole file
/// takes well under 30 s in a debug build on the 2-core machine).
fn cases(default: u32) -> Config {
    let n = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default);
    Config {
        cases: n,
        // Inputs that fail go to the corpus by hand (see tests/fuzz-corpus/README.md).
        failure_persistence: None,
        ..Config::default()
    }
}

/// Numbers an expression or a scenario may contain, ordinary and extreme.
const NUMBERS: [&str; 24] = [
    "0",
    "1",
    "2",
    "0.5",
    ".5",
    "3.",
    "1e3",
    "2.5e-3",
    "1E+2",
    "-1",
    "1e308",
    "1.7976931348623157e308",
    "5e-324",
    "1e-320",
    "1e999",
    "18446744073709551616",
    "00",
    "1e",
    "1.2.3",
    "99999999999999999999999999999999999999999999999999999999999999999999999999999999",
    "nan",
    "inf",
    "0x10",
    "1_000",
];

/// Names: the states, the parameters, the constants, functions, and unknown or odd ones.
const NAMES: [&str; 16] = [
    "x1", "x2", "x3", "M", "g", "pi", "e", "sin", "q", "x4", "_", "ü", "x1_", "E", "inf", "NaN",
];

const FUNCS: [&str; 11] = [
    "sin", "cos", "tan", "exp", "ln", "sqrt", "tanh", "atan", "abs", "sinh", "x1",
];

const OPS: [&str; 5] = ["+", "-", "*", "/", "^"];

/// The longest generated expression, in bytes: repetitions of repetitions would otherwise
/// reach tens of megabytes (whose mere lexing in a debug build takes many seconds).
const MAX_GENERATED: usize = 100_000;

/// `s` cut to at most [`MAX_GENERATED`] bytes (at a char boundary).
fn cap(mut s: String) -> String {
    if s.len() > MAX_GENERATED {
        let mut at = MAX_GENERATED;
        while !s.is_char_boundary(at) {
            at -= 1;
        }
        s.truncate(at);
    }
    s
}

/// A grammar-aware expression: mostly well formed, with extremes in every place.
fn expression() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        prop::sample::select(&NUMBERS[..]).prop_map(str::to_owned),
        prop::sample::select(&NAMES[..]).prop_map(str::to_owned),
        any::<f64>().prop_map(|v| format!("{v}")),
        any::<f64>().prop_map(|v| format!("{v:e}")),
    ];
    leaf.prop_recursive(6, 64, 4, |inner| {
        prop_oneof![
            4 => (inner.clone(), prop::sample::select(&OPS[..]), inner.clone())
                .prop_map(|(a, op, b)| cap(format!("{a} {op} {b}"))),
            2 => inner.clone().prop_map(|a| format!("-{a}")),
            2 => inner.clone().prop_map(|a| format!("({a})")),
            2 => (prop::sample::select(&FUNCS[..]), inner.clone())
                .prop_map(|(f, a)| format!("{f}({a})")),
            1 => (prop::sample::select(&FUNCS[..]), inner.clone(), inner.clone())
                .prop_map(|(f, a, b)| cap(format!("{f}({a}, {b})"))),
            1 => (0usize..160, inner.clone())
                .prop_map(|(n, a)| cap(format!("{}{a}{}", "(".repeat(n), ")".repeat(n)))),
            1 => (0usize..160, inner.clone())
                .prop_map(|(n, a)| cap(format!("{}{a}", "-".repeat(n)))),
            1 => (1usize..3000, prop::sample::select(&OPS[..4]), inner.clone())
                .prop_map(|(n, op, a)| {
                    let n = n.min(MAX_GENERATED / (a.len() + 1)).max(1);
                    cap(vec![a; n].join(op))
                }),
            1 => (1usize..60, inner.clone()).prop_map(|(n, a)| cap(vec![a; n].join("^"))),
        ]
    })
    .prop_map(cap)
}

/// A soup of tokens and stray characters, with or without spaces.
fn token_soup() -> impl Strategy<Value = String> {
    let token = prop_oneof![
        prop::sample::select(&NUMBERS[..]).prop_map(str::to_owned),
        prop::sample::select(&NAMES[..]).prop_map(str::to_owned),
        prop::sample::select(
            &[
                "+", "-", "*", "/", "^", "(", ")", ",", " ", "\t", "\n", "$", "°", "\u{0}", "√",
                "..", "e-", "🦀"
            ][..]
        )
        .prop_map(str::to_owned),
        any::<char>().prop_map(|c| c.to_string()),
    ];
    (prop::collection::vec(token, 0..40), any::<bool>())
        .prop_map(|(t, spaced)| t.join(if spaced { " " } else { "" }))
}

/// The shipped scenario files.
fn examples() -> Vec<(String, String)> {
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

/// One edit of a scenario file's text.
#[derive(Debug, Clone)]
enum Edit {
    /// Replace the `k`-th number with one of [`NUMBERS`] (or a generated one).
    Number(usize, String),
    /// Replace the `k`-th quoted string with this (TOML-quoted) text.
    Text(usize, String),
    /// Delete, duplicate or swap lines.
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    /// Insert a line (a known key with a value, a section header, or junk) before line `k`.
    Insert(usize, String),
    /// Cut the text at a fraction of its length.
    Truncate(f64),
    /// Insert a character at a fraction of its length.
    Char(f64, char),
}

/// Lines worth inserting: every section and many keys, with odd values.
const LINES: [&str; 28] = [
    "horizon = 1e308",
    "horizon = 0",
    "horizon = -1",
    "horizon = 0.0015",
    "x0 = []",
    "x0 = [1e308, -1e308, 0, 0]",
    "x0 = [0, 0, 0, 0, 0, 0, 0, 0, 0]",
    "dhat0 = [0, 1.7976931348623157e308]",
    "dhat0 = [nan, inf]",
    "case = []",
    "condition = []",
    "case = [\"flex\", \"flex\"]",
    "name = \"\"",
    "name = \"../x\"",
    "[sim]\nts = 5e-324",
    "[sim]\nts = 1e308\ncsv_every = 0",
    "[model]\nf = [\"x2\", \"-x1\"]\ng = [\"0\", \"1\"]\nh = \"x1\"",
    "[model]\nf = []\ng = []\nh = \"\"",
    "[model]\nf = [\"x2\", \"-x1\"]\ng = [\"0\", \"abs(x1)\"]\nh = \"x1\"\neta = [\"x2\"]",
    "[model.params]\nx1 = 1",
    "[deadzone]\nd_plus = -1\nd_minus = 1e308",
    "[reference]\nperiod = 0\na = 1e308",
    "[design]\np = 1e308\nlambda = 0",
    "[design]\nlinearization = \"engine\"",
    "[flexdamp]\ngamma = nan",
    "[plant]\nI = 0\nb = -1",
    "a = [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]",
    "[analysis]\nsamples = 0",
];

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        3 => (0usize..64, prop_oneof![
            prop::sample::select(&NUMBERS[..]).prop_map(str::to_owned),
            any::<f64>().prop_map(|v| format!("{v:e}")),
            any::<i64>().prop_map(|v| v.to_string()),
        ]).prop_map(|(k, v)| Edit::Number(k, v)),
        2 => (0usize..16, prop_oneof![expression(), token_soup()])
            .prop_map(|(k, v)| Edit::Text(k, v)),
        1 => (0usize..64).prop_map(Edit::DeleteLine),
        1 => (0usize..64).prop_map(Edit::DuplicateLine),
        1 => (0usize..64, 0usize..64).prop_map(|(a, b)| Edit::SwapLines(a, b)),
        2 => (0usize..64, prop::sample::select(&LINES[..]))
            .prop_map(|(k, l)| Edit::Insert(k, l.to_owned())),
        1 => (0.0..1.0f64).prop_map(Edit::Truncate),
        1 => (0.0..1.0f64, any::<char>()).prop_map(|(f, c)| Edit::Char(f, c)),
    ]
}

/// The byte ranges of the numbers (outside comments and strings, roughly) in `text`.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            && (i == 0
                || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.'));
        if starts {
            let s = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
            let mut j = i;
            while j < b.len() && (b[j].is_ascii_alphanumeric() || b"._+-".contains(&b[j])) {
                j += 1;
            }
            spans.push((s, j));
            i = j;
        } else {
            i += 1;
        }
    }
    spans
}

/// The byte ranges of the double-quoted strings in `text` (with the quotes).
fn string_spans(text: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut open = None;
    for (i, c) in text.char_indices() {
        match (c, open) {
            ('"', None) => open = Some(i),
            ('"', Some(s)) => {
                spans.push((s, i + 1));
                open = None;
            }
            ('\n', _) => open = None,
            _ => {}
        }
    }
    spans
}

/// The char boundary at `frac` of `text`'s length.
fn boundary(text: &str, frac: f64) -> usize {
    let mut at = ((text.len() as f64) * frac) as usize;
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}

fn apply(text: &str, e: &Edit) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    let n = lines.len().max(1);
    match e {
        Edit::Number(k, v) => {
            let spans = number_spans(text);
            match spans.get(k % spans.len().max(1)) {
                Some(&(s, t)) => format!("{}{v}{}", &text[..s], &text[t..]),
                None => text.to_owned(),
            }
        }
        Edit::Text(k, v) => {
            let spans = string_spans(text);
            match spans.get(k % spans.len().max(1)) {
                Some(&(s, t)) => {
                    let quoted = toml::Value::String(v.clone()).to_string();
                    format!("{}{quoted}{}", &text[..s], &text[t..])
                }
                None => text.to_owned(),
            }
        }
        Edit::DeleteLine(k) => {
            if !lines.is_empty() {
                lines.remove(k % n);
            }
            lines.join("\n")
        }
        Edit::DuplicateLine(k) => {
            if !lines.is_empty() {
                let l = lines[k % n];
                lines.insert(k % n, l);
            }
            lines.join("\n")
        }
        Edit::SwapLines(a, b) => {
            if !lines.is_empty() {
                lines.swap(a % n, b % n);
            }
            lines.join("\n")
        }
        Edit::Insert(k, l) => {
            lines.insert(k % (lines.len() + 1), l);
            lines.join("\n")
        }
        Edit::Truncate(f) => text[..boundary(text, *f)].to_owned(),
        Edit::Char(f, c) => {
            let at = boundary(text, *f);
            format!("{}{c}{}", &text[..at], &text[at..])
        }
    }
}

/// A mutated shipped example: the file's name, the edits and the result.
fn mutated_example() -> impl Strategy<Value = (String, String)> {
    let files = examples();
    assert!(!files.is_empty());
    (0..files.len(), prop::collection::vec(edit(), 1..5)).prop_map(move |(k, edits)| {
        let (name, text) = &files[k];
        let out = edits.iter().fold(text.clone(), |t, e| apply(&t, e));
        (format!("{name} with {edits:?}"), out)
    })
}

/// A scenario around a model with generated `f[1]`, `g[1]` and `h`.
fn generated_model() -> impl Strategy<Value = String> {
    (expression(), expression(), expression(), 1usize..4).prop_map(|(f, g, h, n)| {
        let q = |s: &str| toml::Value::String(s.to_owned()).to_string();
        let states: Vec<String> = (1..=n).map(|i| format!("x{i}")).collect();
        let mut fs: Vec<String> = states.iter().skip(1).map(|s| q(s)).collect();
        fs.push(q(&f));
        let mut gs: Vec<String> = vec![q("0"); n - 1];
        gs.push(q(&g));
        format!(
            "name = \"gen\"\ncondition = [\"dzcomp\"]\nx0 = [{}]\n\
             [model]\nf = [{}]\ng = [{}]\nh = {}\n[model.params]\nM = 1.5\ng = 9.81\n",
            vec!["0.3"; n].join(", "),
            fs.join(", "),
            gs.join(", "),
            q(&h)
        )
    })
}

/// The time bound of one generated case (debug build, shared machine).
const CASE_LIMIT: Duration = Duration::from_secs(20);

proptest! {
    #![proptest_config(cases(200))]

    #[test]
    fn generated_expressions(src in expression()) {
        let what = format!("expression {src}");
        let out = guarded(&what, CASE_LIMIT, move || expression_targets(&src));
        if let Err(msg) = out {
            prop_assert!(short_message(&msg), "message of {} chars", msg.len());
        }
    }

    #[test]
    fn token_soups(src in token_soup()) {
        let what = format!("soup {src:?}");
        let out = guarded(&what, CASE_LIMIT, move || expression_targets(&src));
        if let Err(msg) = out {
            prop_assert!(short_message(&msg));
        }
    }
}

proptest! {
    #![proptest_config(cases(120))]

    #[test]
    fn mutated_examples((what, text) in mutated_example()) {
        let out = guarded(&what, CASE_LIMIT, move || scenario_targets(&text));
        if let Err(msg) = out {
            prop_assert!(short_scenario_message(&msg), "message of {} chars", msg.len());
        }
    }

    #[test]
    fn generated_models(text in generated_model()) {
        let what = text.clone();
        let out = guarded(&what, CASE_LIMIT, move || scenario_targets(&text));
        if let Err(msg) = out {
            prop_assert!(short_scenario_message(&msg), "message of {} chars", msg.len());
        }
    }

    #[test]
    fn scenario_soups(text in "[\\[\\]a-z_.=\"0-9, \n{}-]{0,200}") {
        let what = format!("toml {text:?}");
        let out = guarded(&what, CASE_LIMIT, move || scenario_targets(&text));
        if let Err(msg) = out {
            prop_assert!(short_scenario_message(&msg));
        }
    }
}

/// A name that is not a name is quoted by an excerpt: a state, parameter, output or input
/// named by 3000 characters (the shrunk case of `mutated_examples`) used to be quoted whole.
#[test]
fn long_names_are_quoted_by_an_excerpt() {
    let long = "1".repeat(3000);
    let cases = [
        format!("states = [\"{long}\", \"omega\"]"),
        format!("states = [\"theta\", \"omega\"]\noutput = \"{long}\""),
        format!("states = [\"theta\", \"omega\"]\ninput = \"{long}\""),
    ];
    for states in cases {
        let text = format!(
            "[model]\n{states}\nf = [\"omega\", \"-theta\"]\ng = [\"0\", \"1\"]\nh = \"theta\"\n"
        );
        let e = Scenario::from_toml(&text)
            .and_then(|s| s.runs().map(|_| ()))
            .expect_err("a number is not a name");
        let msg = e.to_string();
        assert!(msg.contains("is not a name"), "{msg:.200}");
        assert!(short_message(&msg), "{} characters: {msg:.200}", msg.len());
    }
    let text = format!(
        "[model]\nf = [\"x2\", \"-x1\"]\ng = [\"0\", \"1\"]\nh = \"x1\"\n[model.params]\n\"{long}\" = 1.0\n"
    );
    let msg = Scenario::from_toml(&text)
        .and_then(|s| s.runs().map(|_| ()))
        .expect_err("a number is not a parameter name")
        .to_string();
    assert!(short_message(&msg), "{} characters: {msg:.200}", msg.len());
}
