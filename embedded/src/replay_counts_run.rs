//! The period of `src/bin/replay_counts.rs` (the difference estimator, `counts.bin`) and
//! `src/bin/replay_ekf.rs` (the Kalman filter, `counts_ekf.bin`): a recorded sequence of
//! encoder counts (`crates/deadzone-ffi/tests/common/counts.rs`: version 2 for the difference
//! estimator, version 3 with the Kalman filter's settings) replayed through the estimator of
//! `src/arm.rs`, `arm::measure`, `Controller::step` and the drive, each step's outputs printed
//! over semihosting, the instructions of the estimate and of the step counted by SysTick.

use deadzone_core::{Drive, Measurement};

use crate::arm;
use crate::replay_io::{self, exit, Out, Ticks};

const MAGIC: u32 = 0x5153_5A44;
const RHO: usize = 4;
/// Words of the header of version 2, of the Kalman filter's settings after it in version 3
/// (`p0_sd[4]`, `input_sd`, `disturbance_sd`, `substeps`), and of a record.
const HEADER: usize = 4 + 9 + 2 * RHO + 3;
const EKF_WORDS: usize = 7;
const RECORD: usize = 1 + RHO + 1;

/// Replays `seq` and exits (0 when it ran to the end).
pub fn run(seq: &[u8]) -> ! {
    let word = |i: usize| replay_io::word(seq, i);
    let real = |i: usize| replay_io::real(seq, i);
    let mut out = Out::open();
    let version = word(1).unwrap_or(0);
    if word(0) != Some(MAGIC) || !(version == 2 || version == 3) || word(3) != Some(RHO as u32) {
        out.fail(b"no recorded counts in the image (build with DEADZONE_COUNTS=FILE)");
    }
    let header = if version == 3 {
        HEADER + EKF_WORDS
    } else {
        HEADER
    };
    let steps = word(2).unwrap_or(0) as usize;
    if seq.len() != 4 * (header + steps * RECORD) {
        out.fail(b"the sequence's length does not match its header");
    }
    let replay_io::Recorded {
        ts,
        deadzone: dz,
        controller: mut ctl,
    } = replay_io::recorded::<RHO>(seq, &mut out);
    let omega_f = real(13 + 2 * RHO);
    let v_max = real(14 + 2 * RHO);
    let delay = word(15 + 2 * RHO).unwrap_or(u32::MAX) as usize;
    let v_max = if v_max > 0.0 { Some(v_max) } else { None };
    let estimator = if version == 3 {
        arm::Ekf::new(&arm::EkfSettings {
            p0_sd: core::array::from_fn(|i| real(HEADER + i)),
            input_sd: real(HEADER + 4),
            disturbance_sd: real(HEADER + 5),
            ts,
            substeps: word(HEADER + 6).unwrap_or(0),
        })
        .map(arm::Estimator::Kalman)
    } else {
        arm::Encoders::new(omega_f, ts).map(arm::Estimator::Difference)
    };
    let (Ok(mut drive), Ok(mut estimator)) = (Drive::new(v_max, delay), estimator) else {
        out.fail(b"invalid parameters in the sequence");
    };

    let mut cp = cortex_m::Peripherals::take().unwrap();
    let clock = Ticks::start(&mut cp.SYST);

    out.push(b"DZCOUNTS ");
    out.dec(steps as u64);
    out.push(b"\n");
    let (mut estimate_ticks, mut step_ticks) = (0u64, 0u64);
    let mut believed = 0.0;
    for k in 0..steps {
        let r = header + k * RECORD;
        let registers = word(r).unwrap_or(0);
        let (link, motor) = (registers as u16, (registers >> 16) as u16);
        let zm: [f32; RHO] = core::array::from_fn(|i| real(r + 1 + i));
        let r_d = real(r + 1 + RHO);
        let t0 = clock.now();
        let x = estimator.estimate(
            core::hint::black_box(link),
            core::hint::black_box(motor),
            core::hint::black_box(believed),
        );
        let s = x.as_ref().map(arm::measure).map_err(|_| ());
        let t1 = clock.now();
        estimate_ticks += clock.between(t0, t1);
        // A refused estimate or step commands zero torque, as the firmware does.
        let (v, x) = match (x, s) {
            (Ok(x), Ok(s)) => {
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
                step_ticks += clock.between(t2, t3);
                (result.map(|s| s.v).unwrap_or(0.0), x)
            }
            _ => (0.0, [f32::NAN; 4]),
        };
        let applied = drive.command(v);
        let dhat = ctl.dhat();
        believed = arm::believed(applied, dhat);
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
