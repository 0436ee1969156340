//! Output files: CSV trajectories, full-rate `.npy` columns ([`npy`]), JSON reports (with [`Real`] for non-finite numbers),
//! Markdown tables, and atomic writes.

pub mod atomic;
pub mod csv;
pub mod npy;
pub mod real;
pub mod shortest;

pub use atomic::{remove_foreign_temps, remove_stale_temps, write_atomic, AtomicFile};
pub use real::Real;
pub use shortest::Shortest;

/// Errors while writing output.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A figure could not be drawn.
    #[error("cannot draw {path}: {reason}")]
    Plot {
        /// The file.
        path: std::path::PathBuf,
        /// The cause.
        reason: String,
    },
}
