//! Can the method be applied to a square plant? The vector relative degree at `x0` and over
//! a region, the decoupling matrix `A(x)` (its condition number, near-singular points, the
//! sign of `det A`), the zero dynamics, and the binding verdict ([`SquareVerdict`], in
//! `verdict`).

use std::collections::BTreeMap;
use std::fmt;

use nalgebra::{Complex, DMatrix};

use crate::analysis::{complex, list, stability, AnalysisConfig, Stability};
use crate::format::number;
use crate::normal_form::{eigenvalues, InternalCoordinates};

use super::normal_form::{
    coordinates, normal_form, singular_values, vector_degree, vector_degree_near, SquareNormalForm,
};
use super::plant::SquarePlant;
pub use super::verdict::{Refusal, SquareVerdict};

/// The zero dynamics of dimension `n − Σρ_i`.
#[derive(Debug, Clone, PartialEq)]
pub enum ZeroDynamics {
    /// `Σρ_i = n`: none.
    None,
    /// `Σρ_i < n` and no (or not `n − Σρ_i`) coordinates `η` given: not checked.
    NotChecked {
        /// `n − Σρ_i`.
        dim: usize,
    },
    /// Linearized at the equilibrium in the given coordinates `η`.
    Linearized {
        /// `n − Σρ_i`.
        dim: usize,
        /// `det ∂[ξ; η]/∂x` at `x0`.
        det: f64,
        /// Its condition number.
        condition: f64,
        /// `max |L_{g_j} η_k(x0)|`.
        lg_eta: f64,
        /// The eigenvalues of `∂q/∂η` at the equilibrium.
        eigenvalues: Vec<Complex<f64>>,
        /// `max |f(x_e) + G(x_e) u_e|` with `u_e = −A(x_e)⁻¹ b(x_e)`.
        equilibrium_residual: f64,
    },
}

/// What was found over the sampled region.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SquareRegion {
    /// Number of samples.
    pub samples: usize,
    /// How many samples have each vector relative degree.
    pub rho_counts: BTreeMap<Vec<usize>, usize>,
    /// Samples where the vector relative degree is not defined (at most 5).
    pub undefined: Vec<Vec<f64>>,
    /// Smallest and largest condition number of `A(x)` over the samples of `x0`'s degree.
    pub condition_range: (f64, f64),
    /// Smallest and largest `det A(x)` over them.
    pub det_range: (f64, f64),
    /// Samples where `A(x)` is singular: how many, and the first.
    pub singular: (usize, Option<Vec<f64>>),
    /// Samples with `σ_min(A(x)) < singular_ratio · σ_min(A(x0))`: (state, σ_min,
    /// condition number), the smallest `σ_min` first (at most 5).
    pub near_singular: Vec<(Vec<f64>, f64, f64)>,
    /// Samples where the plant's expressions are not differentiable: how many, a few in words.
    pub nonsmooth: (usize, Vec<String>),
}

/// The result of [`analyze`].
#[derive(Debug, Clone, PartialEq)]
pub struct SquareAnalysis {
    /// The number of states `n`.
    pub n: usize,
    /// The number of inputs and outputs `m`.
    pub m: usize,
    /// The state analysed.
    pub x0: Vec<f64>,
    /// The vector relative degree at `x0` (`None` where not defined).
    pub rho: Option<Vec<usize>>,
    /// `ξ`, `A`, `b` at `x0`.
    pub normal_form: Option<SquareNormalForm>,
    /// The singular values of `A(x0)`, largest first.
    pub sigma: Vec<f64>,
    /// `det A(x0)`.
    pub det: f64,
    /// The zero dynamics.
    pub zero_dynamics: ZeroDynamics,
    /// The sampled region.
    pub region: SquareRegion,
    /// The verdict.
    pub verdict: SquareVerdict,
}

impl SquareAnalysis {
    /// `n − Σρ_i` (`None` where `ρ` is not defined or `Σρ_i > n`).
    pub fn zero_dynamics_dim(&self) -> Option<usize> {
        self.rho
            .as_ref()
            .and_then(|r| self.n.checked_sub(r.iter().sum()))
    }

    /// The condition number `σ_max / σ_min` of `A(x0)`.
    pub fn condition(&self) -> f64 {
        condition_of(&self.sigma)
    }
}

fn condition_of(sigma: &[f64]) -> f64 {
    match sigma {
        [] => f64::INFINITY,
        s if s[s.len() - 1] > 0.0 => s[0] / s[s.len() - 1],
        _ => f64::INFINITY,
    }
}

/// Whether singular values `sigma` (largest first) are of a singular matrix: none (not
/// finite), or the smallest within `rel_tol` of the largest.
fn is_singular(sigma: &[f64], rel_tol: f64) -> bool {
    match sigma {
        [] => true,
        // A NaN singular value counts as singular too.
        s => s[s.len() - 1].partial_cmp(&(rel_tol * s[0])) != Some(std::cmp::Ordering::Greater),
    }
}

/// Analyses a square plant with its zero-dynamics coordinates `η` (`count()` of them) over
/// the region of `cfg` (the states have the plant's `n` entries).
pub fn analyze<P, const N: usize, const M: usize>(plant: &P, cfg: &AnalysisConfig) -> SquareAnalysis
where
    P: SquarePlant<N, M> + InternalCoordinates<N>,
{
    let (n, m) = (plant.n(), plant.m());
    let arr = |v: &[f64]| -> [f64; N] { core::array::from_fn(|i| if i < n { v[i] } else { 0.0 }) };
    let x0 = arr(&cfg.x0);
    let mut a = SquareAnalysis {
        n,
        m,
        x0: cfg.x0.clone(),
        rho: None,
        normal_form: None,
        sigma: Vec::new(),
        det: f64::NAN,
        zero_dynamics: ZeroDynamics::None,
        region: SquareRegion::default(),
        verdict: SquareVerdict::Undetermined(String::new()),
    };
    let refuse = |a: &mut SquareAnalysis, r: Refusal| a.verdict = SquareVerdict::NotApplicable(r);
    let rho = match vector_degree_near(plant, &x0, &arr(&cfg.scale), cfg.rel_tol) {
        Ok(r) => r,
        Err(e) => {
            refuse(&mut a, Refusal::Degree(e));
            return a;
        }
    };
    a.rho = Some(rho.clone());
    let nf = normal_form(plant, &x0, &rho);
    a.sigma = singular_values(&nf.a);
    a.det = nf.a.determinant();
    let sigma0_min = a.sigma.last().copied().unwrap_or(f64::NAN);
    a.normal_form = Some(nf);
    let total: usize = rho.iter().sum();

    // The region: the degree, and A(x), at every sample.
    let mut region = SquareRegion {
        samples: cfg.samples.len(),
        condition_range: (f64::INFINITY, f64::NEG_INFINITY),
        det_range: (f64::INFINITY, f64::NEG_INFINITY),
        ..SquareRegion::default()
    };
    let mut regular_somewhere = false;
    for s in &cfg.samples {
        match vector_degree(plant, &arr(s), cfg.rel_tol) {
            Ok(r) => {
                *region.rho_counts.entry(r.clone()).or_default() += 1;
                if r != rho {
                    continue;
                }
                let am = normal_form(plant, &arr(s), &rho).a;
                let sv = singular_values(&am);
                if is_singular(&sv, cfg.rel_tol) {
                    region.singular.0 += 1;
                    region.singular.1.get_or_insert_with(|| s.clone());
                    continue;
                }
                regular_somewhere = true;
                let (c, d) = (condition_of(&sv), am.determinant());
                region.condition_range = (
                    region.condition_range.0.min(c),
                    region.condition_range.1.max(c),
                );
                region.det_range = (region.det_range.0.min(d), region.det_range.1.max(d));
                let smin = sv[sv.len() - 1];
                if smin < cfg.singular_ratio * sigma0_min {
                    region.near_singular.push((s.clone(), smin, c));
                }
            }
            Err(_) => {
                if region.undefined.len() < 5 {
                    region.undefined.push(s.clone());
                }
            }
        }
    }
    region.near_singular.sort_by(|p, q| p.1.total_cmp(&q.1));
    region.near_singular.truncate(5);
    a.region = region;

    if total > n {
        refuse(&mut a, Refusal::DegreeTooHigh { rho, n });
        return a;
    }
    if is_singular(&a.sigma, cfg.rel_tol) {
        let around = crate::normal_form::neighbours(&x0, &arr(&cfg.scale), n).any(|x| {
            !is_singular(
                &singular_values(&normal_form(plant, &x, &rho).a),
                cfg.rel_tol,
            )
        });
        let r = if around || regular_somewhere {
            Refusal::SingularAtX0 {
                sigma: a.sigma.clone(),
            }
        } else {
            let rank = a
                .sigma
                .iter()
                .filter(|s| **s > cfg.rel_tol * a.sigma[0])
                .count();
            Refusal::DynamicExtension { rank, m }
        };
        refuse(&mut a, r);
        return a;
    }
    if let Some(r) = region_refusal(&a.region, &rho) {
        refuse(&mut a, r);
        return a;
    }
    a.verdict = zero_dynamics(plant, cfg, &mut a, &rho);
    a
}

/// The region's refusal, if any: a degree that varies, singular samples, `det A` changing sign.
fn region_refusal(r: &SquareRegion, rho: &[usize]) -> Option<Refusal> {
    let mut why: Vec<String> = (r.rho_counts.iter())
        .filter(|(k, _)| k.as_slice() != rho)
        .map(|(k, c)| format!("{c} samples have relative degrees {k:?}"))
        .collect();
    if let Some(x) = r.undefined.first() {
        why.push(format!(
            "the relative degree is undefined at some samples (e.g. x = {})",
            list(x)
        ));
    }
    if !why.is_empty() {
        return Some(Refusal::DegreeVaries(why.join("; ")));
    }
    if let (count, Some(at)) = &r.singular {
        return Some(Refusal::SingularOnRegion {
            count: *count,
            at: at.clone(),
        });
    }
    let (lo, hi) = r.det_range;
    if r.samples > 0 && lo <= hi && lo.signum() != hi.signum() {
        return Some(Refusal::DetSignChange { lo, hi });
    }
    None
}

/// The coordinates `[ξ; η]` and the zero dynamics, and the verdict they give.
fn zero_dynamics<P, const N: usize, const M: usize>(
    plant: &P,
    cfg: &AnalysisConfig,
    a: &mut SquareAnalysis,
    rho: &[usize],
) -> SquareVerdict
where
    P: SquarePlant<N, M> + InternalCoordinates<N>,
{
    let n = a.n;
    let arr = |v: &[f64]| -> [f64; N] { core::array::from_fn(|i| if i < n { v[i] } else { 0.0 }) };
    let dim = n - rho.iter().sum::<usize>();
    let c0 = coordinates(plant, &arr(&cfg.x0), rho);
    let regular = c0.det.is_finite() && c0.det.abs() > 0.0 && c0.condition.is_finite();
    if dim == 0 {
        return if regular {
            SquareVerdict::Full
        } else {
            SquareVerdict::NotApplicable(Refusal::CoordinatesSingular)
        };
    }
    if plant.count() != dim {
        a.zero_dynamics = ZeroDynamics::NotChecked { dim };
        return SquareVerdict::Undetermined(format!(
            "the relative degrees sum to {} < n = {n}: give {dim} zero-dynamics coordinates \
             eta (model.eta, each with L_gj eta = 0 for every input) to check the internal \
             dynamics; not checked",
            n - dim
        ));
    }
    let xe = arr(&cfg.equilibrium);
    let ce = coordinates(plant, &xe, rho);
    let nfe = normal_form(plant, &xe, rho);
    let residual = match nfe.a.clone().try_inverse() {
        Some(inv) => {
            let ue = -(inv * DMatrix::from_column_slice(a.m, 1, &nfe.b));
            let f = plant.f(&xe);
            let gs: Vec<[f64; N]> = (0..a.m).map(|j| plant.g(&xe, j)).collect();
            (0..n)
                .map(|k| (f[k] + (0..a.m).map(|j| gs[j][k] * ue[j]).sum::<f64>()).abs())
                .fold(0.0, f64::max)
        }
        None => f64::NAN,
    };
    let lg_eta = c0.lg_eta.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    let eigs = eigenvalues(&ce.q_eta);
    a.zero_dynamics = ZeroDynamics::Linearized {
        dim,
        det: c0.det,
        condition: c0.condition,
        lg_eta,
        eigenvalues: eigs.clone(),
        equilibrium_residual: residual,
    };
    let scale = a.sigma.first().copied().unwrap_or(1.0).max(1.0);
    if lg_eta > 1e-9 * scale {
        return SquareVerdict::NotApplicable(Refusal::NotInternal { lg_eta });
    }
    if !regular {
        return SquareVerdict::NotApplicable(Refusal::CoordinatesSingular);
    }
    match stability(&eigs, cfg.rel_tol) {
        Stability::Stable => SquareVerdict::PartialStable,
        Stability::Unstable(re_max) => {
            SquareVerdict::NotApplicable(Refusal::UnstableZeroDynamics { re_max })
        }
        Stability::Marginal => SquareVerdict::Undetermined(
            "the zero dynamics' linearization has eigenvalues on the imaginary axis: inconclusive"
                .into(),
        ),
    }
}

/// The analysis as `deadzone analyze` prints it: one quantity a line, 6 significant digits.
impl fmt::Display for SquareAnalysis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "states n                 {}", self.n)?;
        writeln!(f, "inputs = outputs m       {}", self.m)?;
        writeln!(f, "x0                       {}", list(&self.x0))?;
        let Some(rho) = &self.rho else {
            writeln!(f, "relative degrees at x0   undefined")?;
            return write!(f, "verdict: the method {}", self.verdict);
        };
        writeln!(
            f,
            "relative degrees at x0   {rho:?} (sum {})",
            rho.iter().sum::<usize>()
        )?;
        if let Some(nf) = &self.normal_form {
            for (i, xi) in nf.xi.iter().enumerate() {
                writeln!(f, "  xi_{i}(x0)               {}", list(xi))?;
            }
            for i in 0..self.m {
                let row: Vec<f64> = (0..self.m).map(|j| nf.a[(i, j)]).collect();
                writeln!(f, "  A(x0) row {i}            {}", list(&row))?;
            }
            writeln!(f, "  b(x0)                  {}", list(&nf.b))?;
        }
        writeln!(f, "det A(x0)                {}", number(self.det))?;
        writeln!(f, "singular values A(x0)    {}", list(&self.sigma))?;
        writeln!(f, "condition number A(x0)   {}", number(self.condition()))?;
        match self.zero_dynamics_dim() {
            Some(d) => writeln!(f, "zero dynamics dimension  {d}")?,
            None => writeln!(f, "zero dynamics dimension  none (sum of the degrees > n)")?,
        }
        match &self.zero_dynamics {
            ZeroDynamics::None => {}
            ZeroDynamics::NotChecked { .. } => {
                writeln!(f, "zero dynamics            not checked (no eta given)")?
            }
            ZeroDynamics::Linearized {
                det,
                condition,
                lg_eta,
                eigenvalues,
                equilibrium_residual,
                ..
            } => {
                writeln!(f, "det d[xi; eta]/dx (x0)   {}", number(*det))?;
                writeln!(f, "its condition number     {}", number(*condition))?;
                writeln!(f, "max |L_g eta| (x0)       {}", number(*lg_eta))?;
                let ev: Vec<String> = eigenvalues.iter().map(|z| complex(z.re, z.im)).collect();
                writeln!(f, "zero-dynamics eigenvalues {}", ev.join(", "))?;
                writeln!(
                    f,
                    "equilibrium residual     {}",
                    number(*equilibrium_residual)
                )?;
            }
        }
        let r = &self.region;
        writeln!(f, "region: {} samples", r.samples)?;
        for (rho, c) in &r.rho_counts {
            writeln!(f, "  relative degrees {rho:?}: {c} samples")?;
        }
        if let Some(x) = r.undefined.first() {
            writeln!(f, "  undefined at e.g. {}", list(x))?;
        }
        if r.condition_range.0 <= r.condition_range.1 {
            writeln!(
                f,
                "  condition number of A  {} .. {}",
                number(r.condition_range.0),
                number(r.condition_range.1)
            )?;
            writeln!(
                f,
                "  det A over the region  {} .. {}",
                number(r.det_range.0),
                number(r.det_range.1)
            )?;
        }
        if let (count, Some(at)) = &r.singular {
            writeln!(f, "  A singular at {count} samples, e.g. x = {}", list(at))?;
        }
        for (x, smin, c) in &r.near_singular {
            writeln!(
                f,
                "  near-singular: sigma_min = {}, condition {} at x = {}",
                number(*smin),
                number(*c),
                list(x)
            )?;
        }
        if r.nonsmooth.0 > 0 {
            writeln!(f, "  not differentiable at {} samples, e.g.", r.nonsmooth.0)?;
            for w in &r.nonsmooth.1 {
                writeln!(f, "    {w}")?;
            }
        }
        write!(f, "verdict: the method {}", self.verdict)
    }
}
