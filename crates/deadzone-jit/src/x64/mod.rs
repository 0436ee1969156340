//! The x86-64 back end (System V calling convention), assembled by dynasm-rs.
//!
//! The function made is `extern "C" fn(x: *const f64, out: *mut f64)`:
//!
//! ```text
//! push rbx                      ; rbx (callee-saved) keeps `out` across calls
//! mov  rbx, rsi
//! sub  rsp, frame               ; a slot for every register: register r at [rsp + 8r]
//! movsd xmm(2+i), [rdi + 8i]    ; each variable i into its register
//! …                             ; the program, through xmm0 (the accumulator) and xmm1
//! movsd [rbx + 8k], xmm0        ; output k
//! add  rsp, frame
//! pop  rbx
//! ret
//! ```
//!
//! Registers `0..14` of the program live in `xmm2..xmm15`, the others in their frame slots.
//! A call may change every `xmm` register, so before one the values still read after it
//! ([`Emitter::finish`] knows the whole program, and so which) are written to their slots,
//! and after it they are read from there until stored again. A value therefore goes
//! through memory only across a call or beyond the fourteenth register, not between two
//! operations, which would put a store and a load on the chain of every dependent one.
//!
//! At entry `rsp ≡ 8 (mod 16)`; after `push rbx` and a frame rounded up to 16 bytes it is
//! aligned, as a call needs. The constants, and the masks of `neg` (the sign bit) and `abs`
//! (all but the sign bit), follow the code, read RIP-relative. The accumulator remembers which
//! register it holds after a store, so that the next operation on that value does not copy
//! it again.
//!
//! The function made and its call are in `function`; the steps of a program as the
//! [`Builder`](crate::Builder) gives them in `step`, recorded by the `emitter`, which knows
//! the whole program when it finishes; their machine code, and where each register's value
//! is, in `code`.

mod code;
mod emitter;
mod function;
mod step;

pub(crate) use emitter::Emitter;
pub use function::Function;

/// Whether this target has a back end: yes (the cfg of `lib.rs` chose this module).
pub const SUPPORTED: bool = true;
