//! What a run keeps of its control instants: the [`Recorder`] the loop hands every
//! [`Row`] to.
//!
//! The simulation is generic over its recorder (monomorphized: no dynamic dispatch in the hot
//! loop). Implementations:
//!
//! - [`Trajectory`]: every row, in memory (tests, the Python API, small runs);
//! - [`OnlineMetrics`](crate::metrics::OnlineMetrics): the [`Metrics`](crate::Metrics) of
//!   every instant, computed as the run goes, bit-identical to
//!   [`Metrics::of`](crate::Metrics::of) of the whole trajectory;
//! - [`Recording`](crate::recording::Recording): metrics online plus a bounded, decimated
//!   trajectory and optionally full-rate `.npy` files streamed to disk (the CLI's runs);
//! - `()` keeps nothing; a pair `(A, B)` gives both the same rows.
//!
//! A recorder that needs memory reserves it in [`start`](Recorder::start): the loop itself
//! allocates nothing (`crates/deadzone/tests/no_alloc.rs`).

use crate::trajectory::{Row, Trajectory};

/// Receives the rows of one run, in order of `k`.
pub trait Recorder {
    /// Before the first row: `n` states, relative degree `rho`, control period `ts` \[s\]
    /// and the `rows = N + 1` control instants planned (a run that stops early records
    /// fewer). Resets what an earlier run left.
    fn start(&mut self, n: usize, rho: usize, ts: f64, rows: usize);

    /// Row `k` (`k = 0, 1, …`, each once, in order).
    fn record(&mut self, k: usize, row: &Row<'_>);

    /// After the last row, whether the run completed or stopped early (a recorder that
    /// streams to disk finishes its files here).
    #[inline(always)]
    fn finish(&mut self) {}
}

impl Recorder for () {
    #[inline(always)]
    fn start(&mut self, _: usize, _: usize, _: f64, _: usize) {}
    #[inline(always)]
    fn record(&mut self, _: usize, _: &Row<'_>) {}
}

impl<A: Recorder, B: Recorder> Recorder for (A, B) {
    #[inline(always)]
    fn start(&mut self, n: usize, rho: usize, ts: f64, rows: usize) {
        self.0.start(n, rho, ts, rows);
        self.1.start(n, rho, ts, rows);
    }
    #[inline(always)]
    fn record(&mut self, k: usize, row: &Row<'_>) {
        self.0.record(k, row);
        self.1.record(k, row);
    }
    #[inline(always)]
    fn finish(&mut self) {
        self.0.finish();
        self.1.finish();
    }
}

impl<Rec: Recorder + ?Sized> Recorder for &mut Rec {
    #[inline(always)]
    fn start(&mut self, n: usize, rho: usize, ts: f64, rows: usize) {
        (**self).start(n, rho, ts, rows)
    }
    #[inline(always)]
    fn record(&mut self, k: usize, row: &Row<'_>) {
        (**self).record(k, row)
    }
    #[inline(always)]
    fn finish(&mut self) {
        (**self).finish()
    }
}

/// Every row, reserved whole in `start` (a trajectory kept from an earlier run of the same
/// length is reused without allocating).
impl Recorder for Trajectory {
    fn start(&mut self, n: usize, rho: usize, ts: f64, rows: usize) {
        *self = std::mem::take(self).reset(n, rho, ts, rows);
    }

    #[inline(always)]
    fn record(&mut self, _: usize, row: &Row<'_>) {
        self.push(row);
    }
}
