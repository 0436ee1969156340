//! The one evaluator: a [`Program`] (a flat tape of register instructions made by
//! `compile`) run over any [`Scalar`], with a hook before and after every instruction that
//! is empty for evaluation (and compiled away) and checks smoothness in `smooth`.

use core::convert::Infallible;

use crate::scalar::Scalar;

/// A register (in a [`Program`]) or a value of the shared graph (while compiling).
pub(crate) type Reg = u32;

/// One operation. `…K` has a constant right operand, `K…` a constant left one; the
/// arithmetic of each is exactly that of the evaluator this replaced (`k - b` is `-b + k`,
/// `k / b` is `b.recip() * k`, `k ^ b` is `D::from(k).powd(b)`), so results are unchanged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Op {
    Add(Reg, Reg),
    Sub(Reg, Reg),
    Mul(Reg, Reg),
    Div(Reg, Reg),
    /// `a ^ b`, `powd`.
    Pow(Reg, Reg),
    AddK(Reg, f64),
    SubK(Reg, f64),
    MulK(Reg, f64),
    DivK(Reg, f64),
    /// `a ^ k`, `powf`.
    PowK(Reg, f64),
    KAdd(f64, Reg),
    KSub(f64, Reg),
    KMul(f64, Reg),
    KDiv(f64, Reg),
    /// `k ^ b`, `powd`.
    KPow(f64, Reg),
    /// `k / b`, a true quotient (recorded by [`trace`](super::trace); `KDiv` is `b⁻¹·k`).
    KQuo(f64, Reg),
    /// `a − b·k`: a `Sub` whose right operand was a product by a constant read only there
    /// (fused when linearizing an evaluation program; the same operations in the same order).
    SubMulK(Reg, Reg, f64),
    /// `a·k − b`.
    MulKSub(Reg, f64, Reg),
    /// `a + b·k`.
    AddMulK(Reg, Reg, f64),
    /// `a·k + b`.
    MulKAdd(Reg, f64, Reg),
    Neg(Reg),
    Powi(Reg, i32),
    Sin(Reg),
    Cos(Reg),
    Tan(Reg),
    Exp(Reg),
    Ln(Reg),
    Sqrt(Reg),
    Tanh(Reg),
    Atan(Reg),
    Abs(Reg),
    /// `1 / a` (`f64::recip`), recorded by [`trace`](super::trace).
    Recip(Reg),
    /// `sinh a`, recorded by [`trace`](super::trace) (the derivative of `tanh`).
    Sinh(Reg),
    /// `cosh a`, recorded by [`trace`](super::trace).
    Cosh(Reg),
}

impl Op {
    /// The operands that are registers (or graph values).
    pub(crate) fn operands(&self) -> (Reg, Option<Reg>) {
        use Op::*;
        match *self {
            Add(a, b) | Sub(a, b) | Mul(a, b) | Div(a, b) | Pow(a, b) => (a, Some(b)),
            SubMulK(a, b, _) | MulKSub(a, _, b) | AddMulK(a, b, _) | MulKAdd(a, _, b) => {
                (a, Some(b))
            }
            AddK(a, _) | SubK(a, _) | MulK(a, _) | DivK(a, _) | PowK(a, _) => (a, None),
            KAdd(_, b) | KSub(_, b) | KMul(_, b) | KDiv(_, b) | KPow(_, b) | KQuo(_, b) => {
                (b, None)
            }
            Neg(a)
            | Powi(a, _)
            | Sin(a)
            | Cos(a)
            | Tan(a)
            | Exp(a)
            | Ln(a)
            | Sqrt(a)
            | Tanh(a)
            | Atan(a)
            | Abs(a)
            | Recip(a)
            | Sinh(a)
            | Cosh(a) => (a, None),
        }
    }

    /// The same operation on other operands.
    pub(crate) fn map(self, m: impl Fn(Reg) -> Reg) -> Op {
        use Op::*;
        match self {
            Add(a, b) => Add(m(a), m(b)),
            Sub(a, b) => Sub(m(a), m(b)),
            Mul(a, b) => Mul(m(a), m(b)),
            Div(a, b) => Div(m(a), m(b)),
            Pow(a, b) => Pow(m(a), m(b)),
            AddK(a, k) => AddK(m(a), k),
            SubK(a, k) => SubK(m(a), k),
            MulK(a, k) => MulK(m(a), k),
            DivK(a, k) => DivK(m(a), k),
            PowK(a, k) => PowK(m(a), k),
            KAdd(k, b) => KAdd(k, m(b)),
            KSub(k, b) => KSub(k, m(b)),
            KMul(k, b) => KMul(k, m(b)),
            KDiv(k, b) => KDiv(k, m(b)),
            KPow(k, b) => KPow(k, m(b)),
            KQuo(k, b) => KQuo(k, m(b)),
            SubMulK(a, b, k) => SubMulK(m(a), m(b), k),
            MulKSub(a, k, b) => MulKSub(m(a), k, m(b)),
            AddMulK(a, b, k) => AddMulK(m(a), m(b), k),
            MulKAdd(a, k, b) => MulKAdd(m(a), k, m(b)),
            Neg(a) => Neg(m(a)),
            Powi(a, n) => Powi(m(a), n),
            Sin(a) => Sin(m(a)),
            Cos(a) => Cos(m(a)),
            Tan(a) => Tan(m(a)),
            Exp(a) => Exp(m(a)),
            Ln(a) => Ln(m(a)),
            Sqrt(a) => Sqrt(m(a)),
            Tanh(a) => Tanh(m(a)),
            Atan(a) => Atan(m(a)),
            Abs(a) => Abs(m(a)),
            Recip(a) => Recip(m(a)),
            Sinh(a) => Sinh(m(a)),
            Cosh(a) => Cosh(m(a)),
        }
    }

    /// Identity for sharing: equal keys compute equal values.
    pub(crate) fn key(&self) -> (u8, u64, u64) {
        use Op::*;
        let r = |a: Reg| u64::from(a);
        match *self {
            Add(a, b) => (0, r(a), r(b)),
            Sub(a, b) => (1, r(a), r(b)),
            Mul(a, b) => (2, r(a), r(b)),
            Div(a, b) => (3, r(a), r(b)),
            Pow(a, b) => (4, r(a), r(b)),
            AddK(a, k) => (5, r(a), k.to_bits()),
            SubK(a, k) => (6, r(a), k.to_bits()),
            MulK(a, k) => (7, r(a), k.to_bits()),
            DivK(a, k) => (8, r(a), k.to_bits()),
            PowK(a, k) => (9, r(a), k.to_bits()),
            KAdd(k, b) => (10, r(b), k.to_bits()),
            KSub(k, b) => (11, r(b), k.to_bits()),
            KMul(k, b) => (12, r(b), k.to_bits()),
            KDiv(k, b) => (13, r(b), k.to_bits()),
            KPow(k, b) => (14, r(b), k.to_bits()),
            Neg(a) => (15, r(a), 0),
            Powi(a, n) => (16, r(a), n as u32 as u64),
            Sin(a) => (17, r(a), 0),
            Cos(a) => (18, r(a), 0),
            Tan(a) => (19, r(a), 0),
            Exp(a) => (20, r(a), 0),
            Ln(a) => (21, r(a), 0),
            Sqrt(a) => (22, r(a), 0),
            Tanh(a) => (23, r(a), 0),
            Atan(a) => (24, r(a), 0),
            Abs(a) => (25, r(a), 0),
            SubMulK(a, b, k) => (26, r(a) << 32 | r(b), k.to_bits()),
            MulKSub(a, k, b) => (27, r(a) << 32 | r(b), k.to_bits()),
            AddMulK(a, b, k) => (28, r(a) << 32 | r(b), k.to_bits()),
            MulKAdd(a, k, b) => (29, r(a) << 32 | r(b), k.to_bits()),
            KQuo(k, b) => (30, r(b), k.to_bits()),
            Recip(a) => (31, r(a), 0),
            Sinh(a) => (32, r(a), 0),
            Cosh(a) => (33, r(a), 0),
        }
    }
}

/// An instruction: `regs[dst] = op(regs…)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Instr {
    pub(crate) op: Op,
    pub(crate) dst: Reg,
}

/// Where an output's value is: a register (a variable's or an instruction's) or a constant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Value {
    Reg(Reg),
    Const(f64),
}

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
    pub(crate) checks: super::smooth::Checks,
    /// Its native code, which [`Program::eval_f64`] runs when it is made
    /// ([`Program::make_native`]).
    pub(crate) native: super::native::Native,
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

    /// Makes the program's native code ([`native`](super::native)), which
    /// [`Program::eval_f64`] then runs: for the programs a run evaluates at every step. Where
    /// native code is not made, the program stays interpreted (the same values).
    pub(crate) fn make_native(&mut self) {
        self.native = super::native::compile(self);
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
    /// per size and type was most of the library's machine code and of its build time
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
