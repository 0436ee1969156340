//! `∂f/∂θ`: the derivative of a plant's drift with respect to its named parameters, exact
//! (forward-mode dual numbers over the parameters, not finite differences).
//!
//! A text plant's `f` is parsed a second time with its parameters as variables
//! (`x₁ … x_n, θ₁ … θ_p`), so that one evaluation over dual numbers seeded in `θ_j` gives
//! `f(x; θ̄)` and `∂f/∂θ_j (x; θ̄)` at once. The built-in arm is written as the same text
//! ([`arm_model`]; the two agree to rounding, `tests::text_arm_is_the_rust_arm`).

use num_dual::Dual64;

use crate::expr::{parse, Program};
use crate::plant::{ArmParams, ModelError, ModelSpec, UnitsSpec};

/// The largest number of parameters the width identifier estimates alongside the widths
/// (the regressor has one more entry, `û_meas`; see [`super::REGRESSORS`]).
pub const MAX_PARAMS: usize = 15;

/// The arm (46) as a text plant: the same `f`, `g`, `h`, parameters named as in a scenario
/// file (`M`, `g`, `L`, `I`, `J`, `ke`, `b`).
pub fn arm_model(p: &ArmParams) -> ModelSpec {
    let param = |k: &str, v: f64| (k.to_string(), v);
    ModelSpec {
        name: "arm".into(),
        states: None,
        f: vec![
            "x2".into(),
            "-(M*g*L/I)*sin(x1) - (ke/I)*(x1 - x3) - (b/I)*(x2 - x4)".into(),
            "x4".into(),
            "(ke/J)*(x1 - x3) + (b/J)*(x2 - x4)".into(),
        ],
        g: vec!["0".to_string(), "0".into(), "0".into(), "1/J".into()].into(),
        h: "x1".into(),
        eta: vec![],
        params: [
            param("M", p.m),
            param("g", p.g),
            param("L", p.l),
            param("I", p.i),
            param("J", p.j),
            param("ke", p.ke),
            param("b", p.b),
        ]
        .into_iter()
        .collect(),
        output: None,
        outputs: None,
        inputs: None,
        input: None,
        units: UnitsSpec::default(),
    }
}

/// `f(x; θ)` of a text plant with its parameters as variables, and which of them are
/// differentiated.
#[derive(Debug, Clone)]
pub struct ParamModel {
    n: usize,
    /// Every parameter's name and nominal value, in the model's (sorted) order.
    names: Vec<String>,
    /// The chosen parameters: indices into `names`.
    chosen: Vec<usize>,
    /// `f` over `[x; θ]`.
    f: Program,
    /// The evaluation point `[x; θ̄]` as dual numbers (allocated once).
    point: Vec<Dual64>,
}

impl ParamModel {
    /// `spec`'s drift with the parameters `chosen` differentiated (all of them when `None`,
    /// in the model's order). Errors name `robust.params` for an unknown or repeated name
    /// or more than [`MAX_PARAMS`] parameters, and `model.f[i]` for an expression that does
    /// not parse.
    pub fn new(spec: &ModelSpec, chosen: Option<&[String]>) -> Result<Self, ModelError> {
        let n = spec.f.len();
        let states: Vec<String> = match &spec.states {
            Some(s) => s.clone(),
            None => (1..=n).map(|i| format!("x{i}")).collect(),
        };
        let names: Vec<String> = spec.params.keys().cloned().collect();
        let vars: Vec<&str> = states
            .iter()
            .chain(names.iter())
            .map(String::as_str)
            .collect();
        let exprs = spec
            .f
            .iter()
            .enumerate()
            .map(|(i, src)| {
                parse(src, &vars, &[]).map_err(|e| ModelError {
                    field: format!("model.f[{i}]"),
                    reason: e.to_string(),
                    source: Some(Box::new(e)),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let refs: Vec<_> = exprs.iter().collect();
        let f = Program::new(&refs, &[]).map_err(|e| ModelError {
            field: "model.f".into(),
            reason: e.to_string(),
            source: Some(Box::new(e)),
        })?;
        let bad = |reason: String| ModelError {
            field: "robust.params".into(),
            reason,
            source: None,
        };
        let chosen: Vec<usize> = match chosen {
            None => (0..names.len()).collect(),
            Some(list) => {
                let mut idx = Vec::with_capacity(list.len());
                for (k, name) in list.iter().enumerate() {
                    let i = names.iter().position(|p| p == name).ok_or_else(|| {
                        bad(format!(
                            "{name:?} is not a parameter of the plant (it has {})",
                            names.join(", ")
                        ))
                    })?;
                    if list[..k].contains(name) {
                        return Err(bad(format!("{name:?} is named twice")));
                    }
                    idx.push(i);
                }
                idx
            }
        };
        if chosen.len() > MAX_PARAMS {
            return Err(bad(format!(
                "{} parameters, at most {MAX_PARAMS} can be identified with the widths: list those that reach the input channel",
                chosen.len()
            )));
        }
        let mut point = vec![Dual64::from(0.0); n + names.len()];
        for (k, v) in spec.params.values().enumerate() {
            point[n + k] = Dual64::from(*v);
        }
        Ok(Self {
            n,
            names,
            chosen,
            f,
            point,
        })
    }

    /// The names of the differentiated parameters, in the order of [`Self::df_dtheta`].
    pub fn chosen(&self) -> impl Iterator<Item = &str> {
        self.chosen.iter().map(|&i| self.names[i].as_str())
    }

    /// The nominal values `θ̄_j` of the differentiated parameters, in the same order.
    pub fn chosen_values(&self) -> impl Iterator<Item = f64> + '_ {
        self.chosen.iter().map(|&i| self.point[self.n + i].re)
    }

    /// The number of differentiated parameters (at most [`MAX_PARAMS`]).
    pub fn count(&self) -> usize {
        self.chosen.len()
    }

    /// `out[j][i] = ∂f_i/∂θ_j (x; θ̄)` for the chosen parameters `j < count()`; the rest of
    /// `out` is left at zero, and so are the components from the model's `n` on (a text
    /// plant carried in a longer array, [`ControlAffine::n`](crate::plant::ControlAffine::n)).
    /// Does not allocate. An array shorter than the model's state leaves `out` at zero.
    pub fn df_dtheta<const N: usize>(&mut self, x: &[f64; N], out: &mut [[f64; N]; MAX_PARAMS]) {
        *out = [[0.0; N]; MAX_PARAMS];
        if N < self.n {
            return;
        }
        for (i, &xi) in x.iter().take(self.n).enumerate() {
            self.point[i] = Dual64::from(xi);
        }
        for (j, &p) in self.chosen.iter().enumerate() {
            let k = self.n + p;
            let re = self.point[k].re;
            self.point[k] = Dual64::new(re, 1.0);
            let mut f = [Dual64::from(0.0); N];
            self.f.eval(&self.point, &mut f);
            self.point[k] = Dual64::from(re);
            for i in 0..N {
                out[j][i] = f[i].eps;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{ControlAffine, FlexArm, ModelPlant};

    #[test]
    fn text_arm_is_the_rust_arm() {
        let p = ArmParams::paper(0.07);
        let text = ModelPlant::new(&arm_model(&p)).unwrap();
        let arm = FlexArm::new(p).unwrap();
        let x = [0.4, -0.3, 0.2, 0.9];
        let (a, b): ([f64; 4], [f64; 4]) = (ControlAffine::<4>::f(&text, &x), arm.f(&x));
        let (ga, gb): ([f64; 4], [f64; 4]) = (ControlAffine::<4>::g(&text, &x), arm.g(&x));
        for i in 0..4 {
            assert!((a[i] - b[i]).abs() < 1e-14 && (ga[i] - gb[i]).abs() < 1e-15);
        }
    }

    /// The derivatives are the analytic ones: `∂f₄/∂k_e = δ/J`, `∂f₄/∂J = −f₄/J`,
    /// `∂f₂/∂M = −(gL/I) sin x₁`, and zero where a parameter does not enter.
    #[test]
    fn derivatives_are_exact() {
        let p = ArmParams::paper(0.07);
        let mut m = ParamModel::new(&arm_model(&p), None).unwrap();
        let names: Vec<String> = m.chosen().map(String::from).collect();
        assert_eq!(names, ["I", "J", "L", "M", "b", "g", "ke"]);
        let x = [0.4, -0.3, 0.2, 0.9];
        let mut d = [[0.0; 4]; MAX_PARAMS];
        m.df_dtheta(&x, &mut d);
        let (delta, eps) = (x[0] - x[2], x[1] - x[3]);
        let f4 = (p.ke * delta + p.b * eps) / p.j;
        let ke = names.iter().position(|n| *n == "ke").unwrap();
        let j = names.iter().position(|n| *n == "J").unwrap();
        let mm = names.iter().position(|n| *n == "M").unwrap();
        assert!((d[ke][3] - delta / p.j).abs() < 1e-14);
        assert!((d[j][3] + f4 / p.j).abs() < 1e-13);
        assert!((d[mm][1] + p.g * p.l / p.i * x[0].sin()).abs() < 1e-14);
        assert_eq!(d[mm][3], 0.0);
        assert_eq!(d[ke][0], 0.0);
        assert_eq!(d[7], [0.0; 4]);
    }

    /// In the array of `MAX_STATES` a text plant runs in, the derivatives are those in the
    /// plant's own array, bit for bit, and 0 beyond its states (the parameters that follow
    /// the states in the model's point are not overwritten by the padding).
    #[test]
    fn derivatives_in_the_longer_array_are_the_plants() {
        use crate::plant::model::MAX_STATES;
        let p = ArmParams::paper(0.07);
        let model = || ParamModel::new(&arm_model(&p), None).unwrap();
        let x = [0.4, -0.3, 0.2, 0.9];
        let (mut d, mut long) = ([[0.0; 4]; MAX_PARAMS], [[1.0; MAX_STATES]; MAX_PARAMS]);
        let mut y = [0.0; MAX_STATES];
        y[..4].copy_from_slice(&x);
        model().df_dtheta(&x, &mut d);
        let mut m = model();
        // Twice: the second call sees what the first left in the model.
        m.df_dtheta(&y, &mut long);
        m.df_dtheta(&y, &mut long);
        for (a, b) in d.iter().zip(&long) {
            assert_eq!(
                a.map(f64::to_bits),
                b[..4].iter().map(|v| v.to_bits()).collect::<Vec<_>>()[..]
            );
            assert!(b[4..].iter().all(|v| v.to_bits() == 0));
        }
        assert!(d.iter().any(|row| row.iter().any(|&v| v != 0.0)));
    }

    #[test]
    fn bad_parameter_lists_are_named() {
        let spec = arm_model(&ArmParams::paper(0.0));
        let e = ParamModel::new(&spec, Some(&["ke".into(), "q".into()])).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("robust.params: \"q\" is not a parameter"),
            "{e}"
        );
        let e = ParamModel::new(&spec, Some(&["ke".into(), "ke".into()])).unwrap_err();
        assert!(e.to_string().contains("named twice"), "{e}");
        let mut big = spec.clone();
        for k in 0..10 {
            big.params.insert(format!("extra{k}"), 1.0);
        }
        let e = ParamModel::new(&big, None).unwrap_err();
        assert!(e.to_string().contains("at most 15"), "{e}");
        let some = ParamModel::new(&spec, Some(&["J".into(), "ke".into()])).unwrap();
        assert_eq!(some.chosen().collect::<Vec<_>>(), ["J", "ke"]);
    }
}
