//! `dfstab._dfstab`: the native half of the Python package `dfstab` (PyO3 wrappers only).
//!
//! Every function here is a thin call into the library [`dfstab`] (and [`dfstab_report`] for the
//! reports). Results cross the boundary as Python objects built in Rust from the library's own
//! serde structs ([`bridge`]: one record class per struct, numpy arrays for numeric sequences, no
//! JSON on the way), so a field of a Python result is the same `f64` as the CLI's `--format json`
//! prints, bit for bit; time histories, grids and describing-function values are numpy arrays.
//!
//! The GIL is released ([`Python::allow_threads`]) around every call that can take longer than a
//! millisecond: harmonic balance, continuation, simulations, orbits and array evaluations.
//!
//! The modules: [`attractor`] (the attractor study of a loop), [`bridge`] (results to Python
//! objects), [`element`] (nonlinear elements and their describing functions), [`biased`] (the
//! dual-input describing function), [`loops`] (the loop and its analyses), [`reports`] (the reports,
//! in-process), [`ring`] (rings of blocks); this file holds the argument checks, the vehicles and the module.
//!
//! Errors: [`dfstab::Error::InvalidParameter`], vehicle and loop-file errors become `ValueError`
//! (the message names the parameter), [`dfstab::Error::NoConvergence`] becomes
//! `dfstab.ConvergenceError` (a `RuntimeError`), other numerical failures `RuntimeError`.

mod attractor;
mod biased;
mod bridge;
mod curves;
mod element;
mod loops;
mod reports;
mod ring;
mod run;

use bridge::to_py;
use dfstab::poly::Poly;
use dfstab::vehicle::Vehicle;
use dfstab::Error;
use numpy::PyReadonlyArray1;
use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    _dfstab,
    ConvergenceError,
    PyRuntimeError,
    "An iterative method of dfstab stopped without meeting its tolerance (the message says which)."
);

/// The library's error as the Python exception a user expects.
pub(crate) fn err(e: Error) -> PyErr {
    // The kind of the innermost error decides; the message keeps the context.
    let mut inner = &e;
    while let Error::Context { source, .. } = inner {
        inner = source;
    }
    match inner {
        Error::InvalidParameter { .. }
        | Error::InvalidLabel { .. }
        | Error::Vehicle(_)
        | Error::LoopFile { .. }
        | Error::InputFile { .. } => PyValueError::new_err(e.to_string()),
        Error::OverLimit { .. } => {
            PyValueError::new_err(format!("{e} (force=True runs it anyway)"))
        }
        Error::OverMemory { .. } => {
            PyValueError::new_err(format!("{e} (force=True allows up to all of it)"))
        }
        Error::NoConvergence { .. } => ConvergenceError::new_err(e.to_string()),
        // Only the watcher of `run::interruptible` cancels, and it raises the signal's own
        // exception: this is for a cancellation seen some other way.
        Error::Cancelled => PyKeyboardInterrupt::new_err(e.to_string()),
        Error::Numerical { .. } | Error::Context { .. } => PyRuntimeError::new_err(e.to_string()),
    }
}

/// Refuses `count` units of work above `limit`, or `count * bytes_each` bytes above the memory
/// allowed, unless `force` ([`dfstab::limits`], the CLI's `--force`): `ValueError` naming the work
/// (`what`) and the limit.
pub(crate) fn work(
    what: &str,
    count: u128,
    limit: dfstab::limits::Limit,
    bytes_each: u128,
    force: bool,
) -> PyResult<()> {
    dfstab::limits::check(what, count, limit, force).map_err(err)?;
    dfstab::limits::check_memory(what, count, bytes_each, force).map_err(err)
}

/// The library's limits for work the Python layer counts before it allocates anything
/// (broadcast arrays): `kind` is `"points"` ([`dfstab::limits::POINTS`]) or `"slow"`
/// ([`dfstab::limits::SLOW_POINTS`]).
#[pyfunction]
#[pyo3(signature = (what, count, kind, bytes_each, force=false))]
fn check_work(what: &str, count: u128, kind: &str, bytes_each: u128, force: bool) -> PyResult<()> {
    let limit = match kind {
        "points" => dfstab::limits::POINTS,
        "slow" => dfstab::limits::SLOW_POINTS,
        _ => return Err(bad("kind", format!("`{kind}`: must be points or slow"))),
    };
    work(what, count, limit, bytes_each, force)
}

pub(crate) fn bad(name: &str, detail: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("invalid parameter `{name}`: {detail}"))
}

/// Checks that every value is finite and `> 0`, and that there is at least one.
pub(crate) fn positive_array(name: &str, v: &[f64]) -> PyResult<()> {
    if v.is_empty() {
        return Err(bad(name, "is empty"));
    }
    if let Some((i, x)) = v
        .iter()
        .enumerate()
        .find(|(_, x)| !(x.is_finite() && **x > 0.0))
    {
        return Err(bad(
            name,
            format!("[{i}] = {x}: must be a finite number > 0"),
        ));
    }
    Ok(())
}

pub(crate) fn finite(name: &str, x: f64) -> PyResult<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(bad(name, format!("= {x}: must be a finite number")))
    }
}

pub(crate) fn readonly_vec(name: &str, a: &PyReadonlyArray1<'_, f64>) -> PyResult<Vec<f64>> {
    let v: Vec<f64> = a.as_array().iter().copied().collect();
    positive_array(name, &v)?;
    Ok(v)
}

// -------------------------------------------------------------------------------------------------
// Vehicles
// -------------------------------------------------------------------------------------------------

/// The paper's Appendix B vehicle (`max-q`).
#[pyfunction]
fn vehicle_max_q(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    to_py(py, &Vehicle::max_q())
}

/// A vehicle from the text of a vehicle TOML file (checked).
#[pyfunction]
fn vehicle_from_toml<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    to_py(py, &Vehicle::from_toml_str(text).map_err(err)?)
}

/// A vehicle's plant `theta/gamma = A/C` as (num, den), descending powers.
#[pyfunction]
fn vehicle_plant(vehicle: &str) -> PyResult<(Vec<f64>, Vec<f64>)> {
    let v = parse_vehicle(vehicle)?;
    let tf = v.plant().map_err(err)?;
    Ok((descending(&tf.num), descending(&tf.den)))
}

pub(crate) fn parse_vehicle(json: &str) -> PyResult<Vehicle> {
    let v: Vehicle = serde_json::from_str(json)
        .map_err(|e| PyValueError::new_err(format!("invalid vehicle: {e}")))?;
    v.validate().map_err(err)?;
    Ok(v)
}

pub(crate) fn descending(p: &Poly) -> Vec<f64> {
    let mut c = p.coeffs().to_vec();
    if c.is_empty() {
        c.push(0.0);
    }
    c.reverse();
    c
}

pub(crate) fn ascending(name: &str, c: &[f64]) -> PyResult<Poly> {
    if c.is_empty() {
        return Err(bad(name, "is empty"));
    }
    for (i, x) in c.iter().enumerate() {
        if !x.is_finite() {
            return Err(bad(name, format!("[{i}] = {x}: must be a finite number")));
        }
    }
    let mut v = c.to_vec();
    v.reverse();
    Ok(Poly::new(v))
}

/// The native module.
#[pymodule]
fn _dfstab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ConvergenceError", m.py().get_type::<ConvergenceError>())?;
    m.add("InternalError", m.py().get_type::<run::InternalError>())?;
    // numpy's C API is looked up here, once: looked up later, after a signal, the import fails
    // and the numpy crate panics ("Failed to access NumPy array API capsule").
    let _ = numpy::PyArray1::<f64>::zeros(m.py(), 0, false);
    m.add_function(wrap_pyfunction!(check_work, m)?)?;
    m.add_class::<element::PyElement>()?;
    m.add_class::<loops::Core>()?;
    m.add_function(wrap_pyfunction!(vehicle_max_q, m)?)?;
    m.add_function(wrap_pyfunction!(vehicle_from_toml, m)?)?;
    m.add_function(wrap_pyfunction!(vehicle_plant, m)?)?;
    m.add_function(wrap_pyfunction!(element::engine_branches, m)?)?;
    m.add_function(wrap_pyfunction!(biased::biased_df_array, m)?)?;
    m.add_function(wrap_pyfunction!(reports::report, m)?)?;
    m.add_function(wrap_pyfunction!(ring::ring_core, m)?)?;
    m.add_function(wrap_pyfunction!(attractor::loop_attractor, m)?)?;
    m.add_function(wrap_pyfunction!(curves::loop_boundaries, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
