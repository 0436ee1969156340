//! Can the method be applied to this plant? Relative degree at a point and over a region,
//! singular points of the linearizing law, the coordinates `[ξ; η]` and the stability of the
//! zero dynamics, ending in a plain verdict.

pub mod json;

use std::collections::BTreeMap;
use std::fmt;

use crate::format::number;

use nalgebra::Complex;

use crate::normal_form::{
    coordinates, eigenvalues, relative_degree, relative_degree_near, InternalCoordinates,
};
use crate::plant::ControlAffine;

pub use json::AnalysisJson;

/// What to analyse and how.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisConfig {
    /// The state at which the normal form is reported (the initial state).
    pub x0: Vec<f64>,
    /// The equilibrium at which the zero dynamics are linearized.
    pub equilibrium: Vec<f64>,
    /// States sampled over the region of operation.
    pub samples: Vec<Vec<f64>>,
    /// Relative tolerance of the zero tests (`L_g L_f^k h`, eigenvalue real parts).
    pub rel_tol: f64,
    /// A sample with `|α| < singular_ratio · |α(x0)|` is reported as near-singular.
    pub singular_ratio: f64,
    /// The size of the region per state (half the box's width): the relative degree at `x0`
    /// is checked on `x0 ± NEIGHBOURHOOD · scale` ([`relative_degree_near`]).
    pub scale: Vec<f64>,
}

/// How the method applies.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// `ρ = n`: full feedback linearization.
    Full,
    /// `ρ < n` with exponentially stable zero dynamics at the equilibrium.
    PartialStable,
    /// The method does not apply, with the reason.
    NotApplicable(String),
    /// The analysis cannot decide, with the reason.
    Undetermined(String),
}

/// What was found over the sampled region.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RegionReport {
    /// Number of samples.
    pub samples: usize,
    /// How many samples have each relative degree.
    pub rho_counts: BTreeMap<usize, usize>,
    /// Samples where the relative degree is not defined.
    pub undefined: Vec<Vec<f64>>,
    /// Samples where `|α|` is small: (state, α), the smallest first (at most 5).
    pub near_singular: Vec<(Vec<f64>, f64)>,
    /// Smallest and largest `α` over the samples with the relative degree of `x0`.
    pub alpha_range: (f64, f64),
    /// Samples where the plant's expressions are not differentiable (text plants): how many,
    /// and the first few, in words.
    pub nonsmooth: (usize, Vec<String>),
}

/// The result of [`analyze`].
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// The number of states.
    pub n: usize,
    /// The state analysed.
    pub x0: Vec<f64>,
    /// The relative degree at `x0` (`None` if undefined).
    pub rho: Option<usize>,
    /// `L_g L_f^k h(x0)` for `k < ρ`.
    pub lg_lf: Vec<f64>,
    /// `α(x0)`.
    pub alpha: f64,
    /// `β(x0)`.
    pub beta: f64,
    /// `det ∂[ξ; η]/∂x` at `x0` (NaN if `η` is missing for `ρ < n`).
    pub det: f64,
    /// Its 2-norm condition number.
    pub condition: f64,
    /// `max |L_g η_j(x0)|` (0 if no `η`).
    pub lg_eta: f64,
    /// Eigenvalues of the zero dynamics' linearization at the equilibrium.
    pub zero_dynamics: Vec<Complex<f64>>,
    /// `|f(x_e) + g(x_e) u_e|` with `u_e = −β/α`: how far the given equilibrium is from one.
    pub equilibrium_residual: f64,
    /// The sampled region.
    pub region: RegionReport,
    /// The verdict.
    pub verdict: Verdict,
}

/// Analyses a plant with optional internal coordinates `η` (`eta.count()` of them). The
/// states of `cfg` have the plant's `n` entries ([`ControlAffine::n`]; `n ≤ N`, the rest of
/// the array 0).
pub fn analyze<P, const N: usize>(plant: &P, cfg: &AnalysisConfig) -> Analysis
where
    P: ControlAffine<N> + InternalCoordinates<N>,
{
    let n = plant.n();
    let arr = |v: &[f64]| -> [f64; N] {
        assert_eq!(v.len(), n, "states have n entries");
        core::array::from_fn(|i| if i < n { v[i] } else { 0.0 })
    };
    let x0 = arr(&cfg.x0);
    let at_x0 = relative_degree_near(plant, &x0, &arr(&cfg.scale), cfg.rel_tol);
    let mut a = Analysis {
        n,
        x0: cfg.x0.clone(),
        rho: None,
        lg_lf: Vec::new(),
        alpha: f64::NAN,
        beta: f64::NAN,
        det: f64::NAN,
        condition: f64::INFINITY,
        lg_eta: 0.0,
        zero_dynamics: Vec::new(),
        equilibrium_residual: f64::NAN,
        region: RegionReport::default(),
        verdict: Verdict::Undetermined(String::new()),
    };
    let degree = match at_x0 {
        Ok(d) => d,
        Err(e) => {
            a.verdict = Verdict::NotApplicable(e.to_string());
            return a;
        }
    };
    let rho = degree.rho;
    a.rho = Some(rho);
    a.lg_lf = degree.lg_lf.clone();
    a.alpha = degree.lg_lf[rho - 1];
    a.beta = crate::lie::lie_f(plant, &crate::lie::Output(plant), &x0, rho)[rho];

    // Region: relative degree and |α| at every sample.
    let mut region = RegionReport {
        samples: cfg.samples.len(),
        alpha_range: (f64::INFINITY, f64::NEG_INFINITY),
        ..Default::default()
    };
    let mut near = Vec::new();
    for s in &cfg.samples {
        match relative_degree(plant, &arr(s), cfg.rel_tol) {
            Ok(d) => {
                *region.rho_counts.entry(d.rho).or_default() += 1;
                if d.rho == rho {
                    let al = d.lg_lf[rho - 1];
                    region.alpha_range =
                        (region.alpha_range.0.min(al), region.alpha_range.1.max(al));
                    if al.abs() < cfg.singular_ratio * a.alpha.abs() {
                        near.push((s.clone(), al));
                    }
                }
            }
            Err(_) => {
                if region.undefined.len() < 5 {
                    region.undefined.push(s.clone());
                }
            }
        }
    }
    near.sort_by(|p, q| p.1.abs().total_cmp(&q.1.abs()));
    near.truncate(5);
    region.near_singular = near;
    a.region = region;

    // Coordinates and zero dynamics.
    let m = plant.count();
    let has_eta = m == n - rho;
    if rho == n || has_eta {
        let c0 = coordinates(plant, plant, &x0, rho);
        a.det = c0.det;
        a.condition = c0.condition;
        a.lg_eta = c0.lg_eta.iter().fold(0.0, |m, v| m.max(v.abs()));
        let xe = arr(&cfg.equilibrium);
        let ce = coordinates(plant, plant, &xe, rho);
        a.zero_dynamics = eigenvalues(&ce.q_eta);
        if let Ok(d) = relative_degree(plant, &xe, cfg.rel_tol) {
            let al = d.lg_lf[d.rho - 1];
            let be = crate::lie::lie_f(plant, &crate::lie::Output(plant), &xe, d.rho)[d.rho];
            let ue = -be / al;
            let f = plant.f(&xe);
            let g = plant.g(&xe);
            a.equilibrium_residual = (0..n).map(|i| (f[i] + g[i] * ue).abs()).fold(0.0, f64::max);
        }
    }
    a.verdict = verdict(&a, m, cfg);
    a
}

fn verdict(a: &Analysis, m: usize, cfg: &AnalysisConfig) -> Verdict {
    let rho = a.rho.expect("set");
    let n = a.n;
    let varying: Vec<String> = a
        .region
        .rho_counts
        .iter()
        .filter(|(r, _)| **r != rho)
        .map(|(r, c)| format!("{c} samples have relative degree {r}"))
        .collect();
    if !varying.is_empty() || !a.region.undefined.is_empty() {
        let mut why = varying.join(", ");
        if !a.region.undefined.is_empty() {
            if !why.is_empty() {
                why += "; ";
            }
            why += &format!(
                "the relative degree is undefined at some samples (e.g. x = {:?})",
                a.region.undefined[0]
            );
        }
        return Verdict::NotApplicable(format!(
            "the relative degree is not well defined over the region ({why}): the linearizing law is singular there"
        ));
    }
    if a.region.alpha_range.0.signum() != a.region.alpha_range.1.signum() && a.region.samples > 0 {
        return Verdict::NotApplicable(format!(
            "alpha changes sign over the region ({:e} .. {:e}): it vanishes on a surface inside it",
            a.region.alpha_range.0, a.region.alpha_range.1
        ));
    }
    let scale = a.lg_lf.last().map_or(1.0, |v| v.abs()).max(1e-300);
    if rho == n {
        return if a.det.is_finite() && a.det.abs() > 0.0 {
            Verdict::Full
        } else {
            Verdict::NotApplicable("dT/dx is singular at x0".into())
        };
    }
    if m != n - rho {
        return Verdict::Undetermined(format!(
            "relative degree {rho} < n = {n}: give {} zero-dynamics coordinates eta (model.eta) to check the internal dynamics",
            n - rho
        ));
    }
    if a.lg_eta > 1e-9 * scale.max(1.0) {
        return Verdict::NotApplicable(format!(
            "the given eta are not internal coordinates: max |L_g eta| = {:e} != 0",
            a.lg_eta
        ));
    }
    if !(a.det.is_finite() && a.det.abs() > 0.0 && a.condition.is_finite()) {
        return Verdict::NotApplicable("the Jacobian of [xi; eta] is singular at x0".into());
    }
    match stability(&a.zero_dynamics, cfg.rel_tol) {
        Stability::Stable => Verdict::PartialStable,
        Stability::Unstable(re_max) => Verdict::NotApplicable(format!(
            "the zero dynamics are unstable at the equilibrium (eigenvalue with real part {re_max:.4}): \
             keeping the output on the reference lets the internal state diverge"
        )),
        Stability::Marginal => Verdict::Undetermined(
            "the zero dynamics' linearization has eigenvalues on the imaginary axis: inconclusive"
                .into(),
        ),
    }
}

/// The stability of a linearization from its eigenvalues.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Stability {
    /// Every real part below `−rel_tol · max(1, max |λ|)`: exponentially stable.
    Stable,
    /// A real part above `rel_tol · max(1, max |λ|)` (the largest): unstable.
    Unstable(f64),
    /// The largest real part within the tolerance of 0: the linearization cannot tell.
    Marginal,
}

/// The [`Stability`] of the eigenvalues `eigenvalues`, each real part against a tolerance
/// relative to the largest modulus (at least 1).
pub(crate) fn stability(eigenvalues: &[Complex<f64>], rel_tol: f64) -> Stability {
    let re_max = eigenvalues
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max);
    let size = eigenvalues
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
        .max(1.0);
    if re_max < -rel_tol * size {
        Stability::Stable
    } else if re_max > rel_tol * size {
        Stability::Unstable(re_max)
    } else {
        Stability::Marginal
    }
}

impl Verdict {
    /// Whether the method applies: full feedback linearization, or partial with
    /// exponentially stable zero dynamics.
    pub fn applies(&self) -> bool {
        matches!(self, Verdict::Full | Verdict::PartialStable)
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Verdict::Full => write!(f, "applies: full feedback linearization (rho = n)"),
            Verdict::PartialStable => write!(
                f,
                "applies: partial feedback linearization with exponentially stable zero dynamics"
            ),
            Verdict::NotApplicable(why) => write!(f, "does not apply: {why}"),
            Verdict::Undetermined(why) => write!(f, "undetermined: {why}"),
        }
    }
}

/// `[a, b, …]`, each number to 6 significant digits ([`number`]).
pub(crate) fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| number(*x)).collect();
    format!("[{}]", items.join(", "))
}

/// `re`, or `re ± im i` when the imaginary part is not zero, to 6 significant digits.
pub(crate) fn complex(re: f64, im: f64) -> String {
    if im == 0.0 {
        number(re)
    } else {
        let sign = if im < 0.0 { '-' } else { '+' };
        format!("{}{sign}{}i", number(re), number(im.abs()))
    }
}

/// The analysis as `deadzone analyze` prints it: one quantity a line, every number to 6
/// significant digits (`33.3333`, `0` rather than `-0e0`, see [`crate::format`]).
impl fmt::Display for Analysis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "states n                 {}", self.n)?;
        writeln!(f, "x0                       {}", list(&self.x0))?;
        match self.rho {
            None => writeln!(f, "relative degree at x0    undefined")?,
            Some(r) => {
                writeln!(f, "relative degree at x0    {r}")?;
                for (k, v) in self.lg_lf.iter().enumerate() {
                    writeln!(f, "  L_g L_f^{k} h(x0)       {}", number(*v))?;
                }
                writeln!(f, "alpha(x0)                {}", number(self.alpha))?;
                writeln!(f, "beta(x0)                 {}", number(self.beta))?;
                writeln!(f, "det d[xi; eta]/dx (x0)   {}", number(self.det))?;
                writeln!(f, "condition number         {}", number(self.condition))?;
                if self.n > r {
                    writeln!(f, "max |L_g eta| (x0)       {}", number(self.lg_eta))?;
                    let ev: Vec<String> = self
                        .zero_dynamics
                        .iter()
                        .map(|z| complex(z.re, z.im))
                        .collect();
                    writeln!(
                        f,
                        "zero-dynamics eigenvalues {}",
                        if ev.is_empty() {
                            "(no eta given)".into()
                        } else {
                            ev.join(", ")
                        }
                    )?;
                    writeln!(
                        f,
                        "equilibrium residual     {}",
                        number(self.equilibrium_residual)
                    )?;
                }
                let r = &self.region;
                writeln!(f, "region: {} samples", r.samples)?;
                for (rho, c) in &r.rho_counts {
                    writeln!(f, "  relative degree {rho}: {c} samples")?;
                }
                if !r.undefined.is_empty() {
                    writeln!(f, "  undefined at e.g. {}", list(&r.undefined[0]))?;
                }
                if r.samples > 0 && r.alpha_range.0 <= r.alpha_range.1 {
                    writeln!(
                        f,
                        "  alpha over the region  {} .. {}",
                        number(r.alpha_range.0),
                        number(r.alpha_range.1)
                    )?;
                }
                for (x, al) in &r.near_singular {
                    writeln!(
                        f,
                        "  near-singular: alpha = {} at x = {}",
                        number(*al),
                        list(x)
                    )?;
                }
                if r.nonsmooth.0 > 0 {
                    writeln!(f, "  not differentiable at {} samples, e.g.", r.nonsmooth.0)?;
                    for w in &r.nonsmooth.1 {
                        writeln!(f, "    {w}")?;
                    }
                }
            }
        }
        write!(f, "verdict: the method {}", self.verdict)
    }
}

/// `count` points of the Halton sequence in the box `[lo, hi]` (deterministic, low
/// discrepancy; bases 2, 3, 5, …).
pub fn halton_box(lo: &[f64], hi: &[f64], count: usize) -> Vec<Vec<f64>> {
    const PRIMES: [u64; 8] = [2, 3, 5, 7, 11, 13, 17, 19];
    (1..=count as u64)
        .map(|i| {
            lo.iter()
                .zip(hi)
                .zip(PRIMES)
                .map(|((l, h), b)| l + (h - l) * radical_inverse(i, b))
                .collect()
        })
        .collect()
}

fn radical_inverse(mut i: u64, base: u64) -> f64 {
    let (mut inv, mut f) = (0.0, 1.0 / base as f64);
    while i > 0 {
        inv += f * (i % base) as f64;
        i /= base;
        f /= base as f64;
    }
    inv
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halton_is_in_the_box_and_spread() {
        let pts = halton_box(&[-1.0, 0.0], &[1.0, 10.0], 1000);
        assert!(pts
            .iter()
            .all(|p| (-1.0..=1.0).contains(&p[0]) && (0.0..=10.0).contains(&p[1])));
        let left = pts.iter().filter(|p| p[0] < 0.0).count();
        assert!((450..=550).contains(&left));
        assert_eq!(radical_inverse(1, 2), 0.5);
        assert_eq!(radical_inverse(3, 2), 0.75);
    }
}
