//! Square plants of several inputs and outputs (issue 32, first slice): the normal form of
//! every example equals a derivation written out here from the physics, independently of the
//! file's expressions; bad input is an error naming its field; the verdict refuses a singular
//! decoupling matrix, a plant that needs dynamic extension, and degrees that are not defined.
//! Each comparison would fail on a swapped index or a flipped sign.

use deadzone::mimo::{normal_form, Refusal, SquareVerdict, ZeroDynamics};
use deadzone::plant::model::{InputField, OutputMap};
use deadzone::scenario::{InputDeadzone, Scenario};
use nalgebra::{DMatrix, Matrix2, Matrix3, Vector2, Vector3};

fn load(name: &str) -> Scenario {
    let path = format!("{}/../../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scenario::from_toml(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

/// `|a − b|_max / |b|_max`.
fn rel_max(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

fn entries(a: &DMatrix<f64>) -> Vec<f64> {
    (0..a.nrows())
        .flat_map(|i| (0..a.ncols()).map(move |j| (i, j)))
        .map(|(i, j)| a[(i, j)])
        .collect()
}

/// States spread over a box (a Halton sequence), for the comparisons.
fn states(lo: &[f64], hi: &[f64], count: usize) -> Vec<Vec<f64>> {
    deadzone::analysis::halton_box(lo, hi, count)
}

/// The two-link arm from its physical values (the file's comment): `M(q)`, `C q̇`, `G(q)`.
struct Arm {
    a: f64,
    b: f64,
    d: f64,
    e1: f64,
    e2: f64,
}

impl Arm {
    fn physical() -> Self {
        let (m1, l1, lc1, i1) = (1.2, 0.5, 0.25, 0.025);
        let (m2, lc2, i2) = (0.8, 0.2, 0.0107);
        let g0 = 9.81;
        Self {
            a: i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2),
            b: m2 * l1 * lc2,
            d: i2 + m2 * lc2 * lc2,
            e1: (m1 * lc1 + m2 * l1) * g0,
            e2: m2 * lc2 * g0,
        }
    }

    /// `(M(q)⁻¹, M⁻¹ (−C q̇ − G − F q̇))`, `M` inverted numerically.
    fn accelerations(&self, x: &[f64]) -> (Matrix2<f64>, Vector2<f64>) {
        let (q1, q2, w1, w2) = (x[0], x[1], x[2], x[3]);
        let c2 = q2.cos();
        let m = Matrix2::new(
            self.a + 2.0 * self.b * c2,
            self.d + self.b * c2,
            self.d + self.b * c2,
            self.d,
        );
        let coriolis = Vector2::new(
            -self.b * q2.sin() * (2.0 * w1 * w2 + w2 * w2),
            self.b * q2.sin() * w1 * w1,
        );
        let gravity = Vector2::new(
            self.e1 * q1.cos() + self.e2 * (q1 + q2).cos(),
            self.e2 * (q1 + q2).cos(),
        );
        let friction = Vector2::new(0.05 * w1, 0.03 * w2);
        let inv = m.try_inverse().unwrap();
        (inv, inv * (-coriolis - gravity - friction))
    }
}

/// The arm's file: its lumped parameters are those of the physical values, and at states
/// over every posture `A(x) = M(q)⁻¹`, `b(x) = M⁻¹(−C q̇ − G − F q̇)`, `ξ = (q1, w1, q2, w2)`.
#[test]
fn the_arms_normal_form_is_its_inverse_inertia_matrix() {
    let s = load("two_link_arm");
    let arm = Arm::physical();
    let params = &s.model.as_ref().unwrap().params;
    for (name, v) in [
        ("a", arm.a),
        ("b", arm.b),
        ("d", arm.d),
        ("e1", arm.e1),
        ("e2", arm.e2),
    ] {
        assert!(
            rel_max(&[params[name]], &[v]) < 1e-12,
            "{name}: {} vs {v}",
            params[name]
        );
    }
    let plant = s.square_plant().unwrap();
    let (mut worst_a, mut worst_b) = (0.0f64, 0.0f64);
    for x in states(&[-3.1, -3.1, -2.0, -2.0], &[3.1, 3.1, 2.0, 2.0], 200) {
        let nf = normal_form(&plant, &plant.state(&x), &[2, 2]);
        let (inv, b) = arm.accelerations(&x);
        let want: Vec<f64> = vec![inv[(0, 0)], inv[(0, 1)], inv[(1, 0)], inv[(1, 1)]];
        worst_a = worst_a.max(rel_max(&entries(&nf.a), &want));
        worst_b = worst_b.max(rel_max(&nf.b, &[b[0], b[1]]));
        assert_eq!(nf.xi, vec![vec![x[0], x[2]], vec![x[1], x[3]]]);
    }
    eprintln!("two_link_arm: max relative error of A {worst_a:.2e}, of b {worst_b:.2e}");
    assert!(worst_a < 1e-12 && worst_b < 1e-12, "{worst_a} {worst_b}");
    let (_, a) = s.analyze_square().unwrap();
    assert_eq!(a.rho, Some(vec![2, 2]));
    assert_eq!(a.zero_dynamics_dim(), Some(0));
    assert_eq!(a.zero_dynamics, ZeroDynamics::None);
    assert_eq!(a.verdict, SquareVerdict::Full);
    // M⁻¹ at q2 = 0: det = a d − d² − b², the smallest over postures.
    let det = arm.a * arm.d - arm.d * arm.d - arm.b * arm.b;
    assert!(rel_max(&[a.det], &[1.0 / det]) < 1e-12, "{}", a.det);
}

/// `A` is not symmetric once the outputs are not the joint angles: with the second output the
/// absolute angle of link 2, `q1 + q2`, row 2 of `A` is the sum of the rows of `M⁻¹`, and
/// `A_12 ≠ A_21`. A swapped index in `A_ij = L_gj L_f^(ρ_i−1) h_i` fails here.
#[test]
fn a_non_symmetric_decoupling_matrix_keeps_its_indices() {
    let mut s = load("two_link_arm");
    s.model.as_mut().unwrap().h = vec!["q1".to_string(), "q1 + q2".into()].into();
    let plant = s.square_plant().unwrap();
    let arm = Arm::physical();
    for x in states(&[-3.1, -3.1, -2.0, -2.0], &[3.1, 3.1, 2.0, 2.0], 50) {
        let nf = normal_form(&plant, &plant.state(&x), &[2, 2]);
        let (inv, b) = arm.accelerations(&x);
        let t = Matrix2::new(1.0, 0.0, 1.0, 1.0);
        let (want, wb) = (t * inv, t * b);
        let want = [want[(0, 0)], want[(0, 1)], want[(1, 0)], want[(1, 1)]];
        assert!(
            rel_max(&entries(&nf.a), &want) < 1e-12,
            "{} vs {want:?}",
            nf.a
        );
        assert!(rel_max(&nf.b, &[wb[0], wb[1]]) < 1e-12);
        assert!((nf.a[(0, 1)] - nf.a[(1, 0)]).abs() > 1.0, "{}", nf.a);
        assert_eq!(nf.xi[1], vec![x[0] + x[1], x[2] + x[3]]);
    }
}

/// The three tanks: `A = diag(k1/A, k2/A)`, `b` the outflows, one zero-dynamics state whose
/// eigenvalue is `∂ḣ3/∂h3 = −(c13/(2√(h1−h3)) + c32/(2√(h3−h2)))/A`: stable, accepted.
#[test]
fn the_three_tanks_decouple_with_a_stable_middle_tank() {
    let s = load("three_tank");
    let plant = s.square_plant().unwrap();
    let (area, c13, c32, c20, k1, k2) = (0.0154, 1.1074e-4, 1.1074e-4, 1.1074e-4, 1e-5, 1e-5);
    let mut worst = 0.0f64;
    for x in states(&[0.45, 0.20, 0.33], &[0.60, 0.30, 0.42], 200) {
        let (h1, h2, h3) = (x[0], x[1], x[2]);
        let nf = normal_form(&plant, &plant.state(&x), &[1, 1]);
        worst = worst.max(rel_max(&entries(&nf.a), &[k1 / area, 0.0, 0.0, k2 / area]));
        let b = [
            -c13 * (h1 - h3).sqrt() / area,
            (c32 * (h3 - h2).sqrt() - c20 * h2.sqrt()) / area,
        ];
        worst = worst.max(rel_max(&nf.b, &b));
        assert_eq!(nf.xi, vec![vec![h1], vec![h2]]);
    }
    eprintln!("three_tank: max relative error of A and b {worst:.2e}");
    assert!(worst < 1e-12, "{worst}");
    let (_, a) = s.analyze_square().unwrap();
    assert_eq!(
        (a.rho.clone(), a.zero_dynamics_dim()),
        (Some(vec![1, 1]), Some(1))
    );
    let (h1, h2, h3) = (0.5f64, 0.3f64, 0.4f64);
    let pole = -(c13 / (2.0 * (h1 - h3).sqrt()) + c32 / (2.0 * (h3 - h2).sqrt())) / area;
    match &a.zero_dynamics {
        ZeroDynamics::Linearized { eigenvalues, .. } => {
            assert_eq!(eigenvalues.len(), 1);
            assert!(
                rel_max(&[eigenvalues[0].re], &[pole]) < 1e-12,
                "{eigenvalues:?} vs {pole}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(a.verdict, SquareVerdict::PartialStable);
}

/// The gantry from Lagrange's equations: `M(q) q̈ = Q − C − G` for `q = (x, l, θ)`, `M`
/// inverted numerically (not the file's closed form): `A` is the upper-left 2 × 2 block of
/// `M⁻¹` (with the inputs entering `x` and `l`), `b` the first two accelerations without
/// input; the swing's eigenvalues are `−c/(2ml²) ± i√(g/l − (c/(2ml²))²)`.
#[test]
fn the_gantrys_normal_form_is_its_lagrangian() {
    let s = load("gantry");
    let plant = s.square_plant().unwrap();
    let (mt, m, mh, g0, bx, c) = (50.0, 10.0, 5.0, 9.81, 2.0, 0.5);
    let mut worst = 0.0f64;
    for x in states(
        &[-1.0, 1.0, -0.5, -1.0, -0.5, -1.0],
        &[1.0, 3.0, 0.5, 1.0, 0.5, 1.0],
        200,
    ) {
        let (l, th, xd, ld, thd) = (x[1], x[2], x[3], x[4], x[5]);
        let (s_, c_) = (th.sin(), th.cos());
        let mass = Matrix3::new(
            mt + m,
            m * s_,
            m * l * c_,
            m * s_,
            m + mh,
            0.0,
            m * l * c_,
            0.0,
            m * l * l,
        );
        let rest = Vector3::new(
            -bx * xd - 2.0 * m * ld * thd * c_ + m * l * thd * thd * s_,
            m * l * thd * thd + m * g0 * c_,
            -2.0 * m * l * ld * thd - m * g0 * l * s_ - c * thd,
        );
        let inv = mass.try_inverse().unwrap();
        let acc = inv * rest;
        let nf = normal_form(&plant, &plant.state(&x), &[2, 2]);
        worst = worst.max(rel_max(
            &entries(&nf.a),
            &[inv[(0, 0)], inv[(0, 1)], inv[(1, 0)], inv[(1, 1)]],
        ));
        worst = worst.max(rel_max(&nf.b, &[acc[0], acc[1]]));
        assert_eq!(nf.xi, vec![vec![x[0], xd], vec![l, ld]]);
    }
    eprintln!("gantry: max relative error of A and b {worst:.2e}");
    assert!(worst < 1e-12, "{worst}");
    let (_, a) = s.analyze_square().unwrap();
    assert_eq!(a.zero_dynamics_dim(), Some(2));
    let l = 2.0;
    let re = -c / (2.0 * m * l * l);
    let im = (g0 / l - re * re).sqrt();
    match &a.zero_dynamics {
        ZeroDynamics::Linearized {
            eigenvalues,
            lg_eta,
            ..
        } => {
            assert!(*lg_eta < 1e-15, "{lg_eta}");
            let mut ev = eigenvalues.clone();
            ev.sort_by(|p, q| p.im.total_cmp(&q.im));
            assert!(
                rel_max(
                    &[ev[0].re, ev[0].im, ev[1].re, ev[1].im],
                    &[re, -im, re, im]
                ) < 1e-12,
                "{ev:?}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(a.verdict, SquareVerdict::PartialStable);
    // Without the pivot's friction the swing neither grows nor decays: undetermined.
    let mut frictionless = s.clone();
    frictionless
        .model
        .as_mut()
        .unwrap()
        .params
        .insert("c".into(), 0.0);
    let (_, a) = frictionless.analyze_square().unwrap();
    assert!(
        matches!(a.verdict, SquareVerdict::Undetermined(_)),
        "{}",
        a.verdict
    );
}

/// Every single-input example written as a square plant of one input (`g` one column, `h` a
/// list of one) has the single-input analysis' relative degree, `α` and `β`.
#[test]
fn one_column_is_the_single_input_plant() {
    for name in [
        "dc_motor",
        "maglev",
        "two_tank",
        "cartpole",
        "arm_text",
        "dc_motor_inductance",
    ] {
        let siso = load(name);
        let (_, a1) = siso.analyze().unwrap().remove(0);
        let mut s = siso.clone();
        let m = s.model.as_mut().unwrap();
        let g = m.g.one().unwrap().to_vec();
        m.g = InputField::Columns(vec![g]);
        m.h = OutputMap::Many(vec![m.h.one().unwrap().to_string()]);
        let input = m.input.take().unwrap_or_else(|| "u".into());
        m.inputs = Some(vec![input.clone()]);
        m.outputs = m.output.take().map(|o| vec![o]);
        m.units.inputs = m.units.input.take().into_iter().collect();
        m.units.outputs = m.units.output.take().into_iter().collect();
        s.deadzone.inputs = vec![InputDeadzone {
            input,
            d_plus: 0.1,
            d_minus: 0.1,
        }];
        let (_, am) = s.analyze_square().unwrap();
        let rho = a1.rho.unwrap();
        assert_eq!(am.rho, Some(vec![rho]), "{name}");
        let nf = am.normal_form.as_ref().unwrap();
        assert!(
            rel_max(&[nf.a[(0, 0)]], &[a1.alpha]) < 1e-12,
            "{name}: {} vs {}",
            nf.a,
            a1.alpha
        );
        assert!(
            rel_max(&nf.b, &[a1.beta]) < 1e-12,
            "{name}: {:?} vs {}",
            nf.b,
            a1.beta
        );
        assert_eq!(
            am.verdict.applies(),
            a1.verdict.applies(),
            "{name}: {} / {}",
            am.verdict,
            a1.verdict
        );
    }
}

/// A scenario of a square plant, its `f` and `g` given.
fn square(states: &str, f: &str, g: &str, h: &str, x0: &str) -> String {
    format!(
        "name = \"sq\"\nx0 = {x0}\n[model]\nname = \"sq\"\nstates = {states}\nf = {f}\ng = {g}\nh = {h}\n\
         [[deadzone]]\ninput = \"u1\"\nd_plus = 0.1\nd_minus = 0.1\n\
         [[deadzone]]\ninput = \"u2\"\nd_plus = 0.1\nd_minus = 0.1\n"
    )
}

fn error_of(text: &str) -> String {
    Scenario::from_toml(text)
        .unwrap()
        .square_plant()
        .unwrap_err()
        .to_string()
}

/// Acceptance 6: `g` with the wrong number of entries or columns, `h` with a number of
/// outputs other than the inputs, a deadzone table missing or naming no input: each an
/// error naming the field and the reason.
#[test]
fn bad_square_plants_name_the_field_and_the_reason() {
    let arm = std::fs::read_to_string(format!(
        "{}/../../examples/two_link_arm.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let edit = |from: &str, to: &str| {
        assert!(arm.contains(from), "{from}");
        arm.replacen(from, to, 1)
    };
    let cases = [
        (
            edit("[\"0\", \"0\", \"-(d + b*cos(q2))", "[\"0\", \"-(d + b*cos(q2))"),
            "model.g[1]: has 3 entries, expected 4",
        ),
        (
            edit("h = [\"q1\", \"q2\"]", "h = [\"q1\", \"q2\", \"w1\"]"),
            "model.h: has 3 outputs but g has 2 columns",
        ),
        (
            edit("h = [\"q1\", \"q2\"]", "h = \"q1\""),
            "model.h: has 1 output but g has 2 columns",
        ),
        (
            edit("[[deadzone]]  # the joint-2 gear [N m]\ninput = \"tau2\"", "[[deadzone]]\ninput = \"tau1\""),
            "deadzone[1].input: \"tau1\" has a [[deadzone]] table already",
        ),
        (
            edit("[[deadzone]]  # the joint-2 gear [N m]\ninput = \"tau2\"\nd_plus = 0.3\nd_minus = 0.2\n", ""),
            "deadzone: no [[deadzone]] table for input \"tau2\" (model.inputs[1])",
        ),
        (
            edit("input = \"tau2\"", "input = \"tau3\""),
            "deadzone[1].input: \"tau3\" is not an input of the model",
        ),
        (
            edit("outputs = [\"theta1\", \"theta2\"]", "outputs = [\"theta1\"]"),
            "model.outputs: needs 2 names",
        ),
        (
            edit("inputs = [\"N m\", \"N m\"]", "inputs = [\"N m\"]"),
            "model.units.inputs: needs one unit per input and output (2), got 1",
        ),
        (
            edit("outputs = [\"theta1\", \"theta2\"]", "outputs = [\"theta1\", \"q2\"]"),
            "model.outputs[1]: \"q2\" is the name of a state",
        ),
        (
            edit("\"d/(a*d", "\"d/(a*q"),
            "model.g[0][2]: column",
        ),
    ];
    for (text, want) in cases {
        let e = error_of(&text);
        assert!(e.starts_with(want), "{e}\n  wanted {want}");
    }
    // Five columns: at most four inputs.
    let five = square(
        "[\"x1\"]",
        "[\"0\"]",
        "[[\"1\"], [\"1\"], [\"1\"], [\"1\"], [\"1\"]]",
        "[\"x1\", \"x1\", \"x1\", \"x1\", \"x1\"]",
        "[0.0]",
    );
    assert!(error_of(&five).starts_with("model.g: needs 1 to 4 columns (one per input), got 5"));
    // A single-input run spec refuses a plant of several inputs, naming g and the way.
    let e = load("two_link_arm").runs().unwrap_err().to_string();
    assert!(
        e.starts_with("model.g: is a list of 2 columns: a plant of several inputs: its runs are deadzone::mimo::run_square's"),
        "{e}"
    );
    // [[deadzone]] tables on a single-input plant.
    let mut s = load("dc_motor");
    s.deadzone.inputs = vec![InputDeadzone {
        input: "u".into(),
        d_plus: 0.1,
        d_minus: 0.1,
    }];
    assert!(s
        .runs()
        .unwrap_err()
        .to_string()
        .starts_with("deadzone: [[deadzone]] tables"));
}

/// `A(x) = [[1, 2], [1, 1 + x1]]`: `det A = x1 − 1`, singular at `x1 = 1` only. At `x0` with
/// `x1 = 1` the verdict refuses it naming `x0`; elsewhere it reads `A` with its indices.
#[test]
fn a_singular_decoupling_matrix_at_x0_is_refused() {
    let text = |x0: &str| {
        square(
            "[\"x1\", \"x2\"]",
            "[\"0\", \"0\"]",
            "[[\"1\", \"1\"], [\"2\", \"1 + x1\"]]",
            "[\"x1\", \"x2\"]",
            x0,
        ) + "[analysis]\nlo = [0.5, -1.0]\nhi = [0.9, 1.0]\n"
    };
    let s = Scenario::from_toml(&text("[1.0, 0.0]")).unwrap();
    let (_, a) = s.analyze_square().unwrap();
    assert!(
        matches!(
            a.verdict,
            SquareVerdict::NotApplicable(Refusal::SingularAtX0 { .. })
        ),
        "{}",
        a.verdict
    );
    let e = s.check_square_applicable().unwrap_err().to_string();
    assert!(
        e.contains("x0: the decoupling matrix A(x0) is singular"),
        "{e}"
    );
    let s = Scenario::from_toml(&text("[0.7, 0.0]")).unwrap();
    let (_, a) = s.analyze_square().unwrap();
    let nf = a.normal_form.as_ref().unwrap();
    assert_eq!(entries(&nf.a), [1.0, 2.0, 1.0, 1.7]);
    assert!((a.det - (1.7 - 2.0)).abs() < 1e-15);
    assert_eq!(a.verdict, SquareVerdict::Full);
    // A region across the singular line: det A changes sign inside it.
    let s = Scenario::from_toml(&(text("[0.7, 0.0]").replace("hi = [0.9", "hi = [1.37"))).unwrap();
    let (_, a) = s.analyze_square().unwrap();
    assert!(
        matches!(
            a.verdict,
            SquareVerdict::NotApplicable(Refusal::DetSignChange { .. })
        ),
        "{}",
        a.verdict
    );
}

/// A unicycle steered by its speed and turn rate, its position measured: both relative
/// degrees are 1 but `A = [[cos θ, 0], [sin θ, 0]]` has rank 1 everywhere: dynamic extension.
#[test]
fn a_rank_deficient_decoupling_matrix_needs_dynamic_extension() {
    let text = square(
        "[\"px\", \"py\", \"th\"]",
        "[\"0\", \"0\", \"0\"]",
        "[[\"cos(th)\", \"sin(th)\", \"0\"], [\"0\", \"0\", \"1\"]]",
        "[\"px\", \"py\"]",
        "[0.0, 0.0, 0.3]",
    );
    let s = Scenario::from_toml(&text).unwrap();
    let (_, a) = s.analyze_square().unwrap();
    assert_eq!(a.rho, Some(vec![1, 1]));
    assert_eq!(
        a.verdict,
        SquareVerdict::NotApplicable(Refusal::DynamicExtension { rank: 1, m: 2 })
    );
    let e = s.check_square_applicable().unwrap_err().to_string();
    assert!(
        e.contains("model.g: the decoupling matrix A(x) has rank 1 < m = 2"),
        "{e}"
    );
    assert!(e.contains("dynamic extension"), "{e}");
}

/// An output no input reaches has no relative degree; relative degrees summing above `n`
/// are refused.
#[test]
fn undefined_and_too_high_degrees_are_refused() {
    let blind = square(
        "[\"x1\", \"x2\"]",
        "[\"0\", \"0\"]",
        "[[\"1\", \"0\"], [\"1\", \"0\"]]",
        "[\"x1\", \"x2\"]",
        "[0.0, 0.0]",
    );
    let (_, a) = Scenario::from_toml(&blind)
        .unwrap()
        .analyze_square()
        .unwrap();
    let text = a.verdict.to_string();
    assert!(
        text.contains("model.h[1]: the relative degree of output 1 is not defined"),
        "{text}"
    );
    let high = square(
        "[\"x1\", \"x2\"]",
        "[\"x2\", \"0\"]",
        "[[\"0\", \"1\"], [\"0\", \"1\"]]",
        "[\"x1\", \"x1\"]",
        "[0.0, 0.0]",
    );
    let (_, a) = Scenario::from_toml(&high)
        .unwrap()
        .analyze_square()
        .unwrap();
    assert_eq!(
        a.verdict,
        SquareVerdict::NotApplicable(Refusal::DegreeTooHigh {
            rho: vec![2, 2],
            n: 2
        })
    );
}

/// The JSON of an analysis: `A(x0)` by rows, every number to the bit.
#[test]
fn the_json_has_a_by_rows_to_the_bit() {
    let s = load("two_link_arm");
    let (plant, a) = s.analyze_square().unwrap();
    let names = |v: &[deadzone::signals::Signal]| -> Vec<String> {
        v.iter().map(|s| s.name.clone()).collect()
    };
    let j = deadzone::mimo::SquareAnalysisJson::of(
        plant.name(),
        &names(plant.inputs()),
        &names(plant.outputs()),
        &a,
    );
    let v: serde_json::Value = serde_json::from_str(&serde_json::to_string(&j).unwrap()).unwrap();
    let nf = a.normal_form.as_ref().unwrap();
    assert_eq!(
        v["a"][0][1].as_f64().unwrap().to_bits(),
        nf.a[(0, 1)].to_bits()
    );
    assert_eq!(
        v["a"][1][1].as_f64().unwrap().to_bits(),
        nf.a[(1, 1)].to_bits()
    );
    assert_eq!(v["inputs"], serde_json::json!(["tau1", "tau2"]));
    assert_eq!(v["rho"], serde_json::json!([2, 2]));
    assert_eq!(v["verdict"]["kind"], "full");
}

/// A scenario of a square plant reads back from its own TOML: `[[deadzone]]`, `g`'s columns
/// and `h`'s list included.
#[test]
fn a_square_scenario_round_trips_through_toml() {
    for name in ["two_link_arm", "three_tank", "gantry"] {
        let s = load(name);
        let text = s.to_toml();
        assert!(text.contains("[[deadzone]]"), "{name}");
        assert_eq!(Scenario::from_toml(&text).unwrap(), s, "{name}");
    }
}
