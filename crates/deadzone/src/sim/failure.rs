//! Why a run stopped early: [`Failure`], and [`SimError`] with when, where and all that was
//! recorded before.

use crate::trajectory::Trajectory;

/// A component of the simulated state: of the plant or of the reference model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Component {
    /// Plant state `x_i` (index from 0).
    State(usize),
    /// Reference-model state `z_m,i` (index from 0).
    Model(usize),
}

impl Component {
    /// Its name: the plant state's from `states` (`x{i+1}` past them), or `zm{i+1}`.
    pub fn name(self, signals: &crate::signals::Signals) -> String {
        match self {
            Component::State(i) => signals.state_name(i),
            Component::Model(i) => format!("zm{}", i + 1),
        }
    }
}

impl core::fmt::Display for Component {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Component::State(i) => write!(f, "x{}", i + 1),
            Component::Model(i) => write!(f, "zm{}", i + 1),
        }
    }
}

/// Why a run stopped early. `E` is the controller's error type
/// ([`ControlLaw::Error`](super::ControlLaw::Error)), by default that of the paper's controller.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Failure<E = deadzone_core::Error> {
    /// The controller could not take a step (for the paper's controller: singular `α`,
    /// non-finite `w`). Its error is in the message, so it is not also the source: a chain
    /// of causes says it once.
    #[error("controller: {0}")]
    Controller(E),
    /// A state component became NaN or infinite.
    #[error("{component} = {value} is not finite")]
    NonFinite {
        /// Which component.
        component: Component,
        /// Its value.
        value: f64,
    },
    /// A state component left `±state_bound`.
    #[error("|{component}| = {value:e} exceeds the bound {bound:e}")]
    Diverged {
        /// Which component.
        component: Component,
        /// Its value.
        value: f64,
        /// The bound.
        bound: f64,
    },
    /// `α(x)` changed sign: the linearizing law crossed a singular surface `α = 0`.
    #[error(
        "alpha changed sign: alpha = {} against alpha(x0) = {} (the linearizing law w = (r - beta)/alpha is singular between them)",
        crate::format::number(*alpha), crate::format::number(*alpha0)
    )]
    AlphaSignChange {
        /// `α(x_k)`.
        alpha: f64,
        /// `α(x_0)`.
        alpha0: f64,
    },
    /// `|α(x)|` fell below `alpha_ratio_min · |α(x_0)|`.
    #[error(
        "|alpha| = {} fell below {} |alpha(x0)| = {} (design.alpha_ratio_min): the linearizing law is near-singular",
        crate::format::number(alpha.abs()), crate::format::number(*ratio_min),
        crate::format::number(ratio_min * alpha0.abs())
    )]
    AlphaSmall {
        /// `α(x_k)`.
        alpha: f64,
        /// `α(x_0)`.
        alpha0: f64,
        /// The ratio that was crossed.
        ratio_min: f64,
    },
    /// The caller cancelled the run ([`Observer::cancelled`](super::Observer::cancelled),
    /// checked every [`PROGRESS_EVERY`](super::PROGRESS_EVERY) control steps): the rows
    /// recorded until then are kept.
    #[error("cancelled by the caller")]
    Cancelled,
}

impl<E: core::fmt::Display> Failure<E> {
    /// The failure in words, with states named as in `signals`.
    pub fn describe(&self, signals: &crate::signals::Signals) -> String {
        use crate::format::number;
        match self {
            Failure::NonFinite { component, value } => {
                format!("{} = {value} is not finite", component.name(signals))
            }
            Failure::Diverged {
                component,
                value,
                bound,
            } => format!(
                "|{}| = {} exceeds the bound {} (sim.state_bound)",
                component.name(signals),
                number(*value),
                number(*bound)
            ),
            other => other.to_string(),
        }
    }
}

/// A run that stopped early: when, where, why, and all it computed before. `E` is the
/// controller's error type, as in [`Failure`]; `P` the run's [`Recorder`](super::Recorder)
/// (by default the [`Trajectory`] of every row).
#[derive(Debug, Clone, thiserror::Error)]
#[error("simulation stopped at t = {} s (control step {step}): {failure}; x = {x:?}", crate::format::time(*t))]
pub struct SimError<E = deadzone_core::Error, P = Trajectory> {
    /// The control step `k` at which it stopped.
    pub step: usize,
    /// `t_k` \[s\].
    pub t: f64,
    /// The state at `t_k`.
    pub x: Vec<f64>,
    /// Why (in the message already, so not repeated as the error's source).
    pub failure: Failure<E>,
    /// The recorder, holding what it kept of the rows `0..k` before the failure.
    pub partial: Box<P>,
}

impl<E, P> SimError<E, P> {
    /// The recorder out, and the error with `Q` in its place (a [`Trajectory`] moved into
    /// an outcome, an empty one left behind, …).
    pub fn split<Q>(self, rest: Q) -> (P, SimError<E, Q>) {
        let SimError {
            step,
            t,
            x,
            failure,
            partial,
        } = self;
        (
            *partial,
            SimError {
                step,
                t,
                x,
                failure,
                partial: Box::new(rest),
            },
        )
    }
}

impl<E: core::fmt::Display, P> SimError<E, P> {
    /// When, why and where, with the states named and in the units of `signals`.
    pub fn describe(&self, signals: &crate::signals::Signals) -> String {
        format!(
            "simulation stopped at t = {} s (control step {}): {}; x = {}",
            crate::format::time(self.t),
            self.step,
            self.failure.describe(signals),
            signals.describe_state(&self.x)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The controller's error is said once along the chain of causes (message and source
    /// together, as `anyhow`'s `{:#}` and the Python package print it).
    #[test]
    fn a_controller_failure_says_its_cause_once() {
        let core = deadzone_core::Error::SingularAlpha {
            alpha: 0.0,
            alpha_min: 1e-9,
        };
        let failure: Failure = Failure::Controller(core);
        let mut chain = failure.to_string();
        let mut source = std::error::Error::source(&failure);
        while let Some(s) = source {
            chain = format!("{chain}: {s}");
            source = s.source();
        }
        assert_eq!(chain.matches(&core.to_string()).count(), 1, "{chain}");
    }
}
