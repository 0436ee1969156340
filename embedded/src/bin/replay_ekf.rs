//! The QEMU target test of the Kalman filter in the firmware: `replay_counts`'s test (its
//! period is `src/replay_counts_run.rs`) with the estimator of `[estimator] kind = "ekf"`,
//! `arm::Ekf` (`src/arm.rs`), on the encoder counts of a host simulation of the same run
//! with that estimator (`counts_ekf.bin`, version 3 of the format of
//! `crates/deadzone-ffi/tests/common/counts.rs`). The host judges it (`cargo run -p
//! deadzone-ffi --example replay -- check-counts-ekf`): bit for bit against its own `f32`
//! path (the same `src/arm.rs`), within a stated bound against the host's `f64` simulation.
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
    Aligned(*include_bytes!(concat!(env!("OUT_DIR"), "/counts_ekf.bin")));
const SEQ_LEN: usize = include_bytes!(concat!(env!("OUT_DIR"), "/counts_ekf.bin")).len();

#[repr(C, align(4))]
struct Aligned<T>(T);

#[entry]
fn main() -> ! {
    replay_counts_run::run(&SEQUENCE.0)
}
