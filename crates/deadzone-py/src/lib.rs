//! The Python module `deadzone._native`, wrapped by the package `deadzone` (`python/`):
//! scenarios run from Python with numpy arrays out, plants analysed, and the core controller
//! stepped one sample at a time, with the core's estimators and drive. Errors are [`error::BindingError`]s, raised as `ValueError`
//! (bad input: the message names the field), `OSError` (a file or folder) or
//! `KeyboardInterrupt` (Ctrl-C), with the library's message.

mod analyze;
mod control_law;
mod controller;
mod dict;
mod error;
mod estimator;
mod interrupt;
mod run;
mod study;

use pyo3::prelude::*;

/// The native part of the `deadzone` package.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<controller::PyController>()?;
    m.add_class::<controller::StepResult>()?;
    m.add_class::<control_law::ControlLaw>()?;
    m.add_class::<estimator::PyDifference>()?;
    m.add_class::<estimator::PyDrive>()?;
    m.add_class::<estimator::PyKalman>()?;
    m.add_function(wrap_pyfunction!(run::run_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(run::builtin_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(run::bench_execute, m)?)?;
    m.add_function(wrap_pyfunction!(analyze::analyze_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(study::compare_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(study::study_scenario, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
