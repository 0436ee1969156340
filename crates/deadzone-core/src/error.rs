use core::fmt;

/// Errors of the controller core: a rejected parameter or input, or a step that cannot be
/// taken. Every fallible step of the core leaves its state unchanged when it returns one.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter given at construction, or the period `ts` of a step, is out of its
    /// admissible range.
    #[error("{field} must be {expected}, got {value}")]
    InvalidParameter {
        /// The parameter's name.
        field: &'static str,
        /// What an admissible value is.
        expected: &'static str,
        /// The value given (converted to `f64`).
        value: f64,
    },
    /// `|α(x)| < α_min`: the linearizing law `w = (r − β)/α` is singular here.
    #[error("alpha(x) = {alpha:?} is singular (|alpha| < {alpha_min:?})")]
    SingularAlpha {
        /// The value of `α(x)` met.
        alpha: f64,
        /// The configured threshold.
        alpha_min: f64,
    },
    /// An input of a step (a measurement such as `ξ`, `z_m`, `α`, `β`, `r_d`, or an argument
    /// such as `d̂`) is NaN or infinite.
    #[error("{} is not finite (got {value})", SignalName(signal, *index))]
    NonFinite {
        /// Which signal (`"xi"`, `"zm"`, `"alpha"`, …).
        signal: &'static str,
        /// The component of a vector signal (`Some(i)` for `xi[i]`), `None` for a scalar.
        index: Option<usize>,
        /// Its value (converted to `f64`).
        value: f64,
    },
    /// A signal computed from finite inputs is not finite: an overflow (inputs so large that
    /// `w`, `v`, `σ`, `‖z̃‖` or the updated `d̂` leave the range of the scalar type), or a
    /// membership that returned NaN. The step is refused.
    #[error(
        "{} = {value} although every input is finite (overflow); the step is refused",
        SignalName(signal, *index)
    )]
    Overflow {
        /// Which computed signal (`"w"`, `"v"`, `"sigma"`, `"ztilde_norm"`, `"basis"`,
        /// `"dhat_next"` for the updated width estimates `d̂_{k+1}`).
        signal: &'static str,
        /// The component of a vector signal, `None` for a scalar.
        index: Option<usize>,
        /// Its value (converted to `f64`).
        value: f64,
    },
    /// The gains `F` given as a slice (to [`AnyDegree::new`](crate::AnyDegree::new)) have a
    /// length that is no supported relative degree `1..=`
    /// [`MAX_RELATIVE_DEGREE`](crate::MAX_RELATIVE_DEGREE).
    #[error(
        "f: {len} gains; a relative degree of 1 to {max} is supported",
        max = crate::MAX_RELATIVE_DEGREE
    )]
    UnsupportedDegree {
        /// The number of gains given.
        len: usize,
    },
    /// A vector given as a slice (to [`AnyDegree`](crate::AnyDegree): `Pb`, `ξ`, `z_m`) is
    /// not as long as the controller's relative degree `ρ`.
    #[error("{field}: {len} values where the relative degree is {rho}")]
    WrongLength {
        /// Which vector (`"pb"`, `"xi"`, `"zm"`).
        field: &'static str,
        /// Its length.
        len: usize,
        /// The relative degree `ρ`: the length it should have.
        rho: usize,
    },
    /// The decoupling matrix `A(x)` of a square plant is singular (to the threshold): the
    /// linearizing law `w = A(x)⁻¹ (r − b(x))` does not exist here (docs/mimo.md).
    #[error(
        "the decoupling matrix A(x) is singular: the pivot of column {column} is {pivot:?} \
         (|pivot| < {pivot_min:?})"
    )]
    SingularDecoupling {
        /// The column of the elimination whose pivot failed.
        column: usize,
        /// The largest candidate pivot of that column (after elimination).
        pivot: f64,
        /// The configured threshold.
        pivot_min: f64,
    },
    /// The width identifier's input equation cannot be formed: the nominal input field
    /// `g(x)` is zero over a hold interval, so `ḡᵀ(Δx/T_s − f̄)/‖ḡ‖²` is undefined
    /// (docs/robust.md, (R7)).
    #[error("the nominal input field g(x) is zero over the hold interval ending at control step {step}: the input equation gives no information on u")]
    ZeroInputField {
        /// The control step at the end of the interval.
        step: usize,
    },
}

/// `xi[2]` or `alpha`: a signal's name with its component, for messages.
struct SignalName<'a>(&'a str, Option<usize>);

impl fmt::Display for SignalName<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.1 {
            Some(i) => write!(f, "{}[{i}]", self.0),
            None => f.write_str(self.0),
        }
    }
}

impl Error {
    pub(crate) fn check_positive<T: num_traits::Float>(
        field: &'static str,
        value: T,
        allow_zero: bool,
    ) -> Result<T, Error> {
        let ok = value.is_finite()
            && if allow_zero {
                value >= T::zero()
            } else {
                value > T::zero()
            };
        if ok {
            Ok(value)
        } else {
            Err(Error::InvalidParameter {
                field,
                expected: if allow_zero {
                    "finite and >= 0"
                } else {
                    "finite and > 0"
                },
                value: crate::to_f64(value),
            })
        }
    }

    /// [`Error::NonFinite`] for the first component of `values` that is not finite.
    pub(crate) fn non_finite<T: num_traits::Float>(
        signal: &'static str,
        values: &[T],
        vector: bool,
    ) -> Option<Error> {
        first_bad(values, vector).map(|(index, value)| Error::NonFinite {
            signal,
            index,
            value,
        })
    }

    /// [`Error::Overflow`] for the first component of `values` that is not finite.
    pub(crate) fn overflow<T: num_traits::Float>(
        signal: &'static str,
        values: &[T],
        vector: bool,
    ) -> Option<Error> {
        first_bad(values, vector).map(|(index, value)| Error::Overflow {
            signal,
            index,
            value,
        })
    }
}

/// The index (for a vector) and value of the first non-finite component of `values`.
fn first_bad<T: num_traits::Float>(values: &[T], vector: bool) -> Option<(Option<usize>, f64)> {
    let i = values.iter().position(|v| !v.is_finite())?;
    Some((vector.then_some(i), crate::to_f64(values[i])))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Messages name the signal with its component, the value and the reason.
    #[test]
    fn messages() {
        extern crate std;
        use std::string::ToString;
        let e = Error::NonFinite {
            signal: "xi",
            index: Some(2),
            value: f64::NAN,
        };
        assert_eq!(e.to_string(), "xi[2] is not finite (got NaN)");
        let e = Error::NonFinite {
            signal: "alpha",
            index: None,
            value: f64::NEG_INFINITY,
        };
        assert_eq!(e.to_string(), "alpha is not finite (got -inf)");
        let e = Error::Overflow {
            signal: "dhat_next",
            index: Some(0),
            value: f64::INFINITY,
        };
        assert_eq!(
            e.to_string(),
            "dhat_next[0] = inf although every input is finite (overflow); the step is refused"
        );
        let e = Error::UnsupportedDegree { len: 7 };
        assert_eq!(
            e.to_string(),
            "f: 7 gains; a relative degree of 1 to 6 is supported"
        );
        let e = Error::WrongLength {
            field: "xi",
            len: 1,
            rho: 2,
        };
        assert_eq!(e.to_string(), "xi: 1 values where the relative degree is 2");
    }
}
