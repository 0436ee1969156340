//! `[truth]`: model error as a study input. The true plant's parameters differ from the
//! nominal ones the controller is designed for (its gains, its linearizing law `T̂(x)`, `α̂`,
//! `β̂`, its compensator), by offsets of one common size:
//!
//! ```toml
//! [truth]
//! scale = 1.0        # the size of the model error: multiplies every offset below
//! [truth.rel]        # relative: true p = p · (1 + scale · rel.p)
//! I = 0.05           #   the true link inertia is 5 % above the nominal plant.I
//! ke = -0.03
//! [truth.abs]        # absolute, in the parameter's unit: true p = p + scale · abs.p
//! b = 0.01
//! ```
//!
//! The parameters are those of `[plant]` for the built-in arm (`M g L I J ke b`) and those of
//! `[model.params]` for a text plant. `scale = 0` (or no `[truth]`) is the nominal plant: the
//! run is then bit for bit the run without the table. A sweep over `truth.scale` is one axis
//! over the size of the model error; a Monte Carlo study draws `truth.rel.I`, … (the
//! offsets) while the controller keeps the nominal plant.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::error::invalid;
use super::validate::{finite, non_negative};
use super::{FieldPath, Reason, ScenarioError};
use crate::format::number;
use crate::plant::ArmParams;

/// The true plant as offsets from the nominal one (`[truth]`, see the module).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TruthSpec {
    /// The size `s ≥ 0` of the model error: multiplies every offset (`0`: the nominal plant).
    pub scale: f64,
    /// Relative offsets `r_p`: the true `p` is `p · (1 + s · r_p)` (dimensionless).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub rel: BTreeMap<String, f64>,
    /// Absolute offsets `a_p`: the true `p` is `p + s · a_p` (in the unit of `p`).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub abs: BTreeMap<String, f64>,
}

impl Default for TruthSpec {
    fn default() -> Self {
        Self {
            scale: 1.0,
            rel: BTreeMap::new(),
            abs: BTreeMap::new(),
        }
    }
}

/// The names of the arm's parameters, as in `[plant]`.
pub const ARM_PARAMETERS: [&str; 7] = ["M", "g", "L", "I", "J", "ke", "b"];

fn arm_param<'a>(p: &'a mut ArmParams, name: &str) -> Option<&'a mut f64> {
    Some(match name {
        "M" => &mut p.m,
        "g" => &mut p.g,
        "L" => &mut p.l,
        "I" => &mut p.i,
        "J" => &mut p.j,
        "ke" => &mut p.ke,
        "b" => &mut p.b,
        _ => return None,
    })
}

/// Which offset a parameter has.
#[derive(Debug, Clone, Copy)]
enum Offset {
    Rel(f64),
    Abs(f64),
}

impl TruthSpec {
    /// Whether the truth equals the nominal plant whatever the nominal values are: size 0, or
    /// every offset 0.
    pub fn is_nominal(&self) -> bool {
        self.scale == 0.0
            || self
                .rel
                .values()
                .chain(self.abs.values())
                .all(|v| *v == 0.0)
    }

    /// The offsets by parameter, with the field that gives each, checked: `scale` finite and
    /// `≥ 0`, each offset finite, each name one of `known`, none both relative and absolute.
    fn offsets(
        &self,
        known: &[&str],
        what: &'static str,
    ) -> Result<Vec<(FieldPath, String, Offset)>, ScenarioError> {
        non_negative("truth.scale", self.scale)?;
        let mut out = Vec::new();
        for (table, map) in [("rel", &self.rel), ("abs", &self.abs)] {
            for (name, v) in map {
                let field = FieldPath::new("truth").key(table).key(name);
                if !known.contains(&name.as_str()) {
                    return Err(invalid(
                        field,
                        Reason::UnknownName {
                            name: name.clone(),
                            what,
                            known_as: "its parameters",
                            known: known.iter().map(|k| k.to_string()).collect(),
                        },
                    ));
                }
                finite(field.clone(), *v)?;
                if table == "abs" && self.rel.contains_key(name) {
                    return Err(invalid(
                        field,
                        format!(
                            "{name} has a relative offset too (truth.rel.{name}); give one of them"
                        ),
                    ));
                }
                let o = if table == "rel" {
                    Offset::Rel(*v)
                } else {
                    Offset::Abs(*v)
                };
                out.push((field, name.clone(), o));
            }
        }
        Ok(out)
    }

    /// `p · (1 + s·r)` or `p + s·a`, and the formula in words for a message.
    fn apply(&self, nominal: f64, o: Offset) -> (f64, String) {
        let s = self.scale;
        match o {
            Offset::Rel(r) => (
                nominal * (1.0 + s * r),
                format!("{} * (1 + {} * {})", number(nominal), number(s), number(r)),
            ),
            Offset::Abs(a) => (
                nominal + s * a,
                format!("{} + {} * {}", number(nominal), number(s), number(a)),
            ),
        }
    }

    /// The true arm of the nominal `params` (with the damping of its case). A true plant that
    /// is not physical (`M, L, I, J, ke > 0`, `g, b ≥ 0`) is an error naming the offset.
    pub fn arm(&self, params: &ArmParams) -> Result<ArmParams, ScenarioError> {
        let mut p = *params;
        for (field, name, o) in self.offsets(&ARM_PARAMETERS, "a parameter of the arm")? {
            let slot = arm_param(&mut p, &name).expect("a known name");
            let (v, how) = self.apply(*slot, o);
            *slot = v;
            if let Err(crate::plant::PlantError::Parameter { reason, .. }) =
                crate::plant::FlexArm::new(p)
            {
                return Err(invalid(
                    field,
                    format!(
                        "the true plant.{name} = {how} = {} {reason}: not a physical arm",
                        number(v)
                    ),
                ));
            }
        }
        Ok(p)
    }

    /// The true parameters of a text plant with nominal `params`. A true value must be finite
    /// and keep the sign of its nominal value (a mass, a resistance or a gain that changes sign
    /// is another plant, not an error of the model).
    pub fn params(
        &self,
        params: &BTreeMap<String, f64>,
    ) -> Result<BTreeMap<String, f64>, ScenarioError> {
        let known: Vec<&str> = params.keys().map(String::as_str).collect();
        let mut p = params.clone();
        for (field, name, o) in self.offsets(&known, "a parameter of the model (model.params)")? {
            let nominal = params[&name];
            let (v, how) = self.apply(nominal, o);
            let same_sign = nominal == 0.0 || v.signum() == nominal.signum() && v != 0.0;
            if !(v.is_finite() && same_sign) {
                return Err(invalid(
                    field,
                    format!(
                        "the true model.params.{name} = {how} = {} must be finite and of the sign of the nominal {}",
                        number(v),
                        number(nominal)
                    ),
                ));
            }
            p.insert(name, v);
        }
        Ok(p)
    }
}

impl super::Scenario {
    /// Checks the names and values of `[truth]` against the scenario's nominal plant (the
    /// arm's `[plant]` or the `[model.params]`); no table is no error.
    pub fn check_truth(&self) -> Result<(), ScenarioError> {
        match (&self.truth, &self.model) {
            (None, _) => Ok(()),
            (Some(t), None) => t.arm(&self.plant).map(drop),
            (Some(t), Some(m)) => t.params(&m.params).map(drop),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truth(scale: f64, rel: &[(&str, f64)], abs: &[(&str, f64)]) -> TruthSpec {
        let map = |v: &[(&str, f64)]| v.iter().map(|(k, x)| (k.to_string(), *x)).collect();
        TruthSpec {
            scale,
            rel: map(rel),
            abs: map(abs),
        }
    }

    /// `p (1 + s r)` and `p + s a`: a sign flip of either term, or a scale that is not
    /// applied, changes these numbers.
    #[test]
    fn offsets_relative_and_absolute_times_the_scale() {
        let nominal = ArmParams::paper(0.07);
        let t = truth(2.0, &[("I", 0.05), ("ke", -0.1)], &[("b", 0.01)]);
        let p = t.arm(&nominal).unwrap();
        assert_eq!(p.i, 1.5 * (1.0 + 2.0 * 0.05));
        assert_eq!(p.ke, 10.0 * (1.0 - 2.0 * 0.1));
        assert_eq!(p.b, 0.07 + 2.0 * 0.01);
        assert_eq!((p.m, p.g, p.l, p.j), (1.0, 9.8, 1.0, 0.2));
        assert!((p.i - 1.65).abs() < 1e-12 && (p.ke - 8.0).abs() < 1e-12);
        assert!(!t.is_nominal());
        let zero = truth(0.0, &[("I", 0.05)], &[("b", 0.01)]);
        assert!(zero.is_nominal());
        assert_eq!(zero.arm(&nominal).unwrap(), nominal);
        let params: BTreeMap<String, f64> =
            [("R".to_string(), 2.0), ("k".to_string(), -0.5)].into();
        let q = truth(0.5, &[("R", 0.1)], &[("k", 0.2)])
            .params(&params)
            .unwrap();
        assert_eq!(q["R"], 2.0 * (1.0 + 0.5 * 0.1));
        assert_eq!(q["k"], -0.5 + 0.5 * 0.2);
    }

    /// Every bad field is named, with the value and the reason.
    #[test]
    fn bad_fields_are_named() {
        let nominal = ArmParams::paper(0.07);
        let msg = |t: TruthSpec| t.arm(&nominal).unwrap_err().to_string();
        let e = msg(truth(1.0, &[("Q", 0.1)], &[]));
        assert!(
            e.contains("truth.rel.Q") && e.contains("M, g, L, I, J, ke, b"),
            "{e}"
        );
        let e = msg(truth(1.0, &[("I", -1.2)], &[]));
        assert!(
            e.contains("truth.rel.I") && e.contains("-0.3") && e.contains("> 0"),
            "{e}"
        );
        let e = msg(truth(1.0, &[], &[("b", -0.1)]));
        assert!(e.contains("truth.abs.b") && e.contains(">= 0"), "{e}");
        let e = msg(truth(-1.0, &[("I", 0.1)], &[]));
        assert!(e.contains("truth.scale") && e.contains("-1"), "{e}");
        let e = msg(truth(1.0, &[("I", f64::NAN)], &[]));
        assert!(e.contains("truth.rel.I") && e.contains("finite"), "{e}");
        let e = msg(truth(1.0, &[("I", 0.1)], &[("I", 0.1)]));
        assert!(
            e.contains("truth.abs.I") && e.contains("truth.rel.I"),
            "{e}"
        );
        let params: BTreeMap<String, f64> = [("R".to_string(), 2.0)].into();
        let e = truth(1.0, &[("R", -1.0)], &[])
            .params(&params)
            .unwrap_err()
            .to_string();
        assert!(e.contains("truth.rel.R") && e.contains("sign"), "{e}");
        let e = truth(1.0, &[("L", 0.1)], &[])
            .params(&params)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("truth.rel.L") && e.contains("model.params") && e.contains("R"),
            "{e}"
        );
    }
}
