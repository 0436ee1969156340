//! Sampling, horizon and safety limits of one simulation.

/// Sampling, horizon and safety limits of one simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Control period `T_s` \[s\].
    pub ts: f64,
    /// Number of control periods `N` (the run has `N + 1` control instants).
    pub steps: usize,
    /// RK4 sub-steps per control period (`h = T_s / substeps`).
    pub substeps: usize,
    /// A state component beyond `±state_bound` stops the run as diverged.
    pub state_bound: f64,
    /// The run stops when `α(x_k)` changes sign or `|α(x_k)| < alpha_ratio_min · |α(x_0)|`
    /// (the linearizing law `w = (r − β)/α` passes through a singularity there); 0 keeps only
    /// the sign test.
    pub alpha_ratio_min: f64,
}

impl SimConfig {
    /// The RK4 steps of a control period and their length: `(n, h)` with
    /// `n = max(substeps, 1)` and `h = T_s / n` \[s\]. The loop and the reference tapes
    /// ([`ReferenceTape`](super::ReferenceTape)) integrate with these.
    pub fn rk4_steps(&self) -> (usize, f64) {
        let n = self.substeps.max(1);
        (n, self.ts / n as f64)
    }
}

impl Default for SimConfig {
    /// `T_s` = 1 ms, one RK4 step a period, 0 periods, bound 1e6, `α` ratio 1e-3.
    fn default() -> Self {
        Self {
            ts: 1e-3,
            steps: 0,
            substeps: 1,
            state_bound: 1e6,
            alpha_ratio_min: DEFAULT_ALPHA_RATIO_MIN,
        }
    }
}

/// The default of [`SimConfig::alpha_ratio_min`]: a run stops when `|α|` falls below a
/// thousandth of `|α(x_0)|` (along their runs the shipped plants stay above 0.85).
pub const DEFAULT_ALPHA_RATIO_MIN: f64 = 1e-3;

/// How many control steps pass between two progress reports
/// ([`Observer::progress`](super::Observer::progress)).
pub const PROGRESS_EVERY: usize = 1 << 14;
