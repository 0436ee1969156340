//! The simulator is generic over its controller ([`ControlLaw`]): controllers other than the
//! paper's run through the same builder and loop. A feedback-linearizing law without
//! compensator gives the paper's controller in `Mode::Off` bit for bit; a PD on the measured
//! state (no `α`, no `β`) regulates a double integrator; a controller's own error type stops
//! the run typed; every run starts from the controller's reset state; the builder refuses
//! bad settings with the field, the value and the reason.

use deadzone::core::{
    linearizing_input, tracking_input, Controller, Deadzone, Mode, ReferenceModel, WidthEstimator,
};
use deadzone::design::sigma_design;
use deadzone::normal_form::Engine;
use deadzone::plant::{ArmParams, ControlAffine, FlexArm, Linearization, Scalar};
use deadzone::sim::{
    BuildError, Command, ControlLaw, Failure, Sample, SimConfig, Simulation, Sine,
};

/// Feedback linearization alone: `v = w = (−Fξ + r_d − β)/α`, eqs. (27) and (31).
struct LinearFeedback<const R: usize> {
    f: [f64; R],
}

impl<const N: usize, const R: usize> ControlLaw<N, R> for LinearFeedback<R> {
    type Output = Command;
    type Error = std::convert::Infallible;
    fn step(&mut self, s: &Sample<'_, N, R>) -> Result<Command, Self::Error> {
        let r = tracking_input(&self.f, &s.xi, s.r_d);
        Ok(Command::plain(linearizing_input(r, s.alpha, s.beta)))
    }
    fn reset(&mut self) {}
}

fn flexdamp_sim_config() -> SimConfig {
    SimConfig {
        ts: 1e-3,
        steps: 3_000,
        ..SimConfig::default()
    }
}

/// The same arithmetic as the paper's controller with compensation off: every recorded
/// column bit-equal, with a deadzone in the loop.
#[test]
fn linear_feedback_is_the_core_controller_without_compensation() {
    let arm = FlexArm::new(ArmParams::paper(0.07)).unwrap();
    let design = sigma_design(5.0, 3).unwrap().fixed::<3>().unwrap();
    let reference = Sine {
        amp: design.f[0] * 0.3,
        omega: 2.0,
        bias: 0.0,
    };
    let model = ReferenceModel::new(design.f).unwrap();
    let dz = Deadzone::new(0.2, 0.1).unwrap();
    let core = Controller::builder(design.f, design.pb)
        .mode(Mode::Off)
        .build()
        .unwrap();
    let a = Simulation::builder(&arm, &arm, core, model, reference)
        .actuator(dz)
        .config(flexdamp_sim_config())
        .build()
        .unwrap()
        .run()
        .unwrap();
    let b = Simulation::builder(&arm, &arm, LinearFeedback { f: design.f }, model, reference)
        .actuator(dz)
        .config(flexdamp_sim_config())
        .build()
        .unwrap()
        .run()
        .unwrap();
    assert_eq!(a.len(), 3_001);
    assert_eq!(a, b);
    assert!(a.u.contains(&0.0), "the deadzone was crossed");
}

/// `r_d = 0`: the reference model rests where it starts.
const REST: Sine = Sine {
    amp: 0.0,
    omega: 0.0,
    bias: 0.0,
};

/// `ẋ₁ = x₂, ẋ₂ = u`, `y = x₁`.
struct DoubleIntegrator;

impl ControlAffine<2> for DoubleIntegrator {
    fn f<D: Scalar>(&self, x: &[D; 2]) -> [D; 2] {
        [x[1], D::from(0.0)]
    }
    fn g<D: Scalar>(&self, _x: &[D; 2]) -> [D; 2] {
        [D::from(0.0), D::from(1.0)]
    }
    fn h<D: Scalar>(&self, x: &[D; 2]) -> D {
        x[0]
    }
}

/// A PD on the measured state towards the reference model: `v = k_p(z_m1 − x₁) + k_d(z_m2 − x₂)`.
struct Pd {
    kp: f64,
    kd: f64,
}

impl ControlLaw<2, 2> for Pd {
    type Output = Command;
    type Error = std::convert::Infallible;
    fn step(&mut self, s: &Sample<'_, 2, 2>) -> Result<Command, Self::Error> {
        Ok(Command::plain(
            self.kp * (s.zm[0] - s.x[0]) + self.kd * (s.zm[1] - s.x[1]),
        ))
    }
    fn reset(&mut self) {}
}

/// From `x(0) = [1, 0]` with the model at rest at 0 (`r_d = 0`, `z_m(0) = 0`), the PD
/// (poles at −2, −2) brings `x₁` to `e^{−20}`-level in 10 s, and the trajectory records
/// `w = v` and no widths.
#[test]
fn a_pd_on_the_state_regulates_a_double_integrator() {
    let plant = DoubleIntegrator;
    let engine = Engine::<_, 2, 2>::new(&plant);
    let traj = Simulation::builder(
        &plant,
        &engine,
        Pd { kp: 4.0, kd: 4.0 },
        ReferenceModel::new([4.0, 4.0]).unwrap(),
        REST,
    )
    .x0([1.0, 0.0])
    .zm0([0.0, 0.0])
    .config(SimConfig {
        ts: 1e-3,
        steps: 10_000,
        ..SimConfig::default()
    })
    .build()
    .unwrap()
    .run()
    .unwrap();
    let last = traj.len() - 1;
    assert_eq!(traj.x[0][0], 1.0);
    assert!(
        traj.x[0][last].abs() < 1e-6,
        "x1(10 s) = {}",
        traj.x[0][last]
    );
    assert_eq!(traj.w, traj.v);
    assert!(traj.dhat[0].iter().chain(&traj.dhat[1]).all(|&d| d == 0.0));
    // The model stayed at rest, so z̃ = ξ = x.
    assert_eq!(traj.ztilde[0], traj.x[0]);
}

/// A controller's own error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("sensor lost at step {0}")]
struct SensorLost(usize);

struct FailsAt(usize);

impl<const N: usize, const R: usize> ControlLaw<N, R> for FailsAt {
    type Output = Command;
    type Error = SensorLost;
    fn step(&mut self, s: &Sample<'_, N, R>) -> Result<Command, SensorLost> {
        if s.k == self.0 {
            Err(SensorLost(s.k))
        } else {
            Ok(Command::plain(0.0))
        }
    }
    fn reset(&mut self) {}
}

#[test]
fn a_controller_error_stops_the_run_typed() {
    let plant = DoubleIntegrator;
    let engine = Engine::<_, 2, 2>::new(&plant);
    let e = Simulation::builder(
        &plant,
        &engine,
        FailsAt(5),
        ReferenceModel::new([1.0, 1.0]).unwrap(),
        REST,
    )
    .config(SimConfig {
        steps: 100,
        ..SimConfig::default()
    })
    .build()
    .unwrap()
    .run()
    .unwrap_err();
    assert_eq!(e.step, 5);
    assert_eq!(e.partial.len(), 5);
    assert_eq!(e.failure, Failure::Controller(SensorLost(5)));
    assert!(
        e.to_string().contains("controller: sensor lost at step 5"),
        "{e}"
    );
    // The controller's error is in the message and in the variant, not also the source
    // (a chain of causes would say it twice).
    assert!(std::error::Error::source(&e.failure).is_none());
}

/// Every run starts from the controller's reset state: the adaptive compensator, run twice
/// by one simulation, gives the same trajectory, though its estimates moved in the first.
#[test]
fn every_run_starts_from_the_reset_state() {
    let arm = FlexArm::new(ArmParams::paper(0.0)).unwrap();
    let design = sigma_design(5.0, 4).unwrap().fixed::<4>().unwrap();
    let controller = Controller::builder(design.f, design.pb)
        .mode(Mode::Adaptive(WidthEstimator::new([1.0; 2], 0.1).unwrap()))
        .dhat0([0.05, 0.05])
        .build()
        .unwrap();
    let reference = Sine {
        amp: design.f[0],
        omega: 2.0 * std::f64::consts::PI / 6.0,
        bias: 0.0,
    };
    let mut sim = Simulation::builder(
        &arm,
        &arm,
        controller,
        ReferenceModel::new(design.f).unwrap(),
        reference,
    )
    .actuator(Deadzone::new(0.2, 0.2).unwrap())
    .config(SimConfig {
        steps: 2_000,
        ..SimConfig::default()
    })
    .build()
    .unwrap();
    let first = sim.run().unwrap();
    assert_ne!(sim.controller().dhat(), [0.05, 0.05], "the estimates moved");
    let second = sim.run().unwrap();
    assert_eq!(first, second);
    assert_eq!(first.dhat[0][0], 0.05);
}

/// `z_m(0)` defaults to `ξ(x(0))`, so `z̃(0) = 0`; given, it is kept.
#[test]
fn the_model_starts_at_the_plant_unless_told() {
    let arm = FlexArm::new(ArmParams::paper(0.07)).unwrap();
    let x0 = [0.1, -0.2, 0.05, 0.3];
    let f = [125.0, 75.0, 15.0];
    let controller = Controller::builder(f, [25.0, 10.0, 1.0]).build().unwrap();
    let builder = Simulation::builder(
        &arm,
        &arm,
        controller,
        ReferenceModel::new(f).unwrap(),
        Sine {
            amp: 1.0,
            omega: 1.0,
            bias: 0.0,
        },
    )
    .x0(x0);
    let xi0 = Linearization::<4, 3>::normal_form(&arm, &x0).xi;
    assert_eq!(builder.clone().build().unwrap().zm0(), &xi0);
    let traj = builder.clone().build().unwrap().run().unwrap();
    assert!(traj.ztilde.iter().all(|c| c[0] == 0.0));
    assert_eq!(builder.zm0([1.0; 3]).build().unwrap().zm0(), &[1.0; 3]);
}

#[test]
fn the_builder_refuses_bad_settings_by_name() {
    let plant = DoubleIntegrator;
    let engine = Engine::<_, 2, 2>::new(&plant);
    let builder = || {
        Simulation::builder(
            &plant,
            &engine,
            Pd { kp: 1.0, kd: 1.0 },
            ReferenceModel::new([1.0, 1.0]).unwrap(),
            REST,
        )
    };
    let config = |c: SimConfig| builder().config(c).build().map(|_| ()).unwrap_err();
    let cases = [
        (
            SimConfig {
                ts: 0.0,
                ..SimConfig::default()
            },
            "ts",
        ),
        (
            SimConfig {
                ts: f64::NAN,
                ..SimConfig::default()
            },
            "ts",
        ),
        (
            SimConfig {
                substeps: 0,
                ..SimConfig::default()
            },
            "substeps",
        ),
        (
            SimConfig {
                steps: usize::MAX,
                ..SimConfig::default()
            },
            "steps",
        ),
        (
            SimConfig {
                state_bound: f64::NAN,
                ..SimConfig::default()
            },
            "state_bound",
        ),
        (
            SimConfig {
                state_bound: -1.0,
                ..SimConfig::default()
            },
            "state_bound",
        ),
        (
            SimConfig {
                alpha_ratio_min: -0.5,
                ..SimConfig::default()
            },
            "alpha_ratio_min",
        ),
    ];
    for (c, name) in cases {
        let e = config(c);
        assert!(
            matches!(e, BuildError::Config { field, .. } if field == name),
            "{name}: {e:?}"
        );
        assert!(e.to_string().starts_with(&format!("sim.{name} = ")), "{e}");
    }
    let e = builder()
        .x0([0.0, f64::INFINITY])
        .build()
        .map(|_| ())
        .unwrap_err();
    assert_eq!(
        e,
        BuildError::Initial {
            state: "x0",
            index: 1,
            value: f64::INFINITY
        }
    );
    assert_eq!(e.to_string(), "x0[1] = inf is not finite");
    let e = builder()
        .zm0([f64::NAN, 0.0])
        .build()
        .map(|_| ())
        .unwrap_err();
    assert!(
        e.to_string().starts_with("zm0[0] = NaN is not finite"),
        "{e}"
    );
    assert!(builder().build().is_ok());
}
