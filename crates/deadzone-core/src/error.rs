/// Errors of the controller core: a rejected parameter or a step that cannot be taken.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Error {
    /// A parameter given at construction is out of its admissible range.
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
    #[error("alpha(x) = {alpha:e} is singular (|alpha| < {alpha_min:e})")]
    SingularAlpha {
        /// The value of `α(x)` met.
        alpha: f64,
        /// The configured threshold.
        alpha_min: f64,
    },
    /// A measurement or a computed signal is NaN or infinite.
    #[error("{signal} is not finite ({value})")]
    NonFinite {
        /// Which signal.
        signal: &'static str,
        /// Its value.
        value: f64,
    },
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
}
