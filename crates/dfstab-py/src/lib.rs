//! `dfstab._dfstab`: the native half of the Python package `dfstab` (PyO3 wrappers only).
//!
//! Every function here is a thin call into the library [`dfstab`]; the Python package
//! (`python/dfstab/__init__.py`) turns what they return into frozen dataclasses. Results cross the
//! boundary as the library's own serde structs, serialised to JSON (so a field of a Python result
//! is the same `f64` as the CLI's `--format json` prints, bit for bit: `serde_json` writes the
//! shortest round-tripping decimal and Python's `json` reads it back exactly), and time histories,
//! grids and describing-function values as numpy arrays.
//!
//! The GIL is released ([`Python::allow_threads`]) around every call that can take longer than a
//! millisecond: harmonic balance, continuation, simulations, orbits and array evaluations.
//!
//! Errors: [`dfstab::Error::InvalidParameter`], vehicle and loop-file errors become `ValueError`
//! (the message names the parameter), [`dfstab::Error::NoConvergence`] becomes
//! `dfstab.ConvergenceError` (a `RuntimeError`), other numerical failures `RuntimeError`.

use dfstab::balance::{self, ContinuationOptions, DfTable, SearchBox};
use dfstab::describing::EngineDf;
use dfstab::feedback::Loop;
use dfstab::labels::{BranchKind, BranchLabel, DfPoint};
use dfstab::nonlinearity::Element;
use dfstab::nonlinearity::Nonlinearity;
use dfstab::poly::Poly;
use dfstab::simulate::{self, InitialState, SimConfig, SimSettings};
use dfstab::tf::Tf;
use dfstab::vehicle::Vehicle;
use dfstab::verify;
use dfstab::Error;
use numpy::ndarray::Array2;
use numpy::{Complex64, IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use rayon::prelude::*;
use serde::Serialize;
use serde_json::{json, Value};

create_exception!(
    _dfstab,
    ConvergenceError,
    PyRuntimeError,
    "An iterative method of dfstab stopped without meeting its tolerance (the message says which)."
);

/// The library's error as the Python exception a user expects.
fn err(e: Error) -> PyErr {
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
        | Error::InputFile { .. }
        | Error::OverLimit { .. }
        | Error::OverMemory { .. } => PyValueError::new_err(e.to_string()),
        Error::NoConvergence { .. } => ConvergenceError::new_err(e.to_string()),
        Error::Numerical { .. } | Error::Context { .. } => PyRuntimeError::new_err(e.to_string()),
    }
}

fn to_json<T: Serialize>(v: &T) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| PyRuntimeError::new_err(format!("serialisation: {e}")))
}

fn bad(name: &str, detail: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("invalid parameter `{name}`: {detail}"))
}

/// Checks that every value is finite and `> 0`, and that there is at least one.
fn positive_array(name: &str, v: &[f64]) -> PyResult<()> {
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

fn finite(name: &str, x: f64) -> PyResult<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(bad(name, format!("= {x}: must be a finite number")))
    }
}

fn readonly_vec(name: &str, a: &PyReadonlyArray1<'_, f64>) -> PyResult<Vec<f64>> {
    let v: Vec<f64> = a.as_array().iter().copied().collect();
    positive_array(name, &v)?;
    Ok(v)
}

// -------------------------------------------------------------------------------------------------
// Nonlinear elements and their describing functions
// -------------------------------------------------------------------------------------------------

/// One nonlinear element ([`Element`]), built from its serde JSON (`{"kind": "static", "element":
/// {"kind": "saturation", ...}}`, `{"kind": "engine", ...}`, `{"kind": "rate-limit", ...}`).
#[pyclass(frozen, module = "dfstab._dfstab", name = "Element")]
struct PyElement {
    el: Element,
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

    /// The element as JSON.
    fn spec(&self) -> PyResult<String> {
        to_json(&self.el)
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
        df_value(&self.el, amplitude, w).map_err(err)
    }

    /// `N` at equal-length 1-d arrays of amplitudes and frequencies (broadcast in Python), in
    /// parallel, without the GIL.
    fn df_array<'py>(
        &self,
        py: Python<'py>,
        amplitude: PyReadonlyArray1<'py, f64>,
        w: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        let a = readonly_vec("amplitude", &amplitude)?;
        let w = readonly_vec("w", &w)?;
        if a.len() != w.len() {
            return Err(bad("w", "must have as many values as amplitude"));
        }
        let el = self.el;
        let out = py
            .allow_threads(|| {
                let f = |(x, y): (&f64, &f64)| df_value(&el, *x, *y);
                if a.len() >= 64 && matches!(el, Element::Engine { .. }) {
                    a.par_iter().zip(w.par_iter()).map(f).collect()
                } else {
                    a.iter().zip(w.iter()).map(f).collect::<Result<Vec<_>, _>>()
                }
            })
            .map_err(err)?;
        Ok(out.into_pyarray(py))
    }

    /// The static element's output along a sequence of inputs, starting from `previous` (the
    /// memory of hysteresis and backlash).
    fn output<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray1<'py, f64>,
        previous: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let Element::Static { element } = self.el else {
            return Err(PyValueError::new_err(
                "only static elements have an output map y(x)",
            ));
        };
        let mut prev = previous;
        let mut out = Vec::with_capacity(x.len()?);
        for &xi in x.as_array().iter() {
            prev = element.output(finite("x", xi)?, prev).map_err(err)?;
            out.push(prev);
        }
        Ok(out.into_pyarray(py))
    }
}

/// A describing function given by a Python object with a `describing_function(A)` method (a
/// python-control `DescribingFunctionNonlinearity`): amplitude only, one branch. It is called with
/// the GIL held, one call at a time (from whichever of dfstab's worker threads needs it), and its
/// values are cached per amplitude, so the harmonic-balance grid calls it once per amplitude node.
struct PyDf {
    obj: Py<PyAny>,
    cache: std::sync::Mutex<std::collections::HashMap<u64, Complex64>>,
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

// -------------------------------------------------------------------------------------------------
// Vehicles
// -------------------------------------------------------------------------------------------------

/// The paper's Appendix B vehicle (`max-q`) as JSON.
#[pyfunction]
fn vehicle_max_q() -> PyResult<String> {
    to_json(&Vehicle::max_q())
}

/// A vehicle from the text of a vehicle TOML file, as JSON (checked).
#[pyfunction]
fn vehicle_from_toml(text: &str) -> PyResult<String> {
    to_json(&Vehicle::from_toml_str(text).map_err(err)?)
}

/// A vehicle's plant `theta/gamma = A/C` as (num, den), descending powers.
#[pyfunction]
fn vehicle_plant(vehicle: &str) -> PyResult<(Vec<f64>, Vec<f64>)> {
    let v = parse_vehicle(vehicle)?;
    let tf = v.plant().map_err(err)?;
    Ok((descending(&tf.num), descending(&tf.den)))
}

fn parse_vehicle(json: &str) -> PyResult<Vehicle> {
    let v: Vehicle = serde_json::from_str(json)
        .map_err(|e| PyValueError::new_err(format!("invalid vehicle: {e}")))?;
    v.validate().map_err(err)?;
    Ok(v)
}

fn descending(p: &Poly) -> Vec<f64> {
    let mut c = p.coeffs().to_vec();
    if c.is_empty() {
        c.push(0.0);
    }
    c.reverse();
    c
}

fn ascending(name: &str, c: &[f64]) -> PyResult<Poly> {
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

// -------------------------------------------------------------------------------------------------
// The loop
// -------------------------------------------------------------------------------------------------

/// The paper's loop with its parameters, analysed exactly as the CLI does without `--loop`.
#[derive(Clone)]
struct Lester {
    vehicle: Vehicle,
    a0: f64,
    a1: f64,
    xi: f64,
    wn: f64,
    beta_limit_deg: f64,
}

impl Lester {
    fn config(&self, t_end: f64) -> SimConfig {
        let mut c = SimConfig::new(self.xi, self.wn, self.a0, self.a1);
        c.vehicle = self.vehicle.clone();
        c.beta_limit_deg = self.beta_limit_deg;
        c.t_end = t_end;
        c
    }
}

/// A feedback loop (the library's [`Loop`]); for [`Loop::lester`] loops also the paper's
/// parameters, so that every analysis takes the CLI's paper path and its numbers equal the CLI's.
#[pyclass(frozen, module = "dfstab._dfstab", name = "Core")]
struct Core {
    lp: Loop,
    lester: Option<Lester>,
    /// A Python describing function in place of the loop's element (harmonic balance only).
    pydf: Option<std::sync::Arc<PyDf>>,
}

/// The initial state of a general-loop run: `x0` for the linear states (default 0.01 in the first,
/// as the CLI), the element's states at rest.
fn general_initial(tl: &dfstab::time::TimeLoop, x0: Option<Vec<f64>>) -> PyResult<Vec<f64>> {
    let mut init = vec![0.0; tl.state_len()];
    match x0 {
        None => init[0] = 0.01,
        Some(v) => {
            if v.len() != tl.order() {
                return Err(bad(
                    "x0",
                    format!(
                        "has {} values; the loop's linear part has {} states",
                        v.len(),
                        tl.order()
                    ),
                ));
            }
            for (i, x) in v.iter().enumerate() {
                finite(&format!("x0[{i}]"), *x)?;
            }
            init[..tl.order()].copy_from_slice(&v);
        }
    }
    Ok(init)
}

/// The start of a paper-loop run.
#[derive(Clone, Copy)]
struct Start {
    initial: InitialState,
    near_cycle: Option<(f64, f64)>,
}

impl Start {
    fn initial(&self, cfg: &SimConfig) -> Result<InitialState, Error> {
        match self.near_cycle {
            Some((s, w)) => simulate::near_cycle_initial(cfg, s, w),
            None => Ok(self.initial),
        }
    }
}

fn rows_2d(rows: Vec<Vec<f64>>, width: usize) -> PyResult<Array2<f64>> {
    let n = rows.len();
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    Array2::from_shape_vec((n, width), flat)
        .map_err(|e| PyRuntimeError::new_err(format!("history shape: {e}")))
}

type History<'py> = (
    String,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
);

#[pymethods]
impl Core {
    /// The paper's loop (eqs. (1)-(6)).
    #[staticmethod]
    fn lester(
        vehicle: &str,
        a0: f64,
        a1: f64,
        xi: f64,
        wn: f64,
        beta_limit_deg: f64,
    ) -> PyResult<Self> {
        let vehicle = parse_vehicle(vehicle)?;
        finite("a1", a1)?;
        let lp = Loop::lester(&vehicle, a0, a1, xi, wn, beta_limit_deg).map_err(err)?;
        Ok(Core {
            lp,
            pydf: None,
            lester: Some(Lester {
                vehicle,
                a0,
                a1,
                xi,
                wn,
                beta_limit_deg,
            }),
        })
    }

    /// `L = k num/den` (descending coefficients) with `element`.
    #[staticmethod]
    fn siso(
        num: Vec<f64>,
        den: Vec<f64>,
        element: &PyElement,
        gain_name: &str,
        k: f64,
    ) -> PyResult<Self> {
        let tf = Tf::new(ascending("num", &num)?, ascending("den", &den)?).map_err(err)?;
        let lp = Loop::siso(&tf, element.el, gain_name, finite(gain_name, k)?).map_err(err)?;
        Ok(Core {
            lp,
            lester: None,
            pydf: None,
        })
    }

    /// `L = k num/den` with a Python object's `describing_function(A)` as the nonlinearity
    /// (harmonic balance and boundaries only; the search box is that of a unit saturation).
    #[staticmethod]
    fn siso_python(
        num: Vec<f64>,
        den: Vec<f64>,
        obj: Py<PyAny>,
        gain_name: &str,
        k: f64,
    ) -> PyResult<Self> {
        let tf = Tf::new(ascending("num", &num)?, ascending("den", &den)?).map_err(err)?;
        let placeholder = Element::Static {
            element: dfstab::statics::StaticNonlinearity::Saturation {
                slope: 1.0,
                breakpoint: 1.0,
            },
        };
        let lp = Loop::siso(&tf, placeholder, gain_name, finite(gain_name, k)?).map_err(err)?;
        Ok(Core {
            lp,
            lester: None,
            pydf: Some(std::sync::Arc::new(PyDf {
                obj,
                cache: Default::default(),
            })),
        })
    }

    /// Whether the nonlinearity is a Python object (harmonic balance only).
    fn is_python(&self) -> bool {
        self.pydf.is_some()
    }

    /// The loop of a loop file (the CLI's `--loop FILE`).
    #[staticmethod]
    fn from_toml(path: &str) -> PyResult<Self> {
        let spec = dfstab::loopfile::read(std::path::Path::new(path)).map_err(err)?;
        let lp = spec.build().map_err(err)?;
        Ok(Core {
            lp,
            lester: None,
            pydf: None,
        })
    }

    /// The same loop at another value of its gain.
    fn with_gain(&self, k: f64) -> PyResult<Self> {
        let k = finite(&self.lp.gain.name, k)?;
        Ok(Core {
            lp: self.lp.with_gain(k),
            lester: self.lester.clone().map(|l| Lester { a1: k, ..l }),
            pydf: self.pydf.clone(),
        })
    }

    /// What the loop is, as JSON.
    fn info(&self) -> PyResult<String> {
        let l = &self.lp;
        let df = l.describing(false).ok();
        to_json(&json!({
            "gain_name": l.gain.name,
            "gain": l.gain.value,
            "a0": l.a0,
            "element": l.element,
            "order": l.linear.transfer_function().den.degree(),
            "scale": df.map_or(1.0, |d| d.beta_limit_rad()),
            "lester": self.lester.as_ref().map(|p| json!({
                "vehicle": p.vehicle, "a0": p.a0, "a1": p.a1, "xi": p.xi, "wn": p.wn,
                "beta_limit_deg": p.beta_limit_deg,
            })),
        }))
    }

    /// The linear part `L(s)` at the loop's gain as (num, den), descending powers.
    fn linear_part(&self) -> (Vec<f64>, Vec<f64>) {
        let tf = self.lp.linear.transfer_function();
        (descending(&tf.num), descending(&tf.den))
    }

    /// `L(jw)` at the loop's gain.
    fn l_jw<'py>(
        &self,
        py: Python<'py>,
        w: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        let w = readonly_vec("w", &w)?;
        let v: Vec<Complex64> = w.iter().map(|&x| self.lp.l_jw(x)).collect();
        Ok(v.into_pyarray(py))
    }

    /// Limit cycles and verdict at the loop's gain, as JSON. The search box is the loop's
    /// ([`Loop::search_box`]; the paper's for the paper's loop) with any of `sigma_min`,
    /// `sigma_max`, `n_sigma`, `w_min`, `w_max`, `n_w` replaced.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (every_branch, sigma_min=None, sigma_max=None, n_sigma=None, w_min=None, w_max=None, n_w=None))]
    fn limit_cycles(
        &self,
        py: Python<'_>,
        every_branch: bool,
        sigma_min: Option<f64>,
        sigma_max: Option<f64>,
        n_sigma: Option<usize>,
        w_min: Option<f64>,
        w_max: Option<f64>,
        n_w: Option<usize>,
    ) -> PyResult<String> {
        let mut bx = if self.lester.is_some() {
            SearchBox::default()
        } else {
            self.lp.search_box()
        };
        bx.sigma_min = sigma_min.unwrap_or(bx.sigma_min);
        bx.sigma_max = sigma_max.unwrap_or(bx.sigma_max);
        bx.n_sigma = n_sigma.unwrap_or(bx.n_sigma);
        bx.w_min = w_min.unwrap_or(bx.w_min);
        bx.w_max = w_max.unwrap_or(bx.w_max);
        bx.n_w = n_w.unwrap_or(bx.n_w);
        bx.validate().map_err(err)?;
        let v: Value = py
            .allow_threads(|| -> Result<Value, Error> {
                if let Some(p) = &self.lester {
                    // The CLI's `limit-cycles` path, to the bit.
                    let plant = p.vehicle.plant()?;
                    let mut nl = EngineDf::new(p.xi, p.wn, p.beta_limit_deg)?;
                    if every_branch {
                        nl = nl.with_every_branch();
                    }
                    let table = DfTable::new(&nl, bx)?;
                    let c = balance::case(&table, &plant, p.xi, p.wn, p.a0, p.a1)?;
                    Ok(json!({
                        "gain": c.a1,
                        "linearly_stable": c.linearly_stable,
                        "verdict": c.verdict,
                        "cycles": c.limit_cycles.cycles,
                        "candidates": c.limit_cycles.candidates,
                        "unconverged": c.limit_cycles.unconverged,
                    }))
                } else if let Some(nl) = &self.pydf {
                    let table = DfTable::new(nl.as_ref(), bx)?;
                    let lc = balance::limit_cycles(&table, &self.lp.linear)?;
                    let verdict = balance::verdict(&lc.cycles, false);
                    Ok(json!({
                        "gain": self.lp.linear.k,
                        "linearly_stable": Value::Null,
                        "verdict": verdict,
                        "cycles": lc.cycles,
                        "candidates": lc.candidates,
                        "unconverged": lc.unconverged,
                    }))
                } else {
                    let c = self.lp.case(bx, every_branch)?;
                    Ok(json!({
                        "gain": c.gain,
                        "linearly_stable": c.linearly_stable,
                        "verdict": c.verdict,
                        "cycles": c.limit_cycles.cycles,
                        "candidates": c.limit_cycles.candidates,
                        "unconverged": c.limit_cycles.unconverged,
                    }))
                }
            })
            .map_err(err)?;
        to_json(&v)
    }

    /// The boundary branches along the gain up to `gain_max`, as JSON.
    fn boundaries(&self, py: Python<'_>, gain_max: f64) -> PyResult<String> {
        if !(gain_max.is_finite() && gain_max > 0.0) {
            return Err(bad(
                &self.lp.gain.name,
                format!("largest value {gain_max}: must be a finite number > 0"),
            ));
        }
        let opts = ContinuationOptions {
            a1_max: gain_max,
            ..ContinuationOptions::default()
        };
        let v: Value = py
            .allow_threads(|| -> Result<Value, Error> {
                if let Some(p) = &self.lester {
                    // The CLI's `boundaries` path.
                    let plant = p.vehicle.plant()?;
                    let (xi, bl) = (p.xi, p.beta_limit_deg);
                    let curves = balance::boundaries(
                        |wn| EngineDf::new(xi, wn, bl),
                        &plant,
                        xi,
                        &[p.a0],
                        &[p.wn],
                        SearchBox::default(),
                        &opts,
                        &|| {},
                    )?;
                    let c = curves.into_iter().next().ok_or(Error::Numerical {
                        what: "boundaries",
                        detail: "no curve".into(),
                    })?;
                    Ok(json!({"branches": c.branches, "linear": c.linear_a1}))
                } else if let Some(nl) = &self.pydf {
                    let table = DfTable::new(nl.as_ref(), self.lp.search_box())?;
                    let (branches, linear) =
                        balance::boundary_branches(&table, &self.lp.linear, &[], &opts)?;
                    Ok(json!({"branches": branches, "linear": linear}))
                } else {
                    let (branches, linear) = self.lp.boundaries(&opts, false)?;
                    Ok(json!({"branches": branches, "linear": linear}))
                }
            })
            .map_err(err)?;
        to_json(&v)
    }

    /// The exact stable gains of the linearised loop, as JSON.
    fn linear_stability(&self, py: Python<'_>) -> PyResult<String> {
        self.no_python("linear stability")?;
        let g = py.allow_threads(|| self.lp.stable_gains()).map_err(err)?;
        to_json(&g)
    }

    /// One run of the paper's loop: (result JSON, t, states [y', theta, theta', beta, beta'],
    /// extra [beta_c, on_stop]).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (t_end, theta0_deg, theta_dot0_deg_s, beta0_deg, beta_dot0_deg_s, y_dot0, near_cycle, sample_dt))]
    fn simulate_lester<'py>(
        &self,
        py: Python<'py>,
        t_end: f64,
        theta0_deg: f64,
        theta_dot0_deg_s: f64,
        beta0_deg: f64,
        beta_dot0_deg_s: f64,
        y_dot0: f64,
        near_cycle: Option<(f64, f64)>,
        sample_dt: Option<f64>,
    ) -> PyResult<History<'py>> {
        let p = self.lester_params()?;
        let start = self.start(
            theta0_deg,
            theta_dot0_deg_s,
            beta0_deg,
            beta_dot0_deg_s,
            y_dot0,
            near_cycle,
        )?;
        let sim = py
            .allow_threads(|| -> Result<_, Error> {
                let mut cfg = p.config(t_end);
                cfg.settings = SimSettings {
                    sample_dt,
                    ..SimSettings::default()
                };
                cfg.initial = start.initial(&cfg)?;
                simulate::simulate(&cfg)
            })
            .map_err(err)?;
        let t: Vec<f64> = sim.history.iter().map(|s| s.t).collect();
        let states: Vec<Vec<f64>> = sim.history.iter().map(|s| s.state.to_vec()).collect();
        let extra: Vec<Vec<f64>> = sim
            .history
            .iter()
            .map(|s| vec![s.beta_c, if s.on_stop { 1.0 } else { 0.0 }])
            .collect();
        Ok((
            to_json(&sim.result)?,
            t.into_pyarray(py),
            rows_2d(states, 5)?.into_pyarray(py),
            rows_2d(extra, 2)?.into_pyarray(py),
        ))
    }

    /// One run of a general loop: (result JSON, t, states, extra [e, u]).
    #[pyo3(signature = (t_end, x0, sample_dt))]
    fn simulate_general<'py>(
        &self,
        py: Python<'py>,
        t_end: f64,
        x0: Option<Vec<f64>>,
        sample_dt: Option<f64>,
    ) -> PyResult<History<'py>> {
        self.no_python("the time domain")?;
        let tl = self.lp.time_loop().map_err(err)?;
        let init = general_initial(&tl, x0)?;
        let settings = dfstab::time::sim::TimeSimSettings {
            sample_dt,
            ..Default::default()
        };
        let run = py
            .allow_threads(|| dfstab::time::sim::simulate(&tl, &init, t_end, &settings))
            .map_err(err)?;
        let width = tl.state_len();
        let t: Vec<f64> = run.history.iter().map(|s| s.t).collect();
        let states: Vec<Vec<f64>> = run.history.iter().map(|s| s.state.clone()).collect();
        let extra: Vec<Vec<f64>> = run.history.iter().map(|s| vec![s.e, s.u]).collect();
        Ok((
            to_json(&run.result)?,
            t.into_pyarray(py),
            rows_2d(states, width)?.into_pyarray(py),
            rows_2d(extra, 2)?.into_pyarray(py),
        ))
    }

    /// The exact periodic orbit near a run of the paper's loop (the CLI's `orbit`), as JSON.
    #[pyo3(signature = (t_end, theta0_deg, near_cycle, tol, rtol))]
    fn orbit_lester(
        &self,
        py: Python<'_>,
        t_end: f64,
        theta0_deg: f64,
        near_cycle: Option<(f64, f64)>,
        tol: f64,
        rtol: f64,
    ) -> PyResult<String> {
        let p = self.lester_params()?;
        let start = self.start(theta0_deg, 0.0, 0.0, 0.0, 0.0, near_cycle)?;
        dfstab::error::require_positive("tol", tol).map_err(err)?;
        dfstab::error::require_positive("rtol", rtol).map_err(err)?;
        let o = py
            .allow_threads(|| -> Result<_, Error> {
                let mut cfg = p.config(t_end);
                cfg.initial = start.initial(&cfg)?;
                let run = simulate::simulate(&cfg)?;
                let settings = dfstab::orbit::OrbitSettings {
                    tol,
                    rtol,
                    ..Default::default()
                };
                dfstab::orbit::orbit_from_run(&cfg, &run, &settings)
            })
            .map_err(err)?;
        to_json(&o)
    }

    /// The exact periodic orbit near a run of a general loop (the CLI's `orbit --loop`), as JSON.
    #[pyo3(signature = (t_end, x0))]
    fn orbit_general(&self, py: Python<'_>, t_end: f64, x0: Option<Vec<f64>>) -> PyResult<String> {
        self.no_python("the time domain")?;
        let tl = self.lp.time_loop().map_err(err)?;
        let init = general_initial(&tl, x0)?;
        let o = py
            .allow_threads(|| -> Result<_, Error> {
                let settings = dfstab::time::sim::TimeSimSettings::default();
                let run = dfstab::time::sim::simulate(&tl, &init, t_end, &settings)?;
                dfstab::time::orbit::orbit_from_run(
                    &tl,
                    &run,
                    &dfstab::orbit::OrbitSettings::default(),
                )
            })
            .map_err(err)?;
        to_json(&o)
    }

    /// Every limit cycle harmonic balance predicts at the rate gains `a1s`, checked by simulation
    /// and exact orbits (the CLI's `verify --a1`), as JSON rows.
    fn verify(&self, py: Python<'_>, a1s: Vec<f64>, t_end: f64) -> PyResult<String> {
        let p = self.lester_params()?;
        positive_array("a1", &a1s)?;
        let rows = py
            .allow_threads(|| {
                let mut base = p.config(t_end);
                base.a1 = 0.0;
                verify::verify_balance(&base, &a1s, &verify::VerifySettings::default())
            })
            .map_err(err)?;
        to_json(&rows)
    }
}

impl Core {
    fn no_python(&self, what: &str) -> PyResult<()> {
        if self.pydf.is_some() {
            return Err(PyValueError::new_err(format!(
                "invalid parameter `nonlinearity`: {what} needs a dfstab element (a Python \
                 describing function serves harmonic balance only)"
            )));
        }
        Ok(())
    }

    fn lester_params(&self) -> PyResult<Lester> {
        self.lester.clone().ok_or_else(|| {
            PyValueError::new_err("this analysis needs the paper's loop (Loop.lester)")
        })
    }

    fn start(
        &self,
        theta0_deg: f64,
        theta_dot0_deg_s: f64,
        beta0_deg: f64,
        beta_dot0_deg_s: f64,
        y_dot0: f64,
        near_cycle: Option<(f64, f64)>,
    ) -> PyResult<Start> {
        if let Some((s, w)) = near_cycle {
            if !(s.is_finite() && s > 0.0) {
                return Err(bad("near_cycle", format!("sigma = {s}: must be > 0")));
            }
            if !(w.is_finite() && w > 0.0) {
                return Err(bad("near_cycle", format!("w = {w}: must be > 0")));
            }
        }
        Ok(Start {
            initial: InitialState {
                y_dot: finite("y_dot0", y_dot0)?,
                theta_deg: finite("theta0_deg", theta0_deg)?,
                theta_dot_deg_s: finite("theta_dot0_deg_s", theta_dot0_deg_s)?,
                beta_deg: finite("beta0_deg", beta0_deg)?,
                beta_dot_deg_s: finite("beta_dot0_deg_s", beta_dot0_deg_s)?,
            },
            near_cycle,
        })
    }
}

/// The describing function of the paper's engine (every coexisting branch, JSON) at one point:
/// `sigma`, `w` rad/s.
#[pyfunction]
fn engine_branches(
    py: Python<'_>,
    xi: f64,
    wn: f64,
    beta_limit_deg: f64,
    sigma: f64,
    w: f64,
) -> PyResult<String> {
    let nl = EngineDf::new(xi, wn, beta_limit_deg)
        .map_err(err)?
        .with_every_branch();
    positive_array("amplitude", &[sigma])?;
    positive_array("w", &[w])?;
    let b = py.allow_threads(|| nl.branches(sigma, w)).map_err(err)?;
    to_json(&b)
}

/// The native module.
#[pymodule]
fn _dfstab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ConvergenceError", m.py().get_type::<ConvergenceError>())?;
    m.add_class::<PyElement>()?;
    m.add_class::<Core>()?;
    m.add_function(wrap_pyfunction!(vehicle_max_q, m)?)?;
    m.add_function(wrap_pyfunction!(vehicle_from_toml, m)?)?;
    m.add_function(wrap_pyfunction!(vehicle_plant, m)?)?;
    m.add_function(wrap_pyfunction!(engine_branches, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
