//! The joint Kalman filter of `[estimator] kind = "ekf"` with `params` (docs/sensing.md,
//! "Estimating the parameters with the state"): the plant's parameters the file names become
//! states of the filter's model, constants to be estimated,
//!
//! ```text
//! z = [x; θ],    ż = [f(x; θ) + g(x; θ) u;  0],    y_i = c_i(x)
//! ```
//!
//! so that the one extended Kalman filter ([`Ekf`](super::Ekf)) of `z` (with its input
//! disturbance) estimates them from the sensors, with the exact `∂f/∂θ`, `∂g/∂θ` of the
//! dual numbers it already carries. A filter on the nominal model instead keeps the nominal
//! parameters: under a few per cent of model error its `x̂` follows the nominal plant's
//! motion rather than the encoders', and the controller tracks the wrong angle.

use crate::expr::{excerpt, parse, Expr, Program};
use crate::plant::{ControlAffine, ModelError, ModelSpec};
use crate::scalar::Scalar;

use super::channels::MAX_CHANNELS;
use super::ekf::Estimate;

/// The most entries of the joint state `[x; θ]`: states and estimated parameters together.
pub const MAX_JOINT_STATES: usize = 14;

/// The plant's model with the parameters `estimated` as states after the plant's own:
/// `ż = [f(x; θ) + g(x; θ) u; 0]` over `z = [x; θ]` (the rest of an array longer than
/// `n + p` left at 0), the other parameters folded in at their values.
#[derive(Debug, Clone)]
pub struct JointModel {
    n: usize,
    theta0: Vec<f64>,
    f: Program,
    g: Program,
    h: Program,
}

impl JointModel {
    /// `spec` with the parameters `estimated` (names of `spec.params`, each once) as states.
    /// Errors name `estimator.params` for an unknown or repeated name and `model.f[i]` (…)
    /// for an expression that does not parse.
    pub fn new(spec: &ModelSpec, estimated: &[String]) -> Result<Self, ModelError> {
        let bad = |reason: String| ModelError {
            field: "estimator.params".into(),
            reason,
            source: None,
        };
        let known: Vec<&str> = spec.params.keys().map(String::as_str).collect();
        let mut theta0 = Vec::with_capacity(estimated.len());
        for (k, name) in estimated.iter().enumerate() {
            let Some(v) = spec.params.get(name) else {
                return Err(bad(format!(
                    "{name:?} is not a parameter of the plant (it has {})",
                    known.join(", ")
                )));
            };
            if estimated[..k].contains(name) {
                return Err(bad(format!("{name:?} is named twice")));
            }
            theta0.push(*v);
        }
        let n = spec.f.len();
        let states: Vec<String> = match &spec.states {
            Some(s) => s.clone(),
            None => (1..=n).map(|i| format!("x{i}")).collect(),
        };
        let vars: Vec<&str> = states.iter().chain(estimated).map(String::as_str).collect();
        let (names, values): (Vec<&str>, Vec<f64>) = spec
            .params
            .iter()
            .filter(|(k, _)| !estimated.contains(k))
            .map(|(k, v)| (k.as_str(), *v))
            .unzip();
        let program = |field: &str, sources: &[String]| -> Result<Program, ModelError> {
            let exprs = sources
                .iter()
                .enumerate()
                .map(|(i, src)| {
                    parse(src, &vars, &names).map_err(|e| ModelError {
                        field: format!("{field}[{i}]"),
                        reason: format!("{e} in {}", excerpt(src, e.column())),
                        source: Some(Box::new(e)),
                    })
                })
                .collect::<Result<Vec<Expr>, _>>()?;
            let refs: Vec<&Expr> = exprs.iter().collect();
            Program::new(&refs, &values).map_err(|e| ModelError {
                field: field.into(),
                reason: e.to_string(),
                source: Some(Box::new(e)),
            })
        };
        let (g, h) = spec.single()?;
        Ok(Self {
            n,
            f: program("model.f", &spec.f)?,
            g: program("model.g", g)?,
            h: program("model.h", &[h.to_string()])?,
            theta0,
        })
    }

    /// The plant's own states `n`.
    pub fn plant_states(&self) -> usize {
        self.n
    }

    /// The nominal values `θ̄` of the estimated parameters, in the order given.
    pub fn nominal(&self) -> &[f64] {
        &self.theta0
    }
}

impl<const K: usize> ControlAffine<K> for JointModel {
    #[inline]
    fn f<D: Scalar>(&self, z: &[D; K]) -> [D; K] {
        let mut out = [D::from(0.0); K];
        self.f.eval_array(z, &mut out);
        out
    }

    #[inline]
    fn g<D: Scalar>(&self, z: &[D; K]) -> [D; K] {
        let mut out = [D::from(0.0); K];
        self.g.eval_array(z, &mut out);
        out
    }

    #[inline]
    fn h<D: Scalar>(&self, z: &[D; K]) -> D {
        let mut out = [D::from(0.0)];
        self.h.eval_array(z, &mut out);
        out[0]
    }

    #[inline]
    fn n(&self) -> usize {
        self.n + self.theta0.len()
    }
}

/// A filter of the joint state `z = [x; θ]` (of `K` entries) as an estimator of the plant's
/// `n` states in an array of `N`: `x̂ = z[..n]`, the rest 0. The parameter estimates stay
/// the filter's own.
#[derive(Debug)]
pub struct Joint<F, const K: usize> {
    filter: F,
    n: usize,
    /// The last estimate of `[x; θ]`, whose parameters [`Estimate::ahead`] carries the
    /// state with.
    last: [f64; K],
}

impl<F, const K: usize> Joint<F, K> {
    /// The filter `filter` of a plant of `n` states.
    pub fn new(filter: F, n: usize) -> Self {
        Self {
            filter,
            n,
            last: [0.0; K],
        }
    }
}

impl<F: Estimate<K>, const N: usize, const K: usize> Estimate<N> for Joint<F, K> {
    fn estimate(
        &mut self,
        m: &[f64; MAX_CHANNELS],
        u_prev: f64,
    ) -> Result<[f64; N], deadzone_core::Error> {
        let z = self.filter.estimate(m, u_prev)?;
        self.last = z;
        let mut x = [0.0; N];
        let n = self.n.min(N).min(K);
        x[..n].copy_from_slice(&z[..n]);
        Ok(x)
    }

    /// The plant's states carried with the parameters last estimated.
    fn ahead(&self, x: &[f64; N], inputs: &[f64]) -> [f64; N] {
        let n = self.n.min(N).min(K);
        let mut z = self.last;
        z[..n].copy_from_slice(&x[..n]);
        let z = self.filter.ahead(&z, inputs);
        let mut out = *x;
        out[..n].copy_from_slice(&z[..n]);
        out
    }

    fn reset(&mut self) {
        self.filter.reset();
        self.last = [0.0; K];
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use deadzone_core::rk4::rk4_step;
    use nalgebra::{Const, U1};
    use num_dual::{Derivative, DualSVec64, DualVec};

    use super::*;
    use crate::plant::{ArmParams, FlexArm, ModelPlant, UnitsSpec};
    use crate::robust::{arm_model, ParamModel, MAX_PARAMS};
    use crate::sensing::spec::Channel;
    use crate::sensing::{ChannelFunctions, Ekf, EkfSettings};

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    /// At `θ = θ̄` the joint model's `f`, `g`, `h` are the arm's, and `θ̇ = 0`.
    #[test]
    fn the_joint_model_is_the_plant_at_its_nominal_parameters() {
        let p = ArmParams::paper(0.07);
        let model = JointModel::new(&arm_model(&p), &names(&["I", "M", "b"])).unwrap();
        assert_eq!(model.nominal(), &[p.i, p.m, p.b]);
        let arm = FlexArm::new(p).unwrap();
        let x = [0.4, -0.3, 0.2, 0.9];
        let z = [x[0], x[1], x[2], x[3], p.i, p.m, p.b, 0.0, 0.0];
        let (f, g): ([f64; 9], [f64; 9]) = (model.f(&z), model.g(&z));
        let (fa, ga) = (arm.f(&x), arm.g(&x));
        for i in 0..4 {
            assert!((f[i] - fa[i]).abs() < 1e-12 && (g[i] - ga[i]).abs() < 1e-15);
        }
        assert_eq!(&f[4..], &[0.0; 5]);
        assert_eq!(&g[4..], &[0.0; 5]);
        assert_eq!(ControlAffine::<9>::h(&model, &z), x[0]);
        assert_eq!(ControlAffine::<9>::n(&model), 7);
    }

    /// The dual numbers the filter seeds in `z` give `∂f/∂θ` equal to the identifier's
    /// independent `df_dtheta` (one pass per parameter), and `∂g/∂J = −1/J²` on the motor's
    /// row: a sign or a parameter mixed up fails.
    #[test]
    fn its_parameter_derivatives_are_exact() {
        let p = ArmParams::paper(0.07);
        let spec = arm_model(&p);
        let chosen = names(&["I", "M", "b", "J"]);
        let model = JointModel::new(&spec, &chosen).unwrap();
        let x = [0.4, -0.3, 0.2, 0.9];
        let z = [x[0], x[1], x[2], x[3], p.i, p.m, p.b, p.j];
        let seeded: [DualSVec64<8>; 8] = core::array::from_fn(|i| {
            DualVec::new(z[i], Derivative::derivative_generic(Const::<8>, U1, i))
        });
        let grad = |d: &DualSVec64<8>| d.eps.unwrap_generic(Const::<8>, U1);
        let (f, g) = (model.f(&seeded), model.g(&seeded));
        let mut reference = ParamModel::new(&spec, Some(&chosen)).unwrap();
        let mut df = [[0.0; 4]; MAX_PARAMS];
        reference.df_dtheta(&x, &mut df);
        for (j, dfj) in df.iter().take(4).enumerate() {
            for i in 0..4 {
                let got = grad(&f[i])[4 + j];
                assert!(
                    (got - dfj[i]).abs() <= 1e-12 * dfj[i].abs().max(1.0),
                    "∂f{i}/∂θ{j}"
                );
            }
        }
        assert!((grad(&g[3])[7] + 1.0 / (p.j * p.j)).abs() < 1e-9 / (p.j * p.j));
        assert_eq!(grad(&g[3])[4], 0.0);
    }

    /// A joint filter of a damped inertia `J ẍ = −b ẋ + u` read by a position encoder finds a
    /// 10 % error in `b` within 1 % in 5 s, where the prior says 0.5 ± 0.05.
    #[test]
    fn the_joint_filter_finds_a_parameter_error() {
        let spec = |b: f64| ModelSpec {
            name: "inertia".into(),
            states: None,
            f: names(&["x2", "-(b/J)*x2"]),
            g: names(&["0", "1/J"]).into(),
            h: "x1".into(),
            eta: vec![],
            params: BTreeMap::from([("b".to_string(), b), ("J".to_string(), 0.01)]),
            output: None,
            input: None,
            outputs: None,
            inputs: None,
            units: UnitsSpec::default(),
        };
        let truth = ModelPlant::new(&spec(0.55)).unwrap();
        let channels = [Channel {
            name: "encoder".into(),
            of: "x1".into(),
            state: Some(0),
            quantum: 1e-5,
            noise_sd: 0.0,
            bias: 0.0,
            delay: 0,
            rate: None,
        }];
        let nominal = spec(0.5);
        let functions = ChannelFunctions::new(&channels, &nominal).unwrap();
        let model = JointModel::new(&nominal, &names(&["b"])).unwrap();
        let ts = 1e-3;
        let settings = EkfSettings {
            x0: [0.0, 0.0, 0.5],
            p0_sd: [1e-3, 1e-3, 0.05],
            input_sd: 0.0,
            disturbance_sd: 0.0,
            state_sd: [0.0; 3],
            param_rel: 0.0,
            ts,
            substeps: 1,
        };
        let mut ekf = Ekf::<_, 3, 4>::new(model, functions, &channels, None, &settings).unwrap();
        let (mut x, mut u) = ([0.0f64; 2], 0.0);
        for k in 0..5000 {
            let mut m = [0.0; MAX_CHANNELS];
            m[0] = 1e-5 * (x[0] / 1e-5).round();
            let z = Estimate::<3>::estimate(&mut ekf, &m, u).unwrap();
            if k == 4999 {
                assert!((z[2] / 0.55 - 1.0).abs() < 0.01, "b̂ = {}", z[2]);
            }
            u = 0.02 * (2.0 * core::f64::consts::PI * k as f64 * ts).sin();
            x = rk4_step(
                |_, x| ControlAffine::<2>::dynamics(&truth, x, u),
                0.0,
                &x,
                ts,
            );
        }
    }
}
