//! What every handle in caller memory holds, whatever object it is (a controller, an
//! estimator, a drive): a tag that `dz_*_init` writes, the object (none after an init that
//! failed), and the error of the last call that failed (cleared by one that succeeds); and
//! the generic operations on it behind the `extern "C"` functions.

use core::fmt::Write as _;

use deadzone_core::Error;

use crate::status::{check_ptr, DzStatus};

/// An object a handle holds, with the 64-bit tag that marks a handle of its type filled by
/// its init ("DZ", the object's letters and the scalar's width).
pub(crate) trait Held: Sized {
    const TAG: u64;
}

/// The contents of a handle of `X`. `repr(C)`: the tag is the first 8 bytes of every handle,
/// whatever it holds, so a handle of one type is never taken for another.
#[repr(C)]
pub(crate) struct Slot<X> {
    tag: u64,
    inner: Option<X>,
    last_error: Option<Error>,
}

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

impl<X: Held> Slot<X> {
    /// The slot of a handle filled by the init of `X`, or why not.
    ///
    /// # Safety
    /// `h` is null or points to a handle of `X` (at least `size_of::<Slot<X>>()` bytes,
    /// aligned to 8, asserted where each handle type is declared) valid for reads and
    /// writes, not aliased during the call.
    pub(crate) unsafe fn of<'a>(h: *mut u8) -> Result<&'a mut Self, DzStatus> {
        check_ptr(h.cast::<u64>())?;
        let p = h.cast::<Self>();
        // SAFETY: `h` is non-null, aligned and valid (checked, and the caller's contract);
        // the tag is its first 8 bytes, plain bytes, so reading it is defined whatever the
        // handle holds.
        let tag = unsafe { core::ptr::addr_of!((*p).tag).read() };
        if tag != X::TAG {
            return Err(DzStatus::NotInitialized);
        }
        // SAFETY: only `fill` writes this tag, and it writes a whole valid `Slot<X>` with it.
        Ok(unsafe { &mut *p })
    }

    /// Marks the handle unusable before an init reads its arguments (a failed init must not
    /// leave an old object behind). `Err` for a null or misaligned handle, left untouched.
    ///
    /// # Safety
    /// As [`of`](Self::of), for writes.
    pub(crate) unsafe fn clear(h: *mut u8) -> Result<(), DzStatus> {
        check_ptr(h.cast::<u64>())?;
        // SAFETY: non-null, aligned and valid for writes (checked, and the contract).
        unsafe { core::ptr::addr_of_mut!((*h.cast::<Self>()).tag).write(0) };
        Ok(())
    }

    /// Writes the outcome of an init into a handle that [`clear`](Self::clear) accepted: the
    /// object, or no object and the error (the handle then refuses every call but
    /// `last_error` with `DZ_STATUS_NOT_INITIALIZED`).
    ///
    /// # Safety
    /// As [`clear`](Self::clear), which returned `Ok` for `h`.
    pub(crate) unsafe fn fill(h: *mut u8, built: Result<X, (DzStatus, Error)>) -> DzStatus {
        let (inner, status, last_error) = match built {
            Ok(x) => (Some(x), DzStatus::Ok, None),
            Err((status, e)) => (None, status, Some(e)),
        };
        // SAFETY: `h` is valid for writes of a `Slot<X>` (size and alignment asserted).
        unsafe {
            h.cast::<Self>().write(Self {
                tag: X::TAG,
                inner,
                last_error,
            })
        };
        status
    }

    /// The object of a handle whose init succeeded.
    pub(crate) fn get(&mut self) -> Result<&mut X, DzStatus> {
        self.inner.as_mut().ok_or(DzStatus::NotInitialized)
    }

    /// `status` of a call, recording its error (or clearing the last one on success).
    pub(crate) fn outcome(&mut self, result: Result<(), Error>) -> DzStatus {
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

    /// Records `e` and returns `status`: a refusal before the object is reached.
    pub(crate) fn refuse(&mut self, status: DzStatus, e: Error) -> DzStatus {
        self.last_error = Some(e);
        status
    }

    /// Runs `f` on the object of the handle `h` and records its outcome.
    ///
    /// # Safety
    /// As [`of`](Self::of).
    pub(crate) unsafe fn with(h: *mut u8, f: impl FnOnce(&mut X) -> Result<(), Error>) -> DzStatus {
        // SAFETY: the caller's contract.
        let slot = match unsafe { Self::of(h) } {
            Ok(s) => s,
            Err(s) => return s,
        };
        let result = match slot.get() {
            Ok(x) => f(x),
            Err(s) => return s,
        };
        slot.outcome(result)
    }

    /// Writes the last error in words into `buf[0..len]`, NUL-terminated.
    ///
    /// # Safety
    /// `h` as [`of`](Self::of); `buf` null or `len` writable bytes.
    pub(crate) unsafe fn last_error(
        h: *mut u8,
        buf: *mut core::ffi::c_char,
        len: usize,
    ) -> DzStatus {
        // SAFETY: the caller's contract.
        let slot = match unsafe { Self::of(h) } {
            Ok(s) => s,
            Err(s) => return s,
        };
        if buf.is_null() {
            return DzStatus::NullPointer;
        }
        if len == 0 {
            return DzStatus::Truncated;
        }
        // SAFETY: `buf` points to `len` writable bytes (the contract); `u8` and `c_char`
        // have the same size and alignment.
        let bytes = unsafe { core::slice::from_raw_parts_mut(buf.cast::<u8>(), len) };
        let mut w = CBuf {
            buf: bytes,
            at: 0,
            truncated: false,
        };
        if let Some(e) = slot.last_error {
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
}
