//! The recorded sequence of the target tests: that it is what the host simulation fed its
//! controller, that the C interface reproduces the host's `f32` controller on it bit for
//! bit, and that the check of a target's output fails when one bit differs.

mod common;

use common::counts;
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

/// The counts are what the simulation's encoders read: the host's `f64` map on them (the
/// difference estimator on `q c`, the arm's forms, the controller, the drive) gives the
/// trajectory's applied `v`, `u` and `d̂` in every bit, over the whole 72 s.
#[test]
fn the_counts_are_what_the_simulation_read() {
    let rec = counts::record();
    let t = &rec.trajectory;
    let n = t.len() - 1;
    let lines = rec.host_f64(n);
    for (k, l) in lines.iter().enumerate() {
        assert_eq!(l[1].to_bits(), t.v[k].to_bits(), "applied v at step {k}");
        assert_eq!(l[2].to_bits(), t.u[k].to_bits(), "u at step {k}");
        assert_eq!(
            [l[3].to_bits(), l[4].to_bits()],
            [t.dhat[0][k + 1].to_bits(), t.dhat[1][k + 1].to_bits()],
            "dhat at step {k}"
        );
        // One period of delay: what is applied now was computed a period ago.
        if k > 0 {
            assert_eq!(l[1], lines[k - 1][0].clamp(-rec.v_max, rec.v_max));
        }
    }
    // The saturation acts in the recorded steps, and the registers wrap nowhere (|x| < π).
    let steps = sequence::DEFAULT_STEPS;
    let peak = lines[..steps]
        .iter()
        .map(|l| l[0].abs())
        .fold(0.0, f64::max);
    let over = lines[..steps]
        .iter()
        .filter(|l| l[0].abs() > rec.v_max)
        .count();
    assert!(over > 0, "peak {peak}, over {over}");
    assert!(rec
        .counts
        .iter()
        .all(|c| c[0].abs() < 32_768 && c[1].abs() < 32_768));
}

/// The C interface's estimator and drive on the counts, with the arm's forms of
/// `embedded/src/arm.rs`, give the host's `f32` lines bit for bit.
#[test]
fn the_c_estimator_and_drive_reproduce_the_host_f32_path() {
    let rec = counts::record();
    let n = 5_000;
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
    let mut rates = [DzDifferenceF32::new(), DzDifferenceF32::new()];
    let mut drive = DzDriveF32::new();
    unsafe {
        assert_eq!(dz_f32_init(&mut h, &cfg), DzStatus::Ok);
        for r in &mut rates {
            assert_eq!(
                dz_f32_difference_init(r, rec.omega_f as f32, p.ts),
                DzStatus::Ok
            );
        }
        assert_eq!(
            dz_f32_drive_init(&mut drive, rec.v_max as f32, rec.delay as u32),
            DzStatus::Ok
        );
    }
    let expected = rec.host_f32(n);
    let q = counts::arm::QUANTUM;
    let mut enc = [counts::arm::Encoder::default(); 2];
    for (k, want) in expected.iter().enumerate() {
        let w = rec.registers(k);
        let c = [
            enc[0].read(w as u16) as f32,
            enc[1].read((w >> 16) as u16) as f32,
        ];
        let mut v = [0.0f32; 2];
        for i in 0..2 {
            assert_eq!(
                unsafe { dz_f32_difference_update(&mut rates[i], c[i], &mut v[i]) },
                DzStatus::Ok
            );
        }
        let x = [q * c[0], q * v[0], q * c[1], q * v[1]];
        let s = counts::arm::measure(&x);
        let (zm, r_d) = rec.reference[k];
        let mut dm = DzMeasurementF32 {
            xi: [0.0; 6],
            zm: [0.0; 6],
            alpha: s.alpha,
            beta: s.beta,
            r_d: r_d as f32,
        };
        dm.xi[..4].copy_from_slice(&s.xi);
        dm.zm[..4].copy_from_slice(&zm.map(|z| z as f32));
        let mut out = DzStepF32::default();
        assert_eq!(
            unsafe { dz_f32_step(&mut h, &dm, p.ts, &mut out) },
            DzStatus::Ok
        );
        let (mut applied, mut u, mut d) = (0.0f32, 0.0f32, [0.0f32; 2]);
        unsafe {
            assert_eq!(
                dz_f32_drive_command(&mut drive, out.v, &mut applied),
                DzStatus::Ok
            );
            assert_eq!(
                dz_f32_deadzone(p.d[0], p.d[1], applied, &mut u),
                DzStatus::Ok
            );
            assert_eq!(dz_f32_dhat(&mut h, d.as_mut_ptr()), DzStatus::Ok);
        }
        let got = [out.v, applied, u, d[0], d[1], x[1], x[3]];
        assert_eq!(got.map(f32::to_bits), want.map(f32::to_bits), "step {k}");
    }
}

/// The judge of counts passes the host's own lines, follows `f64` within the bound, and fails
/// on one flipped bit or a truncated output.
#[test]
fn the_counts_check_passes_the_host_and_fails_on_one_bit() {
    let rec = counts::record();
    let n = sequence::DEFAULT_STEPS;
    let good = counts::expected_text(&rec, n);
    let mut lines = counts::parse(&good).unwrap();
    let v = counts::judge(&rec, &lines);
    assert!(v.passed(), "{v:?}");
    lines[777][5] = f32::from_bits(lines[777][5].to_bits() ^ 1);
    let v = counts::judge(&rec, &lines);
    assert!(!v.passed() && v.mismatch_count == 1, "{v:?}");
    assert!(counts::parse(&good.replace("END\n", ""))
        .unwrap_err()
        .contains("stopped early"));
    let bytes = rec.to_bytes(10);
    assert_eq!(bytes.len(), 4 * (counts::HEADER + 10 * counts::RECORD));
}

/// The arm's `f32` closed forms of the firmware (`embedded/src/arm.rs`) are the engine's
/// `ξ`, `α`, `β` (automatic differentiation of the arm's model) within single precision, at
/// states over the working region; a sign error in any term fails it.
#[test]
fn the_firmware_forms_follow_the_engine() {
    use deadzone::normal_form::Engine;
    use deadzone::plant::{ArmParams, FlexArm, Linearization};
    let arm = FlexArm::new(ArmParams::paper(0.0)).unwrap();
    let engine = Engine::<_, 4, 4>::new(arm);
    let mut worst = 0.0f64;
    for i in 0..400 {
        // A Halton-like spread over |x1|, |x3| < 1.5 rad, |x2|, |x4| < 5 rad/s.
        let u = |p: f64| ((i as f64 + 1.0) * p).fract() * 2.0 - 1.0;
        let x = [
            1.5 * u(0.618_034),
            5.0 * u(0.414_214),
            1.5 * u(0.732_051),
            5.0 * u(0.236_068),
        ];
        let nf = engine.normal_form(&x);
        let s = counts::arm::measure(&x.map(|v| v as f32));
        let pairs = [
            (nf.xi[0], s.xi[0]),
            (nf.xi[1], s.xi[1]),
            (nf.xi[2], s.xi[2]),
            (nf.xi[3], s.xi[3]),
            (nf.alpha, s.alpha),
            (nf.beta, s.beta),
        ];
        for (a, b) in pairs {
            let d = (a - b as f64).abs() / (1.0 + a.abs());
            worst = worst.max(d);
            assert!(d < 1e-5, "at {x:?}: engine {a}, firmware {b}");
        }
    }
    assert!(worst > 0.0);
}

/// The counter unwraps across the register's wrap in both directions.
#[test]
fn the_encoder_counter_unwraps() {
    let mut e = counts::arm::Encoder::default();
    assert_eq!(e.read(65_530), -6);
    assert_eq!(e.read(3), 3);
    assert_eq!(e.read(32_770), 32_770);
    assert_eq!(e.read(1), 65_537);
    assert_eq!(e.read(65_535), 65_535);
}
