//! The loop (`Core`): the paper's loop or any SISO loop, and every analysis of it, each
//! returning the library's result as records ([`crate::bridge`]).

use dfstab::balance::{self, DfTable};
use dfstab::feedback::{Loop, LoopCase};
use dfstab::nonlinearity::Element;
use dfstab::nonlinearity::Nonlinearity;
use dfstab::tf::Tf;
use dfstab::time::start::RunStart;
use dfstab::vehicle::Vehicle;
use dfstab::verify;
use dfstab::Error;
use numpy::ndarray::Array2;
use numpy::{Complex64, IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use serde::Serialize;
use serde_json::json;

use crate::bridge::{to_py, to_py_named};
use crate::run::{guarded, interruptible};
use crate::{
    ascending, bad, descending, err, finite, parse_vehicle, positive_array, readonly_vec, work,
};

use crate::element::{PyDf, PyElement};
use crate::reports::write_in_process;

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

/// A feedback loop (the library's [`Loop`]); for [`Loop::lester`] loops also the paper's
/// parameters, so that every analysis takes the CLI's paper path and its numbers equal the CLI's.
#[pyclass(frozen, module = "dfstab._dfstab", name = "Core")]
pub(crate) struct Core {
    pub(crate) lp: Loop,
    lester: Option<Lester>,
    /// A Python describing function in place of the loop's element (harmonic balance only).
    pub(crate) pydf: Option<std::sync::Arc<PyDf>>,
}

fn rows_2d(rows: Vec<Vec<f64>>, width: usize) -> PyResult<Array2<f64>> {
    let n = rows.len();
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    Array2::from_shape_vec((n, width), flat)
        .map_err(|e| PyRuntimeError::new_err(format!("history shape: {e}")))
}

type History<'py> = (
    Bound<'py, PyAny>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Vec<String>,
);

impl Core {
    /// A loop built by the library (no paper parameters, no Python describing function).
    pub(crate) fn of_loop(lp: Loop) -> Self {
        Core {
            lp,
            lester: None,
            pydf: None,
        }
    }
}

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
        let lp = guarded(|| Loop::lester(&vehicle, a0, a1, xi, wn, beta_limit_deg).map_err(err))?;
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

    /// `L = k num/den` (descending coefficients) with the chain `element` (one entry: a single
    /// element).
    #[staticmethod]
    fn siso(
        num: Vec<f64>,
        den: Vec<f64>,
        element: Vec<PyRef<'_, PyElement>>,
        gain_name: &str,
        k: f64,
    ) -> PyResult<Self> {
        let k = finite(gain_name, k)?;
        let lp = guarded(|| {
            let tf = Tf::new(ascending("num", &num)?, ascending("den", &den)?).map_err(err)?;
            Loop::siso(&tf, chain_of(&element)?, gain_name, k).map_err(err)
        })?;
        Ok(Core {
            lp,
            lester: None,
            pydf: None,
        })
    }

    /// `L = k (C (sI - A)^-1 B + D)` with `element`: the time domain runs on the states of
    /// `(A, B, C, D)` (`a` by rows), so `x0` is in the user's coordinates.
    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    fn state_space(
        a: Vec<Vec<f64>>,
        b: Vec<f64>,
        c: Vec<f64>,
        d: f64,
        element: Vec<PyRef<'_, PyElement>>,
        gain_name: &str,
        k: f64,
    ) -> PyResult<Self> {
        let n = a.len();
        if let Some((i, r)) = a.iter().enumerate().find(|(_, r)| r.len() != n) {
            return Err(bad(
                "a",
                format!("row {i} has {} entries; a must be {n} x {n}", r.len()),
            ));
        }
        for (name, v) in [("b", &b), ("c", &c)] {
            if v.len() != n {
                return Err(bad(
                    name,
                    format!(
                        "has {} entries; it must have {n}, one per row of a",
                        v.len()
                    ),
                ));
            }
        }
        let (d, k) = (finite("d", d)?, finite(gain_name, k)?);
        let chain = chain_of(&element)?;
        let lp = guarded(|| {
            let ss = dfstab::lti::StateSpace::new(
                nalgebra::DMatrix::from_fn(n, n, |i, j| a[i][j]),
                nalgebra::DVector::from_vec(b),
                nalgebra::DVector::from_vec(c),
                d,
            )
            .map_err(err)?;
            Loop::from_state_space(&ss, chain.clone(), gain_name, k).map_err(err)
        })?;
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
        let k = finite(gain_name, k)?;
        let tf =
            guarded(|| Tf::new(ascending("num", &num)?, ascending("den", &den)?).map_err(err))?;
        let placeholder = Element::Static {
            element: dfstab::statics::StaticNonlinearity::Saturation {
                slope: 1.0,
                breakpoint: 1.0,
            },
        };
        let lp = guarded(|| Loop::siso(&tf, placeholder, gain_name, k).map_err(err))?;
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
        let lp = guarded(|| {
            let spec = dfstab::loopfile::read(std::path::Path::new(path)).map_err(err)?;
            spec.build().map_err(err)
        })?;
        Ok(Core {
            lp,
            lester: None,
            pydf: None,
        })
    }

    /// The same loop with a pure delay `tau` (s) between the element's output and `L(s)`.
    fn with_delay(&self, tau: f64) -> PyResult<Self> {
        Ok(Core {
            lp: self.lp.with_delay(tau).map_err(err)?,
            lester: self.lester.clone(),
            pydf: self.pydf.clone(),
        })
    }

    /// The same loop with the user's initial history of its delayed signal (input units; rad of
    /// the engine command for vehicle loops): samples `(t, v)`, interpolated piecewise linearly
    /// ([`dfstab::initial_history`]), or, with `f`, the callable sampled by
    /// [`dfstab::initial_history::HistorySamples::from_fn`] (called here, with the GIL, before
    /// any run: no callback during the integration). Checked by the library (`history`).
    #[pyo3(signature = (t=None, v=None, f=None))]
    fn with_history(
        &self,
        py: Python<'_>,
        t: Option<Vec<f64>>,
        v: Option<Vec<f64>>,
        f: Option<Py<PyAny>>,
    ) -> PyResult<Self> {
        use dfstab::initial_history::{HistorySamples, InitialHistory};
        let samples = match (t, v, f) {
            (Some(t), Some(v), None) => HistorySamples::new(t, v).map_err(err)?,
            (None, None, Some(f)) => {
                let mut raised: Option<PyErr> = None;
                let r = HistorySamples::from_fn(self.lp.delay(), |x| {
                    match f.call1(py, (x,)).and_then(|r| r.extract::<f64>(py)) {
                        Ok(y) => Ok(y),
                        Err(e) => {
                            let msg = e.to_string();
                            raised = Some(e);
                            Err(Error::invalid(
                                "history",
                                x,
                                format!("the history function failed at this time: {msg}"),
                            ))
                        }
                    }
                });
                match (r, raised) {
                    (Ok(s), _) => s,
                    (Err(_), Some(e)) => return Err(e),
                    (Err(e), None) => return Err(err(e)),
                }
            }
            _ => {
                return Err(bad(
                    "history",
                    "give samples (t, v) or a callable f, not both",
                ))
            }
        };
        Ok(Core {
            lp: self
                .lp
                .with_history(InitialHistory::Samples(samples))
                .map_err(err)?,
            lester: self.lester.clone(),
            pydf: self.pydf.clone(),
        })
    }

    /// The linear, describing-function, (with `time`) time-domain and (with `exact`) exact
    /// margins (the CLI's `margins`, one loop's JSON keys). `time`: `(t_end, resolution,
    /// factor_max, delay_max, max_runs)`; `exact`: `(t_end, resolution, factor_max, delay_max)`;
    /// both checked by the library.
    #[pyo3(signature = (amplitude, time=None, exact=None))]
    fn margins<'py>(
        &self,
        py: Python<'py>,
        amplitude: f64,
        time: Option<(f64, f64, f64, f64, usize)>,
        exact: Option<(f64, f64, f64, f64)>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.no_python("margins")?;
        let l = self.lp.clone();
        let ts = time.map(|(t_end, resolution, factor_max, delay_max, max_runs)| {
            dfstab::margins::TimeMarginSettings {
                amplitude,
                t_end,
                resolution,
                factor_max,
                delay_max,
                max_runs,
                ..Default::default()
            }
        });
        if let Some(s) = &ts {
            s.validate().map_err(err)?;
            dfstab::limits::check_run("t_end", s.t_end, self.time_wn(), false).map_err(err)?;
        }
        let xs = exact.map(|(t_end, resolution, factor_max, delay_max)| {
            dfstab::margins::ExactMarginSettings {
                runs: dfstab::margins::TimeMarginSettings {
                    amplitude,
                    t_end,
                    resolution,
                    factor_max,
                    delay_max,
                    ..Default::default()
                },
                ..Default::default()
            }
        });
        if let Some(s) = &xs {
            s.validate().map_err(err)?;
            dfstab::limits::check_run("t_end", s.runs.t_end, self.time_wn(), false).map_err(err)?;
        }
        let mut settings = dfstab::margins::MarginSettings::new(amplitude);
        if let Some(t) = ts {
            settings = settings.with_time(t);
        }
        if let Some(x) = xs {
            settings = settings.with_exact(x);
        }
        let m = interruptible(py, move || l.margins(&settings))?.map_err(err)?;
        // A dict with the keys of the CLI's `margins[]` entries (the documented schema).
        to_py(
            py,
            &serde_json::to_value(&m).map_err(|e| {
                err(dfstab::Error::Numerical {
                    what: "margins",
                    detail: e.to_string(),
                })
            })?,
        )
    }

    /// The same loop at another value of its gain.
    fn with_gain(&self, k: f64) -> PyResult<Self> {
        let k = finite(&self.lp.gain.name, k)?;
        if self.lp.a0.is_some() {
            // A vehicle loop's rate gain a1 (the library's check of loop files and flags).
            dfstab::error::require_positive(&self.lp.gain.name, k).map_err(err)?;
        }
        Ok(Core {
            lp: self.lp.with_gain(k),
            lester: self.lester.clone().map(|l| Lester { a1: k, ..l }),
            pydf: self.pydf.clone(),
        })
    }

    /// What the loop is (a dict).
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let l = &self.lp;
        let df = l.describing(false).ok();
        to_py(
            py,
            &json!({
                "gain_name": l.gain.name,
                "gain": l.gain.value,
                "a0": l.a0,
                "element": l.element,
                "order": l.linear.transfer_function().den.degree(),
                "delay": l.delay(),
                "history": l.history,
                "scale": df.map_or(1.0, |d| d.beta_limit_rad()),
                "vehicle": l.plant.is_some(),
                "lester": self.lester.as_ref().map(|p| json!({
                    "vehicle": p.vehicle, "a0": p.a0, "a1": p.a1, "xi": p.xi, "wn": p.wn,
                    "beta_limit_deg": p.beta_limit_deg,
                })),
            }),
        )
    }

    /// The linear part `L(s)` at the loop's gain as (num, den), descending powers.
    fn linear_part(&self) -> (Vec<f64>, Vec<f64>) {
        let tf = self.lp.linear.transfer_function();
        (descending(&tf.num), descending(&tf.den))
    }

    /// `L(jw)` at the loop's gain.
    #[pyo3(signature = (w, force=false))]
    fn l_jw<'py>(
        &self,
        py: Python<'py>,
        w: PyReadonlyArray1<'py, f64>,
        force: bool,
    ) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        work(
            "frequency_response frequencies",
            w.len()? as u128,
            dfstab::limits::POINTS,
            16,
            force,
        )?;
        let w = readonly_vec("w", &w)?;
        let v = interruptible(py, || {
            w.iter()
                .map(|&x| {
                    dfstab::cancel::check()?;
                    Ok(self.lp.l_jw(x))
                })
                .collect::<Result<Vec<Complex64>, Error>>()
        })?
        .map_err(err)?;
        Ok(v.into_pyarray(py))
    }

    /// Limit cycles and verdict at the loop's gain (a `LoopCase`). The search box is the loop's
    /// ([`Loop::search_box`]; the paper's for the paper's loop) with any of `sigma_min`,
    /// `sigma_max`, `n_sigma`, `w_min`, `w_max`, `n_w` replaced.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (every_branch, sigma_min=None, sigma_max=None, n_sigma=None, w_min=None, w_max=None, n_w=None, force=false))]
    fn limit_cycles<'py>(
        &self,
        py: Python<'py>,
        every_branch: bool,
        sigma_min: Option<f64>,
        sigma_max: Option<f64>,
        n_sigma: Option<usize>,
        w_min: Option<f64>,
        w_max: Option<f64>,
        n_w: Option<usize>,
        force: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        // A chain of several stages: harmonic balance on its exact steady state
        // (dfstab::time::chain::balance), in the chain's coarser box by default.
        let chain = self.lp.ring.is_none() && self.lp.element.single().is_none();
        let mut bx = if chain {
            dfstab::time::chain::balance::chain_search_box(&self.lp)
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
        // One describing-function evaluation per node: about a millisecond each for the engine
        // (and an unknown cost for a Python one), microseconds for the others.
        let slow = self.pydf.is_some() || self.lp.element.is_engine() || chain;
        work(
            &format!(
                "limit_cycles grid amplitude x w = {} x {}",
                bx.n_sigma, bx.n_w
            ),
            dfstab::limits::product(&[bx.n_sigma, bx.n_w]),
            if slow {
                dfstab::limits::SLOW_POINTS
            } else {
                dfstab::limits::POINTS
            },
            // A node's branch values and label, about.
            128,
            force,
        )?;
        if let (true, Some(Element::Engine { wn, .. })) = (every_branch, self.lp.element.single()) {
            // Every coexisting branch costs steady-state scans growing with wn (as the CLI's
            // `limit-cycles --all-branches`).
            dfstab::limits::check_every_branch(wn, bx.n_sigma, bx.n_w, bx.w_min, bx.w_max, force)
                .map_err(err)?;
        }
        if self.lp.ring.is_some() {
            // A ring of several nonlinear blocks: the ring's harmonic balance (dfstab::ring).
            let rc = interruptible(py, || self.lp.ring_case())?.map_err(err)?;
            return to_py(py, &CaseOut::of_ring(&rc));
        }
        if chain && self.pydf.is_none() {
            let cc = interruptible(py, || {
                let (df, _) = self.lp.chain_describing()?;
                self.lp.chain_case_in(&DfTable::new(&df, bx)?)
            })?
            .map_err(err)?;
            return to_py(py, &CaseOut::of_chain(&cc));
        }
        let case = interruptible(py, || -> Result<LoopCase, Error> {
            if let Some(nl) = &self.pydf {
                let table = DfTable::new(nl.as_ref(), bx)?;
                let lc = balance::limit_cycles(&table, &self.lp.linear)?;
                let verdict = balance::verdict(&lc.cycles, false);
                Ok(LoopCase {
                    gain: self.lp.linear.k,
                    linearly_stable: None,
                    limit_cycles: lc,
                    verdict,
                })
            } else {
                self.lp.case(bx, every_branch)
            }
        })?
        .map_err(err)?;
        let scale = self
            .lp
            .describing(false)
            .map_or(1.0, |d| d.beta_limit_rad());
        let engine = self.lp.element.is_engine();
        to_py(py, &CaseOut::of(&case, scale, engine))
    }

    /// The exact stable gains of the linearised loop (a `GainStability`).
    fn linear_stability<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.no_python("linear stability")?;
        let g = interruptible(py, || self.lp.stable_gains())?.map_err(err)?;
        to_py(py, &g)
    }

    /// One run of the loop from `start` (the library's [`RunStart`], as the CLI's `simulate`):
    /// (result, t, states, extra [e, u, on_stop], state names).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (t_end, theta0_deg, theta_dot0_deg_s, y_dot0, beta_init_deg, beta_dot0_deg_s, x0, near_cycle, sample_dt, force=false))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        t_end: f64,
        theta0_deg: Option<f64>,
        theta_dot0_deg_s: Option<f64>,
        y_dot0: Option<f64>,
        beta_init_deg: Option<f64>,
        beta_dot0_deg_s: Option<f64>,
        x0: Option<Vec<f64>>,
        near_cycle: Option<(f64, f64)>,
        sample_dt: Option<f64>,
        force: bool,
    ) -> PyResult<History<'py>> {
        self.no_python("the time domain")?;
        let tl = guarded(|| self.lp.simulation_loop().map_err(err))?;
        check_run(t_end, self.time_wn(), sample_dt, tl.state_len() + 3, force)?;
        let start = RunStart {
            theta0_deg,
            theta_dot0_deg_s,
            y_dot0,
            beta_init_deg,
            beta_dot0_deg_s,
            x0,
            near_cycle,
        };
        let lp = &self.lp;
        let settings = dfstab::time::sim::TimeSimSettings {
            sample_dt,
            ..Default::default()
        };
        let run = interruptible(py, || -> Result<_, Error> {
            let init = start.state(lp, &tl)?;
            dfstab::time::sim::simulate(&tl, &init, t_end, &settings)
        })?
        .map_err(err)?;
        let width = tl.state_len();
        let t: Vec<f64> = run.history.iter().map(|s| s.t).collect();
        let states: Vec<Vec<f64>> = run.history.iter().map(|s| s.state.clone()).collect();
        let extra: Vec<Vec<f64>> = run
            .history
            .iter()
            .map(|s| vec![s.e, s.u, if s.on_stop() { 1.0 } else { 0.0 }])
            .collect();
        Ok((
            to_py_named(py, &run.result, "TimeSimResult")?,
            t.into_pyarray(py),
            rows_2d(states, width)?.into_pyarray(py),
            rows_2d(extra, 3)?.into_pyarray(py),
            tl.state_names(),
        ))
    }

    /// The exact periodic orbit near the end of a run of the loop from `start` (the CLI's
    /// `orbit`).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (t_end, theta0_deg, x0, near_cycle, tol, rtol, force=false))]
    fn orbit<'py>(
        &self,
        py: Python<'py>,
        t_end: f64,
        theta0_deg: Option<f64>,
        x0: Option<Vec<f64>>,
        near_cycle: Option<(f64, f64)>,
        tol: f64,
        rtol: f64,
        force: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.no_python("the time domain")?;
        // With a delay the history is part of the orbit's state (dfstab::time::delayed::orbit).
        let tl = guarded(|| self.lp.simulation_loop().map_err(err))?;
        check_run(t_end, self.time_wn(), None, 0, force)?;
        let settings = dfstab::time::orbit::OrbitSettings {
            tol,
            tolerances: dfstab::ode::Tolerances::relative(rtol),
            ..Default::default()
        };
        settings.validate().map_err(err)?;
        let start = RunStart {
            theta0_deg,
            x0,
            near_cycle,
            ..RunStart::default()
        };
        let lp = &self.lp;
        let o = interruptible(py, || -> Result<_, Error> {
            let init = start.state(lp, &tl)?;
            let orbit = dfstab::time::orbit::orbit_after_run(&tl, &init, t_end, &settings)?;
            // Every element's input amplitude (a chain's, a ring's), as the CLI's `amplitudes`.
            let amplitudes =
                dfstab::time::chain::orbit::element_amplitudes(&tl, &orbit, &settings)?;
            Ok(OrbitOut { orbit, amplitudes })
        })?
        .map_err(err)?;
        to_py_named(py, &o, "LoopOrbit")
    }

    /// The exact orbit a `t_end` s run from 0.2 in the first state settles near, continued in
    /// `parameter` (`"gain"` or `"delay"`, checked by the library) over `[start, stop]` both ways
    /// from the loop's value (the CLI's `orbit --continue START:STOP --in PARAMETER`): a
    /// `Continuation` (its branches' points are `BranchPoint` records).
    #[pyo3(signature = (start, stop, parameter, t_end, force=false))]
    fn continue_orbit<'py>(
        &self,
        py: Python<'py>,
        start: f64,
        stop: f64,
        parameter: &str,
        t_end: f64,
        force: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        use dfstab::time::continuation::{
            continue_orbit_by, Continuation, ContinuationParameter, ContinuationSettings,
        };
        self.no_python("the time domain")?;
        let parameter: ContinuationParameter = parameter.parse().map_err(err)?;
        parameter.check(&self.lp).map_err(err)?;
        let tl = guarded(|| self.lp.simulation_loop().map_err(err))?;
        check_run(t_end, self.time_wn(), None, 0, force)?;
        let settings = ContinuationSettings {
            gain_min: start,
            gain_max: stop,
            ..ContinuationSettings::default()
        };
        settings.validate().map_err(err)?;
        let lp = &self.lp;
        let c = interruptible(py, || -> Result<_, Error> {
            // The warm-up of the CLI's `orbit --continue` without a start flag.
            let init = dfstab::time::orbit::warm_up_start(&tl);
            let o = dfstab::time::orbit::orbit_after_run(&tl, &init, t_end, &Default::default())?;
            let mut all = Continuation {
                branches: Vec::new(),
                bifurcations: Vec::new(),
            };
            for dir in [1.0, -1.0] {
                all.extend(continue_orbit_by(lp, parameter, &o, dir, &settings)?);
            }
            // Every element's input amplitude on every point, as the CLI's `amplitudes`.
            dfstab::time::chain::orbit::fill_amplitudes(
                lp,
                parameter,
                &mut all,
                &Default::default(),
            )?;
            Ok(all)
        })?
        .map_err(err)?;
        to_py_named(py, &c, "Continuation")
    }

    /// Every limit cycle harmonic balance predicts at the gains `gains`, checked in the time
    /// domain with its exact orbit: the paper's loop by the CLI's `verify --a1` path (rows
    /// `VerifyRow`), any other loop by [`verify::verify_loop`] (the CLI's `verify --loop`, rows
    /// `LoopVerifyRow`).
    #[pyo3(signature = (gains, t_end, force=false))]
    fn verify<'py>(
        &self,
        py: Python<'py>,
        gains: Vec<f64>,
        t_end: f64,
        force: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.no_python("the time domain")?;
        positive_array(&self.lp.gain.name, &gains)?;
        dfstab::error::require_positive("t_end", t_end).map_err(err)?;
        // At least one run per gain (one per predicted cycle), as `verify --a1` counts them.
        work(
            &format!("verify {}", self.lp.gain.name),
            gains.len() as u128,
            dfstab::limits::CURVES,
            1_000,
            force,
        )?;
        check_run(t_end, self.time_wn(), None, 0, force)?;
        let settings = verify::LoopVerifySettings {
            t_end,
            threshold_t_end: t_end,
            ..Default::default()
        };
        let rows =
            interruptible(py, || verify::verify_loop(&self.lp, &gains, &settings))?.map_err(err)?;
        to_py_named(py, &rows, "VerifyRow")
    }

    /// Writes the loop's report into the folder `out` (the CLI's `report --loop`), in-process;
    /// `gain_max` replaces the largest gain of its sweeps. Returns the path of `index.html`.
    #[pyo3(signature = (out, gain_max=None))]
    fn report(
        &self,
        py: Python<'_>,
        out: std::path::PathBuf,
        gain_max: Option<f64>,
    ) -> PyResult<String> {
        self.no_python("the report")?;
        let mut params = dfstab::loop_report::LoopReportParameters::for_loop(&self.lp);
        if let Some(g) = gain_max {
            dfstab::error::require_positive("gain_max", g).map_err(err)?;
            params.gain_max = g;
        }
        let l = self.lp.clone();
        let done = write_in_process(py, move |stop| {
            dfstab_report::write::loop_report(&out, &l, &params, &(), Some(stop))
        })?;
        Ok(done.index.display().to_string())
    }
}

/// Refuses a run of `t_end` s longer than [`dfstab::limits::SIM_PERIODS`] periods of `wn` and,
/// with a history sampled every `sample_dt` s, more than [`dfstab::limits::SAMPLES`] rows of
/// `width` numbers (or more memory than allowed), unless `force`.
fn check_run(
    t_end: f64,
    wn: f64,
    sample_dt: Option<f64>,
    width: usize,
    force: bool,
) -> PyResult<()> {
    dfstab::error::require_positive("t_end", t_end).map_err(err)?;
    if let Some(periods) = dfstab::limits::engine_periods(t_end, wn) {
        work(
            &format!("a run of t_end = {t_end} s at wn = {wn} rad/s"),
            periods,
            dfstab::limits::SIM_PERIODS,
            0,
            force,
        )?;
    }
    if let Some(dt) = sample_dt {
        dfstab::error::require_positive("sample_dt", dt).map_err(err)?;
        let samples = t_end / dt;
        let count = if samples >= 1e30 {
            u128::MAX
        } else {
            samples.ceil() as u128
        };
        work(
            &format!(
                "history of t_end = {t_end} s sampled every sample_dt = {dt} s (sample_dt=None \
                 keeps none)"
            ),
            count,
            dfstab::limits::SAMPLES,
            8 * width as u128,
            force,
        )?;
    }
    Ok(())
}

/// The chain of the Python elements, in order (checked by the library: an empty list, or a bad
/// element named by its index).
pub(crate) fn chain_of(elements: &[PyRef<'_, PyElement>]) -> PyResult<dfstab::nonlinearity::Chain> {
    dfstab::nonlinearity::Chain::new(
        elements
            .iter()
            .map(|e| dfstab::nonlinearity::Stage::Element(e.el))
            .collect(),
    )
    .map_err(err)
}

impl Core {
    /// The rate the run limits count periods of: the engine's `wn`, else 1 rad/s (as the CLI's
    /// `--loop` runs).
    pub(crate) fn time_wn(&self) -> f64 {
        match self.lp.element.single() {
            Some(Element::Engine { wn, .. }) => wn,
            _ => 1.0,
        }
    }

    pub(crate) fn no_python(&self, what: &str) -> PyResult<()> {
        if self.pydf.is_some() {
            return Err(PyValueError::new_err(format!(
                "invalid parameter `nonlinearity`: {what} needs a dfstab element (a Python \
                 describing function serves harmonic balance only)"
            )));
        }
        Ok(())
    }

    /// The amplitude scale: `beta_l` in rad for engine loops, 1 otherwise.
    pub(crate) fn scale(&self) -> f64 {
        if self.lp.ring.is_some() {
            // A ring's amplitudes are its first element's.
            return self
                .lp
                .ring_describing()
                .map_or(1.0, |(d, _)| d.beta_limit_rad());
        }
        if self.pydf.is_none() && self.lp.element.single().is_none() {
            // A chain's amplitude ratio is of its input over the engine's stop angle, if any.
            return match self.lp.element.engine() {
                Some(Element::Engine { beta_limit_deg, .. }) => beta_limit_deg.to_radians(),
                _ => 1.0,
            };
        }
        match self.lp.element.single() {
            Some(Element::Engine { beta_limit_deg, .. }) if self.pydf.is_none() => {
                beta_limit_deg.to_radians()
            }
            _ => 1.0,
        }
    }
}

/// `Loop.limit_cycles`' result: the library's [`LoopCase`] with its cycles and verdict as the
/// CLI's JSON reports them ([`balance::LimitCycleRow`], [`balance::VerdictRow`]); the serde names
/// are Python's record classes.
#[derive(Serialize)]
#[serde(rename = "LoopCase")]
struct CaseOut {
    gain: f64,
    linearly_stable: Option<bool>,
    limit_cycles: CyclesOut,
    verdict: balance::VerdictRow,
    /// The table's nodes without a periodic steady state (a chain's; 0 for closed forms).
    unsettled: usize,
}

/// The cycles of [`CaseOut`] with the search's counts.
#[derive(Serialize)]
#[serde(rename = "LimitCycles")]
struct CyclesOut {
    cycles: Vec<balance::LimitCycleRow>,
    candidates: usize,
    unconverged: usize,
}

impl CaseOut {
    /// A ring's case (every element's amplitude in `amplitudes`, the first element's scale).
    fn of_ring(c: &dfstab::ring::RingCase) -> Self {
        let rows = c.cycles.iter().map(|r| (&r.cycle, &r.amplitudes));
        let counts = (c.candidates, c.unconverged, c.unsettled);
        Self::of_elements(c.gain, c.linearly_stable, rows, counts, &c.verdict, c.scale)
    }

    /// A chain's case (every element's input amplitude in `amplitudes`).
    fn of_chain(c: &dfstab::time::chain::balance::ChainCase) -> Self {
        let rows = c.cycles.iter().map(|r| (&r.cycle, &r.amplitudes));
        let counts = (c.candidates, c.unconverged, c.unsettled);
        Self::of_elements(c.gain, c.linearly_stable, rows, counts, &c.verdict, c.scale)
    }

    /// A case of several elements: each cycle with every element's amplitude, the search's
    /// candidate and unconverged counts and the table's unsettled nodes.
    fn of_elements<'a>(
        gain: f64,
        linearly_stable: Option<bool>,
        cycles: impl Iterator<Item = (&'a balance::LimitCycle, &'a Vec<f64>)>,
        (candidates, unconverged, unsettled): (usize, usize, usize),
        verdict: &balance::Verdict,
        scale: f64,
    ) -> Self {
        let cycles = cycles.map(|(cycle, amplitudes)| balance::LimitCycleRow {
            amplitudes: amplitudes.clone(),
            ..balance::LimitCycleRow::of(cycle, scale, false)
        });
        CaseOut {
            gain,
            linearly_stable,
            limit_cycles: CyclesOut {
                cycles: cycles.collect(),
                candidates,
                unconverged,
            },
            verdict: balance::VerdictRow::of(verdict, scale, false),
            unsettled,
        }
    }

    fn of(c: &LoopCase, scale: f64, engine: bool) -> Self {
        let lc = &c.limit_cycles;
        CaseOut {
            gain: c.gain,
            linearly_stable: c.linearly_stable,
            limit_cycles: CyclesOut {
                cycles: lc
                    .cycles
                    .iter()
                    .map(|l| balance::LimitCycleRow::of(l, scale, engine))
                    .collect(),
                candidates: lc.candidates,
                unconverged: lc.unconverged,
            },
            verdict: balance::VerdictRow::of(&c.verdict, scale, engine),
            // A single element's describing function is a closed form: every node has one.
            unsettled: 0,
        }
    }
}

/// An exact orbit with every element's input amplitude: the record `Loop.orbit` returns (the
/// CLI's `orbit` row).
#[derive(serde::Serialize)]
struct OrbitOut {
    #[serde(flatten)]
    orbit: dfstab::time::orbit::LoopOrbit,
    amplitudes: Vec<f64>,
}
