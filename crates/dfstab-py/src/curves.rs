//! The nonlinear stability boundaries of a loop (`Loop.boundaries`, the CLI's `boundaries`):
//! every branch of limit cycles along the gain by pseudo-arclength continuation, and with
//! `exact` the exact curves beside them (the CLI's `boundaries --exact`,
//! [`dfstab::paper::exact::exact_boundaries`]), delay included.

use dfstab::balance::{self, ContinuationOptions, DfTable};
use dfstab::paper::exact::{exact_boundaries, ExactCurve, ExactSettings};
use dfstab::Error;
use pyo3::prelude::*;
use serde::Serialize;

use crate::bridge::to_py;
use crate::loops::Core;
use crate::run::interruptible;
use crate::{bad, err};

/// The boundaries of a loop as Python sees them: every branch of limit cycles along the gain up
/// to `gain_max`, the linear crossings, the amplitude scale of `sigma`, and the exact curves
/// when asked for.
#[derive(Serialize)]
struct Boundaries {
    /// The gain path's name.
    gain_name: String,
    /// The largest gain traced.
    gain_max: f64,
    /// `beta_l` (rad) for engine loops, 1 otherwise: amplitude = `sigma * scale`.
    scale: f64,
    /// The branches.
    branches: Vec<balance::Branch>,
    /// The gains of the linear crossings in `(0, gain_max]`.
    linear_gains: Vec<f64>,
    /// The nodes of the search's table where a chain had no periodic steady state of the
    /// input's period ([`dfstab::ring::CyclesBoundaries::unsettled`]; 0 for one element and a
    /// ring), the CLI's `unsettled`.
    unsettled: usize,
    /// With `exact`: the exact curves seeded on the branches (the CLI's JSON key `exact`).
    exact: Option<ExactCurve>,
}

/// The boundary branches of `core`'s loop along the gain up to `gain_max` (a `Boundaries`
/// record); `exact` adds the exact curves as `dfstab boundaries --exact` computes them (the
/// paper's loop only, with its delay; the library refuses other loops naming `element` and an
/// initial history naming `history`).
#[pyfunction]
#[pyo3(signature = (core, gain_max, exact=false))]
pub(crate) fn loop_boundaries<'py>(
    py: Python<'py>,
    core: &Core,
    gain_max: f64,
    exact: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let lp = &core.lp;
    if !(gain_max.is_finite() && gain_max > 0.0) {
        return Err(bad(
            &lp.gain.name,
            format!("largest value {gain_max}: must be a finite number > 0"),
        ));
    }
    if exact {
        core.no_python("the exact branches")?;
    }
    let opts = ContinuationOptions {
        a1_max: gain_max,
        ..ContinuationOptions::default()
    };
    let (branches, linear_gains, unsettled) = interruptible(py, || -> Result<_, Error> {
        let traced = if let Some(nl) = &core.pydf {
            let table = DfTable::new(nl.as_ref(), lp.search_box())?;
            balance::boundary_branches(&table, &lp.linear, &[], &opts)?
        } else if lp.ring.is_some() {
            // A ring of several nonlinear blocks: the ring's own continuation and rule.
            let b = lp.ring_boundaries(&opts)?;
            (b.branches, b.linear_crossings)
        } else if lp.element.single().is_none() {
            let b = lp.chain_boundaries(&opts)?;
            return Ok((b.branches, b.linear_crossings, b.unsettled));
        } else {
            lp.boundaries(&opts, false)?
        };
        Ok((traced.0, traced.1, 0))
    })?
    .map_err(err)?;
    let exact = if exact {
        // The CLI's settings: the default ones up to the largest gain.
        let settings = ExactSettings {
            a1_max: gain_max,
            ..ExactSettings::default()
        };
        Some(
            interruptible(py, || {
                exact_boundaries(lp, &branches, &linear_gains, &settings)
            })?
            .map_err(err)?,
        )
    } else {
        None
    };
    let scale = core.scale();
    let mut branches = branches;
    if lp.ring.is_none() && lp.element.single().is_some() {
        // One element: its one amplitude (rings and chains carry every element's).
        for p in branches.iter_mut().flat_map(|b| b.points.iter_mut()) {
            p.amplitudes = vec![p.sigma * scale];
        }
    }
    to_py(
        py,
        &Boundaries {
            gain_name: lp.gain.name.clone(),
            gain_max,
            scale,
            branches,
            linear_gains,
            unsettled,
            exact,
        },
    )
}
