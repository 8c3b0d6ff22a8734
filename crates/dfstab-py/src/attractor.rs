//! The attractor study of a loop (`Loop.attractor`, the CLI's `attractor`): what its long
//! motion settles on ([`dfstab::time::attractor::study`]), with a delay if the loop has one.

use dfstab::ode::Tolerances;
use dfstab::time::attractor::{study, study_loop, AttractorSettings};
use dfstab::time::start::RunStart;
use dfstab::Error;
use pyo3::prelude::*;

use crate::bridge::to_py_named;
use crate::err;
use crate::loops::Core;
use crate::run::{guarded, interruptible};

/// The attractor study of `core`'s loop from `start` (as `simulate`'s: `theta0_deg` for vehicle
/// loops, `x0` or `near_cycle` for any) over `transient + time` s, the last `time` s analysed
/// (an `AttractorStudy` record, the CLI's `attractor` JSON key). The settings and the run's
/// length are checked by the library ([`AttractorSettings::validate`],
/// [`dfstab::limits::check_attractor`] unless `force`).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (core, time, transient, rtol, theta0_deg, x0, near_cycle, force=false))]
pub(crate) fn loop_attractor<'py>(
    py: Python<'py>,
    core: &Core,
    time: f64,
    transient: f64,
    rtol: f64,
    theta0_deg: Option<f64>,
    x0: Option<Vec<f64>>,
    near_cycle: Option<(f64, f64)>,
    force: bool,
) -> PyResult<Bound<'py, PyAny>> {
    core.no_python("the time domain")?;
    let settings = AttractorSettings {
        time,
        transient,
        tolerances: Tolerances::relative(rtol),
        ..AttractorSettings::default()
    };
    settings.validate().map_err(err)?;
    dfstab::limits::check_attractor(time, transient, core.time_wn(), force).map_err(err)?;
    let lp = &core.lp;
    let tl = guarded(|| study_loop(lp).map_err(err))?;
    let start = RunStart {
        theta0_deg,
        x0,
        near_cycle,
        ..RunStart::default()
    };
    let st = interruptible(py, || -> Result<_, Error> {
        let init = start.state(lp, &tl)?;
        study(lp, &init, &settings)
    })?
    .map_err(err)?;
    to_py_named(py, &st, "AttractorStudy")
}
