//! Linear design of the tracking loop for a chain of `ρ` integrators: pole placement of `F`,
//! the Lyapunov matrix `P` (by the σ-design of docs/scenario.md or from a chosen `Q`), and the
//! adaptation gains `Γ`, `k_e`.

pub mod gains;
pub mod lyapunov;
pub mod poles;

pub use gains::{
    adaptation_gain, break_free_rate, default_rate, emod_gain, observer_bandwidth, rate_cap,
};
pub use lyapunov::solve_lyapunov;
pub use poles::{place, repeated_root};

use nalgebra::DMatrix;

/// Errors of the linear design.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// A design input is out of range.
    #[error("{field}: {reason}")]
    Invalid {
        /// The input's name.
        field: &'static str,
        /// Why it is rejected.
        reason: String,
    },
    /// The Lyapunov equation has no unique solution (`A` has eigenvalues `λᵢ + λⱼ = 0`).
    #[error("the Lyapunov equation is singular (A has eigenvalues summing to zero)")]
    SingularLyapunov,
    /// The design produced a `Q` that is not positive definite.
    #[error(
        "Q = -(P Ac + Acᵀ P)/2 is not positive definite: the design gives no Lyapunov function"
    )]
    NotPositiveDefinite,
    /// A design of one relative degree was asked for as another (see [`LinearDesign::fixed`]).
    #[error("the design has relative degree {rho} (F has {rho} gains), asked for as one of relative degree {expected}")]
    Dimension {
        /// The relative degree asked for.
        expected: usize,
        /// The design's.
        rho: usize,
    },
}

/// The Brunovsky chain of relative degree `ρ`: `A` shifts (`(A z)ᵢ = zᵢ₊₁`), `b = e_ρ`.
pub fn brunovsky(rho: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let a = DMatrix::from_fn(rho, rho, |i, j| if j == i + 1 { 1.0 } else { 0.0 });
    let b = DMatrix::from_fn(rho, 1, |i, _| if i + 1 == rho { 1.0 } else { 0.0 });
    (a, b)
}

/// The closed-loop matrix `A_c = A − bF` (a companion matrix with last row `−F`).
pub fn closed_loop(f: &[f64]) -> DMatrix<f64> {
    let rho = f.len();
    let (a, b) = brunovsky(rho);
    a - b * DMatrix::from_row_slice(1, rho, f)
}

/// Whether every eigenvalue of `A − bF` lies in the open left half-plane.
pub fn is_hurwitz(f: &[f64]) -> bool {
    !f.is_empty()
        && f.iter().all(|v| v.is_finite())
        && closed_loop(f)
            .complex_eigenvalues()
            .iter()
            .all(|z| z.re < 0.0)
}

/// A complete linear design: gains, Lyapunov matrix and its `Q`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearDesign {
    /// Tracking gains `F` (ascending coefficients of the closed-loop polynomial, monic term
    /// dropped).
    pub f: Vec<f64>,
    /// `P = Pᵀ > 0` with `P A_c + A_cᵀ P = −2Q`.
    pub p: DMatrix<f64>,
    /// `Q = −(P A_c + A_cᵀ P)/2`.
    pub q: DMatrix<f64>,
    /// `Pb`, the last column of `P`: the weights of `σ = z̃ᵀPb`.
    pub pb: Vec<f64>,
}

impl LinearDesign {
    /// The design from `F` and a given `P`, checking that `Q` is positive definite.
    pub fn from_p(f: Vec<f64>, p: DMatrix<f64>) -> Result<Self, DesignError> {
        let ac = closed_loop(&f);
        let q = -(&p * &ac + ac.transpose() * &p) / 2.0;
        let q = (&q + q.transpose()) / 2.0;
        if q.clone().cholesky().is_none() || p.clone().cholesky().is_none() {
            return Err(DesignError::NotPositiveDefinite);
        }
        let pb = p.column(p.ncols() - 1).iter().copied().collect();
        Ok(Self { f, p, q, pb })
    }

    /// The relative degree `ρ`.
    pub fn rho(&self) -> usize {
        self.f.len()
    }

    /// The design as fixed-size arrays of relative degree `R` (what the controller and the
    /// simulator take), or [`DesignError::Dimension`] when `R ≠ ρ`.
    ///
    /// ```
    /// let d = deadzone::design::sigma_design(5.0, 3).unwrap();
    /// let fixed = d.fixed::<3>().unwrap();
    /// assert_eq!(fixed.f, [125.0, 75.0, 15.0]);
    /// assert_eq!(fixed.pb, [25.0, 10.0, 1.0]);
    /// assert!(d.fixed::<4>().is_err());
    /// ```
    pub fn fixed<const R: usize>(&self) -> Result<FixedDesign<R>, DesignError> {
        let rho = self.rho();
        // `from_p` and the routes keep F, Pb, P and Q of one size; a hand-made design may not.
        if rho != R || self.pb.len() != R || self.p.shape() != (R, R) || self.q.shape() != (R, R) {
            return Err(DesignError::Dimension { expected: R, rho });
        }
        let square =
            |m: &DMatrix<f64>| core::array::from_fn(|i| core::array::from_fn(|j| m[(i, j)]));
        Ok(FixedDesign {
            f: core::array::from_fn(|i| self.f[i]),
            pb: core::array::from_fn(|i| self.pb[i]),
            p: square(&self.p),
            q: square(&self.q),
        })
    }

    /// The tracking gains `F` as an array of `R`, or [`DesignError::Dimension`] when `R ≠ ρ`.
    pub fn gains<const R: usize>(&self) -> Result<[f64; R], DesignError> {
        Ok(self.fixed::<R>()?.f)
    }
}

/// A [`LinearDesign`] of relative degree `R`, in fixed-size arrays (from
/// [`LinearDesign::fixed`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedDesign<const R: usize> {
    /// Tracking gains `F`.
    pub f: [f64; R],
    /// `Pb`, the last column of `P`.
    pub pb: [f64; R],
    /// `P` (row-major).
    pub p: [[f64; R]; R],
    /// `Q` (row-major).
    pub q: [[f64; R]; R],
}

/// The σ-design of docs/scenario.md, for `F` from `(s + p)^ρ`:
///
/// ```text
/// C = ascending coefficients of (s + p)^(ρ−1)
/// P = CᵀC + μ blockdiag(P_η, 0),   P_η A_η + A_ηᵀ P_η = −2I,   A_η = companion of (s + p)^(ρ−1)
/// μ = 2p / ‖P_η b_η‖²
/// ```
///
/// so that `Pb = C` and `σ = z̃ᵀPb = (d/dt + p)^(ρ−1) z̃₁`, a filtered position error.
///
/// ```
/// let d = deadzone::design::sigma_design(5.0, 4).unwrap();
/// assert_eq!(d.f, vec![625.0, 500.0, 150.0, 20.0]);
/// assert_eq!(d.pb, vec![125.0, 75.0, 15.0, 1.0]);
/// ```
pub fn sigma_design(p: f64, rho: usize) -> Result<LinearDesign, DesignError> {
    if !(p.is_finite() && p > 0.0) {
        return Err(DesignError::Invalid {
            field: "p",
            reason: format!("the pole location must be finite and > 0, got {p}"),
        });
    }
    if rho == 0 {
        return Err(DesignError::Invalid {
            field: "rho",
            reason: "the relative degree must be at least 1".into(),
        });
    }
    let full = repeated_root(p, rho);
    let f = full[..rho].to_vec();
    let c = repeated_root(p, rho - 1);
    let c_row = DMatrix::from_row_slice(1, rho, &c);
    let mut pm = c_row.transpose() * &c_row;
    if rho > 1 {
        let a_eta = closed_loop(&c[..rho - 1]);
        let p_eta = solve_lyapunov(&a_eta, &(DMatrix::identity(rho - 1, rho - 1) * 2.0))?;
        let last = p_eta.column(rho - 2);
        let mu = 2.0 * p / last.norm_squared();
        let mut block = pm.view_mut((0, 0), (rho - 1, rho - 1));
        block += p_eta * mu;
    }
    LinearDesign::from_p(f, pm)
}

/// The paper's route: `F` given, `P` from `P A_c + A_cᵀ P = −2Q` for a chosen `Q = Qᵀ > 0`.
pub fn lyapunov_design(f: Vec<f64>, q: &DMatrix<f64>) -> Result<LinearDesign, DesignError> {
    let rho = f.len();
    if q.nrows() != rho || q.ncols() != rho {
        return Err(DesignError::Invalid {
            field: "Q",
            reason: format!("must be {rho}x{rho}, got {}x{}", q.nrows(), q.ncols()),
        });
    }
    let ac = closed_loop(&f);
    let p = solve_lyapunov(&ac, &(q * 2.0))?;
    LinearDesign::from_p(f, p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenario_values() {
        let d = sigma_design(5.0, 4).unwrap();
        assert_eq!(d.pb, vec![125.0, 75.0, 15.0, 1.0]);
        let d = sigma_design(5.0, 3).unwrap();
        assert_eq!(d.f, vec![125.0, 75.0, 15.0]);
        assert_eq!(d.pb, vec![25.0, 10.0, 1.0]);
    }

    /// For every ρ ≤ 6: Pb = C, P > 0, Q > 0 and the Lyapunov identity holds.
    #[test]
    fn sigma_design_is_a_lyapunov_design() {
        for rho in 1..=6 {
            for p in [0.5, 3.0, 5.0, 20.0] {
                let d = sigma_design(p, rho).unwrap();
                let c = repeated_root(p, rho - 1);
                for (a, b) in d.pb.iter().zip(&c) {
                    assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "rho {rho} p {p}");
                }
                let ac = closed_loop(&d.f);
                let res = &d.p * &ac + ac.transpose() * &d.p + &d.q * 2.0;
                assert!(
                    res.norm() <= 1e-9 * d.p.norm(),
                    "rho {rho} p {p}: {}",
                    res.norm()
                );
                assert!(d.q.clone().cholesky().is_some());
            }
        }
    }

    /// The route with Q = I reproduces the same P as solving the Lyapunov equation.
    #[test]
    fn lyapunov_route() {
        let f = repeated_root(3.0, 4)[..4].to_vec();
        let d = lyapunov_design(f.clone(), &DMatrix::identity(4, 4)).unwrap();
        assert!((&d.q - DMatrix::<f64>::identity(4, 4)).norm() < 1e-9);
        // An unstable F has no positive definite P.
        assert!(lyapunov_design(vec![-1.0, 2.0], &DMatrix::identity(2, 2)).is_err());
    }

    #[test]
    fn hurwitz_test() {
        assert!(is_hurwitz(&[625.0, 500.0, 150.0, 20.0]));
        assert!(!is_hurwitz(&[-1.0, 2.0]));
        assert!(!is_hurwitz(&[1.0, 0.0])); // s² + 1: on the imaginary axis
    }

    #[test]
    fn bad_inputs() {
        assert!(sigma_design(-1.0, 3).is_err());
        assert!(sigma_design(f64::NAN, 3).is_err());
        assert!(sigma_design(1.0, 0).is_err());
        assert!(lyapunov_design(vec![1.0, 2.0], &DMatrix::identity(3, 3)).is_err());
    }

    /// The arrays hold the design's values; another relative degree, or a hand-made design
    /// whose parts disagree in size, is a dimension error rather than a panic.
    #[test]
    fn fixed_size_design() {
        let d = sigma_design(5.0, 4).unwrap();
        let fixed = d.fixed::<4>().unwrap();
        assert_eq!(fixed.f.to_vec(), d.f);
        assert_eq!(fixed.pb.to_vec(), d.pb);
        assert_eq!(fixed.p[1][2], d.p[(1, 2)]);
        assert_eq!(fixed.q[3][0], d.q[(3, 0)]);
        assert_eq!(d.gains::<4>().unwrap(), fixed.f);
        assert_eq!(
            d.gains::<3>(),
            Err(DesignError::Dimension {
                expected: 3,
                rho: 4
            })
        );
        let mut odd = d.clone();
        odd.pb.pop();
        assert!(matches!(
            odd.fixed::<4>(),
            Err(DesignError::Dimension { .. })
        ));
        let msg = d.fixed::<2>().unwrap_err().to_string();
        assert!(
            msg.contains("relative degree 4") && msg.contains("relative degree 2"),
            "{msg}"
        );
    }
}
