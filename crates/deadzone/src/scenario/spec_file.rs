//! The JSON form of a run specification: the flat object of field `spec` in a run's report.

use serde::{Deserialize, Serialize};

use super::kinds::{Condition, LinearizationKind};
use super::schema::CompensatorSpec;
use super::sensing::Sensing;
use super::spec::{
    length, ControllerDesign, DesignParts, Experiment, PlantSpec, RobustDesign, RunParts, RunSpec,
    SpecError,
};
use crate::signals::Signals;

/// The JSON form of a [`RunSpec`] (field `spec` of a run's report): every number flat, in
/// this order. Reading one back checks it as [`RunSpec::new`] does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpecFile {
    /// Scenario name.
    pub scenario: String,
    /// Case name: `flex`, `flexdamp`, or the model's name.
    pub case: String,
    /// Condition.
    pub condition: Condition,
    /// The plant.
    pub plant: PlantSpec,
    /// Number of states `n`.
    pub n: usize,
    /// True widths `[d₊, d₋]`.
    pub d: [f64; 2],
    /// Relative degree `ρ`.
    pub rho: usize,
    /// `α(x₀)`.
    pub alpha: f64,
    /// Tracking gains `F`.
    #[serde(rename = "F")]
    pub f: Vec<f64>,
    /// Lyapunov matrix `P` (rows).
    #[serde(rename = "P")]
    pub p: Vec<Vec<f64>>,
    /// `Pb`.
    #[serde(rename = "Pb")]
    pub pb: Vec<f64>,
    /// Adaptation gain `γ`.
    pub gamma: f64,
    /// e-modification gain `k_e`.
    pub k_e: f64,
    /// Projection bounds of `d̂`.
    pub d_max: Option<[f64; 2]>,
    /// Smallest admissible `|α|`.
    pub alpha_min: f64,
    /// Stop ratio of `|α|`.
    pub alpha_ratio_min: f64,
    /// Names and units of the signals.
    pub signals: Signals,
    /// How the normal form is computed.
    pub linearization: LinearizationKind,
    /// Amplitude of `r_d`.
    pub amp: f64,
    /// Constant part of `r_d`.
    pub bias: f64,
    /// `ω` \[rad/s\].
    pub omega: f64,
    /// Period of `r_d` \[s\].
    pub period: f64,
    /// Control period \[s\].
    pub ts: f64,
    /// Number of control periods.
    pub steps: usize,
    /// RK4 sub-steps per period.
    pub substeps: usize,
    /// Divergence bound.
    pub state_bound: f64,
    /// CSV decimation.
    pub csv_every: usize,
    /// `x(0)`.
    pub x0: Vec<f64>,
    /// `z_m(0)`.
    pub zm0: Vec<f64>,
    /// `d̂(0)` as the controller starts.
    pub dhat0: [f64; 2],
    /// The compensator.
    pub compensator: CompensatorSpec,
    /// The nominal plant, where it differs from the true plant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal_plant: Option<PlantSpec>,
    /// The robust mode or baseline (conditions `robust`, `adrc`, `pid`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustDesign>,
    /// How the controller sees the plant and drives it (absent: the exact state and an
    /// ideal drive).
    #[serde(default, skip_serializing_if = "Sensing::is_default")]
    pub sensing: Sensing,
}

impl From<RunSpec> for RunSpecFile {
    fn from(spec: RunSpec) -> Self {
        let (case, n, rho, dhat0) = (spec.case().to_string(), spec.n(), spec.rho(), spec.dhat0());
        let RunParts {
            scenario,
            condition,
            plant,
            nominal,
            design,
            experiment: e,
            signals,
            sensing,
        } = spec.into_parts();
        let d = design.into_parts();
        Self {
            scenario,
            case,
            condition,
            plant,
            n,
            d: e.d,
            rho,
            alpha: d.alpha,
            f: d.f,
            p: d.p,
            pb: d.pb,
            gamma: d.gamma,
            k_e: d.k_e,
            d_max: d.d_max,
            alpha_min: d.alpha_min,
            alpha_ratio_min: e.alpha_ratio_min,
            signals,
            linearization: d.linearization,
            amp: d.amp,
            bias: d.bias,
            omega: e.omega,
            period: e.period,
            ts: e.ts,
            steps: e.steps,
            substeps: e.substeps,
            state_bound: e.state_bound,
            csv_every: e.csv_every,
            x0: e.x0,
            zm0: d.zm0,
            dhat0,
            compensator: d.compensator,
            nominal_plant: nominal,
            robust: d.robust,
            sensing,
        }
    }
}

impl TryFrom<RunSpecFile> for RunSpec {
    type Error = SpecError;

    fn try_from(f: RunSpecFile) -> Result<Self, SpecError> {
        if f.case != f.plant.name() {
            return Err(SpecError::Case {
                case: f.case,
                plant: f.plant.name().into(),
            });
        }
        let what = "the plant and the design";
        length("n", f.n, f.plant.n(), what)?;
        length("rho", f.rho, f.f.len(), what)?;
        let design = ControllerDesign::new(DesignParts {
            alpha: f.alpha,
            f: f.f,
            p: f.p,
            pb: f.pb,
            gamma: f.gamma,
            k_e: f.k_e,
            d_max: f.d_max,
            alpha_min: f.alpha_min,
            linearization: f.linearization,
            compensator: f.compensator,
            dhat0: f.dhat0,
            amp: f.amp,
            bias: f.bias,
            zm0: f.zm0,
            robust: f.robust,
        })?;
        RunSpec::new(RunParts {
            scenario: f.scenario,
            condition: f.condition,
            plant: f.plant,
            nominal: f.nominal_plant,
            design,
            experiment: Experiment {
                d: f.d,
                omega: f.omega,
                period: f.period,
                ts: f.ts,
                steps: f.steps,
                substeps: f.substeps,
                state_bound: f.state_bound,
                alpha_ratio_min: f.alpha_ratio_min,
                csv_every: f.csv_every,
                x0: f.x0,
            },
            signals: f.signals,
            sensing: f.sensing,
        })
    }
}
