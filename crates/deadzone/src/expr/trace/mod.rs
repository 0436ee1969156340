//! Tracing: a computation written generically over the scalar type (a plant's `f`, `g`,
//! `h` evaluated over the nested dual numbers of the engine's chain) run once over [`Sym`],
//! a scalar that records every `f64` operation it stands for, into a [`Program`] in `f64`.
//!
//! The program computes the same values bit for bit, by construction: a dual number's
//! arithmetic is `num-dual`'s generic code over its base scalar, which for `Sym` records the
//! `f64` operations that code applies, in its order; an operation on two constants is
//! computed on the spot by the evaluator's own step (so in `f64`, as the run would); equal
//! operations on equal operands are recorded once; nothing is simplified (`0·x` stays a
//! product, as it must: it is not 0 for an infinite `x`). What the dual numbers compute that
//! no output reads (the nested dual's unused cross terms, whole derivative components)
//! is dropped when the tape is linearized.
//!
//! A computation that branches on a value (`abs` of a dual number asks whether it is
//! positive) cannot be recorded once for every state: [`trace`] then gives up (`None`), as
//! it does when the tape would be larger than [`F64_REGISTERS`] registers or
//! [`MAX_TRACED`] operations.
//!
//! Here the recorder and [`trace`]; in `scalar`, the operators and traits by which [`Sym`]
//! is a scalar for `num-dual`.

use std::cell::RefCell;
use std::collections::HashMap;

use super::compile::{linearize, Val};
use super::eval::{step, Program, F64_REGISTERS};
use super::nonsmooth::Checks;
use super::tape::{Op, Reg};

mod scalar;

/// The most operations [`trace`] records before it gives up.
pub(crate) const MAX_TRACED: usize = 1 << 20;

/// A scalar of a computation being traced: a constant, or a value of the recorded graph.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Sym {
    /// A value known while tracing (computed in `f64`, as the run would).
    K(f64),
    /// Graph value `i`: input `i < n`, else recorded operation `i − n`.
    N(Reg),
}

/// The graph being recorded on this thread.
struct Recorder {
    inputs: usize,
    ops: Vec<Op>,
    index: HashMap<(u8, u64, u64), Reg>,
    /// The computation asked for a value (a comparison, a sign) or grew too large.
    failed: bool,
}

thread_local! {
    static RECORDER: RefCell<Option<Recorder>> = const { RefCell::new(None) };
}

/// Clears this thread's recorder when tracing ends, also by a panic.
struct Session;

impl Drop for Session {
    fn drop(&mut self) {
        RECORDER.with(|r| r.borrow_mut().take());
    }
}

/// Runs `outputs` over `N` inputs of type [`Sym`] and returns the program in `f64` that
/// maps the inputs `x` to its outputs, in order; `None` if the computation branched on a
/// value or the program would be too large (see the [module documentation](self)).
pub(crate) fn trace<const N: usize>(
    outputs: impl FnOnce(&[Sym; N]) -> Vec<Sym>,
) -> Option<Program> {
    let fresh = RECORDER.with(|r| {
        let mut r = r.borrow_mut();
        if r.is_some() {
            return false;
        }
        *r = Some(Recorder {
            inputs: N,
            ops: Vec::new(),
            index: HashMap::new(),
            failed: false,
        });
        true
    });
    if !fresh {
        return None;
    }
    let session = Session;
    let x: [Sym; N] = core::array::from_fn(|i| Sym::N(i as Reg));
    let out = outputs(&x);
    let rec = RECORDER.with(|r| r.borrow_mut().take())?;
    drop(session);
    if rec.failed {
        return None;
    }
    let vals: Vec<Val> = out
        .iter()
        .map(|s| match *s {
            Sym::K(c) => Val::Lit(c),
            Sym::N(id) => Val::Node(id),
        })
        .collect();
    let program = linearize(N, &rec.ops, &vals, Checks::default(), true);
    (program.registers <= F64_REGISTERS).then_some(program)
}

/// Records `op` (or finds the same operation recorded before).
fn emit(op: Op) -> Sym {
    RECORDER.with(|r| {
        let mut r = r.borrow_mut();
        let Some(r) = r.as_mut() else {
            // Only `trace` makes values of the graph.
            unreachable!("a traced value used outside its trace")
        };
        if r.failed {
            return Sym::K(f64::NAN);
        }
        let key = op.key();
        if let Some(&id) = r.index.get(&key) {
            return Sym::N(id);
        }
        if r.ops.len() >= MAX_TRACED {
            r.failed = true;
            return Sym::K(f64::NAN);
        }
        let id = (r.inputs + r.ops.len()) as Reg;
        r.ops.push(op);
        r.index.insert(key, id);
        Sym::N(id)
    })
}

/// Marks the trace as failed: the computation needs a value the graph does not know.
fn unknown() {
    RECORDER.with(|r| {
        if let Some(r) = r.borrow_mut().as_mut() {
            r.failed = true;
        }
    });
}

/// `op` applied to constants by the evaluator's own step (operands in registers 0 and 1).
fn fold(op: Op, a: f64, b: f64) -> f64 {
    step(op, &[a, b])
}

/// A unary operation: folded on a constant, recorded on a graph value.
fn unary(a: Sym, op: impl Fn(Reg) -> Op) -> Sym {
    match a {
        Sym::K(v) => Sym::K(fold(op(0), v, 0.0)),
        Sym::N(r) => emit(op(r)),
    }
}

/// The four arithmetic operations, each as the evaluator's step computes it for every
/// kind of operand.
#[derive(Clone, Copy)]
enum Arith {
    Add,
    Sub,
    Mul,
    Div,
}

/// `a op b`: folded on two constants; with one constant, the instruction of a constant
/// operand (`AddK`, `KSub`, …) whose step computes the same `f64` operation (`k + b` as
/// `b + k`, `k − b` as `−b + k`: IEEE addition is commutative and `k − b` is `k + (−b)`;
/// `k / b` as the true quotient `KQuo`).
fn arith(op: Arith, a: Sym, b: Sym) -> Sym {
    match (a, b) {
        (Sym::K(x), Sym::K(y)) => Sym::K(match op {
            Arith::Add => x + y,
            Arith::Sub => x - y,
            Arith::Mul => x * y,
            Arith::Div => x / y,
        }),
        (Sym::N(a), Sym::K(k)) => emit(match op {
            Arith::Add => Op::AddK(a, k),
            Arith::Sub => Op::SubK(a, k),
            Arith::Mul => Op::MulK(a, k),
            Arith::Div => Op::DivK(a, k),
        }),
        (Sym::K(k), Sym::N(b)) => emit(match op {
            Arith::Add => Op::KAdd(k, b),
            Arith::Sub => Op::KSub(k, b),
            Arith::Mul => Op::KMul(k, b),
            Arith::Div => Op::KQuo(k, b),
        }),
        (Sym::N(a), Sym::N(b)) => emit(match op {
            Arith::Add => Op::Add(a, b),
            Arith::Sub => Op::Sub(a, b),
            Arith::Mul => Op::Mul(a, b),
            Arith::Div => Op::Div(a, b),
        }),
    }
}

impl Sym {
    /// The constant, or `None` (and the trace fails) for a value of the graph.
    fn known(self) -> Option<f64> {
        match self {
            Sym::K(v) => Some(v),
            Sym::N(_) => {
                unknown();
                None
            }
        }
    }

    /// A value that cannot be recorded: the trace fails.
    fn unsupported() -> Sym {
        unknown();
        Sym::K(f64::NAN)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::{parse, Program};
    use num_dual::{Dual, Dual2, Dual64};

    fn compiled(text: &str) -> Program {
        let e = parse(text, &["x", "y"], &["k"]).unwrap();
        Program::new(&[&e], &[1.5]).unwrap()
    }

    /// A program traced over a dual number evaluates to the dual number's components
    /// evaluated directly, bit for bit, for every function of the language but `abs`.
    #[test]
    fn traced_duals_equal_duals_bit_for_bit() {
        for text in [
            "x*y - k*sin(x) + 3/y",
            "-(k*2)*cos(x*y) - tan(y)/x",
            "exp(x)*ln(y) + sqrt(x*y) + tanh(x - y) + atan(x/y)",
            "x^3 + y^-2 + x^2.5 + k^x + x^y + 2^y - 1/x",
        ] {
            let p = compiled(text);
            let tape = trace(|x: &[Sym; 2]| {
                let d = [
                    Dual2::new(x[0], x[1], Sym::K(0.25)),
                    Dual2::new(x[1], x[0], x[0]),
                ];
                let mut o = [Dual2::from_re(Sym::K(0.0))];
                p.eval(&d, &mut o);
                vec![o[0].re, o[0].v1, o[0].v2]
            })
            .unwrap_or_else(|| panic!("{text}: not traced"));
            for (x, y) in [
                (0.7, 1.3),
                (1.9, 0.4),
                (-0.3, 2.2),
                (-0.0, 0.5),
                (0.5, -0.0),
                (f64::INFINITY, 0.5),
                (0.5, f64::NEG_INFINITY),
                (f64::NAN, 0.5),
            ] {
                let d = [Dual2::new(x, y, 0.25), Dual2::new(y, x, x)];
                let mut want = [Dual2::from_re(0.0)];
                p.eval(&d, &mut want);
                let mut got = [0.0; 3];
                tape.eval_f64(&[x, y], &mut got);
                let want = [want[0].re, want[0].v1, want[0].v2];
                let bits = crate::expr::tests::same_bits;
                assert_eq!(bits(&got), bits(&want), "{text} at {x}, {y}");
            }
        }
    }

    /// The nested dual's parts that no output reads are not in the tape.
    #[test]
    fn unread_parts_are_dropped() {
        let p = compiled("sin(x)*y");
        // `sin(x)·y` over a nested dual, seeded along x in the inner ε and swapped in the
        // outer; the first `parts` of (re.re, re.eps, eps.re, eps.eps) read.
        let traced = |parts: usize| {
            trace(|x: &[Sym; 2]| {
                let seed = [1.0, 0.0];
                let d: [Dual<Dual<Sym>>; 2] = core::array::from_fn(|i| {
                    Dual::new(
                        Dual::new(x[i], Sym::K(seed[i])),
                        Dual::new(x[1 - i], Sym::K(0.0)),
                    )
                });
                let mut o = [Dual::from_re(Dual::from_re(Sym::K(0.0)))];
                p.eval(&d, &mut o);
                let o = o[0];
                vec![o.re.re, o.re.eps, o.eps.re, o.eps.eps][..parts].to_vec()
            })
            .unwrap()
        };
        let (full, live) = (traced(4), traced(3));
        assert!(live.code.len() < full.code.len());
        let d = [Dual64::new(0.3, 1.0), Dual64::new(0.8, 0.0)];
        let mut want = [Dual64::from_re(0.0)];
        p.eval(&d, &mut want);
        let mut got = [0.0; 3];
        live.eval_f64(&[0.3, 0.8], &mut got);
        assert_eq!(got[0].to_bits(), want[0].re.to_bits());
        assert_eq!(got[1].to_bits(), want[0].eps.to_bits());
    }

    /// `abs` of a dual number branches on its sign: not traced. Nor is a trace inside a trace.
    #[test]
    fn branching_and_nesting_give_up() {
        let p = compiled("abs(x) + y");
        let none = trace(|x: &[Sym; 2]| {
            let d = [Dual::new(x[0], Sym::K(1.0)), Dual::new(x[1], Sym::K(0.0))];
            let mut o = [Dual::from_re(Sym::K(0.0))];
            p.eval(&d, &mut o);
            vec![o[0].re, o[0].eps]
        });
        assert!(none.is_none());
        let inner =
            trace(|x: &[Sym; 1]| vec![trace(|_: &[Sym; 1]| vec![]).map_or(x[0], |_| x[0] * 2.0)]);
        let mut out = [0.0];
        inner.unwrap().eval_f64(&[3.0], &mut out);
        assert_eq!(out[0], 3.0);
        // The recorder is free again after both, and after a trace that panicked.
        assert!(trace(|x: &[Sym; 1]| vec![x[0] + 1.0]).is_some());
        let panicked = std::panic::catch_unwind(|| {
            trace(|x: &[Sym; 1]| -> Vec<Sym> { panic!("inside a trace: {}", x[0] * 2.0) })
        });
        assert!(panicked.is_err());
        assert!(trace(|x: &[Sym; 1]| vec![x[0] + 1.0]).is_some());
    }

    /// Constants are folded by the evaluator's own step: `k·0` of an infinite `k` stays NaN,
    /// and `0·x` of a variable stays a product.
    #[test]
    fn nothing_is_simplified() {
        let p =
            trace(|x: &[Sym; 1]| vec![Sym::K(0.0) * x[0], Sym::K(f64::INFINITY) * 0.0]).unwrap();
        let mut out = [0.0; 2];
        p.eval_f64(&[f64::INFINITY], &mut out);
        assert!(out[0].is_nan() && out[1].is_nan());
        p.eval_f64(&[-2.0], &mut out);
        assert_eq!(out[0].to_bits(), (-0.0f64).to_bits());
    }
}
