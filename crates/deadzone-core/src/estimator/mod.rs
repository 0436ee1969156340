//! State estimation from sampled measurements (docs/sensing.md): what a controller reads in
//! place of the exact state when the plant is seen through its sensors.
//!
//! - [`difference`]: the velocity of a measured angle by a filtered backward difference, the
//!   baseline of servo drives, defined exactly so that implementations compare bit for bit.
//! - [`kalman`]: the numerics of a discrete extended Kalman filter (prediction with a given
//!   transition Jacobian, sequential scalar updates in Joseph form). The model's Jacobians
//!   come from the caller: the host computes them exactly by automatic differentiation;
//!   firmware supplies its own.
//! - [`high_gain`]: Khalil's high-gain observer of the output chain `y, ẏ, …, y^(ρ−1)`,
//!   discretized exactly for the control period, its estimate saturated against peaking.
//! - [`any_size`]: the Kalman filter of a number of states chosen at run time ([`AnyKalman`]),
//!   for the C interface and the Python package.

pub mod any_size;
pub mod difference;
pub mod high_gain;
pub mod kalman;

pub use any_size::{AnyKalman, MAX_KALMAN_CHANNELS, MAX_KALMAN_STATES};
pub use difference::Difference;
pub use high_gain::HighGain;
pub use kalman::Kalman;
