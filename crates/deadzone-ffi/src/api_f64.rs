//! The `extern "C"` functions in `double` (`dz_f64_*`).

use crate::handle::DzControllerF64;
use crate::handle::{deadzone, default_config, dhat, init, last_error, set_dhat, step};
use crate::status::DzStatus;
use crate::types::{DzConfigF64, DzMeasurementF64, DzStepF64};

/// As `dz_f32_init`, in `double`.
///
/// # Safety
/// As `dz_f32_init`.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_init(
    handle: *mut DzControllerF64,
    config: *const DzConfigF64,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { init::<f64>(handle.cast(), config) }
}

/// As `dz_f32_step`, in `double`.
///
/// # Safety
/// As `dz_f32_step`.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_step(
    handle: *mut DzControllerF64,
    m: *const DzMeasurementF64,
    ts: f64,
    out: *mut DzStepF64,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { step::<f64>(handle.cast(), m, ts, out) }
}

/// As `dz_f32_dhat`, in `double`.
///
/// # Safety
/// As `dz_f32_dhat`.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_dhat(handle: *mut DzControllerF64, out: *mut f64) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { dhat::<f64>(handle.cast(), out) }
}

/// As `dz_f32_set_dhat`, in `double`.
///
/// # Safety
/// As `dz_f32_set_dhat`.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_set_dhat(
    handle: *mut DzControllerF64,
    d_plus: f64,
    d_minus: f64,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { set_dhat::<f64>(handle.cast(), d_plus, d_minus) }
}

/// As `dz_f32_last_error`, for a `double` handle.
///
/// # Safety
/// As `dz_f32_last_error`.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_last_error(
    handle: *mut DzControllerF64,
    buf: *mut core::ffi::c_char,
    len: usize,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { last_error::<f64>(handle.cast(), buf, len) }
}

/// As `dz_f32_deadzone`, in `double`.
///
/// # Safety
/// As `dz_f32_deadzone`.
#[no_mangle]
pub unsafe extern "C" fn dz_f64_deadzone(
    d_plus: f64,
    d_minus: f64,
    v: f64,
    u: *mut f64,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { deadzone::<f64>(d_plus, d_minus, v, u) }
}

/// As `dz_f32_default_config`, in `double` (`α_min` = `DBL_EPSILON`).
#[no_mangle]
pub extern "C" fn dz_f64_default_config() -> DzConfigF64 {
    default_config::<f64>()
}
