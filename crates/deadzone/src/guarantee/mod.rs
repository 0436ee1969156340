//! Theorem 1's guarantee for a scenario's design (docs/theorem.md): the two radii of
//! [`crate::theorem`] computed from each case's `F`, `P`, `Γ`, `k_e`, the `α` of its
//! [`analysis`](crate::analysis) region, the widths' bound `d_M` and the mismatch of its
//! memberships, with the theorem's assumptions checked one by one.
//!
//! - [`text`]: the report `deadzone analyze` and `deadzone run` print;
//! - [`json`]: its JSON form (every number to the bit);
//! - [`run`]: one run's measurement beside its case's bound;
//! - [`figure`]: its figure.

pub mod figure;
pub mod json;
pub mod run;
pub mod text;

use crate::analysis::{Analysis, Verdict};
use crate::scenario::{invalid, FieldPath, MembershipKind, RunSpec, Scenario, ScenarioError};
use crate::theorem::{LyapunovData, Mismatch, Radii, RadiiInputs, Sensitivity};

pub use json::GuaranteeJson;
pub use run::RunTheorem;

/// Where `d_M` comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WidthSource {
    /// `[theorem] d_max`.
    Theorem,
    /// `[robust] d_max`.
    Robust,
    /// `[design] d_max` (the estimator's projection bounds).
    Design,
    /// Not given: `2.5 design.d_nom` each, an assumption.
    Assumed,
}

impl WidthSource {
    /// The field it was read from, in words.
    pub fn name(self) -> &'static str {
        match self {
            WidthSource::Theorem => "theorem.d_max",
            WidthSource::Robust => "robust.d_max",
            WidthSource::Design => "design.d_max",
            WidthSource::Assumed => "2.5 design.d_nom (assumed: no d_max given)",
        }
    }
}

/// One assumption of Theorem 1 and whether it holds (`None`: cannot be told).
#[derive(Debug, Clone, PartialEq)]
pub struct Assumption {
    /// What is assumed.
    pub name: &'static str,
    /// Whether it holds.
    pub holds: Option<bool>,
    /// Why, in words.
    pub detail: String,
}

/// Theorem 1's bound for one case of a scenario, with every quantity it comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct Guarantee {
    /// The case (or model) name.
    pub plant: String,
    /// How `α` was sampled, in words.
    pub sampling: String,
    /// `min α`, `max α` over the samples.
    pub alpha_range: (f64, f64),
    /// `sup |α|` over the samples (`|α(x₀)|` without samples).
    pub alpha_sup: f64,
    /// `Q`, `Q_min`, `λ(P)`, `‖Pb‖` of the design.
    pub lyapunov: LyapunovData,
    /// `γ` (`Γ = γI`).
    pub gamma: f64,
    /// `k_e`.
    pub k_e: f64,
    /// `d_M = ‖d_max‖` \[units of `u`\] and where `d_max` comes from.
    pub d_max: [f64; 2],
    /// `d_M`.
    pub d_m: f64,
    /// Where `d_max` comes from.
    pub d_source: WidthSource,
    /// The scenario's true widths.
    pub widths: [f64; 2],
    /// The memberships (`crisp`, `tanh`) and `ε` of tanh.
    pub membership: (MembershipKind, f64),
    /// `δ_M`, `ε_M`.
    pub mismatch: Mismatch,
    /// The transient share of the horizon.
    pub transient: f64,
    /// The inputs of the radii.
    pub inputs: RadiiInputs,
    /// The radii, or why there are none.
    pub radii: Result<Radii, String>,
    /// Their derivatives (with the radii).
    pub sensitivity: Option<Sensitivity>,
    /// The assumptions, checked.
    pub assumptions: Vec<Assumption>,
}

impl Scenario {
    /// Theorem 1's guarantee for each case, from its [`analyze`](Self::analyze) report.
    pub fn guarantees(&self) -> Result<Vec<Guarantee>, ScenarioError> {
        let analyses = self.analyze()?;
        self.guarantees_of(&analyses)
    }

    /// Theorem 1's guarantee for each case of `analyses` (as [`analyze`](Self::analyze) gives
    /// them), with the design of the case's first run. None when the scenario resolves to
    /// no runs (a relative degree not defined at `x0`: the analysis's verdict says why); an
    /// error for a bad `[theorem]` field.
    pub fn guarantees_of(
        &self,
        analyses: &[(String, Analysis)],
    ) -> Result<Vec<Guarantee>, ScenarioError> {
        let (d_max, source) = self.width_bound()?;
        let transient = self.theorem.transient;
        if !(0.0..1.0).contains(&transient) {
            return Err(invalid("theorem.transient", "must be in [0, 1)"));
        }
        let Ok(specs) = self.runs() else {
            return Ok(Vec::new());
        };
        let mut out = Vec::new();
        for (plant, a) in analyses {
            let Some(spec) = specs.iter().find(|s| s.case() == plant) else {
                continue;
            };
            out.push(guarantee(self, spec, a, d_max, source));
        }
        Ok(out)
    }

    /// `[theorem] d_max`, else `[robust] d_max`, else `[design] d_max`, else
    /// `2.5 design.d_nom` each, checked by name.
    fn width_bound(&self) -> Result<([f64; 2], WidthSource), ScenarioError> {
        let robust = self.robust.as_ref().and_then(|r| r.d_max);
        let (d, source, field) = match (self.theorem.d_max, robust, self.design.d_max) {
            (Some(d), _, _) => (d, WidthSource::Theorem, "theorem"),
            (None, Some(d), _) => (d, WidthSource::Robust, "robust"),
            (None, None, Some(d)) => (d, WidthSource::Design, "design"),
            (None, None, None) => {
                let d = 2.5 * self.design.d_nom;
                ([d, d], WidthSource::Assumed, "design")
            }
        };
        for (i, v) in d.iter().enumerate() {
            if !(v.is_finite() && *v > 0.0) {
                let path = FieldPath::new(field).key("d_max").index(i);
                return Err(invalid(path, "must be finite and > 0 (a bound on a width)"));
            }
        }
        Ok((d, source))
    }
}

/// The guarantee of the case of `spec` (its design) over the region of `a`.
fn guarantee(
    s: &Scenario,
    spec: &RunSpec,
    a: &Analysis,
    d_max: [f64; 2],
    d_source: WidthSource,
) -> Guarantee {
    let r = &a.region;
    let sampled = r.samples > 0 && r.alpha_range.0 <= r.alpha_range.1;
    let alpha_range = if sampled {
        r.alpha_range
    } else {
        (a.alpha, a.alpha)
    };
    let alpha_sup = alpha_range.0.abs().max(alpha_range.1.abs());
    let sampling = if sampled {
        format!(
            "{} Halton samples of the box analysis.lo .. analysis.hi ({} with x0's relative degree)",
            r.samples,
            r.rho_counts.get(&a.rho.unwrap_or(0)).copied().unwrap_or(0)
        )
    } else {
        "alpha(x0) only (no samples)".into()
    };
    let design = &spec.design;
    let comp = s.compensator;
    let d_m = d_max[0].hypot(d_max[1]);
    let mismatch = match comp.membership {
        MembershipKind::Crisp => Ok(Mismatch::crisp()),
        MembershipKind::Tanh => Mismatch::tanh(comp.epsilon, d_max[0] + d_max[1]),
    };
    let lyapunov = LyapunovData::of(&design.f, &design.p);
    let (lyap, radii) = match (&lyapunov, &mismatch) {
        (Ok(l), Ok(m)) => {
            let inp = RadiiInputs::of(l, alpha_sup, design.gamma, design.k_e, d_m, *m);
            (l.clone(), Radii::of(&inp).map_err(|e| e.to_string()))
        }
        (Err(e), _) | (_, Err(e)) => (empty_lyapunov(), Err(e.to_string())),
    };
    let m = mismatch.unwrap_or(Mismatch::crisp());
    let inputs = RadiiInputs::of(&lyap, alpha_sup, design.gamma, design.k_e, d_m, m);
    let sensitivity = radii.as_ref().ok().map(|r| r.sensitivity(&inputs));
    let widths = spec.d();
    let assumptions = assumptions(spec, a, alpha_range, d_m, widths, d_source);
    Guarantee {
        plant: spec.case().to_string(),
        sampling,
        alpha_range,
        alpha_sup,
        lyapunov: lyap,
        gamma: design.gamma,
        k_e: design.k_e,
        d_max,
        d_m,
        d_source,
        widths,
        membership: (comp.membership, comp.epsilon),
        mismatch: m,
        transient: s.theorem.transient,
        inputs,
        radii,
        sensitivity,
        assumptions,
    }
}

/// A [`LyapunovData`] of NaN, for a design that has none.
fn empty_lyapunov() -> LyapunovData {
    LyapunovData {
        q: Vec::new(),
        q_min: f64::NAN,
        p_min: f64::NAN,
        p_max: f64::NAN,
        pb_norm: f64::NAN,
    }
}

/// Theorem 1's assumptions for the case of `spec` over the region of `a`.
fn assumptions(
    spec: &RunSpec,
    a: &Analysis,
    alpha: (f64, f64),
    d_m: f64,
    widths: [f64; 2],
    source: WidthSource,
) -> Vec<Assumption> {
    let zero = match &a.verdict {
        Verdict::Full => (Some(true), "rho = n: there are none".to_string()),
        Verdict::PartialStable => (
            Some(true),
            "exponentially stable at the equilibrium (bounded-input bounded-state near it)".into(),
        ),
        Verdict::NotApplicable(why) => (Some(false), why.clone()),
        Verdict::Undetermined(why) => (None, why.clone()),
    };
    let away = alpha.0.signum() == alpha.1.signum() && alpha.0 != 0.0;
    let near = a.region.near_singular.len();
    let alpha_ok = (
        Some(away && near == 0),
        format!(
            "alpha in {} .. {} over the samples{}",
            crate::format::number(alpha.0),
            crate::format::number(alpha.1),
            if near > 0 {
                format!(", {near} near-singular samples")
            } else {
                String::new()
            }
        ),
    );
    let norm = widths[0].hypot(widths[1]);
    let width_ok = (
        Some(norm <= d_m),
        format!(
            "|d| = {} {} d_M = {} ({})",
            crate::format::number(norm),
            if norm <= d_m { "<=" } else { ">" },
            crate::format::number(d_m),
            source.name()
        ),
    );
    let exact = spec.sensing.is_default() && spec.nominal.is_none();
    let model = (
        Some(exact),
        if exact {
            "the controller reads the exact state of the plant it is designed for".to_string()
        } else {
            "sensors, an estimator, a drive or model error stand between the design and the plant: outside the theorem".into()
        },
    );
    let leak = (
        Some(spec.design.k_e > 0.0),
        format!("k_e = {}", crate::format::number(spec.design.k_e)),
    );
    let sampled = (
        None,
        format!(
            "the loop is sampled (T_s = {} s, zero-order hold, Euler adaptation): the theorem is continuous-time; the hold error adds to eps_M (docs/theorem.md §3)",
            crate::format::number(spec.experiment.ts)
        ),
    );
    [
        ("zero dynamics stable", zero),
        ("alpha bounded away from 0 on the region", alpha_ok),
        ("widths bounded, |d| <= d_M", width_ok),
        ("leakage k_e > 0", leak),
        ("exact state and model", model),
        ("continuous-time loop", sampled),
    ]
    .into_iter()
    .map(|(name, (holds, detail))| Assumption {
        name,
        holds,
        detail,
    })
    .collect()
}
