//! A text plant as a scenario file writes it ([`ModelSpec`], `[model]`, and its units,
//! [`UnitsSpec`]), the error of a model that cannot be built ([`ModelError`]), and the
//! checks of the names and units of its signals.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::shape::{InputField, OutputMap};
use crate::expr::{excerpt, ExprError};
use crate::signals::{Signal, Signals};

/// A plant as written in a scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    /// A name for reports and file names.
    #[serde(default = "default_name")]
    pub name: String,
    /// State names (default `x1`, `x2`, …, one per entry of `f`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub states: Option<Vec<String>>,
    /// The drift `f(x)`, one expression per state.
    pub f: Vec<String>,
    /// The input field `g(x)`, one expression per state; or, for `m` inputs, `m` columns
    /// `g_j(x)` of one expression per state each.
    pub g: InputField,
    /// The output `h(x)`; or, for `m` outputs, `m` expressions `h_i(x)`.
    pub h: OutputMap,
    /// Zero-dynamics coordinates `η(x)` (`n − ρ` expressions, each with `L_g η = 0`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub eta: Vec<String>,
    /// Named parameters.
    #[serde(default)]
    pub params: BTreeMap<String, f64>,
    /// The name of the output `y = h(x)` (default `y`): its CSV column and legend entry.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output: Option<String>,
    /// The name of the input `u` (default `u`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input: Option<String>,
    /// The names of the `m` outputs of a multi-output plant (default `y1 … ym`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Vec<String>>,
    /// The names of the `m` inputs of a multi-input plant (default `u1 … um`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Vec<String>>,
    /// Units of the states, the input, the output and time, for files, figures and messages.
    #[serde(default, skip_serializing_if = "UnitsSpec::is_empty")]
    pub units: UnitsSpec,
}

/// `[model.units]`: the units a model's signals are measured in (labels only: the equations
/// are the user's, and time is always integrated in seconds).
///
/// ```toml
/// [model.units]
/// states = ["rad", "rad/s"]
/// input = "V"
/// output = "rad"
/// ```
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UnitsSpec {
    /// One unit per state, in the order of `states` (empty: none given).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub states: Vec<String>,
    /// The unit of the input `u` (and of `w`, `v` and the deadzone widths).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub input: Option<String>,
    /// The unit of the output `y` (and of `z_m1` and the tracking error).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub output: Option<String>,
    /// One unit per input of a multi-input plant (empty: none given).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub inputs: Vec<String>,
    /// One unit per output of a multi-output plant (empty: none given).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub outputs: Vec<String>,
    /// The unit of time (default `s`; the simulator works in seconds).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
}

impl UnitsSpec {
    fn is_empty(&self) -> bool {
        self == &Self::default()
    }
}

fn default_name() -> String {
    "model".into()
}

impl ModelSpec {
    /// The names and units of the model's signals (checked as
    /// [`ModelPlant::new`](super::ModelPlant::new) checks them).
    pub fn signals(&self) -> Result<Signals, ModelError> {
        self.single()?;
        signals(self, &self.state_names())
    }

    /// Whether it is written as a plant of several inputs or outputs: `g` as a list of
    /// columns, `h` as a list, or `inputs`, `outputs` (or their units) given.
    pub fn is_multi(&self) -> bool {
        self.g.one().is_none()
            || self.h.one().is_none()
            || self.inputs.is_some()
            || self.outputs.is_some()
            || !self.units.inputs.is_empty()
            || !self.units.outputs.is_empty()
    }

    /// The single-input `g` and single-output `h`, or the error of a plant written with
    /// several (`model.g`, `model.h`, …: what a single-input run spec cannot take).
    pub fn single(&self) -> Result<(&[String], &str), ModelError> {
        let refuse = |field: &str, what: &str| {
            err(
                field,
                format!(
                    "{what}: a plant of several inputs: its runs are deadzone::mimo::run_square's \
                     (deadzone run; docs/mimo.md), not single-input run specs, which need g as \
                     one list of n expressions and h as one"
                ),
            )
        };
        let (g, h) = match (&self.g, &self.h) {
            (InputField::Columns(c), _) => {
                return Err(refuse(
                    "model.g",
                    &format!("is a list of {} columns", c.len()),
                ))
            }
            (_, OutputMap::Many(h)) => {
                return Err(refuse("model.h", &format!("lists {} outputs", h.len())))
            }
            (InputField::One(g), OutputMap::One(h)) => (g, h),
        };
        for (field, given) in [
            ("model.inputs", self.inputs.is_some()),
            ("model.outputs", self.outputs.is_some()),
            ("model.units.inputs", !self.units.inputs.is_empty()),
            ("model.units.outputs", !self.units.outputs.is_empty()),
        ] {
            if given {
                return Err(refuse(field, "is given"));
            }
        }
        Ok((g, h))
    }

    /// The state names: `states`, or `x1 … xn` where it gives none.
    pub fn state_names(&self) -> Vec<String> {
        match &self.states {
            Some(s) => s.clone(),
            None => (1..=self.f.len()).map(|i| format!("x{i}")).collect(),
        }
    }
}

/// A model that cannot be built; the message starts with the field (`model.f[2]: …`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct ModelError {
    /// The field, e.g. `model.f[2]`.
    pub field: String,
    /// Why (for an expression that does not parse: the parser's message and an excerpt).
    pub reason: String,
    /// The parser's error, for an expression that does not parse.
    #[source]
    pub source: Option<Box<ExprError>>,
}

pub(super) fn err(field: impl Into<String>, reason: impl Into<String>) -> ModelError {
    ModelError {
        field: field.into(),
        reason: reason.into(),
        source: None,
    }
}

/// The signals of a model: its state names, the names of `y` and `u`, and `[model.units]`.
pub(super) fn signals(spec: &ModelSpec, states: &[String]) -> Result<Signals, ModelError> {
    let n = states.len();
    let units = &spec.units;
    if !units.states.is_empty() && units.states.len() != n {
        return Err(err(
            "model.units.states",
            format!("needs one unit per state ({n}), got {}", units.states.len()),
        ));
    }
    let name = |field: &str, given: &Option<String>, default: &str| match given {
        None => Ok(default.to_string()),
        Some(s) if !is_identifier(s) => Err(err(field, format!("{} is not a name", excerpt(s, 1)))),
        Some(s) if states.contains(s) => Err(err(
            field,
            format!("{s:?} is the name of a state; the output and input need names of their own"),
        )),
        Some(s) => Ok(s.clone()),
    };
    // The defaults give way to a state of the same name (a maglev's gap `y`).
    let free = |name: &'static str, instead: &'static str| {
        if states.iter().any(|s| s == name) {
            instead
        } else {
            name
        }
    };
    let output = name("model.output", &spec.output, free("y", "output"))?;
    let input = name("model.input", &spec.input, free("u", "input"))?;
    for (field, given, n) in [
        ("model.output", &spec.output, &output),
        ("model.input", &spec.input, &input),
    ] {
        if given.is_some() && crate::signals::RESERVED_COLUMNS.contains(&n.as_str()) {
            return Err(err(
                field,
                format!(
                    "{n:?} names another signal of the run (t, zm1, w, v, dhat_plus, dhat_minus)"
                ),
            ));
        }
    }
    if output == input {
        return Err(err(
            "model.input",
            format!("{input:?} is also the output's name"),
        ));
    }
    // Every column of the run's files has one name: a state named like another column (the
    // command `v`, the time `t`) would be another column in the CSV, the `.npy` files and
    // the JSON's signals.
    for (i, s) in states.iter().enumerate() {
        if crate::signals::RESERVED_COLUMNS.contains(&s.as_str()) {
            return Err(err(
                format!("model.states[{i}]"),
                format!(
                    "{s:?} names another column of the run's files (t, zm1, w, v, dhat_plus, dhat_minus): give the state another name"
                ),
            ));
        }
    }
    Ok(Signals {
        states: states
            .iter()
            .enumerate()
            .map(|(i, s)| Signal::new(s, units.states.get(i).map(String::as_str)))
            .collect(),
        input: Signal::new(&input, units.input.as_deref()),
        output: Signal::new(&output, units.output.as_deref()),
        time: Signal::new("t", Some(units.time.as_deref().unwrap_or("s"))),
    })
}

pub(crate) fn is_identifier(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}
