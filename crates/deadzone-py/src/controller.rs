//! `deadzone.Controller`: the core's discrete controller (`deadzone_core::Controller`, `f64`)
//! stepped from Python, for a user's own simulation loop or a lab rig.
//!
//! The core is const-generic over the relative degree `ρ` and the membership; Python gives both
//! at run time, so [`Inner`] holds the core's [`AnyDegree`] (the controller of whichever
//! `ρ = 1..=MAX_RELATIVE_DEGREE`, the bound of the library's simulator) of either membership.

use deadzone_core::{AnyDegree, Crisp, Error, Mode, Step, Tanh, WidthEstimator};
use pyo3::prelude::*;

use crate::error::BindingError;

/// The controller of a run-time `ρ`, with crisp or tanh memberships.
#[derive(Clone)]
pub(crate) enum Inner {
    Crisp(AnyDegree<f64, Crisp>),
    Tanh(AnyDegree<f64, Tanh<f64>>),
}

impl Inner {
    /// The controller of `ρ = f.len()`; refused as the core refuses it.
    pub(crate) fn build(
        f: &[f64],
        pb: &[f64],
        membership: Option<Tanh<f64>>,
        mode: Mode<f64>,
        dhat0: [f64; 2],
        alpha_min: f64,
    ) -> Result<Self, Error> {
        match membership {
            None => AnyDegree::new(f, pb, Crisp, mode, dhat0, alpha_min).map(Self::Crisp),
            Some(m) => AnyDegree::new(f, pb, m, mode, dhat0, alpha_min).map(Self::Tanh),
        }
    }

    pub(crate) fn rho(&self) -> usize {
        match self {
            Self::Crisp(c) => c.rho(),
            Self::Tanh(c) => c.rho(),
        }
    }

    pub(crate) fn step(
        &mut self,
        xi: &[f64],
        zm: &[f64],
        alpha: f64,
        beta: f64,
        r_d: f64,
        ts: f64,
    ) -> Result<Step<f64>, Error> {
        match self {
            Self::Crisp(c) => c.step(xi, zm, alpha, beta, r_d, ts),
            Self::Tanh(c) => c.step(xi, zm, alpha, beta, r_d, ts),
        }
    }

    pub(crate) fn dhat(&self) -> [f64; 2] {
        match self {
            Self::Crisp(c) => c.dhat(),
            Self::Tanh(c) => c.dhat(),
        }
    }

    pub(crate) fn set_dhat(&mut self, d: [f64; 2]) -> Result<(), Error> {
        match self {
            Self::Crisp(c) => c.set_dhat(d),
            Self::Tanh(c) => c.set_dhat(d),
        }
    }
}

/// One control step's signals (the core's `Step`): `r = −Fξ + r_d` (31), `w = (r − β)/α`
/// (27), `v = w + d̂ᵀX(w)` (21), `σ = z̃ᵀPb`, and the `d̂` used in the step.
#[pyclass(frozen, name = "Step", module = "deadzone", get_all)]
pub struct StepResult {
    /// The linear command `r` (31).
    pub r: f64,
    /// The linearizing command `w` (27), in the plant input's unit.
    pub w: f64,
    /// The fuzzy rule base's output `d̂ᵀX(w)`.
    pub w_f: f64,
    /// The actuator command `v` (21), in the plant input's unit.
    pub v: f64,
    /// The filtered tracking error `σ = z̃ᵀPb`.
    pub sigma: f64,
    /// `[d̂₊, d̂₋]` used in this step (before the update).
    pub dhat: (f64, f64),
}

#[pymethods]
impl StepResult {
    fn __repr__(&self) -> String {
        format!(
            "StepResult(r={}, w={}, w_f={}, v={}, sigma={}, dhat={:?})",
            self.r, self.w, self.w_f, self.v, self.sigma, self.dhat
        )
    }
}

/// The adaptive fuzzy deadzone compensator with feedback linearization, one step per control
/// period (the core's `Controller<f64>`).
#[pyclass(name = "Controller", module = "deadzone")]
pub struct PyController {
    inner: Inner,
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (f, pb, *, mode = "adaptive", gamma = (1.0, 1.0), k_e = 0.0,
                        d_max = None, membership = "crisp", epsilon = None,
                        dhat0 = (0.0, 0.0), alpha_min = f64::EPSILON))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        f: Vec<f64>,
        pb: Vec<f64>,
        mode: &str,
        gamma: (f64, f64),
        k_e: f64,
        d_max: Option<(f64, f64)>,
        membership: &str,
        epsilon: Option<f64>,
        dhat0: (f64, f64),
        alpha_min: f64,
    ) -> Result<Self, BindingError> {
        let argument = |arg: &'static str| move |source| BindingError::Argument { arg, source };
        if pb.len() != f.len() {
            return Err(BindingError::PbLength {
                len: pb.len(),
                f: f.len(),
            });
        }
        let mode = match mode {
            "off" => Mode::Off,
            "fixed" => Mode::Fixed,
            "adaptive" => {
                let mut est =
                    WidthEstimator::new([gamma.0, gamma.1], k_e).map_err(argument("gamma/k_e"))?;
                if let Some((p, m)) = d_max {
                    est = est.with_bounds([p, m]).map_err(argument("d_max"))?;
                }
                Mode::Adaptive(est)
            }
            other => {
                return Err(BindingError::NotOneOf {
                    arg: "mode",
                    got: other.into(),
                    choices: &["adaptive", "fixed", "off"],
                })
            }
        };
        let membership = match (membership, epsilon) {
            ("crisp", None) => None,
            ("crisp", Some(_)) => return Err(BindingError::EpsilonOfCrisp),
            ("tanh", Some(e)) => Some(Tanh::new(e).map_err(argument("epsilon"))?),
            ("tanh", None) => return Err(BindingError::TanhWithoutEpsilon),
            (other, _) => {
                return Err(BindingError::NotOneOf {
                    arg: "membership",
                    got: other.into(),
                    choices: &["crisp", "tanh"],
                })
            }
        };
        let inner = Inner::build(&f, &pb, membership, mode, [dhat0.0, dhat0.1], alpha_min)?;
        Ok(Self { inner })
    }

    /// One control step at `t_k`: reads `ξ = T(x)`, `z_m`, `α(x)`, `β(x)`, `r_d(t_k)`, and
    /// returns the step's signals; with the adaptive mode, `d̂` is updated for the next step
    /// (34, ERRATA E6). A refused input raises `ValueError` and leaves the state unchanged.
    #[pyo3(signature = (xi, zm, alpha, beta, r_d, ts))]
    fn step(
        &mut self,
        xi: Vec<f64>,
        zm: Vec<f64>,
        alpha: f64,
        beta: f64,
        r_d: f64,
        ts: f64,
    ) -> Result<StepResult, BindingError> {
        let s = self.inner.step(&xi, &zm, alpha, beta, r_d, ts)?;
        Ok(StepResult {
            r: s.r,
            w: s.w,
            w_f: s.w_f,
            v: s.v,
            sigma: s.sigma,
            dhat: (s.dhat[0], s.dhat[1]),
        })
    }

    /// The relative degree `ρ` (the number of gains).
    #[getter]
    fn rho(&self) -> usize {
        self.inner.rho()
    }

    /// The width estimates `(d̂₊, d̂₋)` for the next step.
    #[getter]
    fn dhat(&self) -> (f64, f64) {
        let d = self.inner.dhat();
        (d[0], d[1])
    }

    #[setter]
    fn set_dhat(&mut self, d: (f64, f64)) -> Result<(), BindingError> {
        self.inner
            .set_dhat([d.0, d.1])
            .map_err(|source| BindingError::Argument {
                arg: "dhat",
                source,
            })
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller(rho={}, dhat={:?})",
            self.inner.rho(),
            self.dhat()
        )
    }
}
