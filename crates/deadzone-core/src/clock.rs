//! Time on a sampled controller as an integer count of control periods, as a firmware keeps it.

use num_traits::Float;

use crate::Error;

/// The time of a controller sampled every `T_s` seconds as the integer `k` of `t_k = k T_s`,
/// and the phase of a periodic reference of `period_ticks` periods as `k mod period_ticks`.
///
/// Adding `T_s` to a floating-point time loses it: in `f32` at 1 kHz, `t += 1e-3` is
/// 70 s behind after one hour, and from `t = 2¹⁵ s` (9.1 h) on `t + 1e-3` rounds back to
/// `t`, so time stops. Counting ticks is exact (a `u64` at 1 kHz lasts 584 million years),
/// and a periodic signal is evaluated at its phase time `(k mod P)·T_s ∈ [0, P·T_s)`,
/// which keeps full precision however long the controller runs.
///
/// ```
/// use deadzone_core::TickClock;
/// // r_d(t) = a sin(2π t / 18 s) sampled at 1 kHz: 18 000 ticks a period.
/// let mut clock = TickClock::new(18_000).unwrap();
/// for _ in 0..36_001 {
///     clock.advance();
/// }
/// assert_eq!(clock.ticks(), 36_001);
/// assert_eq!(clock.phase_ticks(), 1);
/// assert_eq!(clock.phase_time(1e-3f32), 1e-3);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TickClock {
    ticks: u64,
    period_ticks: u64,
}

impl TickClock {
    /// A clock at `k = 0` for a periodic reference of `period_ticks > 0` control periods.
    pub fn new(period_ticks: u64) -> Result<Self, Error> {
        if period_ticks == 0 {
            return Err(Error::InvalidParameter {
                field: "period_ticks",
                expected: "a whole number of control periods > 0",
                value: 0.0,
            });
        }
        Ok(Self {
            ticks: 0,
            period_ticks,
        })
    }

    /// One control period later: `k ← k + 1`.
    #[inline]
    pub fn advance(&mut self) {
        self.ticks = self.ticks.wrapping_add(1);
    }

    /// `k`, the control periods since start.
    #[inline]
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// The reference period in control periods.
    pub fn period_ticks(&self) -> u64 {
        self.period_ticks
    }

    /// `k mod period_ticks`: where in its period the reference is.
    #[inline]
    pub fn phase_ticks(&self) -> u64 {
        self.ticks % self.period_ticks
    }

    /// The phase time `(k mod P) · T_s` in seconds, in `[0, P·T_s)`: the time to evaluate a
    /// reference of period `P·T_s` at (one rounding of a product, at any `k`).
    #[inline]
    pub fn phase_time<T: Float>(&self, ts: T) -> T {
        T::from(self.phase_ticks()).unwrap_or_else(T::nan) * ts
    }

    /// The elapsed time `k · T_s` in seconds, for logs (in `f32` it resolves 2 ms only after
    /// 4.6 h; use [`ticks`](Self::ticks) or [`phase_time`](Self::phase_time) for control).
    pub fn elapsed<T: Float>(&self, ts: T) -> T {
        T::from(self.ticks).unwrap_or_else(T::nan) * ts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ten hours at 1 kHz: the tick clock's phase, and the reference computed from it, are
    /// exact, while an `f32` time accumulated by `t += T_s` stops at 2¹⁵ s and is 3232 s late.
    #[test]
    fn ten_hours_at_1_khz_do_not_drift() {
        const TS: f32 = 1e-3;
        const PERIOD: u64 = 18_000; // 18 s
        let amp = 625.0f32;
        let r_d = |t: f32| amp * (t * (2.0 * core::f32::consts::PI / 18.0)).sin();
        let mut clock = TickClock::new(PERIOD).unwrap();
        let mut t_acc = 0.0f32;
        let one_hour = 3_600_000u64;
        let ten_hours_and_a_bit = 10 * one_hour + 4_321;
        let mut lag_at_one_hour = 0.0;
        for k in 1..=ten_hours_and_a_bit {
            clock.advance();
            t_acc += TS;
            if k == one_hour {
                lag_at_one_hour = 3600.0 - f64::from(t_acc);
            }
        }
        let k = ten_hours_and_a_bit;
        assert_eq!(clock.ticks(), k);
        assert_eq!(clock.phase_ticks(), k % PERIOD);
        // The exact time and reference, in f64 from the integer k.
        let t_exact = k as f64 * 1e-3;
        let r_exact = 625.0 * (t_exact * (2.0 * core::f64::consts::PI / 18.0)).sin();
        let r_tick = f64::from(r_d(clock.phase_time(TS)));
        assert!(
            (r_tick - r_exact).abs() < 1e-3,
            "tick clock: r_d = {r_tick}, exact {r_exact}"
        );
        assert!((clock.elapsed(1e-3f64) - t_exact).abs() < 1e-9);
        // The accumulated f32 time: about 70 s behind after an hour, stuck at 2^15 s.
        assert!(lag_at_one_hour > 60.0, "lag after 1 h: {lag_at_one_hour} s");
        assert_eq!(t_acc, 32768.0);
        assert_eq!(t_acc + TS, t_acc, "f32 time has stopped");
        let r_acc = f64::from(r_d(t_acc));
        assert!(
            (r_acc - r_exact).abs() > 100.0,
            "the accumulated time gives r_d = {r_acc}, exact {r_exact}"
        );
    }

    #[test]
    fn rejects_a_zero_period() {
        assert!(matches!(
            TickClock::new(0),
            Err(Error::InvalidParameter {
                field: "period_ticks",
                ..
            })
        ));
    }
}
