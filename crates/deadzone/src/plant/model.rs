//! Plants written as text in a scenario file: `f`, `g`, `h` (and the zero-dynamics
//! coordinates `η`) as expressions over the states and named parameters, parsed once and
//! evaluated over any dual-number type, so the engine differentiates them exactly.
//!
//! ```toml
//! [model]
//! name = "maglev"
//! states = ["y", "v", "i"]
//! f = ["v", "g - (k/m)*i^2/y^2", "-(R/L)*i"]
//! g = ["0", "0", "1/L"]
//! h = "y"
//! [model.params]
//! g = 9.81
//! k = 1e-4
//! m = 0.05
//! R = 1.0
//! L = 0.01
//! ```

use std::cell::Cell;
use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{ControlAffine, InternalCoordinates, Scalar};
use crate::expr::{excerpt, parse, Expr, ExprError, Nonsmooth, Program};
use crate::signals::{Signal, Signals};

/// The largest number of states a model may have.
pub const MAX_STATES: usize = 8;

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
    /// The input field `g(x)`, one expression per state.
    pub g: Vec<String>,
    /// The output `h(x)`.
    pub h: String,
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
    /// The names and units of the model's signals (checked as [`ModelPlant::new`] checks them).
    pub fn signals(&self) -> Result<Signals, ModelError> {
        let states = match &self.states {
            Some(s) => s.clone(),
            None => (1..=self.f.len()).map(|i| format!("x{i}")).collect(),
        };
        signals(self, &states)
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

fn err(field: impl Into<String>, reason: impl Into<String>) -> ModelError {
    ModelError {
        field: field.into(),
        reason: reason.into(),
        source: None,
    }
}

/// A parsed model plant, compiled: one graph of the operations of `f`, `g`, `h` and `η`
/// with the parameters folded in, and a program for each of them from it (and one for
/// `f` and `g` together, the state derivative), so shared subexpressions are computed
/// once and evaluation does only the state-dependent work.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelPlant {
    name: String,
    states: Vec<String>,
    signals: Signals,
    /// Every expression in the order `f`, `g`, `h`, `η` (the one [`ModelPlant::check_smooth`] runs).
    all: Program,
    f: Program,
    g: Program,
    h: Program,
    /// `f` then `g`, native code where it can be made (`expr::native`).
    fg: Program,
    /// `fg` with `g` at output [`MAX_STATES`] and zeros between: the two rows of the
    /// `[[f64; MAX_STATES]; 2]` a run carries the fields in ([`ControlAffine::n`]).
    fg_long: Program,
    eta: Vec<Program>,
}

/// The field of expression `k` of [`ModelPlant`]'s `all` (`f`, `g`, `h`, `η` in order).
fn field_of(k: usize, n: usize) -> String {
    match k {
        k if k < n => format!("model.f[{k}]"),
        k if k < 2 * n => format!("model.g[{}]", k - n),
        k if k == 2 * n => "model.h".to_string(),
        k => format!("model.eta[{}]", k - 2 * n - 1),
    }
}

impl ModelPlant {
    /// Parses and checks a model: lengths, names, every expression.
    pub fn new(spec: &ModelSpec) -> Result<Self, ModelError> {
        let n = spec.f.len();
        if n == 0 || n > MAX_STATES {
            return Err(err(
                "model.f",
                format!("needs 1 to {MAX_STATES} entries (one per state), got {n}"),
            ));
        }
        if spec.g.len() != n {
            return Err(err(
                "model.g",
                format!(
                    "needs {n} entries (one per state, as f), got {}",
                    spec.g.len()
                ),
            ));
        }
        let states: Vec<String> = match &spec.states {
            Some(s) if s.len() != n => {
                return Err(err(
                    "model.states",
                    format!("f has {n} entries, states names {}", s.len()),
                ))
            }
            Some(s) => s.clone(),
            None => (1..=n).map(|i| format!("x{i}")).collect(),
        };
        let param_names: Vec<&str> = spec.params.keys().map(String::as_str).collect();
        for (i, s) in states.iter().enumerate() {
            if !is_identifier(s) {
                return Err(err(
                    format!("model.states[{i}]"),
                    format!("{} is not a name", excerpt(s, 1)),
                ));
            }
            if states[..i].contains(s) {
                return Err(err(
                    format!("model.states[{i}]"),
                    format!("{} is named twice", excerpt(s, 1)),
                ));
            }
            if spec.params.contains_key(s) {
                return Err(err(
                    format!("model.params.{s}"),
                    "has the name of a state".to_string(),
                ));
            }
        }
        for (name, v) in &spec.params {
            if !is_identifier(name) {
                return Err(err(
                    "model.params",
                    format!("{} is not a name", excerpt(name, 1)),
                ));
            }
            if !v.is_finite() {
                return Err(err(
                    format!("model.params.{name}"),
                    format!("must be finite, got {v}"),
                ));
            }
        }
        let vars: Vec<&str> = states.iter().map(String::as_str).collect();
        let parse_field = |field: String, src: &str| {
            parse(src, &vars, &param_names).map_err(|e| ModelError {
                field,
                reason: format!("{e} in {}", excerpt(src, e.column())),
                source: Some(Box::new(e)),
            })
        };
        let f = spec
            .f
            .iter()
            .enumerate()
            .map(|(i, s)| parse_field(format!("model.f[{i}]"), s))
            .collect::<Result<Vec<_>, _>>()?;
        let g = spec
            .g
            .iter()
            .enumerate()
            .map(|(i, s)| parse_field(format!("model.g[{i}]"), s))
            .collect::<Result<Vec<_>, _>>()?;
        let h = parse_field("model.h".into(), &spec.h)?;
        let eta = spec
            .eta
            .iter()
            .enumerate()
            .map(|(i, s)| parse_field(format!("model.eta[{i}]"), s))
            .collect::<Result<Vec<_>, _>>()?;
        if eta.len() >= n {
            return Err(err(
                "model.eta",
                format!("at most n - 1 = {} coordinates, got {}", n - 1, eta.len()),
            ));
        }
        let signals = signals(spec, &states)?;
        let params: Vec<f64> = spec.params.values().copied().collect();
        let exprs: Vec<&Expr> = f.iter().chain(&g).chain([&h]).chain(&eta).collect();
        let mut selections = vec![0..exprs.len(), 0..n, n..2 * n, 2 * n..2 * n + 1, 0..2 * n];
        selections.extend((0..eta.len()).map(|j| 2 * n + 1 + j..2 * n + 2 + j));
        let mut programs = crate::expr::compile_many(&exprs, &params, &selections)
            .map_err(|e| ModelError {
                field: "model.params".into(),
                reason: e.to_string(),
                source: Some(Box::new(e)),
            })?
            .into_iter();
        let mut next = || programs.next().expect("one program per selection");
        let (all, f, g, h, mut fg) = (next(), next(), next(), next(), next());
        // `f + g·u` at every RK4 stage of a run: native code where it can be made.
        let mut fg_long = fg.spaced(n, MAX_STATES);
        fg.make_native();
        fg_long.make_native();
        Ok(Self {
            name: spec.name.clone(),
            signals,
            states,
            all,
            f,
            g,
            h,
            fg,
            fg_long,
            eta: (0..eta.len()).map(|_| next()).collect(),
        })
    }

    /// Whether its `f + g·u`, in a run's every RK4 stage, runs as native code (x86-64
    /// unless `DEADZONE_JIT=off`; otherwise interpreted, with the same values).
    pub fn is_native(&self) -> bool {
        self.fg.is_native() && self.fg_long.is_native()
    }

    /// The model's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The number of states `n`.
    pub fn n(&self) -> usize {
        self.states.len()
    }

    /// `x` (at most `n` entries) in the array of [`MAX_STATES`] that the engine, the analysis
    /// and a run carry a text plant's state in, the rest 0 ([`ControlAffine::n`]).
    pub fn state(&self, x: &[f64]) -> [f64; MAX_STATES] {
        let mut out = [0.0; MAX_STATES];
        let n = x.len().min(self.n());
        out[..n].copy_from_slice(&x[..n]);
        out
    }

    /// The state names.
    pub fn states(&self) -> &[String] {
        &self.states
    }

    /// The names and units of its signals.
    pub fn signals(&self) -> &Signals {
        &self.signals
    }

    /// The number of zero-dynamics coordinates given.
    pub fn eta_count(&self) -> usize {
        self.eta.len()
    }

    /// Checks that every expression is differentiable at `x`; names the first that is not
    /// (in the order `f`, `g`, `h`, `η`, each in evaluation order).
    pub fn check_smooth(&self, x: &[f64]) -> Result<(), (String, Nonsmooth)> {
        self.all
            .check_smooth(x)
            .map_err(|(k, ns)| (field_of(k, self.n()), ns))
    }

    /// The zero-dynamics coordinate `η_j(x)` (NaN for `j ≥` [`ModelPlant::eta_count`]).
    pub fn eta<D: Scalar>(&self, x: &[D], j: usize) -> D {
        let mut out = [D::from(f64::NAN)];
        if let Some(p) = self.eta.get(j) {
            p.eval(x, &mut out);
        }
        out[0]
    }
}

/// The signals of a model: its state names, the names of `y` and `u`, and `[model.units]`.
fn signals(spec: &ModelSpec, states: &[String]) -> Result<Signals, ModelError> {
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

fn is_identifier(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

impl<const N: usize> ControlAffine<N> for ModelPlant {
    #[inline]
    fn f<D: Scalar>(&self, x: &[D; N]) -> [D; N] {
        let mut out = [D::from(0.0); N];
        self.f.eval_array(x, &mut out);
        out
    }

    #[inline]
    fn g<D: Scalar>(&self, x: &[D; N]) -> [D; N] {
        let mut out = [D::from(0.0); N];
        self.g.eval_array(x, &mut out);
        out
    }

    #[inline]
    fn h<D: Scalar>(&self, x: &[D; N]) -> D {
        let mut out = [D::from(0.0)];
        self.h.eval_array(x, &mut out);
        out[0]
    }

    #[inline]
    fn n(&self) -> usize {
        ModelPlant::n(self)
    }

    /// `f(x)` and `g(x)` from one program for both (the same values as `f` and `g` evaluated
    /// apart).
    #[inline]
    fn fields(&self, x: &[f64; N]) -> ([f64; N], [f64; N]) {
        let mut fg = [[0.0; N]; 2];
        if N == MAX_STATES {
            // A run's array: the program writes g into the second row itself.
            self.fg_long.eval_f64(x, fg.as_flattened_mut());
            return (fg[0], fg[1]);
        }
        self.fg.eval_f64(x, fg.as_flattened_mut());
        let n = ModelPlant::n(self);
        if n < N {
            // The program wrote f then g, n each: g moves to the second row.
            let flat = fg.as_flattened_mut();
            flat.copy_within(n..2 * n, N);
            flat[n..N].fill(0.0);
        }
        (fg[0], fg[1])
    }

    /// `f(x) + g(x) u` from one program for `f` and `g` ([`ControlAffine::fields`]).
    #[inline]
    fn dynamics(&self, x: &[f64; N], u: f64) -> [f64; N] {
        let (f, g) = ControlAffine::<N>::fields(self, x);
        core::array::from_fn(|i| f[i] + g[i] * u)
    }
}

/// A [`ModelPlant`] that remembers its last [`fields`](ControlAffine::fields) `(f(x), g(x))`
/// in `f64`, so that [`dynamics`](ControlAffine::dynamics) at that same state reads them
/// instead of evaluating the plant's program again: in a run, RK4's first stage at `x_k`
/// comes right after the normal form at `x_k` (which evaluates `fields(x_k)`), when the plant
/// simulated is the one the controller linearizes. The same values (`dynamics` is
/// `f + g u` of `fields`, bit for bit); a state is the same when its bits are.
///
/// For one run on one thread (the memory is [`Cell`]s: the state's bits
/// apart from the fields, so that a state that is not the remembered one, RK4's other
/// stages, costs only the comparison of its bits).
#[derive(Debug)]
pub(crate) struct Remembering<'a, const N: usize> {
    plant: &'a ModelPlant,
    /// The bits of the state `f` and `g` are the fields at (`None` before the first).
    at: Cell<Option<[u64; N]>>,
    f: Cell<[f64; N]>,
    g: Cell<[f64; N]>,
}

impl<'a, const N: usize> Remembering<'a, N> {
    /// `plant`, with nothing remembered yet.
    pub(crate) fn new(plant: &'a ModelPlant) -> Self {
        Self {
            plant,
            at: Cell::new(None),
            f: Cell::new([0.0; N]),
            g: Cell::new([0.0; N]),
        }
    }

    /// Whether the fields at `x` are remembered: the bits of every component compared, without
    /// a branch or a call (an array compared with `==` becomes a call of `memcmp`).
    #[inline]
    pub(crate) fn remembers(&self, x: &[f64; N]) -> bool {
        let Some(at) = self.at.get() else {
            return false;
        };
        let mut same = true;
        for (a, b) in at.iter().zip(x) {
            same &= *a == b.to_bits();
        }
        same
    }

    /// Remembers `f` and `g` as the fields at `x`.
    #[inline]
    fn remember(&self, x: &[f64; N], f: [f64; N], g: [f64; N]) {
        self.at.set(Some(x.map(f64::to_bits)));
        self.f.set(f);
        self.g.set(g);
    }
}

impl<const N: usize> ControlAffine<N> for Remembering<'_, N> {
    #[inline]
    fn f<D: Scalar>(&self, x: &[D; N]) -> [D; N] {
        ControlAffine::<N>::f(self.plant, x)
    }

    #[inline]
    fn g<D: Scalar>(&self, x: &[D; N]) -> [D; N] {
        ControlAffine::<N>::g(self.plant, x)
    }

    #[inline]
    fn h<D: Scalar>(&self, x: &[D; N]) -> D {
        ControlAffine::<N>::h(self.plant, x)
    }

    #[inline]
    fn n(&self) -> usize {
        self.plant.n()
    }

    /// The plant's `fields(x)`, remembered.
    #[inline]
    fn fields(&self, x: &[f64; N]) -> ([f64; N], [f64; N]) {
        let (f, g) = ControlAffine::<N>::fields(self.plant, x);
        self.remember(x, f, g);
        (f, g)
    }

    /// Remembered.
    #[inline]
    fn fields_known(&self, x: &[f64; N], f: &[f64; N], g: &[f64; N]) {
        self.remember(x, *f, *g);
    }

    /// `f(x) + g(x) u`, from the remembered fields when `x` is their state.
    #[inline]
    fn dynamics(&self, x: &[f64; N], u: f64) -> [f64; N] {
        if self.remembers(x) {
            let (f, g) = (self.f.get(), self.g.get());
            core::array::from_fn(|i| f[i] + g[i] * u)
        } else {
            ControlAffine::<N>::dynamics(self.plant, x, u)
        }
    }
}

impl<const N: usize> InternalCoordinates<N> for Remembering<'_, N> {
    fn count(&self) -> usize {
        self.plant.eta_count()
    }

    fn eta<D: Scalar>(&self, x: &[D; N], j: usize) -> D {
        self.plant.eta(x, j)
    }
}

/// The zero-dynamics coordinates `η` written in a model (`model.eta`).
impl<const N: usize> InternalCoordinates<N> for ModelPlant {
    fn count(&self) -> usize {
        self.eta_count()
    }

    fn eta<D: Scalar>(&self, x: &[D; N], j: usize) -> D {
        ModelPlant::eta(self, x, j)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::normal_form::Engine;
    use crate::plant::{ArmParams, FlexArm, Linearization};

    /// The arm (46) written as text.
    pub(crate) fn arm_spec(b: f64) -> ModelSpec {
        let p = |k: &str, v: f64| (k.to_string(), v);
        ModelSpec {
            name: "arm".into(),
            states: None,
            f: vec![
                "x2".into(),
                "-(M*g*L/I)*sin(x1) - (ke/I)*(x1 - x3) - (b/I)*(x2 - x4)".into(),
                "x4".into(),
                "(ke/J)*(x1 - x3) + (b/J)*(x2 - x4)".into(),
            ],
            g: vec!["0".into(), "0".into(), "0".into(), "1/J".into()],
            h: "x1".into(),
            eta: vec![],
            params: [
                p("M", 1.0),
                p("g", 9.8),
                p("L", 1.0),
                p("I", 1.5),
                p("J", 0.2),
                p("ke", 10.0),
                p("b", b),
            ]
            .into_iter()
            .collect(),
            output: None,
            input: None,
            units: UnitsSpec::default(),
        }
    }

    #[test]
    fn text_arm_equals_rust_arm() {
        let m = ModelPlant::new(&arm_spec(0.07)).unwrap();
        let a = FlexArm::new(ArmParams::paper(0.07)).unwrap();
        let x = [0.4, -0.3, 0.2, 0.9];
        let (fm, fa): ([f64; 4], [f64; 4]) = (ControlAffine::<4>::f(&m, &x), a.f(&x));
        for i in 0..4 {
            assert!((fm[i] - fa[i]).abs() < 1e-14);
        }
        let (em, ha) = (
            Engine::<_, 4, 3>::new(&m).normal_form(&x),
            Linearization::<4, 3>::normal_form(&a, &x),
        );
        assert!((em.beta - ha.beta).abs() < 1e-12 * ha.beta.abs().max(1.0));
        assert!((em.alpha - ha.alpha).abs() < 1e-14);
    }

    /// A plant whose `g` depends on the state, and `f`, `g` sharing a subexpression.
    pub(crate) fn coupled() -> ModelPlant {
        let spec = ModelSpec {
            f: vec!["x2".into(), "-sin(x1) * cos(x2) - c*x2".into()],
            g: vec!["0".into(), "1 / (2 + cos(x1))".into()],
            h: "x1".into(),
            params: [("c".to_string(), 0.3)].into_iter().collect(),
            ..arm_spec(0.0)
        };
        ModelPlant::new(&spec).unwrap()
    }

    /// `fields` (one program for `f` and `g`) gives the bits of `f` and `g` evaluated apart,
    /// and `dynamics` those of `f + g u`.
    #[test]
    fn fields_are_f_and_g() {
        fn check<const N: usize>(m: &ModelPlant, x: [f64; N]) {
            // NaN states give NaNs: compared as one, whatever their payloads.
            let bits = |a: [f64; N]| crate::expr::tests::same_bits(&a);
            let (f, g) = (ControlAffine::<N>::f(m, &x), ControlAffine::<N>::g(m, &x));
            let (ff, gg) = ControlAffine::<N>::fields(m, &x);
            assert_eq!((bits(ff), bits(gg)), (bits(f), bits(g)));
            let d = ControlAffine::<N>::dynamics(m, &x, -1.7);
            assert_eq!(bits(d), bits(core::array::from_fn(|i| f[i] + g[i] * -1.7)));
        }
        let arm = ModelPlant::new(&arm_spec(0.07)).unwrap();
        for x in [
            [0.4, -0.3, 0.2, 0.9],
            [-2.0, 1e-3, 7.0, -0.5],
            [f64::NAN, 0.0, -0.0, 1.0],
        ] {
            check(&arm, x);
        }
        for x in [[0.4, -0.3], [-2.0, 1e-3], [f64::INFINITY, -0.0]] {
            check(&coupled(), x);
        }
    }

    /// The arm's `f` is 11 operations (the checked program `all`, one instruction each); its
    /// evaluation programs fuse the three products by a constant that a sum or difference
    /// reads alone (`b/I·(x2 − x4)` in `f[1]`, …) and have 8.
    #[test]
    fn the_arms_evaluation_programs_are_fused() {
        let m = ModelPlant::new(&arm_spec(0.07)).unwrap();
        assert_eq!(m.all.code.len(), 11);
        assert_eq!((m.f.code.len(), m.fg.code.len()), (8, 8));
    }

    /// A remembering plant gives the plant's own bits: `dynamics` at the state of the last
    /// `fields` (read from memory), at any other state (evaluated), and after `fields` moved on.
    #[test]
    fn remembering_gives_the_plants_bits() {
        let m = coupled();
        let r = Remembering::<2>::new(&m);
        let bits = |a: [f64; 2]| a.map(f64::to_bits);
        let (x, y) = ([0.4, -0.3], [0.4, -0.300_000_000_000_000_04]);
        assert_eq!(bits(r.dynamics(&x, 2.5)), bits(m.dynamics(&x, 2.5)));
        let ((f, g), (mf, mg)) = (r.fields(&x), m.fields(&x));
        assert_eq!((bits(f), bits(g)), (bits(mf), bits(mg)));
        for u in [2.5, -1e3, 0.0] {
            assert_eq!(bits(r.dynamics(&x, u)), bits(m.dynamics(&x, u)));
            assert_ne!(bits(r.dynamics(&y, u)), bits(r.dynamics(&x, u)));
            assert_eq!(bits(r.dynamics(&y, u)), bits(m.dynamics(&y, u)));
        }
        r.fields(&y);
        assert_eq!(bits(r.dynamics(&x, 2.5)), bits(m.dynamics(&x, 2.5)));
        assert_eq!(bits(r.dynamics(&y, 2.5)), bits(m.dynamics(&y, 2.5)));
        // -0.0 and 0.0 are different states to the memory (equal values, other bits).
        r.fields(&[0.0, 0.0]);
        assert_eq!(
            bits(r.dynamics(&[-0.0, 0.0], 1.0)),
            bits(m.dynamics(&[-0.0, 0.0], 1.0))
        );
    }

    /// Every example text plant, as the scenario files write them.
    pub(crate) fn example_plants() -> Vec<(&'static str, ModelPlant)> {
        [
            (
                "arm_text",
                include_str!("../../../../examples/arm_text.toml"),
            ),
            (
                "cartpole",
                include_str!("../../../../examples/cartpole.toml"),
            ),
            (
                "dc_motor",
                include_str!("../../../../examples/dc_motor.toml"),
            ),
            (
                "dc_motor_inductance",
                include_str!("../../../../examples/dc_motor_inductance.toml"),
            ),
            ("maglev", include_str!("../../../../examples/maglev.toml")),
            (
                "two_tank",
                include_str!("../../../../examples/two_tank.toml"),
            ),
        ]
        .into_iter()
        .map(|(name, text)| {
            let s = crate::scenario::Scenario::from_toml(text).unwrap();
            (name, ModelPlant::new(s.model.as_ref().unwrap()).unwrap())
        })
        .collect()
    }

    fn error_of(spec: ModelSpec) -> String {
        ModelPlant::new(&spec).unwrap_err().to_string()
    }

    #[test]
    fn bad_models_get_one_clear_error() {
        let mut s = arm_spec(0.0);
        s.f[1] = "-(M*g*L/I)*sin(x1) - (ke/I)*(x1 - x3".into();
        let e = error_of(s);
        assert!(
            e.starts_with("model.f[1]: column") && e.contains("')'"),
            "{e}"
        );
        let mut s = arm_spec(0.0);
        s.g.pop();
        assert!(error_of(s).starts_with("model.g: needs 4 entries"));
        let mut s = arm_spec(0.0);
        s.h = "x1 + q".into();
        let e = error_of(s);
        assert!(
            e.starts_with("model.h: column 6: unknown symbol 'q'"),
            "{e}"
        );
        let mut s = arm_spec(0.0);
        s.params.insert("x2".into(), 1.0);
        assert!(error_of(s).contains("model.params.x2"));
        let mut s = arm_spec(0.0);
        s.params.insert("k".into(), f64::NAN);
        assert!(error_of(s).contains("model.params.k"));
    }

    #[test]
    fn nonsmooth_points_are_named() {
        let mut s = arm_spec(0.0);
        s.f[1] = "-abs(x1)".into();
        let m = ModelPlant::new(&s).unwrap();
        assert!(m.check_smooth(&[0.3, 0.0, 0.0, 0.0]).is_ok());
        let (field, ns) = m.check_smooth(&[0.0; 4]).unwrap_err();
        assert_eq!(field, "model.f[1]");
        assert_eq!(ns.function, "abs");
    }
}
