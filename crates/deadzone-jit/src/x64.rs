//! The x86-64 back end (System V calling convention), assembled by dynasm-rs.
//!
//! The function made is `extern "C" fn(x: *const f64, out: *mut f64)`:
//!
//! ```text
//! push rbx                      ; rbx (callee-saved) keeps `out` across calls
//! mov  rbx, rsi
//! sub  rsp, frame               ; a slot for every register: register r at [rsp + 8r]
//! movsd xmm(2+i), [rdi + 8i]    ; each variable i into its register
//! …                             ; the program, through xmm0 (the accumulator) and xmm1
//! movsd [rbx + 8k], xmm0        ; output k
//! add  rsp, frame
//! pop  rbx
//! ret
//! ```
//!
//! Registers `0..14` of the program live in `xmm2..xmm15`, the others in their frame slots.
//! A call may change every `xmm` register, so before one the values still read after it
//! ([`Emitter::finish`] knows the whole program, and so which) are written to their slots,
//! and after it they are read from there until stored again. A value therefore goes
//! through memory only across a call or beyond the fourteenth register, not between two
//! operations, which would put a store and a load on the chain of every dependent one.
//!
//! At entry `rsp ≡ 8 (mod 16)`; after `push rbx` and a frame rounded up to 16 bytes it is
//! aligned, as a call needs. The constants, and the masks of `neg` (the sign bit) and `abs`
//! (all but the sign bit), follow the code, read RIP-relative. The accumulator remembers which
//! register it holds after a store, so that the next operation on that value does not copy
//! it again.

// dynasm's expansion of a dynamic register `Rx(n)` converts `n` with `.into()`, to `u8`.
#![allow(clippy::useless_conversion)]

use std::collections::BTreeMap;
use std::io;

use dynasmrt::mmap::MutableBuffer;
use dynasmrt::x64::X64Relocation;
use dynasmrt::{dynasm, DynamicLabel, DynasmApi, DynasmLabelApi, ExecutableBuffer, VecAssembler};

use crate::{Arith, Binary, Error, Operand, Unary, WithInt};

/// Whether this target has a back end: yes (the cfg of `lib.rs` chose this module).
pub const SUPPORTED: bool = true;

/// The entry point's type: the System V convention the code is written for, named
/// explicitly (the functions it calls are `extern "C"`, System V on the targets this back end
/// is built for).
type Entry = unsafe extern "sysv64" fn(*const f64, *mut f64);

/// A native function made by a [`Builder`](crate::Builder): `out[..outputs] =
/// program(x[..vars])`. Immutable once made, so it may be shared by threads and called by
/// several at once (each call has its own frame).
pub struct Function {
    entry: Entry,
    vars: usize,
    outputs: usize,
    /// The memory `entry` points into, executable and not writable; kept alive with it.
    code: ExecutableBuffer,
}

impl core::fmt::Debug for Function {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Function")
            .field("vars", &self.vars)
            .field("outputs", &self.outputs)
            .field("bytes", &self.code.len())
            .finish()
    }
}

impl Function {
    /// Values the function reads.
    pub fn vars(&self) -> usize {
        self.vars
    }

    /// Values it writes.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// `out[..outputs] = program(x[..vars])`; the rest of `out` is left as it is.
    ///
    /// # Errors
    /// [`Error::Length`] when `x` or `out` is shorter than that.
    #[inline]
    pub fn call(&self, x: &[f64], out: &mut [f64]) -> Result<(), Error> {
        if x.len() < self.vars || out.len() < self.outputs {
            return Err(Error::Length {
                vars: self.vars,
                outputs: self.outputs,
                x: x.len(),
                out: out.len(),
            });
        }
        // SAFETY: `entry` points at the start of the code `Emitter` assembled into `code`,
        // which lives as long as `self`. That code reads `x[..vars]` and writes
        // `out[..outputs]` only (both lengths checked above), and otherwise touches only its
        // own frame (at most `MAX_FRAME` bytes, every register index checked by
        // `Checks`) and its constants; it keeps the stack aligned at its calls, which go only
        // to the safe `extern "C"` functions given to the builder, and restores `rbx` and
        // `rsp`, as the System V convention asks.
        unsafe { (self.entry)(x.as_ptr(), out.as_mut_ptr()) };
        Ok(())
    }
}

/// One step of the program, recorded until [`Emitter::finish`] knows the whole program
/// (which registers are still read after each call).
#[derive(Clone, Copy)]
enum Step {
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
    fn reads(&self) -> impl Iterator<Item = u32> {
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

    fn is_call(&self) -> bool {
        matches!(self, Step::Call(_) | Step::CallWith(..) | Step::CallInt(..))
    }
}

/// Registers `0..XMM` live in `xmm2..xmm15` (`xmm0` is the accumulator, `xmm1` the second
/// operand of a product or a call); the others, and any register across a call (which may
/// change every `xmm`), in the frame.
const XMM: u32 = 14;

/// Where an operand is read from.
#[derive(Clone, Copy)]
enum Place {
    /// An `xmm` register.
    Xmm(u8),
    /// The register file, at this offset from `rsp`.
    Frame(i32),
    /// A constant after the code.
    Data(DynamicLabel),
}

/// `$ins $xmm, <operand>` for an operand in an `xmm` register, the frame or the constants.
macro_rules! with {
    ($s:ident, $ins:ident $xmm:ident, $x:expr) => {
        match $s.place($x) {
            Place::Xmm(n) => dynasm!($s.asm ; .arch x64 ; $ins $xmm, Rx(n)),
            Place::Frame(off) => dynasm!($s.asm ; .arch x64 ; $ins $xmm, QWORD [rsp + off]),
            Place::Data(l) => dynasm!($s.asm ; .arch x64 ; $ins $xmm, QWORD [=>l]),
        }
    };
}

/// The steps of a program, then its code.
#[derive(Debug)]
pub(crate) struct Emitter {
    vars: usize,
    registers: usize,
    steps: Vec<Step>,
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

impl Emitter {
    pub(crate) fn new(vars: usize, registers: usize) -> Result<Self, Error> {
        Ok(Emitter {
            vars,
            registers,
            steps: Vec::new(),
        })
    }

    pub(crate) fn load(&mut self, x: Operand) {
        self.steps.push(Step::Load(x));
    }
    pub(crate) fn arith(&mut self, op: Arith, x: Operand) {
        self.steps.push(Step::Arith(op, x));
    }
    pub(crate) fn arith_product(&mut self, op: Arith, x: Operand, k: Operand) {
        self.steps.push(Step::Product(op, x, k));
    }
    pub(crate) fn neg(&mut self) {
        self.steps.push(Step::Neg);
    }
    pub(crate) fn abs(&mut self) {
        self.steps.push(Step::Abs);
    }
    pub(crate) fn sqrt(&mut self) {
        self.steps.push(Step::Sqrt);
    }
    pub(crate) fn call(&mut self, f: Unary) {
        self.steps.push(Step::Call(f));
    }
    pub(crate) fn call_with(&mut self, f: Binary, x: Operand) {
        self.steps.push(Step::CallWith(f, x));
    }
    pub(crate) fn call_int(&mut self, f: WithInt, n: i32) {
        self.steps.push(Step::CallInt(f, n));
    }
    pub(crate) fn store(&mut self, r: u32) {
        self.steps.push(Step::Store(r));
    }
    pub(crate) fn output(&mut self, index: usize, x: Operand) {
        self.steps.push(Step::Output(index, x));
    }

    /// For each step that calls, the registers read after it before they are stored again
    /// (the values that must outlive the call).
    fn live_across_calls(&self) -> Vec<Vec<u32>> {
        let mut live = vec![false; self.registers];
        let mut across = vec![Vec::new(); self.steps.len()];
        for (i, step) in self.steps.iter().enumerate().rev() {
            if step.is_call() {
                across[i] = (0..self.registers as u32)
                    .filter(|&r| live[r as usize])
                    .collect();
            }
            if let Step::Store(r) = *step {
                live[r as usize] = false;
            }
            for r in step.reads() {
                live[r as usize] = true;
            }
        }
        across
    }

    pub(crate) fn finish(self, outputs: usize) -> Result<Function, Error> {
        let across = self.live_across_calls();
        let mut code = Code::new(self.registers);
        code.prologue(self.vars);
        let mut i = 0;
        while i < self.steps.len() {
            // Outputs 2j and 2j + 1 given one after the other: one 16-byte store, which a
            // caller's 16-byte load of the pair (how Rust copies an array of f64) can take
            // straight from the store buffer; two 8-byte stores under one load cannot be
            // forwarded, and the load waits for both to reach the cache.
            if let (Step::Output(k, x), Some(&Step::Output(k1, y))) =
                (self.steps[i], self.steps.get(i + 1))
            {
                if k % 2 == 0 && k1 == k + 1 {
                    code.output_pair(k, x, y);
                    i += 2;
                    continue;
                }
            }
            code.step(self.steps[i], &across[i]);
            i += 1;
        }
        code.finish(self.vars, outputs)
    }
}

/// The code being assembled, and where each register's value is.
struct Code {
    /// The bytes, assembled in ordinary memory and copied into executable memory at the end
    /// (so that every failure to map or protect memory is an error, not a panic inside the
    /// assembler's own executable buffer).
    asm: VecAssembler<X64Relocation>,
    frame: i32,
    /// A label for each constant, by its bits (in order: the same bytes on every build).
    consts: BTreeMap<u64, DynamicLabel>,
    sign: DynamicLabel,
    magnitude: DynamicLabel,
    /// The register the accumulator equals, if known.
    holds: Option<u32>,
    /// Whether register `r < XMM` has its value in `xmm(2 + r)`.
    in_xmm: [bool; XMM as usize],
    /// Whether that value is not yet in its frame slot.
    dirty: [bool; XMM as usize],
}

impl Code {
    fn new(registers: usize) -> Self {
        // Base address 0: the code is position-independent (its constants RIP-relative, its
        // calls to absolute addresses in rax), so the bytes run wherever they are copied.
        let mut asm = VecAssembler::new(0);
        let sign = asm.new_dynamic_label();
        let magnitude = asm.new_dynamic_label();
        Code {
            asm,
            // At most MAX_FRAME (Checks::new): no overflow here or in any offset below.
            frame: (8 * registers).next_multiple_of(16) as i32,
            consts: BTreeMap::new(),
            sign,
            magnitude,
            holds: None,
            in_xmm: [false; XMM as usize],
            dirty: [false; XMM as usize],
        }
    }

    fn xmm(r: u32) -> u8 {
        2 + r as u8
    }

    fn place(&mut self, x: Operand) -> Place {
        match x {
            Operand::Reg(r) if r < XMM && self.in_xmm[r as usize] => Place::Xmm(Self::xmm(r)),
            Operand::Reg(r) => Place::Frame(8 * r as i32),
            Operand::Const(k) => {
                let asm = &mut self.asm;
                Place::Data(
                    *self
                        .consts
                        .entry(k.to_bits())
                        .or_insert_with(|| asm.new_dynamic_label()),
                )
            }
        }
    }

    /// Saves `out` in `rbx` (kept across calls), makes the frame, and brings in the
    /// variables.
    fn prologue(&mut self, vars: usize) {
        let frame = self.frame;
        dynasm!(self.asm
            ; .arch x64
            ; push rbx
            ; mov rbx, rsi
            ; sub rsp, frame
        );
        for i in 0..vars as u32 {
            let off = 8 * i as i32;
            if i < XMM {
                let n = Self::xmm(i);
                dynasm!(self.asm ; .arch x64 ; movsd Rx(n), QWORD [rdi + off]);
                self.in_xmm[i as usize] = true;
                self.dirty[i as usize] = true;
            } else {
                dynasm!(self.asm
                    ; .arch x64
                    ; movsd xmm0, QWORD [rdi + off]
                    ; movsd QWORD [rsp + off], xmm0
                );
            }
        }
    }

    fn step(&mut self, step: Step, live: &[u32]) {
        match step {
            Step::Load(x) => self.load(x),
            Step::Arith(op, x) => {
                match op {
                    Arith::Add => with!(self, addsd xmm0, x),
                    Arith::Sub => with!(self, subsd xmm0, x),
                    Arith::Mul => with!(self, mulsd xmm0, x),
                    Arith::Div => with!(self, divsd xmm0, x),
                }
                self.holds = None;
            }
            Step::Product(op, x, k) => {
                self.second(x);
                with!(self, mulsd xmm1, k);
                match op {
                    Arith::Add => dynasm!(self.asm ; .arch x64 ; addsd xmm0, xmm1),
                    Arith::Sub => dynasm!(self.asm ; .arch x64 ; subsd xmm0, xmm1),
                    Arith::Mul => dynasm!(self.asm ; .arch x64 ; mulsd xmm0, xmm1),
                    Arith::Div => dynasm!(self.asm ; .arch x64 ; divsd xmm0, xmm1),
                }
                self.holds = None;
            }
            Step::Neg => {
                let l = self.sign;
                dynasm!(self.asm ; .arch x64 ; xorpd xmm0, OWORD [=>l]);
                self.holds = None;
            }
            Step::Abs => {
                let l = self.magnitude;
                dynasm!(self.asm ; .arch x64 ; andpd xmm0, OWORD [=>l]);
                self.holds = None;
            }
            Step::Sqrt => {
                dynasm!(self.asm ; .arch x64 ; sqrtsd xmm0, xmm0);
                self.holds = None;
            }
            Step::Call(f) => self.call(f as usize, live),
            Step::CallWith(f, x) => {
                self.second(x);
                self.call(f as usize, live);
            }
            Step::CallInt(f, n) => {
                dynasm!(self.asm ; .arch x64 ; mov edi, DWORD n);
                self.call(f as usize, live);
            }
            Step::Store(r) => self.store(r),
            Step::Output(index, x) => {
                self.load(x);
                let off = 8 * index as i32;
                dynasm!(self.asm ; .arch x64 ; movsd QWORD [rbx + off], xmm0);
            }
        }
    }

    /// `out[k] = x`, `out[k + 1] = y` by one 16-byte store; the accumulator then holds `y`,
    /// as after the two outputs one by one.
    fn output_pair(&mut self, k: usize, x: Operand, y: Operand) {
        self.load(x);
        self.second(y);
        let off = 8 * k as i32;
        dynasm!(self.asm
            ; .arch x64
            ; unpcklpd xmm0, xmm1
            ; movupd [rbx + off], xmm0
            ; movapd xmm0, xmm1
        );
        self.holds = match y {
            Operand::Reg(r) => Some(r),
            Operand::Const(_) => None,
        };
    }

    fn load(&mut self, x: Operand) {
        if let Operand::Reg(r) = x {
            if self.holds == Some(r) {
                return;
            }
        }
        match self.place(x) {
            Place::Xmm(n) => dynasm!(self.asm ; .arch x64 ; movapd xmm0, Rx(n)),
            Place::Frame(off) => dynasm!(self.asm ; .arch x64 ; movsd xmm0, QWORD [rsp + off]),
            Place::Data(l) => dynasm!(self.asm ; .arch x64 ; movsd xmm0, QWORD [=>l]),
        }
        self.holds = match x {
            Operand::Reg(r) => Some(r),
            Operand::Const(_) => None,
        };
    }

    /// `xmm1 = x`.
    fn second(&mut self, x: Operand) {
        match self.place(x) {
            Place::Xmm(n) => dynasm!(self.asm ; .arch x64 ; movapd xmm1, Rx(n)),
            Place::Frame(off) => dynasm!(self.asm ; .arch x64 ; movsd xmm1, QWORD [rsp + off]),
            Place::Data(l) => dynasm!(self.asm ; .arch x64 ; movsd xmm1, QWORD [=>l]),
        }
    }

    /// Calls `address` (its arguments already in `xmm0`, `xmm1`, `edi`), first saving in
    /// the frame the registers in `xmm` that `live` needs after it and are not there yet;
    /// afterwards they are read from the frame until stored again.
    fn call(&mut self, address: usize, live: &[u32]) {
        for &r in live {
            if r < XMM && self.in_xmm[r as usize] && self.dirty[r as usize] {
                let (n, off) = (Self::xmm(r), 8 * r as i32);
                dynasm!(self.asm ; .arch x64 ; movsd QWORD [rsp + off], Rx(n));
                self.dirty[r as usize] = false;
            }
        }
        dynasm!(self.asm
            ; .arch x64
            ; mov rax, QWORD address as i64
            ; call rax
        );
        self.in_xmm.fill(false);
        self.holds = None;
    }

    fn store(&mut self, r: u32) {
        if r < XMM {
            let n = Self::xmm(r);
            dynasm!(self.asm ; .arch x64 ; movapd Rx(n), xmm0);
            self.in_xmm[r as usize] = true;
            self.dirty[r as usize] = true;
        } else {
            let off = 8 * r as i32;
            dynasm!(self.asm ; .arch x64 ; movsd QWORD [rsp + off], xmm0);
        }
        self.holds = Some(r);
    }

    fn finish(mut self, vars: usize, outputs: usize) -> Result<Function, Error> {
        let frame = self.frame;
        let (sign, magnitude) = (self.sign, self.magnitude);
        dynasm!(self.asm
            ; .arch x64
            ; add rsp, frame
            ; pop rbx
            ; ret
            ; .align 16
            ; =>sign
            ; .u64 0x8000_0000_0000_0000
            ; .u64 0
            ; =>magnitude
            ; .u64 0x7fff_ffff_ffff_ffff
            ; .u64 0
        );
        for (bits, l) in self.consts {
            dynasm!(self.asm ; .arch x64 ; =>l ; .u64 bits);
        }
        let bytes = self
            .asm
            .finalize()
            .map_err(|e| Error::Memory(io::Error::other(e.to_string())))?;
        let mut writable = MutableBuffer::new(bytes.len()).map_err(Error::Memory)?;
        writable.set_len(bytes.len());
        writable.copy_from_slice(&bytes);
        let code = writable.make_exec().map_err(Error::Memory)?;
        let start = code.as_ptr();
        // SAFETY: `start` is the first instruction of the function assembled above, whose
        // type is `Entry` (System V: `x` in rdi, `out` in rsi, nothing returned); see
        // `Function::call` for what it touches.
        let entry = unsafe { core::mem::transmute::<*const u8, Entry>(start) };
        Ok(Function {
            entry,
            vars,
            outputs,
            code,
        })
    }
}
