//! The discrete map of docs/scenario.md for the arm, as a bare loop: the same functions the
//! simulator calls (the hand-coded normal form, `Controller::step`, the deadzone, RK4 of the
//! plant and of the reference model (32)), in the same order, and nothing else: no recording,
//! no metrics beyond a sum of squares, no progress, no bounds or `α` guard.
//!
//! It is the floor of `Simulation::run_into` on this machine: what the arithmetic and libm of
//! a step cost, without the harness. It computes the same bits (`tests/bare_loop.rs`), so
//! the two are timed on the same work (`examples/bench_main.rs`, `bench/run.py`):
//! - [`run`]: a single run, which integrates its reference model as it goes;
//! - [`run_taped`]: a study's run, which reads `z_m(t_k)` and `r_d(t_k)` from a tape made
//!   once ([`tape`]; `sim::ReferenceTape` in the library), so a step makes no `sin` of time.
//!
//! Shared by `examples/bench_main.rs` and `tests/bare_loop.rs` (`#[path]`), not an example
//! of its own.

use deadzone::core::rk4::rk4_step;
use deadzone::core::{Controller, Crisp, Deadzone, Measurement, ReferenceModel};
use deadzone::plant::{ControlAffine, FlexArm, Linearization};
use deadzone::scenario::{PlantSpec, RunSpec};
use deadzone::sim::{Reference, Sine};

/// What a bare run ends with: the last state, model state and the width estimates used at
/// the last instant (a trajectory's last row: `d̂_N`, before its update), and `Σ e_k²` with
/// `e_k = x1_k − zm1_k` over the `instants` control instants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BareEnd<const R: usize> {
    pub x: [f64; 4],
    pub zm: [f64; R],
    pub dhat: [f64; 2],
    pub sum_e2: f64,
    pub instants: usize,
}

/// The reference model's trajectory of a spec: `z_m(t_k)` and `r_d(t_k)`, `k = 0..=N`.
pub struct BareTape<const R: usize> {
    pub zm: Vec<[f64; R]>,
    pub r_d: Vec<f64>,
}

/// The parts of an arm `spec` (condition `dzcomp`, one RK4 step a period).
struct Parts<const R: usize> {
    arm: FlexArm,
    ctl: Controller<f64, R, Crisp>,
    model: ReferenceModel<f64, R>,
    dz: Deadzone<f64>,
    sine: Sine,
    ts: f64,
    steps: usize,
    x0: [f64; 4],
    zm0: [f64; R],
}

fn parts<const R: usize>(spec: &RunSpec) -> Parts<R> {
    let arm = match spec.nominal_plant() {
        PlantSpec::Arm { params, .. } => FlexArm::new(*params).expect("the spec's arm is valid"),
        PlantSpec::Model(_) => panic!("the bare loop is the arm's"),
    };
    let (design, exp) = (&spec.design, &spec.experiment);
    let gains = |v: &[f64]| -> [f64; R] { v.try_into().expect("R gains") };
    let ctl = Controller::builder(gains(&design.f), gains(&design.pb))
        .membership(Crisp)
        .mode(spec.mode().expect("the spec's mode"))
        .dhat0(spec.dhat0())
        .alpha_min(design.alpha_min)
        .build()
        .expect("the spec's controller");
    let config = spec.sim_config();
    assert_eq!(
        config.substeps.max(1),
        1,
        "the bare loop takes one RK4 step a period"
    );
    Parts {
        arm,
        ctl,
        model: ReferenceModel::new(gains(&design.f)).expect("the spec's model"),
        dz: Deadzone::new(exp.d[0], exp.d[1]).expect("the spec's deadzone"),
        sine: spec.reference(),
        ts: config.ts,
        steps: config.steps,
        x0: exp.x0.as_slice().try_into().expect("4 states"),
        zm0: gains(&design.zm0),
    }
}

/// One RK4 step of the reference model (32) from `t` with `r_d(t) = r0`: the new state and
/// `(t + h, r_d(t + h))`, which the next instant reuses when its time has the same bits (the
/// simulator's `LastValue` does the same; the values are equal either way).
#[inline(always)]
fn model_step<const R: usize>(
    model: &ReferenceModel<f64, R>,
    sine: &Sine,
    zm: &[f64; R],
    (t, r0): (f64, f64),
    h: f64,
) -> ([f64; R], (f64, f64)) {
    let (t_mid, t_end) = (t + h / 2.0, t + h);
    let (r_mid, r_end) = (sine.r_d(t_mid), sine.r_d(t_end));
    let r = [r0, r_mid, r_mid, r_end];
    let mut stage = 0;
    let next = rk4_step(
        |_, z| {
            stage += 1;
            model.derivative(z, r[stage - 1])
        },
        t,
        zm,
        h,
    );
    (next, (t_end, r_end))
}

/// A single run of `spec` (relative degree `R`: 4 for `flex`, 3 for `flexdamp`).
pub fn run<const R: usize>(spec: &RunSpec) -> BareEnd<R>
where
    FlexArm: Linearization<4, R>,
{
    let mut p = parts::<R>(spec);
    let (mut x, mut zm) = (p.x0, p.zm0);
    let mut last = (f64::NAN, f64::NAN);
    let (mut sum_e2, mut dhat) = (0.0, spec.dhat0());
    for k in 0..=p.steps {
        let t = k as f64 * p.ts;
        let r0 = if t == last.0 { last.1 } else { p.sine.r_d(t) };
        let u = control(&mut p, &x, zm, r0, &mut dhat, &mut sum_e2);
        if k == p.steps {
            break;
        }
        x = rk4_step(|_, x| p.arm.dynamics(x, u), t, &x, p.ts);
        (zm, last) = model_step(&p.model, &p.sine, &zm, (t, r0), p.ts);
    }
    BareEnd {
        x,
        zm,
        dhat,
        sum_e2,
        instants: p.steps + 1,
    }
}

/// The reference model's trajectory of `spec`, by the loop of [`run`].
pub fn tape<const R: usize>(spec: &RunSpec) -> BareTape<R> {
    let p = parts::<R>(spec);
    let mut tape = BareTape {
        zm: Vec::with_capacity(p.steps + 1),
        r_d: Vec::with_capacity(p.steps + 1),
    };
    let (mut zm, mut last) = (p.zm0, (f64::NAN, f64::NAN));
    for k in 0..=p.steps {
        let t = k as f64 * p.ts;
        let r0 = if t == last.0 { last.1 } else { p.sine.r_d(t) };
        tape.zm.push(zm);
        tape.r_d.push(r0);
        (zm, last) = model_step(&p.model, &p.sine, &zm, (t, r0), p.ts);
    }
    tape
}

/// A study's run of `spec`: [`run`] with `z_m(t_k)` and `r_d(t_k)` read from `tape`.
pub fn run_taped<const R: usize>(spec: &RunSpec, tape: &BareTape<R>) -> BareEnd<R>
where
    FlexArm: Linearization<4, R>,
{
    let mut p = parts::<R>(spec);
    assert_eq!(tape.zm.len(), p.steps + 1, "a tape of the spec's length");
    let mut x = p.x0;
    let (mut sum_e2, mut dhat) = (0.0, spec.dhat0());
    for (k, (&zm, &r0)) in tape.zm.iter().zip(&tape.r_d).enumerate() {
        let u = control(&mut p, &x, zm, r0, &mut dhat, &mut sum_e2);
        if k == p.steps {
            break;
        }
        x = rk4_step(|_, x| p.arm.dynamics(x, u), k as f64 * p.ts, &x, p.ts);
    }
    let zm = *tape.zm.last().expect("a tape of one instant at least");
    BareEnd {
        x,
        zm,
        dhat,
        sum_e2,
        instants: p.steps + 1,
    }
}

/// Steps 1-7 of docs/scenario.md at one instant: the actuator's output `u_k`; `d̂_k` into
/// `dhat`, `e_k²` added to `sum_e2`.
#[inline(always)]
fn control<const R: usize>(
    p: &mut Parts<R>,
    x: &[f64; 4],
    zm: [f64; R],
    r_d: f64,
    dhat: &mut [f64; 2],
    sum_e2: &mut f64,
) -> f64
where
    FlexArm: Linearization<4, R>,
{
    let nf = p.arm.normal_form(x);
    let m = Measurement {
        xi: nf.xi,
        zm,
        alpha: nf.alpha,
        beta: nf.beta,
        r_d,
    };
    let s = p.ctl.step(&m, p.ts).expect("the step succeeds");
    *dhat = s.dhat;
    let e = x[0] - zm[0];
    *sum_e2 += e * e;
    p.dz.apply(s.v)
}
