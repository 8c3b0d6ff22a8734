//! The nonlinear elements ([`Element`]) and their describing functions, a Python object's
//! describing function as a [`Nonlinearity`], and the engine's coexisting branches at one point.

use dfstab::describing::EngineDf;
use dfstab::labels::{BranchKind, BranchLabel, DfPoint};
use dfstab::nonlinearity::Element;
use dfstab::nonlinearity::Nonlinearity;
use dfstab::Error;
use numpy::{Complex64, IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;

use crate::bridge::to_py;
use crate::run::{guarded, interruptible};
use crate::{bad, err, finite, positive_array, readonly_vec, work};

/// Memory per describing-function point: the complex result and the two inputs, twice (Rust and
/// numpy), about.
const BYTES_PER_POINT: u128 = 64;

/// One nonlinear element ([`Element`]), built from its serde JSON (`{"kind": "static", "element":
/// {"kind": "saturation", ...}}`, `{"kind": "engine", ...}`, `{"kind": "rate-limit", ...}`).
#[pyclass(frozen, module = "dfstab._dfstab", name = "Element")]
pub(crate) struct PyElement {
    pub(crate) el: Element,
}

/// `N` of `el` at `amplitude` (`sigma` for the engine) and `w` rad/s: NaN where it does not exist
/// (no period-one steady state of the engine; a relay with hysteresis that never switches).
fn df_value(el: &Element, amplitude: f64, w: f64) -> Result<Complex64, Error> {
    let nan = Complex64::new(f64::NAN, f64::NAN);
    match *el {
        Element::Static { element } => {
            if let dfstab::statics::StaticNonlinearity::RelayHysteresis { half_width, .. } = element
            {
                if amplitude > 0.0 && amplitude < half_width {
                    return Ok(nan);
                }
            }
            element.describing_function(amplitude)
        }
        Element::Engine {
            xi,
            wn,
            beta_limit_deg,
            ..
        } => match dfstab::describing::describing_function(xi, w / wn, amplitude, beta_limit_deg) {
            Ok(d) => Ok(d.n()),
            Err(Error::NoConvergence { .. }) => Ok(nan),
            Err(e) => Err(e),
        },
        Element::RateLimit { rate } => {
            dfstab::ratelimit::RateLimiter::new(rate)?.describing_function(amplitude, w)
        }
    }
}

#[pymethods]
impl PyElement {
    #[new]
    fn new(spec: &str) -> PyResult<Self> {
        let el: Element = serde_json::from_str(spec)
            .map_err(|e| PyValueError::new_err(format!("invalid element: {e}")))?;
        el.validate().map_err(err)?;
        Ok(PyElement { el })
    }

    /// The element as the library describes it (a dict-like record).
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.el)
    }

    /// Whether the describing function depends on the frequency (the engine).
    fn frequency_dependent(&self) -> bool {
        matches!(self.el, Element::Engine { .. })
    }

    /// The amplitude scale: `beta_l` in rad for the engine, 1 otherwise.
    fn scale(&self) -> f64 {
        match self.el {
            Element::Engine { beta_limit_deg, .. } => beta_limit_deg.to_radians(),
            _ => 1.0,
        }
    }

    /// `N(amplitude, w)` at one point (no GIL release: a few microseconds at most for statics).
    fn df(&self, amplitude: f64, w: f64) -> PyResult<Complex64> {
        if !(amplitude.is_finite() && amplitude > 0.0) {
            return Err(bad(
                "amplitude",
                format!("= {amplitude}: must be a finite number > 0"),
            ));
        }
        if !(w.is_finite() && w > 0.0) {
            return Err(bad("w", format!("= {w}: must be a finite number > 0")));
        }
        guarded(|| df_value(&self.el, amplitude, w).map_err(err))
    }

    /// `N` at equal-length 1-d arrays of amplitudes and frequencies (broadcast in Python), in
    /// parallel, without the GIL, stoppable by `Ctrl-C`; at most
    /// [`dfstab::limits::POINTS`] points unless `force`.
    #[pyo3(signature = (amplitude, w, force=false))]
    fn df_array<'py>(
        &self,
        py: Python<'py>,
        amplitude: PyReadonlyArray1<'py, f64>,
        w: PyReadonlyArray1<'py, f64>,
        force: bool,
    ) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        work(
            "describing_function points",
            amplitude.len()? as u128,
            dfstab::limits::POINTS,
            BYTES_PER_POINT,
            force,
        )?;
        let a = readonly_vec("amplitude", &amplitude)?;
        let w = readonly_vec("w", &w)?;
        if a.len() != w.len() {
            return Err(bad("w", "must have as many values as amplitude"));
        }
        let el = self.el;
        let out = interruptible(py, || {
            let f = |(x, y): (&f64, &f64)| {
                dfstab::cancel::check()?;
                df_value(&el, *x, *y)
            };
            if a.len() >= 64 && matches!(el, Element::Engine { .. }) {
                a.par_iter().zip(w.par_iter()).map(f).collect()
            } else {
                a.iter().zip(w.iter()).map(f).collect::<Result<Vec<_>, _>>()
            }
        })?
        .map_err(err)?;
        Ok(out.into_pyarray(py))
    }

    /// The static element's output along a sequence of inputs, starting from `previous` (the
    /// memory of hysteresis and backlash); at most [`dfstab::limits::POINTS`] inputs unless
    /// `force`.
    #[pyo3(signature = (x, previous, force=false))]
    fn output<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray1<'py, f64>,
        previous: f64,
        force: bool,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        work(
            "element output points",
            x.len()? as u128,
            dfstab::limits::POINTS,
            8,
            force,
        )?;
        let previous = finite("previous", previous)?;
        let Element::Static { element } = self.el else {
            return Err(PyValueError::new_err(
                "only static elements have an output map y(x)",
            ));
        };
        let mut prev = previous;
        let mut out = Vec::with_capacity(x.len()?);
        for (i, &xi) in x.as_array().iter().enumerate() {
            prev = guarded(|| {
                element
                    .output(finite(&format!("x[{i}]"), xi)?, prev)
                    .map_err(err)
            })?;
            out.push(prev);
        }
        Ok(out.into_pyarray(py))
    }
}

/// A describing function given by a Python object with a `describing_function(A)` method (a
/// python-control `DescribingFunctionNonlinearity`): amplitude only, one branch. It is called with
/// the GIL held, one call at a time (from whichever of dfstab's worker threads needs it), and its
/// values are cached per amplitude, so the harmonic-balance grid calls it once per amplitude node.
pub(crate) struct PyDf {
    pub(crate) obj: Py<PyAny>,
    pub(crate) cache: std::sync::Mutex<std::collections::HashMap<u64, Complex64>>,
}

impl Nonlinearity for PyDf {
    fn branches(&self, sigma: f64, _w: f64) -> Result<Vec<DfPoint>, Error> {
        let key = sigma.to_bits();
        if let Some(n) = self.cache.lock().ok().and_then(|c| c.get(&key).copied()) {
            return Ok(vec![DfPoint {
                n,
                branch: BranchLabel::of(BranchKind::Python),
                attracting: true,
            }]);
        }
        let n = Python::with_gil(|py| -> PyResult<Complex64> {
            let r = self.obj.call_method1(py, "describing_function", (sigma,))?;
            r.extract::<Complex64>(py)
        })
        .map_err(|e| Error::Numerical {
            what: "python describing function",
            detail: e.to_string(),
        })?;
        if let Ok(mut c) = self.cache.lock() {
            c.insert(key, n);
        }
        if !(n.re.is_finite() && n.im.is_finite()) {
            return Ok(Vec::new());
        }
        Ok(vec![DfPoint {
            n,
            branch: BranchLabel::of(BranchKind::Python),
            attracting: true,
        }])
    }

    fn harmonics(
        &self,
        _sigma: f64,
        _w: f64,
        _branch: &BranchLabel,
        _k_max: usize,
    ) -> Result<Option<Vec<f64>>, Error> {
        Ok(None)
    }

    fn beta_limit_rad(&self) -> f64 {
        1.0
    }
}

/// The describing function of the paper's engine (every coexisting branch) at one point:
/// `sigma`, `w` rad/s.
#[pyfunction]
pub(crate) fn engine_branches<'py>(
    py: Python<'py>,
    xi: f64,
    wn: f64,
    beta_limit_deg: f64,
    sigma: f64,
    w: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let nl = EngineDf::new(xi, wn, beta_limit_deg)
        .map_err(err)?
        .with_every_branch();
    positive_array("amplitude", &[sigma])?;
    positive_array("w", &[w])?;
    let b = interruptible(py, || nl.branches(sigma, w))?.map_err(err)?;
    to_py(py, &b)
}
