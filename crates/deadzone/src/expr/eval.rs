//! The one evaluator: a [`Program`] (a flat tape of register instructions made by
//! `compile`) run over any [`Scalar`], with a hook before and after every instruction that
//! is empty for evaluation (and compiled away) and checks smoothness in `smooth`.

use core::convert::Infallible;

use super::native::{self, Native};
use super::nonsmooth::Checks;
use super::tape::{Instr, Op, Reg, Value};
use crate::scalar::Scalar;

/// Expressions compiled together with their parameter values: one flat program over
/// registers, with constants folded and shared subexpressions computed once.
///
/// Created by [`Program::new`]; evaluated with [`Program::eval`] over `f64` or nested dual
/// numbers; checked for non-differentiable points with [`Program::check_smooth`].
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    pub(crate) code: Vec<Instr>,
    pub(crate) outputs: Vec<Value>,
    /// Registers `0..vars` hold the state `x`.
    pub(crate) vars: usize,
    /// Registers used, `vars` included.
    pub(crate) registers: usize,
    /// What [`Program::check_smooth`] needs (empty for a program of a selection of outputs).
    pub(crate) checks: Checks,
    /// Its native code, which [`Program::eval_f64`] runs when it is made
    /// ([`Program::make_native`]).
    pub(crate) native: Native,
}

/// The most registers [`Program::eval_f64`] evaluates without allocating ([`trace`](super::trace)
/// makes no larger program).
pub(crate) const F64_REGISTERS: usize = 256;

/// Called around every instruction by the evaluator: nothing for evaluation, the checks of
/// `smooth` for [`Program::check_smooth`].
pub(crate) trait Hook<D> {
    type Error;
    /// Before instruction `pos`, with the registers it reads.
    fn before(&mut self, pos: usize, ins: &Instr, regs: &[D]) -> Result<(), Self::Error>;
    /// After instruction `pos` computed `v`.
    fn after(&mut self, pos: usize, v: &D) -> Result<(), Self::Error>;
    /// After the last instruction.
    fn finish(&mut self, regs: &[D]) -> Result<(), Self::Error>;
}

/// The hook of plain evaluation.
struct NoHook;

impl<D> Hook<D> for NoHook {
    type Error = Infallible;
    #[inline(always)]
    fn before(&mut self, _: usize, _: &Instr, _: &[D]) -> Result<(), Infallible> {
        Ok(())
    }
    #[inline(always)]
    fn after(&mut self, _: usize, _: &D) -> Result<(), Infallible> {
        Ok(())
    }
    #[inline(always)]
    fn finish(&mut self, _: &[D]) -> Result<(), Infallible> {
        Ok(())
    }
}

impl Program {
    /// The number of outputs (expressions compiled).
    pub fn outputs(&self) -> usize {
        self.outputs.len()
    }

    /// The number of state variables the program reads (`x[0..n]`).
    pub fn variables(&self) -> usize {
        self.vars
    }

    /// Evaluates every output at the state `x` into `out` (output `k` into `out[k]`), over
    /// any [`Scalar`] (`f64` or nested dual numbers). Does not allocate for a program of
    /// up to 64 registers.
    ///
    /// A variable beyond `x.len()` reads as NaN; outputs beyond `out.len()` are not
    /// written, and entries of `out` beyond the outputs are left as they are.
    ///
    /// A program without instructions (every output a state variable or a constant, as a
    /// plant's `h = x1` or a constant `g`) reads its outputs straight from `x`, without a
    /// register file: the same values.
    #[inline]
    pub fn eval<D: Scalar>(&self, x: &[D], out: &mut [D]) {
        self.eval_vars(x, out);
    }

    /// [`Program::eval`] at a state of a length known at compile time (a plant's `[D; N]`):
    /// the same values. The state is loaded into the register file by an unrolled copy of
    /// `N` entries instead of a call to `memcpy` of a run-time length, which for the few
    /// instructions of a plant's `f` in `f64` is a large part of an evaluation.
    #[inline]
    pub fn eval_array<D: Scalar, const N: usize>(&self, x: &[D; N], out: &mut [D]) {
        self.eval_vars(x, out);
    }

    /// The same program with its outputs in groups of `group`, one group every `stride`
    /// outputs and the outputs between them 0 (constants): a plant's `f` then `g`, `n` each,
    /// written as the two rows of a `[[f64; N]; 2]` (`group = n`, `stride = N`). Without its
    /// native code ([`Program::make_native`] makes it).
    pub(crate) fn spaced(&self, group: usize, stride: usize) -> Program {
        let mut outputs = Vec::with_capacity(self.outputs.len().div_ceil(group.max(1)) * stride);
        for chunk in self.outputs.chunks(group.max(1)) {
            outputs.extend_from_slice(chunk);
            let pad = stride.saturating_sub(chunk.len());
            outputs.extend(std::iter::repeat_n(Value::Const(0.0), pad));
        }
        Program {
            outputs,
            native: Default::default(),
            ..self.clone()
        }
    }

    /// Makes the program's native code ([`native`]), which
    /// [`Program::eval_f64`] then runs: for the programs a run evaluates at every step. Where
    /// native code is not made, the program stays interpreted (the same values).
    pub(crate) fn make_native(&mut self) {
        self.native = native::compile(&self.code, &self.outputs, self.vars, self.registers);
    }

    /// Whether [`Program::eval_f64`] runs native code.
    pub(crate) fn is_native(&self) -> bool {
        self.native.get().is_some()
    }

    /// [`Program::eval_array`] in `f64`, by its native code when it has been made
    /// ([`Program::make_native`]) and `x` and `out` hold every variable and output; otherwise
    /// interpreted, without allocating for a program of up to [`F64_REGISTERS`] registers (a
    /// traced program, [`trace`](super::trace), has many more values than a plant's own: its
    /// register file of `f64` still fits on the stack). The same values either way.
    #[inline(always)]
    pub(crate) fn eval_f64<const N: usize>(&self, x: &[f64; N], out: &mut [f64]) {
        // Inlined into the caller: the call of the native code is an indirect call from there,
        // not a call of a function around the whole interpreter.
        if let Some(f) = self.native.get() {
            if f.call(x, out).is_ok() {
                return;
            }
        }
        self.interpret_f64(x, out);
    }

    /// [`Program::eval_f64`] by the interpreter.
    #[inline]
    fn interpret_f64<const N: usize>(&self, x: &[f64; N], out: &mut [f64]) {
        let Ok(()) = match self.registers {
            65..=128 => self.run_in(&mut [0.0; 128], x, out, &mut NoHook),
            129..=F64_REGISTERS => self.run_in(&mut [0.0; F64_REGISTERS], x, out, &mut NoHook),
            _ => self.run(x, out, &mut NoHook),
        };
    }

    #[inline(always)]
    fn eval_vars<D: Scalar, X: Vars<D> + ?Sized>(&self, x: &X, out: &mut [D]) {
        if self.code.is_empty() {
            for (o, v) in out.iter_mut().zip(&self.outputs) {
                *o = match *v {
                    Value::Reg(r) => x.get(r as usize),
                    Value::Const(c) => D::from(c),
                };
            }
            return;
        }
        match self.run(x, out, &mut NoHook) {
            Ok(()) => {}
            Err(never) => match never {},
        }
    }

    /// Runs the program with `hook`, in a register file on the stack (or, beyond 64
    /// registers, on the heap) whose length is a power of two.
    #[inline]
    pub(crate) fn run<D: Scalar, H: Hook<D>, X: Vars<D> + ?Sized>(
        &self,
        x: &X,
        out: &mut [D],
        hook: &mut H,
    ) -> Result<(), H::Error> {
        match self.registers {
            0..=8 => self.run_in(&mut [D::from(0.0); 8], x, out, hook),
            9..=16 => self.run_in(&mut [D::from(0.0); 16], x, out, hook),
            17..=32 => self.run_in(&mut [D::from(0.0); 32], x, out, hook),
            33..=64 => self.run_in(&mut [D::from(0.0); 64], x, out, hook),
            n => self.run_in(&mut vec![D::from(0.0); n.next_power_of_two()], x, out, hook),
        }
    }

    /// The tape over the register file `regs`, whose length is a power of two. Every register
    /// index is masked by `regs.len() − 1` (it is always smaller: the compiler allocated
    /// `registers ≤ regs.len()`), which lets the compiler drop the bounds check of every
    /// operand and result.
    ///
    /// One function for every size of register file, not inlined into [`Program::run`]'s
    /// choice of size: the interpreter is instantiated for every scalar type the library
    /// differentiates with (nested dual numbers, the tracing scalar), and a copy of this loop
    /// per size and type would be most of the library's machine code and of its build time
    /// (docs/performance.md, "Build time").
    #[inline(never)]
    fn run_in<D: Scalar, H: Hook<D>, X: Vars<D> + ?Sized>(
        &self,
        regs: &mut [D],
        x: &X,
        out: &mut [D],
        hook: &mut H,
    ) -> Result<(), H::Error> {
        let len = regs.len();
        debug_assert!(self.registers <= len && len.is_power_of_two());
        let mask = len - 1;
        x.load(&mut regs[..self.vars]);
        for (pos, ins) in self.code.iter().enumerate() {
            hook.before(pos, ins, regs)?;
            let v = step(ins.op, regs);
            hook.after(pos, &v)?;
            regs[ins.dst as usize & mask] = v;
        }
        hook.finish(regs)?;
        for (o, v) in out.iter_mut().zip(&self.outputs) {
            *o = match *v {
                Value::Reg(r) => regs[r as usize & mask],
                Value::Const(c) => D::from(c),
            };
        }
        Ok(())
    }
}

/// A state the program reads its variables from: a slice, or an array of a length known at
/// compile time.
pub(crate) trait Vars<D: Scalar> {
    /// Variable `i`, NaN beyond the state.
    fn get(&self, i: usize) -> D;
    /// The variables into `regs` (one each, NaN beyond the state).
    fn load(&self, regs: &mut [D]);
}

impl<D: Scalar> Vars<D> for [D] {
    #[inline(always)]
    fn get(&self, i: usize) -> D {
        <[D]>::get(self, i).copied().unwrap_or(D::from(f64::NAN))
    }

    #[inline(always)]
    fn load(&self, regs: &mut [D]) {
        if self.len() >= regs.len() {
            regs.copy_from_slice(&self[..regs.len()]);
        } else {
            for (i, r) in regs.iter_mut().enumerate() {
                *r = Vars::get(self, i);
            }
        }
    }
}

impl<D: Scalar, const N: usize> Vars<D> for [D; N] {
    #[inline(always)]
    fn get(&self, i: usize) -> D {
        Vars::get(&self[..], i)
    }

    /// `N` conditional copies, unrolled: no call to `memcpy`.
    #[inline(always)]
    fn load(&self, regs: &mut [D]) {
        let vars = regs.len();
        for (i, v) in self.iter().enumerate() {
            if i < vars {
                regs[i] = *v;
            }
        }
        for r in regs.iter_mut().skip(N) {
            *r = D::from(f64::NAN);
        }
    }
}

/// One operation on the registers `r` (a power of two of them: every index is masked by
/// `r.len() − 1`).
#[inline(always)]
pub(super) fn step<D: Scalar>(op: Op, r: &[D]) -> D {
    debug_assert!(r.len().is_power_of_two());
    let mask = r.len() - 1;
    let g = |a: Reg| r[a as usize & mask];
    match op {
        Op::Add(a, b) => g(a) + g(b),
        Op::Sub(a, b) => g(a) - g(b),
        Op::Mul(a, b) => g(a) * g(b),
        Op::Div(a, b) => g(a) / g(b),
        Op::Pow(a, b) => g(a).powd(g(b)),
        Op::AddK(a, k) => g(a) + k,
        Op::SubK(a, k) => g(a) - k,
        Op::MulK(a, k) => g(a) * k,
        Op::DivK(a, k) => g(a) / k,
        Op::PowK(a, k) => g(a).powf(k),
        Op::KAdd(k, b) => g(b) + k,
        Op::KSub(k, b) => -g(b) + k,
        Op::KMul(k, b) => g(b) * k,
        Op::KDiv(k, b) => g(b).recip() * k,
        Op::KPow(k, b) => D::from(k).powd(g(b)),
        Op::KQuo(k, b) => D::from(k) / g(b),
        Op::SubMulK(a, b, k) => g(a) - g(b) * k,
        Op::MulKSub(a, k, b) => g(a) * k - g(b),
        Op::AddMulK(a, b, k) => g(a) + g(b) * k,
        Op::MulKAdd(a, k, b) => g(a) * k + g(b),
        Op::Neg(a) => -g(a),
        Op::Powi(a, n) => g(a).powi(n),
        Op::Sin(a) => g(a).sin(),
        Op::Cos(a) => g(a).cos(),
        Op::Tan(a) => g(a).tan(),
        Op::Exp(a) => g(a).exp(),
        Op::Ln(a) => g(a).ln(),
        Op::Sqrt(a) => g(a).sqrt(),
        Op::Tanh(a) => g(a).tanh(),
        Op::Atan(a) => g(a).atan(),
        Op::Abs(a) => g(a).abs(),
        Op::Recip(a) => g(a).recip(),
        Op::Sinh(a) => g(a).sinh(),
        Op::Cosh(a) => g(a).cosh(),
    }
}
