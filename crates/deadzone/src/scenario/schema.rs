//! The serde types of a scenario file: every table and its defaults (the `main` scenario).

use serde::{Deserialize, Deserializer, Serialize};

use super::kinds::*;
pub use super::reference::{Amplitude, ReferenceSpec};
use super::sensing::{ActuatorSpec, EstimatorSpec, SensorsSpec};
use super::square::SquareSpec;
use super::studies::{MonteCarloSpec, SweepAxis};
use super::truth::TruthSpec;
use crate::plant::{ArmParams, ModelSpec};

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
    /// The true plant where it differs from the nominal plant the controller is designed
    /// for (model error, `[truth]`); absent: the plant is known exactly.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub truth: Option<TruthSpec>,
    /// The robust mode and ADRC (conditions `robust`, `adrc`; docs/robust.md).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustSpec>,
    /// The PID baseline (condition `pid`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pid: Option<PidSpec>,
    /// The measured channels (absent: the controller reads the exact state unless
    /// `[estimator]` says otherwise; docs/sensing.md).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensors: Option<SensorsSpec>,
    /// The drive between the command and the deadzone: saturation and computation delay.
    #[serde(skip_serializing_if = "ActuatorSpec::is_default")]
    pub actuator: ActuatorSpec,
    /// What the controller reads in place of the state.
    #[serde(skip_serializing_if = "EstimatorSpec::is_default")]
    pub estimator: EstimatorSpec,
    /// The axes of `deadzone sweep`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub sweep: Vec<SweepAxis>,
    /// The study of `deadzone montecarlo`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub montecarlo: Option<MonteCarloSpec>,
    /// What `deadzone run` and `paper` write of each run (not written when it is the
    /// default, so the definition, and a study's identity, of a file without it is as
    /// before).
    #[serde(skip_serializing_if = "OutputSpec::is_default")]
    pub output: OutputSpec,
    /// Theorem 1's bound beside the runs (docs/theorem.md); not written when it is the
    /// default.
    #[serde(skip_serializing_if = "TheoremSpec::is_default")]
    pub theorem: TheoremSpec,
    /// What a plant of several inputs adds: references and poles per output, gains per
    /// input (docs/mimo.md); not written when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mimo: Option<SquareSpec>,
}

/// `[theorem]`: what Theorem 1's bound is computed with, beyond the design (docs/theorem.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TheoremSpec {
    /// Bounds `[d₊, d₋]` on the true widths, `> 0` \[units of `u`\]: `d_M = ‖d_max‖`
    /// (default `robust.d_max`, else `design.d_max`, else `2.5 design.d_nom` each).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub d_max: Option<[f64; 2]>,
    /// The transient: the share of the horizon, in `[0, 1)`, after which the measured
    /// `‖z̃‖` is compared with the bound.
    pub transient: f64,
}

/// The default of [`TheoremSpec::transient`]: the second half of the horizon.
pub const DEFAULT_TRANSIENT: f64 = 0.5;

impl Default for TheoremSpec {
    fn default() -> Self {
        Self {
            d_max: None,
            transient: DEFAULT_TRANSIENT,
        }
    }
}

impl TheoremSpec {
    /// Whether it is the default (then not written out).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// `[output]`: the files of a run for its readers (docs/outputs.md). The metrics always use
/// every control instant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSpec {
    /// The CSV keeps about this many rows: its stride is `sim.csv_every` times the smallest
    /// whole `j` with `N / (j · csv_every) ≤ csv_rows` (and a multiple of the in-memory
    /// recording's stride). 0: no limit (with `sim.csv_every = 1`, every instant).
    pub csv_rows: usize,
    /// Also write every control instant as `.npy` files, `<out>/<scenario>/<case>_<condition>/<column>.npy`
    /// (as `--npy`).
    pub npy: bool,
}

/// The default of [`OutputSpec::csv_rows`].
pub const DEFAULT_CSV_ROWS: usize = 10_000;

impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            csv_rows: DEFAULT_CSV_ROWS,
            npy: false,
        }
    }
}

impl OutputSpec {
    /// Whether it is the default (then not written out).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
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

/// True deadzone widths (10), both positive, in N·m: `[deadzone]` for a single-input plant,
/// or one `[[deadzone]]` table per input of a multi-input one (each naming its input,
/// [`InputDeadzone`]; then `d_plus`, `d_minus` keep their defaults and are not used).
#[derive(Debug, Clone, PartialEq)]
pub struct DeadzoneSpec {
    /// Right width `d₊` (breakpoint `+d₊`).
    pub d_plus: f64,
    /// Left width `d₋` (breakpoint `−d₋`).
    pub d_minus: f64,
    /// The widths of each input of a multi-input plant (`[[deadzone]]`; empty for one input).
    pub inputs: Vec<InputDeadzone>,
}

/// One `[[deadzone]]` table: the true widths of one input of a multi-input plant.
///
/// ```toml
/// [[deadzone]]
/// input = "tau1"      # a name of model.inputs
/// d_plus = 0.5
/// d_minus = 0.3
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputDeadzone {
    /// The input, as `model.inputs` names it.
    pub input: String,
    /// Right width `d₊` (breakpoint `+d₊`).
    pub d_plus: f64,
    /// Left width `d₋` (breakpoint `−d₋`).
    pub d_minus: f64,
}

/// `[deadzone]` as the file writes it for one input (its fields and defaults).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct OneDeadzone {
    d_plus: f64,
    d_minus: f64,
}

impl Default for OneDeadzone {
    fn default() -> Self {
        let d = DeadzoneSpec::default();
        Self {
            d_plus: d.d_plus,
            d_minus: d.d_minus,
        }
    }
}

/// A single-input deadzone writes as the `[deadzone]` table it was read from; a multi-input
/// one as its `[[deadzone]]` tables.
impl Serialize for DeadzoneSpec {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.inputs.is_empty() {
            OneDeadzone {
                d_plus: self.d_plus,
                d_minus: self.d_minus,
            }
            .serialize(s)
        } else {
            self.inputs.serialize(s)
        }
    }
}

/// A table (`[deadzone]`, one input) or a list of tables (`[[deadzone]]`, one per input);
/// each form with the messages of its own fields.
impl<'de> Deserialize<'de> for DeadzoneSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{self, value, MapAccess, SeqAccess};
        struct Visitor;
        impl<'de> de::Visitor<'de> for Visitor {
            type Value = DeadzoneSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(
                    "a [deadzone] table (d_plus, d_minus) or one [[deadzone]] table per input",
                )
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<DeadzoneSpec, A::Error> {
                let one = OneDeadzone::deserialize(value::MapAccessDeserializer::new(map))?;
                Ok(DeadzoneSpec {
                    d_plus: one.d_plus,
                    d_minus: one.d_minus,
                    inputs: Vec::new(),
                })
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<DeadzoneSpec, A::Error> {
                let inputs =
                    Vec::<InputDeadzone>::deserialize(value::SeqAccessDeserializer::new(seq))?;
                Ok(DeadzoneSpec {
                    inputs,
                    ..DeadzoneSpec::default()
                })
            }
        }
        d.deserialize_any(Visitor)
    }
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

/// `[robust]`: the robust mode (condition `robust`) and ADRC (condition `adrc`, which uses
/// `omega_o` and `k_i` only), docs/robust.md.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobustSpec {
    /// Observer bandwidth `ω_o` \[rad/s\]: all `ρ + 1` observer poles at `−ω_o` (default
    /// `min(50 design.p, 0.25/sim.ts)`, [`crate::design::observer_bandwidth`]; `ω_o sim.ts`
    /// must be at most 0.5).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub omega_o: Option<f64>,
    /// Integral gain `k_I ≥ 0` on `y − z_m1` (0: off; `s^{ρ+1} + F s… + k_I` must be Hurwitz).
    pub k_i: f64,
    /// Projection bounds `[d_max₊, d_max₋]` of the identified widths, `> 0` \[units of `u`\]
    /// (default `design.d_max`, else `2.5 design.d_nom` each).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub d_max: Option<[f64; 2]>,
    /// Identify the widths (default); off: a fixed inverse at `dhat0` with the observer.
    pub identify: bool,
    /// Samples with `|v| < margin` are not used by the identifier (default `max(d_max)`;
    /// at least the largest true width for the input equation to be exact).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
    /// Prior standard deviation of the input-equation coefficients, relative to the
    /// nominal parameter (absolute where it is 0; default 1).
    pub prior: f64,
    /// Prior variance of the widths \[units of `u`²\] (default 1).
    pub prior_d: f64,
    /// The plant parameters identified with the widths (default: every parameter, at most
    /// 15).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub params: Option<Vec<String>>,
}

impl Default for RobustSpec {
    fn default() -> Self {
        Self {
            omega_o: None,
            k_i: 0.0,
            d_max: None,
            identify: true,
            margin: None,
            prior: 1.0,
            prior_d: 1.0,
            params: None,
        }
    }
}

/// `[pid]`: the PID baseline (condition `pid`): computed torque on the nominal model, gains
/// from `(s + p)^(ρ+1)`, fixed inverse at `compensator.nominal`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PidSpec {
    /// The pole `−p` of multiplicity `ρ + 1` \[1/s\] (default `design.p`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p: Option<f64>,
}

/// The design recipe of docs/scenario.md.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DesignSpec {
    /// Closed-loop pole `−p` of multiplicity `ρ` \[1/s\].
    pub p: f64,
    /// Quasi-static adaptation rate `λ` [1/s]: `γ = λ p / α²`. `"auto"` (the default of a
    /// scenario file) is [`design::default_rate`](crate::design::default_rate): the recipe's
    /// `λ = 1` unless the plant would stay stuck in the deadband for more than one half period
    /// of the reference (docs/tuning.md); for the built-in `main` and `paper` it is 1.
    #[serde(with = "auto_or_number")]
    pub lambda: Option<f64>,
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
            inputs: Vec::new(),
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
            lambda: None,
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
        "a condition (nodz, dz, dzcomp, robust, adrc, pid) or a list of them",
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

/// `"auto"` (`None`) or a number, for a field whose default follows from the plant.
mod auto_or_number {
    use serde::{de, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(x) => s.serialize_f64(*x),
            None => s.serialize_str("auto"),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        struct Visitor;
        impl de::Visitor<'_> for Visitor {
            type Value = Option<f64>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or \"auto\"")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok(Some(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok(Some(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(Some(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
                match v {
                    "auto" => Ok(None),
                    _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
                }
            }
        }
        d.deserialize_any(Visitor)
    }
}
