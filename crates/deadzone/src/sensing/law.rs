//! A controller that sees the plant through its sensors and drives it through its drive
//! ([`Sensed`]).

use deadzone_core::{Deadzone, Drive, ReferenceModel, MAX_DRIVE_DELAY, MAX_RELATIVE_DEGREE};

use super::channels::Sensors;
use super::ekf::Estimate;
use super::estimator::DifferenceEstimator;
use crate::plant::Linearization;
use crate::sim::{Command, ControlLaw, Reference, Sample, Sine};

/// The estimator a run's controller reads.
#[derive(Debug)]
pub enum StateEstimator<'a, const N: usize> {
    /// The exact state (the sensors are not read).
    Exact,
    /// The filtered difference.
    Difference(DifferenceEstimator<N>),
    /// A model-based estimator (the extended Kalman filter), of its own sizes.
    Model(Box<dyn Estimate<N> + 'a>),
}

/// What stands between the plant and a controller: the sensors, the estimator, the normal
/// form of the controller's model at the estimate, and the drive.
#[derive(Debug)]
pub struct Measured<'a, L, const N: usize> {
    /// The normal form of the nominal plant, evaluated at the estimate.
    pub linearization: &'a L,
    /// The sensors (on the true plant).
    pub sensors: Sensors,
    /// The estimator.
    pub estimator: StateEstimator<'a, N>,
    /// The drive (saturation and delay) the commands go through.
    pub drive: Drive<f64>,
    /// The input believed applied over the period that started at the last step.
    believed: f64,
    /// The prediction over the drive's delay (`[estimator] predict`), if asked for.
    ahead: Option<Ahead>,
    /// The width estimates of the last step (the deadzone the controller believes in).
    widths: [f64; 2],
}

/// What carries a controller's view to the instant its command arrives (`[estimator]
/// predict`, docs/sensing.md, "The drive's delay, predicted"): with a drive of delay `D`,
/// the command computed at `t_k` acts over `[t_{k+D}, t_{k+D+1})`, so the controller is
/// given, in place of `x̂_k`, `z_m,k` and `r_d(t_k)`,
///
/// ```text
/// x̂_{k+D|k} = the estimator's model from x̂_k over the D periods, the believed inputs
///             N_d̂(sat v_{k−D}), …, N_d̂(sat v_{k−1}) in flight held in turn
/// z_m,k+D   = RK4 of the reference model (32) from z_m,k, r_d at the stage times
/// r_d(t_{k+D}), t_{k+D} = (k + D) T_s
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Ahead {
    /// The reference model's gains `F` (the first `ρ` entries).
    pub f: [f64; MAX_RELATIVE_DEGREE],
    /// The reference input.
    pub reference: Sine,
    /// RK4 steps a period (the simulation's `sim.substeps`).
    pub substeps: usize,
}

impl Ahead {
    /// `(z_m,k+D, t_{k+D}, r_d(t_{k+D}))` from `z_m,k` at step `k`.
    fn reference_at<const R: usize>(
        &self,
        zm: [f64; R],
        k: usize,
        ts: f64,
        delay: usize,
    ) -> Result<([f64; R], f64, f64), deadzone_core::Error> {
        let model = ReferenceModel::new(core::array::from_fn(|i| self.f[i]))?;
        let h = ts / self.substeps as f64;
        let mut zm = zm;
        for j in k..k + delay {
            for sub in 0..self.substeps {
                let t = j as f64 * ts + sub as f64 * h;
                zm = model.rk4_step(&zm, t, h, |t| self.reference.r_d(t));
            }
        }
        let t = (k + delay) as f64 * ts;
        Ok((zm, t, self.reference.r_d(t)))
    }
}

impl<'a, L, const N: usize> Measured<'a, L, N> {
    /// The parts, before the first step.
    pub fn new(
        linearization: &'a L,
        sensors: Sensors,
        estimator: StateEstimator<'a, N>,
        drive: Drive<f64>,
    ) -> Self {
        Self {
            linearization,
            sensors,
            estimator,
            drive,
            believed: 0.0,
            ahead: None,
            widths: [0.0; 2],
        }
    }

    /// With the controller's view carried over the drive's delay (`[estimator] predict`).
    pub fn ahead(mut self, ahead: Ahead) -> Self {
        self.ahead = Some(ahead);
        self
    }
}

/// A controller `C` behind sensors, an estimator and a drive. At each control instant:
///
/// ```text
/// m_k = sensors(x_k);   x̂_k = estimator(m_k, û_{k−1});   (ξ̂, α̂, β̂) = T(x̂_k), α(x̂_k), β(x̂_k)
/// (v_k, w_k, d̂_k) = C(x̂_k, ξ̂, α̂, β̂, z_m,k, r_d);   v applied = drive(v_k)
/// û_k = N_{d̂_k}(v applied)        (the input the controller believes the plant gets)
/// ```
///
/// The command it returns is the one applied (`v` of the records: after the delay and the
/// saturation). Without a [`Measured`] (`None`), every sample and command passes through
/// untouched: the same bits as `C` alone.
#[derive(Debug)]
pub struct Sensed<'a, L, C, const N: usize> {
    inner: C,
    measured: Option<Box<Measured<'a, L, N>>>,
}

impl<'a, L, C, const N: usize> Sensed<'a, L, C, N> {
    /// `inner` behind `measured` (`None`: the exact state, an ideal drive).
    pub fn new(inner: C, measured: Option<Measured<'a, L, N>>) -> Self {
        Self {
            inner,
            measured: measured.map(Box::new),
        }
    }

    /// The controller.
    pub fn inner(&self) -> &C {
        &self.inner
    }
}

impl<L, C, const N: usize, const R: usize> ControlLaw<N, R> for Sensed<'_, L, C, N>
where
    L: Linearization<N, R>,
    C: ControlLaw<N, R, Output = Command, Error = deadzone_core::Error>,
{
    type Output = Command;
    type Error = deadzone_core::Error;

    #[inline(always)]
    fn step(&mut self, s: &Sample<'_, N, R>) -> Result<Command, deadzone_core::Error> {
        let Some(m) = self.measured.as_deref_mut() else {
            return self.inner.step(s);
        };
        let x_hat = match &mut m.estimator {
            StateEstimator::Exact => None,
            StateEstimator::Difference(d) => Some(d.estimate(&m.sensors.read(s.x))),
            StateEstimator::Model(e) => Some(e.estimate(&m.sensors.read(s.x), m.believed)?),
        };
        let out = match &x_hat {
            None => self.inner.step(s)?,
            Some(x_hat) => {
                let (x, t, zm, r_d) = match (&m.ahead, &m.estimator) {
                    (Some(a), StateEstimator::Model(e)) if m.drive.delay() > 0 => {
                        let delay = m.drive.delay().min(MAX_DRIVE_DELAY);
                        let widths = Deadzone::new(m.widths[0], m.widths[1])?;
                        let mut inputs = [0.0; MAX_DRIVE_DELAY];
                        for (j, u) in inputs.iter_mut().enumerate().take(delay) {
                            *u = widths.apply(m.drive.in_flight(j));
                        }
                        let (zm, t, r_d) = a.reference_at(s.zm, s.k, s.ts, delay)?;
                        (e.ahead(x_hat, &inputs[..delay]), t, zm, r_d)
                    }
                    _ => (*x_hat, s.t, s.zm, s.r_d),
                };
                let nf = m.linearization.normal_form(&x);
                self.inner.step(&Sample {
                    x: &x,
                    xi: nf.xi,
                    alpha: nf.alpha,
                    beta: nf.beta,
                    t,
                    zm,
                    r_d,
                    ..*s
                })?
            }
        };
        let applied = m.drive.command(out.v);
        m.widths = [out.dhat[0].max(0.0), out.dhat[1].max(0.0)];
        let widths = Deadzone::new(m.widths[0], m.widths[1])?;
        m.believed = widths.apply(applied);
        Ok(Command { v: applied, ..out })
    }

    fn reset(&mut self) {
        self.inner.reset();
        if let Some(m) = self.measured.as_deref_mut() {
            m.sensors.reset();
            m.drive.reset();
            m.believed = 0.0;
            m.widths = [0.0; 2];
            match &mut m.estimator {
                StateEstimator::Exact => {}
                StateEstimator::Difference(d) => d.reset(),
                StateEstimator::Model(e) => e.reset(),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference model carried over the delay is its solution at `t_{k+D}`: against a
    /// fine RK4 of `ż_m = A z_m + b(−F z_m + r_d)` from `t_k`, and `r_d` at `(k + D) T_s`.
    #[test]
    fn the_reference_is_carried_to_the_instant_the_command_acts() {
        let mut f = [0.0; MAX_RELATIVE_DEGREE];
        f[..3].copy_from_slice(&[125.0, 75.0, 15.0]);
        let sine = Sine {
            amp: 125.0,
            omega: 1.3,
            bias: 2.0,
        };
        let a = Ahead {
            f,
            reference: sine,
            substeps: 2,
        };
        let (zm, k, ts, delay) = ([0.3, -0.2, 0.5], 40, 1e-2, 3);
        let (got, t, r_d) = a.reference_at(zm, k, ts, delay).unwrap();
        assert_eq!(t, 43.0 * ts);
        assert_eq!(r_d, sine.r_d(t));
        let model = ReferenceModel::new([125.0, 75.0, 15.0]).unwrap();
        let (mut fine, steps) = (zm, 3000);
        let h = delay as f64 * ts / steps as f64;
        for j in 0..steps {
            fine = model.rk4_step(&fine, k as f64 * ts + j as f64 * h, h, |t| sine.r_d(t));
        }
        for i in 0..3 {
            // RK4 at h = T_s/2 against h = 1e-5 s: 2e-8 apart; a stage time off by one period
            // moves z_m by about 1e-2.
            assert!(
                (got[i] - fine[i]).abs() < 1e-7 * (1.0 + fine[i].abs()),
                "{got:?} {fine:?}"
            );
        }
        // Without a delay nothing moves.
        let (same, t0, _) = a.reference_at(zm, k, ts, 0).unwrap();
        assert_eq!((same, t0), (zm, k as f64 * ts));
    }
}
