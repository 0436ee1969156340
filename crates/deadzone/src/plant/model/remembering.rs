//! A text plant that remembers its last fields `(f(x), g(x))` ([`Remembering`]), for the
//! RK4 stage of a run at the state of the normal form just computed.

use std::cell::Cell;

use super::compiled::ModelPlant;
use crate::plant::{ControlAffine, InternalCoordinates};
use crate::scalar::Scalar;

/// A [`ModelPlant`] that remembers its last [`fields`](ControlAffine::fields) `(f(x), g(x))`
/// in `f64`, so that [`dynamics`](ControlAffine::dynamics) at that same state reads them
/// instead of evaluating the plant's program again: in a run, RK4's first stage at `x_k`
/// comes right after the normal form at `x_k` (which evaluates `fields(x_k)`), when the plant
/// simulated is the one the controller linearizes. The same values (`dynamics` is
/// `f + g u` of `fields`, bit for bit); a state is the same when its bits are.
///
/// For one run on one thread (the memory is [`Cell`]s: the state's bits
/// apart from the fields, so that a state that is not the remembered one, RK4's other
/// stages, costs only the comparison of its bits).
#[derive(Debug)]
pub(crate) struct Remembering<'a, const N: usize> {
    plant: &'a ModelPlant,
    /// The bits of the state `f` and `g` are the fields at (`None` before the first).
    at: Cell<Option<[u64; N]>>,
    f: Cell<[f64; N]>,
    g: Cell<[f64; N]>,
}

impl<'a, const N: usize> Remembering<'a, N> {
    /// `plant`, with nothing remembered yet.
    pub(crate) fn new(plant: &'a ModelPlant) -> Self {
        Self {
            plant,
            at: Cell::new(None),
            f: Cell::new([0.0; N]),
            g: Cell::new([0.0; N]),
        }
    }

    /// Whether the fields at `x` are remembered: the bits of every component compared, without
    /// a branch or a call (an array compared with `==` becomes a call of `memcmp`).
    #[inline]
    pub(crate) fn remembers(&self, x: &[f64; N]) -> bool {
        let Some(at) = self.at.get() else {
            return false;
        };
        let mut same = true;
        for (a, b) in at.iter().zip(x) {
            same &= *a == b.to_bits();
        }
        same
    }

    /// Remembers `f` and `g` as the fields at `x`.
    #[inline]
    fn remember(&self, x: &[f64; N], f: [f64; N], g: [f64; N]) {
        self.at.set(Some(x.map(f64::to_bits)));
        self.f.set(f);
        self.g.set(g);
    }
}

impl<const N: usize> ControlAffine<N> for Remembering<'_, N> {
    #[inline]
    fn f<D: Scalar>(&self, x: &[D; N]) -> [D; N] {
        ControlAffine::<N>::f(self.plant, x)
    }

    #[inline]
    fn g<D: Scalar>(&self, x: &[D; N]) -> [D; N] {
        ControlAffine::<N>::g(self.plant, x)
    }

    #[inline]
    fn h<D: Scalar>(&self, x: &[D; N]) -> D {
        ControlAffine::<N>::h(self.plant, x)
    }

    #[inline]
    fn n(&self) -> usize {
        self.plant.n()
    }

    /// The plant's `fields(x)`, remembered.
    #[inline]
    fn fields(&self, x: &[f64; N]) -> ([f64; N], [f64; N]) {
        let (f, g) = ControlAffine::<N>::fields(self.plant, x);
        self.remember(x, f, g);
        (f, g)
    }

    /// Remembered.
    #[inline]
    fn fields_known(&self, x: &[f64; N], f: &[f64; N], g: &[f64; N]) {
        self.remember(x, *f, *g);
    }

    /// `f(x) + g(x) u`, from the remembered fields when `x` is their state.
    #[inline]
    fn dynamics(&self, x: &[f64; N], u: f64) -> [f64; N] {
        if self.remembers(x) {
            let (f, g) = (self.f.get(), self.g.get());
            core::array::from_fn(|i| f[i] + g[i] * u)
        } else {
            ControlAffine::<N>::dynamics(self.plant, x, u)
        }
    }
}

impl<const N: usize> InternalCoordinates<N> for Remembering<'_, N> {
    fn count(&self) -> usize {
        self.plant.eta_count()
    }

    fn eta<D: Scalar>(&self, x: &[D; N], j: usize) -> D {
        self.plant.eta(x, j)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::model::tests::coupled;

    /// A remembering plant gives the plant's own bits: `dynamics` at the state of the last
    /// `fields` (read from memory), at any other state (evaluated), and after `fields` moved on.
    #[test]
    fn remembering_gives_the_plants_bits() {
        let m = coupled();
        let r = Remembering::<2>::new(&m);
        let bits = |a: [f64; 2]| a.map(f64::to_bits);
        let (x, y) = ([0.4, -0.3], [0.4, -0.300_000_000_000_000_04]);
        assert_eq!(bits(r.dynamics(&x, 2.5)), bits(m.dynamics(&x, 2.5)));
        let ((f, g), (mf, mg)) = (r.fields(&x), m.fields(&x));
        assert_eq!((bits(f), bits(g)), (bits(mf), bits(mg)));
        for u in [2.5, -1e3, 0.0] {
            assert_eq!(bits(r.dynamics(&x, u)), bits(m.dynamics(&x, u)));
            assert_ne!(bits(r.dynamics(&y, u)), bits(r.dynamics(&x, u)));
            assert_eq!(bits(r.dynamics(&y, u)), bits(m.dynamics(&y, u)));
        }
        r.fields(&y);
        assert_eq!(bits(r.dynamics(&x, 2.5)), bits(m.dynamics(&x, 2.5)));
        assert_eq!(bits(r.dynamics(&y, 2.5)), bits(m.dynamics(&y, 2.5)));
        // -0.0 and 0.0 are different states to the memory (equal values, other bits).
        r.fields(&[0.0, 0.0]);
        assert_eq!(
            bits(r.dynamics(&[-0.0, 0.0], 1.0)),
            bits(m.dynamics(&[-0.0, 0.0], 1.0))
        );
    }
}
