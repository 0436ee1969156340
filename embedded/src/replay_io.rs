//! What the QEMU replays (`src/bin/replay.rs`: recorded states; `src/bin/replay_counts.rs`
//! and `replay_ekf.rs`: recorded encoder counts) share: the sequence's words, the design in
//! its header, the output over semihosting in blocks, the instruction count by SysTick, and
//! the exit code. Formats:
//! `crates/deadzone-ffi/tests/common/sequence.rs` and `…/counts.rs`.

use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_semihosting::{debug, hio};
use deadzone_core::{Controller, Deadzone, Mode, WidthEstimator};

/// The design both formats' headers carry in words 4 to `12 + 2ρ`: `T_s`, `α_min`, `Γ`,
/// `k_e`, `d̂(0)`, the deadzone's widths `d₊`, `d₋`, `F`, `Pb`; built into the adaptive
/// controller and the deadzone they describe.
pub struct Recorded<const R: usize> {
    /// `T_s` \[s\].
    pub ts: f32,
    /// The plant's deadzone.
    pub deadzone: Deadzone<f32>,
    /// The controller of the recorded gains, at `d̂(0)`.
    pub controller: Controller<f32, R>,
}

/// [`Recorded`] from the header of `seq` (a failed exit, with the reason, when the core
/// refuses a value).
pub fn recorded<const R: usize>(seq: &[u8], out: &mut Out) -> Recorded<R> {
    let real = |i: usize| real(seq, i);
    let (ts, alpha_min) = (real(4), real(5));
    let (gamma, k_e) = ([real(6), real(7)], real(8));
    let (dhat0, d) = ([real(9), real(10)], [real(11), real(12)]);
    let f: [f32; R] = core::array::from_fn(|i| real(13 + i));
    let pb: [f32; R] = core::array::from_fn(|i| real(13 + R + i));
    let (Ok(est), Ok(deadzone)) = (WidthEstimator::new(gamma, k_e), Deadzone::new(d[0], d[1]))
    else {
        out.fail(b"invalid parameters in the sequence");
    };
    let Ok(controller) = Controller::<f32, R>::builder(f, pb)
        .mode(Mode::Adaptive(est))
        .dhat0(dhat0)
        .alpha_min(alpha_min)
        .build()
    else {
        out.fail(b"invalid gains in the sequence");
    };
    Recorded {
        ts,
        deadzone,
        controller,
    }
}

/// The 32-bit little-endian word `i` of `bytes` (`None` past the end).
pub fn word(bytes: &[u8], i: usize) -> Option<u32> {
    let b = bytes.get(4 * i..4 * i + 4)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// The word `i` as the bits of an `f32` (0 past the end).
pub fn real(bytes: &[u8], i: usize) -> f32 {
    f32::from_bits(word(bytes, i).unwrap_or(0))
}

/// Lines are collected here and written to the host in blocks (one semihosting call each).
pub struct Out {
    buf: [u8; 4096],
    len: usize,
    host: hio::HostStream,
}

impl Out {
    /// The host's stdout, or the failed exit when there is none.
    pub fn open() -> Self {
        let Ok(host) = hio::hstdout() else {
            exit(false)
        };
        Out {
            buf: [0; 4096],
            len: 0,
            host,
        }
    }

    pub fn push(&mut self, s: &[u8]) {
        if self.len + s.len() > self.buf.len() {
            self.flush();
        }
        self.buf[self.len..self.len + s.len()].copy_from_slice(s);
        self.len += s.len();
    }

    /// `x` as 8 lowercase hexadecimal digits.
    pub fn hex(&mut self, x: u32) {
        let mut b = [0u8; 8];
        for (i, c) in b.iter_mut().enumerate() {
            let n = (x >> (28 - 4 * i)) & 0xf;
            *c = if n < 10 {
                b'0' + n as u8
            } else {
                b'a' + n as u8 - 10
            };
        }
        self.push(&b);
    }

    /// The bits of `values` in hexadecimal, separated by spaces, and a newline.
    pub fn hex_line(&mut self, values: &[f32]) {
        for (i, x) in values.iter().enumerate() {
            if i > 0 {
                self.push(b" ");
            }
            self.hex(x.to_bits());
        }
        self.push(b"\n");
    }

    pub fn dec(&mut self, mut x: u64) {
        let mut b = [0u8; 20];
        let mut i = b.len();
        loop {
            i -= 1;
            b[i] = b'0' + (x % 10) as u8;
            x /= 10;
            if x == 0 {
                break;
            }
        }
        self.push(&b[i..]);
    }

    pub fn flush(&mut self) {
        let _ = self.host.write_all(&self.buf[..self.len]);
        self.len = 0;
    }

    /// Prints `replay: why` and exits with the failure code.
    pub fn fail(&mut self, why: &[u8]) -> ! {
        self.push(b"replay: ");
        self.push(why);
        self.push(b"\n");
        self.flush();
        exit(false)
    }

    /// The `CYCLES` line: SysTick ticks per 1000 instructions and over every step; the host
    /// divides them.
    pub fn cycles(&mut self, clock: &Ticks, step_ticks: u64, steps: usize) {
        self.push(b"CYCLES ticks_per_1000_instructions ");
        self.dec(u64::from(clock.per_1000));
        self.push(b" step_ticks_total ");
        self.dec(step_ticks);
        self.push(b" steps ");
        self.dec(steps as u64);
        self.push(b"\n");
    }
}

/// SysTick as a clock of instructions: run under `-icount shift=0` (one instruction = 1 ns of
/// virtual time), a block of 1000 `nop`s calibrates the ticks per instruction, and the ticks
/// of an empty measurement are subtracted from each one.
pub struct Ticks {
    empty: u32,
    per_1000: u32,
}

impl Ticks {
    /// Starts SysTick (free-running, 24 bits, core clock) and calibrates it.
    pub fn start(syst: &mut SYST) -> Self {
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(0x00ff_ffff);
        syst.clear_current();
        syst.enable_counter();
        let t0 = SYST::get_current();
        let t1 = SYST::get_current();
        let empty = elapsed(t0, t1);
        let t0 = SYST::get_current();
        nops_1000();
        let t1 = SYST::get_current();
        let per_1000 = elapsed(t0, t1).saturating_sub(empty);
        Self { empty, per_1000 }
    }

    /// The current SysTick value.
    #[inline(always)]
    pub fn now(&self) -> u32 {
        SYST::get_current()
    }

    /// The ticks from `start` to `end`, less those of an empty measurement.
    #[inline(always)]
    pub fn between(&self, start: u32, end: u32) -> u64 {
        u64::from(elapsed(start, end).saturating_sub(self.empty))
    }
}

/// SysTick ticks elapsed from `start` to `end` (a 24-bit down-counter).
fn elapsed(start: u32, end: u32) -> u32 {
    start.wrapping_sub(end) & 0x00ff_ffff
}

/// 1000 `nop` instructions in a row.
#[inline(never)]
fn nops_1000() {
    // SAFETY: `nop` reads and writes nothing; only time passes.
    unsafe { core::arch::asm!(".rept 1000", "nop", ".endr", options(nomem, nostack)) };
}

/// Ends the QEMU run with the exit code 0 (`ok`) or 1.
pub fn exit(ok: bool) -> ! {
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    // Only on hardware without a debugger does this return.
    loop {
        cortex_m::asm::wfi();
    }
}
