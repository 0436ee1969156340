//! Why a study cannot go on: [`StudyError`], the error of everything in [`study`](super).

use std::path::PathBuf;

use crate::output::OutputError;
use crate::scenario::ScenarioError;

use super::shard::ShardError;

/// Errors of a study.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// The study definition is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// Output failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A shard argument or folder is invalid.
    #[error("{0}")]
    Invalid(String),
    /// A `--shard` argument gives no shard.
    #[error(transparent)]
    Shard(#[from] ShardError),
    /// A file or folder could not be read or created.
    #[error("cannot read or create {path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A line of the record file that is not a record of this version of deadzone (a torn
    /// last line is not one: see [`jsonl`](super::jsonl)).
    #[error(
        "{path}, line {line}: not a run record (delete the line to run that job again): {source}"
    )]
    NotARecordLine {
        /// The record file.
        path: PathBuf,
        /// The line, from 1.
        line: usize,
        /// Why it does not parse.
        #[source]
        source: serde_json::Error,
    },
    /// `manifest.json` does not parse.
    #[error("{path} is not a study manifest: {source}")]
    NotAManifest {
        /// The file.
        path: PathBuf,
        /// Why it does not parse.
        #[source]
        source: serde_json::Error,
    },
    /// The folder holds records of another study.
    #[error(
        "{dir} holds {what} of another study (identity {found}; this study is {expected}): {hint}"
    )]
    Foreign {
        /// The folder.
        dir: PathBuf,
        /// What is foreign (the records, one record, a shard).
        what: String,
        /// The identity found.
        found: String,
        /// This study's identity.
        expected: String,
        /// What to do.
        hint: &'static str,
    },
    /// Another live process holds the folder's lock.
    #[error("another deadzone process (pid {pid}) is writing to {dir}")]
    Locked {
        /// The folder.
        dir: PathBuf,
        /// The process holding `.lock`.
        pid: u32,
    },
    /// The caller cancelled the study (see [`record_cancellable`](super::record_cancellable)):
    /// the records written until then stay, and `--resume` (or
    /// [`Start::Resume`](super::Start::Resume)) continues from them.
    #[error("cancelled by the caller")]
    Cancelled,
    /// A lock file without a pid.
    #[error("{path} holds no process id ({content:?}); if no deadzone process is writing to {dir}, remove it")]
    BadLock {
        /// The lock file.
        path: PathBuf,
        /// The folder.
        dir: PathBuf,
        /// What it holds.
        content: String,
    },
}
