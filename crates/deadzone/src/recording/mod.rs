//! What a run keeps for the people who look at it: [`Recording`], a [`Recorder`] of bounded
//! memory.
//!
//! - the [`Metrics`] of every control instant, online ([`OnlineMetrics`], the same bits as
//!   [`Metrics::of`] the full trajectory);
//! - a trajectory of at most [`Recording::LIMIT`] rows for the figures and the CSV
//!   ([`Decimated`]: the instants `k = 0, m, 2m, …` and the last one, `m = 1` while the run
//!   has at most `LIMIT` instants, else `m = ⌈(N + 1)/(LIMIT − 1)⌉`);
//! - optionally every instant as `.npy` files streamed to disk as the run goes
//!   ([`NpyStreams`]);
//! - optionally `‖z̃‖`, `‖d̃‖`, `V` of every instant beside Theorem 1's bound
//!   ([`TheoremMonitor`], its largest values per block of the horizon).
//!
//! Memory: at most `LIMIT` rows of `n + ρ + 8` numbers, plus the last 20 % of the errors for
//! the metrics (8 bytes a planned step; see [`OnlineMetrics`]) and the theorem's
//! [`BLOCKS`](crate::theorem::monitor::BLOCKS) blocks, whatever the horizon.

pub mod decimated;
pub mod npy;

pub use decimated::Decimated;
pub use npy::NpyStreams;

use std::path::PathBuf;

use crate::metrics::{Metrics, OnlineMetrics};
use crate::output::OutputError;
use crate::sim::Recorder;
use crate::theorem::{Measured, TheoremMonitor};
use crate::trajectory::{Row, Trajectory};

/// Metrics online, a bounded trajectory and optional `.npy` streams (see the module). Its
/// default keeps every instant ([`Recording::full`]).
#[derive(Debug)]
pub struct Recording {
    metrics: OnlineMetrics,
    rows: Decimated,
    npy: Option<NpyStreams>,
    theorem: Option<TheoremMonitor>,
}

impl Default for Recording {
    fn default() -> Self {
        Self::full(Trajectory::default())
    }
}

impl Recording {
    /// The rows a bounded recording keeps in memory at most: 2²¹ (about 270 MB for `n = 4`,
    /// `ρ = 4`; the paper's 1 800 001-instant runs still fit whole).
    pub const LIMIT: usize = 1 << 21;

    /// At most [`LIMIT`](Self::LIMIT) rows in memory.
    pub fn bounded() -> Self {
        Self::with_limit(Self::LIMIT)
    }

    /// At most `limit` rows in memory (at least 2).
    pub fn with_limit(limit: usize) -> Self {
        Self::of_rows(Decimated::new(limit))
    }

    /// Every row in memory, reusing the memory of `buffer` (the Python API, tests).
    pub fn full(buffer: Trajectory) -> Self {
        Self::of_rows(Decimated::full_into(buffer))
    }

    fn of_rows(rows: Decimated) -> Self {
        Self {
            metrics: OnlineMetrics::default(),
            rows,
            npy: None,
            theorem: None,
        }
    }

    /// Also measures `‖z̃‖`, `‖d̃‖` and `V` beside Theorem 1's bound.
    pub fn with_theorem(mut self, monitor: TheoremMonitor) -> Self {
        self.theorem = Some(monitor);
        self
    }

    /// Whether it measures for Theorem 1.
    pub fn has_theorem(&self) -> bool {
        self.theorem.is_some()
    }

    /// What the theorem's monitor measured (none without [`with_theorem`](Self::with_theorem)).
    pub fn theorem(&self) -> Option<Measured> {
        self.theorem.as_ref().map(TheoremMonitor::measured)
    }

    /// Also streams every instant to `.npy` files.
    pub fn with_npy(mut self, npy: NpyStreams) -> Self {
        self.npy = Some(npy);
        self
    }

    /// The metrics of every instant recorded.
    pub fn metrics(&self) -> Metrics {
        self.metrics.metrics()
    }

    /// The instants recorded (all of them, not only those kept).
    pub fn len(&self) -> usize {
        self.metrics.len()
    }

    /// Whether no instant was recorded.
    pub fn is_empty(&self) -> bool {
        self.metrics.is_empty()
    }

    /// The stride `m` of the trajectory kept (1: every instant).
    pub fn every(&self) -> usize {
        self.rows.every()
    }

    /// The trajectory kept.
    pub fn trajectory(&self) -> &Trajectory {
        self.rows.trajectory()
    }

    /// The trajectory kept, moved out.
    pub fn take_trajectory(&mut self) -> Trajectory {
        self.rows.take_trajectory()
    }

    /// The `.npy` files written (none without [`with_npy`](Self::with_npy)), or why they
    /// could not be, once the run has finished.
    pub fn take_npy(&mut self) -> Result<Vec<PathBuf>, OutputError> {
        match self.npy.as_mut().and_then(NpyStreams::take_result) {
            Some(r) => r,
            None => Ok(Vec::new()),
        }
    }
}

impl Recorder for Recording {
    fn start(&mut self, n: usize, rho: usize, ts: f64, rows: usize) {
        self.metrics.start(n, rho, ts, rows);
        self.rows.start(n, rho, ts, rows);
        if let Some(npy) = &mut self.npy {
            npy.start(n, rho, ts, rows);
        }
        if let Some(m) = &mut self.theorem {
            m.start(n, rho, ts, rows);
        }
    }

    #[inline(always)]
    fn record(&mut self, k: usize, row: &Row<'_>) {
        self.metrics.record(k, row);
        self.rows.record(k, row);
        if let Some(npy) = &mut self.npy {
            npy.record(k, row);
        }
        if let Some(m) = &mut self.theorem {
            m.record(k, row);
        }
    }

    fn finish(&mut self) {
        self.metrics.finish();
        self.rows.finish();
        if let Some(npy) = &mut self.npy {
            npy.finish();
        }
    }
}
