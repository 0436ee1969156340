//! The controller's view of the plant (docs/sensing.md): the sensors of `[sensors]`, the
//! estimators of `[estimator]` and the drive of `[actuator]`, between the simulated plant and
//! any controller of a run.
//!
//! | module | concept |
//! |---|---|
//! | [`channels`] | the sensors: `c(x)`, noise, bias, quantization and delay of each channel ([`Sensors`]) |
//! | [`estimator`] | the filtered difference of the readings |
//! | [`ekf`] | the extended Kalman filter on the nominal model, with an input disturbance |
//! | [`joint`] | the plant's parameters as states of the Kalman filter's model, estimated with the state |
//! | [`high_gain`] | Khalil's high-gain observer of the output chain, inverted to the state by Newton |
//! | [`observability`] | whether the channels determine the state: the rank of the observability matrix |
//! | [`spec`] | the resolved sensing of a run: channels, estimator, drive, as plain data |
//! | [`law`] | a controller behind them: [`Sensed`] reads the estimate and drives through the drive |
//!
//! The default (the exact state, an ideal drive) passes every sample and command through
//! untouched, so the paper's loop is the same bits with or without this layer.

pub mod channels;
pub mod ekf;
pub mod estimator;
pub mod high_gain;
pub mod joint;
pub mod law;
pub mod observability;
pub mod spec;

pub use channels::{ChannelFunctions, Sensors, MAX_CHANNELS};
pub use ekf::{Ekf, EkfSettings, Estimate};
pub use estimator::DifferenceEstimator;
pub use high_gain::{chain_peaks, HighGainEstimator, HighGainSettings};
pub use joint::{Joint, JointModel, MAX_JOINT_STATES};
pub use law::{Ahead, Measured, Sensed, StateEstimator};
pub use observability::Observability;

/// Why the sensing of a run cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensingError {
    /// A channel's expression does not compile for the plant.
    #[error("sensors.channel[{index}].of: {source}")]
    Channel {
        /// The channel.
        index: usize,
        /// The expression's error.
        #[source]
        source: crate::expr::ExprError,
    },
    /// More channels than a run measures.
    #[error("sensors.channel: {0} channels; at most {MAX_CHANNELS}")]
    TooManyChannels(usize),
    /// The arm cannot be built.
    #[error(transparent)]
    Arm(#[from] crate::plant::PlantError),
    /// The text plant cannot be built.
    #[error(transparent)]
    Model(#[from] crate::plant::ModelError),
    /// A joint filter larger than the sizes a run is built for.
    #[error("estimator.params: {0} states and parameters together; at most {MAX_JOINT_STATES}")]
    JointTooLarge(usize),
    /// A setting the core refuses.
    #[error("sensing: {0}")]
    Core(#[from] deadzone_core::Error),
}
