//! The status codes of the interface, the compensation mode, and the pointer check.

use deadzone_core::Error;

/// The result of every function of the interface.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DzStatus {
    /// Success.
    Ok = 0,
    /// A pointer argument is null.
    NullPointer = 1,
    /// A pointer argument is not aligned for its type.
    Misaligned = 2,
    /// The handle was not filled by `dz_*_init` (or by the init of the other scalar type).
    NotInitialized = 3,
    /// `rho` is not in 1 to `DZ_MAX_RHO`.
    InvalidRho = 4,
    /// `mode` is not one of `DzMode`.
    InvalidMode = 5,
    /// A parameter is out of range (a non-finite gain, a negative `Γ`, `k_e`, bound or
    /// `α_min`, a non-positive `T_s`, a negative deadzone width); `dz_*_last_error` names it.
    InvalidParameter = 6,
    /// `|α| < α_min`: the linearizing law is singular at this sample.
    SingularAlpha = 7,
    /// A measurement or an input is NaN or infinite; `dz_*_last_error` names it (`xi[2]`,
    /// `alpha`, `m`, `phi[7]`, …).
    NonFinite = 8,
    /// Finite inputs gave a non-finite `w`, `v`, `σ`, `‖z̃‖` or `d̂`: the step is refused.
    Overflow = 9,
    /// The buffer given to `dz_*_last_error` was too small; it holds a truncated message.
    Truncated = 10,
    /// A size (`n` states of a Kalman filter, `m` channels of an update) is not in 1 to
    /// `DZ_MAX_STATES` / `DZ_MAX_CHANNELS`.
    InvalidSize = 11,
}

/// How the controller compensates the deadzone (`Mode` of `deadzone-core`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DzMode {
    /// No compensation: `v = w`.
    Off = 0,
    /// A fixed inverse `v = w + d̂ᵀX(w)` with `d̂ = dhat0`.
    Fixed = 1,
    /// The adaptive compensator: `d̂` tuned by the corrected law (34)/E6.
    Adaptive = 2,
}

impl From<Error> for DzStatus {
    fn from(e: Error) -> Self {
        match e {
            Error::InvalidParameter { .. } => DzStatus::InvalidParameter,
            Error::SingularAlpha { .. } => DzStatus::SingularAlpha,
            Error::NonFinite { .. } => DzStatus::NonFinite,
            Error::Overflow { .. } => DzStatus::Overflow,
            // `init` checks `rho` before building, and every slice passed is `rho` long.
            Error::UnsupportedDegree { .. } => DzStatus::InvalidRho,
            Error::WrongLength { .. } => DzStatus::InvalidParameter,
            // `Error` is non-exhaustive: a variant added later is still a refused input.
            _ => DzStatus::InvalidParameter,
        }
    }
}

/// `"ok"`, `"null pointer"`, …: a static, NUL-terminated description of a status code
/// (a `DzStatus`; an int, so that any value C passes is defined: unknown ones give
/// `"unknown status"`).
#[no_mangle]
pub extern "C" fn dz_status_str(status: i32) -> *const core::ffi::c_char {
    const ALL: [DzStatus; 12] = [
        DzStatus::Ok,
        DzStatus::NullPointer,
        DzStatus::Misaligned,
        DzStatus::NotInitialized,
        DzStatus::InvalidRho,
        DzStatus::InvalidMode,
        DzStatus::InvalidParameter,
        DzStatus::SingularAlpha,
        DzStatus::NonFinite,
        DzStatus::Overflow,
        DzStatus::Truncated,
        DzStatus::InvalidSize,
    ];
    let s: &'static core::ffi::CStr = match ALL.into_iter().find(|s| *s as i32 == status) {
        Some(DzStatus::Ok) => c"ok",
        Some(DzStatus::NullPointer) => c"null pointer",
        Some(DzStatus::Misaligned) => c"misaligned pointer",
        Some(DzStatus::NotInitialized) => c"controller handle not initialized by dz_*_init",
        Some(DzStatus::InvalidRho) => c"rho must be in 1 to DZ_MAX_RHO",
        Some(DzStatus::InvalidMode) => {
            c"mode must be DZ_MODE_OFF, DZ_MODE_FIXED or DZ_MODE_ADAPTIVE"
        }
        Some(DzStatus::InvalidParameter) => c"invalid parameter",
        Some(DzStatus::SingularAlpha) => c"alpha is singular (|alpha| < alpha_min)",
        Some(DzStatus::NonFinite) => c"a measurement is not finite",
        Some(DzStatus::Overflow) => c"overflow: the step is refused",
        Some(DzStatus::Truncated) => c"message truncated",
        Some(DzStatus::InvalidSize) => c"n or m must be in 1 to DZ_MAX_STATES or DZ_MAX_CHANNELS",
        None => c"unknown status",
    };
    s.as_ptr()
}

/// Checks that `p` is non-null and aligned for `T`.
pub(crate) fn check_ptr<T>(p: *const T) -> Result<(), DzStatus> {
    if p.is_null() {
        Err(DzStatus::NullPointer)
    } else if !p.is_aligned() {
        Err(DzStatus::Misaligned)
    } else {
        Ok(())
    }
}
