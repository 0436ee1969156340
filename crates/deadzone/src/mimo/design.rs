//! The design of a square plant's controller from a scenario (docs/mimo.md, "The design"):
//! per output the single-input σ-design of `F_i` and `P_i e_i` from `(s + p_i)^{ρ_i}` and a
//! reference sine; per input `Γ_j = γ_j I` and `d̂_j(0)`; one leakage gain `k_e`.
//!
//! ```text
//! γ_j = λ / Σ_i (A_ij(x0)² / p_i)          (m = 1: λ p / α², the single-input recipe)
//! k_e = κ a_M max_i F_i[0] / (min_i p_i d_nom),   a_M = σ_max(A(x0))   (m = 1: κ α F₀/(p d_nom))
//! ```

use crate::design::{emod_gain, lyapunov_design, repeated_root, sigma_design};
use crate::scenario::validate::{finite, positive};
use crate::scenario::{
    invalid, Amplitude, CaseOverrides, CompensatorSpec, Condition, FieldPath, Reason, Route,
    Scenario, ScenarioError,
};
use crate::sim::Sine;

use super::analysis::SquareAnalysis;
use super::text::TextSquarePlant;

/// The design of one output's loop.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OutputDesign {
    /// Its name.
    pub name: String,
    /// Its relative degree `ρ_i`.
    pub rho: usize,
    /// Its pole `−p_i` \[1/s\].
    pub p: f64,
    /// `F_i`, ascending coefficients of `(s + p_i)^{ρ_i}` without the monic term.
    pub f: Vec<f64>,
    /// `P_i e_i`, the weights of `s_i = z̃_iᵀ P_i e_i`.
    pub pb: Vec<f64>,
    /// Its reference sine's period \[s\].
    pub period: f64,
    /// The amplitude of its `z_m1` (units of the output).
    pub a: f64,
    /// Its operating point.
    pub offset: f64,
    /// `r_d,i(t) = amp sin(ω t) + bias`: `amp` (`F_i[0] a`).
    pub amp: f64,
    /// `bias = F_i[0] offset`.
    pub bias: f64,
    /// `z_m,i(0) = [offset, 0, …]`.
    pub zm0: Vec<f64>,
}

impl OutputDesign {
    /// Its reference input.
    pub fn sine(&self) -> Sine {
        Sine {
            amp: self.amp,
            omega: 2.0 * std::f64::consts::PI / self.period,
            bias: self.bias,
        }
    }
}

/// The design of one input's compensator.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct InputDesign {
    /// Its name.
    pub name: String,
    /// `γ_j` (`Γ_j = γ_j I`).
    pub gamma: f64,
    /// `d̂_j(0) = [d̂₊, d̂₋]`.
    pub dhat0: [f64; 2],
    /// The true widths of its deadzone `[d₊, d₋]` (the plant's, not the design's).
    pub d_true: [f64; 2],
}

/// The resolved design of a square plant's runs.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SquareDesign {
    /// Per output.
    pub outputs: Vec<OutputDesign>,
    /// Per input.
    pub inputs: Vec<InputDesign>,
    /// The adaptation rate `λ` \[1/s\] of the recipe.
    pub lambda: f64,
    /// The relative leakage `κ`.
    pub kappa: f64,
    /// The nominal width `d_nom` of the recipe.
    pub d_nom: f64,
    /// `a_M = σ_max(A(x0))`.
    pub a_m: f64,
    /// The e-modification gain `k_e`.
    pub k_e: f64,
    /// The smallest admissible pivot of `A(x)`.
    pub pivot_min: f64,
    /// The projection of every `d̂_j` onto `[0, d_max]` (`design.d_max`), if any.
    pub d_max: Option<[f64; 2]>,
    /// `x(0)`.
    pub x0: Vec<f64>,
    /// The conditions to run.
    pub conditions: Vec<Condition>,
}

impl SquareDesign {
    /// The relative degrees `ρ_i`.
    pub fn rho(&self) -> Vec<usize> {
        self.outputs.iter().map(|o| o.rho).collect()
    }
}

impl Scenario {
    /// The plant, its analysis (the verdict binding) and the design of its runs: every field
    /// of `[mimo]` checked by name, every number checked where it is read.
    pub fn square_design(
        &self,
    ) -> Result<(TextSquarePlant, SquareAnalysis, SquareDesign), ScenarioError> {
        let (plant, analysis) = self.analyze_square()?;
        self.binding(&plant, &analysis)?;
        let (Some(rho), Some(nf)) = (&analysis.rho, &analysis.normal_form) else {
            return Err(invalid(
                "model.h",
                "the vector relative degree is not defined at x0",
            ));
        };
        if let Some(c) = self.condition.iter().find(|c| !Condition::ALL.contains(c)) {
            return Err(invalid(
                "condition",
                format!(
                    "{c:?} is not built for a plant of several inputs yet; nodz, dz and dzcomp \
                     are (docs/mimo.md)"
                ),
            ));
        }
        self.refuse_single_input_tables()?;
        if self.sim.substeps == 0 {
            return Err(invalid("sim.substeps", "must be at least 1"));
        }
        let spec = self.mimo.clone().unwrap_or_default();
        let outputs: Vec<String> = plant.outputs().iter().map(|s| s.name.clone()).collect();
        let inputs: Vec<String> = plant.inputs().iter().map(|s| s.name.clone()).collect();
        let out_tables = by_name(
            spec.output.iter().map(|o| o.output.as_str()),
            &outputs,
            "output",
            "an output of the model",
            "its outputs (model.outputs)",
        )?;
        let in_tables = by_name(
            spec.input.iter().map(|i| i.input.as_str()),
            &inputs,
            "input",
            "an input of the model",
            "its inputs (model.inputs)",
        )?;
        let mut designed = Vec::with_capacity(rho.len());
        for (i, (&r, name)) in rho.iter().zip(&outputs).enumerate() {
            let table = out_tables[i].map(|k| (k, &spec.output[k]));
            let field = |key: &str| match table {
                Some((k, _)) => FieldPath::new("mimo").key("output").index(k).key(key),
                None => FieldPath::new(if key == "p" { "design" } else { "reference" }).key(key),
            };
            let o = table.map(|(_, o)| o);
            let p = positive(field("p"), o.and_then(|o| o.p).unwrap_or(self.design.p))?;
            let period = positive(
                field("period"),
                o.and_then(|o| o.period).unwrap_or(self.reference.period),
            )?;
            let offset = finite(
                field("offset"),
                o.and_then(|o| o.offset).unwrap_or(self.reference.offset),
            )?;
            let d = match self.design.route {
                Route::Sigma => sigma_design(p, r),
                Route::Lyapunov => lyapunov_design(
                    repeated_root(p, r)[..r].to_vec(),
                    &(nalgebra::DMatrix::identity(r, r) * self.design.q),
                ),
            };
            let d = d.map_err(|e| invalid(field("p"), e.to_string()))?;
            let f0 = d.f[0];
            let (a, amp) = match (o.and_then(|o| o.a), self.reference.amplitude) {
                (Some(a), _) | (None, Amplitude::OfOutput(a)) => (finite(field("a"), a)?, f0 * a),
                (None, Amplitude::OfInput(amp)) => (amp / f0, finite(field("amp"), amp)?),
            };
            let mut zm0 = vec![0.0; r];
            zm0[0] = offset;
            designed.push(OutputDesign {
                name: name.clone(),
                rho: r,
                p,
                f: d.f,
                pb: d.pb,
                period,
                a,
                offset,
                amp,
                bias: f0 * offset,
                zm0,
            });
        }
        let lambda = positive("design.lambda", self.design.lambda.unwrap_or(1.0))?;
        let kappa = finite("design.kappa", self.design.kappa)?;
        if kappa < 0.0 {
            return Err(invalid("design.kappa", Reason::Negative(kappa)));
        }
        let d_nom = positive("design.d_nom", self.design.d_nom)?;
        let a_m = analysis.sigma.first().copied().unwrap_or(f64::NAN);
        let f0 = designed.iter().map(|o| o.f[0]).fold(0.0, f64::max);
        let p_min = designed.iter().map(|o| o.p).fold(f64::INFINITY, f64::min);
        let k_e = match spec.k_e {
            Some(k) => finite("mimo.k_e", k).and_then(|k| {
                (k >= 0.0)
                    .then_some(k)
                    .ok_or_else(|| invalid("mimo.k_e", Reason::Negative(k)))
            })?,
            None => emod_gain(kappa, a_m, f0, p_min, d_nom),
        };
        let mut input_designs = Vec::with_capacity(inputs.len());
        for (j, name) in inputs.iter().enumerate() {
            let table = in_tables[j].map(|k| (k, &spec.input[k]));
            let field = |key: &str| match table {
                Some((k, _)) => FieldPath::new("mimo").key("input").index(k).key(key),
                None => FieldPath::new("design").key(key),
            };
            let load: f64 = (0..designed.len())
                .map(|i| nf.a[(i, j)].powi(2) / designed[i].p)
                .sum();
            let gamma = match table.and_then(|(_, t)| t.gamma) {
                Some(g) => positive(field("gamma"), g)?,
                None => positive(field("lambda"), lambda / load)?,
            };
            let dhat0 = table.and_then(|(_, t)| t.dhat0).unwrap_or([0.0; 2]);
            for (k, v) in dhat0.iter().enumerate() {
                let v = finite(field("dhat0").index(k), *v)?;
                if v < 0.0 {
                    return Err(invalid(field("dhat0").index(k), Reason::Negative(v)));
                }
            }
            let dz = self.deadzone.inputs.iter().find(|d| &d.input == name);
            let d_true = dz.map_or([0.0; 2], |d| [d.d_plus, d.d_minus]);
            for (k, (v, key)) in d_true.iter().zip(["d_plus", "d_minus"]).enumerate() {
                let at = self.deadzone.inputs.iter().position(|d| &d.input == name);
                let path = FieldPath::new("deadzone").index(at.unwrap_or(k)).key(key);
                if !(v.is_finite() && *v >= 0.0) {
                    return Err(invalid(path, Reason::Negative(*v)));
                }
            }
            input_designs.push(InputDesign {
                name: name.clone(),
                gamma,
                dhat0,
                d_true,
            });
        }
        for (k, v) in self.design.d_max.iter().flatten().enumerate() {
            positive(FieldPath::new("design").key("d_max").index(k), *v)?;
        }
        let pivot_min = spec.pivot_min.unwrap_or(self.design.alpha_min);
        if !(pivot_min.is_finite() && pivot_min >= 0.0) {
            return Err(invalid("mimo.pivot_min", Reason::Negative(pivot_min)));
        }
        let design = SquareDesign {
            outputs: designed,
            inputs: input_designs,
            lambda,
            kappa,
            d_nom,
            a_m,
            k_e,
            pivot_min,
            d_max: self.design.d_max,
            x0: analysis.x0.clone(),
            conditions: self.condition.clone(),
        };
        Ok((plant, analysis, design))
    }
}

impl Scenario {
    /// The tables and fields of a single-input run that a run of several inputs does not
    /// read: given, they are an error naming them rather than left unread.
    fn refuse_single_input_tables(&self) -> Result<(), ScenarioError> {
        let given = [
            ("dhat0", self.dhat0 != [0.0; 2], "[[mimo.input]] dhat0"),
            (
                "tuning",
                self.tuning != CaseOverrides::default(),
                "[[mimo.input]] gamma, [mimo] k_e",
            ),
            (
                "compensator",
                self.compensator != CompensatorSpec::default(),
                "the adaptive crisp compensator",
            ),
            ("truth", self.truth.is_some(), "the nominal plant"),
            ("sensors", self.sensors.is_some(), "the exact state"),
            ("estimator", !self.estimator.is_default(), "the exact state"),
            (
                "actuator",
                !self.actuator.is_default(),
                "the deadzone alone",
            ),
        ];
        match given.iter().find(|g| g.1) {
            Some((field, _, instead)) => Err(invalid(
                *field,
                format!(
                    "not built for a plant of several inputs yet (it runs with {instead}; \
                     docs/mimo.md)"
                ),
            )),
            None => Ok(()),
        }
    }
}

/// For each of `names`, the index of the one table naming it: every table names one of
/// `names` (`mimo.<what>[k].<what>`), none twice.
fn by_name<'a>(
    tables: impl Iterator<Item = &'a str>,
    names: &[String],
    what: &'static str,
    is: &'static str,
    known_as: &'static str,
) -> Result<Vec<Option<usize>>, ScenarioError> {
    let mut found = vec![None; names.len()];
    for (k, name) in tables.enumerate() {
        let field = FieldPath::new("mimo").key(what).index(k).key(what);
        let Some(i) = names.iter().position(|n| n == name) else {
            return Err(invalid(
                field,
                Reason::UnknownName {
                    name: name.to_string(),
                    what: is,
                    known_as,
                    known: names.to_vec(),
                },
            ));
        };
        if found[i].replace(k).is_some() {
            return Err(invalid(field, format!("{name:?} has a table already")));
        }
    }
    Ok(found)
}
