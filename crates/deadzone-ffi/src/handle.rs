//! The controller handle in caller memory, what it holds, and the generic operations on it
//! behind the `extern "C"` functions.

use core::fmt::Write as _;
use core::mem::{align_of, size_of};

use deadzone_core::{AnyDegree, Crisp, Deadzone, Error, Mode, WidthEstimator};

use crate::status::{check_ptr, DzMode, DzStatus};
use crate::types::{first, DzConfig, DzMeasurement, DzStep, Scalar};
use crate::DZ_CONTROLLER_SIZE;
use crate::DZ_MAX_RHO;

/// A `core::fmt::Write` into a byte buffer that keeps the first `len − 1` bytes and a NUL.
struct CBuf<'a> {
    buf: &'a mut [u8],
    at: usize,
    truncated: bool,
}

impl core::fmt::Write for CBuf<'_> {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        for &b in s.as_bytes() {
            if self.at + 1 < self.buf.len() {
                self.buf[self.at] = b;
                self.at += 1;
            } else {
                self.truncated = true;
            }
        }
        Ok(())
    }
}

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

/// What a handle holds: the tag, the controller (none after an init that failed), and the
/// error of the last call that failed (cleared by one that succeeds).
struct State<T> {
    tag: u64,
    inner: Option<Inner<T>>,
    last_error: Option<Error>,
}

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

impl<T: Scalar> State<T> {
    /// The state of an initialized handle, or why not.
    ///
    /// # Safety
    /// `h` is null or points to a handle of `T` (`DZ_CONTROLLER_SIZE` bytes, aligned to 8)
    /// valid for reads and writes, not aliased during the call.
    unsafe fn of<'a>(h: *mut u8) -> Result<&'a mut State<T>, DzStatus> {
        check_ptr(h.cast::<u64>())?;
        let p = h.cast::<State<T>>();
        // SAFETY: `h` is non-null, aligned and valid (checked, and the caller's contract);
        // the storage is at least as large and as aligned as `State<T>` (asserted above),
        // and its first 8 bytes are plain bytes, so reading the tag is defined whatever the
        // handle holds.
        let tag = unsafe { core::ptr::addr_of!((*p).tag).read() };
        if tag != T::TAG {
            return Err(DzStatus::NotInitialized);
        }
        // SAFETY: only `init` writes this tag, and it writes a whole valid `State<T>` with it.
        Ok(unsafe { &mut *p })
    }

    /// The controller of an initialized handle whose init succeeded.
    fn controller(&mut self) -> Result<&mut Inner<T>, DzStatus> {
        self.inner.as_mut().ok_or(DzStatus::NotInitialized)
    }

    /// `status` of a call, recording its error (or clearing the last one on success).
    fn outcome(&mut self, result: Result<(), Error>) -> DzStatus {
        match result {
            Ok(()) => {
                self.last_error = None;
                DzStatus::Ok
            }
            Err(e) => {
                self.last_error = Some(e);
                DzStatus::from(e)
            }
        }
    }
}

/// # Safety
/// See `dz_f32_init`.
pub(crate) unsafe fn init<T: Scalar>(handle: *mut u8, config: *const DzConfig<T>) -> DzStatus {
    if let Err(s) = check_ptr(handle.cast::<u64>()) {
        return s;
    }
    let p = handle.cast::<State<T>>();
    // SAFETY: `handle` is non-null, aligned and valid for writes (checked, and the caller's
    // contract); writing the tag first makes a failed init unusable.
    unsafe { core::ptr::addr_of_mut!((*p).tag).write(0) };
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
    // A handle whose init failed holds no controller but its error, for
    // `dz_*_last_error`; its other calls return `DZ_STATUS_NOT_INITIALIZED`.
    let (inner, status, last_error) = match built {
        Ok(inner) => (Some(inner), DzStatus::Ok, None),
        Err((status, e)) => (None, status, Some(e)),
    };
    // SAFETY: `p` is valid for writes of a `State<T>` (size and alignment asserted).
    unsafe {
        p.write(State {
            tag: T::TAG,
            inner,
            last_error,
        })
    };
    status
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
    let inner = match st.controller() {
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
    let d = match st.controller() {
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
    let st = match unsafe { State::<T>::of(handle) } {
        Ok(st) => st,
        Err(s) => return s,
    };
    let result = match st.controller() {
        Ok(c) => c.set_dhat([d_plus, d_minus]),
        Err(s) => return s,
    };
    st.outcome(result)
}

/// # Safety
/// See `dz_f32_last_error`.
pub(crate) unsafe fn last_error<T: Scalar>(
    handle: *mut u8,
    buf: *mut core::ffi::c_char,
    len: usize,
) -> DzStatus {
    // SAFETY: the caller's contract.
    let st = match unsafe { State::<T>::of(handle) } {
        Ok(st) => st,
        Err(s) => return s,
    };
    if buf.is_null() {
        return DzStatus::NullPointer;
    }
    if len == 0 {
        return DzStatus::Truncated;
    }
    // SAFETY: `buf` points to `len` writable bytes (the contract); `u8` and `c_char` have
    // the same size and alignment.
    let bytes = unsafe { core::slice::from_raw_parts_mut(buf.cast::<u8>(), len) };
    let mut w = CBuf {
        buf: bytes,
        at: 0,
        truncated: false,
    };
    if let Some(e) = st.last_error {
        let _ = write!(w, "{e}");
    }
    let (at, truncated) = (w.at, w.truncated);
    bytes[at] = 0;
    if truncated {
        DzStatus::Truncated
    } else {
        DzStatus::Ok
    }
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
