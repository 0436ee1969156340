//! `deadzone.Difference`, `deadzone.Drive` and `deadzone.Kalman`: the estimators' numerics and
//! the drive of `deadzone-core` (`f64`), stepped from Python as `deadzone.Controller` is, for
//! a user's own loop from encoder readings to the command. The same arithmetic as the
//! library's `[estimator]`/`[actuator]` tables and as the firmware (docs/sensing.md).

use deadzone_core::estimator::{AnyKalman, Difference};
use deadzone_core::{Drive, Error};
use pyo3::prelude::*;

use crate::error::BindingError;

/// The velocity of a measured channel by the filtered backward difference,
/// `v_k = a v_{k−1} + (1 − a)(m_k − m_{k−1})/T_s`, `a = exp(−ω_f T_s)`, `v_0 = 0`, no
/// update at `k = 0`.
#[pyclass(name = "Difference", module = "deadzone")]
pub struct PyDifference {
    inner: Difference<f64>,
}

#[pymethods]
impl PyDifference {
    /// The estimator of bandwidth `omega_f > 0` \[rad/s\] at the period `ts > 0` \[s\].
    #[new]
    fn new(omega_f: f64, ts: f64) -> Result<Self, BindingError> {
        Ok(Self {
            inner: Difference::new(omega_f, ts)?,
        })
    }

    /// `v_k` after the sample `m_k` \[unit of `m` per second\]; a NaN or infinite sample
    /// raises `ValueError`, the estimator unchanged.
    fn update(&mut self, m: f64) -> Result<f64, BindingError> {
        Ok(self.inner.try_update(m)?)
    }

    /// The last `v_k` (0 before the second sample).
    #[getter]
    fn velocity(&self) -> f64 {
        self.inner.velocity()
    }

    /// The filter pole `a = exp(−ω_f T_s)`.
    #[getter]
    fn pole(&self) -> f64 {
        self.inner.pole()
    }

    /// Back to the state before the first sample.
    fn reset(&mut self) {
        self.inner.reset()
    }

    fn __repr__(&self) -> String {
        format!(
            "Difference(pole={}, velocity={})",
            self.inner.pole(),
            self.inner.velocity()
        )
    }
}

/// The drive between the command and the actuator: `|v| ≤ v_max` and a delay of whole
/// control periods, `applied_k = sat(v_{k−delay})` (0 before the first arrives).
#[pyclass(name = "Drive", module = "deadzone")]
pub struct PyDrive {
    inner: Drive<f64>,
}

#[pymethods]
impl PyDrive {
    /// `v_max` (None: no limit; else finite and > 0) \[unit of `u`\] and `delay` (at most
    /// 8) \[control periods\].
    #[new]
    #[pyo3(signature = (v_max = None, delay = 0))]
    fn new(v_max: Option<f64>, delay: usize) -> Result<Self, BindingError> {
        Ok(Self {
            inner: Drive::new(v_max, delay)?,
        })
    }

    /// The command computed now goes in; out comes the command applied over the period that
    /// starts now. A NaN or infinite `v` raises `ValueError`, the drive unchanged.
    fn command(&mut self, v: f64) -> Result<f64, BindingError> {
        if !v.is_finite() {
            return Err(Error::NonFinite {
                signal: "v",
                index: None,
                value: v,
            }
            .into());
        }
        Ok(self.inner.command(v))
    }

    /// `sat(v) = min(max(v, −v_max), v_max)`.
    fn saturate(&self, v: f64) -> f64 {
        self.inner.saturate(v)
    }

    /// Back to the state before the first command.
    fn reset(&mut self) {
        self.inner.reset()
    }
}

/// The numerics of a discrete extended Kalman filter of 1 to 8 states with the caller's
/// model: `predict` with the model's step `x_pred`, its Jacobian `Φ` and the process noise
/// `Q` (`P⁻ = Φ P Φᵀ + Q`); `update` with `m` scalar channels in order, in Joseph form
/// (equal to the batch update with a diagonal `R`). Matrices are lists of rows.
#[pyclass(name = "Kalman", module = "deadzone")]
pub struct PyKalman {
    inner: AnyKalman<f64>,
}

/// The rows of `m` in one row-major vector, each `n` long (else `WrongLength` naming it).
fn flat(field: &'static str, m: &[Vec<f64>], n: usize) -> Result<Vec<f64>, Error> {
    let mut out = Vec::with_capacity(m.len() * n);
    for row in m {
        if row.len() != n {
            return Err(Error::WrongLength {
                field,
                len: row.len(),
                rho: n,
            });
        }
        out.extend_from_slice(row);
    }
    Ok(out)
}

fn square(field: &'static str, m: &[Vec<f64>], n: usize) -> Result<Vec<f64>, Error> {
    if m.len() != n {
        return Err(Error::WrongLength {
            field,
            len: m.len(),
            rho: n,
        });
    }
    flat(field, m, n)
}

#[pymethods]
impl PyKalman {
    /// The filter at `x0` (`n` values) with covariance `p0` (`n × n`; finite, variances
    /// `≥ 0`).
    #[new]
    fn new(x0: Vec<f64>, p0: Vec<Vec<f64>>) -> Result<Self, BindingError> {
        let p0 = square("p0", &p0, x0.len())?;
        Ok(Self {
            inner: AnyKalman::new(&x0, &p0)?,
        })
    }

    /// `x̂⁻ = x_pred`, `P⁻ = Φ P Φᵀ + Q`. Raises `ValueError` (the filter unchanged) for a
    /// wrong size, a non-finite entry, a negative variance `Q_ii` or an overflow.
    fn predict(
        &mut self,
        x_pred: Vec<f64>,
        phi: Vec<Vec<f64>>,
        q: Vec<Vec<f64>>,
    ) -> Result<(), BindingError> {
        let n = self.inner.n();
        let (phi, q) = (square("phi", &phi, n)?, square("q", &q, n)?);
        Ok(self.inner.predict(&x_pred, &phi, &q)?)
    }

    /// The update with the channels' residuals `m_i − c_i(x̂⁻)`, their rows
    /// `h[i] = ∂c_i/∂x` at `x̂⁻` and variances `r_i > 0`. Raises `ValueError` (the filter
    /// unchanged) as `predict` does.
    fn update(
        &mut self,
        residual: Vec<f64>,
        h: Vec<Vec<f64>>,
        r: Vec<f64>,
    ) -> Result<(), BindingError> {
        let h = flat("h", &h, self.inner.n())?;
        if h.len() != residual.len() * self.inner.n() {
            return Err(Error::WrongLength {
                field: "h",
                len: h.len() / self.inner.n().max(1),
                rho: residual.len(),
            }
            .into());
        }
        Ok(self.inner.update(&residual, &h, &r)?)
    }

    /// Restarts at `x0`, `p0` of the same size, checked as the constructor checks them.
    fn reset(&mut self, x0: Vec<f64>, p0: Vec<Vec<f64>>) -> Result<(), BindingError> {
        let p0 = square("p0", &p0, self.inner.n())?;
        Ok(self.inner.reset(&x0, &p0)?)
    }

    /// The estimate `x̂`.
    #[getter]
    fn state(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.inner.n()];
        let _ = self.inner.state(&mut x);
        x
    }

    /// Its covariance `P`, as rows.
    #[getter]
    fn covariance(&self) -> Vec<Vec<f64>> {
        let n = self.inner.n();
        let mut p = vec![0.0; n * n];
        let _ = self.inner.covariance(&mut p);
        p.chunks(n).map(<[f64]>::to_vec).collect()
    }

    /// The number of states `n`.
    #[getter]
    fn n(&self) -> usize {
        self.inner.n()
    }

    fn __repr__(&self) -> String {
        format!("Kalman(n={}, state={:?})", self.inner.n(), self.state())
    }
}
