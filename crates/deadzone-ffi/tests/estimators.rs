//! The C interface of the estimators and the drive, called from Rust: the same bits as
//! `deadzone-core` in `f32` and `f64`, refusals with their codes and messages that name the
//! field, and an object unchanged after a refused call.

use deadzone_core::estimator::{Difference, Kalman};
use deadzone_core::Drive;
use deadzone_ffi::*;
use std::ffi::CStr;
use std::ptr::{null, null_mut};

fn message(f: impl FnOnce(*mut core::ffi::c_char, usize) -> DzStatus) -> String {
    let mut buf = [0 as core::ffi::c_char; 96];
    assert_eq!(f(buf.as_mut_ptr(), buf.len()), DzStatus::Ok);
    unsafe { CStr::from_ptr(buf.as_ptr()) }
        .to_str()
        .unwrap()
        .to_owned()
}

#[test]
fn difference_is_the_core_estimator_in_both_precisions() {
    let samples: Vec<f64> = (0..200).map(|k| (k as f64 * 0.05).sin() * 0.3).collect();
    let (mut h32, mut h64) = (DzDifferenceF32::new(), DzDifferenceF64::new());
    let mut c32 = Difference::new(100.0f32, 1e-3).unwrap();
    let mut c64 = Difference::new(100.0f64, 1e-3).unwrap();
    unsafe {
        assert_eq!(dz_f32_difference_init(&mut h32, 100.0, 1e-3), DzStatus::Ok);
        assert_eq!(dz_f64_difference_init(&mut h64, 100.0, 1e-3), DzStatus::Ok);
        for &m in &samples {
            let (mut v32, mut v64) = (0.0f32, 0.0f64);
            assert_eq!(
                dz_f32_difference_update(&mut h32, m as f32, &mut v32),
                DzStatus::Ok
            );
            assert_eq!(
                dz_f64_difference_update(&mut h64, m, &mut v64),
                DzStatus::Ok
            );
            assert_eq!(v32.to_bits(), c32.update(m as f32).to_bits());
            assert_eq!(v64.to_bits(), c64.update(m).to_bits());
        }
        let mut v = 0.0f64;
        assert_eq!(dz_f64_difference_velocity(&mut h64, &mut v), DzStatus::Ok);
        assert_eq!(v, c64.velocity());
        assert!(v != 0.0);
        assert_eq!(dz_f64_difference_reset(&mut h64), DzStatus::Ok);
        assert_eq!(
            dz_f64_difference_update(&mut h64, 1.0, null_mut()),
            DzStatus::Ok
        );
        assert_eq!(dz_f64_difference_velocity(&mut h64, &mut v), DzStatus::Ok);
        assert_eq!(v, 0.0);
    }
}

#[test]
fn difference_refuses_and_names() {
    let mut h = DzDifferenceF32::new();
    let mut v = 0.0f32;
    unsafe {
        assert_eq!(
            dz_f32_difference_update(&mut h, 1.0, &mut v),
            DzStatus::NotInitialized
        );
        assert_eq!(
            dz_f32_difference_init(null_mut(), 100.0, 1e-3),
            DzStatus::NullPointer
        );
        assert_eq!(
            dz_f32_difference_init(&mut h, -1.0, 1e-3),
            DzStatus::InvalidParameter
        );
        assert_eq!(
            message(|b, n| dz_f32_difference_last_error(&mut h, b, n)),
            "omega_f must be finite and > 0, got -1"
        );
        assert_eq!(
            dz_f32_difference_update(&mut h, 1.0, &mut v),
            DzStatus::NotInitialized
        );
        assert_eq!(dz_f32_difference_init(&mut h, 100.0, 1e-3), DzStatus::Ok);
        assert_eq!(dz_f32_difference_update(&mut h, 1.0, &mut v), DzStatus::Ok);
        assert_eq!(dz_f32_difference_update(&mut h, 1.1, &mut v), DzStatus::Ok);
        let before = h.opaque;
        assert_eq!(
            dz_f32_difference_update(&mut h, f32::NAN, &mut v),
            DzStatus::NonFinite
        );
        assert_eq!(
            message(|b, n| dz_f32_difference_last_error(&mut h, b, n)),
            "m is not finite (got NaN)"
        );
        let mut again = DzDifferenceF32 { opaque: before };
        let (mut a, mut b) = (0.0f32, 0.0f32);
        assert_eq!(dz_f32_difference_update(&mut h, 1.2, &mut a), DzStatus::Ok);
        assert_eq!(
            dz_f32_difference_update(&mut again, 1.2, &mut b),
            DzStatus::Ok
        );
        assert_eq!(a.to_bits(), b.to_bits());
        // A success clears the message; an f64 call on an f32 handle is refused.
        assert_eq!(
            message(|b, n| dz_f32_difference_last_error(&mut h, b, n)),
            ""
        );
        assert_eq!(
            dz_f64_difference_reset((&mut h as *mut DzDifferenceF32).cast()),
            DzStatus::NotInitialized
        );
        let mut bytes = [0u64; 4];
        let odd = (bytes.as_mut_ptr() as *mut u8).add(1).cast::<f32>();
        assert_eq!(
            dz_f32_difference_update(&mut h, 1.3, odd),
            DzStatus::Misaligned
        );
    }
}

#[test]
fn drive_is_the_core_drive_and_refuses_bad_settings() {
    let mut h = DzDriveF64::new();
    let mut core = Drive::new(Some(1.0f64), 2).unwrap();
    let mut out = 0.0f64;
    unsafe {
        assert_eq!(dz_f64_drive_init(&mut h, 1.0, 2), DzStatus::Ok);
        for v in [0.5, -4.0, 0.2, 0.3, 0.0, 7.0, 0.1, 0.1] {
            assert_eq!(dz_f64_drive_command(&mut h, v, &mut out), DzStatus::Ok);
            assert_eq!(out, core.command(v));
        }
        assert_eq!(
            dz_f64_drive_command(&mut h, f64::INFINITY, &mut out),
            DzStatus::NonFinite
        );
        assert_eq!(
            message(|b, n| dz_f64_drive_last_error(&mut h, b, n)),
            "v is not finite (got inf)"
        );
        assert_eq!(dz_f64_drive_command(&mut h, 0.0, &mut out), DzStatus::Ok);
        assert_eq!(out, core.command(0.0));
        assert_eq!(dz_f64_drive_reset(&mut h), DzStatus::Ok);
        assert_eq!(dz_f64_drive_command(&mut h, 0.7, &mut out), DzStatus::Ok);
        assert_eq!(out, 0.0);
        // 0 and +inf: no limit, no delay.
        let mut free = DzDriveF32::new();
        let mut o = 0.0f32;
        for limit in [0.0, f32::INFINITY] {
            assert_eq!(dz_f32_drive_init(&mut free, limit, 0), DzStatus::Ok);
            assert_eq!(dz_f32_drive_command(&mut free, 1e30, &mut o), DzStatus::Ok);
            assert_eq!(o, 1e30);
        }
        assert_eq!(
            dz_f32_drive_init(&mut free, 1.0, DZ_MAX_DRIVE_DELAY as u32 + 1),
            DzStatus::InvalidParameter
        );
        assert_eq!(
            message(|b, n| dz_f32_drive_last_error(&mut free, b, n)),
            "delay must be at most 8 control periods, got 9"
        );
        assert_eq!(
            dz_f32_drive_init(&mut free, -1.0, 0),
            DzStatus::InvalidParameter
        );
        assert!(message(|b, n| dz_f32_drive_last_error(&mut free, b, n)).starts_with("v_max"));
        assert_eq!(
            dz_f32_drive_init(&mut free, f32::NAN, 0),
            DzStatus::InvalidParameter
        );
        assert_eq!(
            dz_f32_drive_command(&mut free, 0.0, &mut o),
            DzStatus::NotInitialized
        );
    }
}

fn flat<const N: usize, const M: usize>(a: &[[f64; N]; M]) -> Vec<f64> {
    a.iter().flatten().copied().collect()
}

#[test]
fn kalman_is_the_core_filter_in_both_precisions() {
    let p0 = [[2.0, 0.3, 0.1], [0.3, 1.0, -0.2], [0.1, -0.2, 0.5]];
    let phi = [[1.0, 0.1, 0.0], [0.0, 1.0, 0.1], [0.2, 0.0, 0.9]];
    let q = [[1e-3, 0.0, 0.0], [0.0, 2e-3, 0.0], [0.0, 0.0, 3e-3]];
    let h = [[1.0, 0.5, 0.0], [0.0, -1.0, 2.0]];
    let x0 = [0.1, 0.2, 0.3];
    let mut core64 = Kalman::new(x0, p0).unwrap();
    let f32s = |a: &[[f64; 3]; 3]| a.map(|r| r.map(|v| v as f32));
    let mut core32 = Kalman::new(x0.map(|v| v as f32), f32s(&p0)).unwrap();
    let (mut k64, mut k32) = (DzKalmanF64::new(), DzKalmanF32::new());
    let to32 = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
    unsafe {
        assert_eq!(
            dz_f64_kalman_init(&mut k64, 3, x0.as_ptr(), flat(&p0).as_ptr()),
            DzStatus::Ok
        );
        assert_eq!(
            dz_f32_kalman_init(&mut k32, 3, to32(&x0).as_ptr(), to32(&flat(&p0)).as_ptr()),
            DzStatus::Ok
        );
        for k in 0..20 {
            let xp = [0.2 + 0.01 * k as f64, 0.3, 0.25];
            let res = [0.4 - 0.01 * k as f64, -0.3];
            core64.predict(xp, &phi, &q);
            core64.update(&res, &h, &[0.2, 0.1]).unwrap();
            core32.predict(xp.map(|v| v as f32), &f32s(&phi), &f32s(&q));
            core32
                .update(
                    &res.map(|v| v as f32),
                    &h.map(|r| r.map(|v| v as f32)),
                    &[0.2, 0.1],
                )
                .unwrap();
            assert_eq!(
                dz_f64_kalman_predict(
                    &mut k64,
                    xp.as_ptr(),
                    flat(&phi).as_ptr(),
                    flat(&q).as_ptr()
                ),
                DzStatus::Ok
            );
            assert_eq!(
                dz_f64_kalman_update(
                    &mut k64,
                    2,
                    res.as_ptr(),
                    flat(&h).as_ptr(),
                    [0.2, 0.1].as_ptr()
                ),
                DzStatus::Ok
            );
            assert_eq!(
                dz_f32_kalman_predict(
                    &mut k32,
                    to32(&xp).as_ptr(),
                    to32(&flat(&phi)).as_ptr(),
                    to32(&flat(&q)).as_ptr()
                ),
                DzStatus::Ok
            );
            assert_eq!(
                dz_f32_kalman_update(
                    &mut k32,
                    2,
                    to32(&res).as_ptr(),
                    to32(&flat(&h)).as_ptr(),
                    [0.2f32, 0.1].as_ptr()
                ),
                DzStatus::Ok
            );
        }
        let (mut x, mut p) = ([0.0f64; 3], [0.0f64; 9]);
        assert_eq!(
            dz_f64_kalman_state(&mut k64, x.as_mut_ptr(), p.as_mut_ptr()),
            DzStatus::Ok
        );
        assert_eq!(&x, core64.state());
        assert_eq!(p.to_vec(), flat(core64.covariance()));
        let (mut x, mut p) = ([0.0f32; 3], [0.0f32; 9]);
        assert_eq!(
            dz_f32_kalman_state(&mut k32, x.as_mut_ptr(), null_mut()),
            DzStatus::Ok
        );
        assert_eq!(
            dz_f32_kalman_state(&mut k32, null_mut(), p.as_mut_ptr()),
            DzStatus::Ok
        );
        assert_eq!(x.map(f32::to_bits), core32.state().map(f32::to_bits));
        let cp: Vec<f32> = core32.covariance().iter().flatten().copied().collect();
        assert_eq!(p.to_vec(), cp);
    }
}

#[test]
fn kalman_refuses_and_names() {
    let mut k = DzKalmanF64::new();
    let eye = [1.0, 0.0, 0.0, 1.0];
    unsafe {
        for n in [0, 9] {
            assert_eq!(
                dz_f64_kalman_init(&mut k, n, [0.0; 9].as_ptr(), [0.0; 81].as_ptr()),
                DzStatus::InvalidSize
            );
            assert!(message(|b, l| dz_f64_kalman_last_error(&mut k, b, l))
                .starts_with("n must be in 1 to 8"));
        }
        assert_eq!(
            dz_f64_kalman_init(&mut k, 2, null(), eye.as_ptr()),
            DzStatus::NullPointer
        );
        assert_eq!(
            dz_f64_kalman_init(&mut k, 2, [0.0; 2].as_ptr(), [-1.0, 0.0, 0.0, 1.0].as_ptr()),
            DzStatus::InvalidParameter
        );
        assert!(message(|b, l| dz_f64_kalman_last_error(&mut k, b, l))
            .starts_with("p0 must be finite and >= 0"));
        assert_eq!(
            dz_f64_kalman_predict(&mut k, [0.0; 2].as_ptr(), eye.as_ptr(), eye.as_ptr()),
            DzStatus::NotInitialized
        );
        assert_eq!(
            dz_f64_kalman_init(&mut k, 2, [0.0; 2].as_ptr(), eye.as_ptr()),
            DzStatus::Ok
        );
        let state = |k: &mut DzKalmanF64| {
            let (mut x, mut p) = ([0.0f64; 2], [0.0f64; 4]);
            assert_eq!(
                dz_f64_kalman_state(k, x.as_mut_ptr(), p.as_mut_ptr()),
                DzStatus::Ok
            );
            (x, p)
        };
        let before = state(&mut k);
        let mut phi = [1.0, 1e-3, 0.0, 1.0];
        phi[3] = f64::NAN;
        assert_eq!(
            dz_f64_kalman_predict(&mut k, [0.0; 2].as_ptr(), phi.as_ptr(), eye.as_ptr()),
            DzStatus::NonFinite
        );
        assert_eq!(
            message(|b, l| dz_f64_kalman_last_error(&mut k, b, l)),
            "phi[3] is not finite (got NaN)"
        );
        assert_eq!(
            dz_f64_kalman_predict(
                &mut k,
                [0.0; 2].as_ptr(),
                eye.as_ptr(),
                [0.0, 0.0, 0.0, -1e-3].as_ptr()
            ),
            DzStatus::InvalidParameter
        );
        assert!(message(|b, l| dz_f64_kalman_last_error(&mut k, b, l))
            .starts_with("q must be finite and >= 0"));
        assert_eq!(
            dz_f64_kalman_update(
                &mut k,
                9,
                [0.0; 9].as_ptr(),
                [0.0; 18].as_ptr(),
                [1.0; 9].as_ptr()
            ),
            DzStatus::InvalidSize
        );
        assert!(message(|b, l| dz_f64_kalman_last_error(&mut k, b, l))
            .starts_with("m must be in 1 to 8"));
        assert_eq!(
            dz_f64_kalman_update(
                &mut k,
                1,
                [0.5].as_ptr(),
                [1.0, 0.0].as_ptr(),
                [0.0].as_ptr()
            ),
            DzStatus::InvalidParameter
        );
        assert!(message(|b, l| dz_f64_kalman_last_error(&mut k, b, l))
            .starts_with("r must be finite and > 0"));
        assert_eq!(
            dz_f64_kalman_update(
                &mut k,
                1,
                [f64::NAN].as_ptr(),
                [1.0, 0.0].as_ptr(),
                [1.0].as_ptr()
            ),
            DzStatus::NonFinite
        );
        assert_eq!(
            dz_f64_kalman_reset(&mut k, [f64::INFINITY, 0.0].as_ptr(), eye.as_ptr()),
            DzStatus::NonFinite
        );
        assert_eq!(state(&mut k), before, "a refused call changed the filter");
        assert_eq!(
            dz_f64_kalman_update(&mut k, 1, [0.5].as_ptr(), null(), [1.0].as_ptr()),
            DzStatus::NullPointer
        );
        // A drive handle is no Kalman filter.
        let mut d = DzDriveF64::new();
        assert_eq!(dz_f64_drive_init(&mut d, 0.0, 0), DzStatus::Ok);
        assert_eq!(
            dz_f64_kalman_state((&mut d as *mut DzDriveF64).cast(), null_mut(), null_mut()),
            DzStatus::NotInitialized
        );
        assert_eq!(
            CStr::from_ptr(dz_status_str(DzStatus::InvalidSize as i32))
                .to_str()
                .unwrap(),
            "n or m must be in 1 to DZ_MAX_STATES or DZ_MAX_CHANNELS"
        );
    }
}

#[test]
fn sin_cos_is_libm() {
    let (mut s, mut c) = (0.0f32, 0.0f32);
    unsafe {
        for x in [0.0f32, 0.3, -1.2, 3.0, 100.0] {
            assert_eq!(dz_f32_sin_cos(x, &mut s, &mut c), DzStatus::Ok);
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (libm::sinf(x).to_bits(), libm::cosf(x).to_bits())
            );
        }
        assert!((s - 100.0f32.sin()).abs() < 1e-6 && (c - 100.0f32.cos()).abs() < 1e-6);
        assert_eq!(
            dz_f32_sin_cos(f32::NAN, &mut s, &mut c),
            DzStatus::NonFinite
        );
        assert_eq!(
            dz_f32_sin_cos(0.0, null_mut(), &mut c),
            DzStatus::NullPointer
        );
    }
}
