//! Closed-loop runs of square plants (issue 32, second slice): one input through the square
//! controller is the single-input run bit for bit; the two-link arm learns its four unknown
//! widths and comes back to the error of the run without deadzone (acceptance 2, on a
//! shortened horizon: docs/mimo.md records the full one, measured with the release CLI); a
//! singular decoupling matrix stops a run with a typed error and the rows before it.

use deadzone::mimo::{run_square, SquareRuns};
use deadzone::run::{self, execute_all, RunOptions};
use deadzone::scenario::{Condition, Scenario};
use deadzone_core::Error;

fn example(name: &str) -> String {
    let path = format!("{}/../../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(path).unwrap()
}

fn run_of(runs: &SquareRuns, c: Condition) -> &deadzone::mimo::SquareRun {
    runs.runs.iter().find(|r| r.condition == c).unwrap()
}

/// `examples/dc_motor.toml` written as a plant of one column (`g = [[…]]`, `h = […]`, one
/// `[[deadzone]]`) runs through `mimo::run_square` to the bits of its single-input run, in
/// every signal of every instant of `dz` and `dzcomp`: the same design recipe (`γ`, `k_e`
/// with `a_M = |α(x0)|`), controller, deadzone and integration.
#[test]
fn one_column_is_the_single_input_run() {
    let siso_text = example("dc_motor")
        .replace(
            "horizon = 24.0",
            "horizon = 3.0\ncondition = [\"dz\", \"dzcomp\"]",
        )
        .replace("d_nom = 0.5", "d_nom = 0.5\nlambda = 1.0");
    let mimo_text = siso_text
        .replace("g = [\"0\", \"Kt/(J*R)\"]", "g = [[\"0\", \"Kt/(J*R)\"]]")
        .replace("h = \"theta\"", "h = [\"theta\"]")
        .replace("[deadzone]", "[[deadzone]]\ninput = \"u1\"");
    assert_ne!(siso_text, mimo_text);
    let siso = Scenario::from_toml(&siso_text).unwrap();
    let outcomes = execute_all(&siso.runs().unwrap(), &run::full, &RunOptions::default()).unwrap();
    let square = run_square(&Scenario::from_toml(&mimo_text).unwrap()).unwrap();
    assert_eq!(outcomes.len(), 2);
    for o in &outcomes {
        let r = run_of(&square, o.spec.condition);
        let (a, b) = (&o.trajectory, r.trajectory.channel(0));
        assert_eq!(a.len(), 3001);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (name, x, y) in [
            ("t", &a.t, &b.t),
            ("y", &a.y, &b.y),
            ("zm1", &a.zm1, &b.zm1),
            ("w", &a.w, &b.w),
            ("v", &a.v, &b.v),
            ("u", &a.u, &b.u),
            ("dhat+", &a.dhat[0], &b.dhat[0]),
            ("dhat-", &a.dhat[1], &b.dhat[1]),
            ("x2", &a.x[1], &b.x[1]),
        ] {
            assert_eq!(bits(x), bits(y), "{} {name}", o.spec.stem());
        }
        assert_eq!(o.metrics.to_bits(), r.metrics[0].to_bits());
    }
    let dzcomp = run_of(&square, Condition::Dzcomp);
    assert!(
        dzcomp.trajectory.dhat[0][0].last().unwrap() > &0.1,
        "it learned"
    );
}

/// Acceptance 2 on 40 s of the example's 60 (opt-level 0 keeps the test short): the design
/// knows none of the widths, both joints come back to within 2× of the run without
/// deadzone over the last 20 % (32–40 s), every estimate is within 2 % of its width, and
/// the uncompensated run is far worse (docs/mimo.md has the 60 s table).
#[test]
fn the_arm_learns_its_four_widths() {
    let text = example("two_link_arm").replace("horizon = 60.0", "horizon = 40.0");
    let runs = run_square(&Scenario::from_toml(&text).unwrap()).unwrap();
    let (nodz, dz, comp) = (
        run_of(&runs, Condition::Nodz),
        run_of(&runs, Condition::Dz),
        run_of(&runs, Condition::Dzcomp),
    );
    for r in [nodz, dz, comp] {
        assert!(r.failure.is_none(), "{:?}", r.failure);
        assert_eq!(r.trajectory.len(), 40_001);
    }
    for i in 0..2 {
        let (base, with) = (nodz.metrics[i].rms_last20, comp.metrics[i].rms_last20);
        assert!(with <= 2.0 * base, "joint {i}: {with:e} against {base:e}");
        assert!(
            dz.metrics[i].rms_last20 > 50.0 * with,
            "joint {i}: dz {:e}",
            dz.metrics[i].rms_last20
        );
    }
    let d_true: Vec<[f64; 2]> = runs.design.inputs.iter().map(|i| i.d_true).collect();
    assert_eq!(d_true, [[0.5, 0.3], [0.3, 0.2]]);
    assert!(runs.design.inputs.iter().all(|i| i.dhat0 == [0.0; 2]));
    for (k, e) in comp.width_errors(&d_true).iter().enumerate() {
        assert!(*e < 0.02, "width {k}: {e}");
    }
}

/// A decoupling matrix `A = diag(1, x1)` that turns singular when `x1` is driven through 0:
/// the run stops at the first instant whose pivot falls below `mimo.pivot_min`, with the core's
/// typed error, the time and the state, and keeps every row before it (no NaN written).
#[test]
fn a_singular_decoupling_matrix_stops_the_run() {
    let text = r#"
name = "pinch"
x0 = [1.0, 0.0]
condition = ["dzcomp"]
horizon = 4.0
[model]
name = "pinch"
states = ["x1", "x2"]
f = ["0", "0"]
g = [["1", "0"], ["0", "x1"]]
h = ["x1", "x2"]
[[deadzone]]
input = "u1"
d_plus = 0.1
d_minus = 0.1
[[deadzone]]
input = "u2"
d_plus = 0.1
d_minus = 0.1
[reference]
period = 4.0
a = 0.0
[mimo]
pivot_min = 0.05
[[mimo.output]]
output = "y1"
offset = 1.0
a = -2.0
[analysis]
lo = [0.5, -1.0]
hi = [1.5, 1.0]
"#;
    let runs = run_square(&Scenario::from_toml(text).unwrap()).unwrap();
    let r = &runs.runs[0];
    let failure = r.failure.as_deref().unwrap();
    assert!(
        failure.contains("the decoupling matrix A(x) is singular"),
        "{failure}"
    );
    assert!(
        failure.starts_with("simulation stopped at t = "),
        "{failure}"
    );
    let n = r.trajectory.len();
    assert!(n > 10 && n < 4001, "{n}");
    let x1 = &r.trajectory.x[0];
    assert!(x1.iter().all(|v| v.abs() >= 0.05 && v.is_finite()));
    assert!(r.trajectory.w.iter().flatten().all(|v| v.is_finite()));
    // The error itself, from the simulator.
    let e = deadzone::mimo::simulate_m(&runs.plant, &runs.design, Condition::Dzcomp, &runs.config)
        .unwrap_err();
    assert!(matches!(
        e.failure,
        deadzone::sim::Failure::Controller(Error::SingularDecoupling { .. })
    ));
    assert_eq!(e.step, n);
    assert_eq!(e.partial.len(), n);
}

/// The tables of `[mimo]` name outputs and inputs the model has, each once; the tables of a
/// single-input run that this run does not read are refused by name.
#[test]
fn mimo_tables_are_checked_by_name() {
    let base = example("two_link_arm");
    let err = |text: String| {
        run_square(&Scenario::from_toml(&text).unwrap())
            .unwrap_err()
            .to_string()
    };
    let e = err(base.replace("output = \"theta2\"", "output = \"theta3\""));
    assert!(
        e.starts_with("mimo.output[1].output: \"theta3\" is not an output of the model"),
        "{e}"
    );
    let e = err(base.replace("output = \"theta2\"", "output = \"theta1\""));
    assert!(
        e.starts_with("mimo.output[1].output: \"theta1\" has a table already"),
        "{e}"
    );
    let e = err(format!("{base}\n[[mimo.input]]\ninput = \"tau9\"\n"));
    assert!(
        e.starts_with("mimo.input[0].input: \"tau9\" is not an input of the model"),
        "{e}"
    );
    let e = err(format!(
        "{base}\n[[mimo.input]]\ninput = \"tau1\"\ngamma = -1.0\n"
    ));
    assert!(e.starts_with("mimo.input[0].gamma:"), "{e}");
    let e = err(base.replace("period = 5.0", "period = 0.0"));
    assert!(e.starts_with("mimo.output[1].period:"), "{e}");
    let e = err(base.replace(
        "condition = [\"nodz\", \"dz\", \"dzcomp\"]",
        "condition = [\"robust\"]",
    ));
    assert!(e.starts_with("condition:"), "{e}");
    // What a single-input run reads and a run of several inputs does not: refused, not unread.
    let e = err(format!("dhat0 = [0.1, 0.1]\n{base}"));
    assert!(
        e.starts_with("dhat0: not built for a plant of several inputs yet"),
        "{e}"
    );
    let e = err(format!("{base}\n[compensator]\nmembership = \"tanh\"\n"));
    assert!(
        e.starts_with("compensator: not built for a plant of several inputs yet"),
        "{e}"
    );
}

/// The normal form the loop evaluates (`CompiledNormalForm`, one native program per channel)
/// is `normal_form_into`'s over dual numbers bit for bit, for the two-link arm (`ρ = (2, 2)`)
/// and the three tanks (`ρ = (1, 1)`), over 200 states of each: the programs change the cost
/// of a step, not its values. So is `f + Σ g_j u_j` from the plant's one program of `f` and
/// every `g_j`.
#[test]
fn the_compiled_normal_form_is_the_dual_numbers_to_the_bit() {
    use deadzone::mimo::{normal_form_into, CompiledNormalForm, SquarePlant, MAX_INPUTS};
    use deadzone::plant::model::MAX_STATES;
    for (name, scale) in [("two_link_arm", 3.0), ("three_tank", 0.5)] {
        let s = Scenario::from_toml(&example(name)).unwrap();
        let (plant, _, design) = s.square_design().unwrap();
        let rho = design.rho();
        let compiled = CompiledNormalForm::new::<_, MAX_STATES, MAX_INPUTS>(&plant, &rho)
            .expect("both plants trace");
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        for _ in 0..200 {
            let mut x = [0.0; MAX_STATES];
            for (k, v) in x.iter_mut().take(plant.states().len()).enumerate() {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
                *v = design.x0[k] + scale * (u - 0.5);
            }
            let (mut xi, mut b, mut a) = ([0.0; 8], [0.0; 4], [[0.0; 4]; 4]);
            let (mut xi2, mut b2, mut a2) = ([0.0; 8], [0.0; 4], [[0.0; 4]; 4]);
            compiled.eval(&x, &mut xi, &mut b, |i, j, v| a[i][j] = v);
            normal_form_into(&plant, &x, &rho, &mut xi2, &mut b2, |i, j, v| a2[i][j] = v);
            let bits = |v: &[f64]| v.iter().map(|c| c.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&xi), bits(&xi2), "{name} xi at {x:?}");
            assert_eq!(bits(&b), bits(&b2), "{name} b at {x:?}");
            assert_eq!(
                bits(a.as_flattened()),
                bits(a2.as_flattened()),
                "{name} A at {x:?}"
            );
            // The RK4 stages' f + Σ g_j u_j from the traced program of f, g_1 … g_m.
            let u = [0.7, -1.3];
            let mut d = SquarePlant::f(&plant, &x);
            for (j, uj) in u.iter().enumerate() {
                for (di, gi) in d.iter_mut().zip(SquarePlant::g(&plant, &x, j)) {
                    *di += gi * uj;
                }
            }
            assert_eq!(
                bits(&plant.dynamics(&x, &u)),
                bits(&d),
                "{name} dynamics at {x:?}"
            );
        }
    }
}
