//! A [`Program`](super::Program) in `f64` as native code ([`deadzone_jit`]): the same operations as the
//! interpreter's `step`, without its dispatch, for the programs evaluated in a run's every
//! step (a text plant's `f + g·u` in RK4's stages, its traced normal form).
//!
//! Each [`Op`] becomes the operations `step` applies to `f64`, in the same order: `k − b`
//! is `−b + k`, `k / b` as `KDiv` is `(1 / b) · k` (`f64::recip` is `1 / b`), `a − b·k` is the
//! product rounded then the difference, and every elementary function is a call to the very
//! `f64` method of [`DualNum`] the interpreter calls. The results are the interpreter's bit
//! for bit, a NaN being a NaN (its payload is not specified by Rust either;
//! `tests::native_code_is_the_interpreter_bit_for_bit`).
//!
//! Native code is made on x86-64 with the System V calling convention; elsewhere, for a
//! program too large for one stack page, when the system refuses executable memory, or when
//! the environment variable `DEADZONE_JIT` is `off` (or `0`, `false`, `no`), the program is
//! interpreted (the same values).

use std::collections::{BTreeMap, VecDeque};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock, PoisonError};

use deadzone_jit::{Arith, Builder, Function, Operand};
use num_dual::DualNum;

use super::tape::{Instr, Op, Value};

/// A program's native code, if it was made: a cache of the program's code, so two programs
/// with the same code are equal whether or not either has it.
#[derive(Clone, Default)]
pub(crate) struct Native(Option<Arc<Function>>);

impl Native {
    /// The function, if made.
    #[inline(always)]
    pub(crate) fn get(&self) -> Option<&Function> {
        self.0.as_deref()
    }
}

impl PartialEq for Native {
    fn eq(&self, _: &Native) -> bool {
        true
    }
}

impl core::fmt::Debug for Native {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(if self.0.is_some() {
            "native"
        } else {
            "interpreted"
        })
    }
}

/// Whether native code is made: unless `DEADZONE_JIT` says no (read once; [`wanted`]).
pub(crate) fn enabled() -> bool {
    static ENABLED: OnceLock<bool> = OnceLock::new();
    *ENABLED.get_or_init(|| wanted(std::env::var("DEADZONE_JIT").ok().as_deref()))
}

/// Whether a value of `DEADZONE_JIT` asks for native code: unset, or anything but `off`,
/// `0`, `false` or `no` (in any case, blanks around ignored).
fn wanted(value: Option<&str>) -> bool {
    value.is_none_or(|v| {
        let v = v.trim();
        !["off", "0", "false", "no"]
            .iter()
            .any(|no| v.eq_ignore_ascii_case(no))
    })
}

/// The native code of the program `code` with `outputs`, over `vars` variables and
/// `registers` registers, or none (see the [module documentation](self) for when). A program
/// without instructions (outputs read straight from the state) is not made native: the
/// interpreter's path for it has nothing to dispatch.
///
/// The code of a program made before is taken from the [`Cache`]: a study's runs of one case
/// build their plants anew, with the same programs, and each new function costs the system
/// calls that map and protect its memory (measured: 20 000 runs of 0.01 s took 2.5 s longer
/// with a function made for each run than interpreted).
pub(crate) fn compile(code: &[Instr], outputs: &[Value], vars: usize, registers: usize) -> Native {
    if !enabled() || code.is_empty() {
        return Native(None);
    }
    let key = identity(code, outputs, vars, registers);
    if let Some(f) = CACHE.get(&key) {
        return Native(Some(f));
    }
    let made = build(code, outputs, vars, registers).ok().map(Arc::new);
    if let Some(f) = &made {
        CACHE.put(key, f.clone());
    }
    Native(made)
}

/// Everything a program's values depend on, as words: two programs with the same identity
/// compute the same function (every operation by [`Op::key`], with its destination, then the
/// outputs by register or by the bits of their constant, and the sizes).
fn identity(code: &[Instr], outputs: &[Value], vars: usize, registers: usize) -> Vec<u64> {
    let mut words = Vec::with_capacity(4 * code.len() + 2 * outputs.len() + 2);
    words.extend([vars as u64, registers as u64]);
    for ins in code {
        let (op, a, b) = ins.op.key();
        words.extend([u64::from(op), a, b, u64::from(ins.dst)]);
    }
    for v in outputs {
        words.extend(match *v {
            Value::Reg(r) => [0, u64::from(r)],
            Value::Const(c) => [1, c.to_bits()],
        });
    }
    words
}

/// The native functions made in this process, by [`identity`]: at most [`Cache::CAPACITY`],
/// the oldest dropped first (a plant that holds one keeps it).
struct Cache(Mutex<Entries>);

struct Entries {
    by_identity: BTreeMap<Vec<u64>, Arc<Function>>,
    /// The identities, oldest first.
    order: VecDeque<Vec<u64>>,
}

static CACHE: Cache = Cache(Mutex::new(Entries {
    by_identity: BTreeMap::new(),
    order: VecDeque::new(),
}));

impl Cache {
    /// Functions kept: a page of executable memory each.
    const CAPACITY: usize = 256;

    fn lock(&self) -> MutexGuard<'_, Entries> {
        // A panic elsewhere while holding the lock leaves the entries whole (every change
        // below is one call), so a poisoned lock is still usable.
        self.0.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn get(&self, key: &[u64]) -> Option<Arc<Function>> {
        self.lock().by_identity.get(key).cloned()
    }

    fn put(&self, key: Vec<u64>, f: Arc<Function>) {
        let mut e = self.lock();
        if e.by_identity.contains_key(&key) {
            return;
        }
        if e.order.len() == Self::CAPACITY {
            if let Some(oldest) = e.order.pop_front() {
                e.by_identity.remove(&oldest);
            }
        }
        e.order.push_back(key.clone());
        e.by_identity.insert(key, f);
    }
}

fn build(
    code: &[Instr],
    outputs: &[Value],
    vars: usize,
    registers: usize,
) -> Result<Function, deadzone_jit::Error> {
    let mut b = Builder::new(vars, registers, outputs.len())?;
    for ins in code {
        emit(&mut b, ins);
    }
    for (k, v) in outputs.iter().enumerate() {
        b.output(k, operand(*v));
    }
    b.finish()
}

fn operand(v: Value) -> Operand {
    match v {
        Value::Reg(r) => Operand::Reg(r),
        Value::Const(c) => Operand::Const(c),
    }
}

/// `regs[dst] = op(regs…)`, as `eval::step` computes it over `f64`.
fn emit(b: &mut Builder, ins: &Instr) {
    use Arith::{Add, Div, Mul, Sub};
    use Operand::{Const as K, Reg as R};
    match ins.op {
        Op::Add(a, c) => arith(b, R(a), Add, R(c)),
        Op::Sub(a, c) => arith(b, R(a), Sub, R(c)),
        Op::Mul(a, c) => arith(b, R(a), Mul, R(c)),
        Op::Div(a, c) => arith(b, R(a), Div, R(c)),
        Op::Pow(a, c) => {
            b.load(R(a));
            b.call_with(f::powd, R(c));
        }
        Op::AddK(a, k) => arith(b, R(a), Add, K(k)),
        Op::SubK(a, k) => arith(b, R(a), Sub, K(k)),
        Op::MulK(a, k) => arith(b, R(a), Mul, K(k)),
        Op::DivK(a, k) => arith(b, R(a), Div, K(k)),
        Op::PowK(a, k) => {
            b.load(R(a));
            b.call_with(f::powf, K(k));
        }
        Op::KAdd(k, c) => arith(b, R(c), Add, K(k)),
        Op::KSub(k, c) => {
            b.load(R(c));
            b.neg();
            b.arith(Add, K(k));
        }
        Op::KMul(k, c) => arith(b, R(c), Mul, K(k)),
        Op::KDiv(k, c) => {
            b.load(K(1.0));
            b.arith(Div, R(c));
            b.arith(Mul, K(k));
        }
        Op::KPow(k, c) => {
            b.load(K(k));
            b.call_with(f::powd, R(c));
        }
        Op::KQuo(k, c) => arith(b, K(k), Div, R(c)),
        Op::SubMulK(a, c, k) => {
            b.load(R(a));
            b.arith_product(Sub, R(c), K(k));
        }
        Op::MulKSub(a, k, c) => {
            arith(b, R(a), Mul, K(k));
            b.arith(Sub, R(c));
        }
        Op::AddMulK(a, c, k) => {
            b.load(R(a));
            b.arith_product(Add, R(c), K(k));
        }
        Op::MulKAdd(a, k, c) => {
            arith(b, R(a), Mul, K(k));
            b.arith(Add, R(c));
        }
        Op::Neg(a) => {
            b.load(R(a));
            b.neg();
        }
        Op::Powi(a, n) => {
            b.load(R(a));
            b.call_int(f::powi, n);
        }
        Op::Sqrt(a) => {
            b.load(R(a));
            b.sqrt();
        }
        Op::Abs(a) => {
            b.load(R(a));
            b.abs();
        }
        Op::Recip(a) => arith(b, K(1.0), Div, R(a)),
        Op::Sin(a) => call(b, a, f::sin),
        Op::Cos(a) => call(b, a, f::cos),
        Op::Tan(a) => call(b, a, f::tan),
        Op::Exp(a) => call(b, a, f::exp),
        Op::Ln(a) => call(b, a, f::ln),
        Op::Tanh(a) => call(b, a, f::tanh),
        Op::Atan(a) => call(b, a, f::atan),
        Op::Sinh(a) => call(b, a, f::sinh),
        Op::Cosh(a) => call(b, a, f::cosh),
    }
    b.store(ins.dst);
}

fn arith(b: &mut Builder, x: Operand, op: Arith, y: Operand) {
    b.load(x);
    b.arith(op, y);
}

fn call(b: &mut Builder, a: u32, f: deadzone_jit::Unary) {
    b.load(Operand::Reg(a));
    b.call(f);
}

/// The `f64` methods of [`DualNum`] the interpreter's `step` calls, as functions the native
/// code calls.
mod f {
    use super::DualNum;

    macro_rules! unary {
        ($($name:ident)*) => {$(
            pub(super) extern "C" fn $name(x: f64) -> f64 {
                DualNum::$name(&x)
            }
        )*};
    }
    unary!(sin cos tan exp ln tanh atan sinh cosh);

    pub(super) extern "C" fn powd(x: f64, y: f64) -> f64 {
        DualNum::powd(&x, y)
    }

    pub(super) extern "C" fn powf(x: f64, y: f64) -> f64 {
        DualNum::powf(&x, y)
    }

    pub(super) extern "C" fn powi(x: f64, n: i32) -> f64 {
        DualNum::powi(&x, n)
    }
}

#[cfg(test)]
mod tests {
    use std::collections::HashSet;

    use num_dual::Dual2;

    use super::*;
    use crate::expr::tests::same_bits;
    use crate::expr::{compile_many, parse, trace, Program, Sym};

    /// `DEADZONE_JIT` turns native code off with the words a user would try, and with
    /// nothing else (a typo keeps native code, which gives the same values).
    #[test]
    fn the_switch_reads_the_usual_words() {
        for off in ["off", "OFF", "0", "false", "False", "no", " off\n"] {
            assert!(!wanted(Some(off)), "{off:?}");
        }
        for on in [
            None,
            Some("on"),
            Some("1"),
            Some("true"),
            Some(""),
            Some("offf"),
        ] {
            assert!(wanted(on), "{on:?}");
        }
    }

    /// Every operation of the language, on variables and constants of both sides, and (in
    /// the programs that only evaluate) the fused products by a constant.
    const TEXTS: &[&str] = &[
        "x + y - x*y + x/y + x^y",
        "x + 2 - (y - 2) + x*k + y/3 + x^2.5 + y^k",
        "2 + x + (2 - y) + 3*x + 3/y + 2^x - (x*y)",
        "x^3 + y^-2 + x^0 + (x - y)^1",
        "sin(x) + cos(y) - tan(x*y) + exp(y) + ln(x) + sqrt(y) + tanh(x) + atan(y) + abs(x - y)",
        "x - y*3 + (x*3 - y)*(x + y*k) - (x*k + y)",
        // Traced (no `abs`, which branches on the sign of a dual number).
        "tanh(x*y) + ln(x) + sqrt(y) + atan(y) + tan(x) + x^y + 2^y",
    ];

    /// Each text compiled (the program checks run on, and one that only evaluates, with the
    /// fused operations) and, where it can be, traced over second-order dual numbers (with
    /// the quotients, reciprocals and hyperbolic functions of the derivatives).
    fn programs() -> Vec<Program> {
        let mut all = Vec::new();
        for text in TEXTS {
            let e = parse(text, &["x", "y"], &["k"]).unwrap();
            let mut two = compile_many(&[&e, &e], &[1.5], &[0..1, 1..2]).unwrap();
            let fused = two.pop().unwrap();
            let checked = two.pop().unwrap();
            let traced = trace(|x: &[Sym; 2]| {
                let d = [
                    Dual2::new(x[0], x[1], Sym::K(0.25)),
                    Dual2::new(x[1], x[0], x[0]),
                ];
                let mut o = [Dual2::from_re(Sym::K(0.0))];
                checked.eval(&d, &mut o);
                vec![o[0].re, o[0].v1, o[0].v2]
            });
            all.extend([checked, fused].into_iter().chain(traced));
        }
        // A true quotient of a constant by a value, which only a trace records.
        all.extend(trace(|x: &[Sym; 2]| {
            vec![Sym::K(3.0) / x[0], Sym::K(-0.0) / x[1]]
        }));
        all
    }

    fn states() -> Vec<[f64; 2]> {
        let v = [
            0.7,
            -1.3,
            0.0,
            -0.0,
            2.5,
            1e-310,
            3e300,
            -4.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        v.iter()
            .flat_map(|&a| v.iter().map(move |&b| [a, b]))
            .collect()
    }

    #[test]
    fn native_code_is_the_interpreter_bit_for_bit() {
        let mut seen = HashSet::new();
        for p in programs() {
            seen.extend(p.code.iter().map(|i| core::mem::discriminant(&i.op)));
            let mut native = p.clone();
            native.make_native();
            assert!(native.is_native(), "not made native: {:?}", p.code);
            for x in states() {
                let mut want = vec![0.0; p.outputs()];
                p.eval(&x, &mut want);
                let mut got = vec![0.0; p.outputs()];
                native.eval_f64(&x, &mut got);
                assert_eq!(same_bits(&got), same_bits(&want), "{:?} at {x:?}", p.code);
            }
        }
        assert_eq!(seen.len(), 34, "every operation is tried");
    }

    /// A state shorter than the program's variables, or an output buffer shorter than its
    /// outputs, is interpreted: the variables beyond read NaN, outputs beyond are not written.
    #[test]
    fn short_buffers_are_interpreted() {
        let e = parse("x + y", &["x", "y"], &[]).unwrap();
        let h = parse("2*x", &["x", "y"], &[]).unwrap();
        let mut p = Program::new(&[&e, &h], &[]).unwrap();
        p.make_native();
        assert!(p.is_native());
        let mut out = [0.0; 2];
        p.eval_f64(&[1.0], &mut out);
        assert!(out[0].is_nan() && out[1] == 2.0);
        let mut out = [0.0];
        p.eval_f64(&[1.0, 2.0], &mut out);
        assert_eq!(out, [3.0]);
    }

    /// A program made native before gets the same function; another constant, another
    /// function; at most `Cache::CAPACITY` are kept.
    #[test]
    fn equal_programs_share_their_native_code() {
        let program = |k: f64| {
            let e = parse("x*k + sin(y)", &["x", "y"], &["k"]).unwrap();
            let mut p = Program::new(&[&e], &[k]).unwrap();
            p.make_native();
            p
        };
        let (a, b, c) = (program(1.5), program(1.5), program(-1.5));
        let f = |p: &Program| p.native.0.clone().unwrap();
        assert!(Arc::ptr_eq(&f(&a), &f(&b)));
        assert!(!Arc::ptr_eq(&f(&a), &f(&c)));
        let mut out = [0.0];
        c.eval_f64(&[2.0, 0.5], &mut out);
        assert_eq!(out[0], 2.0 * -1.5 + 0.5f64.sin());
        // Filling the cache drops the oldest, which its holder keeps.
        for i in 0..Cache::CAPACITY {
            program(1000.0 + i as f64);
        }
        assert!(CACHE.lock().by_identity.len() <= Cache::CAPACITY);
        assert!(!Arc::ptr_eq(&f(&a), &f(&program(1.5))));
        a.eval_f64(&[2.0, 0.5], &mut out);
        assert_eq!(out[0], 2.0 * 1.5 + 0.5f64.sin());
    }

    /// Programs equal as code are equal whether native or not; a program without
    /// instructions is not made native.
    #[test]
    fn native_code_is_a_cache_of_the_code() {
        let e = parse("x*y", &["x", "y"], &[]).unwrap();
        let p = Program::new(&[&e], &[]).unwrap();
        let mut n = p.clone();
        n.make_native();
        assert_eq!(n, p);
        assert_eq!(format!("{:?}", n.native), "native");
        let id = parse("y", &["x", "y"], &[]).unwrap();
        let mut q = Program::new(&[&id], &[]).unwrap();
        q.make_native();
        assert!(!q.is_native());
    }
}
