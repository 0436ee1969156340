//! A native function of the x86-64 back end ([`Function`]): its entry point in executable
//! memory, and its call.

use dynasmrt::ExecutableBuffer;

use crate::Error;

/// The entry point's type: the System V convention the code is written for, named
/// explicitly (the functions it calls are `extern "C"`, System V on the targets this back end
/// is built for).
pub(super) type Entry = unsafe extern "sysv64" fn(*const f64, *mut f64);

/// A native function made by a [`Builder`](crate::Builder): `out[..outputs] =
/// program(x[..vars])`. Immutable once made, so it may be shared by threads and called by
/// several at once (each call has its own frame).
pub struct Function {
    pub(super) entry: Entry,
    pub(super) vars: usize,
    pub(super) outputs: usize,
    /// The memory `entry` points into, executable and not writable; kept alive with it.
    pub(super) code: ExecutableBuffer,
}

impl core::fmt::Debug for Function {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Function")
            .field("vars", &self.vars)
            .field("outputs", &self.outputs)
            .field("bytes", &self.code.len())
            .finish()
    }
}

impl Function {
    /// Values the function reads.
    pub fn vars(&self) -> usize {
        self.vars
    }

    /// Values it writes.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// `out[..outputs] = program(x[..vars])`; the rest of `out` is left as it is.
    ///
    /// # Errors
    /// [`Error::Length`] when `x` or `out` is shorter than that.
    #[inline]
    pub fn call(&self, x: &[f64], out: &mut [f64]) -> Result<(), Error> {
        if x.len() < self.vars || out.len() < self.outputs {
            return Err(Error::Length {
                vars: self.vars,
                outputs: self.outputs,
                x: x.len(),
                out: out.len(),
            });
        }
        // SAFETY: `entry` points at the start of the code `Emitter` assembled into `code`,
        // which lives as long as `self`. That code reads `x[..vars]` and writes
        // `out[..outputs]` only (both lengths checked above), and otherwise touches only its
        // own frame (at most `MAX_FRAME` bytes, every register index checked by
        // `Checks`) and its constants; it keeps the stack aligned at its calls, which go only
        // to the safe `extern "C"` functions given to the builder, and restores `rbx` and
        // `rsp`, as the System V convention asks.
        unsafe { (self.entry)(x.as_ptr(), out.as_mut_ptr()) };
        Ok(())
    }
}
