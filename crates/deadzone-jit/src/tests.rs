use super::*;
use Operand::{Const, Reg};

extern "C" fn sin(x: f64) -> f64 {
    x.sin()
}
extern "C" fn powf(x: f64, y: f64) -> f64 {
    x.powf(y)
}
extern "C" fn powi(x: f64, n: i32) -> f64 {
    x.powi(n)
}

/// Marsaglia's xorshift64 from `seed`: the tests' reproducible bits.
fn xorshift(mut s: u64) -> impl FnMut() -> u64 {
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    }
}

/// Values with every kind of bits: signed zeros, subnormals, infinities, NaN, and ordinary
/// numbers of both signs and many magnitudes.
fn values() -> Vec<f64> {
    let mut v = vec![
        0.0,
        -0.0,
        1.0,
        -1.0,
        f64::MIN_POSITIVE / 8.0,
        -f64::MIN_POSITIVE,
        f64::MAX,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        1e-300,
        3e300,
    ];
    let mut bits = xorshift(0x9e37_79b9_7f4a_7c15);
    for _ in 0..40 {
        let s = bits();
        let m = (s >> 11) as f64 / (1u64 << 53) as f64;
        v.push((m - 0.5) * 10f64.powi((s % 13) as i32 - 6));
    }
    v
}

/// Equal as results: the same bits, or both NaN (x86 and Rust agree on NaN-ness, not on
/// which payload an operation of two NaNs keeps).
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// A function of two inputs with one output, made by `body` on registers 0, 1 (the inputs)
/// and 2 (a scratch register), the output being register 2.
fn two(body: impl Fn(&mut Builder)) -> Function {
    let mut b = Builder::new(2, 3, 1).unwrap();
    body(&mut b);
    b.store(2);
    b.output(0, Reg(2));
    b.finish().unwrap()
}

fn check(f: &Function, want: impl Fn(f64, f64) -> f64, what: &str) {
    let vs = values();
    let mut out = [0.0];
    for &a in &vs {
        for &b in &vs {
            f.call(&[a, b], &mut out).unwrap();
            assert!(
                same(out[0], want(a, b)),
                "{what}({a:e}, {b:e}) = {:e}, want {:e}",
                out[0],
                want(a, b)
            );
        }
    }
}

/// [`SUPPORTED`] is what [`Builder::new`] finds: callers test it instead of a cfg of their
/// own.
#[test]
fn supported_says_whether_code_is_made() {
    let made = Builder::new(1, 1, 1);
    assert_eq!(made.is_ok(), SUPPORTED);
    assert_eq!(matches!(made, Err(Error::Unsupported)), !SUPPORTED);
}

#[test]
fn each_operation_is_its_f64_operation_bit_for_bit() {
    let ops = [
        (Arith::Add, (|a, b| a + b) as fn(f64, f64) -> f64, "add"),
        (Arith::Sub, |a, b| a - b, "sub"),
        (Arith::Mul, |a, b| a * b, "mul"),
        (Arith::Div, |a, b| a / b, "div"),
    ];
    for (op, want, name) in ops {
        let f = two(|b| {
            b.load(Reg(0));
            b.arith(op, Reg(1));
        });
        check(&f, want, name);
        // The right operand a constant, the left one too.
        let f = two(|b| {
            b.load(Reg(0));
            b.arith(op, Const(-2.75));
        });
        check(&f, |a, _| want(a, -2.75), name);
        let f = two(|b| {
            b.load(Const(0.3));
            b.arith(op, Reg(1));
        });
        check(&f, |_, x| want(0.3, x), name);
        // a op (b · k), rounded twice.
        let f = two(|b| {
            b.load(Reg(0));
            b.arith_product(op, Reg(1), Const(1.1));
        });
        check(&f, |a, x| want(a, x * 1.1), name);
    }
    let f = two(|b| {
        b.load(Reg(1));
        b.neg();
    });
    check(&f, |_, b| -b, "neg");
    let f = two(|b| {
        b.load(Reg(0));
        b.abs();
    });
    check(&f, |a, _| a.abs(), "abs");
    let f = two(|b| {
        b.load(Reg(0));
        b.sqrt();
    });
    check(&f, |a, _| a.sqrt(), "sqrt");
    let f = two(|b| {
        b.load(Reg(0));
        b.call(sin);
    });
    check(&f, |a, _| a.sin(), "sin");
    let f = two(|b| {
        b.load(Reg(0));
        b.call_with(powf, Reg(1));
    });
    check(&f, f64::powf, "powf");
    let f = two(|b| {
        b.load(Const(2.5));
        b.call_with(powf, Reg(0));
    });
    check(&f, |a, _| 2.5f64.powf(a), "powf");
    for n in [-3, 0, 1, 7] {
        let f = two(|b| {
            b.load(Reg(0));
            b.call_int(powi, n);
        });
        check(&f, |a, _| a.powi(n), "powi");
    }
}

#[test]
fn a_program_keeps_its_registers_across_calls() {
    // r2 = x0 · x1; r3 = sin(x0); r4 = r2 + r3 (read after the call clobbered every
    // caller-saved register); out = [r4, r2, 7, x1], the registers rewritten in place.
    let mut b = Builder::new(2, 5, 4).unwrap();
    b.load(Reg(0));
    b.arith(Arith::Mul, Reg(1));
    b.store(2);
    b.load(Reg(0));
    b.call(sin);
    b.store(3);
    b.load(Reg(2));
    b.arith(Arith::Add, Reg(3));
    b.store(4);
    b.load(Reg(4));
    b.arith(Arith::Mul, Const(0.5));
    b.store(4);
    b.output(0, Reg(4));
    b.output(1, Reg(2));
    b.output(2, Const(7.0));
    b.output(3, Reg(1));
    let f = b.finish().unwrap();
    assert_eq!((f.vars(), f.outputs()), (2, 4));
    let mut out = [f64::NAN; 5];
    for &(x0, x1) in &[(0.5, 2.0), (-3.0, 1e10), (0.0, -0.0)] {
        f.call(&[x0, x1], &mut out).unwrap();
        let r2 = x0 * x1;
        let want = [(r2 + x0.sin()) * 0.5, r2, 7.0, x1];
        for k in 0..4 {
            assert!(
                same(out[k], want[k]),
                "output {k}: {} != {}",
                out[k],
                want[k]
            );
        }
        assert!(out[4].is_nan(), "beyond the outputs, out is left as it is");
    }
}

#[test]
fn a_function_is_called_from_threads_at_once() {
    let f = two(|b| {
        b.load(Reg(0));
        b.call(sin);
        b.arith(Arith::Mul, Reg(1));
    });
    std::thread::scope(|s| {
        for t in 0..4 {
            let f = &f;
            s.spawn(move || {
                let mut out = [0.0];
                for i in 0..10_000 {
                    let (a, b) = (i as f64 * 1e-3, t as f64);
                    f.call(&[a, b], &mut out).unwrap();
                    assert_eq!(out[0].to_bits(), (a.sin() * b).to_bits());
                }
            });
        }
    });
}

#[test]
fn what_the_builder_refuses() {
    let err = |body: &dyn Fn(&mut Builder)| {
        let mut b = Builder::new(2, 4, 1).unwrap();
        body(&mut b);
        b.finish().unwrap_err().to_string()
    };
    assert_eq!(
        err(&|b| {
            b.load(Reg(4));
            b.output(0, Reg(0));
        }),
        "register 4 is not one of the program's 4 registers"
    );
    assert_eq!(
        err(&|b| {
            b.load(Reg(3));
            b.output(0, Reg(0));
        }),
        "register 3 is read before it is written"
    );
    assert_eq!(
        err(&|b| {
            b.neg();
            b.output(0, Reg(0));
        }),
        "an operation on the accumulator before any value was loaded"
    );
    assert_eq!(
        err(&|b| b.store(1)),
        "an operation on the accumulator before any value was loaded"
    );
    assert_eq!(
        err(&|b| b.output(1, Reg(0))),
        "output 1 is not one of the program's 1 outputs"
    );
    assert_eq!(err(&|b| b.load(Reg(0))), "output 0 is never written");
    // The first problem is the one reported.
    assert_eq!(
        err(&|b| {
            b.load(Reg(9));
            b.load(Reg(3));
        }),
        "register 9 is not one of the program's 4 registers"
    );
    assert!(matches!(
        Builder::new(3, 2, 1),
        Err(Error::Vars {
            vars: 3,
            registers: 2
        })
    ));
    assert!(matches!(
        Builder::new(1, 501, 1),
        Err(Error::TooLarge { registers: 501 })
    ));
    assert!(Builder::new(1, 500, 1).is_ok());
    assert!(matches!(
        Builder::new(1, 2, i32::MAX as usize / 8 + 1),
        Err(Error::TooManyOutputs { .. })
    ));
}

/// Code of many pages (a long program with calls): one mapping of its size, the same values.
#[test]
fn a_program_of_many_pages() {
    let mut b = Builder::new(1, 2, 1).unwrap();
    b.load(Reg(0));
    b.store(1);
    for i in 0..2000 {
        b.load(Reg(1));
        b.call(sin);
        b.arith(Arith::Add, Const(f64::from(i) * 1e-3));
        b.store(1);
    }
    b.output(0, Reg(1));
    let f = b.finish().unwrap();
    assert!(format!("{f:?}").contains("bytes"));
    let mut want = 0.3f64;
    for i in 0..2000 {
        want = want.sin() + f64::from(i) * 1e-3;
    }
    let mut out = [0.0];
    f.call(&[0.3], &mut out).unwrap();
    assert_eq!(out[0].to_bits(), want.to_bits());
}

#[test]
fn a_call_with_short_buffers_is_refused() {
    let f = two(|b| b.load(Reg(1)));
    let mut out = [0.0];
    assert_eq!(
        f.call(&[1.0], &mut out).unwrap_err().to_string(),
        "the function reads 2 values and writes 1; given 1 and room for 1"
    );
    assert!(f.call(&[1.0, 2.0], &mut []).is_err());
    // Longer buffers are fine: the values beyond are neither read nor written.
    let mut out = [0.0, 5.0];
    f.call(&[1.0, 2.0, f64::NAN], &mut out).unwrap();
    assert_eq!(out, [2.0, 5.0]);
}

/// A step of a random program, built into native code and evaluated here directly.
#[derive(Debug, Clone, Copy)]
enum T {
    Arith(Arith, u32, Operand),
    Product(Arith, u32, u32, f64),
    Neg(u32),
    Sqrt(u32),
    Sin(u32),
    Pow(u32, u32),
    Powi(u32, i32),
}

fn apply(op: Arith, a: f64, b: f64) -> f64 {
    match op {
        Arith::Add => a + b,
        Arith::Sub => a - b,
        Arith::Mul => a * b,
        Arith::Div => a / b,
    }
}

/// Random programs over more registers than there are `xmm` registers, with calls between
/// (so that values live in `xmm`, in the frame, across calls and after them), against the
/// same steps evaluated in Rust.
#[test]
fn random_programs_are_their_steps() {
    let mut bits = xorshift(0x2545_f491_4f6c_dd1d);
    let mut next = move |m: u64| bits() % m;
    let ops = [Arith::Add, Arith::Sub, Arith::Mul, Arith::Div];
    for registers in [3u32, 6, 14, 15, 24, 40] {
        for _ in 0..40 {
            let vars = 1 + next(u64::from(registers.min(5))) as u32;
            let mut written = vars;
            let mut program = Vec::new();
            for _ in 0..30 {
                let w = u64::from(written);
                let (a, c) = (next(w) as u32, next(w) as u32);
                let op = ops[next(4) as usize];
                let t = match next(9) {
                    0 | 1 => T::Arith(op, a, Operand::Reg(c)),
                    2 => T::Arith(op, a, Const(0.75)),
                    3 => T::Product(op, a, c, -1.25),
                    4 => T::Neg(a),
                    5 => T::Sqrt(a),
                    6 => T::Sin(a),
                    7 => T::Pow(a, c),
                    _ => T::Powi(a, next(5) as i32 - 2),
                };
                // Into a register already written (reused) or the next one.
                let dst = if written < registers && next(2) == 0 {
                    written += 1;
                    written - 1
                } else {
                    next(u64::from(written)) as u32
                };
                program.push((t, dst));
            }
            let outputs: Vec<u32> = (0..4).map(|_| next(u64::from(written)) as u32).collect();
            let mut b = Builder::new(vars as usize, registers as usize, outputs.len()).unwrap();
            for &(t, dst) in &program {
                match t {
                    T::Arith(op, a, x) => {
                        b.load(Reg(a));
                        b.arith(op, x);
                    }
                    T::Product(op, a, x, k) => {
                        b.load(Reg(a));
                        b.arith_product(op, Reg(x), Const(k));
                    }
                    T::Neg(a) => {
                        b.load(Reg(a));
                        b.neg();
                    }
                    T::Sqrt(a) => {
                        b.load(Reg(a));
                        b.sqrt();
                    }
                    T::Sin(a) => {
                        b.load(Reg(a));
                        b.call(sin);
                    }
                    T::Pow(a, x) => {
                        b.load(Reg(a));
                        b.call_with(powf, Reg(x));
                    }
                    T::Powi(a, n) => {
                        b.load(Reg(a));
                        b.call_int(powi, n);
                    }
                }
                b.store(dst);
            }
            for (k, &r) in outputs.iter().enumerate() {
                b.output(k, Reg(r));
            }
            let f = b.finish().unwrap();
            for trial in 0..5 {
                let x: Vec<f64> = (0..vars)
                    .map(|i| 0.3 + 0.7 * f64::from(i) - 0.45 * f64::from(trial))
                    .collect();
                let mut regs = vec![0.0; registers as usize];
                regs[..vars as usize].copy_from_slice(&x);
                for &(t, dst) in &program {
                    let g = |r: u32| regs[r as usize];
                    regs[dst as usize] = match t {
                        T::Arith(op, a, Reg(c)) => apply(op, g(a), g(c)),
                        T::Arith(op, a, Const(k)) => apply(op, g(a), k),
                        T::Product(op, a, c, k) => apply(op, g(a), g(c) * k),
                        T::Neg(a) => -g(a),
                        T::Sqrt(a) => g(a).sqrt(),
                        T::Sin(a) => g(a).sin(),
                        T::Pow(a, c) => g(a).powf(g(c)),
                        T::Powi(a, n) => g(a).powi(n),
                    };
                }
                let want: Vec<f64> = outputs.iter().map(|&r| regs[r as usize]).collect();
                let mut got = vec![0.0; outputs.len()];
                f.call(&x, &mut got).unwrap();
                for k in 0..outputs.len() {
                    assert!(
                        same(got[k], want[k]),
                        "{registers} registers, output {k}: {} != {}\n{program:?}",
                        got[k],
                        want[k]
                    );
                }
            }
        }
    }
}
/// Arbitrary sequences of every builder step, and a full frame, from the review of the crate.
mod sequences {
    use super::*;

    extern "C" fn cos(x: f64) -> f64 {
        x.cos()
    }

    #[derive(Debug, Clone, Copy)]
    enum S {
        Load(Operand),
        Arith(Arith, Operand),
        Product(Arith, Operand, Operand),
        Neg,
        Abs,
        Sqrt,
        Sin,
        Cos,
        Pow(Operand),
        Powi(i32),
        Store(u32),
        Output(usize, Operand),
    }

    /// Arbitrary sequences of the builder's steps (not only load-op-store), with every
    /// output written at the end if missing; checked against a direct model.
    #[test]
    fn arbitrary_step_sequences() {
        let mut bits = xorshift(0x1234_5678_9abc_def1);
        let mut next = move |m: u64| bits() % m;
        let ops = [Arith::Add, Arith::Sub, Arith::Mul, Arith::Div];
        let consts = [0.75, -0.0, 0.0, 1.5, f64::INFINITY, -3.25];
        for case in 0..3000u32 {
            let registers =
                [1u64, 2, 3, 13, 14, 15, 16, 20, 40, 100, 500][next(11) as usize] as u32;
            let vars = next(u64::from(registers) + 1) as u32;
            let outputs = 1 + next(6) as usize;
            let mut written: Vec<u32> = (0..vars).collect();
            let mut loaded = false;
            let mut prog = Vec::new();
            let len = 1 + next(80);
            for _ in 0..len {
                let operand = |next: &mut dyn FnMut(u64) -> u64, written: &Vec<u32>| {
                    if written.is_empty() || next(4) == 0 {
                        Const(consts[next(consts.len() as u64) as usize])
                    } else {
                        Reg(written[next(written.len() as u64) as usize])
                    }
                };
                let step = if !loaded {
                    if next(3) == 0 {
                        S::Output(next(outputs as u64) as usize, operand(&mut next, &written))
                    } else {
                        S::Load(operand(&mut next, &written))
                    }
                } else {
                    match next(14) {
                        0 => S::Load(operand(&mut next, &written)),
                        1 | 2 => S::Arith(ops[next(4) as usize], operand(&mut next, &written)),
                        3 => {
                            let a = operand(&mut next, &written);
                            S::Product(ops[next(4) as usize], a, operand(&mut next, &written))
                        }
                        4 => S::Neg,
                        5 => S::Abs,
                        6 => S::Sqrt,
                        7 => S::Sin,
                        8 => S::Cos,
                        9 => S::Pow(operand(&mut next, &written)),
                        10 => S::Powi(next(7) as i32 - 3),
                        11 => {
                            S::Output(next(outputs as u64) as usize, operand(&mut next, &written))
                        }
                        _ => S::Store(next(u64::from(registers)) as u32),
                    }
                };
                match step {
                    S::Load(_) | S::Output(..) => loaded = true,
                    S::Store(r) if !written.contains(&r) => written.push(r),
                    _ => {}
                }
                prog.push(step);
            }
            for k in 0..outputs {
                if !prog.iter().any(|s| matches!(s, S::Output(i, _) if *i == k)) {
                    prog.push(S::Output(k, Const(k as f64)));
                }
            }
            let mut b = Builder::new(vars as usize, registers as usize, outputs).unwrap();
            for &st in &prog {
                match st {
                    S::Load(x) => b.load(x),
                    S::Arith(op, x) => b.arith(op, x),
                    S::Product(op, x, k) => b.arith_product(op, x, k),
                    S::Neg => b.neg(),
                    S::Abs => b.abs(),
                    S::Sqrt => b.sqrt(),
                    S::Sin => b.call(sin),
                    S::Cos => b.call(cos),
                    S::Pow(x) => b.call_with(powf, x),
                    S::Powi(n) => b.call_int(powi, n),
                    S::Store(r) => b.store(r),
                    S::Output(k, x) => b.output(k, x),
                }
            }
            let f = b.finish().unwrap_or_else(|e| panic!("{e}: {prog:?}"));
            for trial in 0..3 {
                let x: Vec<f64> = (0..vars)
                    .map(|i| 0.3 + 0.37 * f64::from(i) - 0.61 * f64::from(trial))
                    .collect();
                let mut regs = vec![f64::NAN; registers as usize];
                regs[..vars as usize].copy_from_slice(&x);
                let mut want = vec![f64::NAN; outputs];
                let mut acc = f64::NAN;
                for &st in &prog {
                    let g = |x: Operand, regs: &Vec<f64>| match x {
                        Reg(r) => regs[r as usize],
                        Const(k) => k,
                    };
                    match st {
                        S::Load(x) => acc = g(x, &regs),
                        S::Arith(op, x) => acc = apply(op, acc, g(x, &regs)),
                        S::Product(op, x, k) => acc = apply(op, acc, g(x, &regs) * g(k, &regs)),
                        S::Neg => acc = -acc,
                        S::Abs => acc = acc.abs(),
                        S::Sqrt => acc = acc.sqrt(),
                        S::Sin => acc = acc.sin(),
                        S::Cos => acc = acc.cos(),
                        S::Pow(x) => acc = acc.powf(g(x, &regs)),
                        S::Powi(n) => acc = acc.powi(n),
                        S::Store(r) => regs[r as usize] = acc,
                        S::Output(k, x) => {
                            acc = g(x, &regs);
                            want[k] = acc;
                        }
                    }
                }
                let mut got = vec![f64::NAN; outputs + 1];
                f.call(&x, &mut got).unwrap();
                for k in 0..outputs {
                    assert!(
                        same(got[k], want[k]),
                        "case {case}: {registers} regs {vars} vars, output {k}: {} != {}\n{prog:?}",
                        got[k],
                        want[k]
                    );
                }
                assert!(got[outputs].is_nan());
            }
        }
    }

    /// Many Functions built and dropped, each call from a thread with a small stack.
    #[test]
    fn a_full_frame_on_a_small_thread_stack() {
        let mut b = Builder::new(500, 500, 1).unwrap();
        b.load(Reg(499));
        b.call(sin);
        b.arith(Arith::Add, Reg(0));
        b.arith(Arith::Add, Reg(13));
        b.arith(Arith::Add, Reg(14));
        b.store(499);
        b.output(0, Reg(499));
        let f = b.finish().unwrap();
        let x: Vec<f64> = (0..500).map(f64::from).collect();
        let want = 499f64.sin() + 0.0 + 13.0 + 14.0;
        std::thread::Builder::new()
            .stack_size(64 * 1024)
            .spawn(move || {
                let mut out = [0.0];
                f.call(&x, &mut out).unwrap();
                assert_eq!(out[0], want);
            })
            .unwrap()
            .join()
            .unwrap();
    }
}
