//! Why a run cannot start: [`RunError`].

use crate::scenario::Condition;
use crate::sim::BuildError;

/// Errors that keep a run from starting. Each says its cause once: the wrapped errors are
/// transparent (their message is this error's message, and their source its source).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// A controller parameter was rejected by the core.
    #[error(transparent)]
    Core(#[from] deadzone_core::Error),
    /// The plant was rejected.
    #[error(transparent)]
    Plant(#[from] crate::plant::PlantError),
    /// A model plant was rejected.
    #[error(transparent)]
    Model(#[from] crate::plant::ModelError),
    /// The simulator refused the run's settings.
    #[error(transparent)]
    Sim(#[from] BuildError),
    /// The sensors, estimator or drive of the run cannot be built.
    #[error(transparent)]
    Sensing(#[from] crate::sensing::SensingError),
    /// The nominal plant is not of the same kind as the true plant.
    #[error("the nominal plant must be of the same kind as the plant")]
    NominalMismatch,
    /// The caller cancelled the run before it started (see the module's doc).
    #[error("cancelled by the caller before the run started")]
    Cancelled,
    /// A run of condition `robust`, `adrc` or `pid` whose spec has no resolved `[robust]`
    /// design (a spec made by hand without it).
    #[error("condition {0} needs the resolved robust design (RunSpec design.robust); resolve the scenario to get it")]
    MissingRobust(Condition),
    /// The run's full-rate `.npy` files could not be written.
    #[error("cannot write {path}: {reason}")]
    Output {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        reason: String,
    },
    /// No monomorphized simulator exists for these dimensions.
    #[error("n = {n} states with relative degree {rho} is not supported (n <= 8, rho <= 6)")]
    Dimensions {
        /// States.
        n: usize,
        /// Relative degree.
        rho: usize,
    },
}

#[cfg(test)]
mod tests {
    use super::*;
    use deadzone_core::WidthEstimator;

    /// A wrapped error is said once: its message is this error's, and it is not also this
    /// error's source (`{e:#}` would print it twice).
    #[test]
    fn wrapped_errors_say_their_message_once() {
        let core = WidthEstimator::<f64>::new([1.0; 2], f64::INFINITY).unwrap_err();
        let e = RunError::from(core);
        assert_eq!(e.to_string(), core.to_string());
        let source = std::error::Error::source(&e).map(|s| s.to_string());
        assert_ne!(
            source,
            Some(core.to_string()),
            "the message again as its source"
        );
    }
}
