//! A step of a program as the [`Builder`](crate::Builder) gives it ([`Step`]): recorded by
//! the emitter until the whole program is known, then assembled by `code`.

use crate::{Arith, Binary, Operand, Unary, WithInt};

/// One step of the program, recorded until [`Emitter::finish`](super::Emitter::finish)
/// knows the whole program (which registers are still read after each call).
#[derive(Clone, Copy)]
pub(super) enum Step {
    Load(Operand),
    Arith(Arith, Operand),
    Product(Arith, Operand, Operand),
    Neg,
    Abs,
    Sqrt,
    Call(Unary),
    CallWith(Binary, Operand),
    CallInt(WithInt, i32),
    Store(u32),
    Output(usize, Operand),
}

impl Step {
    /// The registers the step reads.
    pub(super) fn reads(&self) -> impl Iterator<Item = u32> {
        let (a, b) = match *self {
            Step::Load(x) | Step::Arith(_, x) | Step::CallWith(_, x) | Step::Output(_, x) => {
                (Some(x), None)
            }
            Step::Product(_, x, k) => (Some(x), Some(k)),
            _ => (None, None),
        };
        [a, b].into_iter().flatten().filter_map(|x| match x {
            Operand::Reg(r) => Some(r),
            Operand::Const(_) => None,
        })
    }

    pub(super) fn is_call(&self) -> bool {
        matches!(self, Step::Call(_) | Step::CallWith(..) | Step::CallInt(..))
    }
}

impl core::fmt::Debug for Step {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Step::Load(x) => write!(f, "load {x:?}"),
            Step::Arith(op, x) => write!(f, "{op:?} {x:?}"),
            Step::Product(op, x, k) => write!(f, "{op:?} {x:?}·{k:?}"),
            Step::Neg => f.write_str("neg"),
            Step::Abs => f.write_str("abs"),
            Step::Sqrt => f.write_str("sqrt"),
            Step::Call(_) | Step::CallWith(..) | Step::CallInt(..) => f.write_str("call"),
            Step::Store(r) => write!(f, "store {r}"),
            Step::Output(k, x) => write!(f, "output {k} = {x:?}"),
        }
    }
}
