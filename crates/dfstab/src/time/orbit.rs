//! Exact periodic orbits of the general loop, with their Floquet multipliers.
//!
//! # Method
//!
//! The Poincaré section is the one of [`crate::time::sim`]: `e' = 0` falling, a maximum of the
//! element's input. The return map `P(y)` integrates the loop (events included) from a state
//! vector `y` (linear states and continuous element states; a relay level with hysteresis is held
//! as it is at the guess) to the first crossing of the section after half the guessed period (so a
//! start just off the section does not return at once). A periodic orbit is a fixed point
//! `P(y) = y`, found by Newton's method on all `k` state entries with the Jacobian `DP` from
//! one-sided finite differences (step `fd_step` times the component's largest magnitude over the
//! period; an engine on a stop is perturbed inward) and a halving line search. Newton works in the
//! full state rather than in section coordinates: `DP` maps every state onto the section, so it
//! has the eigenvalue 0 along the flow, `DP - I` stays regular, and the fixed point is the section
//! point of the orbit.
//!
//! The multipliers are those of `DP` restricted to the section's tangent space `g^T v = 0`, with
//! `g` the gradient of `e'` (central differences at the fixed point): with `Q` an orthonormal
//! basis of that space (a Householder reflector), the `k - 1` eigenvalues of `Q^T DP Q` are the
//! non-trivial Floquet multipliers (the trivial 1 of the flow direction is removed exactly, not
//! picked out numerically). Stable when all lie inside the unit circle. When the last Newton step
//! moved the point by at most 1e-6 (scaled), the Jacobian of that step is used: its error,
//! `O(1e-6)`, is below the finite-difference error of the multipliers, and a Jacobian costs `k`
//! periods of integration.
//!
//! The scaled residual is the largest `|P(y)_i - y_i| / r_i`, `r_i` the largest `|y_i|` over the
//! period; Newton stops at [`OrbitSettings::tol`]. Over one period of the converged orbit the
//! fundamentals, bias and peak are measured as in [`crate::time::sim`].
//!
//! # Hazards
//!
//! The return map is piecewise smooth (grazing, a new event); there may be several maxima of
//! `e` per period (then the first after half the guessed period is taken), multipliers near 1;
//! finite differences give the multipliers to about `rtol / fd_step`. A backlash reverses exactly
//! on the section (see [`crate::time::element`]).

// Exact comparisons with the stop angle are intended: the driver puts `beta` exactly on the stop.
#![allow(clippy::float_cmp)]

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{require_positive, Error, Result};
use crate::hybrid::{Control, HybridSettings};
use crate::nonlinearity::Element;
use crate::ode::{OdeSettings, Tolerances};
use crate::statics::StaticNonlinearity;
use crate::time::element::{ElementMode, Model, Runner, Seg};
use crate::time::measure::{
    e_range, measure, orbit_measures, section_crossings, EngineOrbitMeasures, Outcome, SectionEnd,
    StopEvents, Track, VehicleMeasures,
};
use crate::time::monodromy::{check_return_jacobian, return_jacobian, Rec};
use crate::time::newton::{newton, Damping, NewtonFailure, NewtonProblem, NewtonSettings};
use crate::time::sim::{start_state, TimeSimulation};
use crate::time::{dispatch, TimeLoop};

/// Settings of the periodic-orbit search.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OrbitSettings {
    /// Required scaled residual of `P(u) - u` (see the module docs), default 1e-9.
    pub tol: f64,
    /// Largest number of Newton iterations, default 30.
    pub max_iter: usize,
    /// Relative finite-difference step of the Jacobian, default 1e-6.
    pub fd_step: f64,
    /// Longest return time accepted, as a multiple of the guessed period (default 3).
    pub max_return: f64,
    /// Integration tolerances (keys `rtol`, `atol`), default [`Tolerances::relative`] of 1e-11.
    #[serde(flatten)]
    pub tolerances: Tolerances,
}

impl Default for OrbitSettings {
    fn default() -> Self {
        Self {
            tol: 1e-9,
            max_iter: 30,
            fd_step: 1e-6,
            max_return: 3.0,
            tolerances: Tolerances::relative(1e-11),
        }
    }
}

impl OrbitSettings {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<()> {
        require_positive("tol", self.tol)?;
        require_positive("fd_step", self.fd_step)?;
        self.tolerances.validate()?;
        if self.max_iter == 0 || self.max_iter > 1000 {
            return Err(Error::invalid(
                "max_iter",
                self.max_iter as f64,
                "must be in [1, 1000]",
            ));
        }
        if !(self.max_return.is_finite() && self.max_return > 1.0) {
            return Err(Error::invalid(
                "max_return",
                self.max_return,
                "must be a finite number > 1",
            ));
        }
        Ok(())
    }
}

/// How an orbit is classified by its Floquet multipliers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OrbitStability {
    /// Every multiplier inside the unit circle: nearby motions settle on the orbit.
    Stable,
    /// At least one multiplier outside the unit circle: a saddle (or a repeller).
    Unstable,
}

/// A Floquet multiplier.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Multiplier {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
    /// Modulus.
    pub abs: f64,
}

/// An exact periodic orbit of the general loop (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoopOrbit {
    /// The section point: the state vector (linear states, then element states) at a maximum of `e`.
    pub state: Vec<f64>,
    /// The element's mode there.
    pub mode: ElementMode,
    /// Period, s.
    pub period: f64,
    /// Frequency `2 pi / period`, rad/s.
    pub w: f64,
    /// Fundamental amplitude of `e`, input units.
    pub amplitude: f64,
    /// Half the peak-to-peak of `e`.
    pub peak: f64,
    /// Mean of `e` over the period.
    pub bias: f64,
    /// Fundamental amplitude of `u`.
    pub output_amplitude: f64,
    /// Phase of the fundamental of `u` relative to that of `e`, rad.
    pub output_phase: f64,
    /// Events in one period.
    pub events: usize,
    /// The non-trivial Floquet multipliers, largest modulus first.
    pub multipliers: Vec<Multiplier>,
    /// Largest modulus of the multipliers.
    pub spectral_radius: f64,
    /// Stable or unstable, from the multipliers.
    pub stability: OrbitStability,
    /// Scaled residual at the returned point.
    pub residual: f64,
    /// Newton iterations taken.
    pub iterations: usize,
    /// Return-map evaluations.
    pub map_evaluations: usize,
    /// A loop with a delay: the multipliers' accuracy, their change when the discretised
    /// history is refined ([`crate::time::delayed::orbit`]); `None` without a delay.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub multiplier_accuracy: Option<f64>,
    /// The engine's quantities over one period (engine loops): `sigma`, `beta0_deg`,
    /// `sigma_peak`, `mean_deg`, `stop_fraction`, and the impacts, touches and releases of the
    /// period.
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub engine: Option<EngineOrbitMeasures>,
    /// The vehicle's quantities over one period (vehicle loops): `theta_amp_deg`.
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<VehicleMeasures>,
}

impl LoopOrbit {
    /// The engine's `sigma` (fundamental of `beta_c` over `beta_l`), for engine loops.
    pub fn sigma(&self) -> Option<f64> {
        self.engine.map(|e| e.sigma)
    }
}

/// Largest scaled length of the last Newton step for which its Jacobian gives the multipliers.
const REUSE_STEP: f64 = 1e-6;

pub(crate) struct ReturnMap<'a, const N: usize> {
    pub(crate) model: &'a Model<N>,
    pub(crate) hs: HybridSettings,
    pub(crate) t_min: f64,
    pub(crate) max_time: f64,
    pub(crate) evals: usize,
    /// Whether every run also computes the exact Jacobian ([`crate::time::monodromy`]).
    pub(crate) exact: bool,
}

pub(crate) struct Ret<const N: usize> {
    pub(crate) t: f64,
    pub(crate) end: [f64; N],
    pub(crate) tracks: Vec<Track>,
    pub(crate) events: usize,
    /// The engine's impacts, touches and releases before the return.
    pub(crate) stops: StopEvents,
    pub(crate) range: [f64; N],
    /// The recorded pieces of an exact run (checked by [`check_return_jacobian`]), from which
    /// [`map_jacobian`] computes the exact derivative when a Newton step asks for it (a trial
    /// point the line search rejects never needs it); `None` for a plain run.
    pub(crate) recs: Option<Vec<Rec<N>>>,
}

/// What a return-map run watches on each of its segments (the undelayed and the delayed map
/// alike): the returns to the section `e' = 0` after `t_min`, the run's tracks up to the first
/// return (when kept), each state's largest magnitude and whether the motion diverged.
pub(crate) struct SectionWatch<const N: usize> {
    pub(crate) found: Vec<(f64, [f64; N])>,
    pub(crate) tracks: Vec<Track>,
    pub(crate) range: [f64; N],
    prev: Option<SectionEnd<N>>,
    bad: bool,
    t_min: f64,
    keep: bool,
}

impl<const N: usize> SectionWatch<N> {
    pub(crate) fn new(t_min: f64, keep: bool) -> Self {
        SectionWatch {
            found: Vec::new(),
            tracks: Vec::new(),
            range: [0.0; N],
            prev: None,
            bad: false,
            t_min,
            keep,
        }
    }

    /// Takes one segment; stops the run at the first return or at divergence.
    pub(crate) fn observe(&mut self, model: &Model<N>, seg: &Seg<N>) -> Control {
        let mut track = Track::of(model, seg);
        section_crossings(model, seg, &track, &mut self.prev, &mut self.found);
        let t_min = self.t_min;
        self.found.retain(|c| c.0 >= t_min);
        if self.keep {
            track.t1 = self.found.first().map_or(seg.t1, |c| c.0);
            self.tracks.push(track);
        }
        for k in model.active() {
            self.range[k] = self.range[k].max(seg.step.y1[k].abs());
            self.bad |= !seg.step.y1[k].is_finite();
        }
        if self.bad || !self.found.is_empty() {
            Control::Stop
        } else {
            Control::Continue
        }
    }

    /// The first return (time and state), or why there is none within `max_time`.
    pub(crate) fn first(&self, solver: &'static str, max_time: f64) -> Result<(f64, [f64; N])> {
        self.found
            .first()
            .copied()
            .ok_or_else(|| Error::NoConvergence {
                solver,
                detail: if self.bad {
                    "the motion diverged before returning to the section e' = 0".into()
                } else {
                    format!("no return to the section e' = 0 within {max_time:.3} s")
                },
            })
    }
}

impl<const N: usize> ReturnMap<'_, N> {
    pub(crate) fn run(&mut self, y0: [f64; N], keep: bool) -> Result<Ret<N>> {
        self.evals += 1;
        let model = self.model;
        let mut r = Runner::new(model, 0.0, y0, self.hs)?;
        let mut recs: Vec<Rec<N>> = Vec::new();
        let exact = self.exact;
        let mut watch = SectionWatch::new(self.t_min, keep);
        r.run(self.max_time, |seg| {
            if exact {
                recs.push(Rec {
                    t0: seg.t0,
                    t1: seg.t1,
                    mode: seg.mode,
                    step: *seg.step,
                });
            }
            watch.observe(model, seg)
        })?;
        let (t, end) = watch.first("loop periodic orbit", self.max_time)?;
        let SectionWatch { tracks, range, .. } = watch;
        let events = r.event_times().iter().filter(|&&te| te < t).count();
        let stops = r.stop_events_before(t);
        let recs = if exact {
            // The errors of the exact derivative are raised here, as if it were computed.
            check_return_jacobian(model, &recs, t, &end)?;
            Some(recs)
        } else {
            None
        };
        Ok(Ret {
            t,
            end,
            tracks,
            events,
            stops,
            range,
            recs,
        })
    }
}

/// The orbit of the loop through the section point nearest `guess` (a state vector near a
/// maximum of `e`, e.g. a crossing of [`TimeSimulation::crossings`]), with `period` the guessed
/// period. Uses `tol`, `max_iter`, `fd_step`, `max_return` and `rtol` of `settings`.
///
/// # Errors
///
/// Bad `guess`, `period` or settings ([`Error::InvalidParameter`]); no convergence, a stalled line
/// search, a map that diverges or does not return, a singular `DP - I`, or convergence to the
/// equilibrium ([`Error::NoConvergence`]).
pub fn find_orbit(
    lp: &TimeLoop,
    guess: &[f64],
    period: f64,
    settings: &OrbitSettings,
) -> Result<LoopOrbit> {
    find_orbit_with(lp, guess, period, settings, JacobianMethod::Exact)
}

/// How the derivative of the return map is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum JacobianMethod {
    /// Variational equations with saltation matrices ([`crate::time::monodromy`]): one run.
    Exact,
    /// One-sided finite differences (step `fd_step` scaled): `k + 1` runs; the oracle (the
    /// tests' central differences are built on [`return_map`] in `tests/continuation.rs`).
    FiniteDifferences,
}

/// [`find_orbit`] with the derivative of the return map taken by `method` (the
/// finite-difference ones are the oracles of the exact one).
///
/// # Errors
///
/// Those of [`find_orbit`].
fn find_orbit_with(
    lp: &TimeLoop,
    guess: &[f64],
    period: f64,
    settings: &OrbitSettings,
    method: JacobianMethod,
) -> Result<LoopOrbit> {
    settings.validate()?;
    if lp.delay.is_some() {
        // The history is part of the state: [`crate::time::delayed::orbit`] (finite differences).
        return crate::time::delayed::orbit::find_delayed_orbit(lp, guess, period, settings)
            .map(|d| d.orbit);
    }
    require_positive("period", period)?;
    dispatch!(
        lp.integration_order(),
        find_n(lp, guess, period, settings, method)
    )
}

/// The return map at a state and its derivative (see [`return_map`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ReturnMapValue {
    /// `P(y)`: the state at the first crossing of the section after half the period guess.
    pub end: Vec<f64>,
    /// The return time, s.
    pub time: f64,
    /// `DP` on the Newton variables (every state entry but a hysteresis level), by the method asked.
    pub jacobian: DMatrix<f64>,
    /// Events before the return.
    pub events: usize,
}

/// The return map of the loop at the state `y` (period guess `period`, as in [`find_orbit`])
/// with its derivative by `method`.
///
/// # Errors
///
/// Bad input ([`Error::InvalidParameter`]); a run that does not return ([`Error::NoConvergence`]);
/// a grazing event ([`Error::Numerical`], exact method).
pub fn return_map(
    lp: &TimeLoop,
    y: &[f64],
    period: f64,
    settings: &OrbitSettings,
    method: JacobianMethod,
) -> Result<ReturnMapValue> {
    settings.validate()?;
    require_positive("period", period)?;
    dispatch!(
        lp.integration_order(),
        return_map_n(lp, y, period, settings, method)
    )
}

fn return_map_n<const N: usize>(
    lp: &TimeLoop,
    y: &[f64],
    period: f64,
    settings: &OrbitSettings,
    method: JacobianMethod,
) -> Result<ReturnMapValue> {
    let model = Model::<N>::new(lp);
    let y0 = start_state(&model, lp, y)?;
    let mut map = return_map_for(&model, period, settings, method);
    let ret = map.run(y0, false)?;
    let vars = variables(&model);
    let (_, scale) = section_scales(&vars, &ret.range);
    let jacobian = map_jacobian(&mut map, &vars, &scale, settings.fd_step, method, &y0, &ret)?;
    Ok(ReturnMapValue {
        end: model.unpack(&ret.end),
        time: ret.t,
        jacobian,
        events: ret.events,
    })
}

/// The return map of a model with the integration settings of an orbit search.
pub(crate) fn return_map_for<'a, const N: usize>(
    model: &'a Model<N>,
    period: f64,
    settings: &OrbitSettings,
    method: JacobianMethod,
) -> ReturnMap<'a, N> {
    ReturnMap {
        model,
        hs: HybridSettings {
            ode: OdeSettings {
                tolerances: settings.tolerances,
                h_max: 0.25,
                ..OdeSettings::default()
            },
            ..HybridSettings::default()
        },
        t_min: 0.5 * period,
        max_time: settings.max_return * period,
        evals: 0,
        exact: method == JacobianMethod::Exact,
    }
}

/// The scales of the Newton variables `vars`: the largest magnitude of each over a return
/// (`range`), at least 1e-9 of the largest of them; with that largest.
pub(crate) fn section_scales<const N: usize>(vars: &[usize], range: &[f64; N]) -> (f64, Vec<f64>) {
    let big = vars.iter().fold(0.0f64, |m, &i| m.max(range[i]));
    let scale = vars
        .iter()
        .map(|&i| range[i].max(1e-9 * big).max(f64::MIN_POSITIVE))
        .collect();
    (big, scale)
}

/// The scaled residual: the largest `|r_i| / scale_i`.
pub(crate) fn scaled_max(r: &DVector<f64>, scale: &[f64]) -> f64 {
    r.iter()
        .zip(scale)
        .fold(0.0f64, |m, (x, s)| m.max((x / s).abs()))
}

/// Keeps an engine state admissible: `|beta| <= beta_l`, no outward speed on a stop.
pub(crate) fn admissible<const N: usize>(model: &Model<N>, mut y: [f64; N]) -> [f64; N] {
    let bl = model.beta_limit;
    if bl > 0.0 {
        y[N - 2] = y[N - 2].clamp(-bl, bl);
        if y[N - 2].abs() == bl && y[N - 1] * y[N - 2] > 0.0 {
            y[N - 1] = 0.0;
        }
    }
    y
}

/// `DP` on `vars` at `y` (whose run is `ret`) by `method`.
pub(crate) fn map_jacobian<const N: usize>(
    map: &mut ReturnMap<N>,
    vars: &[usize],
    scale: &[f64],
    fd_step: f64,
    method: JacobianMethod,
    y: &[f64; N],
    ret: &Ret<N>,
) -> Result<DMatrix<f64>> {
    let model = map.model;
    let k = vars.len();
    let bl = model.beta_limit;
    if method == JacobianMethod::Exact {
        let Some(recs) = &ret.recs else {
            return Err(Error::Numerical {
                what: "exact monodromy",
                detail: "the run was made without the variational equations".into(),
            });
        };
        let full = return_jacobian(model, recs, ret.t, &ret.end)?;
        // The position of each state slot among the active coordinates.
        let mut pos = [0usize; N];
        for (p, i) in model.active().enumerate() {
            pos[i] = p;
        }
        return Ok(DMatrix::from_fn(k, k, |r, c| {
            full[(pos[vars[r]], pos[vars[c]])]
        }));
    }
    let p = &ret.end;
    let mut m = DMatrix::zeros(k, k);
    for (j, &vj) in vars.iter().enumerate() {
        let mut h = fd_step * scale[j];
        let on_stop = bl > 0.0 && y[N - 2].abs() == bl && (vj == N - 2 || vj == N - 1);
        if on_stop {
            h = -h.copysign(y[N - 2]);
        }
        let mut v = *y;
        v[vj] += h;
        let pv = map.run(admissible(model, v), false)?.end;
        for (i, &vi) in vars.iter().enumerate() {
            m[(i, j)] = (pv[vi] - p[vi]) / h;
        }
    }
    Ok(m)
}

/// The indices of the Newton variables: linear states and continuous element states.
pub(crate) fn variables<const N: usize>(model: &Model<N>) -> Vec<usize> {
    if let Some(v) = crate::time::chain::orbit::variables(model) {
        return v;
    }
    let cont = match model.element {
        Element::Static {
            element: StaticNonlinearity::RelayHysteresis { .. },
        } => 0,
        _ => model.m,
    };
    (0..model.n).chain((0..cont).map(|k| N - 2 + k)).collect()
}

/// `y + lambda dx` on the Newton variables `vars`, kept admissible: a Newton trial of the orbit
/// searches.
pub(crate) fn stepped<const N: usize>(
    model: &Model<N>,
    y: &[f64; N],
    vars: &[usize],
    dx: &DVector<f64>,
    lambda: f64,
) -> [f64; N] {
    let mut trial = *y;
    for (j, &vj) in vars.iter().enumerate() {
        trial[vj] += lambda * dx[j];
    }
    admissible(model, trial)
}

/// The orbit search as a [`NewtonProblem`]: `P(y) - y` on the Newton variables `vars`, scaled by
/// `scale`, with the Jacobian by `method` and states kept admissible.
struct OrbitNewton<'m, 'a, const N: usize> {
    map: &'m mut ReturnMap<'a, N>,
    vars: &'m [usize],
    scale: &'m [f64],
    fd_step: f64,
    method: JacobianMethod,
    /// The Jacobian of the last direction.
    dp: Option<DMatrix<f64>>,
    /// The Jacobian of the last accepted iteration and the scaled length of its step.
    last_dp: Option<(DMatrix<f64>, f64)>,
}

/// An iterate of [`OrbitNewton`]: the section point, its run, residual and scaled norm.
struct OrbitIterate<const N: usize> {
    y: [f64; N],
    ret: Ret<N>,
    r: DVector<f64>,
    rn: f64,
}

impl<const N: usize> OrbitNewton<'_, '_, N> {
    fn iterate(&self, y: [f64; N], ret: Ret<N>) -> OrbitIterate<N> {
        let r = DVector::from_iterator(
            self.vars.len(),
            self.vars.iter().map(|&i| ret.end[i] - y[i]),
        );
        let rn = scaled_max(&r, self.scale);
        OrbitIterate { y, ret, r, rn }
    }
}

impl<const N: usize> NewtonProblem for OrbitNewton<'_, '_, N> {
    type Iterate = OrbitIterate<N>;
    fn resid(&self, x: &OrbitIterate<N>) -> f64 {
        x.rn
    }
    fn direction(&mut self, x: &OrbitIterate<N>) -> Result<Option<DVector<f64>>> {
        let k = self.vars.len();
        let dp = map_jacobian(
            self.map,
            self.vars,
            self.scale,
            self.fd_step,
            self.method,
            &x.y,
            &x.ret,
        )?;
        let a = &dp - DMatrix::identity(k, k);
        let step = a.lu().solve(&(-&x.r));
        self.dp = Some(dp);
        Ok(step)
    }
    fn trial(
        &mut self,
        x: &OrbitIterate<N>,
        dx: &DVector<f64>,
        lambda: f64,
    ) -> Result<OrbitIterate<N>> {
        let trial = stepped(self.map.model, &x.y, self.vars, dx, lambda);
        let tr = self.map.run(trial, false)?;
        Ok(self.iterate(trial, tr))
    }
    fn accepted(&mut self, dx: &DVector<f64>, lambda: f64) {
        let moved = dx
            .iter()
            .zip(self.scale)
            .fold(0.0f64, |m, (d, s)| m.max((lambda * d / s).abs()));
        self.last_dp = self.dp.take().map(|dp| (dp, moved));
    }
}

fn find_n<const N: usize>(
    lp: &TimeLoop,
    guess: &[f64],
    period: f64,
    settings: &OrbitSettings,
    method: JacobianMethod,
) -> Result<LoopOrbit> {
    let model = Model::<N>::new(lp);
    let y0 = start_state(&model, lp, guess)?;
    let mut map = return_map_for(&model, period, settings, method);
    let vars = variables(&model);
    let y = admissible(&model, y0);
    let ret = map.run(y, false)?;
    let (big, scale) = section_scales(&vars, &ret.range);
    let mut pr = OrbitNewton {
        map: &mut map,
        vars: &vars,
        scale: &scale,
        fd_step: settings.fd_step,
        method,
        dp: None,
        last_dp: None,
    };
    let x0 = pr.iterate(y, ret);
    let newton_settings = NewtonSettings {
        tol: settings.tol,
        max_iter: settings.max_iter,
        damping: Damping::Backtrack { halvings: 8 },
        stop_on_stall: false,
    };
    let (x, iterations) =
        newton(&mut pr, x0, &newton_settings)?.map_err(|f| Error::NoConvergence {
            solver: "loop periodic orbit",
            detail: match f {
                NewtonFailure::MaxIterations { resid } => format!(
                    "no periodic orbit within {} Newton iterations (scaled residual {resid:.2e})",
                    settings.max_iter
                ),
                NewtonFailure::Singular => {
                    "singular Newton matrix DP - I (a multiplier at 1)".into()
                }
                NewtonFailure::NoDecrease { resid } => format!(
                "Newton's method stalled at scaled residual {resid:.2e} (a non-smooth return map?)"
            ),
                other => format!("Newton's method failed: {other:?}"),
            },
        })?;
    let last_dp = pr.last_dp.take();
    let OrbitIterate { y, ret, rn, .. } = x;
    // Multipliers: DP on the tangent space of the section (exact at the converged point; with
    // finite differences the last iteration's DP if that step was below their error, see the
    // module docs).
    let dp = match (method, last_dp) {
        (JacobianMethod::Exact, _) => {
            map_jacobian(&mut map, &vars, &scale, settings.fd_step, method, &y, &ret)?
        }
        (_, Some((dp, moved))) if moved <= REUSE_STEP => dp,
        _ => map_jacobian(&mut map, &vars, &scale, settings.fd_step, method, &y, &ret)?,
    };
    finish(&model, &mut map, &vars, &scale, y, &dp, rn, iterations, big)
}

/// The orbit record at a converged section point `y` with return-map derivative `dp`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish<const N: usize>(
    model: &Model<N>,
    map: &mut ReturnMap<N>,
    vars: &[usize],
    scale: &[f64],
    y: [f64; N],
    dp: &DMatrix<f64>,
    rn: f64,
    iterations: usize,
    big: f64,
) -> Result<LoopOrbit> {
    let no_conv = |detail: String| Error::NoConvergence {
        solver: "loop periodic orbit",
        detail,
    };
    let mut ys = y;
    let mode = crate::time::chain::orbit::start_mode(model, &mut ys)
        .unwrap_or_else(|| model.initial_mode(&mut ys))?;
    let multipliers = section_multipliers(model, vars, scale, mode, &ys, dp).ok_or_else(|| {
        no_conv("the eigenvalues of the return-map Jacobian did not converge".into())
    })?;
    let spectral_radius = multipliers.first().map_or(0.0, |m| m.abs);
    let stability = if spectral_radius < 1.0 {
        OrbitStability::Stable
    } else {
        OrbitStability::Unstable
    };
    let exact = map.exact;
    map.exact = false;
    let last = map.run(y, true);
    map.exact = exact;
    let last = last?;
    let t = last.t;
    let f = measure(model, &last.tracks, 0.0, t, 1);
    let amplitude = f.amplitude;
    let (emax, emin) = e_range(&last.tracks, 0.0, t).unwrap_or((0.0, 0.0));
    let (engine, vehicle) =
        orbit_measures(model, &last.tracks, t, &f, 0.5 * (emax - emin), last.stops);
    if amplitude <= 1e-9 * big || emax - emin <= 0.0 {
        return Err(no_conv(format!(
            "Newton's method converged to the equilibrium (amplitude {amplitude:.1e}), not to an oscillation"
        )));
    }
    Ok(LoopOrbit {
        state: model.unpack(&y),
        mode,
        period: t,
        w: f.w,
        amplitude,
        peak: 0.5 * (emax - emin),
        bias: f.mean,
        output_amplitude: f.output_amplitude,
        output_phase: f.output_phase,
        events: last.events,
        multipliers,
        spectral_radius,
        stability,
        residual: rn,
        iterations,
        map_evaluations: map.evals,
        multiplier_accuracy: None,
        engine,
        vehicle,
    })
}

/// The eigenvalues of `Q^T DP Q`, `Q` an orthonormal basis of `g^T v = 0` (see the module docs),
/// largest modulus first.
fn section_multipliers<const N: usize>(
    model: &Model<N>,
    vars: &[usize],
    scale: &[f64],
    mode: ElementMode,
    y: &[f64; N],
    dp: &DMatrix<f64>,
) -> Option<Vec<Multiplier>> {
    let k = vars.len();
    if k < 2 {
        return Some(Vec::new());
    }
    let g = DVector::from_iterator(
        k,
        vars.iter().zip(scale).map(|(&i, &s)| {
            let h = 1e-6 * s;
            let (mut a, mut b) = (*y, *y);
            a[i] += h;
            b[i] -= h;
            (model.e_dot(mode, &a) - model.e_dot(mode, &b)) / (2.0 * h)
        }),
    );
    let gn = g.norm();
    if gn.is_nan() || gn == 0.0 {
        return None;
    }
    // Householder reflector H = I - 2 v v^T / v^T v mapping g / |g| to -sign(g0) e_0; its columns
    // 1..k span g^perp.
    let mut v = &g / gn;
    v[0] += if v[0] >= 0.0 { 1.0 } else { -1.0 };
    let vv = v.dot(&v);
    let h = DMatrix::identity(k, k) - (&v * v.transpose()) * (2.0 / vv);
    let q = h.columns(1, k - 1).into_owned();
    let m = q.transpose() * dp * &q;
    let eig = nalgebra::Schur::try_new(m, f64::EPSILON, 2000)?.complex_eigenvalues();
    let mut out: Vec<Multiplier> = eig
        .iter()
        .map(|z: &Complex64| Multiplier {
            re: z.re,
            im: z.im,
            abs: z.norm(),
        })
        .collect();
    out.sort_by(|a, b| b.abs.total_cmp(&a.abs));
    Some(out)
}

/// The orbit a run of `t_end` s from `init` settles near (default simulation settings):
/// [`crate::time::sim::simulate`], then [`orbit_from_run`]. What `orbit`, `orbit --continue`
/// and Python's `Loop.orbit` / `Loop.continue_orbit` start from.
///
/// # Errors
///
/// Those of the run and of [`orbit_from_run`].
pub fn orbit_after_run(
    lp: &TimeLoop,
    init: &[f64],
    t_end: f64,
    settings: &OrbitSettings,
) -> Result<LoopOrbit> {
    let run = crate::time::sim::simulate(
        lp,
        init,
        t_end,
        &crate::time::sim::TimeSimSettings::default(),
    )?;
    orbit_from_run(lp, &run, settings)
}

/// The state the warm-up run of a continuation starts from when no start is given: 0.2 in the
/// loop's first state, the rest 0 (the worked example at `beta_l` 90 deg, `a1` = 12 settles on
/// its flip-unstable orbit from there; from `orbit`'s default `theta0` = 5 deg it diverges).
pub fn warm_up_start(lp: &TimeLoop) -> Vec<f64> {
    let mut x = vec![0.0; lp.state_len()];
    x[0] = 0.2;
    x
}

/// The orbit near the end of a run: Newton from its last section crossing, with the interval
/// between its last two crossings as the period guess.
///
/// # Errors
///
/// A diverged run, one that settles to the equilibrium, or fewer than two crossings
/// ([`Error::NoConvergence`]); those of [`find_orbit`].
pub fn orbit_from_run(
    lp: &TimeLoop,
    run: &TimeSimulation,
    settings: &OrbitSettings,
) -> Result<LoopOrbit> {
    let no = |detail: &str| Error::NoConvergence {
        solver: "loop periodic orbit",
        detail: detail.into(),
    };
    match run.result.outcome {
        Outcome::Diverged => return Err(no("the run diverged: no orbit near its end")),
        Outcome::Equilibrium => {
            return Err(no(
                "the run settles to the equilibrium: no oscillation to follow",
            ))
        }
        _ => {}
    }
    let c = &run.crossings;
    if c.len() < 2 {
        return Err(no(
            "the run crosses the section e' = 0 fewer than twice: no orbit to start from",
        ));
    }
    let (a, b) = (&c[c.len() - 2], &c[c.len() - 1]);
    find_orbit(lp, &b.state, b.t - a.t, settings)
}

/// The exact orbit nearest a harmonic-balance prediction (`amplitude` of `e` in the element's
/// units, `sigma` for the engine, frequency `w`) of the loop `lp` at its gain: a run from the
/// linearised cycle ([`crate::feedback::Loop::cycle_start`]) to its first section crossing
/// (within 1.5 predicted periods), then Newton ([`find_orbit`]) from there with the predicted
/// period. The short run only brings the start onto the section: an unstable prediction (a
/// saddle) is hardly left in a quarter period, so Newton can converge to the saddle orbit too.
/// It lets a step grow by up to 10 times (not [`TimeSimSettings`]'s 1.1, which pays off only
/// over long runs): its section point, and so every exact curve of `dfstab report --exact` that
/// is continued from it, stays what it was before that default. With a delay the loop is
/// [`crate::feedback::Loop::simulation_loop`] (the run starts from the loop's initial history)
/// and Newton that of [`crate::time::delayed::orbit`] (the history in the state), as
/// [`find_orbit`] takes it.
///
/// [`TimeSimSettings`]: crate::time::sim::TimeSimSettings
///
/// # Errors
///
/// Bad `amplitude` or `w` ([`Error::InvalidParameter`]); no crossing of the section in the run,
/// or those of [`find_orbit`] ([`Error::NoConvergence`]).
pub fn orbit_near_cycle(
    lp: &crate::feedback::Loop,
    amplitude: f64,
    w: f64,
    settings: &OrbitSettings,
) -> Result<LoopOrbit> {
    require_positive("amplitude", amplitude)?;
    require_positive("w", w)?;
    let tl = lp.simulation_loop()?;
    let init = lp.cycle_start(amplitude, w)?;
    let period = std::f64::consts::TAU / w;
    let run = crate::time::sim::simulate(
        &tl,
        &init,
        1.5 * period,
        &crate::time::sim::TimeSimSettings {
            max_step_growth: 10.0,
            ..crate::time::sim::TimeSimSettings::default()
        },
    )?;
    let Some(c) = run.crossings.first() else {
        return Err(Error::NoConvergence {
            solver: "loop periodic orbit",
            detail: format!(
                "the run from the predicted cycle (amplitude {amplitude}, w {w}) did not cross \
                 the section e' = 0 in 1.5 periods"
            ),
        });
    };
    find_orbit(&tl, &c.state, period, settings)
}
