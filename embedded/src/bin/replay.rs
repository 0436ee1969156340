//! The QEMU target test: the `f32` controller of `deadzone-core` (adaptive compensator,
//! deadzone, tracking law) on an emulated Cortex-M4F (`qemu-system-arm -M netduinoplus2`,
//! an STM32F405), driven by the input sequence recorded from the host simulation of `main`
//! (`flex_dzcomp`, embedded in the image with `include_bytes!`), printing `v`, `u = N(v)`
//! and `d̂` of every step over semihosting. The host judges the output
//! (`cargo run -p deadzone-ffi --example replay -- check`): bit for bit against its own `f32`
//! controller, within the single-precision bound against its `f64` simulation. The formats
//! are described in `crates/deadzone-ffi/tests/common/sequence.rs`.
//!
//! It also measures the instructions of one `Controller::step` with SysTick: run under
//! `-icount shift=0` (one instruction = 1 ns of virtual time), a block of 1000 `nop`s
//! calibrates the SysTick ticks per instruction, and the ticks around each step, less
//! those of an empty measurement, give the instructions per step.
#![no_std]
#![no_main]

use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};
use deadzone_core::{Controller, Deadzone, Measurement, Mode, WidthEstimator};
use panic_halt as _;

/// The recorded sequence (see the module docs): 32-bit little-endian words.
static SEQUENCE: Aligned<[u8; SEQ_LEN]> =
    Aligned(*include_bytes!(concat!(env!("OUT_DIR"), "/sequence.bin")));
const SEQ_LEN: usize = include_bytes!(concat!(env!("OUT_DIR"), "/sequence.bin")).len();

#[repr(C, align(4))]
struct Aligned<T>(T);

const MAGIC: u32 = 0x5153_5A44;
const RHO: usize = 4;
const HEADER: usize = 4 + 9 + 2 * RHO;
const RECORD: usize = 2 * RHO + 3;

fn word(i: usize) -> Option<u32> {
    let b = SEQUENCE.0.get(4 * i..4 * i + 4)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

fn real(i: usize) -> f32 {
    f32::from_bits(word(i).unwrap_or(0))
}

/// Lines are collected here and written to the host in blocks (one semihosting call each).
struct Out {
    buf: [u8; 4096],
    len: usize,
    host: hio::HostStream,
}

impl Out {
    fn push(&mut self, s: &[u8]) {
        if self.len + s.len() > self.buf.len() {
            self.flush();
        }
        self.buf[self.len..self.len + s.len()].copy_from_slice(s);
        self.len += s.len();
    }

    fn hex(&mut self, x: u32) {
        let mut b = [0u8; 8];
        for (i, c) in b.iter_mut().enumerate() {
            let n = (x >> (28 - 4 * i)) & 0xf;
            *c = if n < 10 {
                b'0' + n as u8
            } else {
                b'a' + n as u8 - 10
            };
        }
        self.push(&b);
    }

    fn dec(&mut self, mut x: u64) {
        let mut b = [0u8; 20];
        let mut i = b.len();
        loop {
            i -= 1;
            b[i] = b'0' + (x % 10) as u8;
            x /= 10;
            if x == 0 {
                break;
            }
        }
        self.push(&b[i..]);
    }

    fn flush(&mut self) {
        let _ = self.host.write_all(&self.buf[..self.len]);
        self.len = 0;
    }
}

/// SysTick ticks elapsed from `start` to `end` (a 24-bit down-counter).
fn elapsed(start: u32, end: u32) -> u32 {
    start.wrapping_sub(end) & 0x00ff_ffff
}

fn fail(out: &mut Out, why: &[u8]) -> ! {
    out.push(b"replay: ");
    out.push(why);
    out.push(b"\n");
    out.flush();
    exit(false)
}

#[entry]
fn main() -> ! {
    let Ok(host) = hio::hstdout() else {
        exit(false)
    };
    let mut out = Out {
        buf: [0; 4096],
        len: 0,
        host,
    };
    if word(0) != Some(MAGIC) || word(1) != Some(1) || word(3) != Some(RHO as u32) {
        fail(
            &mut out,
            b"no recorded sequence in the image (build with DEADZONE_SEQUENCE=FILE)",
        );
    }
    let steps = word(2).unwrap_or(0) as usize;
    if SEQ_LEN != 4 * (HEADER + steps * RECORD) {
        fail(&mut out, b"the sequence's length does not match its header");
    }
    let (ts, alpha_min) = (real(4), real(5));
    let gamma = [real(6), real(7)];
    let k_e = real(8);
    let dhat0 = [real(9), real(10)];
    let d = [real(11), real(12)];
    let f: [f32; RHO] = core::array::from_fn(|i| real(13 + i));
    let pb: [f32; RHO] = core::array::from_fn(|i| real(13 + RHO + i));
    let (Ok(est), Ok(dz)) = (WidthEstimator::new(gamma, k_e), Deadzone::new(d[0], d[1])) else {
        fail(&mut out, b"invalid parameters in the sequence");
    };
    let Ok(mut ctl) = Controller::<f32, RHO>::builder(f, pb)
        .mode(Mode::Adaptive(est))
        .dhat0(dhat0)
        .alpha_min(alpha_min)
        .build()
    else {
        fail(&mut out, b"invalid gains in the sequence");
    };

    let mut cp = cortex_m::Peripherals::take().unwrap();
    let syst: &mut SYST = &mut cp.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(0x00ff_ffff);
    syst.clear_current();
    syst.enable_counter();
    // Calibration: ticks of an empty measurement, and of 1000 `nop`s more.
    let t0 = SYST::get_current();
    let t1 = SYST::get_current();
    let empty = elapsed(t0, t1);
    let t0 = SYST::get_current();
    nops_1000();
    let t1 = SYST::get_current();
    let per_1000 = elapsed(t0, t1).saturating_sub(empty);

    out.push(b"DZOUT ");
    out.dec(steps as u64);
    out.push(b"\n");
    let mut step_ticks: u64 = 0;
    for k in 0..steps {
        let r = HEADER + k * RECORD;
        let m = Measurement {
            xi: core::array::from_fn(|i| real(r + i)),
            zm: core::array::from_fn(|i| real(r + RHO + i)),
            alpha: real(r + 2 * RHO),
            beta: real(r + 2 * RHO + 1),
            r_d: real(r + 2 * RHO + 2),
        };
        let t0 = SYST::get_current();
        let result = ctl.step(core::hint::black_box(&m), ts);
        let t1 = SYST::get_current();
        step_ticks += u64::from(elapsed(t0, t1).saturating_sub(empty));
        match result {
            Ok(s) => {
                let dhat = ctl.dhat();
                for (i, x) in [s.v, dz.apply(s.v), dhat[0], dhat[1]]
                    .into_iter()
                    .enumerate()
                {
                    if i > 0 {
                        out.push(b" ");
                    }
                    out.hex(x.to_bits());
                }
                out.push(b"\n");
            }
            Err(_) => out.push(b"error 1\n"),
        }
    }
    out.push(b"END\n");
    // SysTick ticks per step and per 1000 instructions: the host divides them.
    out.push(b"CYCLES ticks_per_1000_instructions ");
    out.dec(u64::from(per_1000));
    out.push(b" step_ticks_total ");
    out.dec(step_ticks);
    out.push(b" steps ");
    out.dec(steps as u64);
    out.push(b"\n");
    out.flush();
    exit(true)
}

/// 1000 `nop` instructions in a row.
#[inline(never)]
fn nops_1000() {
    // SAFETY: `nop` reads and writes nothing; only time passes.
    unsafe { core::arch::asm!(".rept 1000", "nop", ".endr", options(nomem, nostack)) };
}

/// Ends the QEMU run with the exit code 0 (`ok`) or 1.
fn exit(ok: bool) -> ! {
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    // Only on hardware without a debugger does this return.
    loop {
        cortex_m::asm::wfi();
    }
}
