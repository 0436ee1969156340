//! Where a function is not smooth: [`Program::check_smooth`] runs the one evaluator in
//! `f64` with a hook that checks, before every instruction, that it is applied where it is
//! differentiable and defined, and after it that the result is finite. Problems of folded
//! constants (`ln(-1)`, a parameter that is not finite) were found while compiling and are
//! reported at the place of the tape where they would have been evaluated, and a state
//! variable is checked where it is first used, so the first problem in evaluation order is
//! the one reported, as by a walk of the syntax tree.

use std::fmt;

use super::ast::Func;
use super::eval::{Hook, Instr, Op, Program, Reg};

/// `tan` at `a` is reported as a pole if `|cos(a)|` is at most this.
const TAN_POLE_TOLERANCE: f64 = 1e-12;

/// Why an operation is not smooth at the point where [`Program::check_smooth`] evaluated it.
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
/// [`Program::check_smooth`]. `Display` gives e.g. `column 5: 'abs' is not differentiable at 0`
/// (without a field name, like [`ExprError`](super::ExprError)).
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
fn variable_power_issue(a: f64) -> Option<NonsmoothKind> {
    match a {
        _ if a > 0.0 => None,
        _ if a == 0.0 => Some(NonsmoothKind::NotDifferentiable),
        _ => Some(NonsmoothKind::Undefined),
    }
}

/// The checking hook.
struct Check<'a> {
    checks: &'a Checks,
    /// The next probe.
    next: usize,
}

impl Check<'_> {
    fn fail(&self, pos: usize, value: f64, kind: NonsmoothKind) -> (usize, Nonsmooth) {
        let o = self.checks.origins[pos];
        (
            o.expr as usize,
            Nonsmooth {
                column: o.col as usize,
                function: o.name.to_owned(),
                value,
                kind,
            },
        )
    }

    /// The probes before position `pos`.
    fn probes(&mut self, pos: usize, regs: &[f64]) -> Result<(), (usize, Nonsmooth)> {
        while let Some(p) = self.checks.probes.get(self.next) {
            if p.pos as usize > pos {
                break;
            }
            self.next += 1;
            match &p.kind {
                ProbeKind::Static(ns) => return Err((p.expr as usize, ns.clone())),
                ProbeKind::Var { index, col, name } => {
                    let v = regs[*index as usize];
                    if !v.is_finite() {
                        return Err((
                            p.expr as usize,
                            Nonsmooth {
                                column: *col,
                                function: name.clone(),
                                value: v,
                                kind: NonsmoothKind::NonFiniteInput,
                            },
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

impl Hook<f64> for Check<'_> {
    type Error = (usize, Nonsmooth);

    fn before(&mut self, pos: usize, ins: &Instr, regs: &[f64]) -> Result<(), Self::Error> {
        self.probes(pos, regs)?;
        let r = |a: Reg| regs[a as usize];
        let call = |f: Func, a: Reg| call_issue(f, r(a)).map(|k| (r(a), k));
        let issue = match ins.op {
            Op::Div(_, b) | Op::KDiv(_, b) if r(b) == 0.0 => {
                Some((r(b), NonsmoothKind::DivisionByZero))
            }
            Op::DivK(_, k) if k == 0.0 => Some((k, NonsmoothKind::DivisionByZero)),
            Op::Pow(a, _) => variable_power_issue(r(a)).map(|k| (r(a), k)),
            Op::KPow(k, _) => variable_power_issue(k).map(|kind| (k, kind)),
            Op::PowK(a, k) => constant_power_issue(r(a), k).map(|kind| (r(a), kind)),
            Op::Powi(a, n) => constant_power_issue(r(a), f64::from(n)).map(|k| (r(a), k)),
            Op::Abs(a) => call(Func::Abs, a),
            Op::Sqrt(a) => call(Func::Sqrt, a),
            Op::Ln(a) => call(Func::Ln, a),
            Op::Tan(a) => call(Func::Tan, a),
            _ => None,
        };
        match issue {
            Some((value, kind)) => Err(self.fail(pos, value, kind)),
            None => Ok(()),
        }
    }

    fn after(&mut self, pos: usize, v: &f64) -> Result<(), Self::Error> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(self.fail(pos, *v, NonsmoothKind::NotFinite))
        }
    }

    fn finish(&mut self, regs: &[f64]) -> Result<(), Self::Error> {
        self.probes(usize::MAX, regs)
    }
}

impl Program {
    /// Evaluates the program in `f64` at `x` and reports the first operation (in evaluation
    /// order, expression by expression) applied where it is not differentiable or not
    /// defined, with the index of its expression among those compiled together: `abs` at 0,
    /// `sqrt` at ≤ 0, `ln` at ≤ 0, division by 0, `tan` within `1e-12` (in `|cos|`) of a
    /// pole, a power with base ≤ 0 and a non-integer or state-dependent exponent (or base 0
    /// and a negative exponent), a non-finite intermediate result, or a non-finite input
    /// (a state variable where it is first used, or a parameter). A variable beyond
    /// `x.len()` reads as NaN, so it is reported as not finite.
    pub fn check_smooth(&self, x: &[f64]) -> Result<(), (usize, Nonsmooth)> {
        let mut hook = Check {
            checks: &self.checks,
            next: 0,
        };
        self.run(x, &mut [], &mut hook)
    }
}
