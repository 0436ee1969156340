//! The high-gain observer's `[estimator]` fields: the channel of the output, `ε` and the
//! saturation bounds.

use super::{Channel, Estimator, EstimatorSpec, HIGH_GAIN_EPSILON_PERIODS};
use crate::format::number;
use crate::scenario::error::invalid;
use crate::scenario::validate::positive;
use crate::scenario::{FieldPath, ScenarioError};

/// What `[estimator] kind = "high_gain"` needs of the plant, found by the resolution (which
/// checks that `ρ = n` first).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct OutputChain {
    /// The output `h`, as written.
    pub output: String,
    /// `T_s` \[s\].
    pub ts: f64,
    /// The largest `|ξ_i| = |L_f^i h|` over the points of the analysis region, `i < ρ`.
    pub peaks: Vec<f64>,
}

/// The high-gain observer: the channel of the output, `ε` (stable against `T_s`) and the
/// bounds (`2 max |ξ_i|` over the analysis region by default).
pub(super) fn resolve(
    e: &EstimatorSpec,
    channels: &[Channel],
    states: &[&str],
    chain: Option<&OutputChain>,
) -> Result<Estimator, ScenarioError> {
    let Some(chain) = chain else {
        return Err(invalid(
            "estimator.kind",
            "\"high_gain\" needs the plant's output chain",
        ));
    };
    let words = |t: &str| t.split_whitespace().collect::<String>();
    let output = words(&chain.output);
    let is_output = |c: &Channel| {
        words(&c.of) == output
            || c.state
                .is_some_and(|i| states.get(i) == Some(&output.as_str()))
    };
    let Some(channel) = channels.iter().position(is_output) else {
        let given = if channels.is_empty() {
            "no channel is given".to_string()
        } else {
            let of: Vec<String> = channels.iter().map(|c| format!("{:?}", c.of)).collect();
            format!("the channels measure {}", of.join(", "))
        };
        return Err(invalid(
            "estimator.kind",
            format!(
                "\"high_gain\" observes the output chain from the output y = {out}: it needs a [[sensors.channel]] with of = {out:?} ({given})",
                out = chain.output.trim()
            ),
        ));
    };
    let epsilon = match e.epsilon {
        Some(v) => positive("estimator.epsilon", v)?,
        None => HIGH_GAIN_EPSILON_PERIODS * chain.ts,
    };
    if (-(chain.ts / epsilon)).exp() >= 1.0 {
        return Err(invalid(
            "estimator.epsilon",
            format!(
                "{} s is so long against sim.ts = {} s that exp(-ts/epsilon) rounds to 1: the discrete observer would not correct its estimate",
                number(epsilon),
                number(chain.ts)
            ),
        ));
    }
    let rho = chain.peaks.len();
    let bounds = match &e.bounds {
        Some(b) if b.len() != rho => {
            return Err(invalid(
                "estimator.bounds",
                format!(
                    "one bound per entry of the output chain (y, its derivatives up to order rho - 1): {rho} values, got {}",
                    b.len()
                ),
            ))
        }
        Some(b) => b
            .iter()
            .enumerate()
            .map(|(i, v)| positive(FieldPath::new("estimator.bounds").index(i), *v))
            .collect::<Result<Vec<_>, _>>()?,
        None => {
            let bounds: Vec<f64> = chain.peaks.iter().map(|p| 2.0 * p).collect();
            if let Some(i) = bounds.iter().position(|b| !(b.is_finite() && *b > 0.0)) {
                return Err(invalid(
                    "estimator.bounds",
                    format!(
                        "the default, twice the largest |d^{i}y/dt^{i}| over the analysis region, is {}: give the bounds",
                        bounds[i]
                    ),
                ));
            }
            bounds
        }
    };
    Ok(Estimator::HighGain {
        epsilon,
        bounds,
        channel,
    })
}
