//! The actuator between the controller's command `v` and the plant input `u`.

use deadzone_core::{Deadzone, Step};

/// The actuator `u = A(v)`, held over the control period.
///
/// `O` is the controller's [`Output`](super::Output) of the period (by default that of the
/// paper's controller, [`Step`]): an actuator that models more than a static map (the ideal
/// throughput `u = w − d̃ᵀX(w)` of the Lyapunov test) may read it.
pub trait Actuator<O = Step<f64>> {
    /// `u` for the command `v` \[units of the plant input\]; `output` is the rest of what the
    /// controller computed in this period.
    fn apply(&self, v: f64, output: &O) -> f64;
}

impl<O, A: Actuator<O> + ?Sized> Actuator<O> for &A {
    #[inline(always)]
    fn apply(&self, v: f64, output: &O) -> f64 {
        (**self).apply(v, output)
    }
}

/// An ideal actuator, `u = v` (the builder's default).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Linear;

impl<O> Actuator<O> for Linear {
    #[inline]
    fn apply(&self, v: f64, _output: &O) -> f64 {
        v
    }
}

/// An actuator chosen at run time: `Some(a)` is `a`, `None` is [`Linear`]. One type for runs
/// with and without the deadzone, so the simulator is compiled once for both (the same values:
/// `None` returns `v`, as [`Linear`] does).
impl<O, A: Actuator<O>> Actuator<O> for Option<A> {
    #[inline(always)]
    fn apply(&self, v: f64, output: &O) -> f64 {
        match self {
            Some(a) => a.apply(v, output),
            None => v,
        }
    }
}

/// The deadzone `u = N(v)`, eq. (10).
impl<O> Actuator<O> for Deadzone<f64> {
    #[inline]
    fn apply(&self, v: f64, _output: &O) -> f64 {
        Deadzone::apply(self, v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_and_deadzone() {
        let dz = Deadzone::new(0.3, 0.1).unwrap();
        assert_eq!(Actuator::<()>::apply(&Linear, 0.25, &()), 0.25);
        assert_eq!(Actuator::<()>::apply(&dz, 0.25, &()), 0.0);
        assert_eq!(
            Actuator::<()>::apply(&&dz, 0.5, &()),
            Deadzone::apply(&dz, 0.5)
        );
        assert_eq!(Actuator::<()>::apply(&dz, -0.5, &()), -0.4);
        assert_eq!(Actuator::<()>::apply(&Some(dz), 0.25, &()), 0.0);
        assert_eq!(
            Actuator::<()>::apply(&None::<Deadzone<f64>>, 0.25, &()),
            0.25
        );
    }
}
