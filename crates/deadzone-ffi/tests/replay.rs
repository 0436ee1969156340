//! The recorded sequence of the target tests: that it is what the host simulation fed its
//! controller, that the C interface reproduces the host's `f32` controller on it bit for
//! bit, and that the check of a target's output fails when one bit differs.

mod common;

use common::sequence::{self, Line};
use deadzone_core::{Controller, Mode, WidthEstimator};
use deadzone_ffi::*;

/// The reconstructed measurements are those of the simulation: the host's `f64` controller
/// on them gives the trajectory's `v` and `d̂` in every bit, over the whole 72 s.
#[test]
fn the_sequence_is_what_the_simulation_fed_its_controller() {
    let rec = sequence::record();
    let s = &rec.spec;
    let est = WidthEstimator::new([s.design.gamma; 2], s.design.k_e).unwrap();
    let mut ctl = Controller::<f64, 4>::builder(
        s.design.f.clone().try_into().unwrap(),
        s.design.pb.clone().try_into().unwrap(),
    )
    .mode(Mode::Adaptive(est))
    .dhat0(s.dhat0())
    .alpha_min(s.design.alpha_min)
    .build()
    .unwrap();
    let t = &rec.trajectory;
    assert_eq!(rec.measurements.len(), 72_001);
    for (k, m) in rec.measurements.iter().enumerate() {
        let step = ctl.step(m, s.experiment.ts).unwrap();
        assert_eq!(step.v.to_bits(), t.v[k].to_bits(), "v at step {k}");
        assert_eq!(
            step.dhat.map(f64::to_bits),
            [t.dhat[0][k].to_bits(), t.dhat[1][k].to_bits()],
            "dhat at step {k}"
        );
        assert_eq!(m.zm[0].to_bits(), t.zm1[k].to_bits(), "zm1 at step {k}");
    }
    // Both rules adapt within the default sequence.
    let d = sequence::host_f64(&rec, sequence::DEFAULT_STEPS - 1).dhat;
    assert!(d[0] > 0.1 && d[1] > 0.1, "{d:?}");
}

/// The C interface (called from Rust here, from C in `.ci/run`) computes what
/// `deadzone-core` computes, and its output passes the check that `.ci/run` applies.
#[test]
fn the_c_interface_reproduces_the_host_f32_controller_bit_for_bit() {
    let rec = sequence::record();
    let n = sequence::DEFAULT_STEPS;
    let p = rec.params();
    let mut cfg = dz_f32_default_config();
    cfg.rho = 4;
    cfg.f[..4].copy_from_slice(&p.f);
    cfg.pb[..4].copy_from_slice(&p.pb);
    cfg.mode = DzMode::Adaptive;
    cfg.gamma = p.gamma;
    cfg.k_e = p.k_e;
    cfg.dhat0 = p.dhat0;
    cfg.alpha_min = p.alpha_min;
    let mut h = DzControllerF32::new();
    assert_eq!(unsafe { dz_f32_init(&mut h, &cfg) }, DzStatus::Ok);
    let mut text = format!("DZOUT {n}\n");
    for m in rec.measurements_f32(n) {
        let mut dm = DzMeasurementF32 {
            xi: [0.0; 6],
            zm: [0.0; 6],
            alpha: m.alpha,
            beta: m.beta,
            r_d: m.r_d,
        };
        dm.xi[..4].copy_from_slice(&m.xi);
        dm.zm[..4].copy_from_slice(&m.zm);
        let mut out = DzStepF32::default();
        let (mut u, mut d) = (0.0f32, [0.0f32; 2]);
        assert_eq!(
            unsafe { dz_f32_step(&mut h, &dm, p.ts, &mut out) },
            DzStatus::Ok
        );
        assert_eq!(
            unsafe { dz_f32_deadzone(p.d[0], p.d[1], out.v, &mut u) },
            DzStatus::Ok
        );
        assert_eq!(unsafe { dz_f32_dhat(&mut h, d.as_mut_ptr()) }, DzStatus::Ok);
        text.push_str(&format!(
            "{:08x} {:08x} {:08x} {:08x}\n",
            out.v.to_bits(),
            u.to_bits(),
            d[0].to_bits(),
            d[1].to_bits()
        ));
    }
    text.push_str("END\n");
    assert_eq!(text, sequence::expected_text(&rec, n));
    let verdict = sequence::judge(&rec, &sequence::parse(&text).unwrap());
    assert!(verdict.passed(), "{verdict:?}");
    // f32 against f64: measured 9.9e-6 at most (u, step 18 814); the bound is 1e-4.
    assert!(
        verdict.worst_f64.iter().all(|(d, _)| *d < 1e-5),
        "{:?}",
        verdict.worst_f64
    );
}

/// The check is not vacuous: one flipped bit, a missing step, a missing END each fail.
#[test]
fn the_check_fails_on_one_differing_bit_or_a_truncated_output() {
    let rec = sequence::record();
    let n = 2_000;
    let good = sequence::expected_text(&rec, n);
    let mut lines = sequence::parse(&good).unwrap();
    assert!(sequence::judge(&rec, &lines).passed());
    if let Line::Step(o) = &mut lines[1234] {
        o.dhat[1] = f32::from_bits(o.dhat[1].to_bits() ^ 1);
    }
    let v = sequence::judge(&rec, &lines);
    assert!(!v.passed() && v.mismatch_count == 1, "{v:?}");
    assert!(
        v.mismatches[0].starts_with("step 1234:"),
        "{:?}",
        v.mismatches
    );
    let truncated = good.replace("END\n", "");
    assert!(sequence::parse(&truncated)
        .unwrap_err()
        .contains("stopped early"));
    let missing_one = {
        let mut v: Vec<&str> = good.lines().collect();
        v.remove(10);
        v.join("\n")
    };
    assert!(sequence::parse(&missing_one)
        .unwrap_err()
        .contains("declared"));
    assert!(sequence::parse("hello\n").unwrap_err().contains("DZOUT"));
}

/// `sequence.bin` holds the header, the parameters and the `f32` measurements in order.
#[test]
fn the_sequence_file_layout() {
    let rec = sequence::record();
    let bytes = rec.to_bytes(100);
    let word = |i: usize| u32::from_le_bytes(bytes[4 * i..4 * i + 4].try_into().unwrap());
    assert_eq!(
        [word(0), word(1), word(2), word(3)],
        [sequence::MAGIC, 1, 100, 4]
    );
    assert_eq!(bytes.len(), 4 * (13 + 8 + 100 * 11));
    let m = rec.measurements_f32(100);
    let rec99 = 13 + 8 + 99 * 11;
    assert_eq!(f32::from_bits(word(rec99)), m[99].xi[0]);
    assert_eq!(f32::from_bits(word(rec99 + 10)), m[99].r_d);
    assert_eq!(f32::from_bits(word(4)), 1e-3);
}
