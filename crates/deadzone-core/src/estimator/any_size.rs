//! A [`Kalman`] filter whose number of states `n` is chosen at run time, for callers that
//! learn it only when they run (the C interface, the Python package): the one dispatch over
//! the sizes, with the vectors and matrices as slices, row-major.

use num_traits::Float;

use super::Kalman;
use crate::Error;

/// The most states an [`AnyKalman`] holds.
pub const MAX_KALMAN_STATES: usize = 8;
/// The most channels one [`AnyKalman::update`] takes.
pub const MAX_KALMAN_CHANNELS: usize = 8;

/// The [`Kalman`] filter of `n = 1..=`[`MAX_KALMAN_STATES`] states known at run time, one
/// variant per `n` (`N3` holds `Kalman<T, 3>`): each call is that filter's, bit for bit.
/// Vectors are slices of `n`, matrices slices of `n²` in row-major order (`a[i n + j]` is
/// row `i`, column `j`); a slice of another length is refused ([`Error::WrongLength`]).
///
/// ```
/// use deadzone_core::estimator::AnyKalman;
/// let mut kf = AnyKalman::new(&[1.0f64], &[4.0]).unwrap();
/// kf.predict(&[1.0], &[1.0], &[0.0]).unwrap();
/// kf.update(&[2.0], &[1.0], &[1.0]).unwrap(); // k = 4/5
/// let mut x = [0.0];
/// kf.state(&mut x).unwrap();
/// assert!((x[0] - 2.6).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)] // The variants are the sizes.
pub enum AnyKalman<T> {
    N1(Kalman<T, 1>),
    N2(Kalman<T, 2>),
    N3(Kalman<T, 3>),
    N4(Kalman<T, 4>),
    N5(Kalman<T, 5>),
    N6(Kalman<T, 6>),
    N7(Kalman<T, 7>),
    N8(Kalman<T, 8>),
}

const _: () = assert!(MAX_KALMAN_STATES == 8);

/// Evaluates `$e` with `$k` bound to the filter of whichever size `$any` holds and `$n` to
/// that size as a constant.
macro_rules! each_size {
    ($any:expr, $k:ident, $n:ident => $e:expr) => {
        match $any {
            AnyKalman::N1($k) => {
                const $n: usize = 1;
                $e
            }
            AnyKalman::N2($k) => {
                const $n: usize = 2;
                $e
            }
            AnyKalman::N3($k) => {
                const $n: usize = 3;
                $e
            }
            AnyKalman::N4($k) => {
                const $n: usize = 4;
                $e
            }
            AnyKalman::N5($k) => {
                const $n: usize = 5;
                $e
            }
            AnyKalman::N6($k) => {
                const $n: usize = 6;
                $e
            }
            AnyKalman::N7($k) => {
                const $n: usize = 7;
                $e
            }
            AnyKalman::N8($k) => {
                const $n: usize = 8;
                $e
            }
        }
    };
}

/// `s` as an array of `N`, or [`Error::WrongLength`] naming `field`.
fn vector<T: Float, const N: usize>(field: &'static str, s: &[T]) -> Result<[T; N], Error> {
    s.try_into().map_err(|_| Error::WrongLength {
        field,
        len: s.len(),
        rho: N,
    })
}

/// `s` (row-major, `N²`) as an `N × N` matrix, or [`Error::WrongLength`] naming `field`.
fn matrix<T: Float, const N: usize>(field: &'static str, s: &[T]) -> Result<[[T; N]; N], Error> {
    if s.len() != N * N {
        return Err(Error::WrongLength {
            field,
            len: s.len(),
            rho: N * N,
        });
    }
    Ok(core::array::from_fn(|i| {
        core::array::from_fn(|j| s[i * N + j])
    }))
}

fn filter<T: Float, const N: usize>(x0: &[T], p0: &[T]) -> Result<Kalman<T, N>, Error> {
    Kalman::new(vector("x0", x0)?, matrix("p0", p0)?)
}

impl<T: Float> AnyKalman<T> {
    /// The filter of `n = x0.len()` states at `x̂₀` with covariance `P₀` (`n²`, row-major;
    /// finite, its variances `≥ 0`). [`Error::InvalidParameter`] (`"n"`) for `n` outside
    /// `1..=`[`MAX_KALMAN_STATES`].
    pub fn new(x0: &[T], p0: &[T]) -> Result<Self, Error> {
        Ok(match x0.len() {
            1 => Self::N1(filter(x0, p0)?),
            2 => Self::N2(filter(x0, p0)?),
            3 => Self::N3(filter(x0, p0)?),
            4 => Self::N4(filter(x0, p0)?),
            5 => Self::N5(filter(x0, p0)?),
            6 => Self::N6(filter(x0, p0)?),
            7 => Self::N7(filter(x0, p0)?),
            8 => Self::N8(filter(x0, p0)?),
            n => {
                return Err(Error::InvalidParameter {
                    field: "n",
                    expected: "1 to 8 states",
                    value: n as f64,
                })
            }
        })
    }

    /// The number of states `n`.
    pub fn n(&self) -> usize {
        each_size!(self, _k, N => N)
    }

    /// [`Kalman::try_predict`]: `x̂⁻ = x_pred`, `P⁻ = Φ P Φᵀ + Q` (`Φ`, `Q` row-major `n²`).
    pub fn predict(&mut self, x_pred: &[T], phi: &[T], q: &[T]) -> Result<(), Error> {
        each_size!(self, k, N => {
            let (x, phi, q) = (
                vector::<T, N>("x_pred", x_pred)?,
                matrix::<T, N>("phi", phi)?,
                matrix::<T, N>("q", q)?,
            );
            k.try_predict(x, &phi, &q)
        })
    }

    /// [`Kalman::update_channels`] with `m = residual.len() ≤` [`MAX_KALMAN_CHANNELS`]
    /// channels: `h` is `m × n` row-major (row `i` is `∂c_i/∂x`), `r` the `m` variances.
    pub fn update(&mut self, residual: &[T], h: &[T], r: &[T]) -> Result<(), Error> {
        let m = residual.len();
        if m > MAX_KALMAN_CHANNELS {
            return Err(Error::InvalidParameter {
                field: "m",
                expected: "at most 8 channels",
                value: m as f64,
            });
        }
        each_size!(self, k, N => {
            if h.len() != m * N {
                return Err(Error::WrongLength { field: "h", len: h.len(), rho: m * N });
            }
            let rows: [[T; N]; MAX_KALMAN_CHANNELS] = core::array::from_fn(|i| {
                core::array::from_fn(|j| h.get(i * N + j).copied().unwrap_or_else(T::zero))
            });
            k.update_channels(residual, &rows[..m], r)
        })
    }

    /// Writes `x̂` into `out` (`n` long).
    pub fn state(&self, out: &mut [T]) -> Result<(), Error> {
        each_size!(self, k, N => {
            if out.len() != N {
                return Err(Error::WrongLength { field: "x", len: out.len(), rho: N });
            }
            out.copy_from_slice(k.state());
            Ok(())
        })
    }

    /// Writes `P` into `out` (`n²`, row-major).
    pub fn covariance(&self, out: &mut [T]) -> Result<(), Error> {
        each_size!(self, k, N => {
            if out.len() != N * N {
                return Err(Error::WrongLength { field: "p", len: out.len(), rho: N * N });
            }
            for (i, row) in k.covariance().iter().enumerate() {
                out[i * N..(i + 1) * N].copy_from_slice(row);
            }
            Ok(())
        })
    }

    /// Restarts at `x̂₀`, `P₀` of the same `n`, checked as [`new`](Self::new) checks them;
    /// refused, keeping the filter, otherwise.
    pub fn reset(&mut self, x0: &[T], p0: &[T]) -> Result<(), Error> {
        each_size!(self, k, N => {
            *k = filter::<T, N>(x0, p0)?;
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every call is the fixed-size filter's, bit for bit (n = 3, two channels).
    #[test]
    fn is_the_fixed_size_filter() {
        let p0 = [[2.0f32, 0.3, 0.1], [0.3, 1.0, -0.2], [0.1, -0.2, 0.5]];
        let phi = [[1.0, 0.1, 0.0], [0.0, 1.0, 0.1], [0.0, 0.0, 0.9]];
        let q = [[1e-3, 0.0, 0.0], [0.0, 2e-3, 0.0], [0.0, 0.0, 3e-3]];
        let h = [[1.0, 0.5, 0.0], [0.0, -1.0, 2.0]];
        fn flat<const M: usize, const L: usize>(m: &[[f32; 3]; M]) -> [f32; L] {
            core::array::from_fn(|i| m[i / 3][i % 3])
        }
        let mut fixed = Kalman::new([0.1, 0.2, 0.3], p0).unwrap();
        let mut any = AnyKalman::new(&[0.1, 0.2, 0.3], &flat::<3, 9>(&p0)).unwrap();
        assert_eq!(any.n(), 3);
        fixed.predict([0.2, 0.3, 0.25], &phi, &q);
        any.predict(&[0.2, 0.3, 0.25], &flat::<3, 9>(&phi), &flat::<3, 9>(&q))
            .unwrap();
        fixed.update(&[0.4, -0.3], &h, &[0.2, 0.1]).unwrap();
        any.update(&[0.4, -0.3], &flat::<2, 6>(&h), &[0.2, 0.1])
            .unwrap();
        let (mut x, mut p) = ([0.0; 3], [0.0; 9]);
        any.state(&mut x).unwrap();
        any.covariance(&mut p).unwrap();
        assert_eq!(&x, fixed.state());
        assert_eq!(p, flat::<3, 9>(fixed.covariance()));
        // An asymmetric Φ: row-major, not transposed.
        assert!(p[1] != 0.0 && x[0] != 0.2);
    }

    #[test]
    fn refuses_sizes_and_keeps_the_filter() {
        assert!(matches!(
            AnyKalman::<f64>::new(&[0.0; 9], &[0.0; 81]),
            Err(Error::InvalidParameter { field: "n", .. })
        ));
        assert!(AnyKalman::<f64>::new(&[], &[]).is_err());
        assert!(matches!(
            AnyKalman::new(&[0.0; 2], &[1.0; 3]),
            Err(Error::WrongLength {
                field: "p0",
                len: 3,
                rho: 4
            })
        ));
        let mut kf = AnyKalman::new(&[0.0; 2], &[1.0, 0.0, 0.0, 1.0]).unwrap();
        let before = kf;
        assert!(matches!(
            kf.update(&[0.0], &[1.0], &[1.0]),
            Err(Error::WrongLength {
                field: "h",
                len: 1,
                rho: 2
            })
        ));
        assert!(kf.update(&[0.0; 9], &[0.0; 18], &[1.0; 9]).is_err());
        assert!(kf
            .predict(&[0.0; 2], &[1.0; 4], &[-1.0, 0.0, 0.0, 0.0])
            .is_err());
        assert!(kf.reset(&[f64::NAN, 0.0], &[1.0, 0.0, 0.0, 1.0]).is_err());
        assert!(kf.state(&mut [0.0; 3]).is_err());
        assert_eq!(kf, before);
    }
}
