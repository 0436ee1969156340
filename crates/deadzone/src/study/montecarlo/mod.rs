//! `deadzone montecarlo`: true widths and plant parameters drawn from declared
//! distributions, unknown to the compensator, which keeps its nominal design:
//!
//! ```toml
//! [montecarlo]
//! runs = 1000
//! seed = 1
//!
//! [[montecarlo.vary]]
//! field = "deadzone.d_plus"
//! uniform = [0.1, 0.4]
//!
//! [[montecarlo.vary]]
//! field = "plant.I"
//! normal = { mean = 1.5, sd = 0.1, min = 1.2, max = 1.8 }
//! ```
//!
//! Draw `k` comes from a ChaCha8 generator seeded with `seed` on stream `k`, so every run
//! is reproducible on its own, whatever the thread count, order or shard.
//!
//! - `plan`: the draws and the jobs ([`draw`], [`plan`](plan()), [`plan_shard`]);
//! - `summary`: the summary files of [`write()`] and [`converged`];
//! - `margin_calls`: how well the robustness margin called the failing draws;
//! - `worst`: the worst runs of every case and condition, run again under `worst/`.

mod margin_calls;
mod plan;
mod summary;
mod worst;

use std::path::{Path, PathBuf};

use crate::output::OutputError;
use crate::scenario::Scenario;
use crate::study::record::RunRecord;

/// The study table, defined with the scenario schema.
pub use crate::scenario::studies::{Distribution, MonteCarloSpec, Normal, Vary};

pub use plan::{draw, plan, plan_shard};
pub use summary::converged;

use summary::write_summary;
use worst::write_worst;

/// Writes `summary.csv` (one row per run), `stats.csv` and `summary.md` (mean, median,
/// 5/95 % of every metric per case and condition, convergence rate, failures),
/// histograms, the percentile bands of the error over time (`bands.csv`, one row per case,
/// condition and time bin, and the figures `bands_<case>_<condition>`, see
/// [`profile`](crate::study::profile)), and the worst runs' trajectories and figures under
/// `worst/`.
///
/// Returns the files and the text of `summary.md`, as computed here (to print it, never
/// read it back: the folder is another process's once this one has released it).
pub fn write(dir: &Path, s: &Scenario, records: &[RunRecord]) -> Result<Written, OutputError> {
    let mc = s.montecarlo.as_ref().expect("planned");
    // The worst runs are run again while the summary's figures are drawn.
    let (summary, worst) = crate::parallel::join(
        || write_summary(dir, s, records),
        || write_worst(dir, s, records, mc.keep_worst),
    );
    let (mut files, summary) = summary?;
    files.extend(worst?);
    Ok(Written { files, summary })
}

/// What [`write()`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// The files.
    pub files: Vec<PathBuf>,
    /// The text of `summary.md`.
    pub summary: String,
}
