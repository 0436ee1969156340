//! Evaluation of compiled programs: values, folding and sharing, derivatives.

use super::*;
use crate::expr::tape::Op;
use num_dual::{Dual, Dual64};
use proptest::prelude::*;

type Unary = fn(f64) -> f64;
type Binary = fn(f64, f64) -> f64;

fn functions() -> [(&'static str, Unary); 9] {
    [
        ("sin", f64::sin),
        ("cos", f64::cos),
        ("tan", f64::tan),
        ("exp", f64::exp),
        ("ln", f64::ln),
        ("sqrt", f64::sqrt),
        ("tanh", f64::tanh),
        ("atan", f64::atan),
        ("abs", f64::abs),
    ]
}

#[test]
fn functions_match_std() {
    for (name, f) in functions() {
        for a in [0.3, 1.7, 2.9, -0.8] {
            if matches!(name, "ln" | "sqrt") && a < 0.0 {
                continue;
            }
            let want = f(a);
            // State-dependent (D stack), parameter (f64 stack) and literal (folded).
            let on_var = ev(&format!("{name}(x1)"), [a, 0.0, 0.0], [0.0; 2]);
            let on_param = ev(&format!("{name}(M)"), [0.0; 3], [a, 0.0]);
            let on_lit = c(&format!("{name}({a})"));
            assert_eq!(on_var, want, "{name}({a})");
            assert_eq!(on_param, want, "{name}({a})");
            assert_eq!(on_lit, want, "{name}({a})");
            let dual: Dual64 = eval(
                &p(&format!("{name}(x1)")),
                &[Dual64::new(a, 1.0), Dual64::from(0.0), Dual64::from(0.0)],
                &[0.0; 2],
            );
            assert!((dual.re - want).abs() <= 1e-15 * want.abs(), "{name}({a})");
            let slope = match name {
                "sin" => a.cos(),
                "cos" => -a.sin(),
                "tan" => 1.0 / a.cos().powi(2),
                "exp" => a.exp(),
                "ln" => 1.0 / a,
                "sqrt" => 0.5 / a.sqrt(),
                "tanh" => 1.0 / a.cosh().powi(2),
                "atan" => 1.0 / (1.0 + a * a),
                _ => a.signum(),
            };
            assert!(
                (dual.eps - slope).abs() <= 1e-12 * slope.abs(),
                "{name}'({a})"
            );
        }
    }
}

/// Every binary operator with every combination of operand classes (literal, parameter,
/// parameter expression, variable, variable expression) against direct `f64` arithmetic.
#[test]
fn operand_classes() {
    let (x, prm) = ([1.3, 0.7, 2.1], [1.9, 0.4]);
    let operands: [(&str, f64); 5] = [
        ("1.7", 1.7),
        ("M", prm[0]),
        ("(M+g)", prm[0] + prm[1]),
        ("x1", x[0]),
        ("(x2+x3)", x[1] + x[2]),
    ];
    let ops: [(&str, Binary); 5] = [
        ("+", |a, b| a + b),
        ("-", |a, b| a - b),
        ("*", |a, b| a * b),
        ("/", |a, b| a / b),
        ("^", f64::powf),
    ];
    for (sa, a) in operands {
        for (sb, b) in operands {
            for (so, op) in ops {
                let src = format!("{sa} {so} {sb}");
                let want = op(a, b);
                let got = ev(&src, x, prm);
                assert!(
                    (got - want).abs() <= 1e-14 * want.abs(),
                    "{src}: {got} vs {want}"
                );
                let dual: Dual64 = eval(&p(&src), &x.map(Dual64::from), &prm);
                assert!(
                    (dual.re - want).abs() <= 1e-14 * want.abs(),
                    "{src}: {dual} vs {want}"
                );
                // Compiled twice together: the second is shared whole, and equal.
                let e = p(&src);
                let (one, two) = (
                    Program::new(&[&e], &prm).unwrap(),
                    Program::new(&[&e, &e], &prm).unwrap(),
                );
                let mut out = [f64::NAN; 2];
                two.eval(&x, &mut out);
                assert_eq!(out.map(f64::to_bits), [got.to_bits(); 2], "{src} twice");
                assert_eq!(one.code.len(), two.code.len(), "{src} shared");
                // Negated and applied to a function, through every stack.
                let got = ev(&format!("-sin({src})"), x, prm);
                assert!((got + want.sin()).abs() <= 1e-14, "-sin({src})");
            }
        }
    }
    // Integer powers of every class, including negative exponents.
    for (sa, a) in operands {
        for n in [-2, -1, 0, 1, 2, 3, 5] {
            let src = format!("{sa}^{n}");
            let want = a.powi(n);
            let got = ev(&src, x, prm);
            assert!(
                (got - want).abs() <= 1e-14 * want.abs(),
                "{src}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn compiling_folds_parameters_and_shares_subexpressions() {
    let e = arm_link();
    let prm = [1.0, 9.81, 0.5, 2.0, 3.0];
    let program = Program::new(&[&e], &prm).unwrap();
    // sin, its product, the difference, its product, the difference: the parameter
    // quotients are folded.
    assert_eq!(program.code.len(), 5);
    for x in [[0.1f64, 0.2, 0.3, 0.4], [-2.0, 1.0, 0.5, 0.0]] {
        let want = (x[0].sin() * -(1.0 * 9.81 * 0.5 / 2.0)) - ((x[0] - x[2]) * (3.0 / 2.0));
        assert_eq!(eval(&e, &x, &prm).to_bits(), want.to_bits());
        let d: Dual2nd = eval(&e, &seed2(&x, 0, 0), &prm);
        assert!(close(d.re.re, want));
    }
    // The spring term of the link is the motor's too: compiled together it is computed once.
    let motor = parse("(ke/I)*(x1 - x3)", &["x1", "x2", "x3", "x4"], &MGL).unwrap();
    let both = Program::new(&[&e, &motor], &prm).unwrap();
    assert_eq!(both.code.len(), 5);
    let x = [0.3, 0.0, -0.4, 0.0];
    let mut out = [0.0; 2];
    both.eval(&x, &mut out);
    assert_eq!(out[1], (x[0] - x[2]) * (3.0 / 2.0));
    // A parameter exponent stays `powf` whatever its value; a literal integer is `powi`.
    let (x, prm) = ([1.1, 0.0, 0.0], [3.0, 0.0]);
    assert_eq!(ev("x1^M", x, prm).to_bits(), 1.1f64.powf(3.0).to_bits());
    assert_eq!(ev("x1^3", x, prm).to_bits(), 1.1f64.powi(3).to_bits());
    // Too few parameter values is an error, not a panic.
    assert_eq!(
        Program::new(&[&p("M*x1")], &[1.0]),
        Err(ExprError::ParameterValues { named: 2, given: 1 })
    );
    // Checks see the folded parameters.
    let e = p("sqrt(M - x1)");
    assert_eq!(
        check(&e, &[1.0, 0.0, 0.0], &[1.0, 0.0]).unwrap_err().kind,
        NonsmoothKind::NotDifferentiable
    );
    // A folded constant that is not smooth is reported where it is evaluated.
    let e = p("abs(x1) + ln(M - 2) + sqrt(x2)");
    let ns = check(&e, &[0.5, 0.0, 0.0], &[1.0, 0.0]).unwrap_err();
    assert_eq!((ns.column, ns.function.as_str()), (11, "ln"));
    let ns = check(&e, &[0.0, 0.0, 0.0], &[1.0, 0.0]).unwrap_err();
    assert_eq!((ns.column, ns.function.as_str()), (1, "abs"));
    // A state-independent expression evaluates to a constant dual number.
    let k = p("M/g + pi");
    assert_eq!(eval(&k, &[0.0; 3], &[2.0, 4.0]), 0.5 + std::f64::consts::PI);
    let d: Dual64 = eval(&k, &[Dual64::new(1.0, 1.0); 3], &[2.0, 4.0]);
    assert_eq!(d.eps, 0.0);
}

const MGL: [&str; 5] = ["M", "g", "L", "I", "ke"];

fn arm_link() -> Expr {
    parse(
        "-(M*g*L/I)*sin(x1) - (ke/I)*(x1 - x3)",
        &["x1", "x2", "x3", "x4"],
        &MGL,
    )
    .unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

type Dual2nd = Dual<Dual64>;

/// `x` seeded for the second derivative along `i` and `j`.
fn seed2(x: &[f64], i: usize, j: usize) -> Vec<Dual2nd> {
    x.iter()
        .enumerate()
        .map(|(k, &v)| {
            let di = if k == i { 1.0 } else { 0.0 };
            let dj = if k == j { 1.0 } else { 0.0 };
            Dual::new(Dual64::new(v, di), Dual64::new(dj, 0.0))
        })
        .collect()
}

proptest! {
    #[test]
    fn arm_link_derivatives(
        x in prop::array::uniform4(-3.0..3.0f64),
        prm in prop::array::uniform5(0.1..5.0f64),
    ) {
        let e = arm_link();
        let [m, g, l, i, ke] = prm;
        let k = m * g * l / i;
        let value = -k * x[0].sin() - ke / i * (x[0] - x[2]);
        prop_assert!(close(eval(&e, &x, &prm), value));

        let seeded = |j: usize| -> Vec<Dual64> {
            x.iter().enumerate().map(|(n, &v)| Dual64::new(v, if n == j { 1.0 } else { 0.0 })).collect()
        };
        let d1: Dual64 = eval(&e, &seeded(0), &prm);
        prop_assert!(close(d1.re, value));
        prop_assert!(close(d1.eps, -k * x[0].cos() - ke / i));
        let d3: Dual64 = eval(&e, &seeded(2), &prm);
        prop_assert!(close(d3.eps, ke / i));
        let d2: Dual64 = eval(&e, &seeded(1), &prm);
        prop_assert_eq!(d2.eps, 0.0);

        let dd: Dual2nd = eval(&e, &seed2(&x, 0, 0), &prm);
        prop_assert!(close(dd.re.re, value));
        prop_assert!(close(dd.eps.eps, k * x[0].sin()));
        let dd: Dual2nd = eval(&e, &seed2(&x, 0, 2), &prm);
        prop_assert_eq!(dd.eps.eps, 0.0);
    }

    #[test]
    fn sqrt_gauss_derivatives(a in 0.05..4.0f64, b in -2.0..2.0f64) {
        let e = parse("sqrt(x1)*exp(-x2^2)", &["x1", "x2"], &[]).unwrap();
        let (s, g) = (a.sqrt(), (-b * b).exp());
        prop_assert!(close(eval(&e, &[a, b], &[]), s * g));

        let d: Dual64 = eval(&e, &[Dual64::new(a, 1.0), Dual64::new(b, 0.0)], &[]);
        prop_assert!(close(d.eps, 0.5 / s * g));
        let d: Dual64 = eval(&e, &[Dual64::new(a, 0.0), Dual64::new(b, 1.0)], &[]);
        prop_assert!(close(d.eps, -2.0 * b * s * g));

        let x = [a, b];
        let d11: Dual2nd = eval(&e, &seed2(&x, 0, 0), &[]);
        prop_assert!(close(d11.eps.eps, -0.25 / (a * s) * g));
        let d12: Dual2nd = eval(&e, &seed2(&x, 0, 1), &[]);
        prop_assert!(close(d12.eps.eps, -b / s * g));
        prop_assert!(close(d12.re.eps, 0.5 / s * g));
        prop_assert!(close(d12.eps.re, -2.0 * b * s * g));
        let d22: Dual2nd = eval(&e, &seed2(&x, 1, 1), &[]);
        prop_assert!(close(d22.eps.eps, (4.0 * b * b - 2.0) * s * g));
    }

    /// Printing and re-parsing gives the same values.
    #[test]
    fn display_reparse(x in prop::array::uniform4(-3.0..3.0f64), prm in prop::array::uniform5(0.1..5.0f64)) {
        let e = arm_link();
        let again = parse(&e.to_string(), &["x1", "x2", "x3", "x4"], &MGL).unwrap();
        prop_assert_eq!(eval(&e, &x, &prm), eval(&again, &x, &prm));
    }
}

/// The register file's edge cases: a state shorter than the variables reads the missing one
/// as NaN, a longer one is cut to them, and a program of more than 64 registers (on the
/// heap) gives the same bits as the sum evaluated directly.
#[test]
fn short_long_states_and_many_registers() {
    let e = p("x1 + 2*x3");
    assert!(eval(&e, &[1.0f64, 2.0], &[0.0; 2]).is_nan());
    assert_eq!(eval(&e, &[1.0f64, 2.0, 3.0, 9.0], &[0.0; 2]), 7.0);
    // s1 + (s2 + (… + s80)): the 80 products sk = sin(k x1) x2 are all alive before the
    // innermost sum, more than 64 registers.
    let mut src = "sin(80*x1)*x2".to_string();
    for k in (1..80).rev() {
        src = format!("sin({k}*x1)*x2 + ({src})");
    }
    let program = Program::new(&[&p(&src)], &[0.0; 2]).unwrap();
    assert!(program.registers > 64, "{} registers", program.registers);
    let x = [0.7, -1.3, 0.2];
    let s = |k: i32| (f64::from(k) * x[0]).sin() * x[1];
    let want = (1..80).rev().fold(s(80), |acc, k| s(k) + acc);
    let mut out = [f64::NAN];
    program.eval(&x, &mut out);
    assert_eq!(out[0].to_bits(), want.to_bits());
}

/// A program without instructions (outputs that are state variables or constants) reads
/// them from the state directly: the values of the register file's path, a missing
/// variable as NaN, over `f64` and the engine's jets.
#[test]
fn programs_without_instructions() {
    // A jet of the engine's shape (second order over a first-order dual, as the engine's
    // nested duals): this module does not depend on the engine's own scalar types.
    use num_dual::{Dual2, Dual64};
    let (h, k) = (p("x2"), p("2.5"));
    let program = Program::new(&[&h, &k, &p("x1")], &[0.0; 2]).unwrap();
    assert!(program.code.is_empty());
    let mut out = [0.0f64; 3];
    program.eval(&[1.0, -2.0, 7.0], &mut out);
    assert_eq!(out, [-2.0, 2.5, 1.0]);
    program.eval(&[1.0], &mut out);
    assert!(out[0].is_nan() && out[1] == 2.5 && out[2] == 1.0);
    let j = |x: f64| Dual2::new(Dual64::new(x, 0.5), Dual64::new(1.0, 3.0), Dual64::from(x));
    let mut jets = [Dual2::from_re(Dual64::from(0.0)); 3];
    program.eval(&[j(1.0), j(-2.0)], &mut jets);
    assert_eq!(jets[0].re.re, -2.0);
    assert_eq!(jets[0].v1.eps, 3.0);
    assert_eq!(jets[1].re.re, 2.5);
    assert_eq!(jets[1].v1.re, 0.0);
    assert_eq!(jets[2].v2.re, 1.0);
    // With an instruction, the register file's path: the same values.
    let with_code = Program::new(&[&h, &k, &p("x1"), &p("x1*x2")], &[0.0; 2]).unwrap();
    let mut out4 = [0.0f64; 4];
    with_code.eval(&[1.0, -2.0], &mut out4);
    assert_eq!(out4, [-2.0, 2.5, 1.0, -2.0]);
}

/// `eval_array` (a state of a length known at compile time, loaded without `memcpy`) gives
/// the bits of `eval` over the same state: for states longer than, as long as and shorter
/// than the program's variables (missing ones NaN), with and without instructions.
#[test]
fn eval_array_equals_eval() {
    let programs = [
        Program::new(&[&p("x1*sin(x3) - x2/x1"), &p("x3^2 + 0.5")], &[0.0; 2]).unwrap(),
        Program::new(&[&p("x2"), &p("x3"), &p("1.5")], &[0.0; 2]).unwrap(),
    ];
    let bits = |o: &[f64]| o.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    for program in &programs {
        let mut a = vec![0.0f64; 3];
        let mut b = vec![0.0f64; 3];
        let x6 = [0.3, -1.2, 0.8, 2.5, 9.0, -7.0];
        program.eval(&x6, &mut a);
        program.eval_array(&x6, &mut b);
        assert_eq!(bits(&a), bits(&b), "a state longer than the variables");
        let x3 = [0.3, -1.2, 0.8];
        program.eval(&x3, &mut a);
        program.eval_array(&x3, &mut b);
        assert_eq!(bits(&a), bits(&b), "as long");
        let x2 = [0.3, -1.2];
        program.eval(&x2, &mut a);
        program.eval_array(&x2, &mut b);
        assert_eq!(bits(&a), bits(&b), "shorter: NaN beyond the state");
        assert!(b[1].is_nan());
    }
}

/// Expressions with products by a constant in sums and differences, read once (fused), read
/// twice or as an output (kept), on either side; compiled together into the checked program
/// (one instruction an operation) and an evaluation program (fused).
fn plain_and_fused() -> (Program, Program) {
    let exprs: Vec<Expr> = [
        "x1 - 2*x2",
        "3*x1 - x2",
        "5*x1 + sin(x2)",
        "x1 + x2*0.5",
        "x2*0.5 + x1",
        "-(M*g/1.5)*sin(x1) - (10/1.5)*(x1 - x3) - (0.07/1.5)*(x2 - x3)",
        "(10/0.2)*(x1 - x3) + (0.07/0.2)*(x2 - x3)",
        "2*x1 + 3*x2",
        "2*x1 - 2*x1",
        "4*x2 + x3*4 - 4*x2",
        "2*x3",
        "x1 - 2*x3",
        "sqrt(x1*x1 + 1) - M*x2",
    ]
    .iter()
    .map(|s| p(s))
    .collect();
    let refs: Vec<&Expr> = exprs.iter().collect();
    let all = 0..refs.len();
    let mut programs = compile_many(&refs, &[9.8, -0.3], &[all.clone(), all]).unwrap();
    let fused = programs.pop().unwrap();
    (programs.pop().unwrap(), fused)
}

/// The evaluation programs (fused) give the bits of the checked program (one instruction an
/// operation) in `f64` and in nested dual numbers, at any state, non-finite ones included.
#[test]
fn fused_programs_give_the_same_bits() {
    let (plain, fused) = plain_and_fused();
    // Every fused form is there, so a wrong operand order in any of them fails below.
    let has = |form: fn(&Op) -> bool| fused.code.iter().any(|i| form(&i.op));
    assert!(has(|op| matches!(op, Op::SubMulK(..))));
    assert!(has(|op| matches!(op, Op::MulKSub(..))));
    assert!(has(|op| matches!(op, Op::AddMulK(..))));
    assert!(has(|op| matches!(op, Op::MulKAdd(..))));
    assert!(!plain.code.iter().any(|i| matches!(
        i.op,
        Op::SubMulK(..) | Op::MulKSub(..) | Op::AddMulK(..) | Op::MulKAdd(..)
    )));
    let n = plain.outputs();
    let specials = [
        0.0,
        -0.0,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        1e308,
        -5e-324,
    ];
    let mut states: Vec<[f64; 3]> = vec![[0.3, -1.2, 0.8], [1e-9, 4.0, -7.5]];
    for a in specials {
        states.push([a, 0.5, -2.0]);
        states.push([1.5, a, a]);
    }
    for x in states {
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        plain.eval(&x, &mut a);
        fused.eval(&x, &mut b);
        assert_eq!(same_bits(&a), same_bits(&b), "f64 at {x:?}");
        type D2 = Dual<Dual64>;
        let y: Vec<D2> = x
            .iter()
            .enumerate()
            .map(|(i, &v)| Dual::new(Dual64::new(v, 0.5 - i as f64), Dual64::new(1.0 + v, -2.0)))
            .collect();
        let (mut a2, mut b2) = (vec![D2::from(0.0); n], vec![D2::from(0.0); n]);
        plain.eval(&y, &mut a2);
        fused.eval(&y, &mut b2);
        let parts = |o: &[D2]| {
            o.iter()
                .flat_map(|d| [d.re.re, d.re.eps, d.eps.re, d.eps.eps])
                .collect::<Vec<_>>()
        };
        assert_eq!(
            same_bits(&parts(&a2)),
            same_bits(&parts(&b2)),
            "nested dual at {x:?}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// The same at random states of any magnitude.
    #[test]
    fn fused_programs_give_the_same_bits_anywhere(x in prop::array::uniform3(prop::num::f64::ANY)) {
        let (plain, fused) = plain_and_fused();
        let (mut a, mut b) = (vec![0.0; plain.outputs()], vec![0.0; plain.outputs()]);
        plain.eval(&x, &mut a);
        fused.eval(&x, &mut b);
        prop_assert_eq!(same_bits(&a), same_bits(&b));
    }
}

/// Registers and constants among a program's outputs land at their own indices, in a buffer
/// of exactly the outputs, a longer one (the rest untouched) and a shorter one (the first
/// outputs), over `f64` and over dual numbers.
#[test]
fn outputs_of_both_kinds_land_in_place() {
    let prm = [2.0, 0.0];
    let exprs = ["x1 * M", "3", "sin(x2)", "M + 1", "x1"].map(p);
    let refs: Vec<&Expr> = exprs.iter().collect();
    let program = Program::new(&refs, &prm).unwrap();
    let x = [0.5, 1.25, 0.0];
    let want = [1.0, 3.0, 1.25f64.sin(), 3.0, 0.5];
    let mut exact = [f64::NAN; 5];
    program.eval(&x, &mut exact);
    assert_eq!(exact.map(f64::to_bits), want.map(f64::to_bits));
    let mut longer = [-7.0; 7];
    program.eval(&x, &mut longer);
    assert_eq!(
        longer[..5].iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        want.map(f64::to_bits)
    );
    assert_eq!(longer[5..], [-7.0, -7.0]);
    let mut shorter = [f64::NAN; 3];
    program.eval(&x, &mut shorter);
    assert_eq!(
        shorter.map(f64::to_bits),
        [want[0], want[1], want[2]].map(f64::to_bits)
    );
    let xd = x.map(|v| Dual64::new(v, 1.0));
    let mut dual = [Dual64::from(f64::NAN); 5];
    program.eval(&xd, &mut dual);
    assert_eq!(dual.map(|d| d.eps), [2.0, 0.0, 1.25f64.cos(), 0.0, 1.0]);
}
