//! The radii of Theorem 1 (eqs. (41)–(43), corrected by docs/errata.md E7–E8), the ultimate
//! bound they imply, and their derivatives with respect to the gains (docs/theorem.md §1, §4).
//!
//! For the law the code runs, `d̂̇ = −αΓX(w)σ − Γk_e‖z̃‖d̂` (E6), and `|m| ≤ δ_M‖d̃‖ + ε_M`
//! ([`super::mismatch`]), with `g = sup|α| ‖Pb‖`:
//!
//! ```text
//! V̇ ≤ −‖z̃‖ [ Q_min‖z̃‖ − c‖d̃‖ + k_e‖d̃‖² − g ε_M ],      c = g δ_M + k_e d_M
//! B_z = ( c²/(4k_e) + g ε_M ) / Q_min                      (41), (43)
//! B_d = ( c + √(c² + 4 k_e g ε_M) ) / (2 k_e)               (42)
//! ```
//!
//! With `ε_M = 0` and the paper's leakage `k = k_e/g` these are `α‖Pb‖c₀²/(4Q_min k)` and
//! `c₀/k` with `c₀ = k d_M + δ_M` (E7). Outside `{‖z̃‖ ≤ B_z, ‖d̃‖ ≤ B_d}`, `V̇ < 0`; the
//! smallest level set of `V` holding that set gives the ultimate bound
//! `B_∞ = √((λ_max(P) B_z² + B_d²/γ_min)/λ_min(P))`.

use super::{check, LyapunovData, Mismatch, TheoremError};

/// What the radii are computed from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadiiInputs {
    /// `sup |α(x)|` over the region (units of `z_ρ̇` per unit of `u`).
    pub alpha_sup: f64,
    /// `Q_min = λ_min(Q)`.
    pub q_min: f64,
    /// `‖Pb‖`.
    pub pb_norm: f64,
    /// `λ_min(P)`, `λ_max(P)`.
    pub p_range: (f64, f64),
    /// The smallest diagonal entry of `Γ`.
    pub gamma_min: f64,
    /// The e-modification gain `k_e > 0` of the code's law (`k_e = k α ‖Pb‖`).
    pub k_e: f64,
    /// `d_M ≥ ‖d‖` (units of `u`).
    pub d_m: f64,
    /// The mismatch's bounds.
    pub mismatch: Mismatch,
}

impl RadiiInputs {
    /// The inputs of a design's [`LyapunovData`] and the remaining gains and bounds.
    pub fn of(
        lyap: &LyapunovData,
        alpha_sup: f64,
        gamma_min: f64,
        k_e: f64,
        d_m: f64,
        mismatch: Mismatch,
    ) -> Self {
        Self {
            alpha_sup,
            q_min: lyap.q_min,
            pb_norm: lyap.pb_norm,
            p_range: (lyap.p_min, lyap.p_max),
            gamma_min,
            k_e,
            d_m,
            mismatch,
        }
    }
}

/// The radii and the quantities between the inputs and them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Radii {
    /// `g = sup|α| ‖Pb‖`.
    pub g: f64,
    /// The paper's leakage `k = k_e / g`.
    pub k: f64,
    /// `c₀ = k d_M + δ_M` (E7; the paper's `c₀` with `ε_M = 0`).
    pub c0: f64,
    /// `c = g c₀ = g δ_M + k_e d_M`.
    pub c: f64,
    /// `B_z`: `V̇ < 0` wherever `‖z̃‖ > B_z` (41), (43) \[normal-form units\].
    pub b_z: f64,
    /// `B_d`: `V̇ < 0` wherever `‖d̃‖ > B_d` (42) \[units of `u`\].
    pub b_d: f64,
    /// The ultimate bound `B_∞` on `‖z̃‖` of the smallest level set of `V` holding both.
    pub b_inf: f64,
}

/// What a change of the gains does to the radii (docs/theorem.md §4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensitivity {
    /// `∂B_z/∂k_e`.
    pub dbz_dke: f64,
    /// `∂B_d/∂k_e`.
    pub dbd_dke: f64,
    /// `∂B_∞/∂k_e`.
    pub dbinf_dke: f64,
    /// `∂B_z/∂γ = ∂B_d/∂γ = 0`: `Γ` does not enter (41)–(42).
    pub dbz_dgamma: f64,
    /// `∂B_∞/∂γ` (`Γ = γI`) `= −B_d²/(2γ²λ_min(P)B_∞) ≤ 0`.
    pub dbinf_dgamma: f64,
    /// The `k_e` that minimizes `B_z`: `g δ_M / d_M` (the paper's `k = δ_M/d_M`).
    pub k_e_best: f64,
}

impl Radii {
    /// The radii of `inp`. Fails with [`TheoremError::Invalid`] naming the input out of range
    /// (`k_e > 0`: with `k_e = 0`, the ideal law, there is no bound when the mismatch is not 0).
    pub fn of(inp: &RadiiInputs) -> Result<Self, TheoremError> {
        let alpha = check("alpha_sup", inp.alpha_sup, false)?;
        let q_min = check("q_min", inp.q_min, false)?;
        let pb = check("pb_norm", inp.pb_norm, false)?;
        let k_e = check("k_e", inp.k_e, false)?;
        let d_m = check("d_m", inp.d_m, true)?;
        let delta = check("delta_m", inp.mismatch.delta_m, true)?;
        let eps = check("eps_m", inp.mismatch.eps_m, true)?;
        let p_min = check("p_min", inp.p_range.0, false)?;
        let p_max = check("p_max", inp.p_range.1, false)?;
        let gamma = check("gamma", inp.gamma_min, false)?;
        let g = alpha * pb;
        let c = g * delta + k_e * d_m;
        let b_z = (c * c / (4.0 * k_e) + g * eps) / q_min;
        let b_d = (c + (c * c + 4.0 * k_e * g * eps).sqrt()) / (2.0 * k_e);
        let k = k_e / g;
        Ok(Self {
            g,
            k,
            c0: k * d_m + delta,
            c,
            b_z,
            b_d,
            b_inf: ultimate(b_z, b_d, p_min, p_max, gamma),
        })
    }

    /// The derivatives of the radii of `inp` with respect to `k_e` and `γ` (`Γ = γI`).
    pub fn sensitivity(&self, inp: &RadiiInputs) -> Sensitivity {
        let (k_e, d_m, g) = (inp.k_e, inp.d_m, self.g);
        let (eps, delta) = (inp.mismatch.eps_m, inp.mismatch.delta_m);
        let c = self.c;
        let dbz_dke = c * (2.0 * k_e * d_m - c) / (4.0 * k_e * k_e * inp.q_min);
        let root = (c * c + 4.0 * k_e * g * eps).sqrt();
        let droot = (c * d_m + 2.0 * g * eps) / root;
        let dbd_dke = ((d_m + droot) * k_e - (c + root)) / (2.0 * k_e * k_e);
        let (p_min, p_max) = inp.p_range;
        let gamma = inp.gamma_min;
        let dbinf_dke =
            (p_max * self.b_z * dbz_dke + self.b_d * dbd_dke / gamma) / (p_min * self.b_inf);
        Sensitivity {
            dbz_dke,
            dbd_dke,
            dbinf_dke,
            dbz_dgamma: 0.0,
            dbinf_dgamma: -self.b_d * self.b_d / (2.0 * gamma * gamma * p_min * self.b_inf),
            k_e_best: if d_m > 0.0 {
                g * delta / d_m
            } else {
                f64::INFINITY
            },
        }
    }
}

/// `√((λ_max(P) B_z² + B_d²/γ_min)/λ_min(P))`: `‖z̃‖` on the smallest level set of
/// `V = ½(z̃ᵀPz̃ + d̃ᵀΓ⁻¹d̃)` that holds `{‖z̃‖ ≤ B_z, ‖d̃‖ ≤ B_d}` (docs/errata.md E8).
pub fn ultimate(b_z: f64, b_d: f64, p_min: f64, p_max: f64, gamma_min: f64) -> f64 {
    ((p_max * b_z * b_z + b_d * b_d / gamma_min) / p_min).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One state, by hand: `α = 2`, `P = 3`, `F = 4` (`Q = 12`), `k_e = 0.5`, `d_M = 1`,
    /// crisp. `g = 6`, `c = 6.5`, `B_z = 6.5²/(4·0.5·12) = 1.760416…`, `B_d = 13`; the
    /// paper's form: `k = 1/12`, `c₀ = 13/12`, `α‖Pb‖c₀²/(4Q_min k) = 6(13/12)²/4`.
    fn one_state(eps: f64) -> RadiiInputs {
        RadiiInputs {
            alpha_sup: 2.0,
            q_min: 12.0,
            pb_norm: 3.0,
            p_range: (3.0, 3.0),
            gamma_min: 0.25,
            k_e: 0.5,
            d_m: 1.0,
            mismatch: Mismatch {
                delta_m: 1.0,
                eps_m: eps,
            },
        }
    }

    #[test]
    fn one_state_by_hand() {
        let r = Radii::of(&one_state(0.0)).unwrap();
        assert_eq!((r.g, r.c), (6.0, 6.5));
        assert!((r.b_z - 42.25 / 24.0).abs() < 1e-15, "{}", r.b_z);
        assert!((r.b_d - 13.0).abs() < 1e-14, "{}", r.b_d);
        assert!((r.k - 1.0 / 12.0).abs() < 1e-16 && (r.c0 - 13.0 / 12.0).abs() < 1e-15);
        // The paper's corrected formulas (43), (42) give the same numbers.
        let paper_bz = r.g * r.c0 * r.c0 / (4.0 * 12.0 * r.k);
        assert!((paper_bz - r.b_z).abs() < 1e-14 && (r.c0 / r.k - r.b_d).abs() < 1e-13);
        // The printed c₀ = k d_M − δ_M (E7) would give 6(11/12)²/(4·12/12) = 1.26: not this.
        let printed = r.g * (r.k - 1.0).powi(2) / (4.0 * 12.0 * r.k);
        assert!((printed - r.b_z).abs() > 0.4);
        // B_∞ = √((3·B_z² + 13²/0.25)/3).
        let want = ((3.0 * r.b_z * r.b_z + 169.0 / 0.25) / 3.0).sqrt();
        assert!((r.b_inf - want).abs() < 1e-13);
    }

    /// `V̇ < 0` just outside the radii and the bound is tight: with `‖z̃‖ = B_z` and
    /// `‖d̃‖ = c/(2k_e)` (the square's vertex) the bracket of `V̇` is 0.
    #[test]
    fn the_bracket_vanishes_on_the_radius() {
        for eps in [0.0, 0.3] {
            let inp = one_state(eps);
            let r = Radii::of(&inp).unwrap();
            let bracket = |a: f64, t: f64| {
                inp.q_min * a - r.c * t + inp.k_e * t * t - r.g * inp.mismatch.eps_m
            };
            let vertex = r.c / (2.0 * inp.k_e);
            assert!(bracket(r.b_z, vertex).abs() < 1e-12 * r.b_z * inp.q_min);
            assert!(bracket(1.001 * r.b_z, vertex) > 0.0);
            assert!(bracket(0.0, r.b_d).abs() < 1e-9 && bracket(0.0, 1.001 * r.b_d) > 0.0);
        }
    }

    /// The derivatives equal central differences, and `k_e_best` minimizes `B_z`.
    #[test]
    fn derivatives_match_differences() {
        for eps in [0.0, 0.2] {
            let inp = one_state(eps);
            let r = Radii::of(&inp).unwrap();
            let s = r.sensitivity(&inp);
            let at = |k_e: f64, gamma: f64| {
                Radii::of(&RadiiInputs {
                    k_e,
                    gamma_min: gamma,
                    ..inp
                })
                .unwrap()
            };
            let h = 1e-6;
            let (up, dn) = (
                at(inp.k_e + h, inp.gamma_min),
                at(inp.k_e - h, inp.gamma_min),
            );
            let close = |a: f64, b: f64| (a - b).abs() < 1e-6 * (1.0 + b.abs());
            assert!(close(s.dbz_dke, (up.b_z - dn.b_z) / (2.0 * h)));
            assert!(close(s.dbd_dke, (up.b_d - dn.b_d) / (2.0 * h)));
            assert!(close(s.dbinf_dke, (up.b_inf - dn.b_inf) / (2.0 * h)));
            let (gu, gd) = (
                at(inp.k_e, inp.gamma_min + h),
                at(inp.k_e, inp.gamma_min - h),
            );
            assert!(close(s.dbinf_dgamma, (gu.b_inf - gd.b_inf) / (2.0 * h)));
            assert_eq!(gu.b_z, r.b_z);
            let best = at(s.k_e_best, inp.gamma_min).b_z;
            assert!(best <= at(0.9 * s.k_e_best, 1.0).b_z && best <= at(1.1 * s.k_e_best, 1.0).b_z);
        }
    }

    #[test]
    fn the_ideal_law_has_no_bound() {
        let e = Radii::of(&RadiiInputs {
            k_e: 0.0,
            ..one_state(0.0)
        })
        .unwrap_err();
        assert!(
            matches!(e, TheoremError::Invalid { field: "k_e", .. }),
            "{e}"
        );
    }
}
