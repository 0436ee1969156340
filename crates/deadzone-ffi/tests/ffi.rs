//! The C interface's contract, called from Rust: refusals with their codes, an unchanged
//! controller after a refused step, messages that name the signal, and the same bits as
//! `deadzone-core` in `f32` and `f64` for every relative degree.

use deadzone_core::{Controller, Measurement, Mode, WidthEstimator};
use deadzone_ffi::*;
use std::ffi::CStr;

fn config32(rho: u32) -> DzConfigF32 {
    let mut c = dz_f32_default_config();
    c.rho = rho;
    for i in 0..rho as usize {
        c.f[i] = 1.0 + i as f32;
        c.pb[i] = 0.5 + i as f32;
    }
    c.mode = DzMode::Adaptive;
    c.gamma = [2.0, 3.0];
    c.k_e = 0.1;
    c.dhat0 = [0.05, 0.02];
    c
}

fn meas32(k: usize) -> DzMeasurementF32 {
    let t = k as f32 * 1e-2;
    let mut m = DzMeasurementF32 {
        xi: [0.0; 6],
        zm: [0.0; 6],
        alpha: 1.5 + t.cos(),
        beta: 0.3 * t.sin(),
        r_d: 2.0 * (3.0 * t).sin(),
    };
    for i in 0..6 {
        m.xi[i] = 0.1 * (t + i as f32).sin();
        m.zm[i] = 0.1 * (1.1 * t + i as f32).sin();
    }
    m
}

#[test]
fn refusals_have_their_codes() {
    let cfg = config32(3);
    let mut h = DzControllerF32::new();
    let m = meas32(0);
    let mut out = DzStepF32::default();
    unsafe {
        assert_eq!(
            dz_f32_step(&mut h, &m, 1e-3, &mut out),
            DzStatus::NotInitialized
        );
        assert_eq!(
            dz_f32_init(std::ptr::null_mut(), &cfg),
            DzStatus::NullPointer
        );
        assert_eq!(dz_f32_init(&mut h, std::ptr::null()), DzStatus::NullPointer);
        for rho in [0, 7, u32::MAX] {
            assert_eq!(
                dz_f32_init(&mut h, &config32(rho.min(6)).clone_with_rho(rho)),
                DzStatus::InvalidRho
            );
        }
        // A mode value that is no DzMode, as C can pass it.
        // (Built as bytes: a Rust value of DzConfigF32 with mode 7 would be invalid.)
        let mut raw = std::mem::MaybeUninit::<DzConfigF32>::new(cfg);
        raw.as_mut_ptr()
            .cast::<u8>()
            .add(std::mem::offset_of!(DzConfigF32, mode))
            .cast::<u32>()
            .write(7);
        assert_eq!(dz_f32_init(&mut h, raw.as_ptr()), DzStatus::InvalidMode);
        let mut bad = cfg;
        bad.k_e = -1.0;
        assert_eq!(dz_f32_init(&mut h, &bad), DzStatus::InvalidParameter);
        // A failed init leaves the handle unusable.
        assert_eq!(
            dz_f32_step(&mut h, &m, 1e-3, &mut out),
            DzStatus::NotInitialized
        );
        assert_eq!(dz_f32_init(&mut h, &cfg), DzStatus::Ok);
        assert_eq!(
            dz_f32_step(&mut h, std::ptr::null(), 1e-3, &mut out),
            DzStatus::NullPointer
        );
        assert_eq!(
            dz_f32_step(&mut h, &m, 0.0, &mut out),
            DzStatus::InvalidParameter
        );
        // Misaligned: one byte into an aligned buffer.
        let mut bytes = [0u64; 8];
        let odd = (bytes.as_mut_ptr() as *mut u8).add(1).cast::<DzStepF32>();
        assert_eq!(dz_f32_step(&mut h, &m, 1e-3, odd), DzStatus::Misaligned);
        // An f32 handle is not an f64 one.
        let mut m64 = DzMeasurementF64 {
            xi: [0.0; 6],
            zm: [0.0; 6],
            alpha: 1.0,
            beta: 0.0,
            r_d: 0.0,
        };
        m64.xi[0] = 0.1;
        assert_eq!(
            dz_f64_step(
                (&mut h as *mut DzControllerF32).cast(),
                &m64,
                1e-3,
                std::ptr::null_mut()
            ),
            DzStatus::NotInitialized
        );
        // A null `out` is allowed: the step is taken.
        assert_eq!(
            dz_f32_step(&mut h, &m, 1e-3, std::ptr::null_mut()),
            DzStatus::Ok
        );
        let mut u = 0.0f32;
        assert_eq!(
            dz_f32_deadzone(-0.1, 0.2, 1.0, &mut u),
            DzStatus::InvalidParameter
        );
        assert_eq!(
            dz_f32_deadzone(0.1, 0.2, 1.0, std::ptr::null_mut()),
            DzStatus::NullPointer
        );
        assert_eq!(dz_f32_deadzone(0.1, 0.2, 1.0, &mut u), DzStatus::Ok);
        assert_eq!(u, 0.9);
    }
}

trait WithRho {
    fn clone_with_rho(&self, rho: u32) -> Self;
}
impl WithRho for DzConfigF32 {
    fn clone_with_rho(&self, rho: u32) -> Self {
        DzConfigF32 { rho, ..*self }
    }
}

#[test]
fn a_refused_step_changes_nothing_and_is_named() {
    let mut h = DzControllerF32::new();
    unsafe {
        assert_eq!(dz_f32_init(&mut h, &config32(4)), DzStatus::Ok);
        for k in 0..10 {
            assert_eq!(
                dz_f32_step(&mut h, &meas32(k), 1e-3, std::ptr::null_mut()),
                DzStatus::Ok
            );
        }
        let before = h.opaque;
        let mut m = meas32(10);
        m.xi[2] = f32::NAN;
        assert_eq!(
            dz_f32_step(&mut h, &m, 1e-3, std::ptr::null_mut()),
            DzStatus::NonFinite
        );
        let mut buf = [0 as core::ffi::c_char; 64];
        assert_eq!(
            dz_f32_last_error(&mut h, buf.as_mut_ptr(), buf.len()),
            DzStatus::Ok
        );
        let msg = CStr::from_ptr(buf.as_ptr()).to_str().unwrap();
        assert_eq!(msg, "xi[2] is not finite (got NaN)");
        // Everything but the remembered error is as before: d̂ in every bit.
        let mut d = [0.0f32; 2];
        let mut h2 = DzControllerF32 { opaque: before };
        let mut d2 = [0.0f32; 2];
        assert_eq!(dz_f32_dhat(&mut h, d.as_mut_ptr()), DzStatus::Ok);
        assert_eq!(dz_f32_dhat(&mut h2, d2.as_mut_ptr()), DzStatus::Ok);
        assert_eq!(d.map(f32::to_bits), d2.map(f32::to_bits));
        let (mut a, mut b) = (DzStepF32::default(), DzStepF32::default());
        assert_eq!(dz_f32_step(&mut h, &meas32(11), 1e-3, &mut a), DzStatus::Ok);
        assert_eq!(
            dz_f32_step(&mut h2, &meas32(11), 1e-3, &mut b),
            DzStatus::Ok
        );
        assert_eq!(a, b);
        // A short buffer keeps the start and says so.
        let mut m = meas32(12);
        m.alpha = 0.0;
        assert_eq!(
            dz_f32_step(&mut h, &m, 1e-3, std::ptr::null_mut()),
            DzStatus::SingularAlpha
        );
        let mut small = [0 as core::ffi::c_char; 6];
        assert_eq!(
            dz_f32_last_error(&mut h, small.as_mut_ptr(), small.len()),
            DzStatus::Truncated
        );
        assert_eq!(CStr::from_ptr(small.as_ptr()).to_str().unwrap(), "alpha");
        assert_eq!(
            dz_f32_set_dhat(&mut h, f32::INFINITY, 0.0),
            DzStatus::InvalidParameter
        );
        assert_eq!(dz_f32_set_dhat(&mut h, 0.25, 0.5), DzStatus::Ok);
        assert_eq!(dz_f32_dhat(&mut h, d.as_mut_ptr()), DzStatus::Ok);
        assert_eq!(d, [0.25, 0.5]);
        assert_eq!(
            CStr::from_ptr(dz_status_str(DzStatus::NonFinite as i32))
                .to_str()
                .unwrap(),
            "a measurement is not finite"
        );
    }
}

/// Every relative degree, both scalars: the interface's steps are `deadzone-core`'s.
#[test]
fn every_rho_and_scalar_is_the_core_bit_for_bit() {
    macro_rules! check {
        ($r:literal) => {{
            let c32 = config32($r);
            let mut h = DzControllerF32::new();
            let mut h64 = DzControllerF64::new();
            let mut c64 = dz_f64_default_config();
            c64.rho = $r;
            for i in 0..$r {
                c64.f[i] = c32.f[i] as f64;
                c64.pb[i] = c32.pb[i] as f64;
            }
            c64.mode = DzMode::Adaptive;
            c64.gamma = [2.0, 3.0];
            c64.k_e = 0.1;
            c64.dhat0 = [0.05, 0.02];
            c64.use_bounds = 1;
            c64.d_max = [0.3, 0.3];
            let mut core32 = Controller::<f32, $r>::builder(
                core::array::from_fn(|i| c32.f[i]),
                core::array::from_fn(|i| c32.pb[i]),
            )
            .mode(Mode::Adaptive(
                WidthEstimator::new([2.0, 3.0], 0.1).unwrap(),
            ))
            .dhat0([0.05, 0.02])
            .build()
            .unwrap();
            let mut core64 = Controller::<f64, $r>::builder(
                core::array::from_fn(|i| c64.f[i]),
                core::array::from_fn(|i| c64.pb[i]),
            )
            .mode(Mode::Adaptive(
                WidthEstimator::new([2.0, 3.0], 0.1)
                    .unwrap()
                    .with_bounds([0.3, 0.3])
                    .unwrap(),
            ))
            .dhat0([0.05, 0.02])
            .build()
            .unwrap();
            unsafe {
                assert_eq!(dz_f32_init(&mut h, &c32), DzStatus::Ok);
                assert_eq!(dz_f64_init(&mut h64, &c64), DzStatus::Ok);
            }
            for k in 0..500 {
                let m = meas32(k);
                let mut s = DzStepF32::default();
                assert_eq!(
                    unsafe { dz_f32_step(&mut h, &m, 1e-2, &mut s) },
                    DzStatus::Ok
                );
                let want = core32
                    .step(
                        &Measurement {
                            xi: core::array::from_fn(|i| m.xi[i]),
                            zm: core::array::from_fn(|i| m.zm[i]),
                            alpha: m.alpha,
                            beta: m.beta,
                            r_d: m.r_d,
                        },
                        1e-2,
                    )
                    .unwrap();
                assert_eq!(
                    (s.v.to_bits(), s.w.to_bits(), s.sigma.to_bits()),
                    (want.v.to_bits(), want.w.to_bits(), want.sigma.to_bits())
                );
                assert_eq!(s.dhat.map(f32::to_bits), want.dhat.map(f32::to_bits));
                let mut m64 = DzMeasurementF64 {
                    xi: [0.0; 6],
                    zm: [0.0; 6],
                    alpha: m.alpha as f64,
                    beta: m.beta as f64,
                    r_d: m.r_d as f64,
                };
                for i in 0..6 {
                    m64.xi[i] = m.xi[i] as f64;
                    m64.zm[i] = m.zm[i] as f64;
                }
                let mut s64 = DzStepF64::default();
                assert_eq!(
                    unsafe { dz_f64_step(&mut h64, &m64, 1e-2, &mut s64) },
                    DzStatus::Ok
                );
                let want64 = core64
                    .step(
                        &Measurement {
                            xi: core::array::from_fn(|i| m64.xi[i]),
                            zm: core::array::from_fn(|i| m64.zm[i]),
                            alpha: m64.alpha,
                            beta: m64.beta,
                            r_d: m64.r_d,
                        },
                        1e-2,
                    )
                    .unwrap();
                assert_eq!(s64.v.to_bits(), want64.v.to_bits());
                assert_eq!(s64.dhat.map(f64::to_bits), want64.dhat.map(f64::to_bits));
            }
            assert_ne!(
                core32.dhat(),
                [0.05, 0.02],
                "rho {}: the estimates moved",
                $r
            );
        }};
    }
    check!(1);
    check!(2);
    check!(3);
    check!(4);
    check!(5);
    check!(6);
}

/// The last error of a handle: an init that fails names its field (the handle then refuses
/// every call but `last_error`), a call that succeeds clears it, and the widths are checked
/// as widths (issue 31: negative ones and ones beyond the bounds were accepted).
#[test]
fn a_failed_init_is_named_and_a_success_clears_the_last_error() {
    let message = |h: &mut DzControllerF64| {
        let mut buf = [0 as core::ffi::c_char; 128];
        let s = unsafe { dz_f64_last_error(h, buf.as_mut_ptr(), buf.len()) };
        assert_eq!(s, DzStatus::Ok);
        unsafe { CStr::from_ptr(buf.as_ptr()) }
            .to_str()
            .unwrap()
            .to_string()
    };
    let mut c = dz_f64_default_config();
    c.rho = 2;
    c.f[..2].copy_from_slice(&[25.0, 10.0]);
    c.pb[..2].copy_from_slice(&[0.1, 0.2]);
    c.mode = DzMode::Adaptive;
    c.gamma = [1.0, 1.0];
    c.k_e = -1.0;
    let mut h = DzControllerF64::new();
    unsafe {
        assert_eq!(dz_f64_init(&mut h, &c), DzStatus::InvalidParameter);
        assert!(message(&mut h).contains("k_e"), "{}", message(&mut h));
        let mut d = [0.0; 2];
        assert_eq!(
            dz_f64_dhat(&mut h, d.as_mut_ptr()),
            DzStatus::NotInitialized
        );
        // Gains left at 0 (rho = 4 with two of them given).
        c.k_e = 0.1;
        c.rho = 4;
        assert_eq!(dz_f64_init(&mut h, &c), DzStatus::InvalidParameter);
        assert!(message(&mut h).starts_with("F "), "{}", message(&mut h));
        c.rho = 2;
        c.dhat0 = [-0.1, 0.0];
        assert_eq!(dz_f64_init(&mut h, &c), DzStatus::InvalidParameter);
        assert!(message(&mut h).starts_with("dhat0 "), "{}", message(&mut h));
        c.dhat0 = [0.5, 0.0];
        c.use_bounds = 1;
        c.d_max = [0.4, 0.4];
        assert_eq!(dz_f64_init(&mut h, &c), DzStatus::InvalidParameter);
        c.dhat0 = [0.1, 0.1];
        assert_eq!(dz_f64_init(&mut h, &c), DzStatus::Ok);
        assert_eq!(message(&mut h), "");
        assert_eq!(
            dz_f64_set_dhat(&mut h, -5.0, -5.0),
            DzStatus::InvalidParameter
        );
        assert!(message(&mut h).starts_with("dhat "), "{}", message(&mut h));
        assert_eq!(
            dz_f64_set_dhat(&mut h, 0.5, 0.1),
            DzStatus::InvalidParameter
        );
        assert_eq!(dz_f64_set_dhat(&mut h, 0.3, 0.1), DzStatus::Ok);
        assert_eq!(message(&mut h), "", "a success clears the last error");
        assert_eq!(dz_f64_dhat(&mut h, d.as_mut_ptr()), DzStatus::Ok);
        assert_eq!(d, [0.3, 0.1]);
    }
}
