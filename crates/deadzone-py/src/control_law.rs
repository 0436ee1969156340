//! `deadzone._native.ControlLaw`: one run's controller as a pure discrete map, for
//! `deadzone.control` (python-control's `NonlinearIOSystem` wants `x_{k+1} = f(t, x_k, u_k)`
//! and `y_k = g(t, x_k, u_k)`).
//!
//! The controller's state is `[z_m, d̂₊, d̂₋]`; its input is the plant state `x`. One update is
//! steps 1–7 and the reference model's part of step 8 of the discrete map (docs/scenario.md):
//! `ξ, α, β` of the nominal plant at `x`, the core controller's step, and the RK4 steps of
//! `ż_m = A_m z_m + b r_d` over `[t_k, t_{k+1}]`, in the simulator's arithmetic.

use deadzone::normal_form::{relative_degree, Engine};
use deadzone::plant::model::MAX_STATES;
use deadzone::plant::{FlexArm, Linearization, ModelPlant};
use deadzone::scenario::{Case, LinearizationKind, MembershipKind, PlantSpec, RunSpec};
use deadzone::sim::{Reference, Sine};
use deadzone_core::{Error, ReferenceModel, Tanh};
use pyo3::prelude::*;

use crate::controller::Inner;
use crate::error::BindingError;
use crate::run::scenario;

/// The nominal plant's normal form, as the simulator computes it for this run.
pub(crate) enum NormalFormOf {
    /// The arm with its hand-coded forms (docs/errata.md part B).
    ArmHand(FlexArm, Case),
    /// The arm through the engine (automatic differentiation).
    ArmEngine(FlexArm, Case),
    /// A text plant through the engine.
    Model(Box<ModelPlant>),
}

/// `(ξ, α, β)` of a text plant at `x` through the engine, for relative degree `R`, in the
/// array of `MAX_STATES` a run carries it in (the same values).
fn model_nf<const R: usize>(
    p: &ModelPlant,
    x: &[f64],
) -> Result<(Vec<f64>, f64, f64), BindingError> {
    if x.len() != p.n() {
        return Err(BindingError::StateLength {
            len: x.len(),
            plant: "plant",
            n: p.n(),
        });
    }
    let nf = Engine::<_, MAX_STATES, R>::new(p).normal_form(&p.state(x));
    Ok((nf.xi.to_vec(), nf.alpha, nf.beta))
}

fn arm_nf<L: Linearization<4, R>, const R: usize>(
    lin: &L,
    x: &[f64],
) -> Result<(Vec<f64>, f64, f64), BindingError> {
    let x: [f64; 4] = x.try_into().map_err(|_| BindingError::StateLength {
        len: x.len(),
        plant: "arm",
        n: 4,
    })?;
    let nf = lin.normal_form(&x);
    Ok((nf.xi.to_vec(), nf.alpha, nf.beta))
}

impl NormalFormOf {
    pub(crate) fn of(spec: &RunSpec) -> Result<Self, BindingError> {
        Ok(match spec.nominal_plant() {
            PlantSpec::Arm { case, params } => {
                let arm = FlexArm::new(*params)?;
                match spec.design.linearization {
                    LinearizationKind::Engine => Self::ArmEngine(arm, *case),
                    LinearizationKind::Hand | LinearizationKind::Auto => Self::ArmHand(arm, *case),
                }
            }
            PlantSpec::Model(m) => Self::Model(Box::new(ModelPlant::new(m)?)),
        })
    }

    /// The relative degree at `x` (`None` where it is not defined there), by the library's
    /// test with relative tolerance `rel_tol` (`analysis.rel_tol`).
    pub(crate) fn degree_at(&self, x: &[f64], rel_tol: f64) -> Result<Option<usize>, BindingError> {
        let degree = match self {
            Self::ArmHand(arm, _) | Self::ArmEngine(arm, _) => {
                let x: [f64; 4] = x.try_into().map_err(|_| BindingError::StateLength {
                    len: x.len(),
                    plant: "arm",
                    n: 4,
                })?;
                relative_degree(arm, &x, rel_tol)
            }
            Self::Model(p) => {
                if x.len() != p.n() {
                    return Err(BindingError::StateLength {
                        len: x.len(),
                        plant: "plant",
                        n: p.n(),
                    });
                }
                p.relative_degree_at(x, None, rel_tol)
            }
        };
        Ok(degree.ok().map(|d| d.rho))
    }

    /// `(ξ, α, β)` at `x`, for the relative degree `rho` of the run.
    pub(crate) fn at(&self, x: &[f64], rho: usize) -> Result<(Vec<f64>, f64, f64), BindingError> {
        match self {
            Self::ArmHand(arm, Case::Flex) => arm_nf::<_, 4>(arm, x),
            Self::ArmHand(arm, Case::Flexdamp) => arm_nf::<_, 3>(arm, x),
            Self::ArmEngine(arm, Case::Flex) => arm_nf(&Engine::<_, 4, 4>::new(*arm), x),
            Self::ArmEngine(arm, Case::Flexdamp) => arm_nf(&Engine::<_, 4, 3>::new(*arm), x),
            Self::Model(p) => {
                deadzone_core::dispatch_rho!(rho, Err(BindingError::Degree(rho)), model_nf(p, x))
            }
        }
    }
}

/// `z_m` after the `substeps` RK4 steps of one control period from `t`, as the simulator.
fn zm_step<const R: usize>(
    f: &[f64],
    zm: &[f64],
    t: f64,
    ts: f64,
    substeps: usize,
    reference: &Sine,
) -> Result<Vec<f64>, BindingError> {
    let length = |field, len| Error::WrongLength { field, len, rho: R };
    let f: [f64; R] = f.try_into().map_err(|_| length("F", f.len()))?;
    let mut z: [f64; R] = zm.try_into().map_err(|_| length("zm", zm.len()))?;
    let model = ReferenceModel::new(f)?;
    let substeps = substeps.max(1);
    let h = ts / substeps as f64;
    for j in 0..substeps {
        let tj = t + j as f64 * h;
        z = model.rk4_step(&z, tj, h, |t| reference.r_d(t));
    }
    Ok(z.to_vec())
}

/// One run's controller as a discrete map (see the module's doc).
#[pyclass(name = "ControlLaw", module = "deadzone")]
pub struct ControlLaw {
    spec: RunSpec,
    normal_form: NormalFormOf,
    controller: Inner,
    reference: Sine,
}

impl ControlLaw {
    /// `(v, [z_m; d̂] of the next instant)` for the controller state `xc` and plant state `x`
    /// at `t` (rounded to the control instant `k T_s`).
    fn advance(&self, t: f64, xc: &[f64], x: &[f64]) -> Result<(f64, Vec<f64>), BindingError> {
        let (rho, ts) = (self.spec.rho(), self.spec.experiment.ts);
        if xc.len() != rho + 2 {
            return Err(BindingError::ControllerState { len: xc.len(), rho });
        }
        let k = (t / ts).round();
        let t = k * ts;
        let (xi, alpha, beta) = self.normal_form.at(x, rho)?;
        let zm = &xc[..rho];
        let mut c = self.controller.clone();
        c.set_dhat([xc[rho], xc[rho + 1]])?;
        let s = c.step(&xi, zm, alpha, beta, self.reference.r_d(t), ts)?;
        let (f, substeps) = (&self.spec.design.f, self.spec.experiment.substeps);
        let mut next = deadzone_core::dispatch_rho!(
            rho,
            Err(BindingError::Degree(rho)),
            zm_step(f, zm, t, ts, substeps, &self.reference)
        )?;
        let d = c.dhat();
        next.extend_from_slice(&d);
        Ok((s.v, next))
    }
}

#[pymethods]
impl ControlLaw {
    /// The controller of the run named `run` (`"flex_dzcomp"`; default: the first run) of a
    /// scenario given as TOML text (or the JSON of a dict).
    #[new]
    #[pyo3(signature = (text, json = false, run = None))]
    fn new(text: &str, json: bool, run: Option<&str>) -> Result<Self, BindingError> {
        let specs = scenario(text, json)?.runs()?;
        let names: Vec<String> = specs.iter().map(|s| s.stem()).collect();
        let spec = match run {
            None => specs.into_iter().next().ok_or(BindingError::NoRuns)?,
            Some(name) => specs
                .into_iter()
                .find(|s| s.stem() == name)
                .ok_or_else(|| BindingError::UnknownRun {
                    name: name.into(),
                    runs: names,
                })?,
        };
        if spec.condition.is_robust_family() {
            // The robust mode and its baselines carry an observer, a width identifier or an
            // integrator that this discrete map does not have: refused rather than run as
            // the paper's controller without compensation.
            return Err(BindingError::NotAControlLaw {
                run: spec.stem(),
                condition: spec.condition,
            });
        }
        let design = &spec.design;
        let mode = spec.mode()?;
        let membership = match design.compensator.membership {
            MembershipKind::Crisp => None,
            MembershipKind::Tanh => Some(Tanh::new(design.compensator.epsilon)?),
        };
        let controller = Inner::build(
            &design.f,
            &design.pb,
            membership,
            mode,
            spec.dhat0(),
            design.alpha_min,
        )?;
        let reference = spec.reference();
        let normal_form = NormalFormOf::of(&spec)?;
        Ok(Self {
            spec,
            normal_form,
            controller,
            reference,
        })
    }

    /// The controller state of the next control instant.
    fn update(&self, t: f64, xc: Vec<f64>, x: Vec<f64>) -> Result<Vec<f64>, BindingError> {
        self.advance(t, &xc, &x).map(|(_, next)| next)
    }

    /// The command `v` at `t` (to the deadzone).
    fn output(&self, t: f64, xc: Vec<f64>, x: Vec<f64>) -> Result<f64, BindingError> {
        self.advance(t, &xc, &x).map(|(v, _)| v)
    }

    /// `(ξ, α, β)` of the nominal plant at `x`: `ξ = T(x)`, `α = L_g L_f^{ρ−1} h`,
    /// `β = L_f^ρ h`, as the controller sees them.
    fn normal_form(&self, x: Vec<f64>) -> Result<(Vec<f64>, f64, f64), BindingError> {
        self.normal_form.at(&x, self.spec.rho())
    }

    /// The control period `T_s` \[s\].
    #[getter]
    fn ts(&self) -> f64 {
        self.spec.experiment.ts
    }

    /// The relative degree `ρ`.
    #[getter]
    fn rho(&self) -> usize {
        self.spec.rho()
    }

    /// The number of plant states `n`.
    #[getter]
    fn n(&self) -> usize {
        self.spec.n()
    }

    /// The plant state's names, in order.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.spec
            .signals
            .states
            .iter()
            .map(|s| s.name.clone())
            .collect()
    }

    /// `x(0)` of the run.
    #[getter]
    fn x0(&self) -> Vec<f64> {
        self.spec.experiment.x0.clone()
    }

    /// `[z_m(0); d̂(0)]`.
    #[getter]
    fn initial_state(&self) -> Vec<f64> {
        let mut s = self.spec.design.zm0.clone();
        s.extend_from_slice(&self.spec.dhat0());
        s
    }

    /// The run's name, `<case>_<condition>`.
    #[getter]
    fn name(&self) -> String {
        self.spec.stem()
    }
}
