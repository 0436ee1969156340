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
use panic_halt as _;

#[path = "../arm.rs"]
mod arm;
#[path = "../replay_counts_run.rs"]
mod replay_counts_run;
#[path = "../replay_io.rs"]
mod replay_io;

/// The recorded counts (see the module docs): 32-bit little-endian words.
static SEQUENCE: Aligned<[u8; SEQ_LEN]> =
    Aligned(*include_bytes!(concat!(env!("OUT_DIR"), "/counts.bin")));
const SEQ_LEN: usize = include_bytes!(concat!(env!("OUT_DIR"), "/counts.bin")).len();

#[repr(C, align(4))]
struct Aligned<T>(T);

#[entry]
fn main() -> ! {
    replay_counts_run::run(&SEQUENCE.0)
}
