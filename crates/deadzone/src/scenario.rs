//! Scenario files (TOML): every number of an experiment, with the `main` scenario of
//! SCENARIO.md as the default of each field, and their validation into runnable [`RunSpec`]s.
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

use serde::{Deserialize, Deserializer, Serialize};

use crate::analysis::{analyze, halton_box, Analysis, AnalysisConfig, Verdict};
use crate::design::{self, LinearDesign};
use crate::format::{number, significant};
use crate::plant::{ArmParams, FlexArm, Linearization, ModelPlant, ModelSpec};
use crate::signals::Signals;
use crate::study::montecarlo::MonteCarloSpec;
use crate::study::sweep::SweepAxis;

/// The plant case of the paper's experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Case {
    /// `b = 0`: flexible joint, relative degree 4.
    Flex,
    /// `b > 0`: flexible joint with damping, relative degree 3.
    Flexdamp,
}

impl Case {
    /// All cases, in report order.
    pub const ALL: [Case; 2] = [Case::Flex, Case::Flexdamp];

    /// The name used in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Case::Flex => "flex",
            Case::Flexdamp => "flexdamp",
        }
    }

    /// The relative degree of the arm in this case.
    pub fn rho(self) -> usize {
        match self {
            Case::Flex => 4,
            Case::Flexdamp => 3,
        }
    }
}

/// The experimental condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Condition {
    /// No deadzone: `u = v = w`.
    Nodz,
    /// Deadzone, no compensation: `u = N(w)`.
    Dz,
    /// Deadzone and the adaptive fuzzy compensator: `u = N(w + d̂ᵀX(w))`.
    Dzcomp,
}

impl Condition {
    /// All conditions, in report order.
    pub const ALL: [Condition; 3] = [Condition::Nodz, Condition::Dz, Condition::Dzcomp];

    /// The name used in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Condition::Nodz => "nodz",
            Condition::Dz => "dz",
            Condition::Dzcomp => "dzcomp",
        }
    }

    /// A label for figures.
    pub fn label(self) -> &'static str {
        match self {
            Condition::Nodz => "no deadzone",
            Condition::Dz => "deadzone",
            Condition::Dzcomp => "deadzone + adaptive fuzzy compensator",
        }
    }

    /// Whether the actuator has the deadzone.
    pub fn has_deadzone(self) -> bool {
        self != Condition::Nodz
    }
}

/// A scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Name of the scenario (output folder).
    pub name: String,
    /// The cases to run.
    #[serde(deserialize_with = "cases")]
    pub case: Vec<Case>,
    /// The conditions to run for each case.
    #[serde(deserialize_with = "conditions")]
    pub condition: Vec<Condition>,
    /// Horizon \[s\]: a whole number of control periods `sim.ts`.
    pub horizon: f64,
    /// Initial plant state `x(0)` (default: zero).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x0: Option<Vec<f64>>,
    /// Initial width estimates `d̂(0)` of the compensated condition \[N·m\].
    pub dhat0: [f64; 2],
    /// Physical parameters; `b` is the damping of case `flexdamp` (case `flex` has `b = 0`).
    pub plant: ArmParams,
    /// True deadzone widths.
    pub deadzone: DeadzoneSpec,
    /// Reference input.
    pub reference: ReferenceSpec,
    /// Sampling and integration.
    pub sim: SimSpec,
    /// Design recipe.
    pub design: DesignSpec,
    /// Overrides for case `flex`.
    pub flex: CaseOverrides,
    /// Overrides for case `flexdamp`.
    pub flexdamp: CaseOverrides,
    /// A plant written as text (instead of the built-in arm).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelSpec>,
    /// Overrides of the designed values for a `[model]` plant.
    pub tuning: CaseOverrides,
    /// The region `deadzone analyze` samples.
    pub analysis: AnalysisSpec,
    /// The compensator of condition `dzcomp`.
    pub compensator: CompensatorSpec,
    /// The axes of `deadzone sweep`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub sweep: Vec<SweepAxis>,
    /// The study of `deadzone montecarlo`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub montecarlo: Option<MonteCarloSpec>,
}

/// The region and tolerances of `deadzone analyze`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalysisSpec {
    /// Lower corner of the sampled box (default `x0 − 1`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lo: Option<Vec<f64>>,
    /// Upper corner of the sampled box (default `x0 + 1`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hi: Option<Vec<f64>>,
    /// Number of samples (Halton sequence).
    pub samples: usize,
    /// Relative tolerance of the zero tests.
    pub rel_tol: f64,
    /// `|α| < singular_ratio · |α(x0)|` is reported as near-singular.
    pub singular_ratio: f64,
    /// Equilibrium for the zero dynamics (default `x0`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub equilibrium: Option<Vec<f64>>,
    /// Run even when the analysis says the method does not apply (unstable zero dynamics, a
    /// relative degree that is not defined, `α` changing sign over the region): the user
    /// accepts it explicitly. `run`, `compare`, `sweep` and `montecarlo` refuse such a plant
    /// otherwise. With it, a relative degree that holds at `x0` only is taken at the point.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub accept_not_applicable: bool,
}

impl Default for AnalysisSpec {
    fn default() -> Self {
        Self {
            lo: None,
            hi: None,
            samples: 2000,
            rel_tol: 1e-9,
            singular_ratio: 1e-3,
            equilibrium: None,
            accept_not_applicable: false,
        }
    }
}

/// True deadzone widths (10), both positive, in N·m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DeadzoneSpec {
    /// Right width `d₊` (breakpoint `+d₊`).
    pub d_plus: f64,
    /// Left width `d₋` (breakpoint `−d₋`).
    pub d_minus: f64,
}

/// The reference input `r_d(t) = amp sin(2π t / period)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReferenceSpec {
    /// Period \[s\].
    pub period: f64,
    /// Amplitude of `z_m1` \[rad\]: `amp = F[0]·a`. Exclusive with `amp`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub a: Option<f64>,
    /// Amplitude of `r_d` itself. Exclusive with `a`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amp: Option<f64>,
    /// Operating point of `z_m1` (units of `y`): adds `F[0]·offset` to `r_d` and starts
    /// `z_m` at `[offset, 0, …]` unless `zm0` is given.
    pub offset: f64,
}

/// Sampling, integration and output density.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimSpec {
    /// Control period `T_s` \[s\].
    pub ts: f64,
    /// RK4 sub-steps per control period.
    pub substeps: usize,
    /// `|x_i|` or `|z_m,i|` beyond this stops a run as diverged.
    pub state_bound: f64,
    /// Write every `csv_every`-th control instant to the CSV (metrics use all of them).
    pub csv_every: usize,
}

/// How `P` is designed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Route {
    /// The σ-design of SCENARIO.md (`Pb` = coefficients of `(s + p)^(ρ−1)`).
    Sigma,
    /// The paper's route: `P A_c + A_cᵀ P = −2Q` with `Q = q I`.
    Lyapunov,
}

/// What compensates the deadzone in condition `dzcomp` (the baselines of a comparison).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CompensatorKind {
    /// The adaptive fuzzy compensator (the paper's method).
    #[default]
    Adaptive,
    /// A fixed inverse with the true widths: the ideal that adaptation should approach.
    FixedTrue,
    /// A fixed inverse with the nominal (wrong) widths `compensator.nominal`.
    FixedNominal,
    /// No compensation.
    None,
}

/// The membership functions of the precompensator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MembershipKind {
    /// The crisp indicators of (14).
    #[default]
    Crisp,
    /// `X₊ = (1 + tanh(w/ε))/2`: no switching of `v` at `w = 0`.
    Tanh,
}

/// The compensator of condition `dzcomp`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CompensatorSpec {
    /// Which compensator.
    pub kind: CompensatorKind,
    /// Its membership functions.
    pub membership: MembershipKind,
    /// Width `ε` of the tanh membership (units of `w`).
    pub epsilon: f64,
    /// Widths of the fixed nominal inverse (default `[d_nom, d_nom]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nominal: Option<[f64; 2]>,
}

impl Default for CompensatorSpec {
    fn default() -> Self {
        Self {
            kind: CompensatorKind::Adaptive,
            membership: MembershipKind::Crisp,
            epsilon: 0.01,
            nominal: None,
        }
    }
}

/// How `ξ = T(x)`, `α` and `β` are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinearizationKind {
    /// Hand-coded where the plant has it (the built-in arm), the engine otherwise.
    #[default]
    Auto,
    /// The hand-coded forms of ERRATA part B (built-in arm only).
    Hand,
    /// The engine: Lie derivatives of the plant by automatic differentiation.
    Engine,
}

/// The design recipe of SCENARIO.md.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DesignSpec {
    /// Closed-loop pole `−p` of multiplicity `ρ` \[1/s\].
    pub p: f64,
    /// Quasi-static adaptation rate `λ` [1/s]: `γ = λ p / α²`.
    pub lambda: f64,
    /// Relative leakage `κ`: `k_e = κ α F₀ / (p d_nom)`.
    pub kappa: f64,
    /// Nominal width `d_nom` \[N·m\] used for `k_e` (not the true width).
    pub d_nom: f64,
    /// How `P` is designed.
    pub route: Route,
    /// `Q = q I` for the Lyapunov route.
    pub q: f64,
    /// Optional projection of `d̂` onto `[0, d_max]` \[N·m\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub d_max: Option<[f64; 2]>,
    /// Smallest admissible `|α(x)|`.
    pub alpha_min: f64,
    /// A run stops when `α(x)` changes sign or `|α(x)| < alpha_ratio_min · |α(x₀)|`
    /// (in `[0, 1)`; 0 keeps only the sign test).
    pub alpha_ratio_min: f64,
    /// Hand-coded normal form or the automatic engine.
    pub linearization: LinearizationKind,
}

/// Per-case overrides of the designed values.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CaseOverrides {
    /// Tracking gains `F` (length `ρ`, Hurwitz). With `design.route = "sigma"`, `P` and `Pb`
    /// keep the recipe's values from `p`; with `"lyapunov"` they follow from this `F`.
    #[serde(rename = "F", skip_serializing_if = "Option::is_none")]
    pub f: Option<Vec<f64>>,
    /// `Pb` (length `ρ`).
    #[serde(rename = "Pb", skip_serializing_if = "Option::is_none")]
    pub pb: Option<Vec<f64>>,
    /// Adaptation gain `γ` (`Γ = γI`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
    /// e-modification gain `k_e`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k_e: Option<f64>,
    /// `z_m(0)` (length `ρ`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zm0: Option<Vec<f64>>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self::main()
    }
}

impl Default for DeadzoneSpec {
    fn default() -> Self {
        Self {
            d_plus: 0.2,
            d_minus: 0.2,
        }
    }
}

impl Default for ReferenceSpec {
    fn default() -> Self {
        Self {
            period: 18.0,
            a: None,
            amp: None,
            offset: 0.0,
        }
    }
}

impl Default for SimSpec {
    fn default() -> Self {
        Self {
            ts: 1e-3,
            substeps: 1,
            state_bound: 1e6,
            csv_every: 1,
        }
    }
}

impl Default for DesignSpec {
    fn default() -> Self {
        Self {
            p: 5.0,
            lambda: 1.0,
            kappa: 0.01,
            d_nom: 0.2,
            route: Route::Sigma,
            q: 1.0,
            d_max: None,
            alpha_min: 1e-12,
            alpha_ratio_min: crate::sim::DEFAULT_ALPHA_RATIO_MIN,
            linearization: LinearizationKind::Auto,
        }
    }
}

fn cases<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Case>, D::Error> {
    one_or_many(d, "case", "a case name (flex, flexdamp) or a list of them")
}

fn conditions<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Condition>, D::Error> {
    one_or_many(
        d,
        "condition",
        "a condition (nodz, dz, dzcomp) or a list of them",
    )
}

/// One value or a list of them, as a list. The inner value's own error (`unknown variant
/// `stiff`, expected `flex` or `flexdamp``) is forwarded, prefixed with `field`; an untagged
/// enum would replace it by "data did not match any variant".
fn one_or_many<'de, D, T>(
    d: D,
    field: &'static str,
    expected: &'static str,
) -> Result<Vec<T>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    use serde::de::{self, value, Error as _};
    struct Visitor<T> {
        field: &'static str,
        expected: &'static str,
        item: std::marker::PhantomData<T>,
    }
    impl<'de, T: Deserialize<'de>> de::Visitor<'de> for Visitor<T> {
        type Value = Vec<T>;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str(self.expected)
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<Vec<T>, E> {
            T::deserialize(value::StrDeserializer::<E>::new(v))
                .map(|t| vec![t])
                .map_err(|e| E::custom(format!("{}: {e}", self.field)))
        }
        fn visit_seq<A: de::SeqAccess<'de>>(self, seq: A) -> Result<Vec<T>, A::Error> {
            Vec::<T>::deserialize(value::SeqAccessDeserializer::new(seq))
                .map_err(|e| A::Error::custom(format!("{}: {e}", self.field)))
        }
    }
    d.deserialize_any(Visitor {
        field,
        expected,
        item: std::marker::PhantomData,
    })
    .map_err(|e: D::Error| {
        // A type error raised by the visitor itself ("invalid type: integer, expected …").
        let text = e.to_string();
        if text.starts_with(field) {
            e
        } else {
            D::Error::custom(format!("{field}: {text}"))
        }
    })
}

/// A scenario that cannot be run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The file is not valid TOML or has an unknown field or a value of the wrong type.
    #[error("{0}")]
    Parse(String),
    /// The analysis says the method does not apply to the plant.
    #[error(
        "the method does not apply to {plant}: {reason} (deadzone analyze shows the analysis; \
         set analysis.accept_not_applicable = true to run it anyway)"
    )]
    NotApplicable {
        /// The plant (case or model name).
        plant: String,
        /// The verdict's reason.
        reason: String,
    },
    /// A field has an impossible value.
    #[error("{field}: {reason}")]
    Invalid {
        /// The field, as written in the file (`plant.I`, `flex.F`, …).
        field: String,
        /// Why.
        reason: String,
    },
}

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        field: field.into(),
        reason: reason.into(),
    }
}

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

/// Everything one run needs, fully resolved (this is what the JSON report records).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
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
    /// True widths `[d₊, d₋]` of the actuator deadzone (unused for `nodz`).
    pub d: [f64; 2],
    /// Relative degree `ρ`.
    pub rho: usize,
    /// `α(x₀)` used by the gain recipe.
    pub alpha: f64,
    /// Tracking gains `F`.
    #[serde(rename = "F")]
    pub f: Vec<f64>,
    /// Lyapunov matrix `P` (rows), used for `V(t)`.
    #[serde(rename = "P")]
    pub p: Vec<Vec<f64>>,
    /// `Pb` used by the tuning law.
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
    /// The run stops when `α` changes sign or `|α| < alpha_ratio_min · |α(x₀)|`.
    pub alpha_ratio_min: f64,
    /// Names and units of the plant's states, input and output.
    pub signals: Signals,
    /// How the normal form is computed.
    pub linearization: LinearizationKind,
    /// Amplitude of `r_d`.
    pub amp: f64,
    /// Constant part of `r_d`, `F[0]·offset`.
    pub bias: f64,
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
    /// CSV decimation.
    pub csv_every: usize,
    /// `x(0)`.
    pub x0: Vec<f64>,
    /// `z_m(0)`.
    pub zm0: Vec<f64>,
    /// `d̂(0)` (zero unless compensated; the fixed widths of a fixed inverse).
    pub dhat0: [f64; 2],
    /// The compensator (kind `none` unless the condition is `dzcomp`).
    pub compensator: CompensatorSpec,
    /// The plant the controller is designed for, where it differs from the true `plant`
    /// (Monte Carlo over plant parameters).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nominal_plant: Option<PlantSpec>,
}

impl RunSpec {
    /// `<case>_<condition>`, the file stem of this run.
    pub fn stem(&self) -> String {
        format!("{}_{}", self.case, self.condition.name())
    }
}

impl Scenario {
    /// The `main` scenario of SCENARIO.md.
    pub fn main() -> Self {
        Self {
            name: "main".into(),
            case: Case::ALL.to_vec(),
            condition: Condition::ALL.to_vec(),
            horizon: 72.0,
            x0: None,
            dhat0: [0.0; 2],
            plant: ArmParams::default(),
            deadzone: DeadzoneSpec::default(),
            reference: ReferenceSpec {
                period: 18.0,
                a: Some(1.0),
                amp: None,
                offset: 0.0,
            },
            sim: SimSpec::default(),
            design: DesignSpec::default(),
            flex: CaseOverrides::default(),
            flexdamp: CaseOverrides::default(),
            model: None,
            tuning: CaseOverrides::default(),
            analysis: AnalysisSpec::default(),
            compensator: CompensatorSpec::default(),
            sweep: Vec::new(),
            montecarlo: None,
        }
    }

    /// The `paper` scenario of SCENARIO.md: `r_d = sin(2πt/1800)` over 1800 s (1.8 M steps a
    /// run); its CSV keeps every 100th control instant.
    pub fn paper() -> Self {
        let mut s = Self::main();
        s.name = "paper".into();
        s.horizon = 1800.0;
        s.reference = ReferenceSpec {
            period: 1800.0,
            a: None,
            amp: Some(1.0),
            offset: 0.0,
        };
        s.sim.csv_every = 100;
        s
    }

    /// A built-in scenario by name.
    pub fn builtin(name: &str) -> Option<Self> {
        match name {
            "main" => Some(Self::main()),
            "paper" => Some(Self::paper()),
            _ => None,
        }
    }

    /// Parses a scenario file; unknown fields and wrong types are errors with line and column.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        let mut s: Scenario = toml::from_str(text)
            .map_err(|e| ScenarioError::Parse(e.to_string().trim_end().into()))?;
        // `a` defaults to 1 rad only when neither amplitude is given.
        if s.reference.a.is_none() && s.reference.amp.is_none() {
            s.reference.a = Some(1.0);
        }
        Ok(s)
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
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scenario serializes")
    }

    /// Checks every field and resolves the runs, case by case and condition by condition.
    pub fn runs(&self) -> Result<Vec<RunSpec>, ScenarioError> {
        self.check_common()?;
        let mut out = Vec::new();
        if let Some(model) = &self.model {
            let plant = self.model_plant(model)?;
            for &condition in &self.condition {
                out.push(self.resolve_model(model, &plant, condition)?);
            }
        } else {
            for &case in &self.case {
                for &condition in &self.condition {
                    out.push(self.resolve_arm(case, condition)?);
                }
            }
        }
        Ok(out)
    }

    fn check_common(&self) -> Result<(), ScenarioError> {
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(invalid(
                "name",
                format!(
                    "must be a non-empty word of letters, digits, '-' or '_', got {}",
                    quoted(&self.name)
                ),
            ));
        }
        if self.case.is_empty() {
            return Err(invalid("case", "at least one case is needed"));
        }
        if self.condition.is_empty() {
            return Err(invalid("condition", "at least one condition is needed"));
        }
        for (field, dup) in [
            ("case", has_duplicates(&self.case)),
            ("condition", has_duplicates(&self.condition)),
        ] {
            if dup {
                return Err(invalid(field, "lists a value twice"));
            }
        }
        positive("sim.ts", self.sim.ts)?;
        positive("horizon", self.horizon)?;
        positive("reference.period", self.reference.period)?;
        // N = horizon / Ts control periods must be whole; the reference's period is free
        // (SCENARIO.md's runs happen to span whole periods of the sine, but nothing needs it).
        whole_multiple("horizon", self.horizon, "sim.ts", self.sim.ts)?;
        let steps = self.horizon / self.sim.ts;
        if steps > MAX_STEPS as f64 {
            return Err(invalid(
                "horizon",
                format!(
                    "horizon / sim.ts = {} control steps; at most {} are recorded (use a larger sim.ts or a shorter horizon)",
                    significant(steps, 4),
                    number(MAX_STEPS as f64)
                ),
            ));
        }
        if self.sim.substeps == 0 || self.sim.substeps > 10_000 {
            return Err(invalid(
                "sim.substeps",
                format!("must be 1 to 10000, got {}", self.sim.substeps),
            ));
        }
        if self.analysis.samples > 1_000_000 {
            return Err(invalid(
                "analysis.samples",
                format!("at most 1000000, got {}", self.analysis.samples),
            ));
        }
        if self.sim.csv_every == 0 {
            return Err(invalid("sim.csv_every", "must be at least 1"));
        }
        positive("sim.state_bound", self.sim.state_bound)?;
        non_negative("deadzone.d_plus", self.deadzone.d_plus)?;
        non_negative("deadzone.d_minus", self.deadzone.d_minus)?;
        match (self.reference.a, self.reference.amp) {
            (Some(_), Some(_)) => {
                return Err(invalid(
                    "reference.amp",
                    "give either reference.a (the z_m1 amplitude) or reference.amp, not both",
                ))
            }
            (Some(a), None) => {
                finite("reference.a", a)?;
            }
            (None, Some(amp)) => {
                finite("reference.amp", amp)?;
            }
            (None, None) => return Err(invalid("reference.a", "an amplitude is needed")),
        }
        if self.compensator.membership == MembershipKind::Tanh {
            positive("compensator.epsilon", self.compensator.epsilon)?;
        }
        if let Some(n) = self.compensator.nominal {
            non_negative("compensator.nominal[0]", n[0])?;
            non_negative("compensator.nominal[1]", n[1])?;
        }
        positive("design.p", self.design.p)?;
        positive("design.lambda", self.design.lambda)?;
        non_negative("design.kappa", self.design.kappa)?;
        positive("design.d_nom", self.design.d_nom)?;
        if !self.design.d_nom.is_normal() {
            return Err(invalid(
                "design.d_nom",
                format!(
                    "must be a normal positive number (at least {}), got {}: k_e = kappa alpha F0/(p d_nom) would be inf",
                    number(f64::MIN_POSITIVE),
                    // A subnormal carries fewer than 6 digits: 1e-320 is 9.99989e-321.
                    significant(self.design.d_nom, 3)
                ),
            ));
        }
        positive("design.q", self.design.q)?;
        non_negative("design.alpha_min", self.design.alpha_min)?;
        if !(0.0..1.0).contains(&self.design.alpha_ratio_min) {
            return Err(invalid(
                "design.alpha_ratio_min",
                format!(
                    "must be in [0, 1) (a fraction of |alpha(x0)|), got {}",
                    number(self.design.alpha_ratio_min)
                ),
            ));
        }
        if let Some(m) = self.design.d_max {
            positive("design.d_max[0]", m[0])?;
            positive("design.d_max[1]", m[1])?;
        }
        let n = self.model.as_ref().map_or(4, |m| m.f.len());
        let what = if self.model.is_some() {
            "the model"
        } else {
            "the arm"
        };
        if let Some(x0) = &self.x0 {
            if x0.len() != n {
                return Err(invalid(
                    "x0",
                    format!("{what} has {n} states, got {} values", x0.len()),
                ));
            }
            for (i, v) in x0.iter().enumerate() {
                finite(&format!("x0[{i}]"), *v)?;
            }
        }
        finite("reference.offset", self.reference.offset)?;
        if self.model.is_some() {
            let defaults = Scenario::main();
            for (field, used) in [
                ("case", self.case != defaults.case),
                ("plant", self.plant != defaults.plant),
                ("flex", self.flex != CaseOverrides::default()),
                ("flexdamp", self.flexdamp != CaseOverrides::default()),
            ] {
                if used {
                    return Err(invalid(
                        field,
                        "is for the built-in arm; a [model] plant is tuned in [tuning]",
                    ));
                }
            }
            if self.design.linearization == LinearizationKind::Hand {
                return Err(invalid(
                    "design.linearization",
                    "\"hand\" exists only for the built-in arm; a [model] uses the engine",
                ));
            }
        } else if self.tuning != CaseOverrides::default() {
            return Err(invalid(
                "tuning",
                "is for [model] plants; the arm is tuned in [flex] and [flexdamp]",
            ));
        }
        for (i, v) in self.dhat0.iter().enumerate() {
            finite(&format!("dhat0[{i}]"), *v)?;
        }
        FlexArm::new(self.plant).map_err(|e| match e {
            crate::plant::PlantError::Parameter {
                field,
                reason,
                value,
            } => invalid(format!("plant.{field}"), format!("{reason} (got {value})")),
        })?;
        Ok(())
    }

    fn overrides(&self, case: Case) -> &CaseOverrides {
        match case {
            Case::Flex => &self.flex,
            Case::Flexdamp => &self.flexdamp,
        }
    }

    /// Half the width of the analysis box per state (1 where `[analysis]` gives no box or a
    /// malformed one): the scale of the neighbourhood on which the relative degree is checked.
    fn region_scale(&self, n: usize) -> Vec<f64> {
        match (&self.analysis.lo, &self.analysis.hi) {
            (Some(lo), Some(hi)) if lo.len() == n && hi.len() == n => lo
                .iter()
                .zip(hi)
                .map(|(l, h)| 0.5 * (h - l).abs())
                .collect(),
            _ => vec![1.0; n],
        }
    }

    fn x0(&self, n: usize) -> Vec<f64> {
        self.x0.clone().unwrap_or_else(|| vec![0.0; n])
    }

    fn model_plant(&self, model: &ModelSpec) -> Result<ModelPlant, ScenarioError> {
        if !model
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
            || model.name.is_empty()
        {
            return Err(invalid(
                "model.name",
                format!(
                    "must be a word of letters, digits, '-' or '_', got {}",
                    quoted(&model.name)
                ),
            ));
        }
        let plant = ModelPlant::new(model).map_err(|e| invalid(e.field, e.reason))?;
        let x0 = self.x0(plant.n());
        if let Err((field, ns)) = plant.check_smooth(&x0) {
            return Err(invalid(field, format!("{ns} at x0 = {}", numbers(&x0))));
        }
        Ok(plant)
    }

    fn resolve_arm(&self, case: Case, condition: Condition) -> Result<RunSpec, ScenarioError> {
        let rho = case.rho();
        let mut plant = self.plant;
        match case {
            Case::Flex => plant.b = 0.0,
            Case::Flexdamp => {
                if plant.b <= 0.0 {
                    return Err(invalid(
                        "plant.b",
                        format!(
                            "case flexdamp needs joint damping b > 0, got {}",
                            number(plant.b)
                        ),
                    ));
                }
            }
        }
        let arm = FlexArm::new(plant).map_err(|e| invalid("plant", e.to_string()))?;
        let x0: [f64; 4] = self.x0(4).try_into().expect("checked length");
        let alpha = match case {
            Case::Flex => Linearization::<4, 4>::normal_form(&arm, &x0).alpha,
            Case::Flexdamp => Linearization::<4, 3>::normal_form(&arm, &x0).alpha,
        };
        let linearization = match self.design.linearization {
            LinearizationKind::Auto => LinearizationKind::Hand,
            k => k,
        };
        self.finish(
            case.name(),
            PlantSpec::Arm {
                case,
                params: plant,
            },
            4,
            rho,
            alpha,
            linearization,
            self.overrides(case),
            condition,
            Signals::arm(),
        )
    }

    fn resolve_model(
        &self,
        model: &ModelSpec,
        plant: &ModelPlant,
        condition: Condition,
    ) -> Result<RunSpec, ScenarioError> {
        let x0 = self.x0(plant.n());
        // A relative degree that holds at x0 only is refused unless the user accepts a plant
        // the method does not apply to; the point's own degree is used then.
        let scale = self.region_scale(plant.n());
        let scale = (!self.analysis.accept_not_applicable).then_some(&scale[..]);
        let degree = plant
            .relative_degree_at(&x0, scale, RELATIVE_DEGREE_TOL)
            .map_err(|e| invalid("model", e.to_string()))?;
        let rho = degree.rho;
        self.finish(
            &model.name,
            PlantSpec::Model(model.clone()),
            plant.n(),
            rho,
            degree.lg_lf[rho - 1],
            LinearizationKind::Engine,
            &self.tuning,
            condition,
            plant.signals().clone(),
        )
    }

    /// The design and every number of a run, for a plant of `n` states and relative degree
    /// `rho` with `α(x₀) = alpha`.
    #[allow(clippy::too_many_arguments)]
    fn finish(
        &self,
        cname: &str,
        plant: PlantSpec,
        n: usize,
        rho: usize,
        alpha: f64,
        linearization: LinearizationKind,
        ov: &CaseOverrides,
        condition: Condition,
        signals: Signals,
    ) -> Result<RunSpec, ScenarioError> {
        let table = if matches!(plant, PlantSpec::Model(_)) {
            "tuning"
        } else {
            cname
        };
        let vec_field =
            |name: &str, v: &Option<Vec<f64>>| -> Result<Option<Vec<f64>>, ScenarioError> {
                match v {
                    None => Ok(None),
                    Some(v) if v.len() != rho => Err(invalid(
                        format!("{table}.{name}"),
                        format!("{cname} has relative degree {rho}, got {} values", v.len()),
                    )),
                    Some(v) => {
                        for (i, x) in v.iter().enumerate() {
                            finite(&format!("{table}.{name}[{i}]"), *x)?;
                        }
                        Ok(Some(v.clone()))
                    }
                }
            };
        if !(alpha.is_finite() && alpha.abs() > self.design.alpha_min) {
            return Err(invalid(
                "x0",
                format!(
                    "alpha(x0) = {} is singular (design.alpha_min = {})",
                    number(alpha),
                    number(self.design.alpha_min)
                ),
            ));
        }
        let f_override = vec_field("F", &ov.f)?;
        let pb_override = vec_field("Pb", &ov.pb)?;
        let offset = self.reference.offset;
        let zm0 = vec_field("zm0", &ov.zm0)?.unwrap_or_else(|| {
            let mut z = vec![0.0; rho];
            z[0] = offset;
            z
        });
        // P = CᵀC + … with C the coefficients of (s + p)^(ρ−1), and F those of (s + p)^ρ:
        // a p so large that they overflow is named here, not as a singular design.
        let largest = |k: usize| {
            design::repeated_root(self.design.p, k)
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()))
        };
        let (c_max, f_max) = (largest(rho - 1), largest(rho));
        if !(c_max * c_max).is_finite() || !f_max.is_finite() {
            return Err(invalid(
                "design.p",
                format!(
                    "{} is too large for relative degree {rho}: F = (s + p)^{rho} reaches {} and P = CᵀC, C = (s + p)^{}, reaches {}; they must be finite",
                    number(self.design.p),
                    number(f_max),
                    rho - 1,
                    number(c_max * c_max)
                ),
            ));
        }
        let design_err =
            |field: String| move |e: design::DesignError| invalid(field, e.to_string());
        // Each override replaces its own value only: with the sigma route, P and Pb follow
        // the recipe from p whatever F is; the Lyapunov route derives P (and Pb) from F.
        let mut lin: LinearDesign = match self.design.route {
            Route::Sigma => {
                design::sigma_design(self.design.p, rho).map_err(design_err("design.p".into()))?
            }
            Route::Lyapunov => {
                let f = f_override
                    .clone()
                    .unwrap_or_else(|| design::repeated_root(self.design.p, rho)[..rho].to_vec());
                let q = nalgebra::DMatrix::identity(rho, rho) * self.design.q;
                design::lyapunov_design(f, &q).map_err(design_err(format!(
                    "{table}.F (with design.route = \"lyapunov\", q = {})",
                    number(self.design.q)
                )))?
            }
        };
        if let Some(f) = f_override {
            if !design::is_hurwitz(&f) {
                return Err(invalid(
                    format!("{table}.F"),
                    format!(
                        "{} does not make A - bF stable (a closed-loop pole has Re >= 0)",
                        numbers(&f)
                    ),
                ));
            }
            lin.f = f;
        }
        // The recipe uses |α| so that a plant with α < 0 gets the same positive gains.
        let gamma = match ov.gamma {
            Some(g) => positive(&format!("{table}.gamma"), g)?,
            None => design::adaptation_gain(self.design.lambda, self.design.p, alpha),
        };
        let k_e = match ov.k_e {
            Some(k) => non_negative(&format!("{table}.k_e"), k)?,
            None => design::emod_gain(
                self.design.kappa,
                alpha.abs(),
                lin.f[0],
                self.design.p,
                self.design.d_nom,
            ),
        };
        // The recipe's products can overflow (or underflow to 0) for extreme inputs: name the
        // input of the recipe, not the derived gain the core would reject at run time.
        if !lin.f.iter().chain(&lin.pb).all(|v| v.is_finite())
            || !lin.p.iter().all(|v| v.is_finite())
        {
            return Err(invalid(
                "design.p",
                format!(
                    "{} is too large: F = (s + p)^{rho} (F[0] = p^{rho} = {}) or P is not finite",
                    number(self.design.p),
                    number(lin.f[0])
                ),
            ));
        }
        if !(gamma.is_finite() && gamma > 0.0) {
            let field = if ov.gamma.is_some() {
                format!("{table}.gamma")
            } else {
                "design.lambda".to_string()
            };
            return Err(invalid(
                field,
                format!(
                    "gamma = lambda p / alpha(x0)^2 = {} is not finite and > 0 (lambda = {}, p = {}, alpha(x0) = {})",
                    number(gamma),
                    number(self.design.lambda),
                    number(self.design.p),
                    number(alpha)
                ),
            ));
        }
        if !k_e.is_finite() {
            return Err(invalid(
                "design.kappa",
                format!(
                    "k_e = kappa alpha F0/(p d_nom) = {} is not finite (kappa = {}, alpha(x0) = {}, F0 = {}, p = {}, d_nom = {})",
                    number(k_e),
                    number(self.design.kappa),
                    number(alpha),
                    number(lin.f[0]),
                    number(self.design.p),
                    number(self.design.d_nom)
                ),
            ));
        }
        let amp = match (self.reference.a, self.reference.amp) {
            (_, Some(amp)) => amp,
            (Some(a), None) => lin.f[0] * a,
            (None, None) => unreachable!("checked"),
        };
        let p_rows = (0..rho)
            .map(|i| (0..rho).map(|j| lin.p[(i, j)]).collect())
            .collect();
        let mut compensator = self.compensator;
        compensator.nominal = Some(compensator.nominal.unwrap_or([self.design.d_nom; 2]));
        if condition != Condition::Dzcomp {
            compensator.kind = CompensatorKind::None;
        }
        Ok(RunSpec {
            scenario: self.name.clone(),
            case: cname.to_string(),
            condition,
            plant,
            n,
            d: [self.deadzone.d_plus, self.deadzone.d_minus],
            rho,
            alpha,
            bias: lin.f[0] * offset,
            f: lin.f.clone(),
            p: p_rows,
            pb: pb_override.unwrap_or(lin.pb),
            gamma,
            k_e,
            d_max: self.design.d_max,
            alpha_min: self.design.alpha_min,
            alpha_ratio_min: self.design.alpha_ratio_min,
            signals,
            linearization,
            amp,
            omega: 2.0 * std::f64::consts::PI / self.reference.period,
            period: self.reference.period,
            ts: self.sim.ts,
            steps: (self.horizon / self.sim.ts).round() as usize,
            substeps: self.sim.substeps,
            state_bound: self.sim.state_bound,
            csv_every: self.sim.csv_every,
            x0: self.x0(n),
            zm0,
            dhat0: match (condition, compensator.kind) {
                (Condition::Dzcomp, CompensatorKind::Adaptive) => self.dhat0,
                (Condition::Dzcomp, CompensatorKind::FixedTrue) => {
                    [self.deadzone.d_plus, self.deadzone.d_minus]
                }
                (Condition::Dzcomp, CompensatorKind::FixedNominal) => {
                    compensator.nominal.expect("resolved")
                }
                _ => [0.0; 2],
            },
            compensator,
            nominal_plant: None,
        })
    }
}

impl Scenario {
    /// Whether the method applies to the scenario's plant: the [`analyze`](Self::analyze)
    /// verdict of each case binds. A plant the method does not apply to (unstable zero
    /// dynamics, a relative degree not defined over the region, `α` changing sign) is refused
    /// with [`ScenarioError::NotApplicable`] unless `analysis.accept_not_applicable = true`.
    /// Returns the warnings to show: verdicts accepted that way, and undetermined ones.
    pub fn check_applicable(&self) -> Result<Vec<String>, ScenarioError> {
        let mut warnings = Vec::new();
        for (plant, a) in self.analyze()? {
            match a.verdict {
                Verdict::NotApplicable(reason) if !self.analysis.accept_not_applicable => {
                    return Err(ScenarioError::NotApplicable { plant, reason })
                }
                Verdict::NotApplicable(reason) => warnings.push(format!(
                    "{plant}: the method does not apply ({reason}); running anyway because analysis.accept_not_applicable = true"
                )),
                Verdict::Undetermined(reason) => warnings.push(format!(
                    "{plant}: the analysis cannot tell whether the method applies: {reason}"
                )),
                Verdict::Full | Verdict::PartialStable => {}
            }
        }
        Ok(warnings)
    }

    /// The analysis of each plant of the scenario (each arm case, or the model): relative
    /// degree, normal form, singular points, zero dynamics and verdict, over the sampled box
    /// `[analysis] lo, hi, samples`.
    pub fn analyze(&self) -> Result<Vec<(String, Analysis)>, ScenarioError> {
        self.analyze_over(None)
    }

    /// As [`analyze`](Self::analyze), with the region sampled along the closed-loop
    /// trajectory of condition `nodz` instead of a box (at most `analysis.samples` states; a
    /// run that stops early contributes the states it reached).
    pub fn analyze_along_trajectory(&self) -> Result<Vec<(String, Analysis)>, ScenarioError> {
        let mut s = self.clone();
        s.condition = vec![Condition::Nodz];
        let mut along = Vec::new();
        for spec in s.runs()? {
            let traj = match crate::run::execute(&spec, &|_| {}) {
                Ok(o) => o.trajectory,
                Err(e) => return Err(invalid("model", e.to_string())),
            };
            let stride = (traj.len() / self.analysis.samples.max(1)).max(1);
            let states = (0..traj.len())
                .step_by(stride)
                .map(|k| traj.x.iter().map(|c| c[k]).collect())
                .collect();
            along.push((spec.case.clone(), states));
        }
        self.analyze_over(Some(along))
    }

    fn analyze_over(
        &self,
        along: Option<Vec<(String, Vec<Vec<f64>>)>>,
    ) -> Result<Vec<(String, Analysis)>, ScenarioError> {
        self.check_common()?;
        let n = self.model.as_ref().map_or(4, |m| m.f.len());
        let x0 = self.x0(n);
        let a = &self.analysis;
        let vec_n = |field: &str, v: &Option<Vec<f64>>, default: Vec<f64>| match v {
            None => Ok(default),
            Some(v) if v.len() != n => Err(invalid(
                format!("analysis.{field}"),
                format!("needs {n} values, got {}", v.len()),
            )),
            Some(v) => {
                for (i, x) in v.iter().enumerate() {
                    finite(&format!("analysis.{field}[{i}]"), *x)?;
                }
                Ok(v.clone())
            }
        };
        let lo = vec_n("lo", &a.lo, x0.iter().map(|v| v - 1.0).collect())?;
        let hi = vec_n("hi", &a.hi, x0.iter().map(|v| v + 1.0).collect())?;
        if lo.iter().zip(&hi).any(|(l, h)| l > h) {
            return Err(invalid(
                "analysis.hi",
                "must be >= analysis.lo in every component",
            ));
        }
        positive("analysis.rel_tol", a.rel_tol)?;
        positive("analysis.singular_ratio", a.singular_ratio)?;
        let cfg = AnalysisConfig {
            x0: x0.clone(),
            equilibrium: vec_n("equilibrium", &a.equilibrium, x0.clone())?,
            samples: halton_box(&lo, &hi, a.samples),
            rel_tol: a.rel_tol,
            singular_ratio: a.singular_ratio,
            scale: lo.iter().zip(&hi).map(|(l, h)| 0.5 * (h - l)).collect(),
        };
        // The region of each case: the box, or the states along its trajectory.
        let cfg_for = |case: &str| {
            let mut c = cfg.clone();
            if let Some(along) = &along {
                c.samples = along
                    .iter()
                    .find(|(name, _)| name == case)
                    .map(|(_, s)| s.clone())
                    .unwrap_or_default();
            }
            c
        };
        if let Some(model) = &self.model {
            let cfg = cfg_for(&model.name);
            let plant = self.model_plant(model)?;
            fn go<const N: usize>(p: &ModelPlant, cfg: &AnalysisConfig) -> Analysis {
                analyze::<_, N>(p, cfg)
            }
            let mut result = dispatch_n!(plant.n(), unreachable!("n is checked"), go(&plant, &cfg));
            // Dual numbers would differentiate abs or sqrt at 0 silently: say where it happens.
            for x in &cfg.samples {
                if let Err((field, ns)) = plant.check_smooth(x) {
                    let n = &mut result.region.nonsmooth;
                    n.0 += 1;
                    if n.1.len() < 3 {
                        n.1.push(format!("{field}: {ns} at x = {}", crate::format::vector(x)));
                    }
                }
            }
            return Ok(vec![(model.name.clone(), result)]);
        }
        let mut out = Vec::new();
        for &case in &self.case {
            let mut params = self.plant;
            if case == Case::Flex {
                params.b = 0.0;
            }
            let arm = FlexArm::new(params).map_err(|e| invalid("plant", e.to_string()))?;
            out.push((
                case.name().to_string(),
                analyze::<_, 4>(&arm, &cfg_for(case.name())),
            ));
        }
        Ok(out)
    }
}

/// The most control steps a run may have (its trajectory is kept in memory).
pub const MAX_STEPS: usize = 100_000_000;

/// Relative tolerance of the relative-degree test of a model at `x0`.
pub const RELATIVE_DEGREE_TOL: f64 = 1e-9;

/// `text` in quotes, its first 60 characters only (a message never quotes a long value whole).
fn quoted(text: &str) -> String {
    let head: String = text.chars().take(60).collect();
    if head.len() < text.len() {
        format!("{head:?}… ({} characters)", text.chars().count())
    } else {
        format!("{text:?}")
    }
}

/// `[a, b, …]` with each number as [`number`] writes it.
fn numbers(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| number(*x)).collect();
    format!("[{}]", items.join(", "))
}

fn has_duplicates<T: PartialEq>(v: &[T]) -> bool {
    v.iter().enumerate().any(|(i, a)| v[..i].contains(a))
}

fn finite(field: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(field, format!("must be finite, got {}", number(v))))
    }
}

fn positive(field: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(
            field,
            format!("must be finite and > 0, got {}", number(v)),
        ))
    }
}

fn non_negative(field: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(invalid(
            field,
            format!("must be finite and >= 0, got {}", number(v)),
        ))
    }
}

fn whole_multiple(field: &str, x: f64, of_field: &str, of: f64) -> Result<(), ScenarioError> {
    let n = x / of;
    if (n - n.round()).abs() > 1e-9 * n.max(1.0) || n.round() < 1.0 {
        return Err(invalid(
            field,
            format!(
                "{} is not a whole number of {of_field} = {} ({} of them)",
                number(x),
                number(of),
                number(n)
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_main() {
        let s = Scenario::from_toml("").unwrap();
        assert_eq!(s, Scenario::main());
        let runs = s.runs().unwrap();
        assert_eq!(runs.len(), 6);
        let flex = &runs[2];
        assert_eq!(
            (flex.case.as_str(), flex.condition),
            ("flex", Condition::Dzcomp)
        );
        assert_eq!(flex.f, vec![625.0, 500.0, 150.0, 20.0]);
        assert_eq!(flex.pb, vec![125.0, 75.0, 15.0, 1.0]);
        assert_eq!(flex.gamma, 0.004500000000000001);
        assert_eq!(flex.k_e, 208.33333333333331);
        assert_eq!(flex.amp, 625.0);
        assert_eq!(flex.steps, 72_000);
        let damp = &runs[5];
        assert_eq!(damp.f, vec![125.0, 75.0, 15.0]);
        assert_eq!(damp.pb, vec![25.0, 10.0, 1.0]);
        assert_eq!(damp.gamma, 91.83673469387757);
        assert_eq!(damp.k_e, 0.29166666666666663);
        let b = |r: &RunSpec| match r.plant {
            PlantSpec::Arm { params, .. } => params.b,
            PlantSpec::Model(_) => unreachable!(),
        };
        assert_eq!(b(damp), 0.07);
        assert_eq!(b(&runs[0]), 0.0);
    }

    #[test]
    fn paper_scenario() {
        let runs = Scenario::paper().runs().unwrap();
        assert_eq!(runs[0].steps, 1_800_000);
        assert_eq!(runs[0].amp, 1.0);
    }

    #[test]
    fn round_trips_through_toml() {
        for s in [Scenario::main(), Scenario::paper()] {
            assert_eq!(Scenario::from_toml(&s.to_toml()).unwrap(), s);
        }
    }

    fn err(text: &str) -> String {
        match Scenario::from_toml(text).and_then(|s| s.runs()) {
            Ok(_) => panic!("accepted: {text}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn errors_name_the_field() {
        assert!(err("[plant]\nI = -1.5").contains("plant.I"));
        assert!(err("[sim]\nts = 0.0").contains("sim.ts"));
        assert!(err("horizon = 71.5005").contains("sim.ts"));
        assert!(Scenario::from_toml("horizon = 71.5")
            .unwrap()
            .runs()
            .is_ok());
        assert!(err("horizon = 72.0005").contains("sim.ts"));
        let e = err("[plant]\ninertia = 1.0");
        assert!(e.contains("inertia") && e.contains("line 2"), "{e}");
        assert!(err("case = \"rigid\"").contains("case"));
        assert!(err("[flex]\nF = [1.0, 2.0]").contains("flex.F"));
        assert!(err("[flex]\nF = [-1.0, 2.0, 3.0, 4.0]").contains("flex.F"));
        assert!(err("[flexdamp]\nzm0 = [0.0]").contains("flexdamp.zm0"));
        assert!(err("[plant]\nb = 0.0\n").contains("plant.b"));
        assert!(err("[deadzone]\nd_plus = -0.2").contains("deadzone.d_plus"));
        assert!(err("[reference]\na = 1.0\namp = 2.0").contains("reference.amp"));
        assert!(err("x0 = [0.0, 0.0]").contains("x0"));
        assert!(err("horizon = 1e300\n[reference]\nperiod = 1e300").starts_with("horizon:"));
        assert!(err("[sim]\nsubsteps = 0").contains("sim.substeps"));
        assert!(err("condition = [\"dz\", \"dz\"]").contains("condition"));
        assert!(err("[flex]\ngamma = 0.0").contains("flex.gamma"));
        assert!(err("name = \"a/b\"").contains("name"));
    }

    /// An override replaces its own value only.
    #[test]
    fn f_override_keeps_the_recipes_pb() {
        let s =
            Scenario::from_toml("case = \"flex\"\n[flex]\nF = [81.0, 108.0, 54.0, 12.0]").unwrap();
        let r = &s.runs().unwrap()[0];
        assert_eq!(r.f, vec![81.0, 108.0, 54.0, 12.0]);
        assert_eq!(r.pb, vec![125.0, 75.0, 15.0, 1.0]);
        assert_eq!(r.amp, 81.0);
        let s = Scenario::from_toml(
            "case = \"flex\"\n[design]\nroute = \"lyapunov\"\n[flex]\nF = [81.0, 108.0, 54.0, 12.0]",
        )
        .unwrap();
        assert_ne!(s.runs().unwrap()[0].pb, vec![125.0, 75.0, 15.0, 1.0]);
    }

    #[test]
    fn overrides_apply() {
        let s = Scenario::from_toml(
            "case = \"flexdamp\"\ncondition = \"dzcomp\"\n[flexdamp]\nF = [27.0, 27.0, 9.0]\nPb = [1.0, 2.0, 3.0]\ngamma = 5.0\nk_e = 0.0\nzm0 = [0.1, 0.0, 0.0]\n[reference]\nperiod = 6.0\namp = 3.0",
        )
        .unwrap();
        let r = &s.runs().unwrap()[0];
        assert_eq!(r.f, vec![27.0, 27.0, 9.0]);
        assert_eq!(r.pb, vec![1.0, 2.0, 3.0]);
        assert_eq!((r.gamma, r.k_e, r.amp), (5.0, 0.0, 3.0));
        assert_eq!(r.zm0, vec![0.1, 0.0, 0.0]);
    }
}
