//! The reports, in-process through [`dfstab_report`]: the paper's (`dfstab.report`) and a
//! loop's (`Loop.report`, in [`crate::loops`]), with `Ctrl-C` stopping the writer cleanly.

use dfstab::vehicle::Vehicle;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::run::watched;
use crate::{err, parse_vehicle};

/// The report writer's error as the Python exception a user expects.
fn report_err(e: dfstab_report::Error) -> PyErr {
    use dfstab_report::Error as E;
    match e {
        E::Analysis(e) => err(e),
        E::Refused(m) => PyValueError::new_err(m),
        e @ E::Io { .. } => pyo3::exceptions::PyOSError::new_err(error_chain(&e)),
        e => PyRuntimeError::new_err(error_chain(&e)),
    }
}

/// An error's message with its causes (`cannot write X: No space left on device`).
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut msg = e.to_string();
    let mut src = e.source();
    while let Some(s) = src {
        msg.push_str(": ");
        msg.push_str(&s.to_string());
        src = s.source();
    }
    msg
}

/// Runs the report writer `f` without the GIL, stoppable by `Ctrl-C` ([`watched`]): on a
/// signal, `f`'s stop flag is set too, the writer stops at its next file (its staging folder
/// removed, the target as it was) and the signal's exception is raised once it has.
pub(crate) fn write_in_process<R: Send>(
    py: Python<'_>,
    f: impl FnOnce(Arc<AtomicBool>) -> dfstab_report::Result<R> + Send,
) -> PyResult<R> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    watched(py, || stop.store(true, Ordering::SeqCst), move || f(flag))?.map_err(report_err)
}

/// Writes the paper's report into the folder `out` (the CLI's `dfstab report`), in-process:
/// every figure as SVG, PNG and CSV, `results.json`, `checkpoints.csv` (with `exact`, the exact
/// figures and `verdict_errors.csv`) and `index.html`. `vehicle` is a vehicle's JSON (default
/// the paper's). Returns the path of `index.html`.
#[pyfunction]
#[pyo3(signature = (out, beta_limit_deg=90.0, exact=false, vehicle=None))]
pub(crate) fn report(
    py: Python<'_>,
    out: std::path::PathBuf,
    beta_limit_deg: f64,
    exact: bool,
    vehicle: Option<&str>,
) -> PyResult<String> {
    dfstab::error::require_open_closed("beta_limit_deg", beta_limit_deg, 0.0, 90.0).map_err(err)?;
    let inputs = dfstab_report::write::PaperInputs {
        vehicle: match vehicle {
            Some(v) => parse_vehicle(v)?,
            None => Vehicle::max_q(),
        },
        params: dfstab::paper::Parameters::paper(beta_limit_deg),
        extras: dfstab::paper::Extras {
            exact: exact.then(dfstab::paper::exact::ExactSettings::default),
        },
    };
    let done = write_in_process(py, move |stop| {
        dfstab_report::write::paper_report(&out, &inputs, &(), Some(stop))
    })?;
    Ok(done.index.display().to_string())
}
