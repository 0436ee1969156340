//! The filtered backward difference of a measured angle (docs/sensing.md, "The difference
//! estimator").

use num_traits::Float;

use crate::Error;

/// The velocity of one measured channel `m_k` (an encoder's angle, in its units) by a
/// backward difference through a first-order low-pass at `ω_f`:
///
/// ```text
/// v_k = a v_{k−1} + (1 − a)(m_k − m_{k−1})/T_s,   a = exp(−ω_f T_s),   v_0 = 0
/// ```
///
/// with no update at `k = 0` (the first sample only starts the difference). The arithmetic is
/// exactly the formula read left to right, `a·v + ((1 − a)·(m_k − m_{k−1}))/T_s`, so that
/// another implementation of the same map gives the same bits.
///
/// ```
/// use deadzone_core::estimator::Difference;
/// let mut d = Difference::new(100.0f64, 1e-3).unwrap();
/// assert_eq!(d.update(0.5), 0.0); // k = 0
/// let a = (-0.1f64).exp();
/// assert_eq!(d.update(0.6), (1.0 - a) * (0.6 - 0.5) / 1e-3);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Difference<T> {
    a: T,
    ts: T,
    previous: Option<T>,
    v: T,
}

impl<T: Float> Difference<T> {
    /// The estimator of the filter bandwidth `ω_f > 0` \[rad/s\] at the control period
    /// `T_s > 0` \[s\], before its first sample.
    pub fn new(omega_f: T, ts: T) -> Result<Self, Error> {
        let omega_f = Error::check_positive("omega_f", omega_f, false)?;
        let ts = Error::check_positive("ts", ts, false)?;
        Ok(Self {
            a: (-(omega_f * ts)).exp(),
            ts,
            previous: None,
            v: T::zero(),
        })
    }

    /// The filter pole `a = exp(−ω_f T_s)`.
    pub fn pole(&self) -> T {
        self.a
    }

    /// `v_k` after the sample `m_k` \[units of `m` per second\].
    #[inline]
    pub fn update(&mut self, m: T) -> T {
        if let Some(previous) = self.previous {
            self.v = self.a * self.v + (T::one() - self.a) * (m - previous) / self.ts;
        }
        self.previous = Some(m);
        self.v
    }

    /// [`update`](Self::update) refusing, with the estimator unchanged, a NaN or infinite
    /// sample ([`Error::NonFinite`], `"m"`) and a velocity that overflows
    /// ([`Error::Overflow`], `"v"`).
    pub fn try_update(&mut self, m: T) -> Result<T, Error> {
        if let Some(e) = Error::non_finite("m", &[m], false) {
            return Err(e);
        }
        let before = *self;
        let v = self.update(m);
        if let Some(e) = Error::overflow("v", &[v], false) {
            *self = before;
            return Err(e);
        }
        Ok(v)
    }

    /// The last `v_k` (0 before the second sample).
    pub fn velocity(&self) -> T {
        self.v
    }

    /// Back to the state before the first sample.
    pub fn reset(&mut self) {
        self.previous = None;
        self.v = T::zero();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The map written out for three samples: a sign error in either term, or an update at
    /// `k = 0`, changes these numbers.
    #[test]
    fn follows_the_definition() {
        let (wf, ts) = (500.0f64, 1e-3);
        let a = (-wf * ts).exp();
        let mut d = Difference::new(wf, ts).unwrap();
        let m = [0.1, 0.25, 0.2];
        assert_eq!(d.update(m[0]), 0.0);
        let v1 = a * 0.0 + (1.0 - a) * (m[1] - m[0]) / ts;
        assert_eq!(d.update(m[1]), v1);
        assert!(v1 > 0.0);
        let v2 = a * v1 + (1.0 - a) * (m[2] - m[1]) / ts;
        assert_eq!(d.update(m[2]), v2);
        d.reset();
        assert_eq!(d.update(3.0), 0.0);
    }

    /// A ramp of slope `c` is followed: `v_k → c` geometrically with the pole `a`.
    #[test]
    fn converges_on_a_ramp() {
        let mut d = Difference::new(200.0f32, 1e-3).unwrap();
        let mut v = 0.0;
        for k in 0..200 {
            v = d.update(2.0 * k as f32 * 1e-3);
        }
        assert!((v - 2.0).abs() < 1e-3, "{v}");
    }

    #[test]
    fn try_update_refuses_and_keeps_the_state() {
        let mut d = Difference::new(100.0f32, 1e-3).unwrap();
        d.try_update(1.0).unwrap();
        let before = d;
        assert!(matches!(
            d.try_update(f32::NAN),
            Err(Error::NonFinite { signal: "m", .. })
        ));
        assert!(matches!(
            d.try_update(3e38),
            Err(Error::Overflow { signal: "v", .. })
        ));
        assert_eq!(d, before);
        let mut e = before;
        assert_eq!(d.try_update(1.5).unwrap(), e.update(1.5));
    }

    #[test]
    fn refuses_bad_parameters() {
        assert!(Difference::new(0.0f64, 1e-3).is_err());
        assert!(Difference::new(100.0f64, -1e-3).is_err());
        assert!(Difference::new(f64::NAN, 1e-3).is_err());
    }
}
