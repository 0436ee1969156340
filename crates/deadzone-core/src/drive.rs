//! The drive between a controller's command and the actuator (docs/sensing.md, "The
//! drive"): a saturation and a computation delay of whole control periods.

use num_traits::Float;

use crate::Error;

/// The longest computation delay a [`Drive`] holds, in control periods.
pub const MAX_DRIVE_DELAY: usize = 8;

/// A drive that saturates the command, `|v| ≤ v_max`, and applies it `delay` control periods
/// after it was computed: the command of the samples of `k` is applied over
/// `[t_{k+delay}, t_{k+delay+1})`, and 0 before the first one arrives.
///
/// Both the simulated plant's drive and a controller's model of it (the robust mode's
/// observer and identifier, the Kalman filter's prediction) are this type, so the two agree
/// bit for bit. The default, [`Drive::ideal`], passes every command through unchanged.
///
/// ```
/// use deadzone_core::Drive;
/// let mut d = Drive::new(Some(1.0f64), 1).unwrap();
/// assert_eq!(d.command(0.5), 0.0); // nothing computed before k = 0
/// assert_eq!(d.command(3.0), 0.5);
/// assert_eq!(d.command(0.0), 1.0); // 3.0, saturated
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive<T> {
    v_max: Option<T>,
    delay: usize,
    queue: [T; MAX_DRIVE_DELAY + 1],
    k: usize,
}

impl<T: Float> Drive<T> {
    /// `|v| ≤ v_max` (`None`: no limit; else finite and `> 0`) and a delay of `delay ≤`
    /// [`MAX_DRIVE_DELAY`] control periods.
    pub fn new(v_max: Option<T>, delay: usize) -> Result<Self, Error> {
        if let Some(v) = v_max {
            Error::check_positive("v_max", v, false)?;
        }
        if delay > MAX_DRIVE_DELAY {
            return Err(Error::InvalidParameter {
                field: "delay",
                expected: "at most 8 control periods",
                value: delay as f64,
            });
        }
        Ok(Self {
            v_max,
            delay,
            queue: [T::zero(); MAX_DRIVE_DELAY + 1],
            k: 0,
        })
    }

    /// No saturation and no delay: every command applied as computed.
    pub fn ideal() -> Self {
        Self {
            v_max: None,
            delay: 0,
            queue: [T::zero(); MAX_DRIVE_DELAY + 1],
            k: 0,
        }
    }

    /// Whether it passes every command through unchanged.
    pub fn is_ideal(&self) -> bool {
        self.v_max.is_none() && self.delay == 0
    }

    /// The saturation `sat(v) = min(max(v, −v_max), v_max)`.
    #[inline]
    pub fn saturate(&self, v: T) -> T {
        match self.v_max {
            Some(m) => v.max(-m).min(m),
            None => v,
        }
    }

    /// The command `v_k` computed now goes in; out comes the command applied over the period
    /// that starts now, `sat(v_{k−delay})` (0 while `k < delay`).
    #[inline]
    pub fn command(&mut self, v: T) -> T {
        if self.is_ideal() {
            return v;
        }
        let len = self.delay + 1;
        self.queue[self.k % len] = self.saturate(v);
        let out = if self.k >= self.delay {
            self.queue[(self.k - self.delay) % len]
        } else {
            T::zero()
        };
        self.k += 1;
        out
    }

    /// The delay in control periods.
    pub fn delay(&self) -> usize {
        self.delay
    }

    /// The commands in flight: before the next [`command`](Self::command) (of instant `k`),
    /// the one applied over `[t_{k+j}, t_{k+j+1})`, `j < delay`, that is `sat(v_{k+j−delay})`
    /// (0 for an instant before the first command). What a predictor integrates its model
    /// over to see the state that the command computed now will act on.
    ///
    /// ```
    /// use deadzone_core::Drive;
    /// let mut d = Drive::new(None, 2).unwrap();
    /// d.command(0.5);
    /// d.command(0.7);
    /// // At k = 2: 0.5 is applied over [t_2, t_3), 0.7 over [t_3, t_4).
    /// assert_eq!((d.in_flight(0), d.in_flight(1)), (0.5, 0.7));
    /// ```
    #[inline]
    pub fn in_flight(&self, j: usize) -> T {
        if j >= self.delay || self.k + j < self.delay {
            return T::zero();
        }
        self.queue[(self.k + j - self.delay) % (self.delay + 1)]
    }

    /// Back to the state before the first command.
    pub fn reset(&mut self) {
        self.queue = [T::zero(); MAX_DRIVE_DELAY + 1];
        self.k = 0;
    }
}

impl<T: Float> Default for Drive<T> {
    fn default() -> Self {
        Self::ideal()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ideal_passes_through() {
        let mut d = Drive::<f64>::ideal();
        for v in [1e300, -3.0, 0.25] {
            assert_eq!(d.command(v), v);
        }
    }

    /// A delay of 2 and a limit of 1: the sequence written out.
    #[test]
    fn delays_and_saturates() {
        let mut d = Drive::new(Some(1.0f32), 2).unwrap();
        let out: [f32; 5] = core::array::from_fn(|k| d.command([0.5, -4.0, 0.2, 0.3, 0.0][k]));
        assert_eq!(out, [0.0, 0.0, 0.5, -1.0, 0.2]);
        d.reset();
        assert_eq!(d.command(0.7), 0.0);
    }

    /// What is in flight is what comes out next, in order; nothing before the first command.
    #[test]
    fn in_flight_is_what_comes_out_next() {
        let mut d = Drive::new(None, 3).unwrap();
        assert_eq!([0, 1, 2].map(|j| d.in_flight(j)), [0.0; 3]);
        let mut out = [0.0; 6];
        for (k, v) in [1.0, 2.0, 3.0, 4.0, 5.0, 6.0].into_iter().enumerate() {
            let ahead = [0, 1, 2].map(|j| d.in_flight(j));
            if k == 1 {
                assert_eq!(ahead, [0.0, 0.0, 1.0]);
            }
            out[k] = d.command(v);
            assert_eq!(out[k], ahead[0]);
        }
        assert_eq!(out, [0.0, 0.0, 0.0, 1.0, 2.0, 3.0]);
        assert_eq!([0, 1, 2].map(|j| d.in_flight(j)), [4.0, 5.0, 6.0]);
        assert_eq!(d.in_flight(3), 0.0);
    }

    #[test]
    fn refuses_bad_settings() {
        assert!(Drive::new(Some(0.0f64), 0).is_err());
        assert!(Drive::new(Some(f64::NAN), 0).is_err());
        assert!(Drive::<f64>::new(None, MAX_DRIVE_DELAY + 1).is_err());
        assert!(Drive::<f64>::new(None, MAX_DRIVE_DELAY).is_ok());
    }
}
