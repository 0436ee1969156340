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

/// `λ_b = π |α| d_nom / (F₀ |a| T)` [1/s]: the adaptation rate at which a width `d_nom`
/// is learned within one half period of the reference while the plant is stuck in the
/// deadband (docs/tuning.md §1).
///
/// Stuck, the plant does not move, so `z̃ ≈ −z_m` and `σ = z̃ᵀPb ≈ −p^{ρ−1} a sin(ωt)` for a
/// reference slow against `p`. The tuning law (34) then gives `ḋ̂ = −αγ X σ`, which with
/// `γ = λp/α²` is `λ F₀ a sin(ωt) / α`; over the half period in which `X` selects the width
/// it integrates to `λ F₀ a T / (π α)`. Setting that equal to `d_nom` gives `λ_b`.
///
/// ```
/// // A joint with α = 5.6e3 V⁻¹ rad/s³, p = 5 (F₀ = 125), a = 1 rad, T = 6 s, d_nom = 0.5 V:
/// let l = deadzone::design::break_free_rate(5.6e3, 0.5, 125.0, 1.0, 6.0);
/// assert!((l - 11.728).abs() < 1e-3);
/// ```
pub fn break_free_rate(alpha: f64, d_nom: f64, f0: f64, a: f64, period: f64) -> f64 {
    core::f64::consts::PI * alpha.abs() * d_nom / (f0 * a.abs() * period)
}

/// The default adaptation rate `λ = clamp(λ_b, 1, max(1, 2p, …))` [1/s] (docs/tuning.md §2),
/// with `λ_b` of [`break_free_rate`]: the recipe's `λ = 1` (docs/scenario.md) wherever that
/// breaks the widths free in time, raised to `λ_b` where it does not, and never above
/// `λ_max = max(1, min(2p, 0.1/T_s))`: faster than `2p` the loop of `d̂` and `σ`
/// (`s² + ps + λp`) has a damping `ζ = ½√(p/λ)` below 0.35, and `λ T_s` above 0.1 makes the
/// forward-Euler step of the tuning law a poor image of it.
///
/// ```
/// use deadzone::design::default_rate;
/// // The paper's arm (flex): λ_b ≈ 2e-3, so the recipe's 1.
/// assert_eq!(default_rate(10.0 / 0.3, 0.2, 625.0, 1.0, 18.0, 5.0, 1e-3), 1.0);
/// // The joint above: λ_b ≈ 11.7 is capped at 2p = 10.
/// assert_eq!(default_rate(5.6e3, 0.5, 125.0, 1.0, 6.0, 5.0, 1e-4), 10.0);
/// ```
pub fn default_rate(alpha: f64, d_nom: f64, f0: f64, a: f64, period: f64, p: f64, ts: f64) -> f64 {
    let cap = rate_cap(p, ts);
    let lambda_b = break_free_rate(alpha, d_nom, f0, a, period);
    // NaN (a = 0 and α = 0 cannot both happen: α(x₀) is checked first) or ∞ (a = 0): the cap.
    if lambda_b.is_nan() {
        cap
    } else {
        lambda_b.clamp(1.0, cap)
    }
}

/// `λ_max = max(1, min(2p, 0.1/T_s))` [1/s], the largest rate [`default_rate`] gives.
pub fn rate_cap(p: f64, ts: f64) -> f64 {
    (2.0 * p).min(0.1 / ts).max(1.0)
}

/// The robust mode's default observer bandwidth `ω_o = 50 p` [rad/s] (docs/robust.md §3),
/// held to `ω_o T_s ≤ 0.25` (the arm's `ω_o T_s`; above 0.5 the observer's correction gain
/// amplifies the rounding of `y`): `0.25/T_s` when `50 p T_s > 0.25`.
///
/// ```
/// use deadzone::design::observer_bandwidth;
/// assert_eq!(observer_bandwidth(5.0, 1e-3), 250.0);
/// assert_eq!(observer_bandwidth(30.0, 1e-2), 25.0);
/// ```
pub fn observer_bandwidth(p: f64, ts: f64) -> f64 {
    let omega = 50.0 * p;
    if omega * ts > 0.25 {
        0.25 / ts
    } else {
        omega
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stuck-phase growth `λ F₀ a T/(π α)` of one half period, integrated numerically
    /// from the tuning law's `ḋ̂ = (λ p/α) p^{ρ−1} a sin(ωt)`: `λ_b` makes it `d_nom`, and
    /// each factor enters with its own sign of exponent (a swapped `α` or `F₀` fails).
    #[test]
    fn break_free_rate_learns_d_nom_in_one_half_period() {
        let (alpha, d_nom, p, rho, a, period) = (5.6e3, 0.5, 5.0f64, 3, 1.3, 6.0);
        let f0 = p.powi(rho);
        let lambda = break_free_rate(alpha, d_nom, f0, a, period);
        let omega = 2.0 * core::f64::consts::PI / period;
        let n = 100_000;
        let dt = period / 2.0 / n as f64;
        let grown: f64 = (0..n)
            .map(|k| {
                let t = (k as f64 + 0.5) * dt;
                lambda * p / alpha * p.powi(rho - 1) * a * (omega * t).sin() * dt
            })
            .sum();
        assert!((grown - d_nom).abs() < 1e-9 * d_nom, "{grown}");
        assert!(break_free_rate(2.0 * alpha, d_nom, f0, a, period) > lambda);
        assert!(break_free_rate(alpha, d_nom, 2.0 * f0, a, period) < lambda);
        assert_eq!(break_free_rate(-alpha, d_nom, f0, -a, period), lambda);
    }

    /// The default keeps the recipe's `λ = 1` for every scenario of docs/scenario.md, rises
    /// with `λ_b` and stops at the caps.
    #[test]
    fn default_rate_is_the_recipe_unless_the_plant_is_stuck() {
        let flex = 10.0 / (1.5 * 0.2);
        let damp = 0.07 / (1.5 * 0.2);
        assert_eq!(default_rate(flex, 0.2, 625.0, 1.0, 18.0, 5.0, 1e-3), 1.0);
        assert_eq!(default_rate(damp, 0.2, 125.0, 1.0, 18.0, 5.0, 1e-3), 1.0);
        // `paper`: a = 1/F₀, T = 1800 s.
        assert_eq!(
            default_rate(flex, 0.2, 625.0, 1.0 / 625.0, 1800.0, 5.0, 1e-3),
            1.0
        );
        let l = default_rate(5.6e3, 0.2, 125.0, 1.0, 6.0, 5.0, 1e-4);
        assert_eq!(l, break_free_rate(5.6e3, 0.2, 125.0, 1.0, 6.0));
        assert!(l > 4.0 && l < 5.0);
        assert_eq!(default_rate(5.6e3, 0.5, 125.0, 1.0, 6.0, 5.0, 1e-4), 10.0);
        assert_eq!(
            default_rate(5.6e5, 0.5, 125.0, 1.0, 6.0, 500.0, 1e-3),
            100.0
        );
        assert_eq!(default_rate(5.6e3, 0.5, 125.0, 0.0, 6.0, 5.0, 1e-4), 10.0);
        // A slow design never goes below the recipe.
        assert_eq!(default_rate(5.6e3, 0.5, 0.25, 1.0, 6.0, 0.1, 1e-3), 1.0);
    }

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
