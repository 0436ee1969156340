//! A trajectory of bounded size: every `m`-th control instant and the last one.

use crate::sim::Recorder;
use crate::trajectory::{Row, Trajectory};

/// Keeps the rows `k = 0, m, 2m, …` and the last row recorded (so a stopped run ends where it
/// stopped), at most `limit` rows in all: for `rows = N + 1` planned instants the stride is
/// `m = 1` if `rows ≤ limit`, else `m = ⌈rows / (limit − 1)⌉`. With `limit = usize::MAX`
/// it keeps every row.
#[derive(Debug, Clone, Default)]
pub struct Decimated {
    limit: usize,
    every: usize,
    /// Rows to skip before the next kept one.
    countdown: usize,
    traj: Trajectory,
    /// The newest row not kept (yet), if any: appended by `finish` when it is the last.
    pending: Pending,
}

#[derive(Debug, Clone, Default)]
struct Pending {
    valid: bool,
    t: f64,
    x: Vec<f64>,
    y: f64,
    zm1: f64,
    w: f64,
    v: f64,
    u: f64,
    dhat: [f64; 2],
    ztilde: Vec<f64>,
}

/// The stride of a recording of at most `limit` rows (at least 2) of a run of `rows` control
/// instants (see [`Decimated`]).
pub fn stride(rows: usize, limit: usize) -> usize {
    if rows <= limit {
        1
    } else {
        rows.div_ceil(limit.max(2) - 1)
    }
}

impl Decimated {
    /// At most `limit` rows (at least 2).
    pub fn new(limit: usize) -> Self {
        Self {
            limit: limit.max(2),
            every: 1,
            ..Self::default()
        }
    }

    /// Every row.
    pub fn full() -> Self {
        Self::new(usize::MAX)
    }

    /// As [`full`](Self::full), reusing the memory of `buffer`.
    pub fn full_into(buffer: Trajectory) -> Self {
        Self {
            traj: buffer,
            ..Self::full()
        }
    }

    /// The stride `m` of the run (1: every row).
    pub fn every(&self) -> usize {
        self.every
    }

    /// The rows kept.
    pub fn trajectory(&self) -> &Trajectory {
        &self.traj
    }

    /// The rows kept, moved out (an empty trajectory is left).
    pub fn take_trajectory(&mut self) -> Trajectory {
        std::mem::take(&mut self.traj)
    }
}

impl Recorder for Decimated {
    fn start(&mut self, n: usize, rho: usize, ts: f64, rows: usize) {
        self.every = stride(rows, self.limit);
        self.countdown = 0;
        let kept = if self.every == 1 {
            rows
        } else {
            rows.div_ceil(self.every) + 1
        };
        // The time between kept rows (`m T_s`): what a figure holds a sample for.
        self.traj.start(n, rho, ts * self.every as f64, kept);
        self.pending.valid = false;
        self.pending.x.resize(n, 0.0);
        self.pending.ztilde.resize(rho, 0.0);
    }

    #[inline(always)]
    fn record(&mut self, k: usize, row: &Row<'_>) {
        if self.countdown == 0 {
            self.traj.push(row);
            self.countdown = self.every - 1;
            self.pending.valid = false;
            return;
        }
        self.countdown -= 1;
        let p = &mut self.pending;
        p.valid = true;
        p.t = row.t;
        for (d, s) in p.x.iter_mut().zip(row.x) {
            *d = *s;
        }
        (p.y, p.zm1, p.w, p.v, p.u, p.dhat) = (row.y, row.zm1, row.w, row.v, row.u, row.dhat);
        for (d, s) in p.ztilde.iter_mut().zip(row.ztilde) {
            *d = *s;
        }
        let _ = k;
    }

    fn finish(&mut self) {
        let p = &mut self.pending;
        if p.valid {
            p.valid = false;
            self.traj.push(&Row {
                t: p.t,
                x: &p.x,
                y: p.y,
                zm1: p.zm1,
                w: p.w,
                v: p.v,
                u: p.u,
                dhat: p.dhat,
                ztilde: &p.ztilde,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn feed(d: &mut Decimated, rows: usize, stop: usize) {
        d.start(1, 1, 0.5, rows);
        for k in 0..stop {
            d.record(
                k,
                &Row {
                    t: k as f64 * 0.5,
                    x: &[k as f64],
                    y: 2.0 * k as f64,
                    zm1: 0.0,
                    w: 0.0,
                    v: 0.0,
                    u: 0.0,
                    dhat: [k as f64, 0.0],
                    ztilde: &[-(k as f64)],
                },
            );
        }
        d.finish();
    }

    /// Rows 0, m, 2m, … and the last; never more than the limit; the full rate when the
    /// run fits.
    #[test]
    fn keeps_every_mth_row_and_the_last_within_the_limit() {
        let mut d = Decimated::new(10);
        feed(&mut d, 10, 10);
        assert_eq!(d.every(), 1);
        assert_eq!(d.trajectory().len(), 10);
        // 101 rows in at most 10: m = ⌈101/9⌉ = 12, rows 0, 12, …, 96 and 100.
        feed(&mut d, 101, 101);
        assert_eq!(d.every(), 12);
        let t = d.trajectory();
        let ks: Vec<usize> = t.x[0].iter().map(|&k| k as usize).collect();
        assert_eq!(ks, vec![0, 12, 24, 36, 48, 60, 72, 84, 96, 100]);
        assert_eq!(t.y[9], 200.0);
        assert_eq!(t.ztilde[0][9], -100.0);
        assert_eq!(t.dhat[0][9], 100.0);
        // A run that stopped at row 30 (k = 29) ends there; one that stopped on a kept row
        // is not repeated.
        feed(&mut d, 101, 30);
        let ks: Vec<f64> = d.trajectory().t.iter().map(|t| t / 0.5).collect();
        assert_eq!(ks, vec![0.0, 12.0, 24.0, 29.0]);
        feed(&mut d, 101, 25);
        assert_eq!(d.trajectory().len(), 3);
        for (rows, limit) in [(1_000_001, 1 << 10), (2_097_153, 1 << 21), (7, 2)] {
            let m = stride(rows, limit);
            assert!(
                (rows - 1) / m + 2 <= limit,
                "{rows} rows, limit {limit}: m = {m}"
            );
        }
        assert_eq!(stride(2_097_152, 1 << 21), 1);
    }
}
