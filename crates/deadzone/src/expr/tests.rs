use super::*;
use num_dual::{Dual, Dual64};
use proptest::prelude::*;

const VARS: [&str; 3] = ["x1", "x2", "x3"];
const PARAMS: [&str; 2] = ["M", "g"];

fn p(src: &str) -> Expr {
    parse(src, &VARS, &PARAMS).unwrap_or_else(|e| panic!("{src}: {e}"))
}

/// `e` compiled alone with `params` (the real path: parameters folded) and evaluated at `x`.
fn eval<D: crate::scalar::Scalar>(e: &Expr, x: &[D], params: &[f64]) -> D {
    let program = Program::new(&[e], params).unwrap_or_else(|err| panic!("{e}: {err}"));
    let mut out = [D::from(f64::NAN)];
    program.eval(x, &mut out);
    out[0]
}

/// `e` compiled alone with `params` and checked at `x`.
fn check(e: &Expr, x: &[f64], params: &[f64]) -> Result<(), Nonsmooth> {
    let program = Program::new(&[e], params).unwrap_or_else(|err| panic!("{e}: {err}"));
    program.check_smooth(x).map_err(|(k, ns)| {
        assert_eq!(k, 0, "one expression");
        ns
    })
}

fn ev(src: &str, x: [f64; 3], params: [f64; 2]) -> f64 {
    eval(&p(src), &x, &params)
}

fn c(src: &str) -> f64 {
    ev(src, [0.0; 3], [0.0; 2])
}

fn err(src: &str) -> ExprError {
    match parse(src, &VARS, &PARAMS) {
        Ok(e) => panic!("{src} parsed as {e}"),
        Err(e) => e,
    }
}

#[test]
fn precedence_and_associativity() {
    assert_eq!(c("2^3^2"), 512.0);
    assert_eq!(c("-2^2"), -4.0);
    assert_eq!(c("(-2)^2"), 4.0);
    assert_eq!(c("2*3+4"), 10.0);
    assert_eq!(c("2+3*4"), 14.0);
    assert_eq!(c("(2+3)*4"), 20.0);
    assert_eq!(c("8/4/2"), 1.0);
    assert_eq!(c("10-4-3"), 3.0);
    assert_eq!(c("2^-1"), 0.5);
    assert_eq!(c("- -3"), 3.0);
    assert_eq!(c("+3"), 3.0);
    assert_eq!(c("2*-3"), -6.0);
    assert_eq!(c("2*3^2"), 18.0);
    assert_eq!(c("-3^2*2"), -18.0);
    assert_eq!(ev("-x1^2", [3.0, 0.0, 0.0], [0.0; 2]), -9.0);
    assert_eq!(ev("x1^x2^x3", [2.0, 3.0, 2.0], [0.0; 2]), 512.0);
    assert_eq!(ev("x1/x2/x3", [8.0, 4.0, 2.0], [0.0; 2]), 1.0);
    assert_eq!(ev("x1-x2-x3", [10.0, 4.0, 3.0], [0.0; 2]), 3.0);
    assert_eq!(ev("M/g/2", [0.0; 3], [8.0, 4.0]), 1.0);
    assert_eq!(ev("M^g^2", [0.0; 3], [2.0, 3.0]), 512.0);
}

#[test]
fn literals_and_whitespace() {
    assert_eq!(c("1"), 1.0);
    assert_eq!(c("2.5"), 2.5);
    assert_eq!(c("1e-3"), 1e-3);
    assert_eq!(c(".5"), 0.5);
    assert_eq!(c("1E+2"), 100.0);
    assert_eq!(c("3."), 3.0);
    assert_eq!(c(".25e1"), 2.5);
    assert_eq!(c("  \t( 1 +2 )\n* 3 "), 9.0);
    assert_eq!(ev(" sin ( x1 ) ", [0.5, 0.0, 0.0], [0.0; 2]), 0.5_f64.sin());
}

#[test]
fn parameters_and_constants() {
    assert_eq!(ev("M*g", [0.0; 3], [2.0, 9.81]), 2.0 * 9.81);
    assert_eq!(c("pi"), std::f64::consts::PI);
    assert_eq!(c("e"), std::f64::consts::E);
    assert_eq!(c("2*pi"), 2.0 * std::f64::consts::PI);
    assert_eq!(
        ev("x1 + M - g*x3", [1.0, 2.0, 3.0], [4.0, 5.0]),
        1.0 + 4.0 - 15.0
    );
    // Variables shadow parameters, parameters shadow constants.
    let e = parse("e + x", &["x"], &["e"]).unwrap();
    assert_eq!(eval(&e, &[1.0], &[10.0]), 11.0);
    let e = parse("x", &["x"], &["x"]).unwrap();
    assert_eq!(eval(&e, &[1.0], &[10.0]), 1.0);
}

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
fn display_round_trips() {
    let e = p("-x1^2 + 2*sin(M*x2) / (g - 1e-3) ^ 0.5 - pi");
    assert_eq!(
        e.to_string(),
        "((-(x1 ^ 2)) + (2 * sin((M * x2)) / ((g - 0.001) ^ 0.5)) - pi)"
    );
    let again = p(&e.to_string());
    let (x, prm) = ([0.4, -1.2, 0.3], [1.5, 2.5]);
    assert_eq!(eval(&e, &x, &prm), eval(&again, &x, &prm));
    assert_eq!(p("1e-20*x1").to_string(), "(1e-20 * x1)");
    assert_eq!(p("1e20").to_string(), "1e20");
    assert_eq!(p("2.5").to_string(), "2.5");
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

#[test]
fn error_messages() {
    let e = err("(x1 + x2 y)");
    assert_eq!(
        e.to_string(),
        "column 10: expected ')' or an operator, found 'y'"
    );
    assert_eq!(e.column(), 10);

    let e = err("x1*q + 1");
    assert_eq!(
        e.to_string(),
        "column 4: unknown symbol 'q' (variables: x1, x2, x3; parameters: M, g)"
    );
    assert!(matches!(&e, ExprError::UnknownSymbol { name, .. } if name == "q"));
    assert_eq!(
        parse("q", &[], &[]).unwrap_err().to_string(),
        "column 1: unknown symbol 'q' (variables: none; parameters: none)"
    );

    let e = err("2*sinh(x1)");
    assert_eq!(
        e.to_string(),
        "column 3: unknown function 'sinh' (functions: sin, cos, tan, exp, ln, sqrt, tanh, \
         atan, abs)"
    );

    let e = err("sin(x1 + (x2*3)");
    assert_eq!(
        e.to_string(),
        "column 16: expected ')' or an operator, found end of input"
    );

    let e = err("x1 + 2 x2");
    assert_eq!(
        e,
        ExprError::Trailing {
            column: 8,
            found: "'x2'".into()
        }
    );
    assert_eq!(
        e.to_string(),
        "column 8: expected an operator or end of input, found 'x2'"
    );
    assert_eq!(
        err("x1)").to_string(),
        "column 3: expected an operator or end of input, found ')'"
    );

    assert_eq!(err(""), ExprError::Empty);
    assert_eq!(err("  \t "), ExprError::Empty);
    assert_eq!(err("").to_string(), "column 1: empty expression");

    assert_eq!(
        err("x1 +").to_string(),
        "column 5: expected a number, a name or '(', found end of input"
    );
    assert_eq!(
        err("x1 * * 2").to_string(),
        "column 6: expected a number, a name or '(', found '*'"
    );
    assert_eq!(
        err("()").to_string(),
        "column 2: expected a number, a name or '(', found ')'"
    );
    assert_eq!(
        err("x1 $ 2").to_string(),
        "column 4: expected an operator or end of input, found '$'"
    );
    assert_eq!(
        err("2 + $").to_string(),
        "column 5: expected a number, a name or '(', found '$'"
    );

    assert_eq!(
        err("sin(x1, x2)").to_string(),
        "column 1: 'sin' takes exactly 1 argument, found 2"
    );
    assert_eq!(
        err("1 + cos()").to_string(),
        "column 5: 'cos' takes exactly 1 argument, found 0"
    );
    assert_eq!(
        err("sin + 1").to_string(),
        "column 5: expected '(' after 'sin', found '+'"
    );
    assert_eq!(
        err("1e").to_string(),
        "column 3: expected a digit in the exponent of a number, found end of input"
    );
    assert_eq!(
        err("2e+x").to_string(),
        "column 4: expected a digit in the exponent of a number, found 'x'"
    );
    assert_eq!(
        err("1e999").to_string(),
        "column 1: expected a finite number, found '1e999'"
    );
    assert_eq!(
        err("1.2.3").to_string(),
        "column 4: expected an operator or end of input, found '.3'"
    );

    // Columns count characters, not bytes.
    assert_eq!(err("x1 + ü").column(), 6);

    let deep = format!("{}x1{}", "(".repeat(150), ")".repeat(150));
    assert!(matches!(err(&deep), ExprError::TooDeep { .. }));
    let minus = format!("{}x1", "-".repeat(150));
    assert!(matches!(err(&minus), ExprError::TooDeep { .. }));
    // A tower of powers needs one register, however high.
    let tower = vec!["x1"; 40].join("^");
    assert_eq!(eval(&p(&tower), &[1.0, 0.0, 0.0], &[0.0; 2]), 1.0);
}

#[test]
fn check_smooth_reports_first_nonsmooth_operation() {
    let ok = |src: &str, x: [f64; 3]| check(&p(src), &x, &[2.0, 3.0]);
    let bad = |src: &str, x: [f64; 3]| ok(src, x).unwrap_err();

    assert_eq!(ok("abs(x1) + sqrt(x2) + ln(x3)", [0.1, 0.2, 0.3]), Ok(()));
    let e = bad("x2 + abs(x1)", [0.0, 1.0, 1.0]);
    assert_eq!(
        e,
        Nonsmooth {
            column: 6,
            function: "abs".into(),
            value: 0.0,
            kind: NonsmoothKind::NotDifferentiable
        }
    );
    assert_eq!(e.to_string(), "column 6: 'abs' is not differentiable at 0");
    let e = bad("1 + sqrt(x1 - x2)", [0.5, 0.5, 0.0]);
    assert_eq!(
        (e.column, e.function.as_str(), e.kind),
        (5, "sqrt", NonsmoothKind::NotDifferentiable)
    );
    let e = bad("sqrt(x1)", [-1.0, 0.0, 0.0]);
    assert_eq!(e.kind, NonsmoothKind::Undefined);
    assert_eq!(e.to_string(), "column 1: 'sqrt' is not defined at -1");
    assert_eq!(bad("ln(x1)", [0.0; 3]).kind, NonsmoothKind::Undefined);
    assert_eq!(
        bad("ln(x1)", [-2.0, 0.0, 0.0]).kind,
        NonsmoothKind::Undefined
    );
    let e = bad("M / (x1 - 1)", [1.0, 0.0, 0.0]);
    assert_eq!((e.column, e.kind), (3, NonsmoothKind::DivisionByZero));
    assert_eq!(e.to_string(), "column 3: '/' divides by zero");
    let e = bad("tan(x1)", [std::f64::consts::FRAC_PI_2, 0.0, 0.0]);
    assert_eq!(e.kind, NonsmoothKind::Pole);
    assert_eq!(ok("tan(x1)", [1.5, 0.0, 0.0]), Ok(()));
    // Powers.
    assert_eq!(ok("x1^2 + x1^-3 + x1^M", [-1.5, 0.0, 0.0]), Ok(()));
    assert_eq!(
        bad("x1^0.5", [0.0; 3]).kind,
        NonsmoothKind::NotDifferentiable
    );
    assert_eq!(
        bad("x1^0.5", [-1.0, 0.0, 0.0]).kind,
        NonsmoothKind::Undefined
    );
    assert_eq!(bad("x1^-1", [0.0; 3]).kind, NonsmoothKind::DivisionByZero);
    assert_eq!(
        bad("2^x1 + x1^x2", [-1.0, 2.0, 0.0]).to_string(),
        "column 10: '^' is not defined at base -1"
    );
    // Overflow and non-finite inputs.
    let e = bad("exp(x1) * 2", [1000.0, 0.0, 0.0]);
    assert_eq!(
        (e.column, e.function.as_str(), e.kind),
        (1, "exp", NonsmoothKind::NotFinite)
    );
    let e = bad("x1 + x2", [0.0, f64::NAN, 0.0]);
    assert_eq!(
        (e.column, e.function.as_str(), e.kind),
        (6, "x2", NonsmoothKind::NonFiniteInput)
    );
    // The first in evaluation order is reported.
    let e = bad("sqrt(x1) * abs(x2)", [0.0; 3]);
    assert_eq!(e.function, "sqrt");
    let e = bad("abs(sqrt(x1))", [0.0; 3]);
    assert_eq!(e.function, "sqrt");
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

/// Rough timing, not an assertion: `cargo test --release -p deadzone expr::tests::timing
/// -- --ignored --nocapture`.
#[test]
#[ignore]
fn timing() {
    let e = arm_link();
    let prm = [1.0, 9.81, 0.5, 2.0, 3.0];
    let n = 2_000_000;
    let mut x = [0.1, 0.2, 0.3, 0.4];
    let t = std::time::Instant::now();
    let mut acc = 0.0;
    for k in 0..n {
        x[0] = k as f64 * 1e-6;
        acc += eval(&e, std::hint::black_box(&x), &prm);
    }
    let f64_ns = t.elapsed().as_nanos() as f64 / n as f64;
    let t = std::time::Instant::now();
    let mut acc2 = 0.0;
    for k in 0..n {
        let xs = seed2(&[k as f64 * 1e-6, 0.2, 0.3, 0.4], 0, 0);
        let d: Dual2nd = eval(&e, std::hint::black_box(&xs), &prm);
        acc2 += d.eps.eps;
    }
    let dual_ns = t.elapsed().as_nanos() as f64 / n as f64;
    for src in ["x1", "x1 + x2", "x1*x2 + x3*x4 - x1", "sin(x1)"] {
        let e = parse(src, &["x1", "x2", "x3", "x4"], &[]).unwrap();
        let t = std::time::Instant::now();
        for k in 0..n {
            x[0] = k as f64 * 1e-6;
            acc += eval(&e, std::hint::black_box(&x), &[]);
        }
        println!("{src}: {:.1} ns", t.elapsed().as_nanos() as f64 / n as f64);
    }
    let t = std::time::Instant::now();
    let mut acc3 = 0.0;
    for k in 0..n {
        let x0 = std::hint::black_box(k as f64 * 1e-6);
        acc3 += -(prm[0] * prm[1] * prm[2] / prm[3]) * x0.sin() - (prm[4] / prm[3]) * (x0 - x[2]);
    }
    let native_ns = t.elapsed().as_nanos() as f64 / n as f64;
    println!(
        "eval f64: {f64_ns:.1} ns, Dual<Dual64> (incl. seeding): {dual_ns:.1} ns, native f64: {native_ns:.1} ns ({acc} {acc2} {acc3})"
    );
}

/// A flat chain is one node however long, evaluates as the left-deep tree, and is bounded
/// only by the number of terms; messages quote at most 60 characters of long text.
#[test]
fn long_chains_limits_and_excerpts() {
    let sum = vec!["x1"; MAX_TERMS].join("-");
    let e = p(&sum);
    assert_eq!(
        eval(&e, &[1.0, 0.0, 0.0], &[0.0; 2]),
        2.0 - MAX_TERMS as f64
    );
    // Same code as the left-deep tree: one subtraction per operator.
    assert_eq!(
        Program::new(&[&e], &[0.0; 2]).unwrap().code.len(),
        MAX_TERMS - 1
    );
    let over = format!("{sum}-1-M");
    let too_large = err(&over);
    assert_eq!(
        too_large,
        ExprError::TooLarge {
            column: 3 * MAX_TERMS + 1,
            terms: MAX_TERMS + 2
        }
    );
    assert_eq!(
        too_large.to_string(),
        format!("column 300001: expression has 100002 terms; at most {MAX_TERMS}")
    );
    // Long names and numbers are clipped in messages.
    let name = "q".repeat(1000);
    let msg = parse(&name, &[], &[]).unwrap_err().to_string();
    assert_eq!(
        msg,
        format!(
            "column 1: unknown symbol '{}…' (variables: none; parameters: none)",
            "q".repeat(60)
        )
    );
    let msg = err(&"9".repeat(400)).to_string();
    assert_eq!(
        msg,
        format!(
            "column 1: expected a finite number, found '{}…'",
            "9".repeat(60)
        )
    );
    let many: Vec<String> = (0..25).map(|i| format!("p{i}")).collect();
    let names: Vec<&str> = many.iter().map(String::as_str).collect();
    let msg = parse("q", &[], &names).unwrap_err().to_string();
    assert!(msg.ends_with("p18, p19 and 5 more)"), "{msg}");
    // Excerpts: whole when short, else 60 characters around the column.
    assert_eq!(excerpt("x1 + \"y\"", 3), "\"x1 + \\\"y\\\"\"");
    let long = format!("{}$ {}", "x1+".repeat(100), "x2+".repeat(100));
    let q = excerpt(&long, 301);
    assert_eq!(q.chars().count(), 60 + 4, "{q}");
    assert!(
        q.starts_with("\"…") && q.ends_with("…\"") && q.contains("x1+$ x2+"),
        "{q}"
    );
    assert!(excerpt(&long, 1).starts_with("\"x1+x1+") && excerpt(&long, 1).ends_with("…\""));
    assert!(excerpt(&long, 10_000).starts_with("\"…") && excerpt(&long, 10_000).ends_with("x2+\""));
}
