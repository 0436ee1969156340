//! Whether the method applies to a scenario's plant: the analyses that need the scenario
//! resolved (and, along a trajectory, run).

use crate::analysis::{analyze, halton_box, Analysis, AnalysisConfig, Verdict};
use crate::plant::model::MAX_STATES;
use crate::plant::FlexArm;
use crate::recording::Recording;
use crate::run::RunOptions;
use crate::scenario::validate::{finite, positive};
use crate::scenario::{invalid, Case, Condition, FieldPath, Scenario, ScenarioError};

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
            let traj =
                match crate::run::execute(&spec, Recording::default(), &RunOptions::default()) {
                    Ok(o) => o.trajectory,
                    Err(e) => return Err(invalid("model", e.to_string())),
                };
            let stride = (traj.len() / self.analysis.samples.max(1)).max(1);
            let states = (0..traj.len())
                .step_by(stride)
                .map(|k| traj.x.iter().map(|c| c[k]).collect())
                .collect();
            along.push((spec.case().to_string(), states));
        }
        self.analyze_over(Some(along))
    }

    fn analyze_over(
        &self,
        along: Option<Vec<(String, Vec<Vec<f64>>)>>,
    ) -> Result<Vec<(String, Analysis)>, ScenarioError> {
        self.check_common()?;
        let cfg = self.analysis_config()?;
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
            // In the array of MAX_STATES a run carries it in (ControlAffine::n).
            let mut result = analyze::<_, MAX_STATES>(&plant, &cfg);
            result.region.nonsmooth = nonsmooth(&cfg.samples, |x| plant.check_smooth(x));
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

    /// The region and tolerances of `[analysis]`, checked: `x0`, the equilibrium, the Halton
    /// samples of the box `[lo, hi]` (default `x0 ± 1`) and its half widths.
    pub(crate) fn analysis_config(&self) -> Result<AnalysisConfig, ScenarioError> {
        let n = self.model.as_ref().map_or(4, |m| m.f.len());
        let x0 = self.x0(n);
        let a = &self.analysis;
        let vec_n = |field: &str, v: &Option<Vec<f64>>, default: Vec<f64>| match v {
            None => Ok(default),
            Some(v) if v.len() != n => Err(invalid(
                FieldPath::new("analysis").key(field),
                format!("needs {n} values, got {}", v.len()),
            )),
            Some(v) => {
                for (i, x) in v.iter().enumerate() {
                    finite(FieldPath::new("analysis").key(field).index(i), *x)?;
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
        Ok(AnalysisConfig {
            x0: x0.clone(),
            equilibrium: vec_n("equilibrium", &a.equilibrium, x0.clone())?,
            samples: halton_box(&lo, &hi, a.samples),
            rel_tol: a.rel_tol,
            singular_ratio: a.singular_ratio,
            scale: lo.iter().zip(&hi).map(|(l, h)| 0.5 * (h - l)).collect(),
        })
    }
}

/// The samples at which `check` finds an expression that is not differentiable: how many,
/// and the first three in words. Dual numbers would differentiate `abs` or `sqrt` at 0
/// silently: the analysis says where it happens.
pub(crate) fn nonsmooth(
    samples: &[Vec<f64>],
    check: impl Fn(&[f64]) -> Result<(), (String, crate::expr::Nonsmooth)>,
) -> (usize, Vec<String>) {
    let mut out = (0, Vec::new());
    for x in samples {
        if let Err((field, ns)) = check(x) {
            out.0 += 1;
            if out.1.len() < 3 {
                out.1
                    .push(format!("{field}: {ns} at x = {}", crate::format::vector(x)));
            }
        }
    }
    out
}
