//! `deadzone.analyze`: the analysis `deadzone analyze` prints (the library's
//! `Scenario::analyze`), as Python values, the binding verdict of `Scenario::check_applicable`,
//! and the normal form `ξ = T(x)`, `α(x)`, `β(x)` at points the caller gives.

use deadzone::analysis::{Analysis, Verdict};
use deadzone::scenario::Scenario;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::control_law::NormalFormOf;
use crate::error::{error_chain, BindingError};
use crate::run::scenario;

/// The analysis of each plant of a scenario (each arm case, or the model), as dicts; with
/// `points` (an `(m, n)` array of states), also `xi` `(m, ρ)`, `alpha_at`, `beta_at` and
/// `defined` `(m,)` there, as the controller of the plant's first run computes them
/// ([`at_points`]). Returns the
/// analyses and the scenario's binding verdict `(applicable, warnings, refusal)`.
#[pyfunction]
#[pyo3(signature = (text, json = false, points = None, along_trajectory = false))]
#[allow(clippy::type_complexity)]
pub fn analyze_scenario<'py>(
    py: Python<'py>,
    text: &str,
    json: bool,
    points: Option<PyReadonlyArray2<'py, f64>>,
    along_trajectory: bool,
) -> Result<(Vec<Bound<'py, PyDict>>, bool, Vec<String>, Option<String>), BindingError> {
    let s = scenario(text, json)?;
    let reports = if along_trajectory {
        // The closed-loop run of condition `nodz` is a run: it releases the GIL.
        py.detach(|| s.analyze_along_trajectory())
    } else {
        s.analyze()
    }?;
    let (applicable, warnings, refusal) = match s.check_applicable() {
        Ok(w) => (true, w, None),
        Err(e) => (false, Vec::new(), Some(error_chain(&e))),
    };
    let points: Option<(Vec<f64>, usize, usize)> = points.map(|p| {
        let shape = p.shape();
        let (m, n) = (shape[0], shape[1]);
        (p.as_array().iter().copied().collect(), m, n)
    });
    // Theorem 1's bound of each plant's design over the same region (docs/theorem.md), as
    // the JSON `deadzone analyze --json` writes under `theorem` (every number to the bit).
    let guarantees = s.guarantees_of(&reports)?;
    // The adaptation rate and the robustness margins (docs/tuning.md), as `analyze --json`
    // writes them under `tuning`; none when the scenario does not resolve into runs.
    let tunings = s.tunings().unwrap_or_default();
    let mut out = Vec::new();
    for (plant, a) in reports {
        let d = analysis_dict(py, &plant, &a)?;
        if let Some(g) = guarantees.iter().find(|g| g.plant == plant) {
            let json = serde_json::to_string(&deadzone::guarantee::GuaranteeJson::from(g))
                .map_err(BindingError::Report)?;
            d.set_item("theorem_json", json)?;
            d.set_item("theorem_text", g.to_string())?;
        }
        if let Some(t) = tunings.iter().find(|t| t.plant == plant) {
            let json = serde_json::to_string(&deadzone::tuning::TuningJson::from(t))
                .map_err(BindingError::Report)?;
            d.set_item("tuning_json", json)?;
            d.set_item("tuning_text", t.to_string())?;
        }
        if let Some((flat, m, n)) = &points {
            at_points(py, &d, &s, &plant, &a, flat, *m, *n)?;
        }
        out.push(d);
    }
    Ok((out, applicable, warnings, refusal))
}

/// `ξ`, `α`, `β` at the `m` points (rows of `flat`) of the plant `plant`, into `d`, and
/// `defined`: whether the relative degree at each point is the plant's `ρ` (where it is
/// not, `α` is 0 or below the test's tolerance and the linearizing law is not defined).
/// Where `ρ` is not defined at `x0`, no run has a normal form: `xi` has no columns, `α` and
/// `β` are NaN and no point is defined.
#[allow(clippy::too_many_arguments)]
fn at_points<'py>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    s: &Scenario,
    plant: &str,
    a: &Analysis,
    flat: &[f64],
    m: usize,
    n: usize,
) -> Result<(), BindingError> {
    if n != a.n {
        return Err(BindingError::PointLength {
            len: n,
            plant: plant.into(),
            n: a.n,
        });
    }
    let (mut xi, mut alpha, mut beta) = (Vec::new(), vec![f64::NAN; m], vec![f64::NAN; m]);
    let mut defined = vec![false; m];
    let mut rho = 0;
    if a.rho.is_some() {
        let specs = s.runs()?;
        let spec = specs
            .iter()
            .find(|r| r.case() == plant)
            .ok_or_else(|| BindingError::NoRunOf(plant.into()))?;
        let nf = NormalFormOf::of(spec)?;
        rho = spec.rho();
        xi.reserve(m * rho);
        for k in 0..m {
            let x = &flat[k * n..(k + 1) * n];
            let (x_xi, x_alpha, x_beta) = nf.at(x, rho)?;
            xi.extend_from_slice(&x_xi);
            alpha[k] = x_alpha;
            beta[k] = x_beta;
            defined[k] = nf.degree_at(x, s.analysis.rel_tol)? == Some(rho);
        }
    }
    d.set_item("xi", PyArray1::from_vec(py, xi).reshape([m, rho])?)?;
    d.set_item("alpha_at", PyArray1::from_vec(py, alpha))?;
    d.set_item("beta_at", PyArray1::from_vec(py, beta))?;
    d.set_item("defined", PyArray1::from_vec(py, defined))?;
    Ok(())
}

/// The verdict as `(kind, reason)`: `"full"`, `"partial_stable"`, `"not_applicable"`,
/// `"undetermined"`, and the reason (empty where the method applies).
fn verdict(v: &Verdict) -> (&'static str, String) {
    match v {
        Verdict::Full => ("full", String::new()),
        Verdict::PartialStable => ("partial_stable", String::new()),
        Verdict::NotApplicable(why) => ("not_applicable", why.clone()),
        Verdict::Undetermined(why) => ("undetermined", why.clone()),
    }
}

fn analysis_dict<'py>(py: Python<'py>, plant: &str, a: &Analysis) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("plant", plant)?;
    d.set_item("n", a.n)?;
    d.set_item("x0", PyArray1::from_slice(py, &a.x0))?;
    d.set_item("rho", a.rho)?;
    d.set_item("lg_lf", PyArray1::from_slice(py, &a.lg_lf))?;
    d.set_item("alpha", a.alpha)?;
    d.set_item("beta", a.beta)?;
    d.set_item("det", a.det)?;
    d.set_item("condition", a.condition)?;
    d.set_item("lg_eta", a.lg_eta)?;
    let zd: Vec<(f64, f64)> = a.zero_dynamics.iter().map(|z| (z.re, z.im)).collect();
    d.set_item("zero_dynamics", zd)?;
    d.set_item("equilibrium_residual", a.equilibrium_residual)?;
    let r = &a.region;
    let region = PyDict::new(py);
    region.set_item("samples", r.samples)?;
    let counts = PyDict::new(py);
    for (rho, c) in &r.rho_counts {
        counts.set_item(rho, c)?;
    }
    region.set_item("rho_counts", counts)?;
    region.set_item("undefined", rows(py, &r.undefined, a.n)?)?;
    let near = PyList::empty(py);
    for (x, al) in &r.near_singular {
        near.append((PyArray1::from_slice(py, x), al))?;
    }
    region.set_item("near_singular", near)?;
    let alpha_range =
        (r.samples > 0 && r.alpha_range.0 <= r.alpha_range.1).then_some(r.alpha_range);
    region.set_item("alpha_range", alpha_range)?;
    region.set_item("nonsmooth_count", r.nonsmooth.0)?;
    region.set_item("nonsmooth", r.nonsmooth.1.clone())?;
    d.set_item("region", region)?;
    let (kind, reason) = verdict(&a.verdict);
    d.set_item("verdict", kind)?;
    d.set_item("reason", reason)?;
    d.set_item("verdict_text", a.verdict.to_string())?;
    d.set_item("text", a.to_string())?;
    Ok(d)
}

/// States as an `(m, n)` array.
fn rows<'py>(
    py: Python<'py>,
    states: &[Vec<f64>],
    n: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = states.iter().flatten().copied().collect();
    PyArray1::from_vec(py, flat).reshape([states.len(), n])
}
