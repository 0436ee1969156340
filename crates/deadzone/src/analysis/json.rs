//! The JSON form of an [`Analysis`], for scripts, CI gates and notebooks (`deadzone analyze
//! --json`): the same fields as the report people read, every number with all its digits
//! (the shortest form that reads back to the same bits; NaN and ±∞ as `"NaN"`, `"inf"`,
//! `"-inf"`, [`Real`]), and the verdict as data (`applies`, `kind`, `reason`).

use std::collections::BTreeMap;

use serde::Serialize;

use super::{Analysis, Verdict};
use crate::output::Real;

/// An [`Analysis`] as JSON (see the module).
#[derive(Debug, Serialize)]
pub struct AnalysisJson {
    /// The plant analysed (the arm's case, or the model's name).
    pub plant: String,
    /// The number of states `n`.
    pub n: usize,
    /// The state analysed, `x0`.
    pub x0: Vec<Real>,
    /// The relative degree at `x0`, `null` where it is not defined.
    pub rho: Option<usize>,
    /// `L_g L_f^k h(x0)` for `k < ρ`.
    pub lg_lf: Vec<Real>,
    /// `α(x0) = L_g L_f^{ρ−1} h(x0)`.
    pub alpha: Real,
    /// `β(x0) = L_f^ρ h(x0)`.
    pub beta: Real,
    /// `det ∂[ξ; η]/∂x` at `x0`.
    pub det: Real,
    /// Its 2-norm condition number.
    pub condition: Real,
    /// `max |L_g η_j(x0)|`.
    pub lg_eta: Real,
    /// The eigenvalues of the zero dynamics' linearization, `[re, im]` each.
    pub zero_dynamics: Vec<[Real; 2]>,
    /// `|f(x_e) + g(x_e) u_e|` at the given equilibrium.
    pub equilibrium_residual: Real,
    /// The sampled region.
    pub region: RegionJson,
    /// The verdict.
    pub verdict: VerdictJson,
}

/// The sampled region of an analysis.
#[derive(Debug, Serialize)]
pub struct RegionJson {
    /// The number of samples.
    pub samples: usize,
    /// How many samples have each relative degree (keys are the degrees).
    pub rho_counts: BTreeMap<String, usize>,
    /// Samples where the relative degree is not defined.
    pub undefined: Vec<Vec<Real>>,
    /// Samples where `|α|` is small, the smallest first.
    pub near_singular: Vec<NearSingular>,
    /// The smallest and largest `α` over the samples of `x0`'s degree.
    pub alpha_range: [Real; 2],
    /// How many samples meet an expression that is not differentiable.
    pub nonsmooth_count: usize,
    /// The first few of them, in words.
    pub nonsmooth: Vec<String>,
}

/// A sample where `|α|` is small.
#[derive(Debug, Serialize)]
pub struct NearSingular {
    /// The state.
    pub x: Vec<Real>,
    /// `α` there.
    pub alpha: Real,
}

/// The verdict of an analysis, as data.
#[derive(Debug, Serialize)]
pub struct VerdictJson {
    /// Whether the method applies (full, or partial with stable zero dynamics).
    pub applies: bool,
    /// `full`, `partial_stable`, `not_applicable` or `undetermined`.
    pub kind: &'static str,
    /// Why it does not apply or is undetermined (`null` when it applies).
    pub reason: Option<String>,
    /// The verdict in words, as the report prints it.
    pub text: String,
}

fn reals(v: &[f64]) -> Vec<Real> {
    v.iter().copied().map(Real).collect()
}

impl From<&Verdict> for VerdictJson {
    fn from(v: &Verdict) -> Self {
        let (kind, reason) = match v {
            Verdict::Full => ("full", None),
            Verdict::PartialStable => ("partial_stable", None),
            Verdict::NotApplicable(why) => ("not_applicable", Some(why.clone())),
            Verdict::Undetermined(why) => ("undetermined", Some(why.clone())),
        };
        Self {
            applies: v.applies(),
            kind,
            reason,
            text: v.to_string(),
        }
    }
}

impl AnalysisJson {
    /// The analysis `a` of the plant named `plant`.
    pub fn of(plant: &str, a: &Analysis) -> Self {
        let r = &a.region;
        Self {
            plant: plant.to_string(),
            n: a.n,
            x0: reals(&a.x0),
            rho: a.rho,
            lg_lf: reals(&a.lg_lf),
            alpha: Real(a.alpha),
            beta: Real(a.beta),
            det: Real(a.det),
            condition: Real(a.condition),
            lg_eta: Real(a.lg_eta),
            zero_dynamics: (a.zero_dynamics.iter())
                .map(|z| [Real(z.re), Real(z.im)])
                .collect(),
            equilibrium_residual: Real(a.equilibrium_residual),
            region: RegionJson {
                samples: r.samples,
                rho_counts: (r.rho_counts.iter())
                    .map(|(k, v)| (k.to_string(), *v))
                    .collect(),
                undefined: r.undefined.iter().map(|x| reals(x)).collect(),
                near_singular: (r.near_singular.iter())
                    .map(|(x, alpha)| NearSingular {
                        x: reals(x),
                        alpha: Real(*alpha),
                    })
                    .collect(),
                alpha_range: [Real(r.alpha_range.0), Real(r.alpha_range.1)],
                nonsmooth_count: r.nonsmooth.0,
                nonsmooth: r.nonsmooth.1.clone(),
            },
            verdict: (&a.verdict).into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    /// Every number reads back to the same bits, and the verdict is data.
    #[test]
    fn numbers_read_back_to_the_same_bits() {
        let (_, a) = Scenario::main().analyze().unwrap().remove(0);
        let text = serde_json::to_string(&AnalysisJson::of("flex", &a)).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let bits = |v: &serde_json::Value| v.as_f64().unwrap().to_bits();
        assert_eq!(bits(&v["alpha"]), a.alpha.to_bits());
        assert_eq!(bits(&v["beta"]), a.beta.to_bits());
        assert_eq!(bits(&v["x0"][0]), a.x0[0].to_bits());
        let lo = &v["region"]["alpha_range"][0];
        assert_eq!(bits(lo), a.region.alpha_range.0.to_bits());
        assert_eq!(v["rho"].as_u64(), a.rho.map(|r| r as u64));
        assert_eq!(v["plant"], "flex");
        assert_eq!(v["verdict"]["applies"], serde_json::Value::Bool(true));
        assert_eq!(v["verdict"]["kind"], "full");
        assert!(v["verdict"]["reason"].is_null());
    }

    /// A verdict that does not apply carries its reason.
    #[test]
    fn a_verdict_that_does_not_apply_says_why() {
        let v = VerdictJson::from(&Verdict::NotApplicable("unstable zero dynamics".into()));
        assert!(!v.applies);
        assert_eq!(v.kind, "not_applicable");
        assert_eq!(v.reason.as_deref(), Some("unstable zero dynamics"));
    }
}
