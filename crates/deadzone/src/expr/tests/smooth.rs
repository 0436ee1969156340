//! `Program::check_smooth`.

use super::*;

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
