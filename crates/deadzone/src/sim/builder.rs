//! [`SimBuilder`]: a simulation from its required parts and optional settings with defaults,
//! checked once by [`SimBuilder::build`].

use deadzone_core::ReferenceModel;

use super::{Linear, ReferenceTape, SimConfig, Simulation};
use crate::format::number;
use crate::plant::{ControlAffine, Linearization};

/// Why [`SimBuilder::build`] refused a simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
    /// A setting of [`SimConfig`] is out of range.
    #[error("sim.{field} = {}: {reason}", number(*value))]
    Config {
        /// The setting (`ts`, `steps`, `substeps`, `state_bound`, `alpha_ratio_min`).
        field: &'static str,
        /// Its value (a count as a number).
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
    /// A component of an initial state is NaN or infinite.
    #[error("{state}[{index}] = {value} is not finite{}", if *state == "zm0" { " (zm0 defaults to xi(x0) = T(x0))" } else { "" })]
    Initial {
        /// `x0` or `zm0`.
        state: &'static str,
        /// The component (from 0).
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The reference tape given to [`SimBuilder::tape`] is not this run's reference model
    /// trajectory.
    #[error("reference tape: {reason}")]
    Tape {
        /// What differs.
        reason: &'static str,
    },
}

/// The parts of a [`Simulation`] before [`build`](Self::build): required ones given to
/// [`Simulation::builder`], the rest with defaults:
///
/// | setting | default |
/// |---|---|
/// | [`actuator`](Self::actuator) | [`Linear`], `u = v` |
/// | [`x0`](Self::x0) | `x(0) = 0` |
/// | [`zm0`](Self::zm0) | `z_m(0) = ξ(x(0)) = T(x(0))`: the model starts where the plant is, `z̃(0) = 0` |
/// | [`config`](Self::config) | [`SimConfig::default`] (which runs 0 periods: set `steps`) |
/// | [`observer`](Self::observer) | `()`, nothing watches |
/// | [`tape`](Self::tape) | none: the run integrates its reference model |
///
/// The setters cannot fail; [`build`](Self::build) checks everything once.
#[derive(Debug, Clone)]
#[must_use = "a builder does nothing until built and run"]
pub struct SimBuilder<'a, P, L, C, Rf, A, Ob, const N: usize, const R: usize> {
    pub(super) plant: &'a P,
    pub(super) linearization: &'a L,
    pub(super) controller: C,
    pub(super) model: ReferenceModel<f64, R>,
    pub(super) reference: Rf,
    pub(super) actuator: A,
    pub(super) observer: Ob,
    pub(super) x0: [f64; N],
    pub(super) zm0: Option<[f64; R]>,
    pub(super) config: SimConfig,
    /// The tape, and whether it is for the reference (see [`SimBuilder::tape`]).
    pub(super) tape: Option<(&'a ReferenceTape<Rf, R>, Result<(), &'static str>)>,
}

impl<'a, P, L, C, Rf, const N: usize, const R: usize>
    Simulation<'a, P, L, C, Rf, Linear, (), N, R>
{
    /// Starts a simulation of `plant` (`ẋ = f(x) + g(x)u`, integrated as the truth) under
    /// `controller`, which sees the plant through `linearization` (`ξ = T(x)`, `α`, `β`: of
    /// the same plant, or of a nominal model of it), made to follow the reference model
    /// `model` (32) driven by `reference` (`r_d(t)`).
    pub fn builder(
        plant: &'a P,
        linearization: &'a L,
        controller: C,
        model: ReferenceModel<f64, R>,
        reference: Rf,
    ) -> SimBuilder<'a, P, L, C, Rf, Linear, (), N, R> {
        SimBuilder {
            plant,
            linearization,
            controller,
            model,
            reference,
            actuator: Linear,
            observer: (),
            x0: [0.0; N],
            zm0: None,
            config: SimConfig::default(),
            tape: None,
        }
    }
}

impl<'a, P, L, C, Rf, A, Ob, const N: usize, const R: usize>
    SimBuilder<'a, P, L, C, Rf, A, Ob, N, R>
{
    /// The actuator `u = A(v)` between the controller and the plant (a
    /// [`Deadzone`](deadzone_core::Deadzone), or a reference to one).
    pub fn actuator<A2>(self, actuator: A2) -> SimBuilder<'a, P, L, C, Rf, A2, Ob, N, R> {
        SimBuilder {
            plant: self.plant,
            linearization: self.linearization,
            controller: self.controller,
            model: self.model,
            reference: self.reference,
            actuator,
            observer: self.observer,
            x0: self.x0,
            zm0: self.zm0,
            config: self.config,
            tape: self.tape,
        }
    }

    /// What watches the run (an [`Observer`](super::Observer); lend one as `&mut` to read it
    /// afterwards).
    pub fn observer<Ob2>(self, observer: Ob2) -> SimBuilder<'a, P, L, C, Rf, A, Ob2, N, R> {
        SimBuilder {
            plant: self.plant,
            linearization: self.linearization,
            controller: self.controller,
            model: self.model,
            reference: self.reference,
            actuator: self.actuator,
            observer,
            x0: self.x0,
            zm0: self.zm0,
            config: self.config,
            tape: self.tape,
        }
    }

    /// The plant's initial state `x(0)` (units of its states).
    pub fn x0(mut self, x0: [f64; N]) -> Self {
        self.x0 = x0;
        self
    }

    /// The reference model's initial state `z_m(0)` (instead of `ξ(x(0))`).
    pub fn zm0(mut self, zm0: [f64; R]) -> Self {
        self.zm0 = Some(zm0);
        self
    }

    /// Sampling, horizon and limits.
    pub fn config(mut self, config: SimConfig) -> Self {
        self.config = config;
        self
    }

    /// The reference model's trajectory read from `tape` (computed by
    /// [`ReferenceTape::new`] for this run's model, reference, `z_m(0)` and sampling, and
    /// shared by other runs) instead of integrated: the same bits, without the model's RK4
    /// and the samples of `r_d`. [`build`](Self::build) refuses a tape made for another
    /// run.
    pub fn tape(mut self, tape: &'a ReferenceTape<Rf, R>) -> Self
    where
        Rf: PartialEq,
    {
        let verdict = if tape.is_for(&self.reference) {
            Ok(())
        } else {
            Err("it was computed for another reference r_d")
        };
        self.tape = Some((tape, verdict));
        self
    }

    /// Checks the settings and the initial states, and gives the simulation:
    ///
    /// - [`BuildError::Config`] when `ts` is not finite and `> 0`, `substeps` is 0,
    ///   `steps + 1` rows cannot be recorded (more than `isize::MAX / 8`), `state_bound` is
    ///   NaN or `≤ 0`, or `alpha_ratio_min` is not finite and `≥ 0`;
    /// - [`BuildError::Initial`] when `x0` or `zm0` (given, or `ξ(x0)`) has a NaN or
    ///   infinite component;
    /// - [`BuildError::Tape`] when a [`tape`](Self::tape) is not this run's reference model
    ///   trajectory (other gains, reference, `zm0`, `ts` or `substeps`, or too short).
    pub fn build(self) -> Result<Simulation<'a, P, L, C, Rf, A, Ob, N, R>, BuildError>
    where
        P: ControlAffine<N>,
        L: Linearization<N, R>,
    {
        let c = &self.config;
        let config = |field, value, reason| {
            Err(BuildError::Config {
                field,
                value,
                reason,
            })
        };
        if !(c.ts.is_finite() && c.ts > 0.0) {
            return config("ts", c.ts, "the control period must be finite and > 0 s");
        }
        if c.steps >= isize::MAX as usize / 8 {
            return config(
                "steps",
                c.steps as f64,
                "too many control periods to record",
            );
        }
        if c.substeps == 0 {
            return config("substeps", 0.0, "at least one RK4 step a control period");
        }
        if c.state_bound.is_nan() || c.state_bound <= 0.0 {
            return config("state_bound", c.state_bound, "must be > 0");
        }
        if !(c.alpha_ratio_min.is_finite() && c.alpha_ratio_min >= 0.0) {
            return config(
                "alpha_ratio_min",
                c.alpha_ratio_min,
                "must be finite and >= 0 (a fraction of |alpha(x0)|)",
            );
        }
        finite("x0", &self.x0)?;
        let zm0 = match self.zm0 {
            Some(zm0) => zm0,
            None => self.linearization.normal_form(&self.x0).xi,
        };
        finite("zm0", &zm0)?;
        let tape = match self.tape {
            Some((tape, verdict)) => {
                verdict
                    .and_then(|()| tape.check(&self.model, &zm0, &self.config))
                    .map_err(|reason| BuildError::Tape { reason })?;
                Some(tape)
            }
            None => None,
        };
        Ok(Simulation {
            plant: self.plant,
            linearization: self.linearization,
            controller: self.controller,
            model: self.model,
            reference: self.reference,
            actuator: self.actuator,
            observer: self.observer,
            x0: self.x0,
            zm0,
            config: self.config,
            tape,
        })
    }
}

fn finite(state: &'static str, v: &[f64]) -> Result<(), BuildError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(BuildError::Initial {
            state,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}
