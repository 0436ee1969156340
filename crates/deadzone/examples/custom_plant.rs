//! Your own plant in Rust: a pendulum driven through a deadzone, linearized by the engine
//! (no derivative written by hand), designed by the recipe of docs/scenario.md, and simulated
//! with and without the adaptive fuzzy compensator.
//!
//! `cargo run --release -p deadzone --example custom_plant`

use deadzone::core::{Controller, Deadzone, Mode, ReferenceModel, WidthEstimator};
use deadzone::design::{adaptation_gain, emod_gain, sigma_design};
use deadzone::normal_form::{relative_degree, Engine};
use deadzone::plant::{ControlAffine, Scalar};
use deadzone::sim::{SimConfig, Simulation, Sine};
use deadzone::Metrics;

/// A damped pendulum `θ̈ = −(g/l) sin θ − c θ̇ + u/(m l²)`, output `θ`.
struct Pendulum {
    g_over_l: f64,
    c: f64,
    inv_ml2: f64,
}

impl ControlAffine<2> for Pendulum {
    fn f<D: Scalar>(&self, x: &[D; 2]) -> [D; 2] {
        [x[1], -x[0].sin() * self.g_over_l - x[1] * self.c]
    }
    fn g<D: Scalar>(&self, _x: &[D; 2]) -> [D; 2] {
        [D::from(0.0), D::from(self.inv_ml2)]
    }
    fn h<D: Scalar>(&self, x: &[D; 2]) -> D {
        x[0]
    }
}

fn main() {
    let plant = Pendulum {
        g_over_l: 9.81,
        c: 0.5,
        inv_ml2: 2.0,
    };
    let x0 = [0.0, 0.0];
    // 1. Relative degree and alpha at x0, exactly (automatic differentiation).
    let degree = relative_degree(&plant, &x0, 1e-9).expect("defined at x0");
    assert_eq!(degree.rho, 2);
    let alpha = degree.lg_lf[1];
    // 2. Linear design: poles at -p, sigma-design of P, gamma and k_e from the recipe.
    let p = 4.0;
    let design = sigma_design(p, 2).unwrap().fixed::<2>().unwrap();
    let (f, pb) = (design.f, design.pb);
    let gamma = adaptation_gain(1.0, p, alpha);
    let k_e = emod_gain(0.01, alpha, f[0], p, 0.3);
    let engine = Engine::<_, 2, 2>::new(&plant);
    let deadzone = Deadzone::new(0.3, 0.2).unwrap();
    let reference = Sine {
        amp: f[0] * 0.5,
        omega: 2.0 * std::f64::consts::PI / 8.0,
        bias: 0.0,
    };
    let config = SimConfig {
        ts: 1e-3,
        steps: 32_000,
        substeps: 1,
        state_bound: 1e3,
        ..SimConfig::default()
    };
    for (label, mode) in [
        ("uncompensated", Mode::Off),
        (
            "adaptive fuzzy",
            Mode::Adaptive(WidthEstimator::new([gamma; 2], k_e).unwrap()),
        ),
    ] {
        let controller = Controller::builder(f, pb).mode(mode).build().unwrap();
        let model = ReferenceModel::new(f).unwrap();
        // z_m(0) = ξ(x0) and the linear actuator unless set: x0, the deadzone and the
        // sampling are this example's.
        let traj = Simulation::builder(&plant, &engine, controller, model, reference)
            .actuator(deadzone)
            .x0(x0)
            .config(config)
            .build()
            .expect("valid settings")
            .run()
            .expect("runs");
        let m = Metrics::of(&traj);
        println!(
            "{label:>15}: RMS e {:.3e} rad (last 20 %: {:.3e}), final dhat = [{:.4}, {:.4}] (true [0.3, 0.2])",
            m.rms, m.rms_last20, m.final_dhat_plus, m.final_dhat_minus
        );
    }
}
