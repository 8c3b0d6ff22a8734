//! Exact periodic orbits of a loop with a delay, with their Floquet multipliers.
//!
//! # Method
//!
//! With a delay the state at the Poincaré section (`e' = 0` falling, as without one:
//! [`crate::time::orbit`]) is the state vector `y` *and* the input's history `e(t + s)`,
//! `s` in `[-tau, 0]`. The history is discretised on the `M + 1` Chebyshev points of the
//! second kind `s_j = -tau (1 - cos(j pi / M)) / 2` (`s_0 = 0`, `s_M = -tau`) and taken
//! between them as their interpolating polynomial (barycentric form); `e(s_0) = e(y)` is
//! the state's own, so the unknowns are `y` (its Newton variables, those of the undelayed
//! search) and the `M` values `e(s_1..s_M)`.
//!
//! The return map `P` runs the delayed loop ([`super`]) from `y` with that history to the
//! first section crossing after half the guessed period `t_r`, and returns the state there with
//! the new history's node values `e(t_r + s_j)`, read from the run's dense output (or, for
//! `t_r + s_j < 0`, from the history it started with). A periodic orbit is a fixed point,
//! found by Newton's method with the Jacobian `DP` from one-sided finite differences (step
//! `fd_step` times each unknown's largest magnitude over the period) and a halving line
//! search (the time domain's one Newton iteration, as for the undelayed orbits). `DP` maps every state onto the section, so it has the
//! eigenvalue 0 along the flow and `DP - I` stays regular, as without a delay.
//!
//! **Floquet multipliers** are the eigenvalues of the discretised `DP` (an `(k + M)`-square
//! matrix): the loop with a delay has infinitely many, accumulating at 0; the discretisation
//! resolves the leading ones. The search is made twice, with `M` and `2 M` nodes (the second
//! from the first's orbit), and the multipliers of the finer one are reported; the **stated
//! accuracy** ([`DelayedOrbit::multiplier_change`]) is the largest distance between a
//! reported multiplier and the nearest one of the coarser discretisation (refinement). Those
//! of modulus below [`MULTIPLIER_FLOOR`] are not reported (the trivial 0 of the flow direction
//! is among them).
//!
//! Where the orbit's history over `[-tau, 0]` is smooth (no switch of the element in the last
//! `tau` before the section, e.g. a relay whose half period exceeds its delay), the
//! polynomial converges spectrally and the orbit is exact to the integration tolerance; a
//! switch inside the window (a kink in `e'` or a higher derivative) slows the convergence to
//! algebraic, which the refinement shows.
//!
//! # Hazards
//!
//! As for the undelayed orbits (a piecewise-smooth return map, grazing); the finite
//! differences give the multipliers to about `rtol / fd_step` besides the discretisation's
//! error; the engine's stop events are counted over the whole last run (a step past the
//! return may hold one more).

// Exact comparisons are intended: a node time is looked up exactly.
#![allow(clippy::float_cmp)]

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::{levels, mode_of, DelayState, DelayedDriver, What};
use crate::error::{require_positive, Error, Result};
use crate::hybrid::{HybridSettings, Mode};
use crate::nonlinearity::Element;
use crate::ode::{brent_root, DenseStep, OdeSettings};
use crate::time::element::{ElementMode, Model};
use crate::time::history::{InputHistory, NodeHistory};
use crate::time::measure::{e_range, measure, orbit_measures, StopEvents, Track};
use crate::time::newton::{newton, Damping, NewtonFailure, NewtonProblem, NewtonSettings};
use crate::time::orbit::{
    admissible, scaled_max, variables, LoopOrbit, Multiplier, OrbitSettings, OrbitStability,
    SectionWatch,
};
use crate::time::sim::start_state;
use crate::time::{dispatch, TimeLoop};

/// History nodes of the coarser discretisation (the finer has twice as many).
pub const HISTORY_NODES: usize = 12;

/// Multipliers of smaller modulus are not reported (module docs).
pub const MULTIPLIER_FLOOR: f64 = 1e-3;

/// Most multipliers reported.
const MAX_MULTIPLIERS: usize = 8;

/// Returns of the warm-up that gives a state guess its history.
const WARM_UP: usize = 2;

/// An exact periodic orbit of a loop with a delay, with the accuracy of its multipliers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DelayedOrbit {
    /// The orbit, as for a loop without a delay (the multipliers those of the finer
    /// discretisation of the history).
    pub orbit: LoopOrbit,
    /// History nodes of the finer discretisation (`M` past the section point's own).
    pub nodes: usize,
    /// The largest distance of a reported multiplier to the nearest of the discretisation with
    /// half the nodes: the multipliers' stated accuracy.
    pub multiplier_change: f64,
    /// The coarser discretisation's multipliers (modulus at least [`MULTIPLIER_FLOOR`]).
    pub coarse_multipliers: Vec<Multiplier>,
    /// The change of the period between the two discretisations, s.
    pub period_change: f64,
    /// The history at the section point: `(s, e(s))` at the finer nodes, `s` in `[-tau, 0]`.
    pub history: Vec<(f64, f64)>,
}

/// The Chebyshev discretisation of the history window (module docs).
#[derive(Debug, Clone)]
pub(crate) struct Disc {
    /// `s_j`, `j = 0..=M` (`s_0 = 0`).
    s: Vec<f64>,
    /// Barycentric weights.
    w: Vec<f64>,
}

impl Disc {
    pub(crate) fn new(tau: f64, m: usize) -> Self {
        let s = (0..=m)
            .map(|j| match j {
                0 => 0.0,
                j if j == m => -tau,
                j => -0.5 * tau * (1.0 - (PI * j as f64 / m as f64).cos()),
            })
            .collect();
        let w = (0..=m)
            .map(|j| {
                let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
                if j == 0 || j == m {
                    0.5 * sign
                } else {
                    sign
                }
            })
            .collect();
        Self { s, w }
    }

    fn nodes(&self) -> usize {
        self.s.len() - 1
    }

    /// The history with node values `vals` (`M + 1`, `vals[0]` at `s = 0`) at the start `t0`.
    fn history(&self, t0: f64, vals: &[f64]) -> NodeHistory {
        NodeHistory::new(
            self.s.iter().map(|s| t0 + s).collect(),
            vals.to_vec(),
            self.w.clone(),
        )
    }
}

/// One return of the delayed map.
pub(crate) struct DRet<const N: usize> {
    pub(crate) t: f64,
    pub(crate) end: [f64; N],
    /// `e(t_r + s_j)`, `j = 1..=M`.
    pub(crate) nodes: Vec<f64>,
    tracks: Vec<Track>,
    events: usize,
    stops: StopEvents,
    range: [f64; N],
    /// Largest `|e|` over the return.
    e_range: f64,
    /// The element's mode at the start.
    mode: ElementMode,
}

/// The events of one period `[0, t]` of an orbit from the times `times` of a return: those
/// inside, and one for an event at the section itself, whether the run met it at the start
/// (a memoryless element's switch scheduled from the history) or at the return (a chain's
/// stage switching on the section: a relay's switch is the peak of `e` it follows).
fn events_per_period(times: &[f64], t: f64) -> usize {
    let tol = 1e-8 * t;
    let inside = times.iter().filter(|&&te| te > tol && te < t - tol).count();
    let at_section = times
        .iter()
        .any(|&te| te.abs() <= tol || (te - t).abs() <= tol);
    inside + usize::from(at_section)
}

/// The delayed return map on `(Newton variables, history nodes)`.
pub(crate) struct DelayedMap<'a, const N: usize> {
    pub(crate) model: &'a Model<N>,
    tau: f64,
    hs: HybridSettings,
    t_min: f64,
    max_time: f64,
    pub(crate) evals: usize,
    disc: Disc,
    pub(crate) vars: Vec<usize>,
    /// The state's entries that are not Newton variables (a relay's level with hysteresis).
    base: [f64; N],
}

/// The integration settings of the delayed orbits.
fn orbit_hybrid(settings: &OrbitSettings) -> HybridSettings {
    HybridSettings {
        ode: OdeSettings {
            tolerances: settings.tolerances,
            h_max: 0.25,
            ..OdeSettings::default()
        },
        ..HybridSettings::default()
    }
}

impl<'a, const N: usize> DelayedMap<'a, N> {
    /// The map of `model` (delay `tau`) with `nodes` history nodes, the section crossing looked
    /// for after half of `period`; `base` holds the entries that are not Newton variables.
    pub(crate) fn new(
        model: &'a Model<N>,
        tau: f64,
        nodes: usize,
        period: f64,
        settings: &OrbitSettings,
        base: [f64; N],
    ) -> Self {
        DelayedMap {
            model,
            tau,
            hs: orbit_hybrid(settings),
            t_min: 0.5 * period,
            max_time: settings.max_return * period,
            evals: 0,
            disc: Disc::new(tau, nodes),
            vars: variables(model),
            base,
        }
    }

    /// The unknowns of `other` (another discretisation of the window, of the same model or
    /// another delay: the nodes are at the same fractions of the window) for the unknowns `z`
    /// of this one: the history's interpolant at its nodes.
    pub(crate) fn transfer(&self, z: &DVector<f64>, other: &DelayedMap<N>) -> DVector<f64> {
        let y = self.state_of(z);
        let k = self.vars.len();
        let mut vals = vec![self.model.e(&y)];
        vals.extend(z.iter().skip(k));
        let h = self.disc.history(0.0, &vals);
        let scale = if self.tau > 0.0 {
            self.tau / other.tau
        } else {
            1.0
        };
        let nodes: Vec<f64> = other.disc.s[1..]
            .iter()
            .map(|&s| h.eval(s * scale).0)
            .collect();
        other.unknowns(&y, &nodes)
    }
}

impl<const N: usize> DelayedMap<'_, N> {
    pub(crate) fn state_of(&self, z: &DVector<f64>) -> [f64; N] {
        let mut y = self.base;
        for (j, &v) in self.vars.iter().enumerate() {
            y[v] = z[j];
        }
        admissible(self.model, y)
    }

    /// The unknowns `z` with their state entries made admissible (an engine state on or
    /// inside its stops: [`admissible`]).
    pub(crate) fn projected(&self, mut z: DVector<f64>) -> DVector<f64> {
        let y = self.state_of(&z);
        for (j, &v) in self.vars.iter().enumerate() {
            z[j] = y[v];
        }
        z
    }

    pub(crate) fn unknowns(&self, y: &[f64; N], nodes: &[f64]) -> DVector<f64> {
        DVector::from_iterator(
            self.vars.len() + nodes.len(),
            self.vars.iter().map(|&v| y[v]).chain(nodes.iter().copied()),
        )
    }

    /// The run's start: the history, the element's mode and the switches it has scheduled.
    fn start(&self, y: &mut [f64; N], hist: InputHistory) -> Result<DelayState> {
        let model = self.model;
        let tau = self.tau;
        let (w, wd) = hist.eval(-tau);
        let mut queue = Vec::new();
        // A chain's stages locate their events on the history itself (`time::chain::delayed`).
        if let Some(mode) = crate::time::chain::delayed::start_mode(model, y, (w, wd)) {
            return Ok(DelayState {
                hist,
                queue,
                mode: mode?,
            });
        }
        let mode = match model.element {
            Element::Engine { .. } => ElementMode::Engine(Mode::Free),
            _ if super::has_state(&model.element) => super::modes::initial_mode(model, w, wd, y),
            el => {
                // The history's crossings of the breakpoints switch the element `tau` later.
                let m = 8 * self.disc.nodes();
                let g = |s: f64| hist.eval(s).0;
                for (l, up, down) in levels(&el) {
                    let mut sa = -tau;
                    let mut ga = g(sa) - l;
                    for k in 1..=m {
                        let sb = -tau + tau * k as f64 / m as f64;
                        let sb = if k == m { 0.0 } else { sb };
                        let gb = g(sb) - l;
                        let to = if ga < 0.0 && gb >= 0.0 {
                            Some(up)
                        } else if ga > 0.0 && gb <= 0.0 {
                            Some(down)
                        } else {
                            None
                        };
                        if let Some(to) = to {
                            let sc = if gb == 0.0 {
                                sb
                            } else {
                                brent_root(|s| g(s) - l, sa, sb, ga, gb)
                            };
                            if sc < 0.0 {
                                super::schedule(&mut queue, sc + tau, What::Switch(to));
                            }
                        }
                        sa = sb;
                        ga = gb;
                    }
                }
                mode_of(&el, w)
            }
        };
        Ok(DelayState { hist, queue, mode })
    }

    pub(crate) fn run(&mut self, z: &DVector<f64>, keep: bool) -> Result<DRet<N>> {
        self.evals += 1;
        let model = self.model;
        let k = self.vars.len();
        let mut y = self.state_of(z);
        let mut vals = vec![model.e(&y)];
        vals.extend(z.iter().skip(k));
        let before = self.disc.history(0.0, &vals);
        let hist = InputHistory::with_nodes(0.0, before.clone(), 2.0 * self.tau);
        let state = self.start(&mut y, hist)?;
        let mut mode = state.mode;
        let mut first = true;
        let mut drv = DelayedDriver::new(model, 0.0, y, self.hs, Some(state))?;
        let mut steps: Vec<(f64, f64, DenseStep<N>)> = Vec::new();
        let mut watch = SectionWatch::new(self.t_min, keep);
        let mut e_max = vals.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        drv.run(self.max_time, |seg| {
            steps.push((seg.t0, seg.t1, *seg.step));
            if first {
                mode = seg.mode;
                first = false;
            }
            e_max = e_max.max(model.e(&seg.step.y1).abs());
            watch.observe(model, seg)
        })?;
        let (t, end) = watch.first("delayed periodic orbit", self.max_time)?;
        let SectionWatch { tracks, range, .. } = watch;
        let nodes = self.disc.s[1..]
            .iter()
            .map(|&s| {
                let ts = t + s;
                if ts < 0.0 {
                    return before.eval(ts).0;
                }
                let i = steps.partition_point(|p| p.0 <= ts).saturating_sub(1);
                model.e(&steps[i].2.eval(ts))
            })
            .collect();
        let events = events_per_period(&drv.event_times(), t);
        Ok(DRet {
            t,
            end,
            nodes,
            tracks,
            events,
            stops: drv.stop_events(),
            range,
            e_range: e_max,
            mode,
        })
    }

    /// The unknowns after the warm-up from the state `y0`: the history held at `e(y0)`, then
    /// [`WARM_UP`] returns of the map, which give the state its own history.
    ///
    /// # Errors
    ///
    /// Those of a return ([`DelayedMap::run`]).
    pub(crate) fn warmed(&mut self, y0: &[f64; N]) -> Result<DVector<f64>> {
        let e0 = self.model.e(y0);
        let mut z = self.unknowns(y0, &vec![e0; self.disc.nodes()]);
        for _ in 0..WARM_UP {
            let r = self.run(&z, false)?;
            z = self.unknowns(&r.end, &r.nodes);
        }
        Ok(z)
    }

    /// The scales of the unknowns over a return.
    pub(crate) fn scales(&self, ret: &DRet<N>) -> (f64, Vec<f64>) {
        let big = self
            .vars
            .iter()
            .fold(ret.e_range, |m, &i| m.max(ret.range[i]));
        let floor = (1e-9 * big).max(f64::MIN_POSITIVE);
        let scale = self
            .vars
            .iter()
            .map(|&i| ret.range[i])
            .chain(std::iter::repeat_n(ret.e_range, self.disc.nodes()))
            .map(|r| r.max(floor))
            .collect();
        (big, scale)
    }
}

/// An iterate: the unknowns, their return, residual and its scaled norm.
struct It<const N: usize> {
    z: DVector<f64>,
    ret: DRet<N>,
    r: DVector<f64>,
    rn: f64,
}

struct OrbitNewton<'m, 'a, const N: usize> {
    map: &'m mut DelayedMap<'a, N>,
    scale: Vec<f64>,
    fd_step: f64,
}

impl<const N: usize> OrbitNewton<'_, '_, N> {
    fn iterate(&self, z: DVector<f64>, ret: DRet<N>) -> It<N> {
        let p = self.map.unknowns(&ret.end, &ret.nodes);
        let r = &p - &z;
        let rn = scaled_max(&r, &self.scale);
        It { z, ret, r, rn }
    }

    /// `DP` at `x` by one-sided differences (an engine on a stop perturbed inward).
    fn jacobian(&mut self, x: &It<N>) -> Result<DMatrix<f64>> {
        fd_jacobian(self.map, &x.z, &x.ret, &self.scale, self.fd_step)
    }
}

/// `DP` of `map` at `z` (whose return is `ret`) by one-sided differences of steps `fd_step`
/// times `scale` (an engine on a stop perturbed inward).
pub(crate) fn fd_jacobian<const N: usize>(
    map: &mut DelayedMap<N>,
    z0: &DVector<f64>,
    ret: &DRet<N>,
    scale: &[f64],
    fd_step: f64,
) -> Result<DMatrix<f64>> {
    let n = z0.len();
    let p = map.unknowns(&ret.end, &ret.nodes);
    let bl = map.model.beta_limit;
    let y = map.state_of(z0);
    let mut m = DMatrix::zeros(n, n);
    for j in 0..n {
        let mut h = fd_step * scale[j];
        let on_stop = j < map.vars.len()
            && bl > 0.0
            && y[N - 2].abs() == bl
            && (map.vars[j] == N - 2 || map.vars[j] == N - 1);
        if on_stop {
            h = -h.copysign(y[N - 2]);
        }
        let mut z = z0.clone();
        z[j] += h;
        let r = map.run(&z, false)?;
        let pz = map.unknowns(&r.end, &r.nodes);
        m.set_column(j, &((pz - &p) / h));
    }
    Ok(m)
}

impl<const N: usize> NewtonProblem for OrbitNewton<'_, '_, N> {
    type Iterate = It<N>;
    fn resid(&self, x: &It<N>) -> f64 {
        x.rn
    }
    fn direction(&mut self, x: &It<N>) -> Result<Option<DVector<f64>>> {
        let dp = self.jacobian(x)?;
        let n = dp.nrows();
        Ok((dp - DMatrix::identity(n, n)).lu().solve(&(-&x.r)))
    }
    fn trial(&mut self, x: &It<N>, dx: &DVector<f64>, lambda: f64) -> Result<It<N>> {
        let z = self.map.projected(&x.z + dx * lambda);
        let ret = self.map.run(&z, false)?;
        Ok(self.iterate(z, ret))
    }
}

/// One discretisation's converged orbit.
pub(crate) struct Solved<const N: usize> {
    pub(crate) z: DVector<f64>,
    pub(crate) ret: DRet<N>,
    pub(crate) rn: f64,
    pub(crate) iterations: usize,
    pub(crate) multipliers: Vec<Multiplier>,
    pub(crate) big: f64,
}

fn no_conv(detail: String) -> Error {
    Error::NoConvergence {
        solver: "delayed periodic orbit",
        detail,
    }
}

/// Newton from `z0` on the map's discretisation.
fn solve<const N: usize>(
    map: &mut DelayedMap<N>,
    z0: DVector<f64>,
    settings: &OrbitSettings,
) -> Result<Solved<N>> {
    let ret = map.run(&z0, false)?;
    let (big, scale) = map.scales(&ret);
    let mut pr = OrbitNewton {
        map,
        scale,
        fd_step: settings.fd_step,
    };
    let x0 = pr.iterate(z0, ret);
    let ns = NewtonSettings {
        tol: settings.tol,
        max_iter: settings.max_iter,
        damping: Damping::Backtrack { halvings: 8 },
        stop_on_stall: false,
    };
    let (x, iterations) = newton(&mut pr, x0, &ns)?.map_err(|f| {
        no_conv(match f {
            NewtonFailure::MaxIterations { resid } => format!(
                "no periodic orbit within {} Newton iterations (scaled residual {resid:.2e})",
                settings.max_iter
            ),
            NewtonFailure::Singular => "singular Newton matrix DP - I (a multiplier at 1)".into(),
            NewtonFailure::NoDecrease { resid } => format!(
                "Newton's method stalled at scaled residual {resid:.2e} (a non-smooth return map?)"
            ),
            other => format!("Newton's method failed: {other:?}"),
        })
    })?;
    let dp = pr.jacobian(&x)?;
    let multipliers = eigen(dp).ok_or_else(|| {
        no_conv("the eigenvalues of the return-map Jacobian did not converge".into())
    })?;
    Ok(Solved {
        z: x.z,
        ret: x.ret,
        rn: x.rn,
        iterations,
        multipliers,
        big,
    })
}

/// The eigenvalues of `dp` of modulus at least [`MULTIPLIER_FLOOR`], largest first (at most
/// [`MAX_MULTIPLIERS`]).
pub(crate) fn eigen(dp: DMatrix<f64>) -> Option<Vec<Multiplier>> {
    let eig = nalgebra::Schur::try_new(dp, f64::EPSILON, 4000)?.complex_eigenvalues();
    let mut out: Vec<Multiplier> = eig
        .iter()
        .map(|z: &Complex64| Multiplier {
            re: z.re,
            im: z.im,
            abs: z.norm(),
        })
        .filter(|m| m.abs >= MULTIPLIER_FLOOR)
        .collect();
    out.sort_by(|a, b| b.abs.total_cmp(&a.abs));
    out.truncate(MAX_MULTIPLIERS);
    Some(out)
}

/// The largest distance of a multiplier of `fine` to the nearest of `coarse` (and the other
/// way round for those of `coarse` above the floor by a margin, so a lost one counts).
pub(crate) fn change(fine: &[Multiplier], coarse: &[Multiplier]) -> f64 {
    let dist = |a: &Multiplier, set: &[Multiplier]| {
        set.iter()
            .map(|b| (a.re - b.re).hypot(a.im - b.im))
            .fold(f64::INFINITY, f64::min)
            .min(a.abs)
    };
    let one = fine.iter().map(|a| dist(a, coarse)).fold(0.0, f64::max);
    let two = coarse
        .iter()
        .filter(|a| a.abs >= 2.0 * MULTIPLIER_FLOOR)
        .map(|a| dist(a, fine))
        .fold(0.0, f64::max);
    one.max(two)
}

/// The exact periodic orbit of the delayed loop `lp` through the section point nearest
/// `guess` (a state vector near a maximum of `e`), with `period` the guessed period: the
/// history before `guess` is made by two returns of the map from `guess` with the
/// history held, then Newton with [`HISTORY_NODES`] and twice as many nodes (module docs).
///
/// # Errors
///
/// A loop without a delay, bad `guess`, `period` or settings ([`Error::InvalidParameter`]);
/// those of the undelayed search ([`Error::NoConvergence`]).
pub fn find_delayed_orbit(
    lp: &TimeLoop,
    guess: &[f64],
    period: f64,
    settings: &OrbitSettings,
) -> Result<DelayedOrbit> {
    settings.validate()?;
    require_positive("period", period)?;
    if lp.delay.is_none() {
        return Err(Error::invalid(
            "delay",
            0.0,
            "must be > 0 for a delayed periodic orbit (the loop has no delay)",
        ));
    }
    dispatch!(lp.integration_order(), find_n(lp, guess, period, settings))
}

fn find_n<const N: usize>(
    lp: &TimeLoop,
    guess: &[f64],
    period: f64,
    settings: &OrbitSettings,
) -> Result<DelayedOrbit> {
    let model = Model::<N>::new(lp);
    let tau = lp.delay.as_ref().map_or(0.0, |d| d.tau);
    let y0 = admissible(&model, start_state(&model, lp, guess)?);
    let mut coarse = DelayedMap::new(&model, tau, HISTORY_NODES, period, settings, y0);
    let vars = coarse.vars.clone();
    let z = coarse.warmed(&y0)?;
    let c = solve(&mut coarse, z, settings)?;
    // The finer discretisation from the coarse orbit's history.
    let k = vars.len();
    let yc = coarse.state_of(&c.z);
    let mut vals = vec![model.e(&yc)];
    vals.extend(c.z.iter().skip(k));
    let hc = coarse.disc.history(0.0, &vals);
    let mut fine = DelayedMap {
        disc: Disc::new(tau, 2 * HISTORY_NODES),
        t_min: 0.5 * c.ret.t,
        max_time: settings.max_return * c.ret.t,
        evals: 0,
        base: yc,
        ..coarse
    };
    let fine_nodes: Vec<f64> = fine.disc.s[1..].iter().map(|&s| hc.eval(s).0).collect();
    let z = fine.unknowns(&yc, &fine_nodes);
    let f = solve(&mut fine, z, settings)?;
    let multiplier_change = change(&f.multipliers, &c.multipliers);
    let y = fine.state_of(&f.z);
    let mut hist = vec![(0.0, model.e(&y))];
    hist.extend(
        fine.disc.s[1..]
            .iter()
            .copied()
            .zip(f.z.iter().skip(k).copied()),
    );
    let evals = coarse.evals + fine.evals;
    let mut orbit = finish(&model, &mut fine, &f, y, evals)?;
    orbit.multiplier_accuracy = Some(multiplier_change);
    Ok(DelayedOrbit {
        period_change: (orbit.period - c.ret.t).abs(),
        orbit,
        nodes: 2 * HISTORY_NODES,
        multiplier_change,
        coarse_multipliers: c.multipliers,
        history: hist,
    })
}

/// The orbit record of the converged fine discretisation.
pub(crate) fn finish<const N: usize>(
    model: &Model<N>,
    map: &mut DelayedMap<N>,
    s: &Solved<N>,
    y: [f64; N],
    evals: usize,
) -> Result<LoopOrbit> {
    let last = map.run(&s.z, true)?;
    let t = last.t;
    let f = measure(model, &last.tracks, 0.0, t, 1);
    let (emax, emin) = e_range(&last.tracks, 0.0, t).unwrap_or((0.0, 0.0));
    let peak = 0.5 * (emax - emin);
    let (engine, vehicle) = orbit_measures(model, &last.tracks, t, &f, peak, last.stops);
    if f.amplitude <= 1e-9 * s.big || emax - emin <= 0.0 {
        return Err(no_conv(format!(
            "Newton's method converged to the equilibrium (amplitude {:.1e}), not to an \
             oscillation",
            f.amplitude
        )));
    }
    let mode = last.mode;
    let spectral_radius = s.multipliers.first().map_or(0.0, |m| m.abs);
    Ok(LoopOrbit {
        state: model.unpack(&y),
        mode,
        period: t,
        w: f.w,
        amplitude: f.amplitude,
        peak,
        bias: f.mean,
        output_amplitude: f.output_amplitude,
        output_phase: f.output_phase,
        events: last.events,
        multipliers: s.multipliers.clone(),
        spectral_radius,
        stability: if spectral_radius < 1.0 {
            OrbitStability::Stable
        } else {
            OrbitStability::Unstable
        },
        residual: s.rn,
        iterations: s.iterations,
        map_evaluations: evals + map.evals,
        multiplier_accuracy: None,
        engine,
        vehicle,
    })
}

/// Runs one period of the delayed orbit `d` of `model` from its section point with its history
/// on its nodes, showing every piece to `observer`: what a chain's element amplitudes integrate
/// ([`crate::time::chain::orbit::element_amplitudes`]).
///
/// # Errors
///
/// Those of the run.
pub(crate) fn run_period<const N: usize, O>(
    model: &Model<N>,
    d: &DelayedOrbit,
    settings: &OrbitSettings,
    observer: O,
) -> Result<()>
where
    O: FnMut(&crate::time::element::Seg<N>) -> crate::hybrid::Control,
{
    let tau = model.delay.as_ref().map_or(0.0, |x| x.tau);
    let mut y = admissible(model, model.pack(&d.orbit.state));
    let map = DelayedMap::new(model, tau, d.nodes, d.orbit.period, settings, y);
    let vals: Vec<f64> = d.history.iter().map(|p| p.1).collect();
    let hist = InputHistory::with_nodes(0.0, map.disc.history(0.0, &vals), 2.0 * tau);
    let state = map.start(&mut y, hist)?;
    DelayedDriver::new(model, 0.0, y, map.hs, Some(state))?.run(d.orbit.period, observer)?;
    Ok(())
}
