//! The error profile of a run and percentile bands of the error over time across runs.
//!
//! A run's [`ErrorProfile`] is the RMS of the output error `e_k = y_k − z_m1,k` over each of
//! `B` ([`BINS`], fewer for runs of fewer steps) equal time bins of the horizon `T = N T_s`:
//! sample `k` (at `t_k = k T_s`, `k = 0..N`) falls into bin `b(k) = min(B − 1, ⌊k B / N⌋)`,
//! so bin `b` spans `[b T/B, (b + 1) T/B)` (the last one closed), and
//!
//! ```text
//! rms_b = √( Σ_{b(k) = b} e_k² / #{k : b(k) = b} )       [unit of y]
//! ```
//!
//! over the recorded samples (NaN for a bin a stopped run did not reach). It is one field of
//! the run's record, so the bands of a study come from its records alone: resumable and
//! mergeable across shards bit for bit.
//!
//! [`bands`] gives, per bin, the 5, 25, 50, 75 and 95 % percentiles of `rms_b` across runs
//! (linear interpolation between order statistics, as [`super::Stats`]); [`bands_csv`] and
//! the figure `bands_<case>_<condition>` of a study show them.

use serde::{Deserialize, Serialize};

use crate::output::Real;
use crate::plot;

use super::quantile;

/// Time bins of a run's error profile (fewer when the run has fewer control steps).
pub const BINS: usize = 100;

/// The percentiles of [`Bands`], as fractions.
pub const PERCENTILES: [f64; 5] = [0.05, 0.25, 0.5, 0.75, 0.95];

/// The names of [`PERCENTILES`] in CSV headers.
pub const PERCENTILE_NAMES: [&str; 5] = ["p5", "p25", "p50", "p75", "p95"];

/// The RMS of the output error over equal time bins of one run (see the module).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "ProfileFile", into = "ProfileFile")]
pub struct ErrorProfile {
    /// The horizon `T = N T_s` \[s\]: bin `b` of `B` spans `[b T/B, (b + 1) T/B)`.
    pub horizon: f64,
    /// `rms_b`, one per bin \[unit of y\] (NaN where the run recorded no sample).
    pub rms: Vec<f64>,
}

/// The bin of sample `k` of a run of `steps` control steps in `bins` bins.
fn bin_of(k: usize, steps: usize, bins: usize) -> usize {
    if steps == 0 {
        return 0;
    }
    ((k as u128 * bins as u128 / steps as u128) as usize).min(bins - 1)
}

impl ErrorProfile {
    /// The profile of the errors `e_k`, `k = 0, 1, …` (all `N + 1`, or those before a stop)
    /// of a run planned for `steps = N` control periods of `ts` seconds.
    pub fn of(errors: impl IntoIterator<Item = f64>, steps: usize, ts: f64) -> Self {
        let bins = BINS.min(steps.max(1));
        let mut sum = vec![0.0; bins];
        let mut count = vec![0usize; bins];
        for (k, e) in errors.into_iter().enumerate().take(steps + 1) {
            let b = bin_of(k, steps, bins);
            sum[b] += e * e;
            count[b] += 1;
        }
        Self {
            horizon: steps as f64 * ts,
            rms: sum
                .iter()
                .zip(&count)
                .map(|(s, &c)| {
                    if c == 0 {
                        f64::NAN
                    } else {
                        (s / c as f64).sqrt()
                    }
                })
                .collect(),
        }
    }

    /// The start and end times of bin `b` \[s\].
    pub fn bin_span(&self, b: usize) -> (f64, f64) {
        let w = self.horizon / self.rms.len() as f64;
        (b as f64 * w, (b + 1) as f64 * w)
    }

    /// The width of a bin \[s\].
    pub fn bin_width(&self) -> f64 {
        self.horizon / self.rms.len().max(1) as f64
    }
}

/// The [`ErrorProfile`] of a run computed as it goes: a
/// [`Recorder`](crate::sim::Recorder) whose [`profile`](Self::profile) equals
/// [`ErrorProfile::of`] the errors of the same rows bit for bit (the sums of each bin run in
/// the order of `k`). Fixed memory: [`BINS`] sums and counts; the bin of the next row is
/// found by comparing `k` with the first row of the next bin, computed once a bin.
#[derive(Debug, Clone)]
pub struct OnlineProfile {
    steps: usize,
    ts: f64,
    bins: usize,
    sum: [f64; BINS],
    count: [usize; BINS],
    bin: usize,
    /// The first `k` of bin `bin + 1` (`usize::MAX` in the last bin).
    next_start: usize,
}

impl Default for OnlineProfile {
    fn default() -> Self {
        Self {
            steps: 0,
            ts: 0.0,
            bins: 1,
            sum: [0.0; BINS],
            count: [0; BINS],
            bin: 0,
            next_start: usize::MAX,
        }
    }
}

/// The first `k` with [`bin_of`]`(k) ≥ b` for `1 ≤ b < bins` (`⌈b N / B⌉`), or `usize::MAX`
/// from the last bin on.
fn bin_start(b: usize, steps: usize, bins: usize) -> usize {
    if b >= bins || steps == 0 {
        return usize::MAX;
    }
    (b as u128 * steps as u128).div_ceil(bins as u128) as usize
}

impl OnlineProfile {
    /// The profile of the rows recorded so far.
    pub fn profile(&self) -> ErrorProfile {
        ErrorProfile {
            horizon: self.steps as f64 * self.ts,
            rms: self.sum[..self.bins]
                .iter()
                .zip(&self.count[..self.bins])
                .map(|(s, &c)| {
                    if c == 0 {
                        f64::NAN
                    } else {
                        (s / c as f64).sqrt()
                    }
                })
                .collect(),
        }
    }
}

impl crate::sim::Recorder for OnlineProfile {
    fn start(&mut self, _n: usize, _rho: usize, ts: f64, rows: usize) {
        let steps = rows.saturating_sub(1);
        let bins = BINS.min(steps.max(1));
        *self = Self {
            steps,
            ts,
            bins,
            next_start: bin_start(1, steps, bins),
            ..Self::default()
        };
    }

    #[inline(always)]
    fn record(&mut self, k: usize, row: &crate::trajectory::Row<'_>) {
        if k == self.next_start {
            self.bin += 1;
            self.next_start = bin_start(self.bin + 1, self.steps, self.bins);
        }
        if k > self.steps {
            return;
        }
        let e = row.y - row.zm1;
        self.sum[self.bin] += e * e;
        self.count[self.bin] += 1;
    }
}

/// The form of a profile in a record file: every number a [`Real`] (NaN as `"NaN"`).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProfileFile {
    horizon: Real,
    rms: Vec<Real>,
}

impl From<ProfileFile> for ErrorProfile {
    fn from(f: ProfileFile) -> Self {
        Self {
            horizon: f.horizon.0,
            rms: f.rms.into_iter().map(|x| x.0).collect(),
        }
    }
}

impl From<ErrorProfile> for ProfileFile {
    fn from(p: ErrorProfile) -> Self {
        Self {
            horizon: Real(p.horizon),
            rms: p.rms.into_iter().map(Real).collect(),
        }
    }
}

/// Percentile bands of error profiles across runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Bands {
    /// The horizon of the profiles \[s\].
    pub horizon: f64,
    /// The number of profiles combined.
    pub runs: usize,
    /// Per bin, the number of finite `rms_b` values the percentiles are taken over.
    pub n: Vec<usize>,
    /// Per bin, the [`PERCENTILES`] of `rms_b` (NaN where no run has a value).
    pub q: Vec<[f64; 5]>,
}

impl Bands {
    /// The centre time of every bin \[s\].
    pub fn centres(&self) -> Vec<f64> {
        let w = self.horizon / self.q.len().max(1) as f64;
        (0..self.q.len()).map(|b| (b as f64 + 0.5) * w).collect()
    }

    /// Percentile `i` of [`PERCENTILES`] over time.
    pub fn series(&self, i: usize) -> Vec<f64> {
        self.q.iter().map(|q| q[i]).collect()
    }
}

/// The bands of `profiles`: those of the horizon and bin count of the first one (the others
/// are not comparable bin by bin and are left out). `None` without profiles.
pub fn bands<'a>(profiles: impl IntoIterator<Item = &'a ErrorProfile>) -> Option<Bands> {
    let mut iter = profiles.into_iter();
    let first = iter.next()?;
    let bins = first.rms.len();
    let same: Vec<&ErrorProfile> = std::iter::once(first)
        .chain(iter.filter(|p| p.rms.len() == bins && p.horizon == first.horizon))
        .collect();
    let mut n = Vec::with_capacity(bins);
    let mut q = Vec::with_capacity(bins);
    let mut column = Vec::with_capacity(same.len());
    for b in 0..bins {
        column.clear();
        column.extend(same.iter().map(|p| p.rms[b]).filter(|v| v.is_finite()));
        column.sort_by(f64::total_cmp);
        n.push(column.len());
        q.push(PERCENTILES.map(|p| quantile(&column, p)));
    }
    Some(Bands {
        horizon: first.horizon,
        runs: same.len(),
        n,
        q,
    })
}

/// The CSV header of [`bands_csv`] rows after the `lead` columns (`case,condition`, …).
pub fn bands_csv_header(lead: &str) -> String {
    format!(
        "{lead},bin,t_start,t_end,n,{}\n",
        PERCENTILE_NAMES.join(",")
    )
}

/// One CSV row per bin of `b`, each starting with `lead` (`flex,dzcomp`, …): the bin, its
/// start and end times \[s\], the number of runs with a value, and the percentiles (empty
/// where there is none).
pub fn bands_csv(lead: &str, b: &Bands) -> String {
    let mut s = String::new();
    let mut buf = crate::output::Shortest::new();
    let w = b.horizon / b.q.len().max(1) as f64;
    for (i, (q, n)) in b.q.iter().zip(&b.n).enumerate() {
        s += &format!("{lead},{i},");
        s += buf.format(i as f64 * w);
        s.push(',');
        s += buf.format((i + 1) as f64 * w);
        s += &format!(",{n}");
        for v in q {
            s.push(',');
            if v.is_finite() {
                s += buf.format(*v);
            }
        }
        s.push('\n');
    }
    s
}

/// The y label of a bands figure: `|e| = |x1 - zm1|, RMS over 0.72 s bins [rad]`.
pub fn bands_label(bin_width: f64, output: &crate::signals::Signal) -> String {
    format!(
        "|e| = |{} - zm1|, RMS over {} s bins {}",
        output.name,
        crate::format::number(bin_width),
        output.unit_label()
    )
}

/// Writes the figure `<stem>.png`/`.svg` of `b` (see [`plot::bands_plot`]): against the
/// bin centres, the 5-95 % band filled light, the 25-75 % band darker and the median as a
/// line, `|e|` on a log10 axis.
pub fn bands_figure(
    stem: &std::path::Path,
    title: &str,
    output: &crate::signals::Signal,
    b: &Bands,
) -> Result<Vec<std::path::PathBuf>, crate::output::OutputError> {
    plot::bands_plot(
        stem,
        title,
        "t [s] (bin centre)",
        &bands_label(b.horizon / b.q.len().max(1) as f64, output),
        &b.centres(),
        &b.q,
        ["5 to 95 %", "25 to 75 %", "median"],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bins of equal time, the last one closed; the RMS of each; NaN past a stop.
    #[test]
    fn profile_bins_and_rms() {
        let e: Vec<f64> = (0..=10).map(|k| k as f64).collect();
        let p = ErrorProfile::of(e.iter().copied(), 10, 0.5);
        assert_eq!(p.horizon, 5.0);
        assert_eq!(p.rms.len(), 10);
        // N = 10 < BINS: one bin per step, the last holds samples 9 and 10.
        assert_eq!(p.rms[0], 0.0);
        assert_eq!(p.rms[3], 3.0);
        assert_eq!(p.rms[9], ((81.0 + 100.0) / 2.0f64).sqrt());
        assert_eq!(p.bin_span(9), (4.5, 5.0));
        // N = 1000: 100 bins of 10 samples, the last of 11; a sign flip of e changes nothing,
        // a wrong square root or mean would.
        let e: Vec<f64> = (0..=1000)
            .map(|k| if k % 2 == 0 { 3.0 } else { -4.0 })
            .collect();
        let p = ErrorProfile::of(e.iter().copied(), 1000, 1e-3);
        assert_eq!(p.rms.len(), BINS);
        assert!((p.rms[0] - (12.5f64).sqrt()).abs() < 1e-15);
        let last = ((6.0 * 9.0 + 5.0 * 16.0) / 11.0f64).sqrt();
        assert!((p.rms[99] - last).abs() < 1e-15);
        // A run stopped after 250 samples: bins from 25 on are NaN, bin 24 complete.
        let stopped = ErrorProfile::of(e.iter().copied().take(250), 1000, 1e-3);
        assert!(stopped.rms[24].is_finite() && stopped.rms[25].is_nan());
        assert!(stopped.rms[99].is_nan());
    }

    /// Percentiles per bin on a synthetic set: run `j` of 0..=100 has `rms_b = j + b`, so
    /// the p-percentile of bin b is `100 p + b`, exactly.
    #[test]
    fn bands_are_the_percentiles_across_runs() {
        let profiles: Vec<ErrorProfile> = (0..=100)
            .map(|j| ErrorProfile {
                horizon: 4.0,
                rms: (0..4).map(|b| (j + b) as f64).collect(),
            })
            .collect();
        // Order does not matter.
        let mut shuffled = profiles.clone();
        shuffled.reverse();
        shuffled.swap(3, 70);
        let b = bands(&shuffled).unwrap();
        assert_eq!(b.runs, 101);
        assert_eq!(b.n, vec![101; 4]);
        for (bin, q) in b.q.iter().enumerate() {
            for (i, p) in PERCENTILES.iter().enumerate() {
                assert!((q[i] - (100.0 * p + bin as f64)).abs() < 1e-12, "{q:?}");
            }
        }
        assert_eq!(b.centres(), vec![0.5, 1.5, 2.5, 3.5]);
        // Interpolation between order statistics: 5 values 1..5, p25 = 2, p5 = 1.2.
        let few: Vec<ErrorProfile> = [3.0, 1.0, 5.0, 2.0, 4.0]
            .map(|v| ErrorProfile {
                horizon: 1.0,
                rms: vec![v, f64::NAN],
            })
            .to_vec();
        let b = bands(&few).unwrap();
        assert!((b.q[0][0] - 1.2).abs() < 1e-12 && b.q[0][1] == 2.0 && b.q[0][2] == 3.0);
        assert!((b.q[0][4] - 4.8).abs() < 1e-12);
        // A bin no run reached: n = 0 and no value, written as empty CSV cells.
        assert_eq!(b.n[1], 0);
        assert!(b.q[1].iter().all(|v| v.is_nan()));
        let csv = bands_csv("flex,dzcomp", &b);
        assert_eq!(csv.lines().nth(1).unwrap(), "flex,dzcomp,1,0.5,1.0,0,,,,,");
        assert!(
            csv.starts_with("flex,dzcomp,0,0.0,0.5,5,1.2,2.0,3.0,4.0,4.8"),
            "{csv}"
        );
        // A profile of another horizon is left out.
        let mut mixed = few.clone();
        mixed.push(ErrorProfile {
            horizon: 2.0,
            rms: vec![100.0, 100.0],
        });
        // (Debug forms, since NaN != NaN.)
        assert_eq!(format!("{:?}", bands(&mixed).unwrap()), format!("{b:?}"));
        assert!(bands(std::iter::empty()).is_none());
    }

    /// A record's profile round-trips through JSON, NaN included.
    #[test]
    fn profile_json_round_trip() {
        let p = ErrorProfile {
            horizon: 72.0,
            rms: vec![0.1 + 0.2, f64::NAN, 5e-324],
        };
        let json = serde_json::to_string(&p).unwrap();
        assert_eq!(
            json,
            r#"{"horizon":72.0,"rms":[0.30000000000000004,"NaN",5e-324]}"#
        );
        let back: ErrorProfile = serde_json::from_str(&json).unwrap();
        assert_eq!(back.rms[0].to_bits(), p.rms[0].to_bits());
        assert!(back.rms[1].is_nan() && back.rms[2] == 5e-324);
    }

    /// The online profile equals `ErrorProfile::of` bit for bit, for complete runs and for
    /// every early stop, with fewer steps than bins and with bins of unequal counts.
    #[test]
    fn online_profile_is_bit_identical_complete_or_stopped() {
        use crate::sim::Recorder;
        let mut online = OnlineProfile::default();
        for steps in [0usize, 1, 2, 7, 99, 100, 101, 250, 1001, 12_345] {
            let e: Vec<f64> = (0..=steps)
                .map(|k| ((k as f64) * 0.7).sin() * (1.0 + (k % 13) as f64) * 1e-3)
                .collect();
            let stops = [0, 1, steps / 3, steps / 2 + 1, steps, steps + 1];
            for len in stops.into_iter().filter(|&l| l <= steps + 1) {
                online.start(1, 1, 1e-3, steps + 1);
                for (k, &ek) in e.iter().enumerate().take(len) {
                    let row = crate::trajectory::Row {
                        t: k as f64 * 1e-3,
                        x: &[],
                        y: ek + 0.25,
                        zm1: 0.25,
                        w: 0.0,
                        v: 0.0,
                        u: 0.0,
                        dhat: [0.0; 2],
                        ztilde: &[],
                    };
                    online.record(k, &row);
                }
                let want =
                    ErrorProfile::of(e.iter().take(len).map(|e| (e + 0.25) - 0.25), steps, 1e-3);
                let got = online.profile();
                assert_eq!(got.horizon.to_bits(), want.horizon.to_bits());
                let b = |p: &ErrorProfile| p.rms.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(b(&got), b(&want), "N = {steps}, stopped after {len} rows");
            }
        }
    }
}
