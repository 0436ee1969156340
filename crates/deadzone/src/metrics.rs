//! Tracking metrics of a run, over every control instant (docs/scenario.md, "Metrics"):
//! [`Metrics::of`] a whole trajectory, or [`OnlineMetrics`] as the run goes (the same bits,
//! without keeping the trajectory).

use crate::sim::Recorder;
use crate::trajectory::{Row, Trajectory};

/// The first sample of the "last 20 %" of a run of `len` samples (`N = len − 1`):
/// `round(0.8 N)`.
#[inline]
pub fn tail_start(len: usize) -> usize {
    (0.8 * len.saturating_sub(1) as f64).round() as usize
}

/// Tracking metrics of the output error `e_k = y_k − z_m1,k` (`y = h(x)`) over `k = 0..N`, plus the final estimates and
/// the closest approach of `w` to the switch of `X(w)`.
///
/// In JSON every number round-trips, NaN and ±∞ included (`"NaN"`, `"inf"`: `min_abs_w` of a
/// run without steps is ∞), see [`crate::output::Real`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Metrics {
    /// `√(Σ e_k² / (N + 1))` \[unit of y\].
    #[serde(with = "crate::output::real::as_real")]
    pub rms: f64,
    /// RMS over the last 20 %, `k ≥ round(0.8 N)` \[unit of y\].
    #[serde(with = "crate::output::real::as_real")]
    pub rms_last20: f64,
    /// `max |e_k|` \[unit of y\].
    #[serde(with = "crate::output::real::as_real")]
    pub max_abs: f64,
    /// `max |e_k|` over the last 20 % \[unit of y\].
    #[serde(with = "crate::output::real::as_real")]
    pub max_abs_last20: f64,
    /// `IAE = T_s Σ |e_k|` \[unit of y · s\].
    #[serde(with = "crate::output::real::as_real")]
    pub iae: f64,
    /// `ISE = T_s Σ e_k²` \[(unit of y)² · s\].
    #[serde(with = "crate::output::real::as_real")]
    pub ise: f64,
    /// `ITAE = T_s Σ t_k |e_k|` \[unit of y · s²\].
    #[serde(with = "crate::output::real::as_real")]
    pub itae: f64,
    /// `d̂₊` at the last control instant.
    #[serde(with = "crate::output::real::as_real")]
    pub final_dhat_plus: f64,
    /// `d̂₋` at the last control instant.
    #[serde(with = "crate::output::real::as_real")]
    pub final_dhat_minus: f64,
    /// `min |w_k|` over `k ≥ 1`.
    #[serde(with = "crate::output::real::as_real")]
    pub min_abs_w: f64,
    /// Number of control instants `N + 1`.
    pub samples: usize,
}

impl Metrics {
    /// Every field's bits, in declaration order (`samples` as the integer it is): what
    /// "the same metrics bit for bit" compares, NaN by its bits.
    pub fn to_bits(&self) -> [u64; 11] {
        let m = self;
        let b = f64::to_bits;
        [
            b(m.rms),
            b(m.rms_last20),
            b(m.max_abs),
            b(m.max_abs_last20),
            b(m.iae),
            b(m.ise),
            b(m.itae),
            b(m.final_dhat_plus),
            b(m.final_dhat_minus),
            b(m.min_abs_w),
            m.samples as u64,
        ]
    }

    /// The metrics of a (non-empty) trajectory.
    pub fn of(traj: &Trajectory) -> Self {
        let len = traj.len();
        let tail_start = tail_start(len);
        let (mut ss, mut ss_tail, mut max, mut max_tail) = (0.0, 0.0, 0.0f64, 0.0f64);
        let (mut iae, mut itae) = (0.0, 0.0);
        for (k, e) in traj.error().enumerate() {
            let a = e.abs();
            ss += e * e;
            iae += a;
            itae += traj.t[k] * a;
            max = max.max(a);
            if k >= tail_start {
                ss_tail += e * e;
                max_tail = max_tail.max(a);
            }
        }
        let tail_len = len.saturating_sub(tail_start).max(1);
        let last = |c: &Vec<f64>| c.last().copied().unwrap_or(f64::NAN);
        Self {
            rms: (ss / len.max(1) as f64).sqrt(),
            rms_last20: (ss_tail / tail_len as f64).sqrt(),
            max_abs: max,
            max_abs_last20: max_tail,
            iae: traj.ts * iae,
            ise: traj.ts * ss,
            itae: traj.ts * itae,
            final_dhat_plus: last(&traj.dhat[0]),
            final_dhat_minus: last(&traj.dhat[1]),
            min_abs_w: traj
                .w
                .iter()
                .skip(1)
                .fold(f64::INFINITY, |m, w| m.min(w.abs())),
            samples: len,
        }
    }
}

/// The [`Metrics`] of a run computed as it goes: a [`Recorder`] whose
/// [`metrics`](Self::metrics) equal [`Metrics::of`] the trajectory of the same rows bit for
/// bit, for a complete run and for one that stopped early.
///
/// The sums run in the order of `k`, as in [`Metrics::of`]. The last-20 % figures start at
/// `round(0.8 N)` of the rows actually recorded, unknown until the run ends: the errors `e_k`
/// of the last `L(N_plan) = N_plan + 1 − round(0.8 N_plan)` rows are kept in a ring (the
/// most the tail of any shorter run can hold, since `L` grows with `N`) and summed at the
/// end. Memory: `8 L` bytes, about 1.6 bytes per planned step, reserved in
/// [`start`](Recorder::start); nothing else grows with the horizon.
#[derive(Debug, Clone, Default)]
pub struct OnlineMetrics {
    ts: f64,
    len: usize,
    ss: f64,
    iae: f64,
    itae: f64,
    max: f64,
    min_abs_w: f64,
    last_dhat: [f64; 2],
    /// The last `ring.len()` errors once full; `next` is where the next one goes.
    ring: Vec<f64>,
    next: usize,
}

impl OnlineMetrics {
    /// The metrics of the rows recorded so far (those of [`Metrics::of`] their trajectory).
    pub fn metrics(&self) -> Metrics {
        let len = self.len;
        let tail_start = tail_start(len);
        let tail = len - tail_start.min(len);
        // The ring holds rows len − ring.len() … len − 1 (all of them while not yet full),
        // oldest at `next` when full.
        let kept = self.ring.len().min(len);
        debug_assert!(tail <= kept || len == 0);
        let oldest = if len > self.ring.len() { self.next } else { 0 };
        let (mut ss_tail, mut max_tail) = (0.0, 0.0f64);
        for i in kept - tail.min(kept)..kept {
            let e = self.ring[(oldest + i) % self.ring.len().max(1)];
            ss_tail += e * e;
            max_tail = max_tail.max(e.abs());
        }
        let tail_len = len.saturating_sub(tail_start).max(1);
        let (final_dhat_plus, final_dhat_minus) = if len == 0 {
            (f64::NAN, f64::NAN)
        } else {
            (self.last_dhat[0], self.last_dhat[1])
        };
        Metrics {
            rms: (self.ss / len.max(1) as f64).sqrt(),
            rms_last20: (ss_tail / tail_len as f64).sqrt(),
            max_abs: self.max,
            max_abs_last20: max_tail,
            iae: self.ts * self.iae,
            ise: self.ts * self.ss,
            itae: self.ts * self.itae,
            final_dhat_plus,
            final_dhat_minus,
            min_abs_w: self.min_abs_w,
            samples: len,
        }
    }

    /// Rows recorded.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no row was recorded.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl Recorder for OnlineMetrics {
    fn start(&mut self, _n: usize, _rho: usize, ts: f64, rows: usize) {
        let keep = rows - tail_start(rows).min(rows);
        self.ring.clear();
        self.ring.resize(keep.max(1), 0.0);
        *self = Self {
            ts,
            min_abs_w: f64::INFINITY,
            last_dhat: [f64::NAN; 2],
            ring: std::mem::take(&mut self.ring),
            ..Self::default()
        };
    }

    #[inline(always)]
    fn record(&mut self, _: usize, row: &Row<'_>) {
        let e = row.y - row.zm1;
        let a = e.abs();
        self.ss += e * e;
        self.iae += a;
        self.itae += row.t * a;
        self.max = self.max.max(a);
        if self.len >= 1 {
            self.min_abs_w = self.min_abs_w.min(row.w.abs());
        }
        self.last_dhat = row.dhat;
        self.ring[self.next] = e;
        self.next += 1;
        if self.next == self.ring.len() {
            self.next = 0;
        }
        self.len += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        // e = [0, 1, −2, 1, 0] over N = 4, Ts = 0.5; tail k ≥ round(3.2) = 3.
        let mut t = Trajectory::with_capacity(1, 1, 0.5, 5);
        let e = [0.0, 1.0, -2.0, 1.0, 0.0];
        for (k, ek) in e.iter().enumerate() {
            t.t.push(k as f64 * 0.5);
            t.x[0].push(f64::NAN); // metrics read the output, not the first state
            t.y.push(*ek + 3.0);
            t.zm1.push(3.0);
            t.w.push(ek - 0.5);
            t.dhat[0].push(k as f64);
            t.dhat[1].push(-(k as f64));
        }
        let m = Metrics::of(&t);
        assert!((m.rms - (6.0f64 / 5.0).sqrt()).abs() < 1e-15);
        assert!((m.rms_last20 - (0.5f64).sqrt()).abs() < 1e-15);
        assert_eq!((m.max_abs, m.max_abs_last20), (2.0, 1.0));
        assert!((m.iae - 2.0).abs() < 1e-15 && (m.ise - 3.0).abs() < 1e-15);
        assert!((m.itae - 0.5 * (0.5 + 2.0 + 1.5)).abs() < 1e-15);
        assert_eq!((m.final_dhat_plus, m.final_dhat_minus), (4.0, -4.0));
        assert_eq!(m.min_abs_w, 0.5);
        assert_eq!(m.samples, 5);
    }

    /// A run that stopped at its first step has `min_abs_w = ∞` and NaN estimates: its JSON
    /// report reads back (serde_json alone writes `null` there and refuses it).
    #[test]
    fn non_finite_metrics_round_trip_through_json() {
        let mut t = Trajectory::with_capacity(1, 1, 0.5, 1);
        t.t.push(0.0);
        t.x[0].push(0.0);
        t.y.push(0.1);
        t.zm1.push(0.0);
        t.w.push(1.0);
        t.dhat[0].push(f64::NAN);
        t.dhat[1].push(0.0);
        let m = Metrics::of(&t);
        assert_eq!(m.min_abs_w, f64::INFINITY);
        let json = serde_json::to_string(&m).unwrap();
        assert!(json.contains(r#""min_abs_w":"inf""#), "{json}");
        let back: Metrics = serde_json::from_str(&json).unwrap();
        assert!(back.final_dhat_plus.is_nan());
        assert_eq!((back.min_abs_w, back.rms), (m.min_abs_w, m.rms));
    }

    /// A trajectory of `len` rows of awkward values (a deterministic sequence with signs,
    /// magnitudes over many decades, an occasional NaN in `w`).
    fn rows(len: usize, seed: u64) -> Trajectory {
        let mut t = Trajectory::with_capacity(2, 1, 1e-3, len);
        let mut s = seed;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            (u - 0.5) * 10f64.powi((s % 7) as i32 - 3)
        };
        for k in 0..len {
            let row = Row {
                t: k as f64 * 1e-3,
                x: &[next(), next()],
                y: next(),
                zm1: next(),
                w: if k % 97 == 5 { f64::NAN } else { next() },
                v: next(),
                u: next(),
                dhat: [next(), next()],
                ztilde: &[next()],
            };
            t.push(&row);
        }
        t
    }

    /// Online metrics equal `Metrics::of` bit for bit, for complete runs and for every
    /// early stop (the last-20 % window of the rows actually recorded).
    #[test]
    fn online_metrics_are_bit_identical_complete_or_stopped() {
        let mut online = OnlineMetrics::default();
        for planned_steps in [0usize, 1, 2, 3, 4, 5, 9, 10, 11, 37, 100, 1001] {
            let rows = planned_steps + 1;
            let full = rows_of(rows, planned_steps as u64);
            for len in 0..=rows {
                online.start(2, 1, full.ts, rows);
                let mut prefix = Trajectory::with_capacity(2, 1, full.ts, len);
                for k in 0..len {
                    let row = row_of(&full, k);
                    online.record(k, &row);
                    prefix.push(&row);
                }
                online.finish();
                assert_eq!(online.len(), len);
                assert_eq!(
                    online.metrics().to_bits(),
                    Metrics::of(&prefix).to_bits(),
                    "N = {planned_steps}, stopped after {len} rows"
                );
            }
        }
    }

    fn rows_of(len: usize, seed: u64) -> Trajectory {
        rows(len, seed)
    }

    fn row_of(t: &Trajectory, k: usize) -> Row<'_> {
        Row {
            t: t.t[k],
            x: &[],
            y: t.y[k],
            zm1: t.zm1[k],
            w: t.w[k],
            v: t.v[k],
            u: t.u[k],
            dhat: [t.dhat[0][k], t.dhat[1][k]],
            ztilde: &[],
        }
    }

    /// The ring keeps only the tail: its memory follows the planned steps' last 20 %, not
    /// the whole horizon.
    #[test]
    fn online_metrics_keep_only_the_tail() {
        let mut online = OnlineMetrics::default();
        online.start(4, 4, 1e-3, 1_000_001);
        assert_eq!(online.ring.len(), 1_000_001 - 800_000);
    }
}
