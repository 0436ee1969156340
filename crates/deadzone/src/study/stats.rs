//! Statistics of a study's values: the [`quantile`] of sorted values and [`Stats`] (mean,
//! median, 5 % and 95 % quantiles of the finite ones).

use serde::{Deserialize, Serialize};

/// The `p`-quantile (`p` in `[0, 1]`) of the sorted values `v` by linear interpolation
/// between order statistics: `v[⌊pos⌋] + (v[⌈pos⌉] − v[⌊pos⌋]) (pos − ⌊pos⌋)`, `pos = p (n − 1)`;
/// NaN when `v` is empty.
pub(crate) fn quantile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let pos = p * (v.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (pos - lo as f64)
}

/// Mean, median, 5 % and 95 % quantiles (linear interpolation) of the finite values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Number of finite values.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// 5 % quantile.
    pub p5: f64,
    /// 95 % quantile.
    pub p95: f64,
}

impl Stats {
    /// The statistics of `values` (NaN where there is no finite value).
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let q = |p: f64| quantile(&v, p);
        Self {
            n: v.len(),
            mean: if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            },
            median: q(0.5),
            p5: q(0.05),
            p95: q(0.95),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_known() {
        let s = Stats::of([1.0, 2.0, 3.0, 4.0, 5.0, f64::NAN]);
        assert_eq!((s.n, s.mean, s.median), (5, 3.0, 3.0));
        assert!((s.p5 - 1.2).abs() < 1e-12 && (s.p95 - 4.8).abs() < 1e-12);
    }
}
