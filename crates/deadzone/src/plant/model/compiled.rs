//! A text plant compiled ([`ModelPlant`]): its expressions parsed and checked, compiled
//! into programs with the parameters folded in, and evaluated as a [`ControlAffine`] plant
//! with the zero-dynamics coordinates it names.

use super::spec::{err, is_identifier, signals, ModelError, ModelSpec};
use crate::expr::{excerpt, parse, Expr, Nonsmooth, Program};
use crate::plant::{ControlAffine, InternalCoordinates};
use crate::scalar::Scalar;
use crate::signals::Signals;

/// The largest number of states a model may have.
pub const MAX_STATES: usize = 8;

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
        let (g_src, h_src) = spec.single()?;
        let n = spec.f.len();
        if n == 0 || n > MAX_STATES {
            return Err(err(
                "model.f",
                format!("needs 1 to {MAX_STATES} entries (one per state), got {n}"),
            ));
        }
        if g_src.len() != n {
            return Err(err(
                "model.g",
                format!(
                    "needs {n} entries (one per state, as f), got {}",
                    g_src.len()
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
        let g = g_src
            .iter()
            .enumerate()
            .map(|(i, s)| parse_field(format!("model.g[{i}]"), s))
            .collect::<Result<Vec<_>, _>>()?;
        let h = parse_field("model.h".into(), h_src)?;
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

    /// The arm (46) written as text, with the paper's parameters and damping `b`.
    pub(crate) fn arm_spec(b: f64) -> ModelSpec {
        crate::robust::arm_model(&ArmParams::paper(b))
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
            g: vec!["0".to_string(), "1 / (2 + cos(x1))".into()].into(),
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

    /// Every example text plant, as the scenario files write them.
    pub(crate) fn example_plants() -> Vec<(&'static str, ModelPlant)> {
        [
            (
                "arm_text",
                include_str!("../../../../../examples/arm_text.toml"),
            ),
            (
                "cartpole",
                include_str!("../../../../../examples/cartpole.toml"),
            ),
            (
                "dc_motor",
                include_str!("../../../../../examples/dc_motor.toml"),
            ),
            (
                "dc_motor_inductance",
                include_str!("../../../../../examples/dc_motor_inductance.toml"),
            ),
            (
                "maglev",
                include_str!("../../../../../examples/maglev.toml"),
            ),
            (
                "two_tank",
                include_str!("../../../../../examples/two_tank.toml"),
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
        if let crate::plant::model::InputField::One(g) = &mut s.g {
            g.pop();
        }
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
