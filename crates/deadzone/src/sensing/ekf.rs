//! The extended Kalman filter of `[estimator] kind = "ekf"` (docs/sensing.md, "The extended
//! Kalman filter"): the nominal plant model (or the plant with parameters as states,
//! [`super::joint`]) with an input disturbance state, its Jacobians exact by dual numbers,
//! the numerics of [`deadzone_core::estimator::Kalman`].

use deadzone_core::estimator::Kalman;
use deadzone_core::rk4::rk4_step;
use nalgebra::{Const, U1};
use num_dual::{Derivative, DualSVec64, DualVec};

use super::channels::{ChannelFunctions, MAX_CHANNELS};
use super::spec::Channel;
use crate::plant::ControlAffine;
use crate::robust::{ParamModel, MAX_PARAMS};

/// A state estimator behind a trait object, so that a run's controller type does not depend
/// on the estimator's own sizes.
pub trait Estimate<const N: usize> {
    /// `x̂_k` from the readings `m_k` and the input `u_prev` the controller believes the plant
    /// received over `[t_{k−1}, t_k)` (unused at `k = 0`).
    fn estimate(
        &mut self,
        m: &[f64; MAX_CHANNELS],
        u_prev: f64,
    ) -> Result<[f64; N], deadzone_core::Error>;

    /// `x` carried by the estimator's model over one control period per entry of `inputs`,
    /// each held over its period: the state at the instant the command computed now will
    /// act on, behind a drive whose commands `inputs` are in flight (the believed inputs,
    /// docs/sensing.md, "The drive's delay, predicted"). The default, for an estimator
    /// without a model of the input, is `x` itself.
    fn ahead(&self, x: &[f64; N], inputs: &[f64]) -> [f64; N] {
        let _ = inputs;
        *x
    }

    /// Back to the state before the first reading.
    fn reset(&mut self);
}

impl<const N: usize> core::fmt::Debug for dyn Estimate<N> + '_ {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("dyn Estimate")
    }
}

/// The settings of an [`Ekf`].
#[derive(Debug, Clone, Copy)]
pub struct EkfSettings<const N: usize> {
    /// `x̂₀`.
    pub x0: [f64; N],
    /// The standard deviation of `x̂₀`, per state.
    pub p0_sd: [f64; N],
    /// `σ_u`: the input noise, white from period to period \[units of `u`\].
    pub input_sd: f64,
    /// `σ_δ`: the change of the input disturbance a period \[units of `u`\].
    pub disturbance_sd: f64,
    /// `σ_x`, per state and period.
    pub state_sd: [f64; N],
    /// `σ_θ`: the relative uncertainty of every plant parameter (0: none).
    pub param_rel: f64,
    /// `T_s` \[s\].
    pub ts: f64,
    /// RK4 steps a period.
    pub substeps: usize,
}

/// The extended Kalman filter on the nominal plant `ẋ = f(x) + g(x)(u + δ)`, with the
/// input disturbance `δ` (what the controller does not know of the input: the error of its
/// deadzone inverse, model error seen at the input) a random walk. Its state is
/// `z = [x; δ]`, of `E = N + 1` entries:
///
/// ```text
/// predict   x̂⁻_k = RK4 of the nominal model from x̂_{k−1} over T_s, with û_{k−1} + δ̂ held
///           A = ∂(f + g (û + δ̂))/∂x at x̂_{k−1} (exact, dual numbers)
///           Φ = [ I + A T_s + (A T_s)²/2    T_s (I + A T_s/2) g ]       δ̂⁻_k = δ̂_{k−1}
///               [ 0                          1                  ]
///           Q = [ (T_s σ_u)² g gᵀ + diag(σ_x²)   0   ]
///               [ 0                               σ_δ² ]
/// update    every channel, H_i = [∂c_i/∂x at x̂⁻_k, 0] (exact), r_i = noise_sd² + q²/12
/// ```
///
/// `û_{k−1}` is the input the controller believes the plant received over `[t_{k−1}, t_k)`:
/// the command its drive applied, through a deadzone of its current width estimates. The
/// disturbance state gives the filter integral action on the input: without it a wrong
/// width estimate biases `x̂` towards the motion the controller expects, and an identifier
/// regressing on `x̂` confirms its own estimate. The first update is at `k = 0`, from
/// `x̂₀ = x(0)`, `δ̂₀ = 0` with covariance `diag(p0², σ_δ²)`.
#[derive(Clone)]
pub struct Ekf<Q, const N: usize, const E: usize> {
    model: Q,
    channels: ChannelFunctions,
    kalman: Kalman<f64, E>,
    z0: [f64; E],
    p0: [[f64; E]; E],
    r: [f64; MAX_CHANNELS],
    input_var: f64,
    disturbance_var: f64,
    state_var: [f64; N],
    /// The model's `∂f/∂θ` and the standard deviation of each parameter.
    params: Option<(ParamModel, [f64; MAX_PARAMS])>,
    ts: f64,
    substeps: usize,
    started: bool,
}

impl<Q: ControlAffine<N>, const N: usize, const E: usize> Ekf<Q, N, E> {
    /// The filter on `model` (the nominal plant, or the plant with parameters as states of
    /// [`JointModel`](super::JointModel)) with the controller's model of the
    /// channels (`functions`, over the nominal parameters) and their settings `channels`.
    /// `E` must be `N + 1`.
    pub fn new(
        model: Q,
        functions: ChannelFunctions,
        channels: &[Channel],
        params: Option<ParamModel>,
        s: &EkfSettings<N>,
    ) -> Result<Self, deadzone_core::Error> {
        if E != N + 1 {
            return Err(deadzone_core::Error::InvalidParameter {
                field: "E",
                expected: "N + 1 (the states and the input disturbance)",
                value: E as f64,
            });
        }
        let mut z0 = [0.0; E];
        z0[..N].copy_from_slice(&s.x0);
        let disturbance_var = s.disturbance_sd * s.disturbance_sd;
        let p0 = core::array::from_fn(|i| {
            core::array::from_fn(|j| match (i == j, i < N) {
                (true, true) => s.p0_sd[i] * s.p0_sd[i],
                (true, false) => disturbance_var,
                _ => 0.0,
            })
        });
        let mut r = [1.0; MAX_CHANNELS];
        for (ri, c) in r.iter_mut().zip(channels) {
            *ri = c.variance();
        }
        Ok(Self {
            model,
            channels: functions,
            kalman: Kalman::new(z0, p0)?,
            z0,
            p0,
            r,
            input_var: s.input_sd * s.input_sd,
            disturbance_var,
            state_var: s.state_sd.map(|v| v * v),
            params: params.filter(|_| s.param_rel > 0.0).map(|m| {
                let mut sd = [0.0; MAX_PARAMS];
                for (j, v) in m.chosen_values().enumerate() {
                    sd[j] = s.param_rel * if v == 0.0 { 1.0 } else { v.abs() };
                }
                (m, sd)
            }),
            ts: s.ts,
            substeps: s.substeps.max(1),
            started: false,
        })
    }

    /// The estimate `x̂`.
    pub fn state(&self) -> [f64; N] {
        core::array::from_fn(|i| self.kalman.state()[i])
    }

    /// The input disturbance estimate `δ̂` \[units of `u`\].
    pub fn disturbance(&self) -> f64 {
        self.kalman.state()[N]
    }

    /// The covariance of `[x̂; δ̂]`.
    pub fn covariance(&self) -> &[[f64; E]; E] {
        self.kalman.covariance()
    }

    /// The model's step over one period from `x` with the input `u` held, and the transition
    /// Jacobian `Φ` of `[x; δ]` there (the `predict` of [`Ekf`]'s documentation).
    fn transition(&self, x: &[f64; N], u: f64) -> ([f64; N], [[f64; E]; E]) {
        let next = self.flow(x, u);
        let xd = seeded(x);
        let (f, g) = (self.model.f(&xd), self.model.g(&xd));
        let gx: [f64; N] = core::array::from_fn(|i| g[i].re);
        let mut at = [[0.0; N]; N];
        for i in 0..N {
            let (df, dg) = (gradient(&f[i]), gradient(&g[i]));
            for j in 0..N {
                at[i][j] = (df[j] + u * dg[j]) * self.ts;
            }
        }
        let mut phi = [[0.0; E]; E];
        for i in 0..N {
            let mut ag = 0.0;
            for j in 0..N {
                let mut sq = 0.0;
                for l in 0..N {
                    sq += at[i][l] * at[l][j];
                }
                phi[i][j] = f64::from(u8::from(i == j)) + at[i][j] + 0.5 * sq;
                ag += at[i][j] * gx[j];
            }
            phi[i][N] = self.ts * (gx[i] + 0.5 * ag);
        }
        phi[N][N] = 1.0;
        (next, phi)
    }

    /// The model's RK4 step over one period (in `substeps`) from `x`, the input `u` held.
    fn flow(&self, x: &[f64; N], u: f64) -> [f64; N] {
        let h = self.ts / self.substeps as f64;
        let mut next = *x;
        for j in 0..self.substeps {
            next = rk4_step(|_, x| self.model.dynamics(x, u), j as f64 * h, &next, h);
        }
        next
    }

    fn predict(&mut self, u_believed: f64) {
        let x = self.state();
        let u = u_believed + self.disturbance();
        let (next, phi) = self.transition(&x, u);
        let gx = self.model.g(&x);
        let mut q = [[0.0; E]; E];
        let scale = self.ts * self.ts * self.input_var;
        for i in 0..N {
            for j in 0..N {
                q[i][j] = scale * gx[i] * gx[j];
            }
            q[i][i] += self.state_var[i];
        }
        q[N][N] = self.disturbance_var;
        if let Some((model, sd)) = &mut self.params {
            let mut df = [[0.0; N]; MAX_PARAMS];
            model.df_dtheta(&x, &mut df);
            for (dfj, sdj) in df.iter().zip(sd.iter()) {
                let s2 = (self.ts * sdj).powi(2);
                for i in 0..N {
                    for j in 0..N {
                        q[i][j] += s2 * dfj[i] * dfj[j];
                    }
                }
            }
        }
        let mut z = [0.0; E];
        z[..N].copy_from_slice(&next);
        z[N] = self.disturbance();
        self.kalman.predict(z, &phi, &q);
    }
}

impl<Q: ControlAffine<N>, const N: usize, const E: usize> Estimate<N> for Ekf<Q, N, E> {
    fn estimate(
        &mut self,
        m: &[f64; MAX_CHANNELS],
        u_prev: f64,
    ) -> Result<[f64; N], deadzone_core::Error> {
        if self.started {
            self.predict(u_prev);
        }
        self.started = true;
        let c = self.channels.eval(&seeded(&self.state()));
        let mut residual = [0.0; MAX_CHANNELS];
        let mut h = [[0.0; E]; MAX_CHANNELS];
        for i in 0..self.channels.count() {
            residual[i] = m[i] - c[i].re;
            h[i][..N].copy_from_slice(&gradient(&c[i]));
        }
        let count = self.channels.count();
        self.kalman
            .update_channels(&residual[..count], &h[..count], &self.r[..count])?;
        Ok(self.state())
    }

    /// `x` carried over the inputs by the filter's model with its input disturbance `δ̂`
    /// added: `x ← RK4(f + g (u_j + δ̂))` over each period.
    fn ahead(&self, x: &[f64; N], inputs: &[f64]) -> [f64; N] {
        let d = self.disturbance();
        inputs.iter().fold(*x, |x, u| self.flow(&x, u + d))
    }

    fn reset(&mut self) {
        self.kalman.reset(self.z0, self.p0);
        self.started = false;
    }
}

/// `x` as dual numbers, component `i` with the unit derivative `e_i`.
fn seeded<const N: usize>(x: &[f64; N]) -> [DualSVec64<N>; N] {
    core::array::from_fn(|i| DualVec::new(x[i], Derivative::derivative_generic(Const::<N>, U1, i)))
}

/// The gradient carried by a dual number of [`seeded`].
fn gradient<const N: usize>(d: &DualSVec64<N>) -> [f64; N] {
    let v = d.eps.unwrap_generic(Const::<N>, U1);
    core::array::from_fn(|j| v[j])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{ArmParams, FlexArm};
    use crate::robust::arm_model;

    /// `Φ` against central differences of the model's step: in `x` (the second-order
    /// `I + AT + (AT)²/2`) and in the disturbance `δ` (`T(I + AT/2)g`). A flipped sign in
    /// either block, or `g` left out, is far outside the tolerance.
    #[test]
    fn the_transition_jacobian_is_the_steps_derivative() {
        let params = ArmParams::paper(0.07);
        let arm = FlexArm::new(params).unwrap();
        let channels = [Channel {
            name: "encoder".into(),
            of: "x1".into(),
            state: Some(0),
            quantum: 0.0,
            noise_sd: 0.0,
            bias: 0.0,
            delay: 0,
            rate: None,
        }];
        let functions = ChannelFunctions::new(&channels, &arm_model(&params)).unwrap();
        let settings = EkfSettings {
            x0: [0.0; 4],
            p0_sd: [1e-3; 4],
            input_sd: 0.0,
            disturbance_sd: 1e-3,
            state_sd: [0.0; 4],
            param_rel: 0.0,
            ts: 1e-3,
            substeps: 2,
        };
        let ekf = Ekf::<_, 4, 5>::new(&arm, functions, &channels, None, &settings).unwrap();
        let (x, u, h) = ([0.4, -0.3, 0.2, 0.5], 0.7, 1e-6);
        let (_, phi) = ekf.transition(&x, u);
        for j in 0..5 {
            let step = |s: f64| {
                let (mut xs, mut us) = (x, u);
                if j < 4 {
                    xs[j] += s;
                } else {
                    us += s;
                }
                ekf.transition(&xs, us).0
            };
            let (plus, minus) = (step(h), step(-h));
            for i in 0..4 {
                let fd = (plus[i] - minus[i]) / (2.0 * h);
                assert!(
                    (phi[i][j] - fd).abs() < 1e-6,
                    "phi[{i}][{j}] = {} against {fd}",
                    phi[i][j]
                );
            }
        }
        assert_eq!(phi[4], [0.0, 0.0, 0.0, 0.0, 1.0]);
    }
}
