//! One run's measurement beside its case's bound: the largest `‖z̃‖`, `‖d̃‖` after the
//! transient, their ratio to the radii, and the radii with the sampled loop's hold error
//! measured in the run (docs/theorem.md §3, §5).

use serde::Serialize;

use super::Guarantee;
use crate::output::Real;
use crate::scenario::{CompensatorKind, Condition, RunSpec};
use crate::theorem::{Measured, Radii};

/// A run's measurement beside Theorem 1's bound (field `theorem` of its JSON report).
#[derive(Debug, Clone, Serialize)]
pub struct RunTheorem {
    /// Whether the theorem covers the run: the paper's adaptive compensator (`dzcomp`).
    pub covered: bool,
    /// The first instant after the transient \[s\].
    pub t_after: Real,
    /// `max ‖z̃‖` after the transient \[normal-form units\].
    pub z_max_after: Real,
    /// `max ‖d̃‖` after the transient \[units of `u`\].
    pub d_max_after: Real,
    /// `max V` after the transient.
    pub v_max_after: Real,
    /// `max |w_k − w_{k−1}|` after the transient: the hold error `ε_s` \[units of `u`\].
    pub hold_after: Real,
    /// `max ‖z̃‖` over the whole run.
    pub z_max: Real,
    /// `V(0)`.
    pub v0: Real,
    /// `V` at the last instant.
    pub v_last: Real,
    /// `B_z` of the case (continuous time).
    pub b_z: Option<Real>,
    /// `B_d` of the case.
    pub b_d: Option<Real>,
    /// `z_max_after / B_z`: how much of the bound the run uses (the theorem's conservatism is
    /// its inverse).
    pub ratio: Option<Real>,
    /// `B_z` with `ε_M + ε_s` (the sampled loop's tolerance).
    pub b_z_sampled: Option<Real>,
    /// `B_d` with `ε_M + ε_s`.
    pub b_d_sampled: Option<Real>,
    /// `z_max_after ≤ B_z` (continuous-time bound).
    pub within: Option<bool>,
    /// `z_max_after ≤ B_z` of the sampled loop.
    pub within_sampled: Option<bool>,
}

/// Whether Theorem 1 is about the run of `spec`: the paper's adaptive compensator.
pub fn covered(spec: &RunSpec) -> bool {
    spec.condition == Condition::Dzcomp && spec.design.compensator.kind == CompensatorKind::Adaptive
}

impl RunTheorem {
    /// The measurement `m` of the run of `spec` beside the guarantee `g` of its case.
    pub fn of(spec: &RunSpec, m: &Measured, g: Option<&Guarantee>) -> Self {
        let covered = covered(spec);
        let transient = g.map_or(crate::scenario::DEFAULT_TRANSIENT, |g| g.transient);
        let after = m.after(transient);
        let bound = g
            .filter(|_| covered)
            .and_then(|g| g.radii.as_ref().ok().map(|r| (g, r)));
        let sampled = bound.and_then(|(g, _)| {
            let mut inp = g.inputs;
            inp.mismatch = inp.mismatch.with_hold(after.max.dw);
            Radii::of(&inp).ok()
        });
        let z = after.max.z;
        Self {
            covered,
            t_after: Real(after.t_start),
            z_max_after: Real(z),
            d_max_after: Real(after.max.d),
            v_max_after: Real(after.max.v),
            hold_after: Real(after.max.dw),
            z_max: Real(m.after(0.0).max.z),
            v0: Real(m.v0),
            v_last: Real(m.last.v),
            b_z: bound.map(|(_, r)| Real(r.b_z)),
            b_d: bound.map(|(_, r)| Real(r.b_d)),
            ratio: bound.map(|(_, r)| Real(z / r.b_z)),
            b_z_sampled: sampled.map(|r| Real(r.b_z)),
            b_d_sampled: sampled.map(|r| Real(r.b_d)),
            within: bound.map(|(_, r)| z <= r.b_z),
            within_sampled: sampled.map(|r| z <= r.b_z),
        }
    }
}
