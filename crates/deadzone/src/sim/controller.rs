//! The controller the simulator is generic over: [`ControlLaw`], what it receives
//! ([`Sample`]) and returns ([`Output`]), and its implementation for the paper's controller
//! [`deadzone_core::Controller`].

use deadzone_core::{Controller, Measurement, Membership, Step};

/// What a controller receives at the control instant `t_k = k T_s`.
///
/// A controller on the output (a PID, an extended-state observer) reads `y = ξ₁` and its
/// derivatives `ξ₂ … ξ_ρ`; the paper's controller reads `ξ`, `z_m`, `α`, `β` and `r_d`; a
/// state feedback reads `x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample<'a, const N: usize, const R: usize> {
    /// The control step `k`.
    pub k: usize,
    /// `t_k = k T_s` \[s\].
    pub t: f64,
    /// The control period `T_s` \[s\].
    pub ts: f64,
    /// The measured plant state `x_k` (units of the plant's states).
    pub x: &'a [f64; N],
    /// `ξ_k = T(x_k) = [y, ẏ, …, y^(ρ−1)]`: the output `y = h(x)` and its first `ρ − 1`
    /// derivatives along the plant (of the controller's model, which may differ from the
    /// true plant).
    pub xi: [f64; R],
    /// The reference-model state `z_m,k` of (32): `z_m1` is the output to follow, the rest
    /// its derivatives.
    pub zm: [f64; R],
    /// `α(x_k) = L_g L_f^{ρ−1} h(x_k)`, defined with (27).
    pub alpha: f64,
    /// `β(x_k) = L_f^ρ h(x_k)`, defined with (27).
    pub beta: f64,
    /// The reference input `r_d(t_k)` of (32).
    pub r_d: f64,
}

/// What a controller computed at a control instant: the command `v` and what the trajectory
/// records of it.
pub trait Output {
    /// The actuator command `v` \[units of the plant input\], held over `[t_k, t_{k+1})`.
    fn v(&self) -> f64;
    /// The command before deadzone compensation (the paper's `w = (r − β)/α`, eq. (27)); a
    /// controller without compensation returns `v`.
    fn w(&self) -> f64;
    /// The width estimates `d̂ = [d̂₊, d̂₋]` used at this instant (units of `v`); a controller
    /// that has none returns its fixed widths, or zeros.
    fn dhat(&self) -> [f64; 2];
}

/// A plain [`Output`]: the three recorded signals and nothing else.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// The actuator command `v`.
    pub v: f64,
    /// The command before compensation.
    pub w: f64,
    /// The width estimates used.
    pub dhat: [f64; 2],
}

impl Command {
    /// `v` with nothing compensated: `w = v`, `d̂ = 0`.
    pub fn plain(v: f64) -> Self {
        Self {
            v,
            w: v,
            dhat: [0.0; 2],
        }
    }
}

impl Output for Command {
    #[inline]
    fn v(&self) -> f64 {
        self.v
    }
    #[inline]
    fn w(&self) -> f64 {
        self.w
    }
    #[inline]
    fn dhat(&self) -> [f64; 2] {
        self.dhat
    }
}

/// The paper's controller's step: `v = w + d̂ᵀX(w)`, eq. (21), with the `d̂_k` it used.
impl Output for Step<f64> {
    #[inline(always)]
    fn v(&self) -> f64 {
        self.v
    }
    #[inline(always)]
    fn w(&self) -> f64 {
        self.w
    }
    #[inline(always)]
    fn dhat(&self) -> [f64; 2] {
        self.dhat
    }
}

/// A discrete controller for plants with `N` states and relative degree `R`: one
/// [`step`](Self::step) per control period, called at `t_0, t_1, …` in order.
///
/// The paper's controller implements it ([`deadzone_core::Controller`] in `f64`); a baseline
/// (a PID with a fixed deadzone inverse, an ADRC observer with linear feedback) or a robust
/// mode implements it too, and the simulator runs any of them the same way.
pub trait ControlLaw<const N: usize, const R: usize> {
    /// What a step returns: the command and what the trajectory and the actuator read.
    type Output: Output;
    /// Why a step can fail; the run then stops with
    /// [`Failure::Controller`](super::Failure::Controller).
    type Error: std::error::Error + 'static;

    /// The command for the instant `sample.t`, advancing the controller's state to the next
    /// instant. On an error the run stops, so the state after it does not matter to the
    /// simulator.
    fn step(&mut self, sample: &Sample<'_, N, R>) -> Result<Self::Output, Self::Error>;

    /// Back to the state it was built in (every [`Simulation::run`](super::Simulation::run)
    /// calls it first, so a simulation run twice gives the same trajectory).
    fn reset(&mut self);
}

impl<C: ControlLaw<N, R> + ?Sized, const N: usize, const R: usize> ControlLaw<N, R> for &mut C {
    type Output = C::Output;
    type Error = C::Error;
    #[inline(always)]
    fn step(&mut self, sample: &Sample<'_, N, R>) -> Result<Self::Output, Self::Error> {
        (**self).step(sample)
    }
    fn reset(&mut self) {
        (**self).reset()
    }
}

/// The adaptive fuzzy compensator with feedback linearization (docs/scenario.md steps 2–7): the
/// sample's `ξ`, `z_m`, `α`, `β`, `r_d` become the core's [`Measurement`], `T_s` its period;
/// the plant state `x` and `t` are not used. [`reset`](ControlLaw::reset) restores `d̂(0)`.
impl<M: Membership<f64>, const N: usize, const R: usize> ControlLaw<N, R>
    for Controller<f64, R, M>
{
    type Output = Step<f64>;
    type Error = deadzone_core::Error;

    #[inline(always)]
    fn step(&mut self, sample: &Sample<'_, N, R>) -> Result<Step<f64>, deadzone_core::Error> {
        let m = Measurement {
            xi: sample.xi,
            zm: sample.zm,
            alpha: sample.alpha,
            beta: sample.beta,
            r_d: sample.r_d,
        };
        Controller::step(self, &m, sample.ts)
    }

    fn reset(&mut self) {
        Controller::reset(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use deadzone_core::{Mode, WidthEstimator};

    /// The trait's step is the core's step on the same measurement, and reset restores d̂(0).
    #[test]
    fn core_controller_through_the_trait() {
        let est = WidthEstimator::new([1.0; 2], 0.0).unwrap();
        let build = || {
            Controller::builder([4.0, 4.0], [2.0, 1.0])
                .mode(Mode::Adaptive(est))
                .dhat0([0.1, 0.2])
                .build()
                .unwrap()
        };
        let (mut direct, mut via) = (build(), build());
        let x = [0.3, -0.1];
        let sample = Sample::<2, 2> {
            k: 0,
            t: 0.0,
            ts: 1e-3,
            x: &x,
            xi: [0.3, -0.1],
            zm: [0.0, 0.1],
            alpha: 2.0,
            beta: -1.0,
            r_d: 1.0,
        };
        let m = Measurement {
            xi: sample.xi,
            zm: sample.zm,
            alpha: 2.0,
            beta: -1.0,
            r_d: 1.0,
        };
        let a = direct.step(&m, 1e-3).unwrap();
        let b = ControlLaw::<2, 2>::step(&mut via, &sample).unwrap();
        assert_eq!(a, b);
        assert_eq!((b.v(), b.w(), b.dhat()), (a.v, a.w, [0.1, 0.2]));
        assert_ne!(via.dhat(), [0.1, 0.2], "the step adapted");
        ControlLaw::<2, 2>::reset(&mut via);
        assert_eq!(via.dhat(), [0.1, 0.2]);
    }

    #[test]
    fn plain_command() {
        let c = Command::plain(0.5);
        assert_eq!((c.v(), c.w(), c.dhat()), (0.5, 0.5, [0.0; 2]));
    }
}
