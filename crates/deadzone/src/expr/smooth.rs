//! Where a function is not smooth: [`Program::check_smooth`] runs the one evaluator in
//! `f64` with a hook that checks, before every instruction, that it is applied where it is
//! differentiable and defined, and after it that the result is finite. Problems of folded
//! constants (`ln(-1)`, a parameter that is not finite) were found while compiling and are
//! reported at the place of the tape where they would have been evaluated, and a state
//! variable is checked where it is first used, so the first problem in evaluation order is
//! the one reported, as by a walk of the syntax tree.

use super::ast::Func;
use super::eval::{Hook, Program};
use super::nonsmooth::{
    call_issue, constant_power_issue, variable_power_issue, Checks, Nonsmooth, NonsmoothKind,
    ProbeKind,
};
use super::tape::{Instr, Op, Reg};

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
