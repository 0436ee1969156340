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

use cortex_m_rt::entry;
use deadzone_core::Measurement;
use panic_halt as _;

#[path = "../replay_io.rs"]
mod replay_io;
use replay_io::{exit, Out, Ticks};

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
    replay_io::word(&SEQUENCE.0, i)
}

fn real(i: usize) -> f32 {
    replay_io::real(&SEQUENCE.0, i)
}

#[entry]
fn main() -> ! {
    let mut out = Out::open();
    if word(0) != Some(MAGIC) || word(1) != Some(1) || word(3) != Some(RHO as u32) {
        out.fail(b"no recorded sequence in the image (build with DEADZONE_SEQUENCE=FILE)");
    }
    let steps = word(2).unwrap_or(0) as usize;
    if SEQ_LEN != 4 * (HEADER + steps * RECORD) {
        out.fail(b"the sequence's length does not match its header");
    }
    let replay_io::Recorded {
        ts,
        deadzone: dz,
        controller: mut ctl,
    } = replay_io::recorded::<RHO>(&SEQUENCE.0, &mut out);

    let mut cp = cortex_m::Peripherals::take().unwrap();
    let clock = Ticks::start(&mut cp.SYST);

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
        let t0 = clock.now();
        let result = ctl.step(core::hint::black_box(&m), ts);
        let t1 = clock.now();
        step_ticks += clock.between(t0, t1);
        match result {
            Ok(s) => {
                let dhat = ctl.dhat();
                out.hex_line(&[s.v, dz.apply(s.v), dhat[0], dhat[1]]);
            }
            Err(_) => out.push(b"error 1\n"),
        }
    }
    out.push(b"END\n");
    out.cycles(&clock, step_ticks, steps);
    out.flush();
    exit(true)
}
