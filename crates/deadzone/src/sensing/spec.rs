//! The resolved sensing of a run (docs/sensing.md): its channels, its estimator and its drive,
//! as plain data checked by the scenario's resolution (`scenario::sensing`) and read by the
//! run's sensors and estimators.

use serde::{Deserialize, Serialize};

/// The longest delay of a channel or of the actuator, in control periods.
pub const MAX_DELAY: usize = 64;

/// The longest actuator delay, in control periods (the core drive's).
pub const MAX_ACTUATOR_DELAY: usize = deadzone_core::MAX_DRIVE_DELAY;

/// A resolved channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Channel {
    /// What it is, in words.
    pub name: String,
    /// `c(x)`, as written.
    pub of: String,
    /// The state `c(x)` is, when it is one (its index).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub state: Option<usize>,
    /// The resolution `q` (0: none).
    pub quantum: f64,
    /// The noise's standard deviation.
    pub noise_sd: f64,
    /// The offset.
    pub bias: f64,
    /// The delay in control periods.
    pub delay: usize,
    /// The state that is this channel's derivative (its index).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate: Option<usize>,
}

impl Channel {
    /// The variance the Kalman filter gives the channel: `noise_sd² + q²/12` (the
    /// quantization error uniform over one count), at least `1e-24` so that an exact channel
    /// is still a valid measurement.
    pub fn variance(&self) -> f64 {
        (self.noise_sd * self.noise_sd + self.quantum * self.quantum / 12.0).max(1e-24)
    }
}

/// A resolved estimator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Estimator {
    /// The exact state.
    Exact,
    /// The filtered difference at `omega_f` \[rad/s\].
    Difference {
        /// `ω_f`.
        omega_f: f64,
    },
    /// The extended Kalman filter.
    Ekf {
        /// Input noise standard deviation \[units of `u`\].
        input_sd: f64,
        /// Input disturbance change a period \[units of `u`\].
        disturbance_sd: f64,
        /// Relative parameter uncertainty.
        param_rel: f64,
        /// The parameters estimated as states of the filter (empty: the nominal model; then
        /// not written out).
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        params: Vec<String>,
        /// Process noise standard deviation per state and period.
        state_sd: Vec<f64>,
        /// Initial standard deviation per state.
        p0: Vec<f64>,
    },
    /// The high-gain observer of the output chain.
    HighGain {
        /// `ε` \[s\].
        epsilon: f64,
        /// The saturation bounds `M_i`, one per entry of the chain.
        bounds: Vec<f64>,
        /// The channel that measures the output `y`.
        channel: usize,
    },
}

/// How a run's controller sees the plant and drives it: the default is the exact state and
/// an ideal drive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sensing {
    /// The channels.
    pub channels: Vec<Channel>,
    /// The noise seed.
    pub seed: u64,
    /// The estimator.
    pub estimator: Estimator,
    /// `|v| ≤ v_max` (`None`: no saturation).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v_max: Option<f64>,
    /// The actuator's delay in control periods.
    pub delay: usize,
    /// Whether the controller acts on the estimate predicted over the delay (`[estimator]
    /// predict`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub predict: bool,
}

impl Default for Sensing {
    fn default() -> Self {
        Self {
            channels: Vec::new(),
            seed: 0,
            estimator: Estimator::Exact,
            v_max: None,
            delay: 0,
            predict: false,
        }
    }
}

impl Sensing {
    /// Whether the controller reads the exact state through an ideal drive (the paper's
    /// loop, every pinned output's).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Whether the controller reads an estimate (not the exact state).
    pub fn estimates(&self) -> bool {
        self.estimator != Estimator::Exact
    }

    /// The drive of `[actuator]`.
    pub fn drive(&self) -> Result<deadzone_core::Drive<f64>, deadzone_core::Error> {
        deadzone_core::Drive::new(self.v_max, self.delay)
    }

    /// The drive as the controller sees it: the drive of `[actuator]`, or with the delay
    /// predicted over (`predict`) its saturation alone, since the controller then acts in
    /// the frame of the instant its command arrives.
    pub fn law_drive(&self) -> Result<deadzone_core::Drive<f64>, deadzone_core::Error> {
        let delay = if self.predict { 0 } else { self.delay };
        deadzone_core::Drive::new(self.v_max, delay)
    }
}
