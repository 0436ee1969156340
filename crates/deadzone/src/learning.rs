//! How fast a run learned its widths (docs/tuning.md §2): the instant after which every
//! estimate the run excites stays within a tolerance of its true width, and the reversals of
//! the reference before it.

use crate::trajectory::Trajectory;

/// When a run's width estimates were learned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Learned {
    /// The first control instant from which every excited estimate stays within the
    /// tolerance until the end \[s\].
    pub t: f64,
    /// The reversals (extrema) of `z_m1 = a sin(2πt/T) + offset` before `t`: one at
    /// `T/4 + kT/2`, so `⌊2t/T + 1/2⌋`.
    pub reversals: usize,
}

/// The learning instant of `traj` for true widths `d = [d₊, d₋]`, relative tolerance `tol`,
/// reference period `period` \[s\]. An estimate is excited when `w` takes its sign at some
/// instant of the run (`w > 0` for `d̂₊`, `w < 0` for `d̂₋`; the other one is never updated).
/// `None` when an excited estimate is outside the tolerance at the last instant, or when
/// none is excited.
pub fn learned(traj: &Trajectory, d: [f64; 2], tol: f64, period: f64) -> Option<Learned> {
    let excited = [
        traj.w.iter().any(|&w| w > 0.0),
        traj.w.iter().any(|&w| w < 0.0),
    ];
    if !excited.iter().any(|&e| e) {
        return None;
    }
    let within = |k: usize| {
        (0..2).all(|j| !excited[j] || (traj.dhat[j][k] - d[j]).abs() <= tol * d[j].abs())
    };
    let n = traj.len();
    let last_out = (0..n).rev().find(|&k| !within(k));
    let first = match last_out {
        None => 0,
        Some(k) if k + 1 == n => return None,
        Some(k) => k + 1,
    };
    let t = traj.t[first];
    Some(Learned {
        t,
        reversals: (2.0 * t / period + 0.5).floor() as usize,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traj(w: &[f64], dp: &[f64], dm: &[f64]) -> Trajectory {
        Trajectory {
            ts: 1.0,
            t: (0..w.len()).map(|k| k as f64).collect(),
            w: w.to_vec(),
            dhat: [dp.to_vec(), dm.to_vec()],
            ..Default::default()
        }
    }

    #[test]
    fn the_instant_is_the_first_from_which_both_stay_within() {
        // d̂₊ is within 10 % of 1 from k = 3 on (0.95 at k = 3, 1.2 at k = 2); d̂₋ from k = 4.
        let t = traj(
            &[1.0, -1.0, 1.0, -1.0, 1.0, -1.0],
            &[0.0, 0.5, 1.2, 0.95, 1.0, 1.0],
            &[0.0, 0.0, 0.3, 0.3, 0.5, 0.5],
        );
        let l = learned(&t, [1.0, 0.5], 0.1, 8.0).unwrap();
        assert_eq!(l.t, 4.0);
        // Extrema at 2, 6, …: one before t = 4.
        assert_eq!(l.reversals, 1);
        // Outside at the end: not learned.
        assert_eq!(learned(&t, [1.0, 0.6], 0.1, 8.0), None);
    }

    #[test]
    fn an_estimate_never_excited_does_not_count() {
        // w never negative: d̂₋ stays 0 and is not asked for.
        let t = traj(&[1.0, 1.0, 1.0], &[0.0, 0.99, 1.0], &[0.0, 0.0, 0.0]);
        assert_eq!(learned(&t, [1.0, 0.5], 0.1, 100.0).unwrap().t, 1.0);
        assert_eq!(
            learned(&traj(&[0.0], &[0.0], &[0.0]), [1.0, 1.0], 0.1, 1.0),
            None
        );
    }
}
