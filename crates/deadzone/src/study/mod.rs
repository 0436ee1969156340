//! Studies: many closed-loop runs of one scenario file, in parallel, recorded run by run.
//!
//! - [`compare`]: the adaptive fuzzy compensator against the baselines on one scenario;
//! - [`sweep`]: a grid over numeric scenario fields;
//! - [`montecarlo`]: true widths and plant parameters drawn from distributions, unknown to
//!   the compensator, which keeps its nominal design.
//!
//! Every run of a sweep or Monte Carlo study is a [`RunRecord`] appended as one line to the
//! folder's record file `runs/records.jsonl` as soon as it is done ([`jsonl`]), so an
//! interrupted study loses at most the runs under way, and `--resume` skips the runs it
//! already has. `--shard i/N` runs the indices `k ≡ i (mod N)` ([`Shard`]; `auto` reads the
//! batch system's job array); [`merge`] joins shard folders, and the record file and the
//! summary are written from the records sorted by index, so the merged result equals a
//! single-machine run bit for bit.
//!
//! A study folder cannot be mixed, raced or left dirty ([`folder`] has the details):
//!
//! ```text
//! <out>/<name>/<kind>/  .lock  manifest.json  study.toml  runs/records.jsonl  summary...
//! ```
//!
//! - every record and the manifest carry the study's [`Identity`], the SHA-256 of its kind
//!   and resolved definition (`study.toml`); `--resume`, a fresh run and [`merge`] refuse a
//!   folder holding records of another identity (a fresh run replaces them only when asked,
//!   [`Start::Overwrite`], `--overwrite` on the command line);
//! - `.lock` holds the pid of the one process writing there; a second one is refused, a
//!   lock left by a killed process is taken over;
//! - temporary files are removed on every error path, and those of killed processes when
//!   the next study starts in the folder; reading records ignores them, and the torn last
//!   line a killed process may leave in the record file;
//! - non-finite numbers (the NaN widths of a job that could not be set up, an infinite
//!   `min_abs_w`) are stored as `"NaN"`, `"inf"`, `"-inf"` and read back
//!   ([`output::Real`](crate::output::Real)).
//!
//! A study killed at any moment and resumed leaves its folder byte-identical to an
//! uninterrupted run (tested with SIGKILL at several points).

pub mod compare;
mod csv;
mod error;
pub mod failures;
pub mod folder;
mod job;
pub mod jsonl;
mod merge;
pub mod metric;
pub mod montecarlo;
pub mod profile;
pub mod record;
pub mod shard;
mod stats;
pub mod sweep;

pub use csv::{records_csv, records_csv_with};
pub use error::StudyError;
pub use failures::Failures;
pub use folder::{
    lock_holder, read_manifest, read_records, record_path, Identity, Manifest, Start, StudyFolder,
    StudyKind,
};
pub use job::{
    record, record_cancellable, record_shared, runs_with, tapes_for, total_steps, Job, JobRecorder,
};
pub use merge::{merge, Merged};
pub use metric::{Metric, UnknownMetric};
pub use profile::{Bands, ErrorProfile};
pub use record::RunRecord;
pub use shard::{Shard, ShardError};
pub(crate) use stats::quantile;
pub use stats::Stats;
