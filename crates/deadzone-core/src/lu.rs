//! The LU factorization with partial pivoting of a small square matrix on fixed arrays, for
//! the decoupling matrix `A(x)` of a square plant (docs/mimo.md): `w = A(x)⁻¹ (r − b(x))`.
//!
//! Written by hand rather than taken from `nalgebra`: nalgebra builds without `std` (with
//! `default-features = false, features = ["libm"]`), but its `lu()` needs the scalar to be a
//! `RealField`, not the core's [`num_traits::Float`]; for a size `M` that is a const generic,
//! `LU::solve` needs the bounds `Const<M>: ToTypenum + DimMin<…>`, which every signature of
//! the controller would have to carry; it refuses only an exactly zero pivot (no threshold);
//! and it brings six crates into the firmware build. Doolittle's elimination for `M ≤ 4` is
//! the forty lines below.

use num_traits::Float;

use crate::Error;

/// `P A = L U` of an `M × M` matrix: `L` unit lower triangular (below the diagonal of `lu`),
/// `U` upper triangular (on and above it), `P` the row permutation `perm` (row `k` of `P A`
/// is row `perm[k]` of `A`).
///
/// ```
/// use deadzone_core::lu::Lu;
/// let lu = Lu::factor(&[[0.0, 2.0], [1.0, 1.0]], 1e-12).unwrap();
/// assert_eq!(lu.solve(&[2.0, 3.0]), [2.0, 1.0]); // x₁ + x₂ = 3, 2 x₂ = 2
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lu<T, const M: usize> {
    lu: [[T; M]; M],
    perm: [usize; M],
}

impl<T: Float, const M: usize> Lu<T, M> {
    /// Factors `a` with partial pivoting (the largest `|entry|` of each column below the
    /// diagonal becomes the pivot). Fails with [`Error::SingularDecoupling`] at the first
    /// column whose pivot is below `pivot_min` in magnitude, or not finite (a NaN in `a`).
    /// For `M = 1` this is the single-input test `|α| < α_min`.
    #[inline]
    pub fn factor(a: &[[T; M]; M], pivot_min: T) -> Result<Self, Error> {
        let mut lu = *a;
        let mut perm = [0usize; M];
        for (k, p) in perm.iter_mut().enumerate() {
            *p = k;
        }
        for k in 0..M {
            let mut p = k;
            for i in k + 1..M {
                if lu[i][k].abs() > lu[p][k].abs() {
                    p = i;
                }
            }
            let pivot = lu[p][k];
            // A NaN pivot is not finite, so it is refused too.
            if pivot.abs() < pivot_min || !pivot.is_finite() {
                return Err(Error::SingularDecoupling {
                    column: k,
                    pivot: crate::to_f64(pivot),
                    pivot_min: crate::to_f64(pivot_min),
                });
            }
            lu.swap(k, p);
            perm.swap(k, p);
            for i in k + 1..M {
                let l = lu[i][k] / lu[k][k];
                lu[i][k] = l;
                for j in k + 1..M {
                    lu[i][j] = lu[i][j] - l * lu[k][j];
                }
            }
        }
        Ok(Self { lu, perm })
    }

    /// `x = A⁻¹ c`: forward substitution `L y = P c`, then back substitution `U x = y`,
    /// `x_i = (y_i − Σ_{k>i} U_ik x_k) / U_ii` (for `M = 1`, `x = c / a`).
    #[inline]
    pub fn solve(&self, c: &[T; M]) -> [T; M] {
        let mut x = [T::zero(); M];
        for i in 0..M {
            let mut y = c[self.perm[i]];
            for k in 0..i {
                y = y - self.lu[i][k] * x[k];
            }
            x[i] = y;
        }
        for i in (0..M).rev() {
            let mut y = x[i];
            for k in i + 1..M {
                y = y - self.lu[i][k] * x[k];
            }
            x[i] = y / self.lu[i][i];
        }
        x
    }

    /// `det A`, the product of the pivots with the sign of the permutation.
    pub fn det(&self) -> T {
        let mut d = T::one();
        let mut perm = self.perm;
        for i in 0..M {
            d = d * self.lu[i][i];
            while perm[i] != i {
                let j = perm[i];
                perm.swap(i, j);
                d = -d;
            }
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4 × 4 matrix (det 24, by exact elimination in rationals) solved for every unit
    /// vector, a 2 × 2 against its closed-form inverse, and a permutation whose first pivot
    /// must come from the last row.
    #[test]
    fn solves_against_a_known_inverse() {
        let a = [
            [2.0, 3.0, 1.0, 5.0],
            [6.0, 13.0, 5.0, 19.0],
            [2.0, 19.0, 10.0, 23.0],
            [4.0, 10.0, 11.0, 31.0],
        ];
        let lu = Lu::factor(&a, 1e-12).unwrap();
        // The columns of A⁻¹ solve A x = e_k; A·x must give e_k back.
        for k in 0..4 {
            let mut e = [0.0; 4];
            e[k] = 1.0;
            let x = lu.solve(&e);
            for i in 0..4 {
                let ax: f64 = (0..4).map(|j| a[i][j] * x[j]).sum();
                assert!((ax - e[i]).abs() < 1e-12, "{k} {i} {ax}");
            }
        }
        assert!((lu.det() - 24.0).abs() < 1e-12, "{}", lu.det());
        // [[1, 2], [3, 4]]⁻¹ = [[−2, 1], [1.5, −0.5]].
        let lu = Lu::factor(&[[1.0, 2.0], [3.0, 4.0]], 1e-12).unwrap();
        let x = lu.solve(&[1.0, 0.0]);
        assert!((x[0] + 2.0).abs() < 1e-15 && (x[1] - 1.5).abs() < 1e-15);
        let x = lu.solve(&[0.0, 1.0]);
        assert!((x[0] - 1.0).abs() < 1e-15 && (x[1] + 0.5).abs() < 1e-15);
        assert!((lu.det() + 2.0).abs() < 1e-15);
        let lu = Lu::factor(&[[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]], 0.5).unwrap();
        assert_eq!(lu.solve(&[1.0, 2.0, 3.0]), [3.0, 2.0, 1.0]);
        assert_eq!(lu.det(), -1.0);
    }

    /// A singular matrix (rank 1), a tiny pivot and a NaN are refused with the column.
    #[test]
    fn singular_is_an_error() {
        let e = Lu::factor(&[[1.0, 2.0], [2.0, 4.0]], 1e-12).unwrap_err();
        assert!(
            matches!(e, Error::SingularDecoupling { column: 1, .. }),
            "{e:?}"
        );
        let e = Lu::factor(&[[1e-20f64]], 1e-12).unwrap_err();
        assert!(matches!(e, Error::SingularDecoupling { column: 0, .. }));
        assert!(Lu::factor(&[[f64::NAN, 0.0], [0.0, 1.0]], 1e-12).is_err());
        assert!(Lu::factor(&[[1.0f32, 0.0], [0.0, 1.0]], 1e-6).is_ok());
    }
}
