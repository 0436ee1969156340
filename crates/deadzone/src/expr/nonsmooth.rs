//! What a smoothness check reports and what it needs: where an operation is not smooth
//! ([`NonsmoothKind`], [`Nonsmooth`]), where each instruction of a program came from and
//! the checks between its instructions ([`Checks`], made by `compile`), and the rules for
//! where a function or a power is not smooth, which `compile` applies to folded constants
//! and `smooth` to the values of an evaluation.

use std::fmt;

use super::ast::Func;
use super::tape::Reg;

/// `tan` at `a` is reported as a pole if `|cos(a)|` is at most this.
const TAN_POLE_TOLERANCE: f64 = 1e-12;

/// Why an operation is not smooth at the point where
/// [`Program::check_smooth`](super::Program::check_smooth) evaluated it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NonsmoothKind {
    /// Defined but not differentiable (`abs` at 0, `sqrt` at 0, `0^1.5`).
    NotDifferentiable,
    /// Not defined (`ln` at ≤ 0, `sqrt` of a negative number, `(-2)^0.5`).
    Undefined,
    /// Division by zero (`/`, or a negative power of 0).
    DivisionByZero,
    /// `tan` within `1e-12` (in `|cos|`) of a pole.
    Pole,
    /// The operation overflowed to an infinite or NaN result.
    NotFinite,
    /// A variable or parameter value is not finite.
    NonFiniteInput,
}

/// An operation evaluated where it is not differentiable or not defined, found by
/// [`Program::check_smooth`](super::Program::check_smooth). `Display` gives e.g.
/// `column 5: 'abs' is not differentiable at 0` (without a field name, like
/// [`ExprError`](super::ExprError)).
#[derive(Debug, Clone, PartialEq)]
pub struct Nonsmooth {
    /// 1-based column of the function name or operator in the source.
    pub column: usize,
    /// The function (`"abs"`), operator (`"/"`, `"^"`, `"+"`, …) or, for
    /// [`NonsmoothKind::NonFiniteInput`], the variable or parameter name.
    pub function: String,
    /// The offending value: the function's argument, the divisor, the base of a power, the
    /// non-finite result ([`NonsmoothKind::NotFinite`]) or input value.
    pub value: f64,
    /// What is wrong.
    pub kind: NonsmoothKind,
}

impl fmt::Display for Nonsmooth {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (c, name, v) = (self.column, &self.function, self.value);
        let base = if name == "^" { "base " } else { "" };
        match self.kind {
            NonsmoothKind::NotDifferentiable => {
                write!(f, "column {c}: '{name}' is not differentiable at {base}{v}")
            }
            NonsmoothKind::Undefined => {
                write!(f, "column {c}: '{name}' is not defined at {base}{v}")
            }
            NonsmoothKind::DivisionByZero => write!(f, "column {c}: '{name}' divides by zero"),
            NonsmoothKind::Pole => write!(f, "column {c}: '{name}' has a pole at {v}"),
            NonsmoothKind::NotFinite => {
                write!(f, "column {c}: '{name}' gives a non-finite result ({v})")
            }
            NonsmoothKind::NonFiniteInput => write!(f, "column {c}: '{name}' is not finite ({v})"),
        }
    }
}

impl std::error::Error for Nonsmooth {}

/// Where an instruction came from: the expression (its index among those compiled
/// together), the column and the function or operator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Origin {
    pub(crate) expr: u32,
    pub(crate) col: u32,
    pub(crate) name: &'static str,
}

/// A check at a position of the tape that is not an instruction's.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Probe {
    /// Checked before the instruction at this position (or at the end).
    pub(crate) pos: u32,
    pub(crate) expr: u32,
    pub(crate) kind: ProbeKind,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum ProbeKind {
    /// A problem of a folded constant.
    Static(Nonsmooth),
    /// The first use of a state variable: it must be finite.
    Var {
        index: Reg,
        col: usize,
        name: String,
    },
}

/// What the check of a program needs besides its instructions.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Checks {
    /// One per instruction.
    pub(crate) origins: Vec<Origin>,
    /// In order of position.
    pub(crate) probes: Vec<Probe>,
}

/// Why `f` is not smooth at `a`, if it is not.
pub(crate) fn call_issue(f: Func, a: f64) -> Option<NonsmoothKind> {
    match f {
        Func::Abs if a == 0.0 => Some(NonsmoothKind::NotDifferentiable),
        Func::Sqrt if a == 0.0 => Some(NonsmoothKind::NotDifferentiable),
        Func::Sqrt | Func::Ln if a <= 0.0 => Some(NonsmoothKind::Undefined),
        Func::Tan if a.cos().abs() <= TAN_POLE_TOLERANCE => Some(NonsmoothKind::Pole),
        _ => None,
    }
}

/// Why `a ^ b` with a constant exponent `b` is not smooth, if it is not.
pub(crate) fn constant_power_issue(a: f64, b: f64) -> Option<NonsmoothKind> {
    if b.fract() == 0.0 {
        (a == 0.0 && b < 0.0).then_some(NonsmoothKind::DivisionByZero)
    } else if a < 0.0 || (a == 0.0 && b < 0.0) {
        Some(NonsmoothKind::Undefined)
    } else if a == 0.0 {
        Some(NonsmoothKind::NotDifferentiable)
    } else {
        None
    }
}

/// Why `a ^ b` with a state-dependent exponent (`powd` = `exp(ln(a) b)`) is not smooth.
pub(crate) fn variable_power_issue(a: f64) -> Option<NonsmoothKind> {
    match a {
        _ if a > 0.0 => None,
        _ if a == 0.0 => Some(NonsmoothKind::NotDifferentiable),
        _ => Some(NonsmoothKind::Undefined),
    }
}
