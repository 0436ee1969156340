//! The controller handle in caller memory, what it holds, and the generic operations on it
//! behind the `extern "C"` functions.

use core::mem::{align_of, size_of};

use deadzone_core::{AnyDegree, Crisp, Deadzone, Error, Mode, WidthEstimator};

use crate::slot::{Held, Slot};
use crate::status::{check_ptr, DzMode, DzStatus};
use crate::types::{first, DzConfig, DzMeasurement, DzStep, Scalar};
use crate::DZ_CONTROLLER_SIZE;
use crate::DZ_MAX_RHO;

/// An `f32` controller handle: opaque storage in the caller's memory, filled by
/// `dz_f32_init`. Declare it as a static, global or local variable; copying the bytes
/// copies the controller.
#[repr(C, align(8))]
pub struct DzControllerF32 {
    /// Private: read and written by the library only.
    pub opaque: [u8; DZ_CONTROLLER_SIZE],
}

/// An `f64` controller handle (see `DzControllerF32`), filled by `dz_f64_init`.
#[repr(C, align(8))]
pub struct DzControllerF64 {
    /// Private: read and written by the library only.
    pub opaque: [u8; DZ_CONTROLLER_SIZE],
}

impl DzControllerF32 {
    /// An empty (not initialized) handle, for Rust callers and tests.
    pub const fn new() -> Self {
        Self {
            opaque: [0; DZ_CONTROLLER_SIZE],
        }
    }
}

impl Default for DzControllerF32 {
    fn default() -> Self {
        Self::new()
    }
}

impl DzControllerF64 {
    /// An empty (not initialized) handle, for Rust callers and tests.
    pub const fn new() -> Self {
        Self {
            opaque: [0; DZ_CONTROLLER_SIZE],
        }
    }
}

impl Default for DzControllerF64 {
    fn default() -> Self {
        Self::new()
    }
}

/// The controller, of the relative degree of the configuration: the core's one dispatch over
/// the sizes, with crisp memberships.
type Inner<T> = AnyDegree<T, Crisp>;

impl<T: Scalar> Held for Inner<T> {
    const TAG: u64 = T::TAG;
}

/// What a handle holds.
type State<T> = Slot<Inner<T>>;

const _: () = assert!(size_of::<State<f64>>() <= DZ_CONTROLLER_SIZE);
const _: () = assert!(size_of::<State<f32>>() <= DZ_CONTROLLER_SIZE);
const _: () = assert!(align_of::<State<f64>>() <= align_of::<DzControllerF64>());
const _: () = assert!(align_of::<State<f32>>() <= align_of::<DzControllerF32>());

/// The controller of a configuration whose `rho` is in 1 to `DZ_MAX_RHO` (checked by `init`).
fn build<T: Scalar>(c: &DzConfig<T>) -> Result<Inner<T>, Error> {
    let mode = match c.mode {
        DzMode::Off => Mode::Off,
        DzMode::Fixed => Mode::Fixed,
        DzMode::Adaptive => {
            let est = WidthEstimator::new(c.gamma, c.k_e)?;
            Mode::Adaptive(if c.use_bounds != 0 {
                est.with_bounds(c.d_max)?
            } else {
                est
            })
        }
    };
    let rho = c.rho as usize;
    AnyDegree::new(
        first(&c.f, rho),
        first(&c.pb, rho),
        Crisp,
        mode,
        c.dhat0,
        c.alpha_min,
    )
}

/// # Safety
/// See `dz_f32_init`.
pub(crate) unsafe fn init<T: Scalar>(handle: *mut u8, config: *const DzConfig<T>) -> DzStatus {
    // SAFETY: the caller's contract; a failed init is unusable from here on.
    if let Err(s) = unsafe { State::<T>::clear(handle) } {
        return s;
    }
    if let Err(s) = check_ptr(config) {
        return s;
    }
    // SAFETY: `config` is non-null, aligned and valid (checked, and the contract). `mode`
    // is read as a plain integer first: a value that is no `DzMode` must not be read as one.
    let raw_mode = unsafe { core::ptr::addr_of!((*config).mode).cast::<u32>().read() };
    let built = if raw_mode > DzMode::Adaptive as u32 {
        Err((
            DzStatus::InvalidMode,
            Error::InvalidParameter {
                field: "mode",
                expected: "DZ_MODE_OFF, DZ_MODE_FIXED or DZ_MODE_ADAPTIVE",
                value: f64::from(raw_mode),
            },
        ))
    } else {
        // SAFETY: as above, and `mode` holds a valid discriminant (checked).
        let c = unsafe { &*config };
        if c.rho == 0 || c.rho as usize > DZ_MAX_RHO {
            Err((
                DzStatus::InvalidRho,
                Error::UnsupportedDegree {
                    len: c.rho as usize,
                },
            ))
        } else {
            build(c).map_err(|e| (DzStatus::from(e), e))
        }
    };
    // SAFETY: `clear` accepted the handle.
    unsafe { State::<T>::fill(handle, built) }
}

/// # Safety
/// See `dz_f32_step`.
pub(crate) unsafe fn step<T: Scalar>(
    handle: *mut u8,
    m: *const DzMeasurement<T>,
    ts: T,
    out: *mut DzStep<T>,
) -> DzStatus {
    // SAFETY: the caller's contract.
    let st = match unsafe { State::<T>::of(handle) } {
        Ok(st) => st,
        Err(s) => return s,
    };
    if let Err(s) = check_ptr(m) {
        return s;
    }
    if !out.is_null() && !out.is_aligned() {
        return DzStatus::Misaligned;
    }
    // SAFETY: `m` is non-null, aligned and valid (checked, and the contract).
    let m = unsafe { &*m };
    let inner = match st.get() {
        Ok(c) => c,
        Err(s) => return s,
    };
    let rho = inner.rho();
    let (xi, zm) = (first(&m.xi, rho), first(&m.zm, rho));
    let result = inner.step(xi, zm, m.alpha, m.beta, m.r_d, ts).map(|s| {
        if !out.is_null() {
            // SAFETY: `out` is non-null, aligned and valid for writes.
            unsafe { out.write(DzStep::from(s)) };
        }
    });
    st.outcome(result)
}

/// # Safety
/// See `dz_f32_dhat`.
pub(crate) unsafe fn dhat<T: Scalar>(handle: *mut u8, out: *mut T) -> DzStatus {
    // SAFETY: the caller's contract.
    let st = match unsafe { State::<T>::of(handle) } {
        Ok(st) => st,
        Err(s) => return s,
    };
    if let Err(s) = check_ptr(out) {
        return s;
    }
    let d = match st.get() {
        Ok(c) => c.dhat(),
        Err(s) => return s,
    };
    // SAFETY: `out` is non-null, aligned and points to two scalars (the contract).
    unsafe {
        out.write(d[0]);
        out.add(1).write(d[1]);
    }
    DzStatus::Ok
}

/// # Safety
/// See `dz_f32_set_dhat`.
pub(crate) unsafe fn set_dhat<T: Scalar>(handle: *mut u8, d_plus: T, d_minus: T) -> DzStatus {
    // SAFETY: the caller's contract.
    unsafe { State::<T>::with(handle, |c| c.set_dhat([d_plus, d_minus])) }
}

/// # Safety
/// See `dz_f32_last_error`.
pub(crate) unsafe fn last_error<T: Scalar>(
    handle: *mut u8,
    buf: *mut core::ffi::c_char,
    len: usize,
) -> DzStatus {
    // SAFETY: the caller's contract.
    unsafe { State::<T>::last_error(handle, buf, len) }
}

/// # Safety
/// See `dz_f32_deadzone`.
pub(crate) unsafe fn deadzone<T: Scalar>(d_plus: T, d_minus: T, v: T, u: *mut T) -> DzStatus {
    if let Err(s) = check_ptr(u) {
        return s;
    }
    match Deadzone::new(d_plus, d_minus) {
        Ok(dz) => {
            // SAFETY: `u` is non-null, aligned and writable (checked, and the contract).
            unsafe { u.write(dz.apply(v)) };
            DzStatus::Ok
        }
        Err(e) => DzStatus::from(e),
    }
}

pub(crate) fn default_config<T: Scalar>() -> DzConfig<T> {
    DzConfig {
        rho: 1,
        f: [T::zero(); DZ_MAX_RHO],
        pb: [T::zero(); DZ_MAX_RHO],
        mode: DzMode::Off,
        gamma: [T::zero(); 2],
        k_e: T::zero(),
        use_bounds: 0,
        d_max: [T::zero(); 2],
        dhat0: [T::zero(); 2],
        alpha_min: T::epsilon(),
    }
}
