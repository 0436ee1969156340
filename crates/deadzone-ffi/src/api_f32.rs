//! The `extern "C"` functions in `float` (`dz_f32_*`).

use crate::handle::DzControllerF32;
use crate::handle::{deadzone, default_config, dhat, init, last_error, set_dhat, step};
use crate::status::{check_ptr, DzStatus};
use crate::types::{DzConfigF32, DzMeasurementF32, DzStepF32};

/// Fills `*handle` with a controller built from `*config`. On an error the handle is left
/// unusable (`DZ_STATUS_NOT_INITIALIZED` from then on), unless the error is a null or
/// misaligned `handle`, which is not touched.
///
/// # Safety
/// `handle` and `config` are null or point to valid, aligned objects of their types.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_init(
    handle: *mut DzControllerF32,
    config: *const DzConfigF32,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { init::<f32>(handle.cast(), config) }
}

/// One control step with period `ts` seconds: writes `*out` (unless `out` is null) and
/// advances `d̂` (adaptive mode). On an error the controller is unchanged, `*out` is not
/// written, and `dz_f32_last_error` says why: output a safe command (zero torque) and go on
/// with the next sample.
///
/// # Safety
/// Each pointer is null or points to a valid, aligned object of its type.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_step(
    handle: *mut DzControllerF32,
    m: *const DzMeasurementF32,
    ts: f32,
    out: *mut DzStepF32,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { step::<f32>(handle.cast(), m, ts, out) }
}

/// Writes the current width estimates `d̂ = [d̂₊, d̂₋]` (those the next step uses) to
/// `out[0]`, `out[1]`.
///
/// # Safety
/// `handle` is null or valid; `out` is null or points to two writable floats.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_dhat(handle: *mut DzControllerF32, out: *mut f32) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { dhat::<f32>(handle.cast(), out) }
}

/// Overwrites the width estimates (a restart from stored values); refused, keeping the
/// current ones, when either is not finite, is negative, or exceeds `d_max` with bounds on.
///
/// # Safety
/// `handle` is null or points to a valid handle.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_set_dhat(
    handle: *mut DzControllerF32,
    d_plus: f32,
    d_minus: f32,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { set_dhat::<f32>(handle.cast(), d_plus, d_minus) }
}

/// Writes the error of this handle's last call that failed (`init`, `step`, `set_dhat`) in
/// words, NUL-terminated, into `buf[0..len]` (e.g. `xi[2] is not finite (got NaN)`, or after
/// a refused init the field it refused); an empty string when the last call succeeded (a
/// success clears it). After a failed init the handle refuses every other call with
/// `DZ_STATUS_NOT_INITIALIZED`. `DZ_STATUS_TRUNCATED` when `len` was too small (the start is
/// kept).
///
/// # Safety
/// `handle` is null or valid; `buf` is null or points to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_last_error(
    handle: *mut DzControllerF32,
    buf: *mut core::ffi::c_char,
    len: usize,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { last_error::<f32>(handle.cast(), buf, len) }
}

/// `*u = N(v)`, the deadzone with breakpoints `+d_plus`, `−d_minus` (eq. (10)): `v − d₊`
/// above, `v + d₋` below, 0 between. For logging and simulation: on a machine the deadzone
/// is in the drive.
///
/// # Safety
/// `u` is null or points to a writable float.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_deadzone(
    d_plus: f32,
    d_minus: f32,
    v: f32,
    u: *mut f32,
) -> DzStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe { deadzone::<f32>(d_plus, d_minus, v, u) }
}

/// A configuration with the builder's defaults: `rho` = 1, zero gains (fill `f`, `pb`),
/// `DZ_MODE_OFF`, `d̂(0)` = 0, no bounds, `α_min` = `FLT_EPSILON`.
#[no_mangle]
pub extern "C" fn dz_f32_default_config() -> DzConfigF32 {
    default_config::<f32>()
}

/// `*s = sin x`, `*c = cos x` (`x` in rad) by `libm`'s `sinf` and `cosf`: the functions
/// the Rust firmware's closed forms use (`embedded/src/arm.rs`), so that the same forms
/// written in C compute the same bits, on a board without a C math library too. A NaN or
/// infinite `x` is refused (`DZ_STATUS_NON_FINITE`).
///
/// # Safety
/// `s` and `c` are null or point to writable floats.
#[no_mangle]
pub unsafe extern "C" fn dz_f32_sin_cos(x: f32, s: *mut f32, c: *mut f32) -> DzStatus {
    if let Err(e) = check_ptr(s).and_then(|()| check_ptr(c)) {
        return e;
    }
    if !x.is_finite() {
        return DzStatus::NonFinite;
    }
    // SAFETY: `s` and `c` are non-null, aligned and writable (checked, and the contract).
    unsafe {
        s.write(libm::sinf(x));
        c.write(libm::cosf(x));
    }
    DzStatus::Ok
}
