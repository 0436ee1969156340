//! The difference estimator of `[estimator]` (docs/sensing.md, "Estimators"): what the
//! controller reads in place of `x_k` from the channels' readings alone.

use deadzone_core::estimator::Difference;

use super::channels::MAX_CHANNELS;
use super::spec::Channel;

/// The difference estimator: each channel over a state gives that state as read, and the
/// state named by its `rate` by the filtered backward difference of the readings
/// ([`Difference`]).
#[derive(Debug, Clone)]
pub struct DifferenceEstimator<const N: usize> {
    parts: Vec<DifferencePart>,
}

/// One channel over a state: its index, the state, and the state of its rate with the
/// filter that estimates it.
#[derive(Debug, Clone)]
struct DifferencePart {
    channel: usize,
    state: usize,
    rate: Option<(usize, Difference<f64>)>,
}

impl<const N: usize> DifferenceEstimator<N> {
    /// The estimator of `channels` at `ω_f` \[rad/s\] and `T_s` \[s\].
    pub fn new(channels: &[Channel], omega_f: f64, ts: f64) -> Result<Self, deadzone_core::Error> {
        let mut parts = Vec::new();
        for (i, c) in channels.iter().enumerate() {
            if let Some(state) = c.state {
                let rate = match c.rate {
                    Some(r) => Some((r, Difference::new(omega_f, ts)?)),
                    None => None,
                };
                parts.push(DifferencePart {
                    channel: i,
                    state,
                    rate,
                });
            }
        }
        Ok(Self { parts })
    }

    /// `x̂_k` from the readings `m_k`.
    pub fn estimate(&mut self, m: &[f64; MAX_CHANNELS]) -> [f64; N] {
        let mut x = [0.0; N];
        for p in &mut self.parts {
            x[p.state] = m[p.channel];
            if let Some((r, d)) = &mut p.rate {
                x[*r] = d.update(m[p.channel]);
            }
        }
        x
    }

    /// Back to the state before the first reading.
    pub fn reset(&mut self) {
        for p in &mut self.parts {
            if let Some((_, d)) = &mut p.rate {
                d.reset();
            }
        }
    }
}
