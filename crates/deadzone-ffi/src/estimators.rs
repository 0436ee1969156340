//! The estimator and drive handles in caller memory (the difference estimator, the Kalman
//! filter's numerics, the drive of `deadzone-core`) and the generic operations behind their
//! `extern "C"` functions. Each handle is a `Slot` (`slot.rs`): refused calls leave the object
//! unchanged and `dz_*_last_error` names the field.

use core::mem::{align_of, size_of};

use deadzone_core::estimator::{AnyKalman, Difference, MAX_KALMAN_CHANNELS, MAX_KALMAN_STATES};
use deadzone_core::{Drive, Error};

use crate::slot::{Held, Slot};
use crate::status::{check_ptr, DzStatus};
use crate::types::Scalar;

use crate::{
    DZ_DIFFERENCE_SIZE, DZ_DRIVE_SIZE, DZ_KALMAN_SIZE, DZ_MAX_CHANNELS, DZ_MAX_DRIVE_DELAY,
    DZ_MAX_STATES,
};

const _: () = assert!(DZ_MAX_STATES == MAX_KALMAN_STATES);
const _: () = assert!(DZ_MAX_CHANNELS == MAX_KALMAN_CHANNELS);
const _: () = assert!(DZ_MAX_DRIVE_DELAY == deadzone_core::MAX_DRIVE_DELAY);

/// The constructor, the tag and the size checks of a handle type (written out above, where
/// cbindgen reads it).
macro_rules! handle {
    ($name:ident, $size:ident, $object:ty, $tag:expr) => {
        impl $name {
            /// An empty (not initialized) handle, for Rust callers and tests.
            pub const fn new() -> Self {
                Self { opaque: [0; $size] }
            }
        }

        impl Default for $name {
            fn default() -> Self {
                Self::new()
            }
        }

        impl Held for $object {
            const TAG: u64 = $tag;
        }

        const _: () = assert!(size_of::<Slot<$object>>() <= $size);
        const _: () = assert!(align_of::<Slot<$object>>() <= align_of::<$name>());
    };
}

/// An `f32` difference estimator (`v_k = a v_{k−1} + (1 − a)(m_k − m_{k−1})/T_s`), filled
/// by `dz_f32_difference_init`: opaque storage in the caller's memory (a static, a global or
/// a local).
#[repr(C, align(8))]
pub struct DzDifferenceF32 {
    /// Private: read and written by the library only.
    pub opaque: [u8; DZ_DIFFERENCE_SIZE],
}

/// An `f64` difference estimator, filled by `dz_f64_difference_init`.
#[repr(C, align(8))]
pub struct DzDifferenceF64 {
    /// Private: read and written by the library only.
    pub opaque: [u8; DZ_DIFFERENCE_SIZE],
}

/// An `f32` drive (saturation and delay), filled by `dz_f32_drive_init`.
#[repr(C, align(8))]
pub struct DzDriveF32 {
    /// Private: read and written by the library only.
    pub opaque: [u8; DZ_DRIVE_SIZE],
}

/// An `f64` drive, filled by `dz_f64_drive_init`.
#[repr(C, align(8))]
pub struct DzDriveF64 {
    /// Private: read and written by the library only.
    pub opaque: [u8; DZ_DRIVE_SIZE],
}

/// An `f32` Kalman filter of 1 to `DZ_MAX_STATES` states, filled by `dz_f32_kalman_init`.
#[repr(C, align(8))]
pub struct DzKalmanF32 {
    /// Private: read and written by the library only.
    pub opaque: [u8; DZ_KALMAN_SIZE],
}

/// An `f64` Kalman filter, filled by `dz_f64_kalman_init`.
#[repr(C, align(8))]
pub struct DzKalmanF64 {
    /// Private: read and written by the library only.
    pub opaque: [u8; DZ_KALMAN_SIZE],
}

handle!(
    DzDifferenceF32,
    DZ_DIFFERENCE_SIZE,
    Difference<f32>,
    0x445A_4446_0000_0020
);
handle!(
    DzDifferenceF64,
    DZ_DIFFERENCE_SIZE,
    Difference<f64>,
    0x445A_4446_0000_0040
);
handle!(DzDriveF32, DZ_DRIVE_SIZE, Drive<f32>, 0x445A_4452_0000_0020);
handle!(DzDriveF64, DZ_DRIVE_SIZE, Drive<f64>, 0x445A_4452_0000_0040);
handle!(
    DzKalmanF32,
    DZ_KALMAN_SIZE,
    AnyKalman<f32>,
    0x445A_4B46_0000_0020
);
handle!(
    DzKalmanF64,
    DZ_KALMAN_SIZE,
    AnyKalman<f64>,
    0x445A_4B46_0000_0040
);

/// `Err` unless `p` is null or aligned (an optional output).
fn optional<T>(p: *mut T) -> Result<(), DzStatus> {
    if !p.is_null() && !p.is_aligned() {
        Err(DzStatus::Misaligned)
    } else {
        Ok(())
    }
}

/// `len` scalars at `p` (checked non-null and aligned).
///
/// # Safety
/// `p` is null or points to `len` readable scalars.
unsafe fn input<'a, T>(p: *const T, len: usize) -> Result<&'a [T], DzStatus> {
    check_ptr(p)?;
    // SAFETY: non-null and aligned (checked), `len` readable (the contract).
    Ok(unsafe { core::slice::from_raw_parts(p, len) })
}

/// `len` writable scalars at `p` (checked non-null and aligned).
///
/// # Safety
/// `p` is null or points to `len` writable scalars, not aliased during the call.
unsafe fn output<'a, T>(p: *mut T, len: usize) -> Result<&'a mut [T], DzStatus> {
    check_ptr(p)?;
    // SAFETY: non-null and aligned (checked), `len` writable (the contract).
    Ok(unsafe { core::slice::from_raw_parts_mut(p, len) })
}

/// Evaluates to the status of `$e` (a `Result<_, DzStatus>`) when it is an error.
macro_rules! tri {
    ($e:expr) => {
        match $e {
            Ok(v) => v,
            Err(s) => return s,
        }
    };
}

/// The refusal of a non-finite `value` of the input `signal`.
fn non_finite<T: Scalar>(signal: &'static str, value: T) -> Result<(), Error> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFinite {
            signal,
            index: None,
            value: value.to_f64().unwrap_or(f64::NAN),
        })
    }
}

// --- The difference estimator.

/// # Safety
/// See `dz_f32_difference_init`.
pub(crate) unsafe fn difference_init<T: Scalar>(h: *mut u8, omega_f: T, ts: T) -> DzStatus
where
    Difference<T>: Held,
{
    // SAFETY: the caller's contract.
    tri!(unsafe { Slot::<Difference<T>>::clear(h) });
    let built = Difference::new(omega_f, ts).map_err(|e| (DzStatus::from(e), e));
    // SAFETY: `clear` accepted the handle.
    unsafe { Slot::fill(h, built) }
}

/// # Safety
/// See `dz_f32_difference_update`.
pub(crate) unsafe fn difference_update<T: Scalar>(h: *mut u8, m: T, v: *mut T) -> DzStatus
where
    Difference<T>: Held,
{
    tri!(optional(v));
    // SAFETY: the caller's contract; `v` is null or aligned and writable.
    unsafe {
        Slot::<Difference<T>>::with(h, |d| {
            let out = d.try_update(m)?;
            if !v.is_null() {
                v.write(out);
            }
            Ok(())
        })
    }
}

/// # Safety
/// See `dz_f32_difference_velocity`.
pub(crate) unsafe fn difference_velocity<T: Scalar>(h: *mut u8, v: *mut T) -> DzStatus
where
    Difference<T>: Held,
{
    // SAFETY: the caller's contract.
    let slot = tri!(unsafe { Slot::<Difference<T>>::of(h) });
    let d = tri!(slot.get());
    // SAFETY: `v` is null or points to a writable scalar (the contract).
    let out = tri!(unsafe { output(v, 1) });
    out[0] = d.velocity();
    DzStatus::Ok
}

/// # Safety
/// See `dz_f32_difference_reset`.
pub(crate) unsafe fn difference_reset<T: Scalar>(h: *mut u8) -> DzStatus
where
    Difference<T>: Held,
{
    // SAFETY: the caller's contract.
    unsafe {
        Slot::<Difference<T>>::with(h, |d| {
            d.reset();
            Ok(())
        })
    }
}

// --- The drive.

/// # Safety
/// See `dz_f32_drive_init`.
pub(crate) unsafe fn drive_init<T: Scalar>(h: *mut u8, v_max: T, delay: u32) -> DzStatus
where
    Drive<T>: Held,
{
    // SAFETY: the caller's contract.
    tri!(unsafe { Slot::<Drive<T>>::clear(h) });
    let limit = if v_max == T::zero() || v_max == T::infinity() {
        None
    } else {
        Some(v_max)
    };
    let built = Drive::new(limit, delay as usize).map_err(|e| (DzStatus::from(e), e));
    // SAFETY: `clear` accepted the handle.
    unsafe { Slot::fill(h, built) }
}

/// # Safety
/// See `dz_f32_drive_command`.
pub(crate) unsafe fn drive_command<T: Scalar>(h: *mut u8, v: T, applied: *mut T) -> DzStatus
where
    Drive<T>: Held,
{
    tri!(optional(applied));
    // SAFETY: the caller's contract; `applied` is null or aligned and writable.
    unsafe {
        Slot::<Drive<T>>::with(h, |d| {
            non_finite("v", v)?;
            let out = d.command(v);
            if !applied.is_null() {
                applied.write(out);
            }
            Ok(())
        })
    }
}

/// # Safety
/// See `dz_f32_drive_reset`.
pub(crate) unsafe fn drive_reset<T: Scalar>(h: *mut u8) -> DzStatus
where
    Drive<T>: Held,
{
    // SAFETY: the caller's contract.
    unsafe {
        Slot::<Drive<T>>::with(h, |d| {
            d.reset();
            Ok(())
        })
    }
}

// --- The Kalman filter.

/// `n` in 1 to `DZ_MAX_STATES`, or the refusal naming `field`.
fn size(field: &'static str, n: u32, max: usize) -> Result<usize, (DzStatus, Error)> {
    let n = n as usize;
    if (1..=max).contains(&n) {
        Ok(n)
    } else {
        Err((
            DzStatus::InvalidSize,
            Error::InvalidParameter {
                field,
                expected: "in 1 to 8 (DZ_MAX_STATES, DZ_MAX_CHANNELS)",
                value: n as f64,
            },
        ))
    }
}

/// # Safety
/// See `dz_f32_kalman_init`.
pub(crate) unsafe fn kalman_init<T: Scalar>(
    h: *mut u8,
    n: u32,
    x0: *const T,
    p0: *const T,
) -> DzStatus
where
    AnyKalman<T>: Held,
{
    // SAFETY: the caller's contract.
    tri!(unsafe { Slot::<AnyKalman<T>>::clear(h) });
    let built = match size("n", n, DZ_MAX_STATES) {
        Ok(n) => {
            // SAFETY: `x0` and `p0` are null or hold `n` and `n²` scalars (the contract).
            let (x0, p0) = tri!(unsafe { input(x0, n).and_then(|x| Ok((x, input(p0, n * n)?))) });
            AnyKalman::new(x0, p0).map_err(|e| (DzStatus::from(e), e))
        }
        Err(refusal) => Err(refusal),
    };
    // SAFETY: `clear` accepted the handle.
    unsafe { Slot::fill(h, built) }
}

/// # Safety
/// See `dz_f32_kalman_predict`.
pub(crate) unsafe fn kalman_predict<T: Scalar>(
    h: *mut u8,
    x_pred: *const T,
    phi: *const T,
    q: *const T,
) -> DzStatus
where
    AnyKalman<T>: Held,
{
    // SAFETY: the caller's contract.
    let slot = tri!(unsafe { Slot::<AnyKalman<T>>::of(h) });
    let n = tri!(slot.get()).n();
    // SAFETY: each pointer is null or holds `n` (`x_pred`) or `n²` scalars (the contract).
    let (x, phi, q) = tri!(unsafe {
        input(x_pred, n).and_then(|x| Ok((x, input(phi, n * n)?, input(q, n * n)?)))
    });
    let result = tri!(slot.get()).predict(x, phi, q);
    slot.outcome(result)
}

/// # Safety
/// See `dz_f32_kalman_update`.
pub(crate) unsafe fn kalman_update<T: Scalar>(
    h: *mut u8,
    m: u32,
    residual: *const T,
    rows: *const T,
    r: *const T,
) -> DzStatus
where
    AnyKalman<T>: Held,
{
    // SAFETY: the caller's contract.
    let slot = tri!(unsafe { Slot::<AnyKalman<T>>::of(h) });
    let n = tri!(slot.get()).n();
    let m = match size("m", m, DZ_MAX_CHANNELS) {
        Ok(m) => m,
        Err((status, e)) => return slot.refuse(status, e),
    };
    // SAFETY: the pointers are null or hold `m`, `m n` and `m` scalars (the contract).
    let (res, rows, r) = tri!(unsafe {
        input(residual, m).and_then(|a| Ok((a, input(rows, m * n)?, input(r, m)?)))
    });
    let result = tri!(slot.get()).update(res, rows, r);
    slot.outcome(result)
}

/// # Safety
/// See `dz_f32_kalman_state`.
pub(crate) unsafe fn kalman_state<T: Scalar>(h: *mut u8, x: *mut T, p: *mut T) -> DzStatus
where
    AnyKalman<T>: Held,
{
    tri!(optional(x));
    tri!(optional(p));
    // SAFETY: the caller's contract.
    let slot = tri!(unsafe { Slot::<AnyKalman<T>>::of(h) });
    let k = tri!(slot.get());
    let n = k.n();
    if !x.is_null() {
        // SAFETY: non-null, aligned, `n` writable scalars (the contract).
        let out = unsafe { core::slice::from_raw_parts_mut(x, n) };
        tri!(k.state(out).map_err(DzStatus::from));
    }
    if !p.is_null() {
        // SAFETY: non-null, aligned, `n²` writable scalars (the contract).
        let out = unsafe { core::slice::from_raw_parts_mut(p, n * n) };
        tri!(k.covariance(out).map_err(DzStatus::from));
    }
    DzStatus::Ok
}

/// # Safety
/// See `dz_f32_kalman_reset`.
pub(crate) unsafe fn kalman_reset<T: Scalar>(h: *mut u8, x0: *const T, p0: *const T) -> DzStatus
where
    AnyKalman<T>: Held,
{
    // SAFETY: the caller's contract.
    let slot = tri!(unsafe { Slot::<AnyKalman<T>>::of(h) });
    let n = tri!(slot.get()).n();
    // SAFETY: `x0` and `p0` are null or hold `n` and `n²` scalars (the contract).
    let (x0, p0) = tri!(unsafe { input(x0, n).and_then(|x| Ok((x, input(p0, n * n)?))) });
    let result = tri!(slot.get()).reset(x0, p0);
    slot.outcome(result)
}

/// # Safety
/// See `dz_f32_difference_last_error` (any handle of `X`).
pub(crate) unsafe fn last_error<X: Held>(
    h: *mut u8,
    buf: *mut core::ffi::c_char,
    len: usize,
) -> DzStatus {
    // SAFETY: the caller's contract.
    unsafe { Slot::<X>::last_error(h, buf, len) }
}
