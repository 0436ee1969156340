//! The `extern "C"` functions of the estimators and the drive in `float` (`dz_f32_*`).

use crate::estimators::{
    difference_init, difference_reset, difference_update, difference_velocity, drive_command,
    drive_init, drive_reset, kalman_init, kalman_predict, kalman_reset, kalman_state,
    kalman_update, last_error, DzDifferenceF32, DzDriveF32, DzKalmanF32,
};
use crate::status::DzStatus;
use deadzone_core::estimator::{AnyKalman, Difference};
use deadzone_core::Drive;

/// Fills `*handle` with the difference estimator of bandwidth `omega_f > 0` [rad/s] at the
/// period `ts > 0` [s], before its first sample:
/// `v_k = a v_{k−1} + (1 − a)(m_k − m_{k−1})/T_s`, `a = exp(−ω_f T_s)`, `v_0 = 0`, no update
/// at `k = 0` (docs/sensing.md). A refused parameter leaves the handle unusable
/// (`DZ_STATUS_NOT_INITIALIZED`) with its `last_error`.
///
/// # Safety
/// `handle` is null or points to a valid, aligned `DzDifferenceF32`.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_difference_init(
    handle: *mut DzDifferenceF32,
    omega_f: f32,
    ts: f32,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { difference_init::<f32>(handle.cast(), omega_f, ts) }
}

/// The sample `m_k` (in its unit: rad, counts) goes in; `*v` (unless `v` is null) gets
/// `v_k` [unit of `m` per second]. A NaN or infinite `m` (`DZ_STATUS_NON_FINITE`) or an
/// overflowing `v` (`DZ_STATUS_OVERFLOW`) is refused, the estimator unchanged.
///
/// # Safety
/// `handle` is null or valid; `v` is null or points to a writable float.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_difference_update(
    handle: *mut DzDifferenceF32,
    m: f32,
    v: *mut f32,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { difference_update::<f32>(handle.cast(), m, v) }
}

/// `*v` = the last `v_k` (0 before the second sample).
///
/// # Safety
/// `handle` is null or valid; `v` is null or points to a writable float.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_difference_velocity(
    handle: *mut DzDifferenceF32,
    v: *mut f32,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { difference_velocity::<f32>(handle.cast(), v) }
}

/// Back to the state before the first sample.
///
/// # Safety
/// `handle` is null or valid.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_difference_reset(handle: *mut DzDifferenceF32) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { difference_reset::<f32>(handle.cast()) }
}

/// The error of this handle's last failed call in words (as `dz_f32_last_error`).
///
/// # Safety
/// `handle` is null or valid; `buf` is null or points to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_difference_last_error(
    handle: *mut DzDifferenceF32,
    buf: *mut core::ffi::c_char,
    len: usize,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { last_error::<Difference<f32>>(handle.cast(), buf, len) }
}

/// Fills `*handle` with the drive that saturates the command, `|v| ≤ v_max` [unit of `u`]
/// (`v_max` = 0 or +infinity: no limit; else finite and > 0), and applies it `delay`
/// control periods after it was computed (at most `DZ_MAX_DRIVE_DELAY`; 0 before the first
/// one arrives): `applied_k = sat(v_{k−delay})`.
///
/// # Safety
/// `handle` is null or points to a valid, aligned `DzDriveF32`.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_drive_init(
    handle: *mut DzDriveF32,
    v_max: f32,
    delay: u32,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { drive_init::<f32>(handle.cast(), v_max, delay) }
}

/// The command `v_k` computed now goes in; `*applied` (unless null) gets the command applied
/// over the period that starts now. A NaN or infinite `v` is refused (`DZ_STATUS_NON_FINITE`,
/// the drive unchanged).
///
/// # Safety
/// `handle` is null or valid; `applied` is null or points to a writable float.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_drive_command(
    handle: *mut DzDriveF32,
    v: f32,
    applied: *mut f32,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { drive_command::<f32>(handle.cast(), v, applied) }
}

/// Back to the state before the first command.
///
/// # Safety
/// `handle` is null or valid.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_drive_reset(handle: *mut DzDriveF32) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { drive_reset::<f32>(handle.cast()) }
}

/// The error of this handle's last failed call in words (as `dz_f32_last_error`).
///
/// # Safety
/// `handle` is null or valid; `buf` is null or points to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_drive_last_error(
    handle: *mut DzDriveF32,
    buf: *mut core::ffi::c_char,
    len: usize,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { last_error::<Drive<f32>>(handle.cast(), buf, len) }
}

/// Fills `*handle` with the Kalman filter of `n` states (1 to `DZ_MAX_STATES`, else
/// `DZ_STATUS_INVALID_SIZE`) at `x̂₀ = x0[0..n]` with covariance `P₀ = p0[0..n²]` (row-major:
/// `p0[i n + j]`; finite, variances ≥ 0).
///
/// # Safety
/// `handle` is null or valid; `x0` and `p0` are null or point to `n` and `n²` floats.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_kalman_init(
    handle: *mut DzKalmanF32,
    n: u32,
    x0: *const f32,
    p0: *const f32,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { kalman_init::<f32>(handle.cast(), n, x0, p0) }
}

/// The prediction with the caller's model: `x̂⁻ = x_pred` (the model's step from `x̂` over
/// the period), `P⁻ = Φ P Φᵀ + Q`, `Φ = phi[0..n²]` (the step's Jacobian), `Q = q[0..n²]`
/// (row-major). Refused, the filter unchanged, for a non-finite entry
/// (`DZ_STATUS_NON_FINITE`, e.g. `phi[7]`), a negative variance `Q_ii`
/// (`DZ_STATUS_INVALID_PARAMETER`, `q`) or an overflowing `P⁻` (`DZ_STATUS_OVERFLOW`).
///
/// # Safety
/// `handle` is null or valid; `x_pred` is null or points to `n` floats, `phi` and `q` to `n²`.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_kalman_predict(
    handle: *mut DzKalmanF32,
    x_pred: *const f32,
    phi: *const f32,
    q: *const f32,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { kalman_predict::<f32>(handle.cast(), x_pred, phi, q) }
}

/// The update with `m` scalar channels (1 to `DZ_MAX_CHANNELS`), in order, in Joseph form:
/// `residual[i] = m_i − c_i(x̂⁻)`, `h[i n + j] = ∂c_i/∂x_j` at `x̂⁻`, `r[i] > 0` the channel's
/// variance. Sequential scalar updates: equal to the batch update with a diagonal `R`.
/// Refused, the filter unchanged, for a non-finite input, a variance `r_i ≤ 0` or an
/// overflowing result.
///
/// # Safety
/// `handle` is null or valid; `residual` and `r` are null or point to `m` floats, `h` to
/// `m n`.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_kalman_update(
    handle: *mut DzKalmanF32,
    m: u32,
    residual: *const f32,
    h: *const f32,
    r: *const f32,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { kalman_update::<f32>(handle.cast(), m, residual, h, r) }
}

/// Writes the estimate `x̂` to `x[0..n]` and its covariance `P` to `p[0..n²]` (row-major);
/// either may be null (not written).
///
/// # Safety
/// `handle` is null or valid; `x` is null or points to `n` writable floats, `p` to `n²`.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_kalman_state(
    handle: *mut DzKalmanF32,
    x: *mut f32,
    p: *mut f32,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { kalman_state::<f32>(handle.cast(), x, p) }
}

/// Restarts at `x̂₀`, `P₀` (of the filter's `n`), checked as `dz_f32_kalman_init` checks
/// them; refused, the filter unchanged, otherwise.
///
/// # Safety
/// `handle` is null or valid; `x0` and `p0` are null or point to `n` and `n²` floats.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_kalman_reset(
    handle: *mut DzKalmanF32,
    x0: *const f32,
    p0: *const f32,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { kalman_reset::<f32>(handle.cast(), x0, p0) }
}

/// The error of this handle's last failed call in words (as `dz_f32_last_error`).
///
/// # Safety
/// `handle` is null or valid; `buf` is null or points to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_kalman_last_error(
    handle: *mut DzKalmanF32,
    buf: *mut core::ffi::c_char,
    len: usize,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { last_error::<AnyKalman<f32>>(handle.cast(), buf, len) }
}
