//! A square plant written as text ([`TextSquarePlant`]): `g` as `m` columns and `h` as `m`
//! outputs in a [`ModelSpec`], checked (the shapes, the names and units of every input and
//! output) and compiled by the single-input compiler, [`ModelPlant`], once per column
//! (`f`, `g_j`, `h_1`, and the zero-dynamics coordinates `η`) and once per further output
//! (`f`, `g_1`, `h_i`): no compiler of its own.

use crate::expr::{excerpt, trace, Nonsmooth, Program, Sym};
use crate::plant::model::is_identifier;
use crate::plant::model::{InputField, OutputMap, MAX_STATES};
use crate::plant::{
    ControlAffine, InternalCoordinates, ModelError, ModelPlant, ModelSpec, UnitsSpec,
};
use crate::scalar::Scalar;
use crate::signals::{Signal, RESERVED_COLUMNS};

use super::plant::{SquarePlant, MAX_INPUTS};

/// A square text plant, compiled: `ẋ = f(x) + Σ_j g_j(x) u_j`, `y_i = h_i(x)`.
#[derive(Debug, Clone, PartialEq)]
pub struct TextSquarePlant {
    name: String,
    /// Column `j`: the single-input plant `(f, g_j, h_1)` (the first also holds `η`).
    columns: Vec<ModelPlant>,
    /// Output `i ≥ 1`: the single-input plant `(f, g_1, h_i)`.
    outputs: Vec<ModelPlant>,
    states: Vec<Signal>,
    input_signals: Vec<Signal>,
    output_signals: Vec<Signal>,
    /// `f, g_1 … g_m` traced into one program (their common terms once), native code where
    /// it can be made: what every RK4 stage evaluates ([`SquarePlant::dynamics`]). `None`
    /// where the plant cannot be traced.
    fields: Option<Program>,
}

fn err(field: impl Into<String>, reason: impl Into<String>) -> ModelError {
    ModelError {
        field: field.into(),
        reason: reason.into(),
        source: None,
    }
}

/// The error of the single-input plant `(f, g_j, h_i)` with its fields named as the square
/// plant's file writes them: `model.g[k]` is `model.g[j][k]`, `model.h` is `model.h[i]`.
fn renamed(e: ModelError, i: usize, j: usize) -> ModelError {
    let field = if let Some(rest) = e.field.strip_prefix("model.g") {
        format!("model.g[{j}]{rest}")
    } else if e.field == "model.h" {
        format!("model.h[{i}]")
    } else {
        e.field
    };
    ModelError { field, ..e }
}

impl TextSquarePlant {
    /// Checks and compiles a square plant: `g` a list of `m` columns (`1 ≤ m ≤`
    /// [`MAX_INPUTS`]) of `n` expressions each, `h` a list of `m` outputs, the names
    /// `inputs` and `outputs` (`m` each, default `u1 …`, `y1 …`) and their units.
    pub fn new(spec: &ModelSpec) -> Result<Self, ModelError> {
        let n = spec.f.len();
        let columns = match &spec.g {
            InputField::Columns(c) => c,
            InputField::One(_) => {
                return Err(err(
                    "model.g",
                    "is one list of expressions (a single input); a plant of several inputs \
                     writes g as a list of columns, one per input, each a list of n expressions",
                ))
            }
        };
        let m = columns.len();
        if m == 0 || m > MAX_INPUTS {
            return Err(err(
                "model.g",
                format!("needs 1 to {MAX_INPUTS} columns (one per input), got {m}"),
            ));
        }
        for (j, c) in columns.iter().enumerate() {
            if c.len() != n {
                return Err(err(
                    format!("model.g[{j}]"),
                    format!(
                        "has {} entries, expected {n} (one per state, as f)",
                        c.len()
                    ),
                ));
            }
        }
        let outputs = match &spec.h {
            OutputMap::Many(h) if h.len() == m => h,
            OutputMap::Many(h) => {
                return Err(err(
                    "model.h",
                    format!(
                        "has {} outputs but g has {m} columns: a square plant has as many \
                         outputs as inputs",
                        h.len()
                    ),
                ))
            }
            OutputMap::One(_) => {
                return Err(err(
                    "model.h",
                    format!(
                        "has 1 output but g has {m} columns: write h as a list of {m} \
                         expressions (a square plant has as many outputs as inputs)"
                    ),
                ))
            }
        };
        for (field, given) in [
            ("model.input", spec.input.is_some()),
            ("model.output", spec.output.is_some()),
            ("model.units.input", spec.units.input.is_some()),
            ("model.units.output", spec.units.output.is_some()),
        ] {
            if given {
                return Err(err(
                    field,
                    "is for a single-input plant; a plant of several names them in \
                     model.inputs and model.outputs (units in model.units.inputs, outputs)",
                ));
            }
        }
        let one = |g: &[String], h: &str, eta: &[String]| ModelSpec {
            g: InputField::One(g.to_vec()),
            h: OutputMap::One(h.into()),
            eta: eta.to_vec(),
            inputs: None,
            outputs: None,
            units: UnitsSpec {
                states: spec.units.states.clone(),
                time: spec.units.time.clone(),
                ..UnitsSpec::default()
            },
            ..spec.clone()
        };
        let mut plants = Vec::with_capacity(m);
        for (j, g) in columns.iter().enumerate() {
            let eta = if j == 0 { &spec.eta[..] } else { &[] };
            plants.push(ModelPlant::new(&one(g, &outputs[0], eta)).map_err(|e| renamed(e, 0, j))?);
        }
        let mut rows = Vec::with_capacity(m.saturating_sub(1));
        for (i, h) in outputs.iter().enumerate().skip(1) {
            rows.push(ModelPlant::new(&one(&columns[0], h, &[])).map_err(|e| renamed(e, i, 0))?);
        }
        let states = plants[0].signals().states.clone();
        let names = |field: &str, given: &Option<Vec<String>>, prefix: &str| {
            names(field, given, prefix, m, &plants[0])
        };
        let inputs = names("model.inputs", &spec.inputs, "u")?;
        let output_names = names("model.outputs", &spec.outputs, "y")?;
        if let Some((k, s)) = inputs
            .iter()
            .enumerate()
            .find(|(_, s)| output_names.contains(s))
        {
            return Err(err(
                format!("model.inputs[{k}]"),
                format!("{s:?} is also the name of an output"),
            ));
        }
        let units = |field: &str, given: &[String]| -> Result<Vec<Option<String>>, ModelError> {
            match given.len() {
                0 => Ok(vec![None; m]),
                k if k == m => Ok(given.iter().cloned().map(Some).collect()),
                k => Err(err(
                    field,
                    format!("needs one unit per input and output ({m}), got {k}"),
                )),
            }
        };
        let signal = |names: Vec<String>, units: Vec<Option<String>>| {
            names
                .iter()
                .zip(&units)
                .map(|(n, u)| Signal::new(n, u.as_deref()))
                .collect()
        };
        let mut plant = Self {
            name: spec.name.clone(),
            input_signals: signal(inputs, units("model.units.inputs", &spec.units.inputs)?),
            output_signals: signal(
                output_names,
                units("model.units.outputs", &spec.units.outputs)?,
            ),
            columns: plants,
            outputs: rows,
            states,
            fields: None,
        };
        plant.fields = trace(|x: &[Sym; MAX_STATES]| {
            let mut out = plant.f(x).to_vec();
            for j in 0..plant.columns.len() {
                out.extend(plant.g(x, j));
            }
            out
        })
        .map(|mut p| {
            p.make_native();
            p
        });
        Ok(plant)
    }

    /// The model's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The states, with their units.
    pub fn states(&self) -> &[Signal] {
        &self.states
    }

    /// The inputs `u_1 … u_m`, with their units.
    pub fn inputs(&self) -> &[Signal] {
        &self.input_signals
    }

    /// The outputs `y_1 … y_m`, with their units.
    pub fn outputs(&self) -> &[Signal] {
        &self.output_signals
    }

    /// The number of zero-dynamics coordinates `η` given.
    pub fn eta_count(&self) -> usize {
        self.columns[0].eta_count()
    }

    /// `x` (at most `n` entries) in the array of [`MAX_STATES`] the plant is evaluated in.
    pub fn state(&self, x: &[f64]) -> [f64; MAX_STATES] {
        self.columns[0].state(x)
    }

    /// Checks that every expression is differentiable at `x`; names the first that is not.
    pub fn check_smooth(&self, x: &[f64]) -> Result<(), (String, Nonsmooth)> {
        for (j, p) in self.columns.iter().enumerate() {
            p.check_smooth(x)
                .map_err(|(field, ns)| (renamed(err(field, ""), 0, j).field, ns))?;
        }
        for (i, p) in self.outputs.iter().enumerate() {
            p.check_smooth(x)
                .map_err(|(field, ns)| (renamed(err(field, ""), i + 1, 0).field, ns))?;
        }
        Ok(())
    }
}

/// The `m` names of `field` (`model.inputs`, `model.outputs`): given, or `prefix1 …`;
/// each a name, none twice, none a state's or another column's of the run's files.
fn names(
    field: &str,
    given: &Option<Vec<String>>,
    prefix: &str,
    m: usize,
    plant: &ModelPlant,
) -> Result<Vec<String>, ModelError> {
    let list = match given {
        Some(v) if v.len() != m => {
            return Err(err(
                field,
                format!("needs {m} names (one per column of g), got {}", v.len()),
            ))
        }
        Some(v) => v.clone(),
        None => (1..=m).map(|k| format!("{prefix}{k}")).collect(),
    };
    for (k, s) in list.iter().enumerate() {
        let at = format!("{field}[{k}]");
        if !is_identifier(s) {
            return Err(err(at, format!("{} is not a name", excerpt(s, 1))));
        }
        if list[..k].contains(s) {
            return Err(err(at, format!("{s:?} is named twice")));
        }
        if plant.states().contains(s) {
            return Err(err(
                at,
                format!("{s:?} is the name of a state; inputs and outputs need names of their own"),
            ));
        }
        if RESERVED_COLUMNS.contains(&s.as_str()) {
            return Err(err(
                at,
                format!(
                    "{s:?} names another signal of a run (t, zm1, w, v, dhat_plus, dhat_minus)"
                ),
            ));
        }
    }
    Ok(list)
}

impl SquarePlant<MAX_STATES, MAX_INPUTS> for TextSquarePlant {
    #[inline]
    fn f<D: Scalar>(&self, x: &[D; MAX_STATES]) -> [D; MAX_STATES] {
        ControlAffine::f(&self.columns[0], x)
    }

    /// `g_j(x)`; 0 for `j ≥ m`.
    #[inline]
    fn g<D: Scalar>(&self, x: &[D; MAX_STATES], j: usize) -> [D; MAX_STATES] {
        self.columns
            .get(j)
            .map_or([D::from(0.0); MAX_STATES], |p| ControlAffine::g(p, x))
    }

    /// `h_i(x)`; 0 for `i ≥ m`.
    #[inline]
    fn h<D: Scalar>(&self, x: &[D; MAX_STATES], i: usize) -> D {
        match i {
            0 => ControlAffine::h(&self.columns[0], x),
            i => self
                .outputs
                .get(i - 1)
                .map_or(D::from(0.0), |p| ControlAffine::h(p, x)),
        }
    }

    fn n(&self) -> usize {
        self.columns[0].n()
    }

    fn m(&self) -> usize {
        self.columns.len()
    }

    /// `f, g_1 … g_m` from the one traced program, or, where it could not be traced,
    /// `f + g_1 u_1` from column 1's program for both, then `g_j u_j` from column `j`'s
    /// ([`ControlAffine::fields`]): the default's values and order of sums, without the
    /// interpreter.
    #[inline]
    fn dynamics(&self, x: &[f64; MAX_STATES], u: &[f64]) -> [f64; MAX_STATES] {
        if let Some(p) = &self.fields {
            let mut fg = [[0.0; MAX_STATES]; MAX_INPUTS + 1];
            p.eval_f64(x, fg.as_flattened_mut());
            let mut d = fg[0];
            for (uj, g) in u.iter().zip(&fg[1..]) {
                for (di, gi) in d.iter_mut().zip(g) {
                    *di += gi * uj;
                }
            }
            return d;
        }
        let (mut d, g) = ControlAffine::fields(&self.columns[0], x);
        for (j, uj) in u.iter().enumerate() {
            let g = match j {
                0 => g,
                j => ControlAffine::fields(&self.columns[j], x).1,
            };
            for (di, gi) in d.iter_mut().zip(g) {
                *di += gi * uj;
            }
        }
        d
    }
}

/// The zero-dynamics coordinates `η` written in the model (`model.eta`).
impl InternalCoordinates<MAX_STATES> for TextSquarePlant {
    fn count(&self) -> usize {
        self.eta_count()
    }

    fn eta<D: Scalar>(&self, x: &[D; MAX_STATES], j: usize) -> D {
        self.columns[0].eta(x, j)
    }
}
