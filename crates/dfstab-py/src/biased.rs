//! The dual-input (biased) describing function of an element or a chain at arrays of points:
//! `dfstab.biased_describing_function` (issue 24 item 5, reachable from Python).
//!
//! At each point the input is `B + A sin(w t)`; the result is `N_A` (the output's fundamental
//! over `A`, complex) and `F_0` (the output's mean). A single memoryless static element takes
//! its closed form ([`dfstab::statics::StaticNonlinearity::dual_input`], what the biased harmonic
//! balance of [`dfstab::balance::biased_limit_cycles`] uses; frequency-independent); every other
//! element (rate limit, relay with hysteresis, backlash, the engine) and every chain of several
//! takes the chain's exact steady state reached from rest
//! ([`dfstab::time::chain::biased::biased_chain_df`] with the settings of harmonic balance,
//! [`dfstab::time::chain::balance::ChainDf::hb_settings`]). For a chain with the engine, `B`
//! and `A` are over `beta_l` (as `sigma` for the engine's describing function) and `N_A` is per
//! radian.

use dfstab::nonlinearity::{Chain, Element};
use dfstab::statics::StaticNonlinearity;
use dfstab::time::chain::balance::ChainDf;
use dfstab::time::chain::biased::biased_chain_df;
use dfstab::Error;
use numpy::{Complex64, IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use rayon::prelude::*;

use crate::element::PyElement;
use crate::run::interruptible;
use crate::{bad, err, work};

/// Memory per point: the complex `N_A`, the mean and the three inputs, twice (Rust and numpy).
const BYTES_PER_POINT: u128 = 96;

/// The single memoryless static element of `chain`, which has a closed-form dual-input
/// describing function (the relay with hysteresis and the backlash have memory).
fn memoryless(chain: &Chain) -> Option<StaticNonlinearity> {
    match chain.single() {
        Some(Element::Static { element })
            if !matches!(
                element,
                StaticNonlinearity::RelayHysteresis { .. } | StaticNonlinearity::Backlash { .. }
            ) =>
        {
            Some(element)
        }
        _ => None,
    }
}

/// `(N_A, F_0)` of `chain` at one `(B, A, w)` (module docs); `scale` is the amplitude unit.
fn point(chain: &Chain, scale: f64, b: f64, a: f64, w: f64) -> Result<(Complex64, f64), Error> {
    if let Some(element) = memoryless(chain) {
        let d = element.dual_input(b, a)?;
        return Ok((Complex64::new(d.gain, d.gain_im), d.mean));
    }
    let p = biased_chain_df(chain, b * scale, a * scale, w, &ChainDf::hb_settings())?;
    Ok((p.n(), p.mean))
}

/// The two arrays returned: `N_A` and `F_0`.
type BiasedArrays<'py> = (Bound<'py, PyArray1<Complex64>>, Bound<'py, PyArray1<f64>>);

/// `(N_A, F_0)` of the chain `element` (one entry: a single element) at equal-length 1-d arrays
/// of biases, amplitudes and frequencies (broadcast in Python), in parallel without the GIL,
/// stoppable by `Ctrl-C`; at most [`dfstab::limits::SLOW_POINTS`] points unless `force` (each
/// point of a chain is a steady state).
#[pyfunction]
#[pyo3(signature = (element, bias, amplitude, w, force=false))]
pub(crate) fn biased_df_array<'py>(
    py: Python<'py>,
    element: Vec<PyRef<'py, PyElement>>,
    bias: PyReadonlyArray1<'py, f64>,
    amplitude: PyReadonlyArray1<'py, f64>,
    w: PyReadonlyArray1<'py, f64>,
    force: bool,
) -> PyResult<BiasedArrays<'py>> {
    let chain = crate::loops::chain_of(&element)?;
    let n = amplitude.len()?;
    let limit = match memoryless(&chain) {
        Some(_) => dfstab::limits::POINTS,
        None => dfstab::limits::SLOW_POINTS,
    };
    work(
        "biased_describing_function points",
        n as u128,
        limit,
        BYTES_PER_POINT,
        force,
    )?;
    let b: Vec<f64> = bias.as_array().iter().copied().collect();
    let a: Vec<f64> = amplitude.as_array().iter().copied().collect();
    let w: Vec<f64> = w.as_array().iter().copied().collect();
    if b.len() != n || w.len() != n {
        return Err(bad("w", "bias, amplitude and w must have as many values"));
    }
    let scale = match chain.engine() {
        Some(Element::Engine { beta_limit_deg, .. }) => beta_limit_deg.to_radians(),
        _ => 1.0,
    };
    let out = interruptible(py, || {
        (0..n)
            .into_par_iter()
            .map(|i| {
                dfstab::cancel::check()?;
                point(&chain, scale, b[i], a[i], w[i])
            })
            .collect::<Result<Vec<_>, Error>>()
    })?
    .map_err(err)?;
    let (ns, means): (Vec<Complex64>, Vec<f64>) = out.into_iter().unzip();
    Ok((ns.into_pyarray(py), means.into_pyarray(py)))
}
