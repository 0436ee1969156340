//! `[sensors]`, `[actuator]` and `[estimator]`: how the controller sees the plant and drives
//! it (docs/sensing.md). The defaults are the exact full state and an unlimited actuator
//! without delay, the paper's loop.
//!
//! ```toml
//! [[sensors.channel]]
//! name = "link encoder"
//! of = "x1"
//! counts = 65536          # quantum 2π/65536 rad
//! rate = "x2"             # x2 is the time derivative of this channel
//!
//! [actuator]
//! v_max = 5.0             # |v| ≤ 5 N m
//! delay = 1               # the command of samples k is applied over [t_{k+1}, t_{k+2})
//!
//! [estimator]
//! kind = "ekf"
//! ```

use serde::{Deserialize, Serialize};

use super::error::invalid;
use super::validate::{finite, non_negative, positive};
use super::{FieldPath, Reason, ScenarioError};
use crate::expr::{self, excerpt};
use crate::sensing::joint::MAX_JOINT_STATES;
use crate::signals::Signals;

mod high_gain;

pub use crate::sensing::spec::{Channel, Estimator, Sensing, MAX_ACTUATOR_DELAY, MAX_DELAY};
pub(crate) use high_gain::OutputChain;

/// `[sensors]`: the measured channels.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorsSpec {
    /// The seed of the channels' noise (a Monte Carlo draw replaces it by its own).
    pub seed: u64,
    /// The channels, in order (`[[sensors.channel]]`).
    #[serde(rename = "channel")]
    pub channels: Vec<ChannelSpec>,
}

/// `[[sensors.channel]]`: one measured signal `m = q·round((c(x) + bias + n)/q)`, `n`
/// Gaussian of standard deviation `noise_sd`, read `delay` periods late.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChannelSpec {
    /// What it is, in words ("link encoder").
    pub name: String,
    /// The measured signal `c(x)`, an expression over the states and parameters.
    pub of: String,
    /// The resolution `q` \[units of `c`\] (0: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quantum: Option<f64>,
    /// Counts per revolution of an angle in rad: `q = 2π/counts` (instead of `quantum`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub counts: Option<f64>,
    /// Standard deviation of the additive Gaussian noise \[units of `c`\].
    pub noise_sd: f64,
    /// A constant offset \[units of `c`\].
    pub bias: f64,
    /// The sample is `delay` whole control periods old (`m_k` reads `c(x_{k−delay})`; before
    /// the first, `c(x_0)`).
    pub delay: f64,
    /// The state that is the time derivative of this channel (the difference estimator
    /// estimates it), when `of` is a state.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate: Option<String>,
}

/// `[actuator]`: the drive between the controller's command and the deadzone.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorSpec {
    /// Saturation `|v| ≤ v_max` \[units of `u`\] (absent: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v_max: Option<f64>,
    /// Computation delay in whole control periods: the command from the samples of `k` is
    /// applied over `[t_{k+delay}, t_{k+delay+1})`, 0 before.
    pub delay: f64,
}

impl ActuatorSpec {
    /// Whether it is the default (then not written out).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// `[estimator]`: what the controller reads in place of the state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimatorSpec {
    /// Which estimator.
    pub kind: EstimatorKind,
    /// The difference estimator's low-pass bandwidth `ω_f` \[rad/s\].
    pub omega_f: f64,
    /// The Kalman filter's input noise: the standard deviation of a white error of the input
    /// from one period to the next \[units of `u`\]; default 0 (what the controller does
    /// not know of its input is the slowly varying disturbance of `disturbance_sd`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub input_sd: Option<f64>,
    /// The Kalman filter's input disturbance: how much the input the controller does not
    /// know changes in a control period (a random walk) \[units of `u`\]; default
    /// `design.d_nom / 200`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub disturbance_sd: Option<f64>,
    /// The Kalman filter's model uncertainty: the relative standard deviation of every plant
    /// parameter, entering as process noise `T_s² Σ_j σ_θj² (∂f/∂θ_j)(∂f/∂θ_j)ᵀ` (exact
    /// `∂f/∂θ`); default 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub param_rel: Option<f64>,
    /// The plant parameters the Kalman filter estimates with the state (a joint filter on
    /// `[x; θ]`, each a constant of prior standard deviation `param_rel · |θ̄|`); default
    /// none (the filter's model is the nominal plant).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub params: Option<Vec<String>>,
    /// The Kalman filter's process noise on each state, per control period \[units of the
    /// state\] (default 0: the input noise only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub state_sd: Option<Vec<f64>>,
    /// The standard deviation of the initial estimate `x̂(0) = x0` per state \[units of
    /// the state\] (default 1e-3 each).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p0: Option<Vec<f64>>,
    /// Whether the controller acts on the estimate carried over the actuator's delay by the
    /// Kalman filter's model, with the commands in flight, and the reference model carried
    /// to the same instant (docs/sensing.md, "The drive's delay, predicted"); default false.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub predict: bool,
    /// The high-gain observer's `ε` \[s\] (its poles at `−1/ε`); default
    /// [`HIGH_GAIN_EPSILON_PERIODS`] control periods.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub epsilon: Option<f64>,
    /// The high-gain observer's saturation bounds `M_i` of `ξ̂_i = y^(i)`, one per entry of
    /// the output chain (default: twice the largest `|ξ_i|` over the analysis region).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bounds: Option<Vec<f64>>,
}

impl Default for EstimatorSpec {
    fn default() -> Self {
        Self {
            kind: EstimatorKind::Exact,
            omega_f: 100.0,
            input_sd: None,
            disturbance_sd: None,
            param_rel: None,
            params: None,
            state_sd: None,
            p0: None,
            predict: false,
            epsilon: None,
            bounds: None,
        }
    }
}

impl EstimatorSpec {
    /// Whether it is the default (then not written out).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// The estimator kinds of `[estimator] kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimatorKind {
    /// The exact state (the paper's loop; the channels are not read).
    Exact,
    /// Each channel over a state as measured, the state named by its `rate` by a filtered
    /// backward difference of it ([`deadzone_core::estimator::Difference`]).
    Difference,
    /// An extended Kalman filter on the nominal plant model.
    Ekf,
    /// Khalil's high-gain observer of the output chain `y, ẏ, …, y^(ρ−1)` on the nominal
    /// model, saturated against peaking ([`deadzone_core::estimator::HighGain`]), for a plant
    /// with `ρ = n`.
    HighGain,
}

/// The default `ε` of the high-gain observer, in control periods: `ε = 10 T_s`. Its discrete
/// poles `e^{−T_s/ε} = e^{−0.1} ≈ 0.905` are stable with margin (the exact discretization is
/// stable for every `ε`; forward Euler would need `ε > T_s/2`), far from the deadbeat
/// observer of `ε ≪ T_s`, and `T_s/ε = 0.1` keeps the discrete gains near `T_s` times the
/// continuous ones, `K_i ≈ (1 − ρ T_s/2ε) T_s C(ρ, i+1)/ε^(i+1)` (0.82 of them at `ρ = 4`).
/// A quantized output calls for a larger `ε`: the quantum reaches `ξ̂_i` amplified by about
/// `1/ε^i` (on the arm with a 16-bit link encoder, `50 T_s` to `100 T_s` track best).
pub const HIGH_GAIN_EPSILON_PERIODS: f64 = 10.0;

/// The scenario's sensing tables resolved for a plant of `signals` with parameters
/// `params`: every field checked by name. `d_nom` is the design's nominal width (the scale
/// of the Kalman filter's default input disturbance).
pub(crate) fn resolve(
    sensors: Option<&SensorsSpec>,
    actuator: &ActuatorSpec,
    estimator: &EstimatorSpec,
    signals: &Signals,
    params: &[&str],
    d_nom: f64,
    chain: Option<&OutputChain>,
) -> Result<Sensing, ScenarioError> {
    let states: Vec<&str> = signals.states.iter().map(|s| s.name.as_str()).collect();
    let n = states.len();
    let empty = SensorsSpec::default();
    let sensors = sensors.unwrap_or(&empty);
    let channels = sensors
        .channels
        .iter()
        .enumerate()
        .map(|(i, c)| {
            channel(
                c,
                FieldPath::new("sensors").key("channel").index(i),
                &states,
                params,
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    let v_max = actuator
        .v_max
        .map(|v| positive("actuator.v_max", v))
        .transpose()?;
    let delay = periods(
        FieldPath::new("actuator").key("delay"),
        actuator.delay,
        MAX_ACTUATOR_DELAY,
    )?;
    let predict = estimator.predict;
    let estimator = match estimator.kind {
        EstimatorKind::Exact => Estimator::Exact,
        EstimatorKind::Difference => {
            difference_covers(&channels, &states)?;
            Estimator::Difference {
                omega_f: positive("estimator.omega_f", estimator.omega_f)?,
            }
        }
        EstimatorKind::Ekf => {
            if channels.is_empty() {
                return Err(invalid(
                    "estimator.kind",
                    "\"ekf\" needs at least one [[sensors.channel]]",
                ));
            }
            let input_sd = non_negative("estimator.input_sd", estimator.input_sd.unwrap_or(0.0))?;
            let disturbance_sd = non_negative(
                "estimator.disturbance_sd",
                estimator.disturbance_sd.unwrap_or(d_nom / 200.0),
            )?;
            let param_rel =
                non_negative("estimator.param_rel", estimator.param_rel.unwrap_or(0.0))?;
            Estimator::Ekf {
                input_sd,
                disturbance_sd,
                param_rel,
                params: estimated(estimator.params.as_deref(), params, n, param_rel)?,
                state_sd: per_state("estimator.state_sd", estimator.state_sd.as_deref(), n, 0.0)?,
                p0: per_state("estimator.p0", estimator.p0.as_deref(), n, 1e-3)?,
            }
        }
        EstimatorKind::HighGain => high_gain::resolve(estimator, &channels, &states, chain)?,
    };
    if predict && !matches!(estimator, Estimator::Ekf { .. }) {
        return Err(invalid(
            "estimator.predict",
            "needs kind = \"ekf\": the prediction runs the Kalman filter's model over the delay",
        ));
    }
    if predict && delay == 0 {
        return Err(invalid(
            "estimator.predict",
            "the actuator has no delay to predict over (actuator.delay = 0)",
        ));
    }
    Ok(Sensing {
        channels,
        seed: sensors.seed,
        estimator,
        v_max,
        delay,
        predict,
    })
}

fn channel(
    c: &ChannelSpec,
    path: FieldPath,
    states: &[&str],
    params: &[&str],
) -> Result<Channel, ScenarioError> {
    let at = |key: &str| path.clone().key(key);
    if c.name.trim().is_empty() {
        return Err(invalid(
            at("name"),
            "must say what the sensor is (\"link encoder\")",
        ));
    }
    expr::parse(&c.of, states, params)
        .map_err(|e| invalid(at("of"), format!("{e} in {}", excerpt(&c.of, e.column()))))?;
    let quantum = match (c.quantum, c.counts) {
        (Some(_), Some(_)) => {
            return Err(invalid(at("counts"), "give quantum or counts, not both"));
        }
        (Some(q), None) => non_negative(at("quantum"), q)?,
        (None, Some(counts)) => {
            let counts = positive(at("counts"), counts)?;
            if counts.fract() != 0.0 {
                return Err(invalid(at("counts"), Reason::NotWhole(counts)));
            }
            counts_quantum(counts)
        }
        (None, None) => 0.0,
    };
    let state = states.iter().position(|s| *s == c.of.trim());
    let rate = match &c.rate {
        None => None,
        Some(name) => {
            let Some(i) = states.iter().position(|s| s == name) else {
                return Err(invalid(
                    at("rate"),
                    Reason::UnknownName {
                        name: name.clone(),
                        what: "a state",
                        known_as: "the states",
                        known: states.iter().map(|s| s.to_string()).collect(),
                    },
                ));
            };
            if state.is_none() {
                return Err(invalid(
                    at("rate"),
                    format!(
                        "a rate needs a channel that is a state; of = {:?} is an expression",
                        c.of
                    ),
                ));
            }
            Some(i)
        }
    };
    Ok(Channel {
        name: c.name.clone(),
        of: c.of.clone(),
        state,
        quantum,
        noise_sd: non_negative(at("noise_sd"), c.noise_sd)?,
        bias: finite(at("bias"), c.bias)?,
        delay: periods(at("delay"), c.delay, MAX_DELAY)?,
        rate,
    })
}

/// The quantum of an angle encoder of `counts` counts per revolution, `q = 2π/counts` \[rad\].
pub fn counts_quantum(counts: f64) -> f64 {
    2.0 * std::f64::consts::PI / counts
}

/// A delay in whole control periods, `0..=max`.
fn periods(path: FieldPath, v: f64, max: usize) -> Result<usize, ScenarioError> {
    let v = non_negative(path.clone(), v)?;
    if v.fract() != 0.0 {
        return Err(invalid(
            path,
            format!("must be a whole number of control periods (sim.ts), got {v}"),
        ));
    }
    if v > max as f64 {
        return Err(invalid(
            path,
            format!("at most {max} control periods, got {v}"),
        ));
    }
    Ok(v as usize)
}

/// The difference estimator gives every state: each is a channel or a channel's rate.
fn difference_covers(channels: &[Channel], states: &[&str]) -> Result<(), ScenarioError> {
    for (i, name) in states.iter().enumerate() {
        let covered = channels
            .iter()
            .any(|c| c.state == Some(i) || c.rate == Some(i));
        if !covered {
            return Err(invalid(
                "estimator.kind",
                format!(
                    "\"difference\" needs every state measured or named as the rate of a measured channel; state {name} is neither (add a [[sensors.channel]] with of = \"{name}\", or rate = \"{name}\" on the channel it is the derivative of)"
                ),
            ));
        }
    }
    Ok(())
}

/// A list of `n` values `≥ 0`, or `default` for each.
/// `[estimator] params`: names of the plant's parameters, each once, at most
/// [`MAX_JOINT_STATES`] states and parameters together, with a prior `param_rel > 0`.
fn estimated(
    list: Option<&[String]>,
    params: &[&str],
    n: usize,
    param_rel: f64,
) -> Result<Vec<String>, ScenarioError> {
    let list = list.unwrap_or_default();
    for (k, name) in list.iter().enumerate() {
        let at = FieldPath::new("estimator").key("params").index(k);
        if !params.contains(&name.as_str()) {
            return Err(invalid(
                at,
                Reason::UnknownName {
                    name: name.clone(),
                    what: "a parameter of the plant",
                    known_as: "its parameters",
                    known: params.iter().map(|s| s.to_string()).collect(),
                },
            ));
        }
        if list[..k].contains(name) {
            return Err(invalid(at, format!("{name:?} is named twice")));
        }
    }
    if n + list.len() > MAX_JOINT_STATES {
        return Err(invalid(
            "estimator.params",
            format!(
                "{} parameters with {n} states: the joint filter has at most {MAX_JOINT_STATES} states and parameters together",
                list.len()
            ),
        ));
    }
    if !list.is_empty() && param_rel == 0.0 {
        return Err(invalid(
            "estimator.param_rel",
            "must be positive when estimator.params names parameters: it is their prior relative standard deviation",
        ));
    }
    Ok(list.to_vec())
}

fn per_state(
    field: &str,
    v: Option<&[f64]>,
    n: usize,
    default: f64,
) -> Result<Vec<f64>, ScenarioError> {
    match v {
        None => Ok(vec![default; n]),
        Some(v) if v.len() != n => Err(invalid(
            field,
            format!("one value per state: {n} states, got {} values", v.len()),
        )),
        Some(v) => v
            .iter()
            .enumerate()
            .map(|(i, x)| non_negative(FieldPath::new(field).index(i), *x))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[estimator] params`: known names once each, a joint state within its size, a prior.
    #[test]
    fn estimated_parameters_are_checked() {
        let known = ["a", "b", "c"];
        let list = |names: &[&str]| names.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(
            estimated(Some(&list(&["c", "a"])), &known, 4, 0.05).unwrap(),
            list(&["c", "a"])
        );
        assert!(estimated(None, &known, 4, 0.0).unwrap().is_empty());
        let err = |names: &[&str], n: usize, rel: f64| {
            estimated(Some(&list(names)), &known, n, rel)
                .unwrap_err()
                .to_string()
        };
        assert!(err(&["a", "d"], 4, 0.05).contains("estimator.params[1]"));
        assert!(err(&["a", "a"], 4, 0.05).contains("twice"));
        assert!(err(&["a", "b", "c"], MAX_JOINT_STATES - 2, 0.05).contains("at most 14"));
        assert!(estimated(Some(&list(&["a", "b"])), &known, MAX_JOINT_STATES - 2, 0.05).is_ok());
        assert!(err(&["a"], 4, 0.0).contains("estimator.param_rel"));
    }
}
