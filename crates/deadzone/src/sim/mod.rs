//! The sampled-data closed-loop simulator: zero-order hold at the control period `T_s`,
//! classical RK4 (with optional sub-steps) for the plant and the reference model between
//! control instants, in the exact order of docs/scenario.md:
//!
//! ```text
//! at t_k = k T_s, k = 0..N:
//!   1. ξ_k = T(x_k), z̃_k = ξ_k − z_m,k
//!   2. r_k = −F ξ_k + r_d(t_k)
//!   3. w_k = (r_k − β(x_k)) / α(x_k)
//!   4. X_k = X(w_k)
//!   5. v_k = w_k + d̂_kᵀX_k          (compensated; otherwise v_k = w_k)
//!   6. u_k = N(v_k)                  (deadzone; otherwise u_k = v_k)
//!   7. d̂_{k+1} from d̂_k, X_k, z̃_k    (adaptive; otherwise held)
//!   8. RK4 of s = [x; z_m] over [t_k, t_{k+1}] with u_k held and r_d at the stage times
//! ```
//!
//! Steps 2–5 and 7 are the controller's ([`ControlLaw`]; the paper's controller,
//! [`deadzone_core::Controller`], implements it, and so can baselines and new controllers).
//! The plant and the reference model are integrated by separate RK4 steps: their equations
//! are decoupled (the model sees only `r_d`), so this is the same arithmetic as one step of
//! the stacked state.
//!
//! A run is assembled by [`Simulation::builder`] and started by [`Simulation::run`]:
//!
//! ```
//! use deadzone::core::{Controller, Deadzone, Mode, ReferenceModel, WidthEstimator};
//! use deadzone::design::sigma_design;
//! use deadzone::plant::{ArmParams, FlexArm};
//! use deadzone::sim::{LyapunovFunction, LyapunovRecorder, SimConfig, Simulation, Sine};
//!
//! let arm = FlexArm::new(ArmParams::paper(0.07)).unwrap();
//! let design = sigma_design(5.0, 3).unwrap().fixed::<3>().unwrap();
//! let f = design.f;
//! let controller = Controller::builder(f, design.pb)
//!     .mode(Mode::Adaptive(WidthEstimator::new([0.01; 2], 0.0).unwrap()))
//!     .build()
//!     .unwrap();
//! let sine = Sine { amp: f[0], omega: 1.0, bias: 0.0 };
//! let mut lyapunov = LyapunovRecorder::new(LyapunovFunction::of_design(&design, [0.01; 2], [0.2; 2]));
//! let model = ReferenceModel::new(f).unwrap();
//! let trajectory = Simulation::builder(&arm, &arm, controller, model, sine)
//!     .actuator(Deadzone::new(0.2, 0.2).unwrap())
//!     .config(SimConfig { steps: 1_000, ..SimConfig::default() })
//!     .observer(&mut lyapunov)
//!     .build()
//!     .unwrap()
//!     .run()
//!     .unwrap();
//! assert_eq!(trajectory.len(), 1_001);
//! assert_eq!(lyapunov.values().len(), 1_001);
//! ```
//!
//! | module | concept |
//! |---|---|
//! | [`controller`] | [`ControlLaw`]: what a controller receives each control instant ([`Sample`]) and returns ([`Output`], [`Command`]); its implementation for the paper's controller |
//! | [`actuator`] | the actuator `u = A(v)`: [`Linear`], the deadzone |
//! | [`reference`](mod@reference) | the reference input `r_d(t)`: [`Reference`], [`Sine`] |
//! | [`config`] | sampling, horizon and limits: [`SimConfig`] |
//! | [`observer`] | what watches a run without changing it: [`Observer`], [`Progress`] |
//! | [`record`] | what a run keeps of its control instants: [`Recorder`] (a [`Trajectory`](crate::trajectory::Trajectory), metrics only, a bounded recording) |
//! | [`lyapunov`] | `V = ½(z̃ᵀPz̃ + d̃ᵀΓ⁻¹d̃)` (36) and its observer [`LyapunovRecorder`] |
//! | [`failure`] | why a run stopped: [`Failure`], [`SimError`], [`Component`] |
//! | [`builder`] | [`SimBuilder`] with its defaults, checked once by [`SimBuilder::build`] ([`BuildError`]) |
//! | [`simulate`] | the loop: [`Simulation::run`], [`Simulation::run_into`] |
//! | [`tape`] | the reference model's trajectory computed once for the runs that share it: [`ReferenceTape`], [`Tapes`] |
//!
//! Layers: `sim` uses the plant and its normal form (`plant`), the core controller and the
//! [`Trajectory`](crate::trajectory::Trajectory) it records into; the run of a scenario
//! (`run`) uses `sim`, never the other way.

pub mod actuator;
pub mod builder;
pub mod config;
pub mod controller;
pub mod failure;
pub mod lyapunov;
pub mod observer;
pub mod record;
pub mod reference;
pub mod simulate;
pub mod tape;

pub use actuator::{Actuator, Linear};
pub use builder::{BuildError, SimBuilder};
pub use config::{SimConfig, DEFAULT_ALPHA_RATIO_MIN, PROGRESS_EVERY};
pub use controller::{Command, ControlLaw, Output, Sample};
pub use failure::{Component, Failure, SimError};
pub use lyapunov::{LyapunovFunction, LyapunovRecorder};
pub use observer::{Cancel, Instant, Observer, Progress};
pub use record::Recorder;
pub use reference::{Reference, Sine};
pub use simulate::Simulation;
pub use tape::{Claim, ReferenceTape, TapeKey, Tapes};
