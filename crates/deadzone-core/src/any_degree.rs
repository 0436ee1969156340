//! A [`Controller`] whose relative degree `ρ` is chosen at run time. The controller is
//! monomorphized over `ρ` (fixed arrays, no allocation); the C interface's handle and the
//! Python package learn `ρ` only when they run, and keep the controller from step to step.
//! [`AnyDegree`] is the one dispatch over the sizes for them: it holds the controller of the
//! `ρ` of its gains, `1 ≤ ρ ≤` [`MAX_RELATIVE_DEGREE`](crate::MAX_RELATIVE_DEGREE), takes
//! its vectors as slices of that length, and is as large as the largest controller.

use num_traits::Float;

use crate::{Controller, Crisp, Error, Measurement, Membership, Mode, Step};

/// The [`Controller`] of a relative degree `ρ` known at run time, one variant per
/// `ρ = 1..=`[`MAX_RELATIVE_DEGREE`](crate::MAX_RELATIVE_DEGREE) (`R3` holds
/// `Controller<T, 3, M>`); each step is that controller's step (Fig. 2: eqs. (31), (27),
/// (21), and (34)/E6 in [`Mode::Adaptive`]), bit for bit.
///
/// ```
/// use deadzone_core::{AnyDegree, Crisp, Error, Mode};
/// // ρ = 2 from the number of gains.
/// let mut ctl = AnyDegree::new(&[4.0, 4.0], &[2.0, 1.0], Crisp, Mode::Fixed, [0.1, 0.2], 1e-9)
///     .unwrap();
/// assert_eq!(ctl.rho(), 2);
/// let s = ctl.step(&[0.0, 0.0], &[0.0, 0.0], 2.0, -1.0, 1.0, 1e-3).unwrap();
/// assert_eq!((s.w, s.v), (1.0, 1.1));
/// // A measurement of another length is refused, naming it.
/// let e = ctl.step(&[0.0], &[0.0, 0.0], 2.0, -1.0, 1.0, 1e-3).unwrap_err();
/// assert_eq!(e, Error::WrongLength { field: "xi", len: 1, rho: 2 });
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AnyDegree<T, M = Crisp> {
    /// `ρ = 1`.
    R1(Controller<T, 1, M>),
    /// `ρ = 2`.
    R2(Controller<T, 2, M>),
    /// `ρ = 3`.
    R3(Controller<T, 3, M>),
    /// `ρ = 4`.
    R4(Controller<T, 4, M>),
    /// `ρ = 5`.
    R5(Controller<T, 5, M>),
    /// `ρ = 6`.
    R6(Controller<T, 6, M>),
}

// One variant for each degree `dispatch_rho!` reaches.
const _: () = assert!(crate::MAX_RELATIVE_DEGREE == 6);

/// Evaluates `$e` with `$c` bound to the controller of whichever degree `$any` holds.
macro_rules! each_degree {
    ($any:expr, $c:ident => $e:expr) => {
        match $any {
            AnyDegree::R1($c) => $e,
            AnyDegree::R2($c) => $e,
            AnyDegree::R3($c) => $e,
            AnyDegree::R4($c) => $e,
            AnyDegree::R5($c) => $e,
            AnyDegree::R6($c) => $e,
        }
    };
}

impl<T: Float, M: Membership<T>> AnyDegree<T, M> {
    /// The controller of relative degree `ρ = f.len()` with tracking gains `F`, `Pb` (the
    /// last column of the Lyapunov matrix `P`), the membership of the precompensator, the
    /// compensation mode, `d̂(0)` and `α_min` (see [`Controller::builder`]).
    ///
    /// Fails, in this order, with [`Error::UnsupportedDegree`] when `f.len()` is not in
    /// `1..=`[`MAX_RELATIVE_DEGREE`](crate::MAX_RELATIVE_DEGREE), with
    /// [`Error::WrongLength`] (`field: "pb"`) when `pb.len() ≠ f.len()`, and as
    /// [`ControllerBuilder::build`](crate::ControllerBuilder::build) on the values.
    pub fn new(
        f: &[T],
        pb: &[T],
        membership: M,
        mode: Mode<T>,
        dhat0: [T; 2],
        alpha_min: T,
    ) -> Result<Self, Error> {
        let p = Params {
            f,
            pb,
            membership,
            mode,
            dhat0,
            alpha_min,
        };
        Ok(match f.len() {
            1 => Self::R1(p.build()?),
            2 => Self::R2(p.build()?),
            3 => Self::R3(p.build()?),
            4 => Self::R4(p.build()?),
            5 => Self::R5(p.build()?),
            6 => Self::R6(p.build()?),
            len => return Err(Error::UnsupportedDegree { len }),
        })
    }

    /// The relative degree `ρ`: the length of the gains, of `ξ` and of `z_m`.
    pub fn rho(&self) -> usize {
        each_degree!(self, c => c.gains().len())
    }

    /// One control step, as [`Controller::step`] with the measurement
    /// `(ξ, z_m, α, β, r_d)` and the period `ts`.
    ///
    /// Fails with [`Error::WrongLength`] (`field: "xi"`, then `"zm"`) when a slice is not
    /// `ρ` long, then as [`Controller::step`]; on an error the state is unchanged.
    pub fn step(
        &mut self,
        xi: &[T],
        zm: &[T],
        alpha: T,
        beta: T,
        r_d: T,
        ts: T,
    ) -> Result<Step<T>, Error> {
        each_degree!(self, c => {
            let m = Measurement {
                xi: sized(xi, "xi")?,
                zm: sized(zm, "zm")?,
                alpha,
                beta,
                r_d,
            };
            c.step(&m, ts)
        })
    }

    /// The current width estimates `d̂ = [d̂₊, d̂₋]`, as [`Controller::dhat`].
    pub fn dhat(&self) -> [T; 2] {
        each_degree!(self, c => c.dhat())
    }

    /// Overwrites the width estimates, as [`Controller::set_dhat`].
    pub fn set_dhat(&mut self, dhat: [T; 2]) -> Result<(), Error> {
        each_degree!(self, c => c.set_dhat(dhat))
    }

    /// Back to `d̂ = d̂(0)`, as [`Controller::reset`].
    pub fn reset(&mut self) {
        each_degree!(self, c => c.reset())
    }
}

/// The arguments of [`AnyDegree::new`], built into the controller of one degree `R`.
struct Params<'a, T, M> {
    f: &'a [T],
    pb: &'a [T],
    membership: M,
    mode: Mode<T>,
    dhat0: [T; 2],
    alpha_min: T,
}

impl<T: Float, M: Membership<T>> Params<'_, T, M> {
    /// The controller of degree `R` (`f` is `R` long: [`AnyDegree::new`] chose `R` by it).
    fn build<const R: usize>(self) -> Result<Controller<T, R, M>, Error> {
        let f = sized(self.f, "f")?;
        let pb = sized(self.pb, "pb")?;
        Controller::builder(f, pb)
            .membership(self.membership)
            .mode(self.mode)
            .dhat0(self.dhat0)
            .alpha_min(self.alpha_min)
            .build()
    }
}

/// `v` as an array of `R`, or [`Error::WrongLength`] naming it.
fn sized<T: Copy, const R: usize>(v: &[T], field: &'static str) -> Result<[T; R], Error> {
    v.try_into().map_err(|_| Error::WrongLength {
        field,
        len: v.len(),
        rho: R,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{dispatch_rho, Tanh, WidthEstimator, MAX_RELATIVE_DEGREE};

    fn adaptive() -> Mode<f64> {
        Mode::Adaptive(WidthEstimator::new([2.0, 3.0], 0.5).unwrap())
    }

    /// Gains and `Pb` (the first `ρ` of them for degree `ρ`), and below a measurement, that
    /// differ in every component, so that a controller of another degree steps otherwise.
    fn gains() -> ([f64; 6], [f64; 6]) {
        (
            core::array::from_fn(|i| (i + 1) as f64),
            core::array::from_fn(|i| 0.5 / (i + 1) as f64),
        )
    }

    fn xi_zm() -> ([f64; 6], [f64; 6]) {
        (
            core::array::from_fn(|i| 0.1 * (i as f64 + 1.0)),
            core::array::from_fn(|i| -0.03 * i as f64),
        )
    }

    /// Three steps of `Controller<f64, R>` built directly from the same numbers.
    fn direct<const R: usize>() -> ([Step<f64>; 3], [f64; 2]) {
        let (f, pb) = gains();
        let mut c = Controller::builder(
            core::array::from_fn::<_, R, _>(|i| f[i]),
            core::array::from_fn(|i| pb[i]),
        )
        .membership(Tanh::new(0.01).unwrap())
        .mode(adaptive())
        .dhat0([0.1, 0.2])
        .build()
        .unwrap();
        let (xi, zm) = xi_zm();
        let m = Measurement {
            xi: core::array::from_fn(|i| xi[i]),
            zm: core::array::from_fn(|i| zm[i]),
            alpha: 2.0,
            beta: 0.3,
            r_d: 0.7,
        };
        let steps = [(); 3].map(|_| c.step(&m, 1e-2).unwrap());
        (steps, c.dhat())
    }

    /// Every degree reaches the controller of that degree: the same steps, bit for bit, as
    /// the `Controller<f64, ρ>` built directly, and `rho()` is `ρ`.
    #[test]
    fn each_degree_steps_as_its_controller() {
        for rho in 1..=MAX_RELATIVE_DEGREE {
            let (f, pb) = gains();
            let mut any = AnyDegree::new(
                &f[..rho],
                &pb[..rho],
                Tanh::new(0.01).unwrap(),
                adaptive(),
                [0.1, 0.2],
                f64::EPSILON,
            )
            .unwrap();
            assert_eq!(any.rho(), rho);
            let (xi, zm) = xi_zm();
            let steps = [(); 3].map(|_| {
                any.step(&xi[..rho], &zm[..rho], 2.0, 0.3, 0.7, 1e-2)
                    .unwrap()
            });
            let want = dispatch_rho!(rho, unreachable!(), direct());
            assert_eq!((steps, any.dhat()), want, "rho = {rho}");
            // The outputs depend on ρ: a dispatch to a neighbour would not pass.
            if rho > 1 {
                assert_ne!(want, dispatch_rho!(rho - 1, unreachable!(), direct()));
            }
        }
    }

    /// A number of gains that is no supported degree, a `Pb` of another length, and
    /// measurements of another length are refused, naming the slice, before any other check.
    #[test]
    fn lengths_are_checked() {
        let (f, pb) = gains();
        // NaN gains: the length is checked first.
        let nan = [f64::NAN; MAX_RELATIVE_DEGREE + 1];
        for len in [0, MAX_RELATIVE_DEGREE + 1] {
            let e = AnyDegree::new(&nan[..len], &nan[..len], Crisp, Mode::Off, [0.0; 2], 0.0);
            assert_eq!(e, Err(Error::UnsupportedDegree { len }));
        }
        let e = AnyDegree::new(&f[..2], &nan[..3], Crisp, Mode::Off, [0.0; 2], 0.0);
        assert_eq!(
            e,
            Err(Error::WrongLength {
                field: "pb",
                len: 3,
                rho: 2
            })
        );
        let mut c = AnyDegree::new(&f[..3], &pb[..3], Crisp, adaptive(), [0.1, 0.2], 0.0).unwrap();
        let before = c;
        let (xi, zm) = ([0.1; 6], [0.0; 6]);
        for (x, z, field, len) in [
            (&xi[..2], &zm[..3], "xi", 2),
            (&xi[..4], &zm[..3], "xi", 4),
            (&xi[..3], &zm[..0], "zm", 0),
            (&xi[..3], &zm[..6], "zm", 6),
        ] {
            let e = c.step(x, z, 1.0, 0.0, 0.0, 1e-3).unwrap_err();
            assert_eq!(e, Error::WrongLength { field, len, rho: 3 });
            assert_eq!(c, before);
        }
        // The controller's own checks follow those of the lengths.
        let e = c.step(&xi[..3], &zm[..3], f64::NAN, 0.0, 0.0, 1e-3);
        assert!(matches!(
            e,
            Err(Error::NonFinite {
                signal: "alpha",
                ..
            })
        ));
        let e = AnyDegree::new(&[f64::NAN], &[1.0], Crisp, Mode::Off, [0.0; 2], 0.0);
        assert!(matches!(e, Err(Error::InvalidParameter { field: "F", .. })));
    }

    /// `dhat`, `set_dhat` and `reset` reach the controller's estimates.
    #[test]
    fn estimates() {
        let (f, pb) = gains();
        let mut c = AnyDegree::new(&f[..5], &pb[..5], Crisp, adaptive(), [0.1, 0.2], 0.0).unwrap();
        assert_eq!(c.dhat(), [0.1, 0.2]);
        c.set_dhat([0.3, 0.4]).unwrap();
        assert_eq!(c.dhat(), [0.3, 0.4]);
        assert!(c.set_dhat([f64::INFINITY, 0.0]).is_err());
        assert_eq!(c.dhat(), [0.3, 0.4]);
        c.reset();
        assert_eq!(c.dhat(), [0.1, 0.2]);
    }
}
