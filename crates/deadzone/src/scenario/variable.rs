//! Study variables: a numeric field of a [`Scenario`] named by its path in the file
//! (`deadzone.d_plus`, `plant.I`, `model.params.k`, `truth.rel.I`, `flex.F[0]`), resolved once
//! per study into a [`Variable`] that sets it in the typed scenario.
//!
//! A sweep or a Monte Carlo study sets its variables in a copy of the scenario for every run
//! and resolves that copy into its runs ([`Scenario::runs`]), where every field is validated
//! as for a file. A value is stored as the file would store it: a real as given, a whole
//! number (`sim.substeps`, `analysis.samples`) only when it is one.
//!
//! What a path reaches:
//! - every number of a table (`design.lambda`), including the optional ones (`robust.omega_o`,
//!   `flex.gamma`), which the variable then gives;
//! - an entry of a list the scenario has (`x0[1]`, `flex.F[0]`, `design.d_max[1]`);
//! - a parameter of the `[model]` (`model.params.k`), which the model must declare;
//! - a number of a sensor channel (`sensors.channel[0].counts`, `…noise_sd`, `…delay`), the
//!   noise seed `sensors.seed`, and the numbers of `[actuator]` and `[estimator]`;
//! - the model error `[truth]`: its size `truth.scale` and the offsets `truth.rel.<p>`,
//!   `truth.abs.<p>` of a parameter of the plant, added (as 0) where the file has none, and
//!   the table too.
//!
//! A table the file leaves out (`[robust]`, `[pid]`, `[model]`) is not created: its absence
//! means something of its own.

use super::error::{FieldPath, Reason, ScenarioError, Segment};
use super::schema::{Amplitude, Scenario};
use super::truth::TruthSpec;

/// A numeric field of a scenario, resolved from its path ([`Variable::resolve`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    path: FieldPath,
}

impl Variable {
    /// The field at `path` of `s`, or why there is none: the path names no field, a field
    /// that is not a number, or (for `[truth]`) a parameter the plant does not have.
    pub fn resolve(s: &Scenario, path: &str) -> Result<Self, ScenarioError> {
        let v = Self { path: path.into() };
        let mut probe = s.clone();
        v.set(&mut probe, 0.0)?;
        if v.is_truth() {
            probe.check_truth()?;
        }
        Ok(v)
    }

    /// The path, as written in the file.
    pub fn path(&self) -> &FieldPath {
        &self.path
    }

    /// Whether the variable is part of the model error `[truth]`.
    fn is_truth(&self) -> bool {
        self.path.table() == Some("truth")
    }

    /// Sets the field to `value` in `s`; a whole-number field refuses a value that is not
    /// one. The scenario is checked as a whole when it is resolved into runs.
    pub fn set(&self, s: &mut Scenario, value: f64) -> Result<(), ScenarioError> {
        let err = |reason| ScenarioError::Invalid {
            field: self.path.clone(),
            reason,
        };
        match slot(s, self.path.segments()).map_err(err)? {
            Slot::Real(r) => *r = value,
            Slot::Optional(r) => *r = Some(value),
            Slot::Whole(n) => *n = whole(value).map_err(err)? as usize,
            Slot::Seed(n) => *n = whole(value).map_err(err)?,
            Slot::List(_) => return Err(err(Reason::List)),
        }
        Ok(())
    }
}

/// `s` with each variable set to its value, in order.
pub fn with_values(
    s: &Scenario,
    variables: &[Variable],
    values: &[f64],
) -> Result<Scenario, ScenarioError> {
    let mut out = s.clone();
    for (v, x) in variables.iter().zip(values) {
        v.set(&mut out, *x)?;
    }
    Ok(out)
}

/// `value` as a whole number `0 ≤ n < 2⁵³` (where every whole number is exactly an `f64`).
fn whole(value: f64) -> Result<u64, Reason> {
    if value.fract() == 0.0 && (0.0..9.007_199_254_740_992e15).contains(&value) {
        Ok(value as u64)
    } else {
        Err(Reason::NotWhole(value))
    }
}

/// Where a path leads: a number of one of the file's types, or a list of reals.
enum Slot<'a> {
    Real(&'a mut f64),
    Optional(&'a mut Option<f64>),
    Whole(&'a mut usize),
    Seed(&'a mut u64),
    List(Option<&'a mut [f64]>),
}

/// The entry `name` of a table whose numeric fields are `fields`, or why there is none
/// (with the names there are).
fn pick<'a, const N: usize>(
    name: &str,
    fields: [(&'static str, Slot<'a>); N],
) -> Result<Slot<'a>, Reason> {
    match fields.iter().position(|(k, _)| *k == name) {
        Some(i) => Ok(fields.into_iter().nth(i).expect("found").1),
        None => Err(Reason::UnknownName {
            name: name.into(),
            what: "a number of this table",
            known_as: "its numbers",
            known: fields.iter().map(|(k, _)| k.to_string()).collect(),
        }),
    }
}

/// The entry `name` of a map of reals (`model.params`, `truth.rel`); with `adds`, a missing
/// entry is added as 0.
fn entry<'a>(
    map: &'a mut std::collections::BTreeMap<String, f64>,
    name: &str,
    adds: bool,
) -> Result<Slot<'a>, Reason> {
    if adds {
        return Ok(Slot::Real(map.entry(name.to_string()).or_insert(0.0)));
    }
    let known = map.keys().cloned().collect();
    map.get_mut(name)
        .map(Slot::Real)
        .ok_or(Reason::UnknownName {
            name: name.into(),
            what: "a parameter of the model",
            known_as: "its parameters",
            known,
        })
}

/// The slot at `path` in `s` (a table key, then a field, then an index into a list).
fn slot<'a>(s: &'a mut Scenario, path: &[Segment]) -> Result<Slot<'a>, Reason> {
    let keys: Vec<&str> = path
        .iter()
        .map_while(|seg| match seg {
            Segment::Key(k) => Some(k.as_str()),
            Segment::Index(_) => None,
        })
        .collect();
    let rest = &path[keys.len()..];
    let found = match keys.as_slice() {
        ["model", "params", name] => {
            let model = s.model.as_mut().ok_or(Reason::AbsentTable("model"))?;
            entry(&mut model.params, name, false)?
        }
        ["truth", "scale"] => Slot::Real(&mut s.truth.get_or_insert_with(TruthSpec::default).scale),
        ["truth", part @ ("rel" | "abs"), name] => {
            let truth = s.truth.get_or_insert_with(TruthSpec::default);
            let map = if *part == "rel" {
                &mut truth.rel
            } else {
                &mut truth.abs
            };
            entry(map, name, true)?
        }
        ["sensors", "channel"] => return channel_field(s, rest),
        [table, name] => table_field(s, table, name)?,
        [name] => top_field(s, name)?,
        _ => return Err(Reason::NotANumber),
    };
    match (found, rest) {
        (leaf, []) => Ok(leaf),
        (Slot::List(Some(list)), [Segment::Index(i)]) => {
            let len = list.len();
            list.get_mut(*i)
                .map(Slot::Real)
                .ok_or(Reason::Index { index: *i, len })
        }
        (Slot::List(None), [Segment::Index(_)]) => Err(Reason::AbsentList),
        _ => Err(Reason::NotANumber),
    }
}

/// A number of a channel of `[sensors]`: `rest` is `[i].field`.
fn channel_field<'a>(s: &'a mut Scenario, rest: &[Segment]) -> Result<Slot<'a>, Reason> {
    let [Segment::Index(i), Segment::Key(name)] = rest else {
        return Err(Reason::NotANumber);
    };
    let channels = &mut s
        .sensors
        .as_mut()
        .ok_or(Reason::AbsentTable("sensors"))?
        .channels;
    let len = channels.len();
    let c = channels
        .get_mut(*i)
        .ok_or(Reason::Index { index: *i, len })?;
    use Slot::{Optional, Real};
    pick(
        name,
        [
            ("quantum", Optional(&mut c.quantum)),
            ("counts", Optional(&mut c.counts)),
            ("noise_sd", Real(&mut c.noise_sd)),
            ("bias", Real(&mut c.bias)),
            ("delay", Real(&mut c.delay)),
        ],
    )
}

/// The numbers of the top level of the file.
fn top_field<'a>(s: &'a mut Scenario, name: &str) -> Result<Slot<'a>, Reason> {
    pick(
        name,
        [
            ("horizon", Slot::Real(&mut s.horizon)),
            ("x0", Slot::List(s.x0.as_deref_mut())),
            ("dhat0", Slot::List(Some(&mut s.dhat0[..]))),
        ],
    )
}

/// The numbers of the table `table`.
fn table_field<'a>(s: &'a mut Scenario, table: &str, name: &str) -> Result<Slot<'a>, Reason> {
    use Slot::{List, Optional, Real, Whole};
    let opt2 = |a: &'a mut Option<[f64; 2]>| List(a.as_mut().map(|a| &mut a[..]));
    match table {
        "plant" => {
            let p = &mut s.plant;
            pick(
                name,
                [
                    ("M", Real(&mut p.m)),
                    ("g", Real(&mut p.g)),
                    ("L", Real(&mut p.l)),
                    ("I", Real(&mut p.i)),
                    ("J", Real(&mut p.j)),
                    ("ke", Real(&mut p.ke)),
                    ("b", Real(&mut p.b)),
                ],
            )
        }
        "deadzone" => pick(
            name,
            [
                ("d_plus", Real(&mut s.deadzone.d_plus)),
                ("d_minus", Real(&mut s.deadzone.d_minus)),
            ],
        ),
        "reference" => {
            let r = &mut s.reference;
            // The amplitude the file gives, `a` or `amp`: the other is not a field to set.
            let (amplitude, value) = match &mut r.amplitude {
                Amplitude::OfOutput(a) => ("a", a),
                Amplitude::OfInput(amp) => ("amp", amp),
            };
            pick(
                name,
                [
                    ("period", Real(&mut r.period)),
                    (amplitude, Real(value)),
                    ("offset", Real(&mut r.offset)),
                ],
            )
        }
        "sim" => {
            let m = &mut s.sim;
            pick(
                name,
                [
                    ("ts", Real(&mut m.ts)),
                    ("substeps", Whole(&mut m.substeps)),
                    ("state_bound", Real(&mut m.state_bound)),
                    ("csv_every", Whole(&mut m.csv_every)),
                ],
            )
        }
        "design" => {
            let d = &mut s.design;
            pick(
                name,
                [
                    ("p", Real(&mut d.p)),
                    ("lambda", Optional(&mut d.lambda)),
                    ("kappa", Real(&mut d.kappa)),
                    ("d_nom", Real(&mut d.d_nom)),
                    ("q", Real(&mut d.q)),
                    ("d_max", opt2(&mut d.d_max)),
                    ("alpha_min", Real(&mut d.alpha_min)),
                    ("alpha_ratio_min", Real(&mut d.alpha_ratio_min)),
                ],
            )
        }
        "flex" | "flexdamp" | "tuning" => {
            let o = match table {
                "flex" => &mut s.flex,
                "flexdamp" => &mut s.flexdamp,
                _ => &mut s.tuning,
            };
            pick(
                name,
                [
                    ("F", List(o.f.as_deref_mut())),
                    ("Pb", List(o.pb.as_deref_mut())),
                    ("gamma", Optional(&mut o.gamma)),
                    ("k_e", Optional(&mut o.k_e)),
                    ("zm0", List(o.zm0.as_deref_mut())),
                ],
            )
        }
        "analysis" => {
            let a = &mut s.analysis;
            pick(
                name,
                [
                    ("lo", List(a.lo.as_deref_mut())),
                    ("hi", List(a.hi.as_deref_mut())),
                    ("samples", Whole(&mut a.samples)),
                    ("rel_tol", Real(&mut a.rel_tol)),
                    ("singular_ratio", Real(&mut a.singular_ratio)),
                    ("equilibrium", List(a.equilibrium.as_deref_mut())),
                ],
            )
        }
        "compensator" => {
            let c = &mut s.compensator;
            pick(
                name,
                [
                    ("epsilon", Real(&mut c.epsilon)),
                    ("nominal", opt2(&mut c.nominal)),
                ],
            )
        }
        "robust" => {
            let r = s.robust.as_mut().ok_or(Reason::AbsentTable("robust"))?;
            pick(
                name,
                [
                    ("omega_o", Optional(&mut r.omega_o)),
                    ("k_i", Real(&mut r.k_i)),
                    ("d_max", opt2(&mut r.d_max)),
                    ("margin", Optional(&mut r.margin)),
                    ("prior", Real(&mut r.prior)),
                    ("prior_d", Real(&mut r.prior_d)),
                ],
            )
        }
        "pid" => {
            let p = s.pid.as_mut().ok_or(Reason::AbsentTable("pid"))?;
            pick(name, [("p", Optional(&mut p.p))])
        }
        "output" => pick(name, [("csv_rows", Whole(&mut s.output.csv_rows))]),
        "sensors" => {
            let sensors = s.sensors.as_mut().ok_or(Reason::AbsentTable("sensors"))?;
            pick(name, [("seed", Slot::Seed(&mut sensors.seed))])
        }
        "actuator" => {
            let a = &mut s.actuator;
            pick(
                name,
                [
                    ("v_max", Optional(&mut a.v_max)),
                    ("delay", Real(&mut a.delay)),
                ],
            )
        }
        "estimator" => {
            let e = &mut s.estimator;
            pick(
                name,
                [
                    ("omega_f", Real(&mut e.omega_f)),
                    ("input_sd", Optional(&mut e.input_sd)),
                    ("disturbance_sd", Optional(&mut e.disturbance_sd)),
                    ("param_rel", Optional(&mut e.param_rel)),
                    ("epsilon", Optional(&mut e.epsilon)),
                    ("bounds", List(e.bounds.as_deref_mut())),
                ],
            )
        }
        "montecarlo" => {
            let m = s
                .montecarlo
                .as_mut()
                .ok_or(Reason::AbsentTable("montecarlo"))?;
            pick(
                name,
                [
                    ("runs", Whole(&mut m.runs)),
                    ("seed", Slot::Seed(&mut m.seed)),
                    ("converged_within", Real(&mut m.converged_within)),
                    ("keep_worst", Whole(&mut m.keep_worst)),
                ],
            )
        }
        _ => Err(Reason::UnknownName {
            name: table.into(),
            what: "a table with numbers",
            known_as: "the tables",
            known: TABLES.iter().map(|t| t.to_string()).collect(),
        }),
    }
}

/// The tables with numbers a study can vary.
const TABLES: [&str; 16] = [
    "plant",
    "deadzone",
    "reference",
    "sim",
    "design",
    "flex",
    "flexdamp",
    "tuning",
    "analysis",
    "compensator",
    "robust",
    "pid",
    "output",
    "montecarlo",
    "model",
    "truth",
];

#[cfg(test)]
mod tests {
    use super::*;

    fn set(s: &Scenario, path: &str, value: f64) -> Result<Scenario, ScenarioError> {
        let v = Variable::resolve(s, path)?;
        with_values(s, &[v], &[value])
    }

    /// Each kind of path reaches its field, and only it.
    #[test]
    fn every_kind_of_path_reaches_its_field() {
        let s = Scenario::main();
        assert_eq!(
            set(&s, "deadzone.d_plus", 0.3).unwrap().deadzone.d_plus,
            0.3
        );
        let t = set(&s, "deadzone.d_minus", 0.3).unwrap();
        assert_eq!((t.deadzone.d_plus, t.deadzone.d_minus), (0.2, 0.3));
        assert_eq!(set(&s, "plant.I", 2.0).unwrap().plant.i, 2.0);
        assert_eq!(set(&s, "plant.ke", 9.0).unwrap().plant.ke, 9.0);
        assert_eq!(set(&s, "horizon", 9.0).unwrap().horizon, 9.0);
        assert_eq!(set(&s, "dhat0[1]", 0.1).unwrap().dhat0, [0.0, 0.1]);
        assert_eq!(
            set(&s, "reference.a", 0.5).unwrap().reference.amplitude,
            Amplitude::OfOutput(0.5)
        );
        assert_eq!(set(&s, "flex.gamma", 7.0).unwrap().flex.gamma, Some(7.0));
        assert_eq!(set(&s, "flexdamp.gamma", 7.0).unwrap().flex.gamma, None);
        let mut with_x0 = s.clone();
        with_x0.x0 = Some(vec![0.0; 4]);
        assert_eq!(
            set(&with_x0, "x0[2]", 0.5).unwrap().x0,
            Some(vec![0.0, 0.0, 0.5, 0.0])
        );
        assert_eq!(set(&s, "output.csv_rows", 5.0).unwrap().output.csv_rows, 5);
    }

    /// A whole-number field takes whole numbers only.
    #[test]
    fn whole_fields_take_whole_numbers() {
        let s = Scenario::main();
        assert_eq!(set(&s, "sim.substeps", 2.0).unwrap().sim.substeps, 2);
        for bad in [2.5, -1.0, f64::NAN, 1e300] {
            let e = set(&s, "sim.substeps", bad).unwrap_err().to_string();
            assert!(
                e.starts_with("sim.substeps: ") && e.contains("whole"),
                "{e}"
            );
        }
    }

    /// A path that names no number is refused with the field and the names there are.
    #[test]
    fn unknown_fields_are_named_with_the_known_ones() {
        let s = Scenario::main();
        let e = Variable::resolve(&s, "deadzone.width")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "deadzone.width: \"width\" is not a number of this table; its numbers are d_plus, d_minus"
        );
        let e = Variable::resolve(&s, "plant.nope").unwrap_err().to_string();
        assert!(e.contains("plant.nope") && e.contains("ke"), "{e}");
        for bad in [
            "name",
            "nope.x",
            "sim",
            "dhat0",
            "dhat0[2]",
            "x0[0]",
            "robust.k_i",
            "reference.amp",
        ] {
            assert!(Variable::resolve(&s, bad).is_err(), "{bad}");
        }
        let e = Variable::resolve(&s, "dhat0[2]").unwrap_err().to_string();
        assert!(e.contains("2 entries"), "{e}");
    }

    /// An offset of the truth is added where the file has none (the table too, with the
    /// default size 1), and names a parameter of the plant.
    #[test]
    fn truth_offsets_are_added() {
        let s = Scenario::main();
        let t = set(&s, "truth.rel.I", 0.05).unwrap();
        let truth = t.truth.as_ref().unwrap();
        assert_eq!((truth.scale, truth.rel["I"]), (1.0, 0.05));
        let t = set(&t, "truth.scale", 2.0).unwrap();
        assert_eq!(t.truth.as_ref().unwrap().scale, 2.0);
        let t = set(&t, "truth.abs.b", 0.01).unwrap();
        assert_eq!(t.truth.as_ref().unwrap().abs["b"], 0.01);
        assert!(Variable::resolve(&s, "truth.other.I").is_err());
        assert!(Variable::resolve(&s, "truth.rel.nope").is_err());
    }

    /// Several variables set at once give the scenario of setting them one at a time.
    #[test]
    fn values_set_at_once_are_values_set_one_by_one() {
        let s = Scenario::main();
        let values = [
            ("deadzone.d_plus", 0.123456789),
            ("deadzone.d_minus", 0.3),
            ("plant.I", 1.5003),
            ("plant.J", 0.19981),
            ("truth.rel.I", -0.01),
        ];
        let mut one_by_one = s.clone();
        for (f, x) in values {
            one_by_one = set(&one_by_one, f, x).unwrap();
        }
        let vars: Vec<Variable> = values
            .iter()
            .map(|(f, _)| Variable::resolve(&s, f).unwrap())
            .collect();
        let xs: Vec<f64> = values.iter().map(|(_, x)| *x).collect();
        assert_eq!(with_values(&s, &vars, &xs).unwrap(), one_by_one);
    }

    /// The high-gain observer's `ε` is a variable (given by it when the file has none), and
    /// an entry of its bounds when the file gives them.
    #[test]
    fn the_high_gain_observers_numbers_are_variables() {
        let s = Scenario::main();
        assert_eq!(
            set(&s, "estimator.epsilon", 0.02)
                .unwrap()
                .estimator
                .epsilon,
            Some(0.02)
        );
        assert!(Variable::resolve(&s, "estimator.bounds[0]").is_err());
        let mut with = s.clone();
        with.estimator.bounds = Some(vec![1.0; 4]);
        let t = set(&with, "estimator.bounds[2]", 30.0).unwrap();
        assert_eq!(t.estimator.bounds, Some(vec![1.0, 1.0, 30.0, 1.0]));
    }

    /// On a text plant (not the arm): a model parameter and its model error are variables,
    /// the scenario resolves into runs with the value set, and an undeclared parameter is
    /// named with those the model has.
    #[cfg(feature = "scenario-files")]
    #[test]
    fn a_text_plants_parameters_are_variables() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/dc_motor.toml");
        let s = Scenario::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap();
        let t = set(&s, "model.params.R", 2.5).unwrap();
        assert_eq!(t.model.as_ref().unwrap().params["R"], 2.5);
        let runs = t.runs().unwrap();
        let crate::scenario::PlantSpec::Model(m) = &runs[0].plant else {
            panic!("a text plant");
        };
        assert_eq!(m.params["R"], 2.5);
        let t = set(&s, "truth.rel.J", 0.1).unwrap();
        assert_eq!(t.truth.as_ref().unwrap().rel["J"], 0.1);
        let e = Variable::resolve(&s, "model.params.Q")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("model.params.Q: \"Q\" is not a parameter") && e.contains("R"),
            "{e}"
        );
        assert!(Variable::resolve(&s, "truth.rel.Q").is_err());
    }
}
