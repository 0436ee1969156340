//! The x86-64 back end (System V calling convention), assembled by dynasm-rs.
//!
//! The function made is `extern "C" fn(x: *const f64, out: *mut f64)`:
//!
//! ```text
//! push rbx                      ; rbx (callee-saved) keeps `out` across calls
//! mov  rbx, rsi
//! sub  rsp, frame               ; the register file: register r at [rsp + 8r]
//! movsd xmm0, [rdi + 8i]        ; for each variable i: copied into its register
//! movsd [rsp + 8i], xmm0
//! …                             ; the program, through xmm0 (the accumulator) and xmm1
//! movsd [rbx + 8k], xmm0        ; output k
//! add  rsp, frame
//! pop  rbx
//! ret
//! ```
//!
//! At entry `rsp ≡ 8 (mod 16)`; after `push rbx` and a frame rounded up to 16 bytes it is
//! aligned, as a call needs. The constants, and the masks of `neg` (the sign bit) and `abs`
//! (all but the sign bit), follow the code, read RIP-relative. The accumulator remembers which
//! register it holds after a store, so that the next operation on that value does not load it
//! again.

use std::collections::HashMap;
use std::io;

use dynasmrt::x64::Assembler;
use dynasmrt::{dynasm, AssemblyOffset, DynamicLabel, DynasmApi, DynasmLabelApi, ExecutableBuffer};

use crate::{Arith, Binary, Error, Operand, Unary, WithInt};

/// The entry point's type.
type Entry = unsafe extern "C" fn(*const f64, *mut f64);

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
        // own frame (fewer than `MAX_FRAME` bytes, every register index checked by
        // `Checks`) and its constants; it keeps the stack aligned at its calls, which go only
        // to the safe `extern "C"` functions given to the builder, and restores `rbx` and
        // `rsp`, as the System V convention asks.
        unsafe { (self.entry)(x.as_ptr(), out.as_mut_ptr()) };
        Ok(())
    }
}

/// Where an operand is read from.
#[derive(Clone, Copy)]
enum Place {
    /// The register file, at this offset from `rsp`.
    Frame(i32),
    /// A constant after the code.
    Data(DynamicLabel),
}

/// `$ins $xmm, QWORD <operand>` for an operand in the frame or among the constants.
macro_rules! with {
    ($s:ident, $ins:ident $xmm:ident, $x:expr) => {
        match $s.place($x) {
            Place::Frame(off) => dynasm!($s.asm ; .arch x64 ; $ins $xmm, QWORD [rsp + off]),
            Place::Data(l) => dynasm!($s.asm ; .arch x64 ; $ins $xmm, QWORD [=>l]),
        }
    };
}

#[derive(Debug)]
pub(crate) struct Emitter {
    asm: Assembler,
    entry: AssemblyOffset,
    frame: i32,
    /// A label for each constant, by its bits.
    consts: HashMap<u64, DynamicLabel>,
    sign: DynamicLabel,
    magnitude: DynamicLabel,
    /// The register the accumulator equals, if known.
    holds: Option<u32>,
}

impl Emitter {
    pub(crate) fn new(vars: usize, registers: usize) -> Result<Self, Error> {
        let mut asm = Assembler::new().map_err(Error::Memory)?;
        let frame = (8 * registers).next_multiple_of(16) as i32;
        let entry = asm.offset();
        dynasm!(asm
            ; .arch x64
            ; push rbx
            ; mov rbx, rsi
            ; sub rsp, frame
        );
        for i in 0..vars as i32 {
            dynasm!(asm
                ; .arch x64
                ; movsd xmm0, QWORD [rdi + 8 * i]
                ; movsd QWORD [rsp + 8 * i], xmm0
            );
        }
        let sign = asm.new_dynamic_label();
        let magnitude = asm.new_dynamic_label();
        Ok(Emitter {
            asm,
            entry,
            frame,
            consts: HashMap::new(),
            sign,
            magnitude,
            holds: None,
        })
    }

    fn place(&mut self, x: Operand) -> Place {
        match x {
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

    pub(crate) fn load(&mut self, x: Operand) {
        if let Operand::Reg(r) = x {
            if self.holds == Some(r) {
                return;
            }
        }
        with!(self, movsd xmm0, x);
        self.holds = match x {
            Operand::Reg(r) => Some(r),
            Operand::Const(_) => None,
        };
    }

    pub(crate) fn arith(&mut self, op: Arith, x: Operand) {
        match op {
            Arith::Add => with!(self, addsd xmm0, x),
            Arith::Sub => with!(self, subsd xmm0, x),
            Arith::Mul => with!(self, mulsd xmm0, x),
            Arith::Div => with!(self, divsd xmm0, x),
        }
        self.holds = None;
    }

    pub(crate) fn arith_product(&mut self, op: Arith, x: Operand, k: Operand) {
        with!(self, movsd xmm1, x);
        with!(self, mulsd xmm1, k);
        match op {
            Arith::Add => dynasm!(self.asm ; .arch x64 ; addsd xmm0, xmm1),
            Arith::Sub => dynasm!(self.asm ; .arch x64 ; subsd xmm0, xmm1),
            Arith::Mul => dynasm!(self.asm ; .arch x64 ; mulsd xmm0, xmm1),
            Arith::Div => dynasm!(self.asm ; .arch x64 ; divsd xmm0, xmm1),
        }
        self.holds = None;
    }

    pub(crate) fn neg(&mut self) {
        let l = self.sign;
        dynasm!(self.asm ; .arch x64 ; xorpd xmm0, OWORD [=>l]);
        self.holds = None;
    }

    pub(crate) fn abs(&mut self) {
        let l = self.magnitude;
        dynasm!(self.asm ; .arch x64 ; andpd xmm0, OWORD [=>l]);
        self.holds = None;
    }

    pub(crate) fn sqrt(&mut self) {
        dynasm!(self.asm ; .arch x64 ; sqrtsd xmm0, xmm0);
        self.holds = None;
    }

    fn call_address(&mut self, address: usize) {
        dynasm!(self.asm
            ; .arch x64
            ; mov rax, QWORD address as i64
            ; call rax
        );
        self.holds = None;
    }

    pub(crate) fn call(&mut self, f: Unary) {
        self.call_address(f as usize);
    }

    pub(crate) fn call_with(&mut self, f: Binary, x: Operand) {
        with!(self, movsd xmm1, x);
        self.call_address(f as usize);
    }

    pub(crate) fn call_int(&mut self, f: WithInt, n: i32) {
        dynasm!(self.asm ; .arch x64 ; mov edi, DWORD n);
        self.call_address(f as usize);
    }

    pub(crate) fn store(&mut self, r: u32) {
        let off = 8 * r as i32;
        dynasm!(self.asm ; .arch x64 ; movsd QWORD [rsp + off], xmm0);
        self.holds = Some(r);
    }

    pub(crate) fn output(&mut self, index: usize, x: Operand) {
        self.load(x);
        let off = 8 * index as i32;
        dynasm!(self.asm ; .arch x64 ; movsd QWORD [rbx + off], xmm0);
    }

    pub(crate) fn finish(mut self, vars: usize, outputs: usize) -> Result<Function, Error> {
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
        self.asm
            .commit()
            .map_err(|e| Error::Memory(io::Error::other(e.to_string())))?;
        let code = self
            .asm
            .finalize()
            .map_err(|_| Error::Memory(io::Error::other("the assembler's code is still in use")))?;
        let start = code.ptr(self.entry);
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
