//! The QEMU target test of the measured world: the firmware's estimator and controller on an
//! emulated Cortex-M4F (`qemu-system-arm -M netduinoplus2`), driven by the encoder counts of a
//! host simulation of the arm (`main`'s `flex_dzcomp` through two 16-bit encoders, the
//! difference estimator and one period of computation delay, embedded with
//! `include_bytes!`). Each step runs what the firmware example runs, from the same file
//! (`src/arm.rs`): the two counter registers → `x̂` (counts unwrapped, velocities by the
//! filtered difference) → `ξ`, `α`, `β` of `x̂` → `Controller::step` → the drive
//! (saturation and delay, as the simulated plant's), and prints `v`, the applied command,
//! `u = N(applied)`, `d̂` and the velocity estimates over semihosting. The host judges it
//! (`cargo run -p deadzone-ffi --example replay -- check-counts`): bit for bit against its
//! own `f32` path (the same `src/arm.rs`), within the single-precision bound against the
//! host's `f64` simulation. Format: `crates/deadzone-ffi/tests/common/counts.rs`.
//!
//! It counts the instructions of the estimate (`x̂` and `ξ`, `α`, `β`) and of the
//! controller's step with SysTick, as `replay` does for the step alone.
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use deadzone_core::{Controller, Deadzone, Drive, Measurement, Mode, WidthEstimator};
use panic_halt as _;

#[path = "../arm.rs"]
mod arm;
#[path = "../replay_io.rs"]
mod replay_io;
use replay_io::{exit, Out, Ticks};

/// The recorded counts (see the module docs): 32-bit little-endian words.
static SEQUENCE: Aligned<[u8; SEQ_LEN]> =
    Aligned(*include_bytes!(concat!(env!("OUT_DIR"), "/counts.bin")));
const SEQ_LEN: usize = include_bytes!(concat!(env!("OUT_DIR"), "/counts.bin")).len();

#[repr(C, align(4))]
struct Aligned<T>(T);

const MAGIC: u32 = 0x5153_5A44;
const VERSION: u32 = 2;
const RHO: usize = 4;
const HEADER: usize = 4 + 9 + 2 * RHO + 3;
const RECORD: usize = 1 + RHO + 1;

fn word(i: usize) -> Option<u32> {
    replay_io::word(&SEQUENCE.0, i)
}

fn real(i: usize) -> f32 {
    replay_io::real(&SEQUENCE.0, i)
}

#[entry]
fn main() -> ! {
    let mut out = Out::open();
    if word(0) != Some(MAGIC) || word(1) != Some(VERSION) || word(3) != Some(RHO as u32) {
        out.fail(b"no recorded counts in the image (build with DEADZONE_COUNTS=FILE)");
    }
    let steps = word(2).unwrap_or(0) as usize;
    if SEQ_LEN != 4 * (HEADER + steps * RECORD) {
        out.fail(b"the sequence's length does not match its header");
    }
    let (ts, alpha_min) = (real(4), real(5));
    let gamma = [real(6), real(7)];
    let k_e = real(8);
    let dhat0 = [real(9), real(10)];
    let d = [real(11), real(12)];
    let f: [f32; RHO] = core::array::from_fn(|i| real(13 + i));
    let pb: [f32; RHO] = core::array::from_fn(|i| real(13 + RHO + i));
    let omega_f = real(13 + 2 * RHO);
    let v_max = real(14 + 2 * RHO);
    let delay = word(15 + 2 * RHO).unwrap_or(u32::MAX) as usize;
    let v_max = if v_max > 0.0 { Some(v_max) } else { None };
    let (Ok(est), Ok(dz), Ok(mut drive), Ok(mut encoders)) = (
        WidthEstimator::new(gamma, k_e),
        Deadzone::new(d[0], d[1]),
        Drive::new(v_max, delay),
        arm::Encoders::new(omega_f, ts),
    ) else {
        out.fail(b"invalid parameters in the sequence");
    };
    let Ok(mut ctl) = Controller::<f32, RHO>::builder(f, pb)
        .mode(Mode::Adaptive(est))
        .dhat0(dhat0)
        .alpha_min(alpha_min)
        .build()
    else {
        out.fail(b"invalid gains in the sequence");
    };

    let mut cp = cortex_m::Peripherals::take().unwrap();
    let clock = Ticks::start(&mut cp.SYST);

    out.push(b"DZCOUNTS ");
    out.dec(steps as u64);
    out.push(b"\n");
    let (mut estimate_ticks, mut step_ticks) = (0u64, 0u64);
    for k in 0..steps {
        let r = HEADER + k * RECORD;
        let registers = word(r).unwrap_or(0);
        let (link, motor) = (registers as u16, (registers >> 16) as u16);
        let zm: [f32; RHO] = core::array::from_fn(|i| real(r + 1 + i));
        let r_d = real(r + 1 + RHO);
        let t0 = clock.now();
        let x = encoders.estimate(core::hint::black_box(link), core::hint::black_box(motor));
        let s = arm::measure(&x);
        let t1 = clock.now();
        let m = Measurement {
            xi: s.xi,
            zm,
            alpha: s.alpha,
            beta: s.beta,
            r_d,
        };
        let t2 = clock.now();
        let result = ctl.step(core::hint::black_box(&m), ts);
        let t3 = clock.now();
        estimate_ticks += clock.between(t0, t1);
        step_ticks += clock.between(t2, t3);
        // A refused step commands zero torque, as the firmware does.
        let v = result.map(|s| s.v).unwrap_or(0.0);
        let applied = drive.command(v);
        let dhat = ctl.dhat();
        out.hex_line(&[v, applied, dz.apply(applied), dhat[0], dhat[1], x[1], x[3]]);
    }
    out.push(b"END\n");
    out.cycles(&clock, step_ticks, steps);
    out.push(b"ESTIMATE ticks_total ");
    out.dec(estimate_ticks);
    out.push(b"\n");
    out.flush();
    exit(true)
}
