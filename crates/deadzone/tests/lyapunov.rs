//! Theorem 1 with the corrected tuning law (docs/errata.md E5, E6): with the ideal throughput
//! `u = w − d̃ᵀX(w)` and no leakage (`k_e = 0`), `V = ½(z̃ᵀPz̃ + d̃ᵀΓ⁻¹d̃)` never rises beyond
//! integration error, and `V(t) + ∫ z̃ᵀQz̃ dt = V(0)`.

#![allow(clippy::needless_range_loop)]

use deadzone::core::{Controller, Mode, ReferenceModel, Step, WidthEstimator};
use deadzone::design::{sigma_design, LinearDesign};
use deadzone::plant::{ArmParams, FlexArm, Linearization};
use deadzone::sim::{Actuator, LyapunovFunction, LyapunovRecorder, SimConfig, Simulation, Sine};
use deadzone::Trajectory;
use proptest::prelude::*;

/// The throughput of compensator + deadzone when `v` is on the matching outer branch:
/// `u = v − dᵀX(w) = w − d̃ᵀX(w)`.
struct IdealThroughput {
    d: [f64; 2],
}

impl Actuator for IdealThroughput {
    fn apply(&self, v: f64, step: &Step<f64>) -> f64 {
        v - (self.d[0] * step.basis[0] + self.d[1] * step.basis[1])
    }
}

struct Run {
    traj: Trajectory,
    /// `V(t_k)`, recorded by the observer.
    lyapunov: Vec<f64>,
    design: LinearDesign,
}

fn run<const R: usize>(
    b: f64,
    d: [f64; 2],
    dhat0: [f64; 2],
    law_sign: f64,
    ts: f64,
    seconds: f64,
) -> Run
where
    FlexArm: Linearization<4, R>,
{
    let arm = FlexArm::new(ArmParams::paper(b)).unwrap();
    let p = 5.0;
    let design = sigma_design(p, R).unwrap();
    let alpha = Linearization::<4, R>::normal_form(&arm, &[0.0; 4]).alpha;
    let gamma = deadzone::design::adaptation_gain(1.0, p, alpha);
    let fixed = design.fixed::<R>().unwrap();
    // Negating Pb flips σ and so the gradient term: law_sign = −1 is the paper's printed (34).
    let pb: [f64; R] = fixed.pb.map(|v| law_sign * v);
    let controller = Controller::builder(fixed.f, pb)
        .mode(Mode::Adaptive(
            WidthEstimator::new([gamma; 2], 0.0).unwrap(),
        ))
        .dhat0(dhat0)
        .build()
        .unwrap();
    let mut lyapunov = LyapunovRecorder::new(LyapunovFunction::of_design(&fixed, [gamma; 2], d));
    let reference = Sine {
        amp: fixed.f[0],
        omega: 2.0 * std::f64::consts::PI / 6.0,
        bias: 0.0,
    };
    let model = ReferenceModel::new(fixed.f).unwrap();
    let traj = Simulation::builder(&arm, &arm, controller, model, reference)
        .actuator(IdealThroughput { d })
        .zm0([0.0; R])
        .config(SimConfig {
            ts,
            steps: (seconds / ts).round() as usize,
            ..SimConfig::default()
        })
        .observer(&mut lyapunov)
        .build()
        .unwrap()
        .run()
        .unwrap();
    Run {
        traj,
        lyapunov: lyapunov.values().to_vec(),
        design,
    }
}

/// The largest rise of V between two samples, relative to V(0), and the error of the energy
/// balance V(t) + ∫ z̃ᵀQz̃ = V(0), relative to V(0).
fn lyapunov_checks(r: &Run) -> (f64, f64) {
    let v = &r.lyapunov;
    let v0 = v[0];
    let rise = v.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max) / v0;
    let rho = r.design.rho();
    let q = |k: usize| {
        let z: Vec<f64> = (0..rho).map(|i| r.traj.ztilde[i][k]).collect();
        let mut s = 0.0;
        for i in 0..rho {
            for j in 0..rho {
                s += z[i] * r.design.q[(i, j)] * z[j];
            }
        }
        s
    };
    let mut integral = 0.0;
    let mut worst: f64 = 0.0;
    for k in 1..v.len() {
        integral += 0.5 * r.traj.ts * (q(k - 1) + q(k));
        worst = worst.max((v[k] + integral - v0).abs() / v0);
    }
    (rise, worst)
}

/// The energy-balance residual is first order in `T_s` (the zero-order hold and the Euler
/// update of `d̂`; see `residuals_are_first_order_in_the_step`): it is bounded by
/// `BALANCE_PER_S · T_s` of `V(0)`. Measured: about 3 % at 0.25 ms, i.e. 120 T_s.
const BALANCE_PER_S: f64 = 200.0;

/// The largest rise of `V` between samples is bounded by `RISE_PER_S · T_s` of `V(0)`
/// (measured: under 2e-5 at 0.25 ms).
const RISE_PER_S: f64 = 0.4;

proptest! {
    // A fixed seed: the cases are the same on every run (set PROPTEST_CASES to explore more).
    #![proptest_config(ProptestConfig {
        cases: 12,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261212),
        ..ProptestConfig::default()
    })]

    #[test]
    fn v_does_not_rise_flex(dp in 0.05f64..0.5, dm in 0.05f64..0.5, h in 0.0f64..0.5) {
        let ts = 2.5e-4;
        let r = run::<4>(0.0, [dp, dm], [h * dp, h * dm], 1.0, ts, 12.0);
        let (rise, balance) = lyapunov_checks(&r);
        prop_assert!(rise < RISE_PER_S * ts, "V rose by {rise:e} of V(0)");
        prop_assert!(balance < BALANCE_PER_S * ts, "energy balance off by {balance:e} of V(0)");
        prop_assert!(*r.lyapunov.last().unwrap() < r.lyapunov[0]);
    }

    #[test]
    fn v_does_not_rise_flexdamp(dp in 0.05f64..0.5, dm in 0.05f64..0.5, h in 0.0f64..0.5) {
        let ts = 2.5e-4;
        let r = run::<3>(0.07, [dp, dm], [h * dp, h * dm], 1.0, ts, 12.0);
        let (rise, balance) = lyapunov_checks(&r);
        prop_assert!(rise < RISE_PER_S * ts, "V rose by {rise:e} of V(0)");
        prop_assert!(balance < BALANCE_PER_S * ts, "energy balance off by {balance:e} of V(0)");
    }
}

/// Both the rise and the balance residual shrink in proportion to T_s: they are integration
/// error (first order, from the hold and the Euler update), not a flaw of the law.
#[test]
fn residuals_are_first_order_in_the_step() {
    for (rho_case, b) in [(4, 0.0), (3, 0.07)] {
        let check = |ts| {
            if rho_case == 4 {
                lyapunov_checks(&run::<4>(b, [0.2, 0.3], [0.0, 0.0], 1.0, ts, 6.0))
            } else {
                lyapunov_checks(&run::<3>(b, [0.2, 0.3], [0.0, 0.0], 1.0, ts, 6.0))
            }
        };
        let (rise_c, bal_c) = check(1e-3);
        let (rise_f, bal_f) = check(2.5e-4);
        eprintln!("rho {rho_case}: rise {rise_c:e} -> {rise_f:e}, balance {bal_c:e} -> {bal_f:e}");
        for (ts, rise, bal) in [(1e-3, rise_c, bal_c), (2.5e-4, rise_f, bal_f)] {
            assert!(
                bal < BALANCE_PER_S * ts && rise < RISE_PER_S * ts,
                "at {ts}: {bal:e}, {rise:e}"
            );
        }
        assert!(bal_f < bal_c / 3.0);
        assert!(rise_f <= rise_c / 3.0 || rise_f < 1e-9);
    }
}

/// The paper's sign of the gradient term (docs/errata.md E6) makes V grow: this test setup would catch it.
#[test]
fn paper_sign_makes_v_grow() {
    let r = run::<4>(0.0, [0.2, 0.3], [0.0, 0.0], -1.0, 1e-3, 3.0);
    let v = &r.lyapunov;
    assert!(
        v.last().unwrap() > &(10.0 * v[0]),
        "V(0) = {}, V(end) = {}",
        v[0],
        v.last().unwrap()
    );
}
