//! A controller that sees the plant through its sensors and drives it through its drive
//! ([`Sensed`]).

use deadzone_core::{Deadzone, Drive};

use super::channels::Sensors;
use super::ekf::Estimate;
use super::estimator::DifferenceEstimator;
use crate::plant::Linearization;
use crate::sim::{Command, ControlLaw, Sample};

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
        }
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
                let nf = m.linearization.normal_form(x_hat);
                self.inner.step(&Sample {
                    x: x_hat,
                    xi: nf.xi,
                    alpha: nf.alpha,
                    beta: nf.beta,
                    ..*s
                })?
            }
        };
        let applied = m.drive.command(out.v);
        let widths = Deadzone::new(out.dhat[0].max(0.0), out.dhat[1].max(0.0))?;
        m.believed = widths.apply(applied);
        Ok(Command { v: applied, ..out })
    }

    fn reset(&mut self) {
        self.inner.reset();
        if let Some(m) = self.measured.as_deref_mut() {
            m.sensors.reset();
            m.drive.reset();
            m.believed = 0.0;
            match &mut m.estimator {
                StateEstimator::Exact => {}
                StateEstimator::Difference(d) => d.reset(),
                StateEstimator::Model(e) => e.reset(),
            }
        }
    }
}
