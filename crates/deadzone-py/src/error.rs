//! The module's errors, [`BindingError`], and the Python exception of each (its
//! `From<BindingError> for PyErr`):
//!
//! - bad input (a scenario, a keyword argument, a length, a parameter the core refuses):
//!   `ValueError`;
//! - a file or folder (I/O, an output file, a study folder that another process is writing
//!   to, that holds another study, or whose records or manifest do not parse): `OSError`, or
//!   for an I/O error its subclass by kind (`FileNotFoundError`, `PermissionError`,
//!   `FileExistsError`, `IsADirectoryError`, `NotADirectoryError`);
//! - a run or study that the caller cancelled: `KeyboardInterrupt` (Ctrl-C raises the
//!   signal handler's own exception, [`interruptible`](crate::interrupt::interruptible));
//! - a Python exception (a failed conversion, a signal handler's): itself.
//!
//! The message is the error and its sources, `outer: inner: …`, as the CLI prints them
//! ([`error_chain`]): the field first, where the library names one.

use std::error::Error;
use std::io::ErrorKind;

use deadzone::plant::{ModelError, PlantError};
use deadzone::run::RunError;
use deadzone::scenario::{Condition, ScenarioError};
use deadzone::study::{ShardError, StudyError, UnknownMetric};
use pyo3::exceptions::{
    PyFileExistsError, PyFileNotFoundError, PyIsADirectoryError, PyKeyboardInterrupt,
    PyNotADirectoryError, PyOSError, PyPermissionError, PyValueError,
};
use pyo3::PyErr;

/// Why a call into the module failed. The library's errors are wrapped as they are
/// (transparent: their message is this error's, their source its source); the module's own
/// are its arguments' errors, each with the values its message shows. A message never
/// repeats its source: [`error_chain`] appends it.
#[derive(Debug, thiserror::Error)]
pub enum BindingError {
    /// A scenario that cannot be run (a field, the TOML syntax, the analysis verdict).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A run that cannot start.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A study that cannot be run or written.
    #[error(transparent)]
    Study(#[from] StudyError),
    /// A controller parameter or input the core refuses.
    #[error(transparent)]
    Core(#[from] deadzone_core::Error),
    /// The arm's parameters are refused.
    #[error(transparent)]
    Plant(#[from] PlantError),
    /// A text plant that cannot be built.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A Python exception: raised as it is.
    #[error(transparent)]
    Python(#[from] PyErr),
    /// A dict whose JSON is not a table (a non-finite number: JSON has none).
    #[error("scenario")]
    DictJson(#[source] serde_json::Error),
    /// A dict that has no TOML form.
    #[error("scenario")]
    DictToml(#[source] toml::ser::Error),
    /// A dict's key or value the scenario parser refuses, by its path in the dict
    /// (`deadzone.d_pluss`, `flex.F[1]`, `montecarlo.vary[1].uniform`) and the parser's reason
    /// (`unknown field `d_pluss`, expected `d_plus` or `d_minus``).
    #[error("{path}: {reason}")]
    DictField {
        /// The path of the key or value.
        path: String,
        /// Why the parser refuses it.
        reason: String,
    },
    /// A run's report that does not serialize.
    #[error("report")]
    Report(#[source] serde_json::Error),
    /// A name that is not a built-in scenario.
    #[error("scenario: {0:?} is not a built-in scenario (main, paper)")]
    NotBuiltin(String),
    /// A study kind that is not one.
    #[error("kind: {0:?} is not a study (sweep, montecarlo)")]
    NotAStudy(String),
    /// A keyword argument whose value is not one of its choices.
    #[error("{arg}: {got:?} is not one of {}", quoted(choices))]
    NotOneOf {
        /// The argument.
        arg: &'static str,
        /// The value given.
        got: String,
        /// The values it takes.
        choices: &'static [&'static str],
    },
    /// A controller argument the core refuses (its message is the source).
    #[error("{arg}")]
    Argument {
        /// The argument (`gamma/k_e`, `d_max`, `epsilon`, `dhat`).
        arg: &'static str,
        /// Why.
        #[source]
        source: deadzone_core::Error,
    },
    /// A metric name that is not one.
    #[error("metric")]
    Metric(#[source] UnknownMetric),
    /// A shard argument that gives no shard.
    #[error("shard")]
    Shard(#[source] ShardError),
    /// `deadzone.montecarlo` of a scenario without `[montecarlo]`.
    #[error("montecarlo: missing: deadzone.montecarlo needs a [montecarlo] table")]
    NoMonteCarlo,
    /// `runs` or `seed` given to a sweep.
    #[error("runs, seed: only a Monte Carlo study draws runs")]
    DrawsOfASweep,
    /// `pb` not as long as `f`.
    #[error("pb: {len} values where f has {f}")]
    PbLength {
        /// The length of `pb`.
        len: usize,
        /// The length of `f`.
        f: usize,
    },
    /// `epsilon` given with the crisp membership.
    #[error("epsilon: only the tanh membership has a width (membership = \"tanh\")")]
    EpsilonOfCrisp,
    /// The tanh membership without `epsilon`.
    #[error("epsilon: the tanh membership needs its width epsilon > 0")]
    TanhWithoutEpsilon,
    /// A run name that is not a run of the scenario.
    #[error("run: {name:?} is not a run of this scenario (runs: {})", runs.join(", "))]
    UnknownRun {
        /// The name given.
        name: String,
        /// The scenario's runs.
        runs: Vec<String>,
    },
    /// A scenario without runs, whose first run was asked for.
    #[error("run: the scenario has no runs")]
    NoRuns,
    /// A run of the robust family, whose controller has states the control law has not.
    #[error(
        "run {run:?}: condition {condition} is not available as a control law here (nodz, dz \
         and dzcomp are); run it with deadzone.run"
    )]
    NotAControlLaw {
        /// The run.
        run: String,
        /// Its condition.
        condition: Condition,
    },
    /// A controller state `[z_m, d̂₊, d̂₋]` of the wrong length.
    #[error(
        "controller state: {len} values where [zm (rho = {rho}), dhat+, dhat-] has {}",
        rho + 2
    )]
    ControllerState {
        /// The length given.
        len: usize,
        /// The relative degree.
        rho: usize,
    },
    /// A plant state `x` of the wrong length.
    #[error("x: {len} values where the {plant} has {n} states")]
    StateLength {
        /// The length given.
        len: usize,
        /// `"arm"` or `"plant"`.
        plant: &'static str,
        /// The plant's states.
        n: usize,
    },
    /// Points of the wrong width for the plant.
    #[error("points: {len} values a point where {plant} has {n} states")]
    PointLength {
        /// The values a point.
        len: usize,
        /// The plant.
        plant: String,
        /// Its states.
        n: usize,
    },
    /// A plant without a run to take the normal form from.
    #[error("points: {0} has no run to take T(x) from")]
    NoRunOf(String),
    /// A relative degree without a monomorphized instance.
    #[error("rho = {0} is not supported (1 to {max})", max = deadzone_core::MAX_RELATIVE_DEGREE)]
    Degree(usize),
}

impl BindingError {
    /// A run or study that the caller cancelled.
    fn is_cancelled(&self) -> bool {
        matches!(
            self,
            Self::Run(RunError::Cancelled) | Self::Study(StudyError::Cancelled)
        )
    }

    /// A file or folder that cannot be read or written, or a study folder that is not this
    /// study's to write: locked by another process, of another study, or with records or a
    /// manifest that do not parse. Everything else is input.
    fn is_file(&self) -> bool {
        match self {
            Self::Run(e) => matches!(e, RunError::Output { .. }),
            Self::Study(e) => match e {
                StudyError::Io { .. }
                | StudyError::Output(_)
                | StudyError::NotARecordLine { .. }
                | StudyError::NotAManifest { .. }
                | StudyError::Foreign { .. }
                | StudyError::Locked { .. }
                | StudyError::BadLock { .. } => true,
                StudyError::Scenario(_)
                | StudyError::Invalid(_)
                | StudyError::Shard(_)
                | StudyError::Cancelled => false,
                // A variant of a later library (the enum is non-exhaustive): input, until it
                // is listed here.
                _ => false,
            },
            // The library's input errors and the module's own argument errors.
            _ => false,
        }
    }
}

impl From<BindingError> for PyErr {
    fn from(e: BindingError) -> Self {
        match e {
            BindingError::Python(e) => e,
            e if e.is_cancelled() => PyKeyboardInterrupt::new_err(error_chain(&e)),
            e if e.is_file() => os_error(&e),
            e => PyValueError::new_err(error_chain(&e)),
        }
    }
}

/// `OSError`, or its subclass for the kind of the first I/O error among `e`'s sources.
fn os_error(e: &BindingError) -> PyErr {
    let message = error_chain(e);
    let io_kind = std::iter::successors(Some(e as &(dyn Error + 'static)), |&s| s.source())
        .find_map(|s| s.downcast_ref::<std::io::Error>())
        .map(std::io::Error::kind);
    match io_kind {
        Some(ErrorKind::NotFound) => PyFileNotFoundError::new_err(message),
        Some(ErrorKind::PermissionDenied) => PyPermissionError::new_err(message),
        Some(ErrorKind::AlreadyExists) => PyFileExistsError::new_err(message),
        Some(ErrorKind::IsADirectory) => PyIsADirectoryError::new_err(message),
        Some(ErrorKind::NotADirectory) => PyNotADirectoryError::new_err(message),
        _ => PyOSError::new_err(message),
    }
}

/// An error and its sources, `outer: inner: …`, as the CLI prints them.
pub fn error_chain(e: &dyn Error) -> String {
    let mut text = e.to_string().trim_end().to_owned();
    let mut source = e.source();
    while let Some(s) = source {
        // A cause already in the text (the TOML parser's, whose message ends in a newline
        // that the scenario's error trims) is not said twice.
        let s_text = s.to_string().trim_end().to_owned();
        if !text.contains(&s_text) {
            text.push_str(": ");
            text.push_str(&s_text);
        }
        source = s.source();
    }
    text
}

/// `"a", "b", "c"`.
fn quoted(choices: &[&str]) -> String {
    choices
        .iter()
        .map(|c| format!("{c:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}
