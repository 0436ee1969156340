//! The run specification: everything one run needs, fully resolved, in three parts — the
//! true plant ([`PlantSpec`]), the controller's design ([`ControllerDesign`], made for the
//! nominal plant) and the experiment ([`Experiment`]).
//!
//! The vectors and matrices (`F`, `P`, `Pb`, `z_m(0)`, `x(0)`) are checked once against `ρ`
//! and `n` when a spec is made ([`ControllerDesign::new`], [`RunSpec::new`]), also when one is
//! read back from JSON, and cannot be changed after: a run never meets a wrong length.
//!
//! One path from the file to the core: the file's tables ([`schema`](super::schema)) are
//! checked and resolved once ([`Scenario::runs`](super::Scenario::runs)) into this spec,
//! whose parts hand the core its own configurations where a run is wired
//! ([`RunSpec::mode`], [`RunSpec::sim_config`], [`RobustDesign::config`],
//! [`RobustDesign::sensitivity`]); a run checks nothing the resolution checked. A new part of
//! an experiment (a sensor and actuator model, an estimator, several inputs with a deadzone
//! each) is one more resolved part here with its own `config` for the core, built by the
//! same resolution, not a copy of the parameters along the way.
//!
//! The JSON of a run (`<case>_<condition>.json`, field `spec`) is the flat form
//! [`RunSpecFile`](super::spec_file::RunSpecFile): one object with every resolved number, as it
//! has always been written.

use std::ops::Deref;

use serde::{Deserialize, Serialize};

use deadzone_core::{Mode, WidthEstimator};

use super::kinds::{Case, CompensatorKind, Condition, LinearizationKind};
use super::schema::CompensatorSpec;
use super::sensing::Sensing;
use crate::plant::{ArmParams, ModelError, ModelSpec};
use crate::robust::{ParamModel, RobustConfig, REGRESSORS};
use crate::signals::Signals;
use crate::sim::{SimConfig, Sine};

/// The plant of a run.
// A spec is built once per run and never in a loop: the size of the text variant is no cost.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", content = "spec", rename_all = "lowercase")]
pub enum PlantSpec {
    /// The built-in flexible-joint arm in one of its cases.
    Arm {
        /// The case.
        case: Case,
        /// Its parameters (with the damping of the case).
        params: ArmParams,
    },
    /// A plant written as text.
    Model(ModelSpec),
}

impl PlantSpec {
    /// Number of states `n`.
    pub fn n(&self) -> usize {
        match self {
            PlantSpec::Arm { .. } => 4,
            PlantSpec::Model(m) => m.f.len(),
        }
    }

    /// The name of the plant in files and tables: the arm's case, or the model's name.
    pub fn name(&self) -> &str {
        match self {
            PlantSpec::Arm { case, .. } => case.name(),
            PlantSpec::Model(m) => &m.name,
        }
    }

    /// The plant as a text model: the arm's equations (46) with its parameters
    /// ([`arm_model`](crate::robust::arm_model)), or the model itself.
    pub fn text_model(&self) -> ModelSpec {
        match self {
            PlantSpec::Arm { params, .. } => crate::robust::arm_model(params),
            PlantSpec::Model(m) => m.clone(),
        }
    }
}

/// A specification that does not hold together.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SpecError {
    /// A vector or matrix has the wrong length for `n` or `ρ`.
    #[error("{field} has {got} values; {what} needs {expected}")]
    Length {
        /// The field (`F`, `P[2]`, `x0`, …).
        field: String,
        /// The length it has.
        got: usize,
        /// The length it needs.
        expected: usize,
        /// What fixes that length (`relative degree 3`, `4 states`).
        what: String,
    },
    /// The relative degree is not possible for the plant.
    #[error("a design of relative degree {rho} does not fit {plant} ({n} states; an arm case has its own relative degree, 0 for a model: {arm_rho})")]
    RelativeDegree {
        /// The relative degree of the design.
        rho: usize,
        /// The plant.
        plant: String,
        /// Its states.
        n: usize,
        /// The arm case's own relative degree (0 for a model).
        arm_rho: usize,
    },
    /// The nominal plant is not of the kind and size of the true plant.
    #[error("the nominal plant {nominal} is not of the kind and size of the plant {plant}")]
    NominalMismatch {
        /// The true plant.
        plant: String,
        /// The nominal plant.
        nominal: String,
    },
    /// `case` does not name the plant.
    #[error("case {case:?} is not the plant's name {plant:?}")]
    Case {
        /// The case given.
        case: String,
        /// The plant's name.
        plant: String,
    },
}

pub(super) fn length(
    field: &str,
    got: usize,
    expected: usize,
    what: &str,
) -> Result<(), SpecError> {
    if got == expected {
        Ok(())
    } else {
        Err(SpecError::Length {
            field: field.into(),
            got,
            expected,
            what: what.into(),
        })
    }
}

/// The parts of a [`ControllerDesign`], as plain data (see [`ControllerDesign::new`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DesignParts {
    /// `α(x₀)` of the nominal plant, used by the gain recipe.
    pub alpha: f64,
    /// Tracking gains `F` (length `ρ`, `A_c = A − bF` Hurwitz).
    pub f: Vec<f64>,
    /// Lyapunov matrix `P` (`ρ` rows of `ρ`), used for `V(t)`.
    pub p: Vec<Vec<f64>>,
    /// `Pb` (length `ρ`) used by the tuning law.
    pub pb: Vec<f64>,
    /// Adaptation gain `γ` (`Γ = γI`).
    pub gamma: f64,
    /// e-modification gain `k_e`.
    pub k_e: f64,
    /// Projection bounds of `d̂` \[units of `u`\].
    pub d_max: Option<[f64; 2]>,
    /// Smallest admissible `|α|`.
    pub alpha_min: f64,
    /// How the normal form is computed.
    pub linearization: LinearizationKind,
    /// The compensator (kind `none` unless the condition is `dzcomp`).
    pub compensator: CompensatorSpec,
    /// `d̂(0)`: the initial estimates (adaptive), the nominal widths (fixed nominal inverse);
    /// zero otherwise. A fixed inverse with the true widths uses the experiment's widths.
    pub dhat0: [f64; 2],
    /// Amplitude of `r_d` (`F[0]·a`, or as given).
    pub amp: f64,
    /// Constant part of `r_d`, `F[0]·offset`.
    pub bias: f64,
    /// `z_m(0)` (length `ρ`).
    pub zm0: Vec<f64>,
    /// The robust mode, ADRC or PID baseline (conditions `robust`, `adrc`, `pid`); `None`
    /// for the paper's conditions.
    pub robust: Option<RobustDesign>,
}

/// The resolved `[robust]` and `[pid]` tables of a run of condition `robust`, `adrc` or
/// `pid` (docs/robust.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobustDesign {
    /// Observer bandwidth `ω_o` \[rad/s\].
    pub omega_o: f64,
    /// Integral gain `k_I`.
    pub k_i: f64,
    /// Whether the widths are identified (`robust`; `adrc` and `pid`: no).
    pub identify: bool,
    /// Projection bounds of the identified widths.
    pub d_max: [f64; 2],
    /// The identifier's margin on `|v|`.
    pub margin: f64,
    /// Prior standard deviation of the coefficients (relative).
    pub prior: f64,
    /// Prior variance of the widths.
    pub prior_d: f64,
    /// The identified parameters (`None`: all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub params: Option<Vec<String>>,
    /// The PID pole `p`.
    pub pid_p: f64,
}

impl RobustDesign {
    /// The width identifier's model of `plant` (the nominal plant, the controller's): its
    /// drift with the parameters of [`params`](Self::params) differentiated. Resolution
    /// builds it to check the names, a run to identify with it.
    pub fn sensitivity(&self, plant: &PlantSpec) -> Result<ParamModel, ModelError> {
        ParamModel::new(&plant.text_model(), self.params.as_deref())
    }

    /// The core's configuration of the robust mode or ADRC with these settings, the gains
    /// `f`, the period `ts` \[s\], the initial widths `d0`, the smallest admissible `|α̂|`,
    /// the observer's initial `[y, …, y^(ρ−1)]` and the identifier's model `sens`.
    ///
    /// Prior variances (docs/robust.md): `c₀ = γ̄/γ` around 1 and `c_j = −c₀(θ_j − θ̄_j)`
    /// around 0, with the relative standard deviation [`prior`](Self::prior) (absolute where
    /// `θ̄_j = 0`); the widths' variance [`prior_d`](Self::prior_d).
    pub fn config<const R: usize>(
        &self,
        f: [f64; R],
        ts: f64,
        d0: [f64; 2],
        alpha_min: f64,
        xi0: [f64; R],
        sens: &ParamModel,
    ) -> RobustConfig<R> {
        let mut prior_c = [self.prior * self.prior; REGRESSORS];
        for (j, v) in sens.chosen_values().enumerate() {
            let scale = if v == 0.0 { 1.0 } else { v.abs() };
            prior_c[1 + j] = (self.prior * scale).powi(2);
        }
        RobustConfig {
            f,
            omega_o: self.omega_o,
            ts,
            k_i: self.k_i,
            identify: self.identify,
            d0,
            d_max: self.d_max,
            margin: self.margin,
            prior_c,
            prior_d: [self.prior_d; 2],
            alpha_min,
            xi0,
            drive: deadzone_core::Drive::ideal(),
        }
    }
}

/// The controller's design, made for the nominal plant: gains, Lyapunov matrix, adaptation,
/// compensator and reference model. Its vectors have one length, the relative degree `ρ`;
/// read it through [`Deref`] to [`DesignParts`].
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerDesign(DesignParts);

impl ControllerDesign {
    /// A design whose `F`, `Pb`, `z_m(0)` have one length `ρ ≥ 1` and whose `P` is `ρ × ρ`.
    pub fn new(parts: DesignParts) -> Result<Self, SpecError> {
        let rho = parts.f.len();
        let what = format!("relative degree {rho} (the length of F)");
        if rho == 0 {
            return Err(SpecError::Length {
                field: "F".into(),
                got: 0,
                expected: 1,
                what: "a design".into(),
            });
        }
        length("Pb", parts.pb.len(), rho, &what)?;
        length("zm0", parts.zm0.len(), rho, &what)?;
        length("P", parts.p.len(), rho, &what)?;
        for (i, row) in parts.p.iter().enumerate() {
            length(&format!("P[{i}]"), row.len(), rho, &what)?;
        }
        Ok(Self(parts))
    }

    /// The relative degree `ρ` the design is for.
    pub fn rho(&self) -> usize {
        self.0.f.len()
    }

    /// The parts, to change and check again with [`new`](Self::new).
    pub fn into_parts(self) -> DesignParts {
        self.0
    }
}

impl Deref for ControllerDesign {
    type Target = DesignParts;

    fn deref(&self) -> &DesignParts {
        &self.0
    }
}

/// The experiment: the true deadzone, the reference's timing, the sampling, the integration,
/// the stop criteria, the output density and the initial plant state.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// True widths `[d₊, d₋]` of the actuator deadzone (unused for `nodz`).
    pub d: [f64; 2],
    /// `ω = 2π/period` \[rad/s\].
    pub omega: f64,
    /// Period of `r_d` \[s\].
    pub period: f64,
    /// Control period \[s\].
    pub ts: f64,
    /// Number of control periods `N`.
    pub steps: usize,
    /// RK4 sub-steps per period.
    pub substeps: usize,
    /// Divergence bound.
    pub state_bound: f64,
    /// The run stops when `α` changes sign or `|α| < alpha_ratio_min · |α(x₀)|`.
    pub alpha_ratio_min: f64,
    /// CSV decimation.
    pub csv_every: usize,
    /// `x(0)` (length `n`, checked by [`RunSpec::new`]).
    pub x0: Vec<f64>,
}

/// The parts of a [`RunSpec`], as plain data (see [`RunSpec::new`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RunParts {
    /// Scenario name.
    pub scenario: String,
    /// Condition.
    pub condition: Condition,
    /// The true plant.
    pub plant: PlantSpec,
    /// The plant the controller is designed for, where it differs from the true `plant`
    /// (Monte Carlo over plant parameters).
    pub nominal: Option<PlantSpec>,
    /// The controller's design.
    pub design: ControllerDesign,
    /// The experiment.
    pub experiment: Experiment,
    /// Names and units of the plant's states, input and output.
    pub signals: Signals,
    /// How the controller sees the plant and drives it (default: the exact state, an ideal
    /// drive).
    pub sensing: Sensing,
}

/// Everything one run needs, fully resolved and consistent: read it through [`Deref`] to
/// [`RunParts`]; its JSON is [`RunSpecFile`](super::spec_file::RunSpecFile).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    into = "super::spec_file::RunSpecFile",
    try_from = "super::spec_file::RunSpecFile"
)]
pub struct RunSpec(RunParts);

impl RunSpec {
    /// A run whose parts agree: `x(0)` and the signals' states have the plant's `n`, the
    /// design's `ρ` is at most `n` (the arm's own `ρ` for an arm case), and a nominal plant is
    /// of the true plant's kind and size.
    pub fn new(parts: RunParts) -> Result<Self, SpecError> {
        let (n, rho) = (parts.plant.n(), parts.design.rho());
        let what = format!("{} states of {}", n, parts.plant.name());
        length("x0", parts.experiment.x0.len(), n, &what)?;
        length("signals.states", parts.signals.states.len(), n, &what)?;
        let arm_rho = match &parts.plant {
            PlantSpec::Arm { case, .. } => case.rho(),
            PlantSpec::Model(_) => 0,
        };
        if rho > n || (arm_rho > 0 && rho != arm_rho) {
            return Err(SpecError::RelativeDegree {
                rho,
                plant: parts.plant.name().into(),
                n,
                arm_rho,
            });
        }
        if let Some(nominal) = &parts.nominal {
            let same = match (&parts.plant, nominal) {
                (PlantSpec::Arm { case, .. }, PlantSpec::Arm { case: c, .. }) => case == c,
                (PlantSpec::Model(m), PlantSpec::Model(k)) => m.f.len() == k.f.len(),
                _ => false,
            };
            if !same {
                return Err(SpecError::NominalMismatch {
                    plant: parts.plant.name().into(),
                    nominal: nominal.name().into(),
                });
            }
        }
        Ok(Self(parts))
    }

    /// The parts, to change and check again with [`new`](Self::new).
    pub fn into_parts(self) -> RunParts {
        self.0
    }

    /// Case name: `flex`, `flexdamp`, or the model's name.
    pub fn case(&self) -> &str {
        self.0.plant.name()
    }

    /// Number of states `n`.
    pub fn n(&self) -> usize {
        self.0.plant.n()
    }

    /// Relative degree `ρ`.
    pub fn rho(&self) -> usize {
        self.0.design.rho()
    }

    /// The true widths `[d₊, d₋]`.
    pub fn d(&self) -> [f64; 2] {
        self.0.experiment.d
    }

    /// The plant the controller is designed for: the nominal plant, or the true plant.
    pub fn nominal_plant(&self) -> &PlantSpec {
        self.0.nominal.as_ref().unwrap_or(&self.0.plant)
    }

    /// `d̂(0)` as the controller starts: the true widths for a fixed inverse with the true
    /// widths, the design's `dhat0` otherwise.
    pub fn dhat0(&self) -> [f64; 2] {
        match self.0.design.compensator.kind {
            CompensatorKind::FixedTrue => self.0.experiment.d,
            _ => self.0.design.dhat0,
        }
    }

    /// How the controller compensates: the width estimator (34) with `Γ = γ I`, `k_e` and the
    /// optional bounds `d_max` for the adaptive compensator, a fixed inverse at
    /// [`dhat0`](Self::dhat0), or none.
    pub fn mode(&self) -> Result<Mode<f64>, deadzone_core::Error> {
        let design = &self.0.design;
        Ok(match design.compensator.kind {
            CompensatorKind::Adaptive => {
                let est = WidthEstimator::new([design.gamma; 2], design.k_e)?;
                Mode::Adaptive(match design.d_max {
                    Some(m) => est.with_bounds(m)?,
                    None => est,
                })
            }
            CompensatorKind::FixedTrue | CompensatorKind::FixedNominal => Mode::Fixed,
            CompensatorKind::None => Mode::Off,
        })
    }

    /// The simulator's sampling, horizon and stop tests, from the experiment.
    pub fn sim_config(&self) -> SimConfig {
        let exp = &self.0.experiment;
        SimConfig {
            ts: exp.ts,
            steps: exp.steps,
            substeps: exp.substeps,
            state_bound: exp.state_bound,
            alpha_ratio_min: exp.alpha_ratio_min,
        }
    }

    /// The reference input `r_d(t) = amp·sin(ω t) + bias` of the reference model (32).
    pub fn reference(&self) -> Sine {
        Sine {
            amp: self.0.design.amp,
            omega: self.0.experiment.omega,
            bias: self.0.design.bias,
        }
    }

    /// `<case>_<condition>`, the file stem of this run.
    pub fn stem(&self) -> String {
        format!("{}_{}", self.case(), self.0.condition.name())
    }
}

impl Deref for RunSpec {
    type Target = RunParts;

    fn deref(&self) -> &RunParts {
        &self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{RunSpecFile, Scenario};

    /// A spec read back from its JSON is the same spec; a hand-made one with a wrong length
    /// is refused, not run into an index out of bounds.
    #[test]
    fn json_round_trip_and_bad_lengths_refused() {
        for spec in Scenario::main().runs().unwrap() {
            let json = serde_json::to_string(&spec).unwrap();
            let back: RunSpec = serde_json::from_str(&json).unwrap();
            assert_eq!(back, spec);
        }
        let spec = Scenario::main().runs().unwrap().remove(2);
        let mut file = RunSpecFile::from(spec.clone());
        file.pb.pop();
        let e = RunSpec::try_from(file).unwrap_err();
        assert!(
            matches!(e, SpecError::Length { ref field, got: 3, expected: 4, .. } if field == "Pb"),
            "{e}"
        );
        let mut file = RunSpecFile::from(spec.clone());
        file.x0.push(0.0);
        let json = serde_json::to_string(&file).unwrap();
        let e = serde_json::from_str::<RunSpec>(&json)
            .unwrap_err()
            .to_string();
        assert!(e.contains("x0 has 5 values"), "{e}");
        let mut file = RunSpecFile::from(spec.clone());
        file.p[1].pop();
        assert!(RunSpec::try_from(file).is_err());
        // A flexdamp design (ρ = 3) on the undamped arm (ρ = 4).
        let damp = Scenario::main().runs().unwrap().remove(5);
        let mut parts = spec.into_parts();
        parts.design = damp.design.clone();
        assert!(matches!(
            RunSpec::new(parts),
            Err(SpecError::RelativeDegree { rho: 3, .. })
        ));
    }
}
