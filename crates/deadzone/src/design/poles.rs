//! Pole placement for the Brunovsky chain: `F` from the desired closed-loop poles.

use nalgebra::Complex;

use super::DesignError;

/// Ascending coefficients of `(s + p)^n` (length `n + 1`, last coefficient 1).
///
/// ```
/// assert_eq!(deadzone::design::repeated_root(5.0, 3), vec![125.0, 75.0, 15.0, 1.0]);
/// ```
pub fn repeated_root(p: f64, n: usize) -> Vec<f64> {
    let mut c = vec![1.0];
    for _ in 0..n {
        // multiply by (s + p)
        let mut next = vec![0.0; c.len() + 1];
        for (i, ci) in c.iter().enumerate() {
            next[i] += p * ci;
            next[i + 1] += ci;
        }
        c = next;
    }
    c
}

/// The gains `F` placing the poles of `A − bF` (Brunovsky chain) at `poles`: the ascending
/// coefficients of `Π (s − λᵢ)` without the monic term. Complex poles must come in
/// conjugate pairs; every pole must lie in the open left half-plane.
///
/// ```
/// use nalgebra::Complex;
/// let f = deadzone::design::place(&[Complex::new(-1.0, 2.0), Complex::new(-1.0, -2.0)]).unwrap();
/// assert_eq!(f, vec![5.0, 2.0]); // s² + 2s + 5
/// ```
pub fn place(poles: &[Complex<f64>]) -> Result<Vec<f64>, DesignError> {
    if poles.is_empty() {
        return Err(DesignError::Invalid {
            field: "poles",
            reason: "at least one pole is needed".into(),
        });
    }
    for (i, p) in poles.iter().enumerate() {
        if !(p.re.is_finite() && p.im.is_finite()) || p.re >= 0.0 {
            return Err(DesignError::Invalid {
                field: "poles",
                reason: format!("pole {i} = {p} is not finite and in the open left half-plane"),
            });
        }
    }
    let mut c = vec![Complex::new(1.0, 0.0)];
    for p in poles {
        let mut next = vec![Complex::new(0.0, 0.0); c.len() + 1];
        for (i, ci) in c.iter().enumerate() {
            next[i] -= p * ci;
            next[i + 1] += ci;
        }
        c = next;
    }
    let scale = c.iter().map(|z| z.norm()).fold(1.0, f64::max);
    if c.iter().any(|z| z.im.abs() > 1e-9 * scale) {
        return Err(DesignError::Invalid {
            field: "poles",
            reason: "complex poles must come in conjugate pairs".into(),
        });
    }
    Ok(c[..poles.len()].iter().map(|z| z.re).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::closed_loop;

    #[test]
    fn scenario_gains() {
        assert_eq!(repeated_root(5.0, 4), vec![625.0, 500.0, 150.0, 20.0, 1.0]);
        assert_eq!(repeated_root(3.0, 4)[..4], [81.0, 108.0, 54.0, 12.0]);
        assert_eq!(repeated_root(2.0, 0), vec![1.0]);
    }

    /// The eigenvalues of A − bF are the requested poles.
    #[test]
    fn places_the_poles() {
        let poles = [
            Complex::new(-1.0, 0.0),
            Complex::new(-2.0, 3.0),
            Complex::new(-2.0, -3.0),
            Complex::new(-7.0, 0.0),
        ];
        let f = place(&poles).unwrap();
        let ev = closed_loop(&f).complex_eigenvalues();
        for p in poles {
            assert!(ev.iter().any(|e| (e - p).norm() < 1e-8), "{p} not in {ev}");
        }
    }

    #[test]
    fn rejects_bad_poles() {
        assert!(place(&[Complex::new(1.0, 0.0)]).is_err());
        assert!(place(&[Complex::new(-1.0, 1.0)]).is_err());
        assert!(place(&[]).is_err());
    }
}
