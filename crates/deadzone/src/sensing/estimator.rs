//! The state estimators of `[estimator]` (docs/sensing.md, "Estimators"): what the
//! controller reads in place of `x_k`, from the channels' readings and the command applied.

use deadzone_core::estimator::{Difference, Kalman};
use deadzone_core::rk4::rk4_step;
use nalgebra::{Const, U1};
use num_dual::{Derivative, DualSVec64, DualVec};

use super::channels::{ChannelFunctions, MAX_CHANNELS};
use crate::plant::ControlAffine;
use crate::scenario::Channel;

/// The difference estimator: each channel over a state gives that state as read, and the
/// state named by its `rate` by the filtered backward difference of the readings
/// ([`Difference`]).
#[derive(Debug, Clone)]
pub struct DifferenceEstimator<const N: usize> {
    parts: Vec<DifferencePart>,
}

/// One channel over a state: its index, the state, and the state of its rate with the
/// filter that estimates it.
#[derive(Debug, Clone)]
struct DifferencePart {
    channel: usize,
    state: usize,
    rate: Option<(usize, Difference<f64>)>,
}

impl<const N: usize> DifferenceEstimator<N> {
    /// The estimator of `channels` at `ω_f` \[rad/s\] and `T_s` \[s\].
    pub fn new(channels: &[Channel], omega_f: f64, ts: f64) -> Result<Self, deadzone_core::Error> {
        let mut parts = Vec::new();
        for (i, c) in channels.iter().enumerate() {
            if let Some(state) = c.state {
                let rate = match c.rate {
                    Some(r) => Some((r, Difference::new(omega_f, ts)?)),
                    None => None,
                };
                parts.push(DifferencePart {
                    channel: i,
                    state,
                    rate,
                });
            }
        }
        Ok(Self { parts })
    }

    /// `x̂_k` from the readings `m_k`.
    pub fn estimate(&mut self, m: &[f64; MAX_CHANNELS]) -> [f64; N] {
        let mut x = [0.0; N];
        for p in &mut self.parts {
            x[p.state] = m[p.channel];
            if let Some((r, d)) = &mut p.rate {
                x[*r] = d.update(m[p.channel]);
            }
        }
        x
    }

    /// Back to the state before the first reading.
    pub fn reset(&mut self) {
        for p in &mut self.parts {
            if let Some((_, d)) = &mut p.rate {
                d.reset();
            }
        }
    }
}

/// The extended Kalman filter on the nominal plant `ẋ = f(x) + g(x)u`:
///
/// ```text
/// predict   x̂⁻_k = RK4 of the nominal model from x̂_{k−1} over T_s, with û_{k−1} held
///           Φ = I + A T_s + (A T_s)²/2,   A = ∂(f + g û_{k−1})/∂x at x̂_{k−1} (exact, dual numbers)
///           Q = (T_s σ_u)² g gᵀ + diag(σ_x²)
/// update    every channel, H_i = ∂c_i/∂x at x̂⁻_k (exact), r_i = noise_sd² + q²/12
/// ```
///
/// `û_{k−1}` is the input the controller believes the plant received over `[t_{k−1}, t_k)`:
/// the command its drive applied, through a deadzone of its current width estimates. `σ_u`
/// is the size of what it does not know of that input (`[estimator] input_sd`), `σ_x` the
/// process noise of each state. The first update is at `k = 0`, from `x̂₀ = x(0)` with
/// covariance `diag(p0²)`.
#[derive(Debug, Clone)]
pub struct Ekf<'a, Q, const N: usize> {
    model: &'a Q,
    channels: ChannelFunctions,
    kalman: Kalman<f64, N>,
    x0: [f64; N],
    p0: [[f64; N]; N],
    r: [f64; MAX_CHANNELS],
    input_var: f64,
    state_var: [f64; N],
    ts: f64,
    substeps: usize,
    started: bool,
}

/// The settings of an [`Ekf`].
#[derive(Debug, Clone, Copy)]
pub struct EkfSettings<const N: usize> {
    /// `x̂₀`.
    pub x0: [f64; N],
    /// The standard deviation of `x̂₀`, per state.
    pub p0_sd: [f64; N],
    /// `σ_u` \[units of `u`\].
    pub input_sd: f64,
    /// `σ_x`, per state and period.
    pub state_sd: [f64; N],
    /// `T_s` \[s\].
    pub ts: f64,
    /// RK4 steps a period.
    pub substeps: usize,
}

impl<'a, Q: ControlAffine<N>, const N: usize> Ekf<'a, Q, N> {
    /// The filter on `model` (the nominal plant) with the controller's model of the
    /// channels (`functions`, over the nominal parameters) and their settings `channels`.
    pub fn new(
        model: &'a Q,
        functions: ChannelFunctions,
        channels: &[Channel],
        s: &EkfSettings<N>,
    ) -> Result<Self, deadzone_core::Error> {
        let p0 = diagonal(&s.p0_sd.map(|v| v * v));
        let mut r = [1.0; MAX_CHANNELS];
        for (ri, c) in r.iter_mut().zip(channels) {
            *ri = c.variance();
        }
        Ok(Self {
            model,
            channels: functions,
            kalman: Kalman::new(s.x0, p0)?,
            x0: s.x0,
            p0,
            r,
            input_var: s.input_sd * s.input_sd,
            state_var: s.state_sd.map(|v| v * v),
            ts: s.ts,
            substeps: s.substeps.max(1),
            started: false,
        })
    }

    /// `x̂_k` from the readings `m_k`, the input `u_prev` believed applied over
    /// `[t_{k−1}, t_k)` (unused at `k = 0`).
    pub fn estimate(
        &mut self,
        m: &[f64; MAX_CHANNELS],
        u_prev: f64,
    ) -> Result<[f64; N], deadzone_core::Error> {
        if self.started {
            self.predict(u_prev);
        }
        self.started = true;
        let x = *self.kalman.state();
        let c = self.channels.eval(&seeded(&x));
        let mut residual = [0.0; MAX_CHANNELS];
        let mut h = [[0.0; N]; MAX_CHANNELS];
        for i in 0..self.channels.count() {
            residual[i] = m[i] - c[i].re;
            h[i] = gradient(&c[i]);
        }
        self.kalman.update(&residual, &h, &self.r)?;
        Ok(*self.kalman.state())
    }

    fn predict(&mut self, u: f64) {
        let x = *self.kalman.state();
        let h = self.ts / self.substeps as f64;
        let mut next = x;
        for j in 0..self.substeps {
            next = rk4_step(|_, x| self.model.dynamics(x, u), j as f64 * h, &next, h);
        }
        let xd = seeded(&x);
        let (f, g) = (self.model.f(&xd), self.model.g(&xd));
        let mut phi = [[0.0; N]; N];
        let mut at = [[0.0; N]; N];
        for i in 0..N {
            let (df, dg) = (gradient(&f[i]), gradient(&g[i]));
            for j in 0..N {
                at[i][j] = (df[j] + u * dg[j]) * self.ts;
            }
        }
        for i in 0..N {
            for j in 0..N {
                let mut sq = 0.0;
                for l in 0..N {
                    sq += at[i][l] * at[l][j];
                }
                phi[i][j] = f64::from(u8::from(i == j)) + at[i][j] + 0.5 * sq;
            }
        }
        let gx = self.model.g(&x);
        let mut q = [[0.0; N]; N];
        let scale = self.ts * self.ts * self.input_var;
        for i in 0..N {
            for j in 0..N {
                q[i][j] = scale * gx[i] * gx[j];
            }
            q[i][i] += self.state_var[i];
        }
        self.kalman.predict(next, &phi, &q);
    }

    /// The covariance of the estimate.
    pub fn covariance(&self) -> &[[f64; N]; N] {
        self.kalman.covariance()
    }

    /// Back to `x̂₀`, `P₀`.
    pub fn reset(&mut self) {
        self.kalman.reset(self.x0, self.p0);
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

fn diagonal<const N: usize>(d: &[f64; N]) -> [[f64; N]; N] {
    core::array::from_fn(|i| core::array::from_fn(|j| if i == j { d[i] } else { 0.0 }))
}
