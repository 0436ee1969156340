//! The machine code of the steps ([`Code`]), assembled by dynasm-rs: where each register's
//! value is (an `xmm` register or the frame), the instructions of each step, the prologue
//! and the epilogue, the constants after the code, and the bytes made executable.

// dynasm's expansion of a dynamic register `Rx(n)` converts `n` with `.into()`, to `u8`.
#![allow(clippy::useless_conversion)]

use std::collections::BTreeMap;
use std::io;

use dynasmrt::mmap::MutableBuffer;
use dynasmrt::x64::X64Relocation;
use dynasmrt::{dynasm, DynamicLabel, DynasmApi, DynasmLabelApi, VecAssembler};

use super::function::{Entry, Function};
use super::step::Step;
use crate::{Arith, Error, Operand};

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

/// The code being assembled, and where each register's value is.
pub(super) struct Code {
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
    pub(super) fn new(registers: usize) -> Self {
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
    pub(super) fn prologue(&mut self, vars: usize) {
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

    pub(super) fn step(&mut self, step: Step, live: &[u32]) {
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
    pub(super) fn output_pair(&mut self, k: usize, x: Operand, y: Operand) {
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

    pub(super) fn finish(mut self, vars: usize, outputs: usize) -> Result<Function, Error> {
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
