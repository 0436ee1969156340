//! The JSON form of a [`Guarantee`]: every number with all its digits ([`Real`]).

use serde::Serialize;

use super::Guarantee;
use crate::output::Real;
use crate::scenario::MembershipKind;

/// A [`Guarantee`] as JSON.
#[derive(Debug, Clone, Serialize)]
pub struct GuaranteeJson {
    /// The case or model.
    pub plant: String,
    /// How `α` was sampled.
    pub sampling: String,
    /// `[min α, max α]` over the samples.
    pub alpha_range: [Real; 2],
    /// `sup |α|`.
    pub alpha_sup: Real,
    /// `Q = −(P A_c + A_cᵀ P)/2` (rows).
    #[serde(rename = "Q")]
    pub q: Vec<Vec<Real>>,
    /// `Q_min`.
    pub q_min: Real,
    /// `‖Pb‖`.
    pub pb_norm: Real,
    /// `[λ_min(P), λ_max(P)]`.
    pub p_eigen: [Real; 2],
    /// `γ`.
    pub gamma: Real,
    /// `k_e`.
    pub k_e: Real,
    /// The bounds on the widths.
    pub d_max: [Real; 2],
    /// `d_M = ‖d_max‖`.
    pub d_m: Real,
    /// Where `d_max` comes from.
    pub d_source: &'static str,
    /// The scenario's true widths.
    pub widths: [Real; 2],
    /// `crisp` or `tanh`.
    pub membership: &'static str,
    /// `ε` of the tanh memberships.
    pub epsilon: Real,
    /// `δ_M`.
    pub delta_m: Real,
    /// `ε_M`.
    pub eps_m: Real,
    /// The transient share of the horizon.
    pub transient: Real,
    /// The paper's `k = k_e/(sup|α| ‖Pb‖)`.
    pub k: Option<Real>,
    /// `c₀ = k d_M + δ_M`.
    pub c0: Option<Real>,
    /// `B_z` (41), (43).
    pub b_z: Option<Real>,
    /// `B_d` (42).
    pub b_d: Option<Real>,
    /// The ultimate bound `B_∞`.
    pub b_inf: Option<Real>,
    /// Why there is no bound (`null` when there is one).
    pub no_bound: Option<String>,
    /// `∂B_z/∂k_e`, `∂B_d/∂k_e`, `∂B_∞/∂k_e`, `∂B_∞/∂γ`, and the `k_e` minimizing `B_z`.
    pub derivatives: Option<Derivatives>,
    /// The assumptions: name, `holds` (`null`: cannot be told), detail.
    pub assumptions: Vec<AssumptionJson>,
}

/// The derivatives of the bound.
#[derive(Debug, Clone, Serialize)]
pub struct Derivatives {
    /// `∂B_z/∂k_e`.
    pub dbz_dke: Real,
    /// `∂B_d/∂k_e`.
    pub dbd_dke: Real,
    /// `∂B_∞/∂k_e`.
    pub dbinf_dke: Real,
    /// `∂B_z/∂γ` (0).
    pub dbz_dgamma: Real,
    /// `∂B_∞/∂γ`.
    pub dbinf_dgamma: Real,
    /// The `k_e` minimizing `B_z`.
    pub k_e_best: Real,
}

/// An assumption.
#[derive(Debug, Clone, Serialize)]
pub struct AssumptionJson {
    /// What is assumed.
    pub name: &'static str,
    /// Whether it holds (`null`: cannot be told).
    pub holds: Option<bool>,
    /// Why.
    pub detail: String,
}

impl From<&Guarantee> for GuaranteeJson {
    fn from(g: &Guarantee) -> Self {
        let l = &g.lyapunov;
        let r = g.radii.as_ref().ok();
        let pick = |f: fn(&crate::theorem::Radii) -> f64| r.map(|r| Real(f(r)));
        Self {
            plant: g.plant.clone(),
            sampling: g.sampling.clone(),
            alpha_range: [Real(g.alpha_range.0), Real(g.alpha_range.1)],
            alpha_sup: Real(g.alpha_sup),
            q: l.q
                .iter()
                .map(|row| row.iter().copied().map(Real).collect())
                .collect(),
            q_min: Real(l.q_min),
            pb_norm: Real(l.pb_norm),
            p_eigen: [Real(l.p_min), Real(l.p_max)],
            gamma: Real(g.gamma),
            k_e: Real(g.k_e),
            d_max: g.d_max.map(Real),
            d_m: Real(g.d_m),
            d_source: g.d_source.name(),
            widths: g.widths.map(Real),
            membership: match g.membership.0 {
                MembershipKind::Crisp => "crisp",
                MembershipKind::Tanh => "tanh",
            },
            epsilon: Real(g.membership.1),
            delta_m: Real(g.mismatch.delta_m),
            eps_m: Real(g.mismatch.eps_m),
            transient: Real(g.transient),
            k: pick(|r| r.k),
            c0: pick(|r| r.c0),
            b_z: pick(|r| r.b_z),
            b_d: pick(|r| r.b_d),
            b_inf: pick(|r| r.b_inf),
            no_bound: g.radii.as_ref().err().cloned(),
            derivatives: g.sensitivity.map(|s| Derivatives {
                dbz_dke: Real(s.dbz_dke),
                dbd_dke: Real(s.dbd_dke),
                dbinf_dke: Real(s.dbinf_dke),
                dbz_dgamma: Real(s.dbz_dgamma),
                dbinf_dgamma: Real(s.dbinf_dgamma),
                k_e_best: Real(s.k_e_best),
            }),
            assumptions: (g.assumptions.iter())
                .map(|a| AssumptionJson {
                    name: a.name,
                    holds: a.holds,
                    detail: a.detail.clone(),
                })
                .collect(),
        }
    }
}
