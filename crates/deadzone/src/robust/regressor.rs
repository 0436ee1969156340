//! The regressor of the width identifier for any control-affine plant (docs/robust.md,
//! section 1, "Width identification on any plant").
//!
//! For `ẋ = f(x; θ) + γ(θ) g₀(x) u` (the input field depends on the parameters through a
//! scalar factor) with `f` affine in `θ`, the nominal model `θ̄`, `ḡ = γ(θ̄) g₀`:
//!
//! ```text
//! û_meas = ḡᵀ(Δx/T_s − f̄)/‖ḡ‖²,   a_j = ḡᵀ ∂f/∂θ_j /‖ḡ‖²       (nominal θ̄)      (R7)
//! u = c₀ û_meas + Σ_j c_j a_j,     c₀ = γ(θ̄)/γ(θ),   c_j = −c₀ (θ_j − θ̄_j)          (R8)
//! φ = [û_meas, a_1, …, a_p]
//! ```
//!
//! exactly, on a hold interval where `u` is constant and `x` is measured at both ends (`Δx`
//! is the true change over the interval, `f̄`, `ḡ`, `∂f/∂θ` trapezoid averages of the
//! nominal model's over it: `O(T_s²)`). The identifier's (R4) then reads `v = φᵀc + dᵀX(v)`
//! with the prior `c = [1, 0, …, 0]`. A parameter that does not reach the input channel
//! (`ḡᵀ∂f/∂θ_j ≡ 0`, the arm's `I`, `M`, `L`, `g`) gives a zero column: with no forgetting
//! (`λ = 1`) and a diagonal prior its coefficient and covariance are never touched, so the
//! padding up to [`REGRESSORS`] entries and such columns are inert
//! (`tests::zero_columns_are_inert`).

use super::sensitivity::{ParamModel, MAX_PARAMS};
use crate::plant::ControlAffine;

/// The regressor's length: `û_meas` and up to [`MAX_PARAMS`] parameter columns. Fixed, so
/// one identifier type serves every plant (the unused entries are zero, see the module
/// documentation): a dispatch over the parameter count would multiply the simulator's
/// monomorphizations by up to 16 for a cost of `(P + 2)²` multiplications a step, which the
/// fixed size pays instead (about 300 at `P = 16`, against the RK4 steps of the plant).
pub const REGRESSORS: usize = MAX_PARAMS + 1;

/// The nominal model's `f`, `g` and `∂f/∂θ` at one control instant.
#[derive(Debug, Clone, Copy)]
struct Point<const N: usize> {
    x: [f64; N],
    f: [f64; N],
    g: [f64; N],
    df: [[f64; N]; MAX_PARAMS],
}

/// The regressor (R7) from successive control instants.
#[derive(Debug, Clone)]
pub struct InputRegressor<const N: usize> {
    model: ParamModel,
    prev: Option<Point<N>>,
}

impl<const N: usize> InputRegressor<N> {
    /// A regressor with the parameter derivatives of `model` (the nominal plant's).
    pub fn new(model: ParamModel) -> Self {
        Self { model, prev: None }
    }

    /// Forgets the previous instant (a new run).
    pub fn reset(&mut self) {
        self.prev = None;
    }

    /// The regressor `φ` of the hold interval that ends at `x` (measured at step `step`,
    /// `ts` after the previous call), from the nominal plant `nominal`; zeros at the first
    /// call of a run.
    pub fn observe<P: ControlAffine<N>>(
        &mut self,
        nominal: &P,
        x: &[f64; N],
        ts: f64,
        step: usize,
    ) -> Result<[f64; REGRESSORS], deadzone_core::Error> {
        let mut now = Point {
            x: *x,
            f: nominal.f(x),
            g: nominal.g(x),
            df: [[0.0; N]; MAX_PARAMS],
        };
        self.model.df_dtheta(x, &mut now.df);
        let phi = match &self.prev {
            None => [0.0; REGRESSORS],
            Some(prev) => regressor(prev, &now, ts, self.model.count())
                .ok_or(deadzone_core::Error::ZeroInputField { step })?,
        };
        self.prev = Some(now);
        Ok(phi)
    }

    /// The names of the parameter columns `a_1 … a_p` of `φ`.
    pub fn params(&self) -> impl Iterator<Item = &str> {
        self.model.chosen()
    }
}

/// (R7) over the interval from `a` to `b`; `None` when `‖ḡ‖ = 0`.
fn regressor<const N: usize>(
    a: &Point<N>,
    b: &Point<N>,
    ts: f64,
    p: usize,
) -> Option<[f64; REGRESSORS]> {
    let g: [f64; N] = core::array::from_fn(|i| 0.5 * (a.g[i] + b.g[i]));
    let g2: f64 = g.iter().map(|v| v * v).sum();
    if g2.is_nan() || g2 <= 0.0 {
        return None;
    }
    let mut phi = [0.0; REGRESSORS];
    let mut meas = 0.0;
    for i in 0..N {
        meas += g[i] * ((b.x[i] - a.x[i]) / ts - 0.5 * (a.f[i] + b.f[i]));
    }
    phi[0] = meas / g2;
    for j in 0..p {
        let mut s = 0.0;
        for i in 0..N {
            s += g[i] * 0.5 * (a.df[j][i] + b.df[j][i]);
        }
        phi[1 + j] = s / g2;
    }
    Some(phi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{ModelPlant, ModelSpec, UnitsSpec};
    use deadzone_core::InputRegression;

    /// `ẋ₁ = x₂`, `ẋ₂ = −a x₁ − c x₂ + e + k u`: affine in `a`, `c`, `e`; `g` scaled by `k`.
    fn plant(a: f64, c: f64, e: f64, k: f64) -> ModelSpec {
        ModelSpec {
            name: "lin".into(),
            states: None,
            f: vec!["x2".into(), "-a*x1 - c*x2 + e".into()],
            g: vec!["0".to_string(), "k".into()].into(),
            h: "x1".into(),
            eta: vec![],
            params: [("a", a), ("c", c), ("e", e), ("k", k)]
                .into_iter()
                .map(|(n, v)| (n.to_string(), v))
                .collect(),
            output: None,
            input: None,
            outputs: None,
            inputs: None,
            units: UnitsSpec::default(),
        }
    }

    /// One exact hold interval of the linear plant (a fine RK4, error far below the test's
    /// tolerance): its state at the end.
    fn hold(p: &ModelPlant, x: [f64; 2], u: f64, ts: f64) -> [f64; 2] {
        let mut x = x;
        let h = ts / 200.0;
        for _ in 0..200 {
            x = deadzone_core::rk4::rk4_step(|_, x| p.dynamics(x, u), 0.0, &x, h);
        }
        x
    }

    /// On a plant affine in θ, `u = φᵀc` with `c₀ = k̄/k`, `c_j = −c₀(θ_j − θ̄_j)` (R8) to the
    /// trapezoid rule's `O(T_s²)`; a flipped sign of `f̄` in `û_meas` (or of `c_j`) breaks it.
    #[test]
    fn exact_on_a_plant_affine_in_theta() {
        let (nom, tru) = (plant(4.0, 0.5, 0.0, 2.0), plant(4.4, 0.45, 0.3, 2.2));
        let (pn, pt) = (
            ModelPlant::new(&nom).unwrap(),
            ModelPlant::new(&tru).unwrap(),
        );
        let mut r = InputRegressor::<2>::new(ParamModel::new(&nom, None).unwrap());
        let names: Vec<&str> = r.params().collect();
        assert_eq!(names, ["a", "c", "e", "k"]);
        let c0 = 2.0 / 2.2;
        // a, c, e enter f affinely; k enters g only: its column is zero.
        let c = [c0, -c0 * 0.4, -c0 * -0.05, -c0 * 0.3, 0.0];
        let ts = 1e-3;
        let mut x = [0.3, -0.2];
        r.observe(&pn, &x, ts, 0).unwrap();
        let mut worst: f64 = 0.0;
        for k in 1..200 {
            let u = (k as f64 * 0.05).sin() * 3.0;
            x = hold(&pt, x, u, ts);
            let phi = r.observe(&pn, &x, ts, k).unwrap();
            assert_eq!(phi[4], 0.0, "k does not enter f");
            assert!(phi[5..].iter().all(|v| *v == 0.0));
            let model: f64 = (0..5).map(|j| phi[j] * c[j]).sum();
            worst = worst.max((model - u).abs());
        }
        assert!(worst < 1e-5, "u = φᵀc misses by {worst}");
        // Flipped signs of the coefficients c_j (θ̂ − θ̄ instead of θ̄ − θ̂) miss u.
        let cflip = [c0, c0 * 0.4, c0 * -0.05, c0 * 0.3, 0.0];
        let x1 = hold(&pt, x, 1.0, ts);
        let phi = r.observe(&pn, &x1, ts, 300).unwrap();
        let model: f64 = (0..5).map(|j| phi[j] * cflip[j]).sum();
        assert!((model - 1.0).abs() > 1e-2, "{model}");
    }

    /// The sign of `f̄` in `û_meas`: at rest at a point where `f ≠ 0` with `u` chosen so that
    /// `Δx = (f + g u) T_s`, `û_meas = u` only with `−f̄`.
    #[test]
    fn drift_enters_with_a_minus_sign() {
        let nom = plant(4.0, 0.5, 1.0, 2.0);
        let pn = ModelPlant::new(&nom).unwrap();
        let mut r = InputRegressor::<2>::new(ParamModel::new(&nom, None).unwrap());
        let ts = 1e-3;
        let x = [0.0, 0.0];
        r.observe(&pn, &x, ts, 0).unwrap();
        let u = 0.7;
        let x1 = hold(&pn, x, u, ts);
        let phi = r.observe(&pn, &x1, ts, 1).unwrap();
        // ẋ₂ ≈ e + k u = 1 + 1.4 along the interval: û_meas recovers u, not u + 2e/k.
        assert!((phi[0] - u).abs() < 1e-3, "{}", phi[0]);
    }

    /// Zero columns (a parameter outside the input channel, and the padding) leave their
    /// coefficients and covariance untouched, and the widths are identified all the same.
    #[test]
    fn zero_columns_are_inert() {
        let mut id = InputRegression::<f64, REGRESSORS>::new(
            core::array::from_fn(|j| if j == 0 { 1.0 } else { 0.0 }),
            [0.0; 2],
            [0.5; 2],
        )
        .unwrap()
        .covariance([1e4; REGRESSORS], [1e4; 2])
        .unwrap();
        for k in 0..400 {
            let t = k as f64 * 0.1;
            let (m, a) = (t.sin() * 2.0, (0.7 * t).cos());
            let u = 1.1 * m - 0.3 * a;
            let v = if u >= 0.0 { u + 0.3 } else { u - 0.1 };
            let mut phi = [0.0; REGRESSORS];
            phi[0] = m;
            phi[2] = a;
            id.update(v, phi).unwrap();
        }
        let c = id.coefficients();
        assert!(
            (c[0] - 1.1).abs() < 1e-6 && (c[2] + 0.3).abs() < 1e-6,
            "{c:?}"
        );
        assert_eq!(c[1], 0.0);
        assert!(c[3..].iter().all(|v| *v == 0.0));
        let d = id.dhat();
        assert!(
            (d[0] - 0.3).abs() < 1e-6 && (d[1] - 0.1).abs() < 1e-6,
            "{d:?}"
        );
    }

    #[test]
    fn a_vanishing_input_field_is_an_error() {
        let nom = plant(4.0, 0.5, 1.0, 0.0);
        let pn = ModelPlant::new(&nom).unwrap();
        let mut r = InputRegressor::<2>::new(ParamModel::new(&nom, None).unwrap());
        r.observe(&pn, &[0.0; 2], 1e-3, 0).unwrap();
        assert_eq!(
            r.observe(&pn, &[0.0; 2], 1e-3, 1),
            Err(deadzone_core::Error::ZeroInputField { step: 1 })
        );
    }
}
