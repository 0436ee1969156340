//! The measured world (docs/sensing.md, issue 29): sensors, estimators and the drive as
//! scenario tables. The difference estimator reproduces the independent implementation's
//! numbers, the Kalman filter keeps tracking and learning through 16-bit encoders, the
//! high-gain observer tracks from the link encoder alone, the drive saturates and delays, the
//! default changes nothing, and every bad field is named.

use deadzone::recording::Recording;
use deadzone::run::{execute, RunOptions, RunOutcome};
use deadzone::scenario::{Condition, Scenario};

/// The 16-bit link encoder alone.
const LINK: &str = r#"
[[sensors.channel]]
name = "link encoder"
of = "x1"
counts = 65536
"#;

const ENCODERS: &str = r#"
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
"#;

fn run_all(text: &str) -> Vec<RunOutcome> {
    Scenario::from_toml(text)
        .unwrap()
        .runs()
        .unwrap()
        .iter()
        .map(|spec| execute(spec, Recording::default(), &RunOptions::default()).unwrap())
        .collect()
}

fn outcome<'a>(runs: &'a [RunOutcome], case: &str, c: Condition) -> &'a RunOutcome {
    runs.iter()
        .find(|o| o.spec.case() == case && o.spec.condition == c)
        .unwrap()
}

/// The issue's table was made by an independent pure-Python loop of the `main` scenario with
/// exactly the difference map of docs/sensing.md (16-bit encoders, `ω_f = 500 rad/s`, no
/// delay): last-20 % RMS 1.87e-3 (flex) and 6.4e-4 (flexdamp), widths 0.06/0.18 and
/// 1.15/0.77. The same map here gives the same numbers to the digits the table gives.
#[test]
fn the_difference_estimator_matches_the_independent_loop() {
    let runs = run_all(&format!(
        "condition = \"dzcomp\"\n{ENCODERS}\n[estimator]\nkind = \"difference\"\nomega_f = 500.0\n"
    ));
    for (case, rms, dp, dm) in [
        ("flex", 1.87e-3, 0.06, 0.18),
        ("flexdamp", 6.4e-4, 1.15, 0.77),
    ] {
        let m = &outcome(&runs, case, Condition::Dzcomp).metrics;
        assert!(
            (m.rms_last20 / rms - 1.0).abs() < 0.01,
            "{case}: {:e}",
            m.rms_last20
        );
        assert!(
            (m.final_dhat_plus - dp).abs() < 0.006,
            "{case}: {}",
            m.final_dhat_plus
        );
        assert!(
            (m.final_dhat_minus - dm).abs() < 0.006,
            "{case}: {}",
            m.final_dhat_minus
        );
    }
}

/// Through the same encoders, read one period late, the Kalman filter keeps the paper's
/// method and the robust mode within 3× of the exact state with the same delay, and both
/// learn the widths within 10 %.
#[test]
fn the_kalman_filter_tracks_and_learns_through_encoders() {
    let base = format!("condition = [\"dzcomp\", \"robust\"]\n{ENCODERS}\n[actuator]\ndelay = 1\n");
    let exact = run_all(&base);
    let ekf = run_all(&format!("{base}\n[estimator]\nkind = \"ekf\"\n"));
    for case in ["flex", "flexdamp"] {
        for c in [Condition::Dzcomp, Condition::Robust] {
            let (e, k) = (
                &outcome(&exact, case, c).metrics,
                &outcome(&ekf, case, c).metrics,
            );
            assert!(
                k.rms_last20 <= 3.0 * e.rms_last20,
                "{case} {c}: {:e} against {:e} with the exact state",
                k.rms_last20,
                e.rms_last20
            );
            for d in [k.final_dhat_plus, k.final_dhat_minus] {
                assert!((d / 0.2 - 1.0).abs() < 0.1, "{case} {c}: d̂ = {d}");
            }
        }
    }
}

/// The drive's delay, predicted over (`[estimator] predict`): through the same encoders read
/// one period late, the Kalman filter's model carries `x̂` to the instant the command acts,
/// and the delayed loop tracks within 3× of the undelayed loop on the exact state (or of
/// the encoder's `q/√12 = 2.8e-5 rad`), where without the prediction the robust mode is ~100×
/// off (measured over 36 s, flex: 1.2e-6 against 9.5e-5 without; undelayed exact 5.0e-7).
#[test]
fn the_prediction_over_the_delay_recovers_the_undelayed_loop() {
    let base = format!(
        "case = \"flex\"\ncondition = [\"dzcomp\", \"robust\"]\nhorizon = 36.0\n{ENCODERS}\n"
    );
    let undelayed = run_all(&base);
    let late = format!("{base}[actuator]\ndelay = 1\n[estimator]\nkind = \"ekf\"\n");
    let plain = run_all(&late);
    let predicted = run_all(&format!("{late}predict = true\n"));
    let floor = std::f64::consts::TAU / 65536.0 / 12f64.sqrt();
    let rms = |runs: &[RunOutcome], c| outcome(runs, "flex", c).metrics.rms_last20;
    for c in [Condition::Dzcomp, Condition::Robust] {
        let (exact, without, with) = (rms(&undelayed, c), rms(&plain, c), rms(&predicted, c));
        assert!(
            with <= (3.0 * exact).max(floor),
            "{c}: {with:e} against {exact:e} undelayed"
        );
        assert!(with < without, "{c}: {with:e} against {without:e} without");
        let m = &outcome(&predicted, "flex", c).metrics;
        for d in [m.final_dhat_plus, m.final_dhat_minus] {
            assert!((d / 0.2 - 1.0).abs() < 0.1, "{c}: d̂ = {d}");
        }
    }
    let robust = Condition::Robust;
    assert!(rms(&predicted, robust) * 10.0 < rms(&plain, robust));
}

/// ±5 % model error on the link and the motor (`I` +4 %, `M` −5 %, `ke` +5 %, `J` −3 %),
/// flex, robust mode, 24 s: reading the joint filter on `[x; I, M, b]`, it tracks within 3×
/// of the exact state (measured: 3.10e-4 against 2.97e-4 rad); with the nominal model in the
/// filter, `x̂₁` drifts off the encoder and the error is more than 10× (measured: 2.71e-2).
#[test]
fn the_joint_filter_tracks_under_model_error() {
    let base = format!(
        "case = \"flex\"\ncondition = \"robust\"\nhorizon = 24.0\n{ENCODERS}\n[actuator]\ndelay = 1\n\
         [robust]\n[truth.rel]\nI = 0.04\nM = -0.05\nke = 0.05\nJ = -0.03\n"
    );
    let rms = |estimator: &str| {
        let runs = run_all(&format!("{base}[estimator]\n{estimator}\n"));
        outcome(&runs, "flex", Condition::Robust).metrics.rms_last20
    };
    let exact = rms("kind = \"exact\"");
    let nominal = rms("kind = \"ekf\"\nparam_rel = 0.05");
    let joint = rms("kind = \"ekf\"\nparam_rel = 0.05\nparams = [\"I\", \"M\", \"b\"]");
    assert!(
        joint <= 3.0 * exact,
        "joint {joint:e} against exact {exact:e}"
    );
    assert!(
        nominal > 10.0 * exact,
        "nominal {nominal:e} against exact {exact:e}"
    );
}

/// The high-gain observer's table (a channel of the output `x1` must precede it).
const HIGH_GAIN: &str = "[estimator]\nkind = \"high_gain\"\n";

/// Khalil's high-gain observer from the 16-bit link encoder alone (`flex`, `ρ = n = 4`), the
/// command one period late: both controllers track with bounded error, at the default
/// `ε = 10 T_s` and at `ε = 50 T_s`. Measured (last-20 % RMS of `e`, exact state 1.08e-4
/// for `dzcomp`, 9.5e-5 for `robust`): `dzcomp` 1.0e-2 at `10 T_s` and 1.5e-3 at `50 T_s`,
/// `robust` 9.5e-5 and 9.3e-5; the tolerances (and those of the largest `|e|`) are 1.5 times
/// those. The quantization,
/// amplified by the gains `C(4, i)/ε^i`, is what costs `dzcomp` (without it `ε = 10 T_s` gives
/// 1.7e-4); the robust mode's own observer keeps its error at the exact state's, but its
/// width identifier, which regresses on `x̂`, runs to its bound (0.5).
#[test]
fn the_high_gain_observer_tracks_from_the_link_encoder() {
    let base = format!(
        "case = \"flex\"\ncondition = [\"dzcomp\", \"robust\"]\n{LINK}\n[actuator]\ndelay = 1\n{HIGH_GAIN}"
    );
    // (epsilon, [dzcomp, robust] tolerances of the last-20 % RMS and maximum of |e|)
    let cases = [
        ("", [(1.5e-2, 1.8e-2), (1.5e-4, 3.3e-4)]),
        ("epsilon = 0.05\n", [(2.3e-3, 9.5e-3), (1.5e-4, 2.9e-4)]),
    ];
    for (epsilon, tolerances) in cases {
        let runs = run_all(&format!("{base}{epsilon}"));
        for (c, (rms, max)) in [Condition::Dzcomp, Condition::Robust]
            .into_iter()
            .zip(tolerances)
        {
            let o = outcome(&runs, "flex", c);
            let m = &o.metrics;
            assert!(o.failure.is_none(), "{epsilon}{c}: {:?}", o.failure);
            assert!(
                m.rms_last20 < rms && m.max_abs_last20 < max,
                "{epsilon}{c}: last-20 % RMS {:e}, max {:e}",
                m.rms_last20,
                m.max_abs_last20
            );
        }
    }
}

/// A text plant (`examples/dc_motor.toml`, `ρ = n = 2`, run in the loop's array of
/// `MAX_STATES`) through a 12-bit encoder on `theta` and the default `ε`: the paper's method
/// tracks and learns the widths. Measured: last-20 % RMS 9.7e-5 rad (the exact state 4.0e-5,
/// the Kalman filter on the same encoder 5.7e-5), widths 0.498/0.3995 of 0.5/0.4.
#[test]
fn the_high_gain_observer_runs_a_text_plant() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/dc_motor.toml");
    let plant = std::fs::read_to_string(path).unwrap();
    let runs = run_all(&format!(
        "condition = \"dzcomp\"\n{plant}\n[[sensors.channel]]\nname = \"motor encoder\"\nof = \"theta\"\ncounts = 4096\n{HIGH_GAIN}"
    ));
    let o = &runs[0];
    assert!(o.failure.is_none(), "{:?}", o.failure);
    let m = &o.metrics;
    assert!(m.rms_last20 < 1.5e-4, "{:e}", m.rms_last20);
    assert!(
        (m.final_dhat_plus / 0.5 - 1.0).abs() < 0.02,
        "{}",
        m.final_dhat_plus
    );
    assert!(
        (m.final_dhat_minus / 0.4 - 1.0).abs() < 0.02,
        "{}",
        m.final_dhat_minus
    );
}

/// The Kalman filter's estimate matters: with the difference estimator the robust mode's
/// identifier differences quantized angles twice and its widths run to the bound.
#[test]
fn the_difference_estimator_misleads_the_identifier() {
    let runs = run_all(&format!(
        "condition = \"robust\"\n{ENCODERS}\n[estimator]\nkind = \"difference\"\n"
    ));
    let m = &outcome(&runs, "flex", Condition::Robust).metrics;
    assert!(
        (m.final_dhat_plus / 0.2 - 1.0).abs() > 0.5,
        "{}",
        m.final_dhat_plus
    );
}

/// `[actuator]`: the recorded command never exceeds `v_max`, and a delay of 3 periods shifts
/// it by exactly 3 rows (0 before), against the same run without the drive.
#[test]
fn the_drive_saturates_and_delays() {
    let base = "condition = \"nodz\"\nhorizon = 2.0\n";
    let free = run_all(base);
    let sat = run_all(&format!("{base}[actuator]\nv_max = 1.5\n"));
    let v = |o: &RunOutcome| {
        assert_eq!(o.every, 1);
        o.trajectory.v.clone()
    };
    let (vf, vs) = (v(&free[0]), v(&sat[0]));
    assert!(
        vf.iter().any(|x| x.abs() > 1.5),
        "the free command exceeds the limit"
    );
    assert!(vs.iter().all(|x| x.abs() <= 1.5));
    assert!(vs.iter().any(|x| x.abs() == 1.5));
    // A delay of 3: the command computed at k (w, as nothing compensates) is applied at
    // k + 3, and 0 before.
    let delayed = run_all("condition = \"nodz\"\nhorizon = 0.05\n[actuator]\ndelay = 3\n");
    let t = &delayed[0].trajectory;
    assert_eq!(&t.v[..3], &[0.0; 3]);
    assert!(t.w[..t.w.len() - 3].iter().any(|w| *w != 0.0));
    for k in 3..t.v.len() {
        assert_eq!(t.v[k], t.w[k - 3], "row {k}");
    }
}

/// No `[sensors]`, `[actuator]` or `[estimator]`: the run spec is the paper's, and its JSON
/// says nothing of sensing (the pinned outputs are unchanged).
#[test]
fn the_default_is_the_exact_state() {
    let s = Scenario::main();
    for spec in s.runs().unwrap() {
        assert!(spec.sensing.is_default());
        let json = serde_json::to_string(&spec).unwrap();
        assert!(!json.contains("sensing"), "{json}");
    }
    // A non-default sensing round-trips through the run's JSON.
    let s = Scenario::from_toml(&format!("{ENCODERS}\n[estimator]\nkind = \"ekf\"\n")).unwrap();
    let spec = s.runs().unwrap().remove(0);
    let back: deadzone::scenario::RunSpec =
        serde_json::from_str(&serde_json::to_string(&spec).unwrap()).unwrap();
    assert_eq!(back, spec);
}

/// Every bad field gets one error that names it and says why.
#[test]
fn bad_sensing_is_named() {
    let with = |tables: &str| Scenario::from_toml(tables).and_then(|s| s.runs().map(|_| ()));
    let channel = |body: &str| format!("[[sensors.channel]]\nname = \"encoder\"\n{body}\n");
    let cases: Vec<(String, &str, &str)> = vec![
        (channel("of = \"x1\"\nquantum = -1e-4"), "sensors.channel[0].quantum", ""),
        (channel("of = \"x1\"\ndelay = 1.5"), "sensors.channel[0].delay", "whole number"),
        (channel("of = \"x9\""), "sensors.channel[0].of", "x9"),
        (channel("of = \"x1\"\nrate = \"x7\""), "sensors.channel[0].rate", "x7"),
        (channel("of = \"x1 + x3\"\nrate = \"x2\""), "sensors.channel[0].rate", "expression"),
        (channel("of = \"x1\"\nquantum = 1e-4\ncounts = 4096"), "sensors.channel[0].counts", "not both"),
        (channel("of = \"x1\"\ncounts = 4096.5"), "sensors.channel[0].counts", ""),
        (channel("of = \"x1\"\nnoise_sd = -1"), "sensors.channel[0].noise_sd", ""),
        ("[[sensors.channel]]\nof = \"x1\"".into(), "sensors.channel[0].name", "what the sensor is"),
        (format!("{}[estimator]\nkind = \"difference\"", channel("of = \"x1\"\nrate = \"x2\"")), "estimator.kind", "x3"),
        ("[estimator]\nkind = \"ekf\"".into(), "estimator.kind", "sensors.channel"),
        (format!("{}[estimator]\nkind = \"ekf\"", channel("of = \"x1 * 1e300 * 1e300\"")), "sensors.channel", "not finite"),
        ("[estimator]\nkind = \"kalman\"".into(), "kind", "kalman"),
        ("[estimator]\nkind = \"difference\"\nomega_f = 0.0\n[[sensors.channel]]\nname = \"e\"\nof = \"x1\"\nrate = \"x2\"\n[[sensors.channel]]\nname = \"m\"\nof = \"x3\"\nrate = \"x4\"".into(), "estimator.omega_f", ""),
        ("[actuator]\nv_max = 0.0".into(), "actuator.v_max", ""),
        ("[actuator]\ndelay = 9".into(), "actuator.delay", "at most 8"),
        (format!("{}[estimator]\nkind = \"ekf\"\np0 = [1.0]", channel("of = \"x1\"")), "estimator.p0", "one value per state"),
        (format!("{}[estimator]\nkind = \"ekf\"\nparam_rel = 0.05\nparams = [\"I\", \"Q\"]", channel("of = \"x1\"")), "estimator.params[1]", "Q"),
        (format!("{}[estimator]\nkind = \"ekf\"\nparam_rel = 0.05\nparams = [\"I\", \"I\"]", channel("of = \"x1\"")), "estimator.params[1]", "twice"),
        (format!("{}[estimator]\nkind = \"ekf\"\nparams = [\"I\"]", channel("of = \"x1\"")), "estimator.param_rel", "prior"),
        (format!("{}[estimator]\nkind = \"ekf\"\npredict = true", channel("of = \"x1\"")), "estimator.predict", "no delay"),
        (format!("case = \"flex\"\n{}[actuator]\ndelay = 1\n{HIGH_GAIN}predict = true", channel("of = \"x1\"")), "estimator.predict", "\"ekf\""),
        (format!("case = \"flexdamp\"\n{}{HIGH_GAIN}", channel("of = \"x1\"")), "estimator.kind", "rho = 3 < n = 4"),
        (format!("case = \"flex\"\n{}{HIGH_GAIN}", channel("of = \"x3\"")), "estimator.kind", "of = \"x1\""),
        (format!("case = \"flex\"\n{}{HIGH_GAIN}epsilon = 0.0", channel("of = \"x1\"")), "estimator.epsilon", ""),
        (format!("case = \"flex\"\n{}{HIGH_GAIN}epsilon = 1e300", channel("of = \"x1\"")), "estimator.epsilon", "rounds to 1"),
        (format!("case = \"flex\"\n{}{HIGH_GAIN}bounds = [1.0, 2.0]", channel("of = \"x1\"")), "estimator.bounds", "4 values"),
        (format!("case = \"flex\"\n{}{HIGH_GAIN}bounds = [1.0, -2.0, 1.0, 1.0]", channel("of = \"x1\"")), "estimator.bounds[1]", ""),
    ];
    for (text, field, why) in cases {
        let e = with(&text).expect_err(&text).to_string();
        assert!(e.contains(field) && e.contains(why), "{text}\n→ {e}");
    }
}

/// A plant whose third state no channel sees, through any derivative, is refused for the
/// Kalman filter with the observability rank and the state's name; measured, it is accepted.
#[test]
fn an_unobservable_plant_is_refused_for_the_kalman_filter() {
    let plant = r#"
name = "hidden"
horizon = 1.0
condition = "nodz"
x0 = [0.0, 0.0, 0.1]
[model]
name = "hidden"
states = ["p", "s", "q"]
f = ["s", "-p - s", "-q"]
g = ["0", "1", "0"]
h = "p"
[estimator]
kind = "ekf"
[[sensors.channel]]
name = "position"
of = "p"
"#;
    let e = Scenario::from_toml(plant)
        .unwrap()
        .runs()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("sensors.channel") && e.contains("rank 2 < n = 3") && e.contains("q"),
        "{e}"
    );
    let seen = format!("{plant}[[sensors.channel]]\nname = \"q gauge\"\nof = \"q + p\"\n");
    assert!(Scenario::from_toml(&seen).unwrap().runs().is_ok());
}

fn example(name: &str) -> Scenario {
    let path = format!("{}/../../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scenario::from_toml(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

/// The text-plant examples with real sensors: the compensated run through the sensors and
/// the Kalman filter stays within 3× of `max(the exact state's error, q/√12)` of the channel
/// that measures the output, and learns the widths it excites within 10 % (the tanks' pump
/// never reverses: its `d₋` is not excited).
#[test]
fn the_sensor_examples_track_and_learn() {
    for (name, q, excited) in [
        ("two_tank_level_sensor", 1e-3, [true, false]),
        (
            "dc_motor_encoder",
            2.0 * std::f64::consts::PI / 4096.0,
            [true, true],
        ),
    ] {
        let mut s = example(name);
        s.condition = vec![Condition::Dzcomp];
        // Half the file's horizon (two periods of the reference): the widths are learned by
        // then, and a debug build runs the Kalman filter's dual numbers unoptimized.
        s.horizon /= 2.0;
        let mut exact = s.clone();
        exact.estimator.kind = deadzone::scenario::EstimatorKind::Exact;
        // The exact state has no model to predict over the delay with.
        exact.estimator.predict = false;
        let run = |s: &Scenario| {
            let o = execute(
                &s.runs().unwrap()[0],
                Recording::default(),
                &RunOptions::default(),
            )
            .unwrap();
            assert!(o.failure.is_none(), "{name}: {:?}", o.failure);
            o.metrics
        };
        let (m, e) = (run(&s), run(&exact));
        let bound = 3.0 * e.rms_last20.max(q / 12f64.sqrt());
        assert!(
            m.rms_last20 <= bound,
            "{name}: {:e} > {bound:e}",
            m.rms_last20
        );
        let d = [s.deadzone.d_plus, s.deadzone.d_minus];
        for ((est, truth), on) in [m.final_dhat_plus, m.final_dhat_minus]
            .iter()
            .zip(d)
            .zip(excited)
        {
            assert!(
                !on || (est / truth - 1.0).abs() < 0.1,
                "{name}: {est} vs {truth}"
            );
        }
    }
}

/// The acceptance studies resolve (every draw's runs), with the sensing of their files.
#[test]
fn the_encoder_studies_plan() {
    for name in [
        "arm_encoders",
        "arm_encoders_exact",
        "arm_encoders_model_error",
    ] {
        let s = example(name);
        let jobs = deadzone::study::montecarlo::plan(&s).unwrap();
        assert!(!jobs.is_empty());
        let spec = jobs[0].spec.as_ref().unwrap();
        assert_eq!(spec.sensing.channels.len(), 2, "{name}");
        assert_eq!(spec.sensing.delay, 1, "{name}");
        // Draws differ in their noise seed.
        let other = jobs.last().unwrap().spec.as_ref().unwrap();
        assert_ne!(spec.sensing.seed, other.sensing.seed, "{name}");
    }
}
