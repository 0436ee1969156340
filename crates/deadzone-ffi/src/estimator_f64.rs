//! The `extern "C"` functions of the estimators and the drive in `double` (`dz_f64_*`).

use crate::estimators::{
    difference_init, difference_reset, difference_update, difference_velocity, drive_command,
    drive_init, drive_reset, kalman_init, kalman_predict, kalman_reset, kalman_state,
    kalman_update, last_error, DzDifferenceF64, DzDriveF64, DzKalmanF64,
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
/// `handle` is null or points to a valid, aligned `DzDifferenceF64`.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_difference_init(
    handle: *mut DzDifferenceF64,
    omega_f: f64,
    ts: f64,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { difference_init::<f64>(handle.cast(), omega_f, ts) }
}

/// The sample `m_k` (in its unit: rad, counts) goes in; `*v` (unless `v` is null) gets
/// `v_k` [unit of `m` per second]. A NaN or infinite `m` (`DZ_STATUS_NON_FINITE`) or an
/// overflowing `v` (`DZ_STATUS_OVERFLOW`) is refused, the estimator unchanged.
///
/// # Safety
/// `handle` is null or valid; `v` is null or points to a writable double.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_difference_update(
    handle: *mut DzDifferenceF64,
    m: f64,
    v: *mut f64,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { difference_update::<f64>(handle.cast(), m, v) }
}

/// `*v` = the last `v_k` (0 before the second sample).
///
/// # Safety
/// `handle` is null or valid; `v` is null or points to a writable double.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_difference_velocity(
    handle: *mut DzDifferenceF64,
    v: *mut f64,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { difference_velocity::<f64>(handle.cast(), v) }
}

/// Back to the state before the first sample.
///
/// # Safety
/// `handle` is null or valid.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_difference_reset(handle: *mut DzDifferenceF64) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { difference_reset::<f64>(handle.cast()) }
}

/// The error of this handle's last failed call in words (as `dz_f64_last_error`).
///
/// # Safety
/// `handle` is null or valid; `buf` is null or points to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_difference_last_error(
    handle: *mut DzDifferenceF64,
    buf: *mut core::ffi::c_char,
    len: usize,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { last_error::<Difference<f64>>(handle.cast(), buf, len) }
}

/// Fills `*handle` with the drive that saturates the command, `|v| ≤ v_max` [unit of `u`]
/// (`v_max` = 0 or +infinity: no limit; else finite and > 0), and applies it `delay`
/// control periods after it was computed (at most `DZ_MAX_DRIVE_DELAY`; 0 before the first
/// one arrives): `applied_k = sat(v_{k−delay})`.
///
/// # Safety
/// `handle` is null or points to a valid, aligned `DzDriveF64`.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_drive_init(
    handle: *mut DzDriveF64,
    v_max: f64,
    delay: u32,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { drive_init::<f64>(handle.cast(), v_max, delay) }
}

/// The command `v_k` computed now goes in; `*applied` (unless null) gets the command applied
/// over the period that starts now. A NaN or infinite `v` is refused (`DZ_STATUS_NON_FINITE`,
/// the drive unchanged).
///
/// # Safety
/// `handle` is null or valid; `applied` is null or points to a writable double.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_drive_command(
    handle: *mut DzDriveF64,
    v: f64,
    applied: *mut f64,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { drive_command::<f64>(handle.cast(), v, applied) }
}

/// Back to the state before the first command.
///
/// # Safety
/// `handle` is null or valid.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_drive_reset(handle: *mut DzDriveF64) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { drive_reset::<f64>(handle.cast()) }
}

/// The error of this handle's last failed call in words (as `dz_f64_last_error`).
///
/// # Safety
/// `handle` is null or valid; `buf` is null or points to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_drive_last_error(
    handle: *mut DzDriveF64,
    buf: *mut core::ffi::c_char,
    len: usize,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { last_error::<Drive<f64>>(handle.cast(), buf, len) }
}

/// Fills `*handle` with the Kalman filter of `n` states (1 to `DZ_MAX_STATES`, else
/// `DZ_STATUS_INVALID_SIZE`) at `x̂₀ = x0[0..n]` with covariance `P₀ = p0[0..n²]` (row-major:
/// `p0[i n + j]`; finite, variances ≥ 0).
///
/// # Safety
/// `handle` is null or valid; `x0` and `p0` are null or point to `n` and `n²` doubles.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_kalman_init(
    handle: *mut DzKalmanF64,
    n: u32,
    x0: *const f64,
    p0: *const f64,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { kalman_init::<f64>(handle.cast(), n, x0, p0) }
}

/// The prediction with the caller's model: `x̂⁻ = x_pred` (the model's step from `x̂` over
/// the period), `P⁻ = Φ P Φᵀ + Q`, `Φ = phi[0..n²]` (the step's Jacobian), `Q = q[0..n²]`
/// (row-major). Refused, the filter unchanged, for a non-finite entry
/// (`DZ_STATUS_NON_FINITE`, e.g. `phi[7]`), a negative variance `Q_ii`
/// (`DZ_STATUS_INVALID_PARAMETER`, `q`) or an overflowing `P⁻` (`DZ_STATUS_OVERFLOW`).
///
/// # Safety
/// `handle` is null or valid; `x_pred` is null or points to `n` doubles, `phi` and `q` to `n²`.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_kalman_predict(
    handle: *mut DzKalmanF64,
    x_pred: *const f64,
    phi: *const f64,
    q: *const f64,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { kalman_predict::<f64>(handle.cast(), x_pred, phi, q) }
}

/// The update with `m` scalar channels (1 to `DZ_MAX_CHANNELS`), in order, in Joseph form:
/// `residual[i] = m_i − c_i(x̂⁻)`, `h[i n + j] = ∂c_i/∂x_j` at `x̂⁻`, `r[i] > 0` the channel's
/// variance. Sequential scalar updates: equal to the batch update with a diagonal `R`.
/// Refused, the filter unchanged, for a non-finite input, a variance `r_i ≤ 0` or an
/// overflowing result.
///
/// # Safety
/// `handle` is null or valid; `residual` and `r` are null or point to `m` doubles, `h` to
/// `m n`.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_kalman_update(
    handle: *mut DzKalmanF64,
    m: u32,
    residual: *const f64,
    h: *const f64,
    r: *const f64,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { kalman_update::<f64>(handle.cast(), m, residual, h, r) }
}

/// Writes the estimate `x̂` to `x[0..n]` and its covariance `P` to `p[0..n²]` (row-major);
/// either may be null (not written).
///
/// # Safety
/// `handle` is null or valid; `x` is null or points to `n` writable doubles, `p` to `n²`.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_kalman_state(
    handle: *mut DzKalmanF64,
    x: *mut f64,
    p: *mut f64,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { kalman_state::<f64>(handle.cast(), x, p) }
}

/// Restarts at `x̂₀`, `P₀` (of the filter's `n`), checked as `dz_f64_kalman_init` checks
/// them; refused, the filter unchanged, otherwise.
///
/// # Safety
/// `handle` is null or valid; `x0` and `p0` are null or point to `n` and `n²` doubles.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_kalman_reset(
    handle: *mut DzKalmanF64,
    x0: *const f64,
    p0: *const f64,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { kalman_reset::<f64>(handle.cast(), x0, p0) }
}

/// The error of this handle's last failed call in words (as `dz_f64_last_error`).
///
/// # Safety
/// `handle` is null or valid; `buf` is null or points to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_kalman_last_error(
    handle: *mut DzKalmanF64,
    buf: *mut core::ffi::c_char,
    len: usize,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { last_error::<AnyKalman<f64>>(handle.cast(), buf, len) }
}
