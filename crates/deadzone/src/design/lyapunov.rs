//! The continuous Lyapunov equation `AᵀP + PA = −Q`.
//!
//! Written by hand: nalgebra has no Lyapunov or Sylvester solver. The Kronecker form
//! `(I ⊗ Aᵀ + Aᵀ ⊗ I) vec P = −vec Q` is solved by LU; for the `n ≤ 8` of this library that
//! is a 64×64 system, far below the cost where Bartels–Stewart would pay.

use nalgebra::DMatrix;

use super::DesignError;

/// Solves `AᵀP + PA = −Q` for `P` (symmetric when `Q` is). The solution is unique when no two
/// eigenvalues of `A` sum to zero; it is positive definite when `A` is Hurwitz and `Q > 0`.
///
/// ```
/// use nalgebra::DMatrix;
/// let a = DMatrix::from_row_slice(1, 1, &[-2.0]);
/// let p = deadzone::design::solve_lyapunov(&a, &DMatrix::identity(1, 1)).unwrap();
/// assert!((p[(0, 0)] - 0.25).abs() < 1e-15);
/// ```
pub fn solve_lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, DesignError> {
    let n = a.nrows();
    if a.ncols() != n || q.nrows() != n || q.ncols() != n {
        return Err(DesignError::Invalid {
            field: "A, Q",
            reason: format!(
                "must be square and of one size, got {}x{} and {}x{}",
                a.nrows(),
                a.ncols(),
                q.nrows(),
                q.ncols()
            ),
        });
    }
    let at = a.transpose();
    let eye = DMatrix::<f64>::identity(n, n);
    let k = eye.kronecker(&at) + at.kronecker(&eye);
    let rhs = -DMatrix::from_column_slice(n * n, 1, q.as_slice());
    let lu = k.lu();
    let scale = a.norm().max(1.0);
    let d = lu.u().diagonal();
    if d.iter().any(|u| u.abs() <= 1e-13 * scale) {
        return Err(DesignError::SingularLyapunov);
    }
    let x = lu.solve(&rhs).ok_or(DesignError::SingularLyapunov)?;
    let p = DMatrix::from_column_slice(n, n, x.as_slice());
    Ok((&p + p.transpose()) / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn residual_is_tiny() {
        let a = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.0, -0.5, -3.0, 1.0, 0.2, 0.0, -4.0]);
        let q = DMatrix::from_row_slice(3, 3, &[2.0, 0.3, 0.0, 0.3, 1.0, 0.1, 0.0, 0.1, 3.0]);
        let p = solve_lyapunov(&a, &q).unwrap();
        let res = a.transpose() * &p + &p * &a + &q;
        assert!(res.norm() < 1e-13, "{}", res.norm());
        assert!(p.cholesky().is_some());
    }

    /// A known value: A = [\[0, 1\], \[−2, −3\]], Q = I gives P = [\[1.25, 0.25\], \[0.25, 0.25\]].
    #[test]
    fn known_solution() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -3.0]);
        let p = solve_lyapunov(&a, &DMatrix::identity(2, 2)).unwrap();
        let expected = DMatrix::from_row_slice(2, 2, &[1.25, 0.25, 0.25, 0.25]);
        assert!((p - expected).norm() < 1e-14);
    }

    #[test]
    fn singular_and_malformed() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]); // ±i
        assert_eq!(
            solve_lyapunov(&a, &DMatrix::identity(2, 2)),
            Err(DesignError::SingularLyapunov)
        );
        assert!(solve_lyapunov(&a, &DMatrix::identity(3, 3)).is_err());
    }
}
