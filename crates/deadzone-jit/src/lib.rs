//! `deadzone-jit`: native x86-64 code for straight-line `f64` register programs.
//!
//! `deadzone` compiles a plant written as text (`f`, `g`, `h`, and its normal form traced
//! through the dual numbers) into a flat program of `f64` operations on registers. Its
//! interpreter spends about twelve instructions of dispatch around each one that computes.
//! A [`Builder`] turns such a program into one native function instead: every operation is one
//! or two SSE2 instructions on `xmm` registers (the first fourteen of the program's; the
//! others, and values kept across a call, in the function's own stack frame), and the
//! elementary functions (`sin`, `exp`, `powf`, …) are calls to the `extern "C"` functions the
//! caller passes. SSE2's `addsd`, `subsd`, `mulsd`, `divsd` and `sqrtsd` are the IEEE 754
//! operations Rust's `f64` arithmetic compiles to (no fused multiply-add, no reassociation),
//! so a program built here gives the interpreter's values bit for bit. (Up to the payload of
//! a NaN made from two NaNs, which Rust does not specify either: a NaN is a NaN in both.)
//!
//! The program is written through an accumulator (`xmm0`): [`Builder::load`] a value,
//! apply operations to it, [`Builder::store`] it in a register or write it as an
//! [output](Builder::output).
//!
//! ```
//! use deadzone_jit::{Arith, Builder, Operand::{Const, Reg}};
//! extern "C" fn sin(x: f64) -> f64 { x.sin() }
//! // out[0] = sin(x0) · 2 + x1
//! let Ok(mut b) = Builder::new(2, 3, 1) else { return }; // not on this target: interpret
//! b.load(Reg(0));
//! b.call(sin);
//! b.arith(Arith::Mul, Const(2.0));
//! b.arith(Arith::Add, Reg(1));
//! b.store(2);
//! b.output(0, Reg(2));
//! let f = b.finish().unwrap();
//! let mut out = [0.0];
//! f.call(&[0.5, 1.0], &mut out).unwrap();
//! assert_eq!(out[0], 0.5f64.sin() * 2.0 + 1.0);
//! ```
//!
//! # Safety
//! The builder checks every register, output and operation it is given (a frame too large
//! for one stack page is an [error](Error) of [`Builder::new`]; an index out of range, a
//! register read before it is written, an output never written are errors of
//! [`Builder::finish`]), and [`Function::call`]
//! checks the lengths of its input and output. The generated code therefore reads only its
//! input, its constants and its frame, writes only its frame and its output, keeps the stack
//! aligned for its calls and restores the registers the calling convention asks it to keep:
//! `Function::call` is a safe function. The `unsafe` of this crate is the conversion of the
//! assembled bytes into a function pointer (`src/x64/code.rs`) and its call
//! (`src/x64/function.rs`).
//!
//! A function called from the generated code must not unwind: an `extern "C"` function that
//! panics aborts the process rather than unwind through code without unwinding tables.
//!
//! Only 64-bit x86-64 whose `extern "C"` is the System V convention (Linux, macOS, the BSDs;
//! not Windows, Cygwin, UEFI or x32) has a back end ([`SUPPORTED`]); elsewhere [`Builder::new`]
//! returns [`Error::Unsupported`] and a caller interprets.
#![cfg_attr(
    not(all(
        target_arch = "x86_64",
        target_pointer_width = "64",
        not(windows),
        not(target_os = "cygwin"),
        not(target_os = "uefi")
    )),
    forbid(unsafe_code)
)]

#[cfg(all(
    target_arch = "x86_64",
    target_pointer_width = "64",
    not(windows),
    not(target_os = "cygwin"),
    not(target_os = "uefi")
))]
#[path = "x64/mod.rs"]
mod backend;

#[cfg(not(all(
    target_arch = "x86_64",
    target_pointer_width = "64",
    not(windows),
    not(target_os = "cygwin"),
    not(target_os = "uefi")
)))]
#[path = "unsupported.rs"]
mod backend;

pub use backend::{Function, SUPPORTED};

/// A value an operation reads: a register of the program, or a constant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Operand {
    /// Register `r` (registers `0..vars` start as the input `x`).
    Reg(u32),
    /// A constant (kept in the function's code, by its bits).
    Const(f64),
}

/// The four IEEE 754 arithmetic operations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arith {
    /// `a + b` (`addsd`).
    Add,
    /// `a − b` (`subsd`).
    Sub,
    /// `a · b` (`mulsd`).
    Mul,
    /// `a / b` (`divsd`).
    Div,
}

/// A function of one value the code calls (`sin`, `exp`, …).
pub type Unary = extern "C" fn(f64) -> f64;
/// A function of two values the code calls (`powf`).
pub type Binary = extern "C" fn(f64, f64) -> f64;
/// A function of a value and an integer the code calls (`powi`).
pub type WithInt = extern "C" fn(f64, i32) -> f64;

/// The largest stack frame the generated code takes, in bytes: one page, so that a frame
/// never reaches past the guard page below a thread's stack without touching it first
/// (the code does not probe the stack as compilers do for larger frames).
pub const MAX_FRAME: usize = 4000;

/// Why a program cannot be made native, or a function cannot be called.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// No back end for this target.
    #[error(
        "native code is made only on x86-64 with the System V calling convention (Linux, macOS)"
    )]
    Unsupported,
    /// The register file would not fit in [`MAX_FRAME`].
    #[error("{registers} registers need more than {MAX_FRAME} bytes of stack frame")]
    TooLarge {
        /// Registers asked for.
        registers: usize,
    },
    /// More outputs than the code can address (`8 · outputs` beyond an `i32` offset).
    #[error("{outputs} outputs are more than the code can address")]
    TooManyOutputs {
        /// Outputs asked for.
        outputs: usize,
    },
    /// More variables than registers.
    #[error("{vars} variables do not fit in {registers} registers")]
    Vars {
        /// Variables asked for.
        vars: usize,
        /// Registers asked for.
        registers: usize,
    },
    /// A register index out of range.
    #[error("register {reg} is not one of the program's {registers} registers")]
    Register {
        /// The index given.
        reg: u32,
        /// The program's registers.
        registers: usize,
    },
    /// A register read before anything was stored in it.
    #[error("register {0} is read before it is written")]
    Unwritten(u32),
    /// An operation on the accumulator before a value was loaded into it.
    #[error("an operation on the accumulator before any value was loaded")]
    EmptyAccumulator,
    /// An output index out of range.
    #[error("output {index} is not one of the program's {outputs} outputs")]
    Output {
        /// The index given.
        index: usize,
        /// The program's outputs.
        outputs: usize,
    },
    /// An output that no instruction writes.
    #[error("output {0} is never written")]
    MissingOutput(usize),
    /// The operating system refused executable memory, or the assembler failed.
    #[error("executable memory for the native code: {0}")]
    Memory(#[source] std::io::Error),
    /// [`Function::call`] with an input or an output too short.
    #[error("the function reads {vars} values and writes {outputs}; given {x} and room for {out}")]
    Length {
        /// Values the function reads.
        vars: usize,
        /// Values it writes.
        outputs: usize,
        /// Length of the input given.
        x: usize,
        /// Length of the output given.
        out: usize,
    },
}

/// What the builder checks of a program, whatever the back end: the indices, that a
/// register is written before it is read, that the accumulator holds a value before it is
/// used, and that every output is written. The first problem is kept and reported by
/// [`Builder::finish`].
#[derive(Debug)]
struct Checks {
    registers: usize,
    written: Vec<bool>,
    outputs: Vec<bool>,
    loaded: bool,
    error: Option<Error>,
}

impl Checks {
    fn new(vars: usize, registers: usize, outputs: usize) -> Result<Self, Error> {
        if vars > registers {
            return Err(Error::Vars { vars, registers });
        }
        if registers > MAX_FRAME / 8 {
            return Err(Error::TooLarge { registers });
        }
        // Output k is written at [out + 8k], a 32-bit displacement.
        if outputs > i32::MAX as usize / 8 {
            return Err(Error::TooManyOutputs { outputs });
        }
        let mut written = vec![false; registers];
        written[..vars].fill(true);
        Ok(Checks {
            registers,
            written,
            outputs: vec![false; outputs],
            loaded: false,
            error: None,
        })
    }

    fn fail(&mut self, e: Error) -> bool {
        self.error.get_or_insert(e);
        false
    }

    fn in_range(&mut self, reg: u32) -> bool {
        if (reg as usize) < self.registers {
            true
        } else {
            self.fail(Error::Register {
                reg,
                registers: self.registers,
            })
        }
    }

    /// Whether `x` may be read.
    fn read(&mut self, x: Operand) -> bool {
        match x {
            Operand::Const(_) => true,
            Operand::Reg(r) => {
                self.in_range(r) && (self.written[r as usize] || self.fail(Error::Unwritten(r)))
            }
        }
    }

    /// Whether the accumulator may be used.
    fn acc(&mut self) -> bool {
        self.loaded || self.fail(Error::EmptyAccumulator)
    }

    fn store(&mut self, r: u32) -> bool {
        if self.acc() && self.in_range(r) {
            self.written[r as usize] = true;
            true
        } else {
            false
        }
    }

    fn output(&mut self, index: usize) -> bool {
        match self.outputs.get_mut(index) {
            Some(o) => {
                *o = true;
                true
            }
            None => {
                let outputs = self.outputs.len();
                self.fail(Error::Output { index, outputs })
            }
        }
    }

    fn finish(mut self) -> Result<(), Error> {
        if let Some(k) = self.outputs.iter().position(|w| !w) {
            self.fail(Error::MissingOutput(k));
        }
        self.error.map_or(Ok(()), Err)
    }
}

/// A native function under construction. Each method appends one step and checks it; the
/// first problem is reported by [`Builder::finish`], after which nothing more is emitted.
#[derive(Debug)]
pub struct Builder {
    checks: Checks,
    emit: backend::Emitter,
}

impl Builder {
    /// A function of `vars` inputs (registers `0..vars` start as `x[0..vars]`) over
    /// `registers` registers in all, writing `outputs` values.
    ///
    /// # Errors
    /// [`Error::Unsupported`] on a target without a back end; [`Error::TooLarge`] beyond
    /// [`MAX_FRAME`]; [`Error::TooManyOutputs`]; [`Error::Vars`].
    pub fn new(vars: usize, registers: usize, outputs: usize) -> Result<Self, Error> {
        let checks = Checks::new(vars, registers, outputs)?;
        let emit = backend::Emitter::new(vars, registers)?;
        Ok(Builder { checks, emit })
    }

    fn ok(&self) -> bool {
        self.checks.error.is_none()
    }

    /// `acc = x`.
    pub fn load(&mut self, x: Operand) {
        if self.ok() && self.checks.read(x) {
            self.checks.loaded = true;
            self.emit.load(x);
        }
    }

    /// `acc = acc op x`.
    pub fn arith(&mut self, op: Arith, x: Operand) {
        if self.ok() && self.checks.acc() && self.checks.read(x) {
            self.emit.arith(op, x);
        }
    }

    /// `acc = acc op (x · k)`: the product first, rounded, then the operation (two roundings,
    /// as `a - b * k` in Rust; no fused multiply-add).
    pub fn arith_product(&mut self, op: Arith, x: Operand, k: Operand) {
        if self.ok() && self.checks.acc() && self.checks.read(x) && self.checks.read(k) {
            self.emit.arith_product(op, x, k);
        }
    }

    /// `acc = −acc` (the sign bit flipped, as Rust's `-x`).
    pub fn neg(&mut self) {
        if self.ok() && self.checks.acc() {
            self.emit.neg();
        }
    }

    /// `acc = |acc|` (the sign bit cleared, as `f64::abs`).
    pub fn abs(&mut self) {
        if self.ok() && self.checks.acc() {
            self.emit.abs();
        }
    }

    /// `acc = √acc` (`sqrtsd`, as `f64::sqrt`).
    pub fn sqrt(&mut self) {
        if self.ok() && self.checks.acc() {
            self.emit.sqrt();
        }
    }

    /// `acc = f(acc)`.
    pub fn call(&mut self, f: Unary) {
        if self.ok() && self.checks.acc() {
            self.emit.call(f);
        }
    }

    /// `acc = f(acc, x)`.
    pub fn call_with(&mut self, f: Binary, x: Operand) {
        if self.ok() && self.checks.acc() && self.checks.read(x) {
            self.emit.call_with(f, x);
        }
    }

    /// `acc = f(acc, n)`.
    pub fn call_int(&mut self, f: WithInt, n: i32) {
        if self.ok() && self.checks.acc() {
            self.emit.call_int(f, n);
        }
    }

    /// Register `r` = `acc` (the accumulator keeps its value).
    pub fn store(&mut self, r: u32) {
        if self.ok() && self.checks.store(r) {
            self.emit.store(r);
        }
    }

    /// Output `index` = `x` (the accumulator then holds `x`).
    pub fn output(&mut self, index: usize, x: Operand) {
        if self.ok() && self.checks.read(x) && self.checks.output(index) {
            self.checks.loaded = true;
            self.emit.output(index, x);
        }
    }

    /// The function.
    ///
    /// # Errors
    /// The first problem of the steps given, or [`Error::MissingOutput`], or
    /// [`Error::Memory`] when the system refuses executable memory.
    pub fn finish(self) -> Result<Function, Error> {
        let outputs = self.checks.outputs.len();
        self.checks.finish()?;
        self.emit.finish(outputs)
    }
}

#[cfg(test)]
mod tests;
