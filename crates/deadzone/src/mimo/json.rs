//! The JSON form of a [`SquareAnalysis`] (`deadzone analyze --json` on a plant of several
//! inputs): every number with all its digits ([`Real`]), `A(x0)` as rows, and the verdict
//! as data, as the single-input [`AnalysisJson`](crate::analysis::AnalysisJson) has it.

use serde::Serialize;

use super::analysis::{SquareAnalysis, SquareVerdict, ZeroDynamics};
use crate::output::Real;

/// A [`SquareAnalysis`] as JSON.
#[derive(Debug, Serialize)]
pub struct SquareAnalysisJson {
    /// The model's name.
    pub plant: String,
    /// `n`.
    pub n: usize,
    /// `m`, the number of inputs and of outputs.
    pub m: usize,
    /// The names of the inputs and of the outputs, in order.
    pub inputs: Vec<String>,
    /// The outputs' names.
    pub outputs: Vec<String>,
    /// `x0`.
    pub x0: Vec<Real>,
    /// The vector relative degree at `x0`, `null` where not defined.
    pub rho: Option<Vec<usize>>,
    /// `ξ_i(x0)` per output.
    pub xi: Vec<Vec<Real>>,
    /// `A(x0)`, row `i` is output `i`: `A_ij = L_gj L_f^(ρ_i−1) h_i`.
    pub a: Vec<Vec<Real>>,
    /// `b(x0)`, `b_i = L_f^ρ_i h_i`.
    pub b: Vec<Real>,
    /// `det A(x0)`.
    pub det: Real,
    /// The singular values of `A(x0)`, largest first.
    pub singular_values: Vec<Real>,
    /// `σ_max / σ_min` of `A(x0)`.
    pub condition: Real,
    /// `n − Σρ_i`, `null` where not defined.
    pub zero_dynamics_dim: Option<usize>,
    /// `none`, `not_checked` or `linearized`.
    pub zero_dynamics: &'static str,
    /// The eigenvalues of the zero dynamics' linearization, `[re, im]` each.
    pub zero_dynamics_eigenvalues: Vec<[Real; 2]>,
    /// The region.
    pub region: SquareRegionJson,
    /// The verdict.
    pub verdict: crate::analysis::json::VerdictJson,
}

/// The sampled region.
#[derive(Debug, Serialize)]
pub struct SquareRegionJson {
    /// The number of samples.
    pub samples: usize,
    /// How many samples have each vector relative degree (keys `"[2, 2]"`).
    pub rho_counts: std::collections::BTreeMap<String, usize>,
    /// The smallest and largest condition number of `A(x)`.
    pub condition_range: [Real; 2],
    /// The smallest and largest `det A(x)`.
    pub det_range: [Real; 2],
    /// Samples where `A(x)` is singular.
    pub singular_count: usize,
    /// Near-singular samples: `[x, σ_min, condition]`.
    pub near_singular: Vec<(Vec<Real>, Real, Real)>,
    /// Samples where an expression is not differentiable.
    pub nonsmooth_count: usize,
}

fn reals(v: &[f64]) -> Vec<Real> {
    v.iter().copied().map(Real).collect()
}

impl SquareAnalysisJson {
    /// The analysis `a` of the plant `plant`, with its inputs' and outputs' names.
    pub fn of(plant: &str, inputs: &[String], outputs: &[String], a: &SquareAnalysis) -> Self {
        let nf = a.normal_form.as_ref();
        let r = &a.region;
        let (kind, eigs) = match &a.zero_dynamics {
            ZeroDynamics::None => ("none", Vec::new()),
            ZeroDynamics::NotChecked { .. } => ("not_checked", Vec::new()),
            ZeroDynamics::Linearized { eigenvalues, .. } => (
                "linearized",
                eigenvalues
                    .iter()
                    .map(|z| [Real(z.re), Real(z.im)])
                    .collect(),
            ),
        };
        Self {
            plant: plant.into(),
            n: a.n,
            m: a.m,
            inputs: inputs.to_vec(),
            outputs: outputs.to_vec(),
            x0: reals(&a.x0),
            rho: a.rho.clone(),
            xi: nf.map_or_else(Vec::new, |nf| nf.xi.iter().map(|x| reals(x)).collect()),
            a: nf.map_or_else(Vec::new, |nf| {
                (0..a.m)
                    .map(|i| (0..a.m).map(|j| Real(nf.a[(i, j)])).collect())
                    .collect()
            }),
            b: nf.map_or_else(Vec::new, |nf| reals(&nf.b)),
            det: Real(a.det),
            singular_values: reals(&a.sigma),
            condition: Real(a.condition()),
            zero_dynamics_dim: a.zero_dynamics_dim(),
            zero_dynamics: kind,
            zero_dynamics_eigenvalues: eigs,
            region: SquareRegionJson {
                samples: r.samples,
                rho_counts: (r.rho_counts.iter())
                    .map(|(k, v)| (format!("{k:?}"), *v))
                    .collect(),
                condition_range: [Real(r.condition_range.0), Real(r.condition_range.1)],
                det_range: [Real(r.det_range.0), Real(r.det_range.1)],
                singular_count: r.singular.0,
                near_singular: (r.near_singular.iter())
                    .map(|(x, s, c)| (reals(x), Real(*s), Real(*c)))
                    .collect(),
                nonsmooth_count: r.nonsmooth.0,
            },
            verdict: verdict(&a.verdict),
        }
    }
}

fn verdict(v: &SquareVerdict) -> crate::analysis::json::VerdictJson {
    let (kind, reason) = match v {
        SquareVerdict::Full => ("full", None),
        SquareVerdict::PartialStable => ("partial_stable", None),
        SquareVerdict::NotApplicable(r) => ("not_applicable", Some(r.to_string())),
        SquareVerdict::Undetermined(why) => ("undetermined", Some(why.clone())),
    };
    crate::analysis::json::VerdictJson {
        applies: v.applies(),
        kind,
        reason,
        text: v.to_string(),
    }
}
