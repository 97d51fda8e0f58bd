//! The Python binding of `trackpressure-core`: the only crate that knows pyo3. It converts dicts of named fields
//! to the core's types, releases the GIL around the work, and maps core errors onto
//! `trackpressure.InvalidParameterError`, `ConvergenceError` and `OutsideModelError`.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use rayon::prelude::*;
use trackpressure_core::batch::{GENERAL_LINE, LINE, NEIGHBOUR_LINE};
use trackpressure_core::error::Error;
use trackpressure_core::outputs::COLUMN_NAMES;
use trackpressure_core::presets;

/// The extension's allocator: mimalloc, whose thread-local caches make the small
/// allocations of a sweep point (its elements, residuals and outputs) cheap. Its
/// thread-local storage in the local-dynamic model, as a module loaded at run time needs.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod analysis;
mod batch;
mod convert;
mod solution;

use analysis::*;
use batch::*;
use convert::*;
use solution::*;

pyo3::create_exception!(
    trackpressure,
    ConvergenceError,
    PyRuntimeError,
    "The solver did not converge; `residual` and `iterations` say how far it got."
);

pyo3::create_exception!(
    trackpressure,
    OutsideModelError,
    ConvergenceError,
    "The design leaves what the model represents; `reason` names the limit reached \
     (one of `OUTSIDE_REASONS`) and `wheel` the road wheel concerned (from 1 at the \
     sprocket end, or None)."
);

pyo3::create_exception!(
    trackpressure,
    InvalidParameterError,
    PyValueError,
    "An input outside its valid range; `name`, `value` and `valid` say which, what and why."
);

fn to_pyerr(py: Python<'_>, e: Error) -> PyErr {
    match &e {
        Error::InvalidParameter { name, value, valid } => {
            let err = InvalidParameterError::new_err(e.to_string());
            let v = err.value(py);
            let _ = v.setattr("name", name);
            // the value as a number where it is one (the core formats it)
            let _ = match value.parse::<f64>() {
                Ok(x) => v.setattr("value", x),
                Err(_) => v.setattr("value", value),
            };
            let _ = v.setattr("valid", valid);
            err
        }
        Error::NoConvergence {
            iterations,
            residual,
            ..
        } => {
            let err = ConvergenceError::new_err(e.to_string());
            let v = err.value(py);
            let _ = v.setattr("residual", *residual);
            let _ = v.setattr("iterations", *iterations);
            err
        }
        Error::OutsideModel {
            iterations,
            residual,
            reason,
            wheel,
            ..
        } => {
            let err = OutsideModelError::new_err(e.to_string());
            let v = err.value(py);
            let _ = v.setattr("residual", *residual);
            let _ = v.setattr("iterations", *iterations);
            let _ = v.setattr("reason", reason.name());
            let _ = v.setattr("wheel", *wheel);
            err
        }
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ConvergenceError", m.py().get_type::<ConvergenceError>())?;
    m.add(
        "InvalidParameterError",
        m.py().get_type::<InvalidParameterError>(),
    )?;
    m.add_function(wrap_pyfunction!(validate_terrain, m)?)?;
    m.add_function(wrap_pyfunction!(solve_core, m)?)?;
    m.add_function(wrap_pyfunction!(core_track, m)?)?;
    m.add_class::<CoreTrack>()?;
    m.add_function(wrap_pyfunction!(solve_general, m)?)?;
    m.add_function(wrap_pyfunction!(solve_general_batch, m)?)?;
    m.add_function(wrap_pyfunction!(general_sensitivity, m)?)?;
    m.add_function(wrap_pyfunction!(thrust_per_width, m)?)?;
    m.add_function(wrap_pyfunction!(uniform_thrust, m)?)?;
    m.add_function(wrap_pyfunction!(traction_batch, m)?)?;
    m.add_function(wrap_pyfunction!(output_table, m)?)?;
    m.add_function(wrap_pyfunction!(soil_stress, m)?)?;
    m.add_function(wrap_pyfunction!(soil_stress_max, m)?)?;
    m.add("SOIL_PANELS", trackpressure_core::soil::DEFAULT_PANELS)?;
    m.add(
        "GENERAL_REGIMES",
        trackpressure_core::general::REGIMES.to_vec(),
    )?;
    m.add(
        "CONCENTRATION_RANGE",
        trackpressure_core::soil::CONCENTRATION_RANGE,
    )?;
    m.add("OutsideModelError", m.py().get_type::<OutsideModelError>())?;
    m.add(
        "OUTSIDE_REASONS",
        trackpressure_core::error::OutsideReason::ALL
            .iter()
            .map(|r| r.name())
            .collect::<Vec<_>>(),
    )?;
    m.add(
        "GENERAL_SENS_OUTPUTS",
        trackpressure_core::general_sensitivity::GENERAL_SENS_OUTPUTS.to_vec(),
    )?;
    m.add_function(wrap_pyfunction!(parameters, m)?)?;
    m.add_class::<PyGeneralSolution>()?;
    m.add_function(wrap_pyfunction!(rowland_mmp, m)?)?;
    m.add_function(wrap_pyfunction!(paper_vehicle, m)?)?;
    m.add_class::<PySolution>()?;
    m.add_function(wrap_pyfunction!(solve_batch, m)?)?;
    m.add_function(wrap_pyfunction!(morton_order, m)?)?;
    m.add_function(wrap_pyfunction!(sensitivity, m)?)?;
    m.add("BATCH_LINE", LINE)?;
    m.add("BATCH_NEIGHBOUR_LINE", NEIGHBOUR_LINE)?;
    m.add("BATCH_GENERAL_LINE", GENERAL_LINE)?;
    m.add("ACCEPT_RESIDUAL", trackpressure_core::solve::ACCEPT)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("OUTPUT_COLUMNS", COLUMN_NAMES.to_vec())?;
    m.add(
        "SENS_OUTPUTS",
        trackpressure_core::sensitivity::SENS_OUTPUTS.to_vec(),
    )?;
    m.add("PAPER_VEHICLES", presets::PAPER_VEHICLES.to_vec())?;
    Ok(())
}
