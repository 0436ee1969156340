//! The closed loop of a square plant: [`simulate`] one condition (`nodz`, `dz`, `dzcomp`)
//! with the core's [`SquareController`], sampled exactly as the single-input run of
//! docs/scenario.md §4: at every control instant the normal form at `x_k`, one controller
//! step, `u_k = N(v_k)` per input, then RK4 over the period with `u_k` held.
//!
//! A loop of its own rather than [`crate::sim::Simulation`]: that simulator is built around
//! one input (its `ControlLaw` returns one `w`, `v`, its `Linearization` one `α`, `β`, its
//! recorders one column of each), and a square plant changes every one of those types. What
//! generalizes is reused: the core's [`rk4_step`], the [`Sine`] references, [`SimConfig`]'s
//! period and sub-steps, and the [`SimError`] / [`Failure`] a run stops with.
//!
//! The plant and the reference models are integrated as the stacked `[x; z_m,1; …; z_m,m]`
//! of docs/scenario.md: with `u_k` held, neither part enters the other's derivative, so one
//! RK4 step of the stack is, component for component, one RK4 step of `x` and one of the
//! stacked `z_m` (the same stage times, the same arithmetic); the loop takes them apart.
//! Nothing is allocated after the recorder's columns are reserved.

use deadzone_core::rk4::rk4_step;
use deadzone_core::{Deadzone, Mode, SquareController, SquareMeasurement, WidthEstimator};

use crate::scenario::Condition;
use crate::sim::{Component, Failure, Reference, SimConfig, SimError, Sine};
use crate::trajectory::Trajectory;

use super::compiled::CompiledNormalForm;
use super::design::SquareDesign;
use super::normal_form::normal_form_into;
use super::plant::SquarePlant;

/// The record of a square plant's run: row `k` holds `t_k`, `x_k`, every `y_i`, `z_m1,i` and
/// the `w_j`, `v_j`, `u_j`, `d̂_j` that act during `[t_k, t_{k+1})`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SquareTrajectory {
    /// Control period `T_s` \[s\].
    pub ts: f64,
    /// `t_k` \[s\].
    pub t: Vec<f64>,
    /// `x_k`, one column per state.
    pub x: Vec<Vec<f64>>,
    /// `y_i = h_i(x_k)`, one column per output.
    pub y: Vec<Vec<f64>>,
    /// `z_m1,i`, one column per output.
    pub zm1: Vec<Vec<f64>>,
    /// `w_j`, one column per input.
    pub w: Vec<Vec<f64>>,
    /// `v_j`, one column per input.
    pub v: Vec<Vec<f64>>,
    /// `u_j`, one column per input.
    pub u: Vec<Vec<f64>>,
    /// `[d̂₊, d̂₋]` of input `j`.
    pub dhat: Vec<[Vec<f64>; 2]>,
}

impl SquareTrajectory {
    fn with_capacity(n: usize, m: usize, ts: f64, rows: usize) -> Self {
        let cols = |k: usize| (0..k).map(|_| Vec::with_capacity(rows)).collect();
        Self {
            ts,
            t: Vec::with_capacity(rows),
            x: cols(n),
            y: cols(m),
            zm1: cols(m),
            w: cols(m),
            v: cols(m),
            u: cols(m),
            dhat: (0..m)
                .map(|_| [Vec::with_capacity(rows), Vec::with_capacity(rows)])
                .collect(),
        }
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether no row was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Output `i` with input `i` as a single-input [`Trajectory`] (`y`, `z_m1` of output
    /// `i`; `w`, `v`, `u`, `d̂` of input `i`; every state): what [`Metrics`](crate::Metrics)
    /// and the case figure read, one channel at a time.
    pub fn channel(&self, i: usize) -> Trajectory {
        Trajectory {
            ts: self.ts,
            t: self.t.clone(),
            x: self.x.clone(),
            y: self.y[i].clone(),
            zm1: self.zm1[i].clone(),
            w: self.w[i].clone(),
            v: self.v[i].clone(),
            u: self.u[i].clone(),
            dhat: self.dhat[i].clone(),
            ztilde: Vec::new(),
        }
    }
}

/// A square plant's run that stopped early: when, where, why, and the rows before.
pub type SquareSimError = SimError<deadzone_core::Error, SquareTrajectory>;

/// Runs `condition` of `design` on `plant` for `config.steps` control periods, with `M`
/// inputs (the plant's `m`) and chains of at most `N` coordinates in all. The plant has the
/// deadzones of `design.inputs[j].d_true` under `dz` and `dzcomp`; the controller adapts
/// under `dzcomp` only.
///
/// Stops with a [`SquareSimError`] keeping every row before it when the controller refuses a
/// step (a singular `A(x)`: [`deadzone_core::Error::SingularDecoupling`]), or a state of the
/// plant or of a reference model is not finite or leaves `±config.state_bound`.
///
/// # Panics
/// If `design` has not `M` outputs and inputs, or `M` exceeds the plant's `MP`.
pub fn simulate<P: SquarePlant<N, MP>, const N: usize, const MP: usize, const M: usize>(
    plant: &P,
    design: &SquareDesign,
    condition: Condition,
    config: &SimConfig,
) -> Result<SquareTrajectory, Box<SquareSimError>> {
    assert!(design.outputs.len() == M && design.inputs.len() == M && M <= MP);
    let n = plant.n();
    let rho: [usize; M] = core::array::from_fn(|i| design.outputs[i].rho);
    let mut f = [0.0; N];
    let mut pb = [0.0; N];
    let mut zm = [0.0; N];
    let mut start = [0usize; M];
    let mut at = 0;
    for (i, o) in design.outputs.iter().enumerate() {
        start[i] = at;
        f[at..at + o.rho].copy_from_slice(&o.f);
        pb[at..at + o.rho].copy_from_slice(&o.pb);
        zm[at..at + o.rho].copy_from_slice(&o.zm0);
        at += o.rho;
    }
    let sines: [Sine; M] = core::array::from_fn(|i| design.outputs[i].sine());
    let adapt = condition == Condition::Dzcomp;
    let refuse = |e| stop(0, 0.0, &[], Failure::Controller(e), Default::default());
    let mut modes = [Mode::Off; M];
    if adapt {
        for (mode, input) in modes.iter_mut().zip(&design.inputs) {
            let mut est = WidthEstimator::new([input.gamma; 2], design.k_e).map_err(refuse)?;
            if let Some(d) = design.d_max {
                est = est.with_bounds(d).map_err(refuse)?;
            }
            *mode = Mode::Adaptive(est);
        }
    }
    let dhat0 = core::array::from_fn(|j| design.inputs[j].dhat0);
    let ctl = SquareController::<f64, M, N>::builder(rho, f, pb)
        .modes(modes)
        .dhat0(if adapt { dhat0 } else { [[0.0; 2]; M] })
        .pivot_min(design.pivot_min)
        .build();
    let mut ctl = ctl.map_err(refuse)?;
    let mut deadzones: [Option<Deadzone<f64>>; M] = [None; M];
    if condition != Condition::Nodz {
        for (dz, input) in deadzones.iter_mut().zip(&design.inputs) {
            let [dp, dm] = input.d_true;
            *dz = Some(Deadzone::new(dp, dm).map_err(refuse)?);
        }
    }
    let compiled = CompiledNormalForm::new(plant, &rho);
    let mut x = [0.0; N];
    x[..n].copy_from_slice(&design.x0[..n]);
    let (substeps, h) = config.rk4_steps();
    let mut rec = SquareTrajectory::with_capacity(n, M, config.ts, config.steps + 1);
    for k in 0..=config.steps {
        let t = k as f64 * config.ts;
        let mut m = SquareMeasurement {
            xi: [0.0; N],
            zm,
            a: [[0.0; M]; M],
            b: [0.0; M],
            r_d: core::array::from_fn(|i| sines[i].r_d(t)),
        };
        let a = |i: usize, j: usize, v| m.a[i][j] = v;
        match &compiled {
            Some(c) => c.eval(&x, &mut m.xi, &mut m.b, a),
            None => normal_form_into(plant, &x, &rho, &mut m.xi, &mut m.b, a),
        }
        let s = match ctl.step(&m, config.ts) {
            Ok(s) => s,
            Err(e) => return Err(stop(k, t, &x[..n], Failure::Controller(e), rec)),
        };
        let u: [f64; M] =
            core::array::from_fn(|j| deadzones[j].map_or(s.v[j], |d| d.apply(s.v[j])));
        rec.t.push(t);
        for (c, xi) in rec.x.iter_mut().zip(&x) {
            c.push(*xi);
        }
        for i in 0..M {
            rec.y[i].push(m.xi[start[i]]);
            rec.zm1[i].push(zm[start[i]]);
            rec.w[i].push(s.w[i]);
            rec.v[i].push(s.v[i]);
            rec.u[i].push(u[i]);
            rec.dhat[i][0].push(s.dhat[i][0]);
            rec.dhat[i][1].push(s.dhat[i][1]);
        }
        if k == config.steps {
            break;
        }
        for sub in 0..substeps {
            let t0 = t + sub as f64 * h;
            x = rk4_step(|_, x| plant.dynamics(x, &u), t0, &x, h);
            zm = rk4_step(|t, z| model_rate(&f, &rho, &sines, z, t), t0, &zm, h);
        }
        let (k1, t1) = (k + 1, (k + 1) as f64 * config.ts);
        let bad = |v: &[f64]| {
            v.iter()
                .position(|c| !c.is_finite() || c.abs() > config.state_bound)
        };
        for (part, v) in [(true, &x[..n]), (false, &zm[..at])] {
            if let Some(i) = bad(v) {
                let component = if part {
                    Component::State(i)
                } else {
                    Component::Model(i)
                };
                let failure = if v[i].is_finite() {
                    Failure::Diverged {
                        component,
                        value: v[i],
                        bound: config.state_bound,
                    }
                } else {
                    Failure::NonFinite {
                        component,
                        value: v[i],
                    }
                };
                return Err(stop(k1, t1, &x[..n], failure, rec));
            }
        }
    }
    Ok(rec)
}

/// The stacked reference models, `ż_m,i = A_{ρ_i} z_m,i + e_i (−F_i z_m,i + r_d,i(t))`.
#[inline]
fn model_rate<const N: usize, const M: usize>(
    f: &[f64; N],
    rho: &[usize; M],
    sines: &[Sine; M],
    z: &[f64; N],
    t: f64,
) -> [f64; N] {
    let mut d = [0.0; N];
    let mut at = 0;
    for i in 0..M {
        let chain = at..at + rho[i];
        d[chain.start..chain.end - 1].copy_from_slice(&z[chain.start + 1..chain.end]);
        let mut fz = 0.0;
        for k in chain.clone() {
            fz += f[k] * z[k];
        }
        d[chain.end - 1] = -fz + sines[i].r_d(t);
        at = chain.end;
    }
    d
}

fn stop(
    step: usize,
    t: f64,
    x: &[f64],
    failure: Failure,
    partial: SquareTrajectory,
) -> Box<SquareSimError> {
    Box::new(SimError {
        step,
        t,
        x: x.to_vec(),
        failure,
        partial: Box::new(partial),
    })
}
