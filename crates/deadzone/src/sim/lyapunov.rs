//! The Lyapunov function of Theorem 1, `V = ½(z̃ᵀPz̃ + d̃ᵀΓ⁻¹d̃)` (36), and
//! [`LyapunovRecorder`], the observer that records it along a run.

use super::{Instant, Observer, Output};
use crate::design::FixedDesign;

/// The Lyapunov function `V = ½(z̃ᵀPz̃ + d̃ᵀΓ⁻¹d̃)` (36), with `d̃ = d − d̂`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LyapunovFunction<const R: usize> {
    /// `P`.
    pub p: [[f64; R]; R],
    /// The diagonal of `Γ`.
    pub gamma: [f64; 2],
    /// The true widths `d` (zero where there is no deadzone).
    pub d: [f64; 2],
}

impl<const R: usize> LyapunovFunction<R> {
    /// `V` for the `P` of a design (see [`crate::design::LinearDesign::fixed`]).
    pub fn of_design(design: &FixedDesign<R>, gamma: [f64; 2], d: [f64; 2]) -> Self {
        Self {
            p: design.p,
            gamma,
            d,
        }
    }

    /// `V(z̃, d̂)`.
    #[inline]
    pub fn value(&self, ztilde: &[f64; R], dhat: &[f64; 2]) -> f64 {
        let mut quad = 0.0;
        for i in 0..R {
            let mut row = 0.0;
            for j in 0..R {
                row += self.p[i][j] * ztilde[j];
            }
            quad += ztilde[i] * row;
        }
        let mut par = 0.0;
        for i in 0..2 {
            let dt = self.d[i] - dhat[i];
            par += dt * dt / self.gamma[i];
        }
        0.5 * (quad + par)
    }
}

/// Records `V(t_k)` at every control instant of a run, from the instant's `z̃_k` and the
/// `d̂_k` the controller used (its memory is reserved before the first step).
#[derive(Debug, Clone, PartialEq)]
pub struct LyapunovRecorder<const R: usize> {
    function: LyapunovFunction<R>,
    values: Vec<f64>,
}

impl<const R: usize> LyapunovRecorder<R> {
    /// A recorder of `function`, empty.
    pub fn new(function: LyapunovFunction<R>) -> Self {
        Self {
            function,
            values: Vec::new(),
        }
    }

    /// `V(t_k)`, `k = 0, 1, …` of the last run.
    pub fn values(&self) -> &[f64] {
        &self.values
    }
}

impl<O: Output, const N: usize, const R: usize> Observer<O, N, R> for LyapunovRecorder<R> {
    fn start(&mut self, rows: usize) {
        self.values.clear();
        self.values.reserve(rows);
    }

    #[inline]
    fn instant(&mut self, instant: &Instant<'_, O, N, R>) {
        let dhat = instant.output.dhat();
        self.values.push(self.function.value(instant.ztilde, &dhat));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `V = ½(z̃ᵀPz̃ + d̃ᵀΓ⁻¹d̃)` with `d̃ = d − d̂`.
    #[test]
    fn lyapunov_value() {
        let v = LyapunovFunction::<2> {
            p: [[2.0, 1.0], [1.0, 4.0]],
            gamma: [2.0, 0.5],
            d: [0.3, 0.1],
        };
        // With z̃ = [1, −1]: z̃ᵀPz̃ = 2 − 1 − 1 + 4 = 4; d̃ = [0.2, −0.1].
        let expected = 0.5 * (4.0 + 0.04 / 2.0 + 0.01 / 0.5);
        assert!((v.value(&[1.0, -1.0], &[0.1, 0.2]) - expected).abs() < 1e-15);
    }

    /// The recorder pushes `V` of each instant's `z̃` and `d̂`, and starts every run empty.
    #[test]
    fn recorder() {
        let f = LyapunovFunction::<1> {
            p: [[2.0]],
            gamma: [1.0, 1.0],
            d: [0.0, 0.0],
        };
        let mut rec = LyapunovRecorder::new(f);
        let out = super::super::Command {
            v: 0.0,
            w: 0.0,
            dhat: [1.0, 0.0],
        };
        let (x, xi, zm) = ([0.0], [3.0], [1.0]);
        Observer::<super::super::Command, 1, 1>::start(&mut rec, 4);
        let z = [2.0];
        Observer::<super::super::Command, 1, 1>::instant(
            &mut rec,
            &Instant {
                k: 0,
                t: 0.0,
                x: &x,
                xi: &xi,
                zm: &zm,
                ztilde: &z,
                output: &out,
                u: 0.0,
            },
        );
        // ½(2·2² + 1²/1) = 4.5
        assert_eq!(rec.values(), &[4.5]);
        Observer::<super::super::Command, 1, 1>::start(&mut rec, 4);
        assert!(rec.values().is_empty());
    }
}
