//! The reference input `r_d(t)` of the reference model (32).

/// The reference input `r_d(t)` of the reference model (32). It must be a function of `t`
/// alone: the simulator evaluates it once per distinct time and reuses the value.
pub trait Reference {
    /// `r_d(t)` (units of `ξ_ρ`'s derivative), `t` in seconds.
    fn r_d(&self, t: f64) -> f64;
}

impl<Rf: Reference + ?Sized> Reference for &Rf {
    #[inline(always)]
    fn r_d(&self, t: f64) -> f64 {
        (**self).r_d(t)
    }
}

/// `r_d(t) = amp · sin(ω t) + bias`, computed exactly in that form (`bias = F₀ · offset`
/// holds `z_m1` around an operating point; it is 0 in the paper's scenarios).
///
/// Two sines are equal when their parameters have the same bits: then they are the same
/// function bit for bit (`bias = 0.0` and `-0.0` are not: `amp·sin(0) + bias` keeps the
/// sign of a zero bias).
#[derive(Debug, Clone, Copy)]
pub struct Sine {
    /// Amplitude of `r_d` (units of `ξ_ρ`'s derivative; `z_m1` has amplitude `amp/F₀` at low
    /// frequency).
    pub amp: f64,
    /// Angular frequency `ω = 2π/period` \[rad/s\].
    pub omega: f64,
    /// Constant part of `r_d`.
    pub bias: f64,
}

impl PartialEq for Sine {
    fn eq(&self, other: &Self) -> bool {
        let bits = |s: &Self| [s.amp, s.omega, s.bias].map(f64::to_bits);
        bits(self) == bits(other)
    }
}

impl Reference for Sine {
    #[inline]
    fn r_d(&self, t: f64) -> f64 {
        self.amp * (self.omega * t).sin() + self.bias
    }
}

/// `r_d` with the value at the last time asked for kept: asking again for the same time (bit
/// for bit) returns it without evaluating `r_d`, so the results are those of evaluating it
/// every time (`r_d` is a function of `t`).
pub(crate) struct LastValue<'a, Rf> {
    reference: &'a Rf,
    last: core::cell::Cell<(f64, f64)>,
}

impl<'a, Rf: Reference> LastValue<'a, Rf> {
    pub(crate) fn new(reference: &'a Rf) -> Self {
        Self {
            reference,
            last: core::cell::Cell::new((f64::NAN, f64::NAN)),
        }
    }

    #[inline(always)]
    pub(crate) fn at(&self, t: f64) -> f64 {
        let (tl, rl) = self.last.get();
        if t == tl {
            rl
        } else {
            let r = self.reference.r_d(t);
            self.last.set((t, r));
            r
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Counts its evaluations.
    struct Counted(core::cell::Cell<usize>);

    impl Reference for Counted {
        fn r_d(&self, t: f64) -> f64 {
            self.0.set(self.0.get() + 1);
            2.0 * t
        }
    }

    #[test]
    fn last_value_evaluates_once_per_time() {
        let r = Counted(core::cell::Cell::new(0));
        let last = LastValue::new(&r);
        assert_eq!(last.at(1.0), 2.0);
        assert_eq!(last.at(1.0), 2.0);
        assert_eq!(r.0.get(), 1);
        assert_eq!(last.at(0.5), 1.0);
        assert_eq!(r.0.get(), 2);
    }

    #[test]
    fn sine() {
        let s = Sine {
            amp: 2.0,
            omega: 3.0,
            bias: 0.5,
        };
        assert_eq!(s.r_d(0.25), 2.0 * (0.75f64).sin() + 0.5);
        assert_eq!(Reference::r_d(&&s, 0.25), s.r_d(0.25));
    }

    /// Equal sines are the same function bit for bit: a zero bias of either sign differs,
    /// NaN parameters equal themselves.
    #[test]
    fn sines_are_equal_by_their_bits() {
        let s = Sine {
            amp: 0.0,
            omega: -3.0,
            bias: 0.0,
        };
        let negative = Sine { bias: -0.0, ..s };
        assert_ne!(s.r_d(0.5).to_bits(), negative.r_d(0.5).to_bits());
        assert_ne!(s, negative);
        assert_eq!(s, Sine { ..s });
        let nan = Sine { amp: f64::NAN, ..s };
        assert_eq!(nan, nan);
    }
}
