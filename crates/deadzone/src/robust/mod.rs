//! The robust mode and the baselines of `compare` as simulator controllers
//! (docs/robust.md): conditions `robust`, `adrc` and `pid` of a scenario.
//!
//! - [`RobustLaw`] with identification: the core's extended-state observer of order `ρ + 1`
//!   and the width identifier fed the input equation of the controller's nominal model,
//!   (R7) of [`regressor`], with `∂f/∂θ` from [`sensitivity`];
//! - [`RobustLaw`] without it (ADRC): the same observer and linear feedback on `ξ̂`,
//!   cancelling `f̂`, no deadzone inverse;
//! - [`PidLaw`]: computed torque on the nominal model with PID gains from `(s + p)^(ρ+1)`
//!   and a fixed inverse at the nominal widths.

pub mod law;
pub mod pid;
pub mod regressor;
pub mod sensitivity;

pub use law::{Degree, ObserverOrder, RobustConfig, RobustCore, RobustLaw};
pub use pid::PidLaw;
pub use regressor::{InputRegressor, REGRESSORS};
pub use sensitivity::{arm_model, ParamModel, MAX_PARAMS};
