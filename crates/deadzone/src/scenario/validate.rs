//! Validation of a scenario's fields, each error naming its field.

use super::error::invalid;
use super::studies::{AxisValues, Distribution, DESIGN_TABLES};
use super::*;
use crate::format::{number, significant};
use crate::plant::{FlexArm, ModelPlant, ModelSpec};

impl Scenario {
    pub(crate) fn check_common(&self) -> Result<(), ScenarioError> {
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(invalid(
                "name",
                format!(
                    "must be a non-empty word of ASCII letters, digits, '-' or '_' (it names the output folder), got {}",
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
        if !(0.0..1.0).contains(&self.theorem.transient) {
            return Err(invalid(
                "theorem.transient",
                "must be in [0, 1) (a share of the horizon)",
            ));
        }
        for (i, v) in self.theorem.d_max.iter().flatten().enumerate() {
            positive(FieldPath::new("theorem").key("d_max").index(i), *v)?;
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
        // (docs/scenario.md's runs happen to span whole periods of the sine, but nothing needs it).
        whole_multiple("horizon", self.horizon, "sim.ts", self.sim.ts)?;
        let steps = self.horizon / self.sim.ts;
        if steps > MAX_STEPS as f64 {
            return Err(invalid(
                "horizon",
                format!(
                    "horizon / sim.ts = {} control steps; at most {} (2^53, where the step index stops being exact as a float; use a larger sim.ts or a shorter horizon)",
                    significant(steps, 4),
                    number(MAX_STEPS as f64)
                ),
            ));
        }
        if self.sim.substeps == 0 || self.sim.substeps > 10_000 {
            return Err(invalid(
                "sim.substeps",
                Reason::OutOfRange {
                    got: self.sim.substeps as f64,
                    allowed: "1 to 10000",
                },
            ));
        }
        if self.analysis.samples > 1_000_000 {
            return Err(invalid(
                "analysis.samples",
                Reason::OutOfRange {
                    got: self.analysis.samples as f64,
                    allowed: "at most 1000000",
                },
            ));
        }
        if self.sim.csv_every == 0 {
            return Err(invalid("sim.csv_every", "must be at least 1"));
        }
        if self.output.csv_rows == 1 {
            return Err(invalid(
                "output.csv_rows",
                "must be 0 (no limit) or at least 2 (the first and the last control instant)",
            ));
        }
        positive("sim.state_bound", self.sim.state_bound)?;
        non_negative("deadzone.d_plus", self.deadzone.d_plus)?;
        non_negative("deadzone.d_minus", self.deadzone.d_minus)?;
        let multi = self.model.as_ref().is_some_and(ModelSpec::is_multi);
        if !self.deadzone.inputs.is_empty() && !multi {
            return Err(invalid(
                "deadzone",
                "[[deadzone]] tables (one per input) are for a plant of several inputs; \
                 a single-input plant has one [deadzone] table",
            ));
        }
        for (i, d) in self.deadzone.inputs.iter().enumerate() {
            let field = FieldPath::new("deadzone").index(i);
            non_negative(field.clone().key("d_plus"), d.d_plus)?;
            non_negative(field.key("d_minus"), d.d_minus)?;
        }
        match self.reference.amplitude {
            Amplitude::OfOutput(a) => finite("reference.a", a)?,
            Amplitude::OfInput(amp) => finite("reference.amp", amp)?,
        };
        if self.compensator.membership == MembershipKind::Tanh {
            positive("compensator.epsilon", self.compensator.epsilon)?;
        }
        if let Some(n) = self.compensator.nominal {
            non_negative("compensator.nominal[0]", n[0])?;
            non_negative("compensator.nominal[1]", n[1])?;
        }
        positive("design.p", self.design.p)?;
        if let Some(lambda) = self.design.lambda {
            positive("design.lambda", lambda)?;
        }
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
                let field = FieldPath::new("x0").index(i);
                finite(field.clone(), *v)?;
                // The run would stop as diverged at t = 0 (sim.state_bound): say so here.
                if v.abs() > self.sim.state_bound {
                    return Err(invalid(
                        field,
                        format!(
                            "|{}| exceeds sim.state_bound = {}: the run would stop at t = 0",
                            number(*v),
                            number(self.sim.state_bound)
                        ),
                    ));
                }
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
            non_negative(FieldPath::new("dhat0").index(i), *v)?;
        }
        FlexArm::new(self.plant).map_err(|e| match e {
            crate::plant::PlantError::Parameter {
                field,
                reason,
                value,
            } => invalid(
                FieldPath::new("plant").key(field),
                format!("{reason} (got {value})"),
            ),
        })?;
        Ok(())
    }

    pub(crate) fn overrides(&self, case: Case) -> &CaseOverrides {
        match case {
            Case::Flex => &self.flex,
            Case::Flexdamp => &self.flexdamp,
        }
    }

    /// Half the width of the analysis box per state (1 where `[analysis]` gives no box or a
    /// malformed one): the scale of the neighbourhood on which the relative degree is checked.
    pub(crate) fn region_scale(&self, n: usize) -> Vec<f64> {
        match (&self.analysis.lo, &self.analysis.hi) {
            (Some(lo), Some(hi)) if lo.len() == n && hi.len() == n => lo
                .iter()
                .zip(hi)
                .map(|(l, h)| 0.5 * (h - l).abs())
                .collect(),
            _ => vec![1.0; n],
        }
    }

    pub(crate) fn x0(&self, n: usize) -> Vec<f64> {
        self.x0.clone().unwrap_or_else(|| vec![0.0; n])
    }

    pub(crate) fn model_plant(&self, model: &ModelSpec) -> Result<ModelPlant, ScenarioError> {
        check_model_name(model)?;
        let plant = ModelPlant::new(model).map_err(|e| invalid(e.field, e.reason))?;
        let x0 = self.x0(plant.n());
        if let Err((field, ns)) = plant.check_smooth(&x0) {
            return Err(invalid(field, format!("{ns} at x0 = {}", numbers(&x0))));
        }
        Ok(plant)
    }
}

/// `model.name`: a word of ASCII letters, digits, `-` or `_` (it names files).
pub(crate) fn check_model_name(model: &ModelSpec) -> Result<(), ScenarioError> {
    if !model
        .name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        || model.name.is_empty()
    {
        return Err(invalid(
            "model.name",
            format!(
                "must be a word of ASCII letters, digits, '-' or '_', got {}",
                quoted(&model.name)
            ),
        ));
    }
    Ok(())
}

/// The most control steps a run may have: `2⁵³`, up to which every step index `k` (and so
/// `t_k = k T_s`) is exact as an `f64`. Memory is no longer the limit: the runs of a
/// scenario keep a bounded recording, and the metrics keep the last 20 % of the errors
/// (about 1.6 bytes a step); only a full-rate in-memory trajectory (the Python API's arrays)
/// costs `8 (n + ρ + 8)` bytes a step. (On a 32-bit target such as wasm32, `usize::MAX`.)
pub const MAX_STEPS: usize = {
    let exact: u64 = 1 << 53;
    if exact > usize::MAX as u64 {
        usize::MAX
    } else {
        exact as usize
    }
};

/// Relative tolerance of the relative-degree test of a model at `x0`.
pub const RELATIVE_DEGREE_TOL: f64 = 1e-9;

/// `text` in quotes, its first 60 characters only (a message never quotes a long value whole).
pub(crate) fn quoted(text: &str) -> String {
    let head: String = text.chars().take(60).collect();
    if head.len() < text.len() {
        format!("{head:?}… ({} characters)", text.chars().count())
    } else {
        format!("{text:?}")
    }
}

/// `[a, b, …]` with each number as [`number`] writes it.
pub(crate) fn numbers(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| number(*x)).collect();
    format!("[{}]", items.join(", "))
}

pub(crate) fn has_duplicates<T: PartialEq>(v: &[T]) -> bool {
    v.iter().enumerate().any(|(i, a)| v[..i].contains(a))
}

pub(crate) fn finite(field: impl Into<FieldPath>, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(field, Reason::NotFinite(v)))
    }
}

pub(crate) fn positive(field: impl Into<FieldPath>, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(field, Reason::NotPositive(v)))
    }
}

pub(crate) fn non_negative(field: impl Into<FieldPath>, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(invalid(field, Reason::Negative(v)))
    }
}

pub(crate) fn whole_multiple(
    field: impl Into<FieldPath>,
    x: f64,
    of_field: &'static str,
    of: f64,
) -> Result<(), ScenarioError> {
    let n = x / of;
    if (n - n.round()).abs() > 1e-9 * n.max(1.0) || n.round() < 1.0 {
        return Err(invalid(
            field,
            Reason::NotWholeMultiple {
                value: x,
                of_field,
                of,
            },
        ));
    }
    Ok(())
}

impl SweepAxis {
    /// The values of axis `i` (`sweep[i]`), each finite.
    pub fn values(&self, i: usize) -> Result<Vec<f64>, ScenarioError> {
        let field = |f: &str| FieldPath::new("sweep").index(i).key(f);
        let v = match &self.values {
            AxisValues::List(v) => v.clone(),
            &AxisValues::Range {
                from,
                to,
                steps,
                scale,
            } => {
                if !(2..=10_000_000).contains(&steps) {
                    return Err(invalid(
                        field("steps"),
                        Reason::OutOfRange {
                            got: steps as f64,
                            allowed: "2 to 10000000",
                        },
                    ));
                }
                if scale == Scale::Log && !(from > 0.0 && to > 0.0) {
                    return Err(invalid(
                        field("from"),
                        "a log axis needs from > 0 and to > 0",
                    ));
                }
                (0..steps)
                    .map(|k| {
                        let s = k as f64 / (steps - 1) as f64;
                        match scale {
                            Scale::Linear => from + (to - from) * s,
                            Scale::Log => from * (to / from).powf(s),
                        }
                    })
                    .collect()
            }
        };
        if v.is_empty() || v.iter().any(|x| !x.is_finite()) {
            return Err(invalid(
                field("values"),
                "needs at least one value, all finite",
            ));
        }
        Ok(v)
    }
}

impl MonteCarloSpec {
    /// Checks the study: a sensible number of draws, a positive convergence tolerance, and
    /// each drawn field a plant field with a proper distribution.
    pub fn check(&self) -> Result<(), ScenarioError> {
        let path = FieldPath::new("montecarlo");
        if self.runs == 0 || self.runs > 10_000_000 {
            return Err(invalid(
                path.key("runs"),
                Reason::OutOfRange {
                    got: self.runs as f64,
                    allowed: "1 to 10000000",
                },
            ));
        }
        positive(path.clone().key("converged_within"), self.converged_within)?;
        for (i, v) in self.vary.iter().enumerate() {
            let f = |x: &str| path.clone().key("vary").index(i).key(x);
            if DESIGN_TABLES
                .iter()
                .any(|t| v.field.split('.').next() == Some(t))
            {
                return Err(invalid(
                    f("field"),
                    format!("{:?} belongs to the controller's design, which knows only nominal values: use a sweep", v.field),
                ));
            }
            match v.distribution {
                Distribution::Uniform([lo, hi]) => {
                    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                        return Err(invalid(f("uniform"), "needs finite [lo, hi] with lo <= hi"));
                    }
                }
                Distribution::Normal(n) => {
                    if !(n.sd > 0.0 && n.sd.is_finite() && n.mean.is_finite() && n.min < n.max) {
                        return Err(invalid(
                            f("normal"),
                            "needs finite mean, sd > 0 and min < max",
                        ));
                    }
                    if n.max < n.mean - 6.0 * n.sd || n.min > n.mean + 6.0 * n.sd {
                        return Err(invalid(
                            f("normal"),
                            "[min, max] lies beyond 6 sd of the mean",
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}
