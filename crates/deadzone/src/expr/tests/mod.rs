//! The expression tests: the parser here, evaluation and smoothness in the submodules.

use super::*;

mod eval;
mod smooth;

pub(super) const VARS: [&str; 3] = ["x1", "x2", "x3"];
pub(super) const PARAMS: [&str; 2] = ["M", "g"];

/// The bits of `o`, every NaN as one: which payload an operation on NaNs returns is not
/// specified in Rust (the compiler may swap the operands of `+`, differently in two copies of
/// the same arithmetic).
pub(crate) fn same_bits(o: &[f64]) -> Vec<u64> {
    o.iter()
        .map(|v| if v.is_nan() { f64::NAN } else { *v }.to_bits())
        .collect()
}

pub(super) fn p(src: &str) -> Expr {
    parse(src, &VARS, &PARAMS).unwrap_or_else(|e| panic!("{src}: {e}"))
}

/// `e` compiled alone with `params` (the real path: parameters folded) and evaluated at `x`.
pub(super) fn eval<D: crate::scalar::Scalar>(e: &Expr, x: &[D], params: &[f64]) -> D {
    let program = Program::new(&[e], params).unwrap_or_else(|err| panic!("{e}: {err}"));
    let mut out = [D::from(f64::NAN)];
    program.eval(x, &mut out);
    out[0]
}

/// `e` compiled alone with `params` and checked at `x`.
pub(super) fn check(e: &Expr, x: &[f64], params: &[f64]) -> Result<(), Nonsmooth> {
    let program = Program::new(&[e], params).unwrap_or_else(|err| panic!("{e}: {err}"));
    program.check_smooth(x).map_err(|(k, ns)| {
        assert_eq!(k, 0, "one expression");
        ns
    })
}

pub(super) fn ev(src: &str, x: [f64; 3], params: [f64; 2]) -> f64 {
    eval(&p(src), &x, &params)
}

pub(super) fn c(src: &str) -> f64 {
    ev(src, [0.0; 3], [0.0; 2])
}

pub(super) fn err(src: &str) -> ExprError {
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
