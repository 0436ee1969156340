//! Scenario files (TOML): every number of an experiment, with the `main` scenario of
//! docs/scenario.md as the default of each field, and their validation into runnable [`RunSpec`]s.
//!
//! One concept a file, each importing only those above it:
//!
//! - [`kinds`]: the named choices (cases, conditions, design route, compensator, membership,
//!   linearization);
//! - [`schema`]: the serde types of the file, every table with its default, and
//!   [`studies`]: the `[[sweep]]` and `[montecarlo]` tables;
//! - [`reference`](mod@reference): `[reference]`, the reference input and its amplitude;
//! - [`square`]: `[mimo]`, the references and gains per output and input of a plant of several
//!   inputs;
//! - [`truth`]: `[truth]`, the true plant as offsets from the nominal one (model error);
//! - [`builtin`]: the `main` and `paper` scenarios;
//! - [`error`]: [`ScenarioError`] and the [`FieldPath`] it names;
//! - `validate`: the checks of every field;
//! - [`variable`]: a numeric field named by its path, set by sweeps and Monte Carlo studies;
//! - `resolve`: the design of each run, into the typed [`spec::RunSpec`] (its JSON form is
//!   [`spec_file`]), with `resolve/robust`: the `[robust]` and `[pid]` tables, into the
//!   run's [`RobustDesign`].
//!
//! ```toml
//! name = "main"
//! case = ["flex", "flexdamp"]          # or one of them
//! condition = ["nodz", "dz", "dzcomp"] # or a subset
//! horizon = 72.0                       # [s], a whole number of control periods sim.ts
//! x0 = [0.0, 0.0, 0.0, 0.0]
//! dhat0 = [0.0, 0.0]
//!
//! [plant]      # (46); b is the damping of case flexdamp (flex is undamped)
//! M = 1.0
//! g = 9.8
//! L = 1.0
//! I = 1.5
//! J = 0.2
//! ke = 10.0
//! b = 0.07
//!
//! [deadzone]
//! d_plus = 0.2
//! d_minus = 0.2
//!
//! [reference]  # r_d = amp sin(2π t/period), amp = F[0]·a, or amp given directly
//! period = 18.0
//! a = 1.0
//!
//! [sim]
//! ts = 0.001
//! substeps = 1
//! state_bound = 1e6
//! csv_every = 1
//!
//! [design]     # F = (s+p)^ρ, σ-design of P, γ = λp/α², k_e = κ α F₀/(p d_nom)
//! p = 5.0
//! lambda = 1.0
//! kappa = 0.01
//! d_nom = 0.2
//! route = "sigma"   # or "lyapunov": P from P Ac + Acᵀ P = −2 q I
//!
//! [flexdamp]   # per-case overrides: F, Pb, gamma, k_e, zm0
//! gamma = 50.0
//! ```

pub mod builtin;
pub mod error;
pub mod kinds;
pub mod reference;
mod resolve;
pub mod schema;
pub mod sensing;
pub mod spec;
pub mod spec_file;
pub mod square;
pub mod studies;
#[cfg(all(test, feature = "scenario-files"))]
mod tests;
pub mod truth;
pub(crate) mod validate;
pub mod variable;

pub(crate) use error::invalid;
pub use error::{FieldPath, Reason, ScenarioError, Segment};
pub use kinds::{Case, CompensatorKind, Condition, LinearizationKind, MembershipKind, Route};
pub use schema::{
    Amplitude, AnalysisSpec, CaseOverrides, CompensatorSpec, DeadzoneSpec, DesignSpec,
    InputDeadzone, OutputSpec, PidSpec, ReferenceSpec, RobustSpec, Scenario, SimSpec, TheoremSpec,
    DEFAULT_CSV_ROWS, DEFAULT_TRANSIENT,
};
pub use sensing::{
    counts_quantum, ActuatorSpec, Channel, ChannelSpec, Estimator, EstimatorKind, EstimatorSpec,
    Sensing, SensorsSpec,
};
pub use spec::{
    ControllerDesign, DesignParts, Experiment, PlantSpec, RobustDesign, RunParts, RunSpec,
    SpecError,
};
pub use spec_file::RunSpecFile;
pub use studies::{AxisValues, Distribution, MonteCarloSpec, Normal, Scale, SweepAxis, Vary};
pub use truth::TruthSpec;
pub use validate::{MAX_STEPS, RELATIVE_DEGREE_TOL};
pub use variable::{with_values, Variable};

use crate::signals::Signals;

impl Scenario {
    /// Parses a scenario file given as bytes: [`ScenarioError::NotText`] if they are not
    /// UTF-8, else as [`from_toml`](Self::from_toml).
    #[cfg(feature = "scenario-files")]
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, ScenarioError> {
        let text = std::str::from_utf8(bytes).map_err(|e| ScenarioError::NotText {
            offset: e.valid_up_to(),
        })?;
        Self::from_toml(text)
    }

    /// Parses a scenario file; unknown fields and wrong types are errors with line and column.
    #[cfg(feature = "scenario-files")]
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        // `a` defaults to 1 rad only when neither amplitude is given (`ReferenceSpec`).
        toml::from_str(text).map_err(ScenarioError::Parse)
    }

    /// The names and units of the plant's signals: the arm's, or those the `[model]` declares
    /// (`x1…xn`, `y`, `u` and no units where it declares none, or where it is invalid).
    pub fn signals(&self) -> Signals {
        match &self.model {
            None => Signals::arm(),
            Some(m) => m.signals().unwrap_or_else(|_| Signals::unnamed(m.f.len())),
        }
    }

    /// The scenario as TOML.
    #[cfg(feature = "scenario-files")]
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scenario serializes")
    }
}
