//! `deadzone analyze`: the analysis of a plant (a built-in one or a scenario file's).

use std::path::Path;

use anyhow::{Context, Result};
use deadzone::analysis::AnalysisJson;
use deadzone::guarantee::GuaranteeJson;
use deadzone::scenario::Scenario;
use deadzone::tuning::TuningJson;

use super::{load, to_stdout};
use crate::exit::NotApplicable;

/// Prints the analysis of `plant` (as JSON with `json`), and exits with
/// [`Exit::Input`](crate::exit::Exit::Input) when the method does not apply to one of its
/// plants or the analysis cannot decide, so that a script can gate on it.
pub(crate) fn analyze(plant: String, along_trajectory: bool, json: bool) -> Result<()> {
    let scenario = match plant.as_str() {
        "flex" | "flexdamp" | "arm" => {
            let mut s = Scenario::main();
            s.case.retain(|c| plant == "arm" || c.name() == plant);
            s
        }
        file => load(Path::new(file))?,
    };
    if scenario.model.as_ref().is_some_and(|m| m.is_multi()) {
        if along_trajectory {
            anyhow::bail!(deadzone::scenario::ScenarioError::Invalid {
                field: "model.g".into(),
                reason: "--along-trajectory is not built for a plant of several inputs yet: \
                         analyze it over the [analysis] box, or run it (deadzone run)"
                    .into(),
            });
        }
        return analyze_square(&plant, &scenario, json);
    }
    let reports = if along_trajectory {
        scenario.analyze_along_trajectory()
    } else {
        scenario.analyze()
    }
    .with_context(|| format!("cannot analyse {plant}"))?;
    // Theorem 1's bound for each plant's design over the same region (docs/theorem.md).
    let guarantees = scenario
        .guarantees_of(&reports)
        .with_context(|| format!("cannot compute Theorem 1's bound for {plant}"))?;
    let theorem = |name: &str| guarantees.iter().find(|g| g.plant == name);
    // The adaptation rate and the robustness margin of each plant's design (docs/tuning.md);
    // none when the scenario cannot be resolved into runs (the analysis says why).
    let tunings = scenario.tunings().unwrap_or_default();
    let tuning = |name: &str| tunings.iter().find(|t| t.plant == name);
    if json {
        let mut all = Vec::new();
        for (name, a) in &reports {
            let mut v =
                serde_json::to_value(AnalysisJson::of(name, a)).context("cannot write the JSON")?;
            v["theorem"] = match theorem(name) {
                Some(g) => {
                    serde_json::to_value(GuaranteeJson::from(g)).context("cannot write the JSON")?
                }
                None => serde_json::Value::Null,
            };
            v["tuning"] = match tuning(name) {
                Some(t) => {
                    serde_json::to_value(TuningJson::from(t)).context("cannot write the JSON")?
                }
                None => serde_json::Value::Null,
            };
            all.push(v);
        }
        let text = serde_json::to_string_pretty(&all).context("cannot write the JSON")?;
        to_stdout(&format!("{text}\n"));
    } else {
        for (name, a) in &reports {
            let g = theorem(name).map_or(String::new(), |g| format!("\n{g}"));
            let t = tuning(name).map_or(String::new(), |t| format!("\n{t}"));
            to_stdout(&format!("== {name}\n{a}{g}{t}\n\n"));
        }
    }
    let verdicts: Vec<(String, String)> = (reports.iter())
        .filter(|(_, a)| !a.verdict.applies())
        .map(|(name, a)| (name.clone(), a.verdict.to_string()))
        .collect();
    if verdicts.is_empty() {
        Ok(())
    } else {
        Err(NotApplicable { verdicts }.into())
    }
}

/// `deadzone analyze` on a plant of several inputs and outputs (docs/mimo.md): the vector
/// relative degree, `A(x0)`, `b(x0)`, the condition of `A(x)` over the region, the zero
/// dynamics and the verdict, which binds as for one input.
fn analyze_square(plant: &str, scenario: &Scenario, json: bool) -> Result<()> {
    let (square, a) = scenario
        .analyze_square()
        .with_context(|| format!("cannot analyse {plant}"))?;
    let name = square.name().to_string();
    if json {
        let names = |s: &[deadzone::signals::Signal]| -> Vec<String> {
            s.iter().map(|s| s.name.clone()).collect()
        };
        let v = deadzone::mimo::SquareAnalysisJson::of(
            &name,
            &names(square.inputs()),
            &names(square.outputs()),
            &a,
        );
        let text = serde_json::to_string_pretty(&[v]).context("cannot write the JSON")?;
        to_stdout(&format!("{text}\n"));
    } else {
        to_stdout(&format!("== {name}\n{a}\n\n"));
    }
    if a.verdict.applies() {
        Ok(())
    } else {
        Err(NotApplicable {
            verdicts: vec![(name, a.verdict.to_string())],
        }
        .into())
    }
}
