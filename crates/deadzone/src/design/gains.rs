//! The adaptation gains of the canonical scenario (docs/scenario.md, "Design recipe").

/// `γ = λ p / α²` [1/(N·m)² per s · …]: with `Γ = γI`, the quasi-static rate of the
/// parameter loop is `λ` \[1/s\] for poles at `−p` and input gain `α`.
///
/// ```
/// let g = deadzone::design::adaptation_gain(1.0, 5.0, 10.0 / 0.3);
/// assert!((g - 0.0045).abs() < 1e-15);
/// ```
pub fn adaptation_gain(lambda: f64, p: f64, alpha: f64) -> f64 {
    lambda * p / (alpha * alpha)
}

/// `k_e = κ α F₀ / (p d_nom)`: the e-modification gain for a nominal width `d_nom` \[N·m\]
/// (it equals the paper's `k` times `α ‖Pb‖`).
///
/// ```
/// let k = deadzone::design::emod_gain(0.01, 10.0 / 0.3, 625.0, 5.0, 0.2);
/// assert!((k - 208.333_333_333_333_3).abs() < 1e-9);
/// ```
pub fn emod_gain(kappa: f64, alpha: f64, f0: f64, p: f64, d_nom: f64) -> f64 {
    kappa * alpha * f0 / (p * d_nom)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/scenario.md's printed values, to the last digit.
    #[test]
    fn scenario_values() {
        let alpha_flex = 10.0 / (1.5 * 0.2);
        let alpha_damp = 0.07 / (1.5 * 0.2);
        assert_eq!(adaptation_gain(1.0, 5.0, alpha_flex), 0.004500000000000001);
        assert_eq!(adaptation_gain(1.0, 5.0, alpha_damp), 91.83673469387757);
        assert_eq!(
            emod_gain(0.01, alpha_flex, 625.0, 5.0, 0.2),
            208.33333333333331
        );
        assert_eq!(
            emod_gain(0.01, alpha_damp, 125.0, 5.0, 0.2),
            0.29166666666666663
        );
    }
}
