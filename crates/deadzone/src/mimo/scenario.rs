//! The analysis of a scenario whose `[model]` has several inputs and outputs: the plant
//! compiled and checked, one `[[deadzone]]` table per input, and the [`analyze`] of the
//! `[analysis]` region.

use crate::applicability::nonsmooth;
use crate::plant::model::MAX_STATES;
use crate::scenario::validate::{check_model_name, numbers};
use crate::scenario::{invalid, FieldPath, Reason, Scenario, ScenarioError};

use super::analysis::{analyze, SquareAnalysis};
use super::plant::MAX_INPUTS;
use super::text::TextSquarePlant;

impl Scenario {
    /// The plant of a `[model]` with several inputs and outputs, checked: its fields, its
    /// expressions at `x0`, and a `[[deadzone]]` table for every input (each input once).
    pub fn square_plant(&self) -> Result<TextSquarePlant, ScenarioError> {
        self.check_common()?;
        let Some(model) = &self.model else {
            return Err(invalid(
                "model",
                "a plant of several inputs is a [model] with g as a list of columns; the \
                 built-in arm has one input",
            ));
        };
        check_model_name(model)?;
        let plant = TextSquarePlant::new(model).map_err(|e| invalid(e.field, e.reason))?;
        let x0 = self.x0(model.f.len());
        if let Err((field, ns)) = plant.check_smooth(&x0) {
            return Err(invalid(field, format!("{ns} at x0 = {}", numbers(&x0))));
        }
        let names: Vec<String> = plant.inputs().iter().map(|s| s.name.clone()).collect();
        let tables = &self.deadzone.inputs;
        for (k, d) in tables.iter().enumerate() {
            let field = FieldPath::new("deadzone").index(k).key("input");
            if !names.contains(&d.input) {
                return Err(invalid(
                    field,
                    Reason::UnknownName {
                        name: d.input.clone(),
                        what: "an input of the model",
                        known_as: "its inputs (model.inputs)",
                        known: names.clone(),
                    },
                ));
            }
            if tables[..k].iter().any(|e| e.input == d.input) {
                return Err(invalid(
                    field,
                    format!("{:?} has a [[deadzone]] table already", d.input),
                ));
            }
        }
        if let Some((j, name)) =
            (names.iter().enumerate()).find(|(_, n)| !tables.iter().any(|d| &d.input == *n))
        {
            return Err(invalid(
                "deadzone",
                format!(
                    "no [[deadzone]] table for input {name:?} (model.inputs[{j}]): a plant of \
                     several inputs needs one per input, each with input = \"...\", d_plus and \
                     d_minus"
                ),
            ));
        }
        Ok(plant)
    }

    /// The analysis of a plant of several inputs over `[analysis]`: the vector relative
    /// degree, `ξ`, `A(x0)`, `b(x0)`, the condition number of `A(x)` over the region, the
    /// zero dynamics and the verdict. Returns the plant with it.
    pub fn analyze_square(&self) -> Result<(TextSquarePlant, SquareAnalysis), ScenarioError> {
        let plant = self.square_plant()?;
        let cfg = self.analysis_config()?;
        let mut a = analyze::<_, MAX_STATES, MAX_INPUTS>(&plant, &cfg);
        a.region.nonsmooth = nonsmooth(&cfg.samples, |x| plant.check_smooth(x));
        Ok((plant, a))
    }

    /// As [`analyze_square`](Self::analyze_square), with the verdict binding: a plant the
    /// method does not apply to is [`ScenarioError::NotApplicable`], the reason naming the
    /// field it comes from (`x0: the decoupling matrix A(x0) is singular …`).
    pub fn check_square_applicable(&self) -> Result<SquareAnalysis, ScenarioError> {
        let (plant, a) = self.analyze_square()?;
        self.binding(&plant, &a)?;
        Ok(a)
    }

    /// The verdict of `a` binding: [`ScenarioError::NotApplicable`] unless the method
    /// applies or `analysis.accept_not_applicable` is set.
    pub(super) fn binding(
        &self,
        plant: &TextSquarePlant,
        a: &SquareAnalysis,
    ) -> Result<(), ScenarioError> {
        match &a.verdict {
            super::SquareVerdict::NotApplicable(r) if !self.analysis.accept_not_applicable => {
                Err(ScenarioError::NotApplicable {
                    plant: plant.name().to_string(),
                    reason: r.to_string(),
                })
            }
            _ => Ok(()),
        }
    }
}
