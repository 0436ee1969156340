//! Tracking metrics of a run, over every control instant (docs/scenario.md, "Metrics").

use crate::trajectory::Trajectory;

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
    /// The metrics of a (non-empty) trajectory.
    pub fn of(traj: &Trajectory) -> Self {
        let len = traj.len();
        let n = len.saturating_sub(1);
        let tail_start = (0.8 * n as f64).round() as usize;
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
}
