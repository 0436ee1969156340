//! What a scenario's design was tuned to and how far it can be trusted (docs/tuning.md), as
//! `deadzone analyze` prints it: the adaptation rate `λ` (the file's, or the plant-scaled
//! default of [`design::default_rate`]) and the robustness margin of every plant parameter
//! ([`crate::margin`]), set beside the model error the file declares, with the advice that
//! follows.

use std::collections::BTreeMap;
use std::fmt;

use serde::Serialize;

use crate::design;
use crate::format::{number, significant};
use crate::margin::{margins, Design, ParamMargin, Unstable};
use crate::plant::ModelPlant;
use crate::scenario::{Distribution, RunSpec, Scenario, ScenarioError};

/// The adaptation rate of a case and where it comes from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Rate {
    /// The `λ` used [1/s] (`γ = λ p/α²`).
    pub lambda: f64,
    /// Whether it is the default (`design.lambda = "auto"`, or not given).
    pub auto: bool,
    /// What the default would be [1/s] (equal to `lambda` when `auto`).
    pub default: f64,
    /// The break-free rate `λ_b = π|α| d_nom/(F₀ a T)` [1/s].
    pub lambda_b: f64,
    /// The cap `max(1, min(2p, 0.1/T_s))` of the default [1/s].
    pub cap: f64,
}

/// The tuning report of one case (or text plant).
#[derive(Debug, Clone, PartialEq)]
pub struct Tuning {
    /// The case or model name.
    pub plant: String,
    /// The adaptation rate.
    pub rate: Rate,
    /// The margin of every parameter, or why none is defined.
    pub margins: Result<Vec<ParamMargin>, Unstable>,
    /// The largest relative error of each parameter that the file declares (`[truth]`, or
    /// a `[[montecarlo.vary]]` of `truth.rel.*`).
    pub declared: BTreeMap<String, f64>,
}

impl Scenario {
    /// The tuning report of every case (one for a text plant), from the compensated run's
    /// design (the first condition's when `dzcomp` is not run).
    pub fn tunings(&self) -> Result<Vec<Tuning>, ScenarioError> {
        let runs = self.runs()?;
        let mut out: Vec<Tuning> = Vec::new();
        for run in &runs {
            if out.iter().any(|t| t.plant == run.case()) {
                continue;
            }
            out.push(self.tuning(run));
        }
        Ok(out)
    }

    fn tuning(&self, run: &RunSpec) -> Tuning {
        let (alpha, f0) = (run.design.alpha, run.design.f[0]);
        let (a, period) = (self.reference.zm_amplitude(f0), self.reference.period);
        let d = &self.design;
        let rate = Rate {
            lambda: self.lambda(alpha, f0),
            auto: d.lambda.is_none(),
            default: design::default_rate(alpha, d.d_nom, f0, a, period, d.p, self.sim.ts),
            lambda_b: design::break_free_rate(alpha, d.d_nom, f0, a, period),
            cap: design::rate_cap(d.p, self.sim.ts),
        };
        let spec = run.nominal_plant().text_model();
        let margins = ModelPlant::new(&spec)
            .map_err(|_| Unstable(f64::NAN))
            .and_then(|nominal| {
                let x = Design {
                    nominal: &nominal,
                    f: &run.design.f,
                    r_d: run.design.bias,
                    x0: &run.experiment.x0,
                };
                margins(&spec, &x)
            });
        Tuning {
            plant: run.case().to_string(),
            rate,
            margins,
            declared: self.declared_errors(&spec.params),
        }
    }

    /// The largest relative error of each parameter the file declares: `truth.scale ·
    /// truth.rel.*` (and `truth.abs.*` over the nominal value), and the ends of every
    /// `[[montecarlo.vary]]` of `truth.rel.*`.
    fn declared_errors(&self, params: &BTreeMap<String, f64>) -> BTreeMap<String, f64> {
        let mut out = BTreeMap::new();
        let mut note = |name: &str, e: f64| {
            let v = out.entry(name.to_string()).or_insert(0.0f64);
            *v = v.max(e.abs());
        };
        if let Some(t) = &self.truth {
            for (name, r) in &t.rel {
                note(name, t.scale * r);
            }
            for (name, a) in &t.abs {
                if let Some(p) = params.get(name).filter(|p| **p != 0.0) {
                    note(name, t.scale * a / p);
                }
            }
        }
        for v in self.montecarlo.iter().flat_map(|m| &m.vary) {
            let Some(name) = v.field.strip_prefix("truth.rel.") else {
                continue;
            };
            let (lo, hi) = match v.distribution {
                Distribution::Uniform([lo, hi]) => (lo, hi),
                Distribution::Normal(n) => (n.min, n.max),
            };
            note(name, lo.abs().max(hi.abs()));
        }
        out
    }
}

impl fmt::Display for Tuning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let r = &self.rate;
        writeln!(f, "Tuning (docs/tuning.md):")?;
        if r.auto {
            writeln!(
                f,
                "  adaptation rate lambda  {} (auto: the break-free rate pi |alpha| d_nom / (F0 a T) = {}, kept within [1, {}])",
                number(r.lambda),
                number(r.lambda_b),
                number(r.cap)
            )?;
        } else {
            writeln!(
                f,
                "  adaptation rate lambda  {} (design.lambda; the default would be {}: break-free rate {} within [1, {}])",
                number(r.lambda),
                number(r.default),
                number(r.lambda_b),
                number(r.cap)
            )?;
        }
        let margins = match &self.margins {
            Ok(m) => m,
            Err(e) => return writeln!(f, "  robustness margin       none: {e}"),
        };
        writeln!(
            f,
            "  robustness margin       the relative error of each parameter at which the nominal design's loop loses stability at x0, below / above its value:"
        )?;
        let mut advice = Vec::new();
        for m in margins {
            let below = m
                .below
                .map_or("none to -100 %".to_string(), |e| format!("-{}", pct(e)));
            let above = m
                .above
                .map_or("none to +100 %".to_string(), |e| format!("+{}", pct(e)));
            let declared = self.declared.get(&m.name).copied();
            let verdict = match (declared, m.margin()) {
                (Some(e), Some(mg)) if e >= mg => {
                    advice.push(format!(
                        "±{} on {} exceeds its margin of {}: use condition robust (docs/robust.md)",
                        pct(e),
                        m.name,
                        pct(mg)
                    ));
                    format!("  declared ±{}: EXCEEDS", pct(e))
                }
                (Some(e), _) => format!("  declared ±{}: within", pct(e)),
                (None, _) => String::new(),
            };
            writeln!(
                f,
                "    {:<10} = {:<12} {below} / {above}{verdict}",
                m.name,
                number(m.nominal),
            )?;
        }
        for a in advice {
            writeln!(f, "  advice: {a}")?;
        }
        Ok(())
    }
}

/// A relative error in per cent, to three significant digits.
fn pct(e: f64) -> String {
    format!("{} %", significant(100.0 * e, 3))
}

/// The JSON form of a [`Tuning`] (`analyze --json`, key `tuning`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TuningJson {
    /// The adaptation rate.
    pub rate: Rate,
    /// Each parameter's margin (absent when the nominal loop is not stable at `x₀`).
    pub margins: Option<Vec<MarginJson>>,
    /// The spectral abscissa of the nominal loop when it is not stable.
    pub unstable_abscissa: Option<f64>,
    /// The declared relative errors.
    pub declared: BTreeMap<String, f64>,
}

/// One parameter's margin in [`TuningJson`] (`null`: stable up to 100 %).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarginJson {
    /// The parameter.
    pub name: String,
    /// Its nominal value.
    pub nominal: f64,
    /// The relative error below it at which the loop loses stability.
    pub below: Option<f64>,
    /// The relative error above it.
    pub above: Option<f64>,
}

impl From<&Tuning> for TuningJson {
    fn from(t: &Tuning) -> Self {
        Self {
            rate: t.rate,
            margins: t.margins.as_ref().ok().map(|m| {
                m.iter()
                    .map(|m| MarginJson {
                        name: m.name.clone(),
                        nominal: m.nominal,
                        below: m.below,
                        above: m.above,
                    })
                    .collect()
            }),
            unstable_abscissa: t.margins.as_ref().err().map(|e| e.0),
            declared: t.declared.clone(),
        }
    }
}
