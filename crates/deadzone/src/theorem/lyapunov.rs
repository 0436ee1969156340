//! The Lyapunov side of a design for Theorem 1: `Q = −(P A_c + A_cᵀ P)/2` (the Lyapunov
//! equation of the proof of Theorem 1, `P A_c + A_cᵀ P = −2Q`), its smallest eigenvalue
//! `Q_min`, the extreme eigenvalues of `P` and `‖Pb‖`.

use nalgebra::DMatrix;

use super::TheoremError;
use crate::design::closed_loop;

/// What Theorem 1 uses of a design `(F, P)`.
#[derive(Debug, Clone, PartialEq)]
pub struct LyapunovData {
    /// `Q = −(P A_c + A_cᵀ P)/2`, symmetrized, `A_c = A − bF` (row-major).
    pub q: Vec<Vec<f64>>,
    /// `Q_min = λ_min(Q)` (for `Q = Qᵀ > 0` its smallest singular value, as eq. (35) says).
    pub q_min: f64,
    /// `λ_min(P)`.
    pub p_min: f64,
    /// `λ_max(P)`.
    pub p_max: f64,
    /// `‖Pb‖`, `b = e_ρ` (the last column of `P`), Euclidean.
    pub pb_norm: f64,
}

impl LyapunovData {
    /// The data of the gains `f` (`ρ` of them) and the matrix `p` (`ρ` rows of `ρ`).
    ///
    /// Fails with [`TheoremError::Shape`] on a wrong size, [`TheoremError::Invalid`] on a
    /// non-finite entry or a `P` that is not positive definite, and
    /// [`TheoremError::NotPositiveDefinite`] when `Q` is not.
    pub fn of(f: &[f64], p: &[Vec<f64>]) -> Result<Self, TheoremError> {
        let rho = f.len();
        if rho == 0 || p.len() != rho {
            return Err(TheoremError::Shape {
                field: "P",
                expected: rho,
                rows: p.len(),
            });
        }
        if let Some(row) = p.iter().find(|r| r.len() != rho) {
            return Err(TheoremError::Shape {
                field: "P",
                expected: rho,
                rows: row.len(),
            });
        }
        for &v in f.iter().chain(p.iter().flatten()) {
            if !v.is_finite() {
                return Err(TheoremError::Invalid {
                    field: "F, P",
                    expected: "finite",
                    value: v,
                });
            }
        }
        let pm = DMatrix::from_fn(rho, rho, |i, j| 0.5 * (p[i][j] + p[j][i]));
        let ac = closed_loop(f);
        let q = -(&pm * &ac + ac.transpose() * &pm) / 2.0;
        let q = (&q + q.transpose()) / 2.0;
        let (q_min, _) = extremes(&q);
        let (p_min, p_max) = extremes(&pm);
        if p_min.is_nan() || p_min <= 0.0 {
            return Err(TheoremError::Invalid {
                field: "P",
                expected: "positive definite (smallest eigenvalue > 0)",
                value: p_min,
            });
        }
        if q_min.is_nan() || q_min <= 0.0 {
            return Err(TheoremError::NotPositiveDefinite { q_min });
        }
        Ok(Self {
            q: (0..rho)
                .map(|i| (0..rho).map(|j| q[(i, j)]).collect())
                .collect(),
            q_min,
            p_min,
            p_max,
            pb_norm: pm.column(rho - 1).norm(),
        })
    }
}

/// The smallest and largest eigenvalue of the symmetric `m`.
fn extremes(m: &DMatrix<f64>) -> (f64, f64) {
    let ev = m.clone().symmetric_eigen().eigenvalues;
    let lo = ev.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = ev.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::{lyapunov_design, sigma_design};

    /// One state: `A_c = −f`, `Q = p f`, `‖Pb‖ = p`.
    #[test]
    fn one_state_by_hand() {
        let d = LyapunovData::of(&[4.0], &[vec![3.0]]).unwrap();
        assert_eq!(d.q, vec![vec![12.0]]);
        assert_eq!(
            (d.q_min, d.p_min, d.p_max, d.pb_norm),
            (12.0, 3.0, 3.0, 3.0)
        );
    }

    /// Two states, `F = [2, 3]` (poles −1, −2), `Q = I`: by hand
    /// `P = [[5/2, 1/2], [1/2, 1/2]]`, so `Pb = [1/2, 1/2]` and `‖Pb‖ = 1/√2`.
    #[test]
    fn two_states_by_hand() {
        let p = vec![vec![2.5, 0.5], vec![0.5, 0.5]];
        let d = LyapunovData::of(&[2.0, 3.0], &p).unwrap();
        for (i, row) in d.q.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((v - want).abs() < 1e-14, "Q[{i}][{j}] = {v}");
            }
        }
        assert!((d.q_min - 1.0).abs() < 1e-14);
        assert!((d.pb_norm - 0.5f64.sqrt()).abs() < 1e-15);
        // A sign error in Q (P A_c + A_cᵀ P instead of its negative) is refused.
        let neg: Vec<Vec<f64>> = p.iter().map(|r| r.iter().map(|v| -v).collect()).collect();
        assert!(LyapunovData::of(&[2.0, 3.0], &neg).is_err());
    }

    /// For Hurwitz `A_c`, `P` from the Lyapunov equation with `Q = q I` gives back `Q`,
    /// positive definite; so does the σ-design of docs/scenario.md.
    #[test]
    fn q_is_positive_definite_for_hurwitz_gains() {
        for f in [
            vec![6.0, 11.0, 6.0],
            vec![625.0, 500.0, 150.0, 20.0],
            vec![1.0, 0.5],
        ] {
            let q = DMatrix::identity(f.len(), f.len()) * 2.0;
            let design = lyapunov_design(f.clone(), &q).unwrap();
            let p: Vec<Vec<f64>> = (0..f.len())
                .map(|i| (0..f.len()).map(|j| design.p[(i, j)]).collect())
                .collect();
            let d = LyapunovData::of(&f, &p).unwrap();
            assert!((d.q_min - 2.0).abs() < 1e-8 * d.p_max, "{f:?}: {}", d.q_min);
        }
        for rho in 1..=5 {
            let s = sigma_design(5.0, rho).unwrap();
            let p: Vec<Vec<f64>> = (0..rho)
                .map(|i| (0..rho).map(|j| s.p[(i, j)]).collect())
                .collect();
            assert!(LyapunovData::of(&s.f, &p).unwrap().q_min > 0.0);
        }
    }

    #[test]
    fn wrong_shapes_are_named() {
        let e = LyapunovData::of(&[1.0, 2.0], &[vec![1.0]]).unwrap_err();
        assert!(matches!(e, TheoremError::Shape { field: "P", .. }), "{e}");
    }
}
