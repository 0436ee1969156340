//! `deadzone.run`: a scenario (TOML text) to its runs, each as its JSON report and its
//! signals as numpy arrays. The Python layer (`python/deadzone/__init__.py`) accepts a path or
//! a dict as well and wraps the result in `deadzone.Run`.

use deadzone::run::RunOutcome;
use deadzone::scenario::Scenario;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::BindingError;
use crate::interrupt::interruptible;

/// Parses a scenario from TOML text, or from the JSON text of a Python dict (converted to the
/// same TOML, so that both are checked by one parser with the same field names; a refusal
/// is named by its path in the dict, [`crate::dict`]).
pub fn scenario(text: &str, json: bool) -> Result<Scenario, BindingError> {
    if json {
        crate::dict::scenario(text)
    } else {
        Ok(Scenario::from_toml(text)?)
    }
}

/// Runs every run of the scenario (in parallel, without the GIL; Ctrl-C stops them,
/// [`interruptible`]), returning for each run
/// `(report_json, signals)`: the JSON the CLI writes beside the CSV and a dict of arrays.
#[pyfunction]
#[pyo3(signature = (text, json = false))]
pub fn run_scenario<'py>(
    py: Python<'py>,
    text: &str,
    json: bool,
) -> Result<Vec<(String, Bound<'py, PyDict>)>, BindingError> {
    let s = scenario(text, json)?;
    // The method must apply to the plant, as the CLI checks before a run or a study (the
    // analysis verdict binds).
    s.check_applicable()?;
    let specs = s.runs()?;
    // Ctrl-C's exception (the outer `?`), or the runs' error.
    let outcomes = interruptible(py, |cancel| {
        let options = deadzone::run::RunOptions::default().cancel(cancel);
        deadzone::run::execute_recorded(&specs, &deadzone::run::full, &options)
    })??;
    outcomes.into_iter().map(|o| outcome(py, o)).collect()
}

/// One outcome as `(report_json, signals)`: `signals` holds `t`, `y`, `zm1`, `w`, `v`, `u`,
/// `dhat_plus`, `dhat_minus` (one value a control instant), `x` and
/// `ztilde` (a row a control instant), and `states`, a dict of the state columns by name.
pub fn outcome<'py>(
    py: Python<'py>,
    o: RunOutcome,
) -> Result<(String, Bound<'py, PyDict>), BindingError> {
    let report = serde_json::to_string(&o.report()).map_err(BindingError::Report)?;
    let tr = o.trajectory;
    let d = PyDict::new(py);
    d.set_item("x", rows(py, &tr.x, tr.t.len())?)?;
    d.set_item("ztilde", rows(py, &tr.ztilde, tr.t.len())?)?;
    let states = PyDict::new(py);
    for (col, name) in tr.x.into_iter().zip(o.spec.signals.state_columns()) {
        states.set_item(name, PyArray1::from_vec(py, col))?;
    }
    d.set_item("states", states)?;
    let [dhat_plus, dhat_minus] = tr.dhat;
    for (name, col) in [
        ("t", tr.t),
        ("y", tr.y),
        ("zm1", tr.zm1),
        ("w", tr.w),
        ("v", tr.v),
        ("u", tr.u),
        ("dhat_plus", dhat_plus),
        ("dhat_minus", dhat_minus),
    ] {
        d.set_item(name, PyArray1::from_vec(py, col))?;
    }
    Ok((report, d))
}

/// For `python/bench/bench.py`: the best of `repeats` wall times \[s\] of the library's
/// `execute_all` (through `execute_recorded`) over the scenario's runs, in process and in
/// this build, without the binding (no parsing, no applicability check, no conversion to
/// Python).
#[pyfunction]
#[pyo3(signature = (text, json = false, repeats = 10))]
pub fn bench_execute(
    py: Python<'_>,
    text: &str,
    json: bool,
    repeats: usize,
) -> Result<f64, BindingError> {
    let specs = scenario(text, json)?.runs()?;
    py.detach(|| {
        let mut best = f64::INFINITY;
        for _ in 0..repeats.max(1) {
            let t0 = std::time::Instant::now();
            let outcomes =
                deadzone::run::execute_recorded(&specs, &deadzone::run::full, &Default::default())?;
            best = best.min(t0.elapsed().as_secs_f64());
            drop(outcomes);
        }
        Ok(best)
    })
}

/// The TOML text of a built-in scenario (`"main"` or `"paper"`).
#[pyfunction]
pub fn builtin_scenario(name: &str) -> Result<String, BindingError> {
    Scenario::builtin(name)
        .map(|s| s.to_toml())
        .ok_or_else(|| BindingError::NotBuiltin(name.into()))
}

/// Columns (one `Vec` a signal, as the trajectory stores them) as a C-contiguous
/// `(samples, columns)` array, a row a control instant.
fn rows<'py>(
    py: Python<'py>,
    columns: &[Vec<f64>],
    samples: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let mut flat = Vec::with_capacity(samples * columns.len());
    for k in 0..samples {
        flat.extend(columns.iter().map(|c| c[k]));
    }
    PyArray1::from_vec(py, flat).reshape([samples, columns.len()])
}
