//! The robustness margin of a nominal design (docs/tuning.md §3): for each parameter of the
//! plant, the relative error up to which the linearizing law designed on the nominal model
//! keeps the loop stable.
//!
//! The loop is the discrete map's step 2–3 (docs/scenario.md §4) in continuous time, without
//! deadzone: the nominal model's `ξ̄(x)`, `ᾱ(x)`, `β̄(x)` give
//!
//! `w̄(x) = (−F·ξ̄(x) + r_d − β̄(x)) / ᾱ(x)`,
//!
//! and the plant with its parameters `θ` moves by `ẋ = f(x; θ) + g(x; θ) w̄(x)`. At the
//! operating point `x₀` at rest (`r_d = r_d(0)`, the reference's bias) the nominal loop is at
//! an equilibrium and its Jacobian has the eigenvalues of `A − bF` and of the zero dynamics,
//! whatever the coordinates. With `θ ≠ θ̄` the Jacobian `J(θ)` of that field is evaluated at
//! the same point, and the loop is called unstable when its spectral abscissa
//! `max Re λ(J(θ))` is `≥ 0`. The plant's fields are the text model's, evaluated exactly; the
//! Jacobian in `x` is a central difference of the exactly evaluated field (written by hand:
//! it differentiates a closed loop through the engine's `ξ̄`, `ᾱ`, `β̄`, which are already
//! first derivatives; a second dual layer through the compiled tapes is not available).

use nalgebra::DMatrix;

use crate::lie::{lie_f_and_g, Output};
use crate::plant::model::MAX_STATES;
use crate::plant::{ControlAffine, ModelError, ModelPlant, ModelSpec};
use crate::scenario::RunSpec;

/// The smallest relative error searched (0.01 %) and the largest (100 %).
const SEARCH: (f64, f64) = (1e-4, 1.0);
/// The ratio of the search grid, before bisection.
const GRID_RATIO: f64 = 1.25;
/// Bisection steps after the grid (relative resolution `0.25 / 2^24`).
const BISECTIONS: usize = 24;

/// A nominal design on its operating point: the model it was designed on, its gains `F` and
/// the reference input at rest.
pub struct Design<'a> {
    /// The model the linearizing law uses.
    pub nominal: &'a ModelPlant,
    /// Tracking gains `F` (length `ρ`).
    pub f: &'a [f64],
    /// `r_d` at rest (the reference's bias, `F₀ · offset`).
    pub r_d: f64,
    /// The operating point `x₀`.
    pub x0: &'a [f64],
}

/// `w̄(x) = (−F·ξ̄(x) + r_d − β̄(x)) / ᾱ(x)` (docs/scenario.md §4, steps 2–3; paper eq. (8)).
pub fn command(d: &Design<'_>, x: &[f64; MAX_STATES]) -> f64 {
    let rho = d.f.len();
    let (xi, lf, lg) = lie_f_and_g(d.nominal, &Output(d.nominal), x, rho);
    let fxi: f64 = d.f.iter().zip(&xi).map(|(f, x)| f * x).sum();
    (d.r_d - fxi - lf[rho - 1]) / lg[rho - 1]
}

/// The Jacobian `∂/∂x [f(x; θ) + g(x; θ) w̄(x)]` at `x₀` (`n × n`), by central differences
/// with steps `10⁻⁶ max(1, |x_i|)`.
pub fn jacobian(truth: &ModelPlant, d: &Design<'_>) -> DMatrix<f64> {
    let n = truth.n();
    let x0 = truth.state(d.x0);
    let field = |x: &[f64; MAX_STATES]| truth.dynamics(x, command(d, x));
    let mut j = DMatrix::zeros(n, n);
    for c in 0..n {
        let h = 1e-6 * x0[c].abs().max(1.0);
        let (mut up, mut down) = (x0, x0);
        up[c] += h;
        down[c] -= h;
        let (fu, fd) = (field(&up), field(&down));
        for r in 0..n {
            j[(r, c)] = (fu[r] - fd[r]) / (2.0 * h);
        }
    }
    j
}

/// `max Re λ(J)`: negative for a stable linearization. NaN when `J` is not finite.
pub fn abscissa(j: &DMatrix<f64>) -> f64 {
    if !j.iter().all(|v| v.is_finite()) {
        return f64::NAN;
    }
    j.clone()
        .complex_eigenvalues()
        .iter()
        .fold(f64::NEG_INFINITY, |m, z| m.max(z.re))
}

/// Whether a spectral abscissa is that of a stable linearization (`< 0`; NaN is not).
pub fn stable(abscissa: f64) -> bool {
    abscissa < 0.0
}

/// The spectral abscissa of the nominal design on a plant `truth` (its own parameters).
pub fn abscissa_on(truth: &ModelSpec, d: &Design<'_>) -> Result<f64, ModelError> {
    Ok(abscissa(&jacobian(&ModelPlant::new(truth)?, d)))
}

/// The spectral abscissa of a run's loop: the linearizing law of its nominal model (the
/// design's `F`, `r_d(0)` = the reference's bias, `x₀`) on its true plant. `None` when a
/// model cannot be built.
pub fn abscissa_of(run: &RunSpec) -> Option<f64> {
    let nominal = ModelPlant::new(&run.nominal_plant().text_model()).ok()?;
    let d = Design {
        nominal: &nominal,
        f: &run.design.f,
        r_d: run.design.bias,
        x0: &run.experiment.x0,
    };
    abscissa_on(&run.plant.text_model(), &d).ok()
}

/// One parameter's margin: the relative errors below and above its nominal value at which
/// the loop of the nominal design loses stability (`None`: stable up to 100 %).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamMargin {
    /// The parameter's name in `[model.params]`.
    pub name: String,
    /// Its nominal value.
    pub nominal: f64,
    /// The smallest `ε > 0` with the loop unstable at `θ̄ (1 − ε)`.
    pub below: Option<f64>,
    /// The smallest `ε > 0` with the loop unstable at `θ̄ (1 + ε)`.
    pub above: Option<f64>,
}

impl ParamMargin {
    /// The margin: the smaller of the two (`None`: stable up to ±100 %).
    pub fn margin(&self) -> Option<f64> {
        match (self.below, self.above) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }
}

/// The margins of every parameter of `nominal` (its `[model.params]`, a parameter of nominal
/// value 0 left out: a relative error of it is 0), each found on a geometric grid of relative
/// errors from 0.01 % to 100 % (ratio 1.25) and refined by bisection to `2⁻²⁴` of the grid
/// step. Requires the nominal loop itself to be stable at `x₀`: returns its abscissa as the
/// error otherwise.
pub fn margins(nominal: &ModelSpec, d: &Design<'_>) -> Result<Vec<ParamMargin>, Unstable> {
    let base = abscissa_on(nominal, d).map_err(|_| Unstable(f64::NAN))?;
    if !stable(base) {
        return Err(Unstable(base));
    }
    let unstable = |name: &str, value: f64| {
        let mut spec = nominal.clone();
        spec.params.insert(name.to_string(), value);
        // A parameter value the model cannot be built with (a division by zero) is unstable.
        abscissa_on(&spec, d).map_or(true, |a| !stable(a))
    };
    let mut out = Vec::new();
    for (name, &value) in nominal.params.iter().filter(|(_, v)| **v != 0.0) {
        let search = |sign: f64| {
            let at = |eps: f64| unstable(name, value * (1.0 + sign * eps));
            let (mut lo, mut eps) = (0.0, SEARCH.0);
            loop {
                if at(eps) {
                    let mut hi = eps;
                    for _ in 0..BISECTIONS {
                        let mid = 0.5 * (lo + hi);
                        if at(mid) {
                            hi = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    return Some(hi);
                }
                if eps >= SEARCH.1 {
                    return None;
                }
                lo = eps;
                eps = (eps * GRID_RATIO).min(SEARCH.1);
            }
        };
        out.push(ParamMargin {
            name: name.clone(),
            nominal: value,
            below: search(-1.0),
            above: search(1.0),
        });
    }
    Ok(out)
}

/// The nominal loop is not stable at `x₀` (its spectral abscissa), so no margin is defined.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("the nominal loop is not stable at x0: max Re eig of its Jacobian = {0}")]
pub struct Unstable(pub f64);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::repeated_root;
    use crate::robust::arm_model;

    fn plant(spec: &ModelSpec) -> ModelPlant {
        ModelPlant::new(spec).unwrap()
    }

    /// The nominal loop's eigenvalues at rest are those of `A − bF`: `−p` four times for the
    /// undamped arm (ρ = n = 4), and `−p` three times with the zero dynamics' `−k_e/b` for the
    /// damped one. A sign error in `w̄` (`+F·ξ`, `+β`) makes them unstable.
    #[test]
    fn the_nominal_loop_has_the_designed_poles() {
        for (b, rho) in [(0.0, 4), (0.07, 3)] {
            let spec = arm_model(&crate::plant::ArmParams {
                b,
                ..Default::default()
            });
            let nominal = plant(&spec);
            let f = repeated_root(5.0, rho)[..rho].to_vec();
            let x0 = [0.0; 4];
            let d = Design {
                nominal: &nominal,
                f: &f,
                r_d: 0.0,
                x0: &x0,
            };
            let mut eig: Vec<f64> = jacobian(&nominal, &d)
                .complex_eigenvalues()
                .iter()
                .map(|z| {
                    assert!(z.im.abs() < 1e-2, "{z}");
                    z.re
                })
                .collect();
            eig.sort_by(f64::total_cmp);
            let mut want = vec![-5.0; rho];
            if rho == 3 {
                want.insert(0, -10.0 / 0.07);
            }
            for (e, w) in eig.iter().zip(&want) {
                // A 4-fold root moves by ~δ^(1/4) under a perturbation δ of the matrix.
                assert!((e - w).abs() < 5e-2 * w.abs(), "{eig:?} vs {want:?}");
            }
            assert!(abscissa(&jacobian(&nominal, &d)) < -4.5);
        }
    }

    /// A DC motor with armature inductance, `α = K_t/(J L_a)`, no friction: an error `ΔR` in
    /// the resistance leaves `−(ΔR/L_a) ξ₃` uncancelled in `ξ̇₃`, so the closed-loop
    /// polynomial is `s³ + (F₂ + ΔR/L_a) s² + F₁ s + F₀`, which Hurwitz's test calls unstable
    /// once `(F₂ + ΔR/L_a) F₁ < F₀`: `ΔR < −L_a (F₂ − F₀/F₁)`. With `F = [125, 75, 15]`,
    /// `L_a = 10⁻³ H` and `R = 2 Ω` that is 13.3 mΩ, 0.67 % below the nominal value.
    #[test]
    fn the_resistance_margin_of_a_motor_is_its_hurwitz_limit() {
        let spec = crate::scenario::Scenario::from_toml(
            r#"
            [model]
            states = ["theta", "omega", "i"]
            f = ["omega", "(-B*omega + Kt*i)/J", "(-R*i - Kb*omega)/La"]
            g = ["0", "0", "1/La"]
            h = "theta"
            [model.params]
            J = 0.01
            B = 0.0
            Kt = 0.05
            Kb = 0.05
            R = 2.0
            La = 0.001
            "#,
        )
        .unwrap()
        .model
        .unwrap();
        let nominal = plant(&spec);
        let f = repeated_root(5.0, 3)[..3].to_vec();
        let x0 = [0.0; 3];
        let d = Design {
            nominal: &nominal,
            f: &f,
            r_d: 0.0,
            x0: &x0,
        };
        let m = margins(&spec, &d).unwrap();
        let r = m.iter().find(|m| m.name == "R").unwrap();
        let want = 1e-3 * (15.0 - 125.0 / 75.0) / 2.0;
        let below = r.below.unwrap();
        assert!((below - want).abs() < 1e-3 * want, "{below} vs {want}");
        // More resistance damps the fast loop: no loss of stability above within 100 %.
        assert!(r.above.is_none_or(|a| a > 0.5), "{r:?}");
        assert_eq!(r.margin(), Some(below));
        // B = 0 is left out.
        assert!(m.iter().all(|m| m.name != "B"));
    }
}
