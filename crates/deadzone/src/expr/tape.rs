//! The instructions of a [`Program`](super::Program): the registers they name, the
//! operations, an instruction (`regs[dst] = op(regs…)`) and where an output's value is. The
//! words that `compile` and `trace` write and that `eval`, `native` and `smooth` read.

/// A register (in a [`Program`](super::Program)) or a value of the shared graph (while
/// compiling).
pub(crate) type Reg = u32;

/// One operation. `…K` has a constant right operand, `K…` a constant left one; the
/// arithmetic of each is fixed (`k - b` is `-b + k`, `k / b` is `b.recip() * k`, `k ^ b` is
/// `D::from(k).powd(b)`: `eval`'s `step`), and every evaluation of a program keeps it.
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
