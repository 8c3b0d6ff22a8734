//! Exact periodic orbits of the nonlinear closed loop, with their Floquet multipliers: how far the
//! describing function is off, measured without the approximation.
//!
//! # Method
//!
//! The Poincaré section is the one of [`crate::simulate`]: `theta' = 0` falling (a maximum of the
//! attitude). On it the state is `u = (y', theta, beta, beta')` (with `theta' = 0`), and the return map
//! `P(u)` integrates the closed loop of eqs. (1)-(6) (stops included, [`crate::hybrid`]) from `u`
//! to the next crossing. A periodic orbit is a fixed point `P(u) = u`, found by Newton's method
//! with the Jacobian `DP` from one-sided finite differences (a component on a stop is perturbed
//! inward) and a halving line search on the scaled residual. The eigenvalues of `DP` at the fixed
//! point are the orbit's four non-trivial Floquet multipliers (the section removes the trivial one,
//! `1`, of the flow direction): the orbit attracts if all lie inside the unit circle, and is a saddle
//! if one lies outside. A dwell on a stop makes some multipliers zero (the stop forgets the engine
//! state).
//!
//! The scaled residual is the largest of `|d theta| / theta_s`, `|d beta| / beta_l`,
//! `|d beta'| / (w beta_l)` and `|d y'| / y_s`, with `theta_s = max(|theta|, 1e-6)` and
//! `y_s = max(|y'|, 1 in/s)` at the section point, `w` the orbit's frequency; Newton stops when it is at
//! most [`OrbitSettings::tol`].
//!
//! # Measured quantities
//!
//! Over one period of the converged orbit, with the quadrature of [`crate::simulate`] (8-point
//! Gauss–Legendre on the dense output of every step): the fundamental of `beta_c` as `sigma` and
//! `beta0_deg`, its mean, `sigma_peak`, the time on the stops, the attitude amplitude, and the events
//! of one period. These are the same quantities [`crate::simulate::SimResult`] reports for a settled
//! run, so a long run that settles on a stable orbit must agree with it (a test checks this).
//!
//! # Where the guesses come from
//!
//! [`orbit_from_run`] starts Newton from the last section crossing of a run (a run that has settled
//! on, or lingers near, an orbit). [`saddle_between`] starts it near the saddle cycle that separates
//! two runs started just below and just above a threshold (from [`crate::simulate::bisect_threshold`]):
//! both runs follow the saddle's stable manifold, linger near the saddle and then leave it in
//! opposite directions, so the crossing where the outward run changes least while the two runs are
//! still together lies near the saddle.
//!
//! # What it finds (worked example, `a0 = 20`, `wn = 2`, `xi = 0.4`)
//!
//! | `beta_l` | `a1` | harmonic balance `sigma`, `w`, stability | exact orbit `sigma`, `w` | multipliers (largest first) | exact stability |
//! |----|----|--------------------------|----------------|--------------------------|----------|
//! | 45 | 35 | 1.0713, 2.1566, stable   | 1.0674, 2.1585 | 0.773, 0.376 (pair), 1e-7 | stable |
//! | 90 | 35 | 0.8918, 2.0164, stable   | 0.8931, 2.0134 | 1.650, 1.199, 0.199, 2e-6 | unstable |
//! | 90 | 12 | 0.8045, 1.1842, stable (one-sided) | 0.8031, 1.1830 | -1.195, 0.791, 0.026, -6e-7 | unstable (flip) |
//! | 90 | 12 | 2.0520, 0.6369, unstable (dwell) | 1.1680, 0.9483 (saddle at the threshold) | 1.584, 0.779, 1e-6, 5e-9 | unstable |
//!
//! The leading multipliers are checked without finite differences in the tests: the deviation
//! from the orbit along a simulated run shrinks by 0.77268 per cycle (45 deg) and grows by 1.6503
//! per cycle (90 deg, `a1 = 35`), against 0.77267 and 1.65021 from the Jacobian; starts a relative
//! 1e-6 either side of the saddle go to the bounded oscillation and to divergence. Along the
//! boundaries of figure 12 ([`crate::verify::verify_boundaries`], 150 points at 90 deg), Newton
//! finds the saddle at 30 of the 42 thresholds (27 when it was looked for only once the bisection
//! had reached 1e-9: three saddles are found from the wider brackets of the staged search and lost
//! again closer in; every saddle found both ways agrees to 1e-10 in `sigma` and `w`); where it
//! does not, the row says why (the runs
//! either side part within a cycle, a strongly unstable or non-smooth return map, or only a stable
//! orbit nearby).
//!
//! # Hazards
//!
//! - The return map is only piecewise smooth: a small change of the state can add or remove a
//!   touch, an impact or a dwell (grazing). Newton may then fail, and says so
//!   ([`Error::NoConvergence`]); it never returns a point whose residual exceeds the tolerance.
//! - The section counts maxima of the attitude. A motion with several maxima per period (a slow
//!   dwell cycle with a faster ripple riding on it: the predicted cycles at `w` of about 0.1 rad/s
//!   along figure 12(a)) has no period-one return: Newton then converges to a different orbit,
//!   stalls, or the runs either side of a threshold part "within a cycle". Such rows are reported
//!   without an orbit, with the reason.
//! - A multiplier near `1` (a fold, or the slow drift of `y'`) makes `DP - I` nearly singular and the
//!   orbit sensitive; the multipliers are reported so that this can be seen.
//! - Finite differences of step `fd_step` on a map integrated to `rtol` give the multipliers to
//!   about `rtol / fd_step` (1e-4 by default): enough to classify, not to 10 digits.

// Exact comparisons with the stop angle are intended: the driver puts `beta` exactly on the stop.
#![allow(clippy::float_cmp)]

use crate::error::{require_positive, Error, Result};
use crate::hybrid::{Control, HybridDriver, HybridSettings, Mode, Piece};
use crate::ode::OdeSettings;
use crate::simulate::{
    extremes, integrals, section_crossings, LoopSystem, Outcome, SectionCrossing, SimConfig,
    Simulation, Stored,
};
use nalgebra::Matrix4;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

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
    /// Relative integration tolerance, default 1e-11 (absolute: 1e-3 of it).
    pub rtol: f64,
}

impl Default for OrbitSettings {
    fn default() -> Self {
        Self {
            tol: 1e-9,
            max_iter: 30,
            fd_step: 1e-6,
            max_return: 3.0,
            rtol: 1e-11,
        }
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

/// An exact periodic orbit of the closed loop (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PeriodicOrbit {
    /// Section point `[y', theta, theta', beta, beta']` (in/s, rad, rad/s, rad, rad/s), `theta' = 0`.
    pub state: [f64; 5],
    /// Period, s.
    pub period: f64,
    /// Frequency `2 pi / period`, rad/s.
    pub w: f64,
    /// Fundamental amplitude of `beta_c` over one period divided by `beta_l`.
    pub sigma: f64,
    /// Fundamental amplitude of `beta_c`, degrees.
    pub beta0_deg: f64,
    /// Half the peak-to-peak of `beta_c`, divided by `beta_l`.
    pub sigma_peak: f64,
    /// Mean of `beta_c` over the period, degrees (non-zero for a one-sided orbit).
    pub mean_deg: f64,
    /// Fraction of the period the engine dwells on a stop.
    pub stop_fraction: f64,
    /// Half the peak-to-peak of `theta`, degrees.
    pub theta_amp_deg: f64,
    /// Impacts in one period.
    pub impacts: usize,
    /// Touches in one period.
    pub touches: usize,
    /// Releases in one period.
    pub releases: usize,
    /// The four non-trivial Floquet multipliers, largest modulus first.
    pub multipliers: Vec<Multiplier>,
    /// Largest modulus of the multipliers.
    pub spectral_radius: f64,
    /// Stable or unstable, from the multipliers.
    pub stability: OrbitStability,
    /// Scaled residual of `P(u) - u` at the returned point.
    pub residual: f64,
    /// Newton iterations taken.
    pub iterations: usize,
    /// Return-map evaluations (one period of integration each).
    pub map_evaluations: usize,
}

/// The return map of one loop.
struct ReturnMap<'a> {
    sys: &'a LoopSystem,
    hs: HybridSettings,
    max_time: f64,
    evals: usize,
}

/// One return: the crossing reached, and (if asked) the pieces and event counts of the way there.
struct Return {
    end: SectionCrossing,
    pieces: Vec<Stored>,
    counts: (usize, usize, usize),
}

impl ReturnMap<'_> {
    fn run(&mut self, y0: [f64; 5], keep: bool) -> Result<Return> {
        self.evals += 1;
        let sys = self.sys;
        let mut d = HybridDriver::new(sys, 0.0, y0, self.hs)?;
        let mut found: Vec<SectionCrossing> = Vec::with_capacity(1);
        let mut pieces = Vec::new();
        let theta_limit = 0.5 * PI;
        let mut diverged = false;
        d.run(self.max_time, |p: &Piece<5>| {
            let before = found.len();
            section_crossings(p, &mut found);
            let end = if found.len() > before {
                found.truncate(before + 1);
                found[before].t
            } else {
                p.t1
            };
            if keep {
                pieces.push(Stored {
                    t0: p.t0,
                    t1: end,
                    on_stop: p.mode != Mode::Free,
                    theta_p: sys.theta_p,
                    step: *p.step,
                });
            }
            let th = p.step.y1[1].abs();
            if th.is_nan() || th > theta_limit {
                diverged = true;
                return Control::Stop;
            }
            if found.is_empty() {
                Control::Continue
            } else {
                Control::Stop
            }
        })?;
        let Some(end) = found.first().copied() else {
            return Err(Error::NoConvergence {
                solver: "periodic_orbit",
                detail: if diverged {
                    "the motion diverged before returning to the section theta' = 0".into()
                } else {
                    format!(
                        "no return to the section theta' = 0 within {:.3} s",
                        self.max_time
                    )
                },
            });
        };
        let c = d.counts();
        Ok(Return {
            end,
            pieces,
            counts: (c.impacts, c.touches, c.releases),
        })
    }
}

/// Section coordinates `(y', theta, beta, beta')` of a full state.
fn section(y: &[f64; 5]) -> [f64; 4] {
    [y[0], y[1], y[3], y[4]]
}

/// The full state of section coordinates (`theta' = 0`, `beta` kept within the stops).
fn full(u: &[f64; 4], bl: f64) -> [f64; 5] {
    let b = u[2].clamp(-bl, bl);
    let bd = if b.abs() == bl && u[3] * b > 0.0 {
        0.0
    } else {
        u[3]
    };
    [u[0], u[1], 0.0, b, bd]
}

/// Component scales of the residual (see the module docs).
fn scales(u: &[f64; 4], bl: f64, w: f64) -> [f64; 4] {
    [u[0].abs().max(1.0), u[1].abs().max(1e-6), bl, w * bl]
}

fn scaled_norm(r: &[f64; 4], sc: &[f64; 4]) -> f64 {
    r.iter()
        .zip(sc)
        .fold(0.0f64, |m, (x, s)| m.max((x / s).abs()))
}

/// Finds the periodic orbit of the loop of `cfg` (its gains, engine, stop angle and vehicle; its
/// initial state, disturbance and `t_end` are not used) through the section point nearest `guess`
/// (a state with `theta'` about zero, e.g. a crossing of [`Simulation::crossings`]), with `period`
/// the guessed period (sets the longest return time accepted). Only a constant programmed attitude
/// of zero and no external moment are considered (the undisturbed loop).
///
/// ```
/// use dfstab::orbit::{find_orbit, OrbitSettings, OrbitStability};
/// use dfstab::simulate::{simulate, InitialState, SimConfig};
/// // The worked example with a 45-degree stop: a0 = 20, a1 = 35, wn = 2, xi = 0.4.
/// let mut cfg = SimConfig::new(0.4, 2.0, 20.0, 35.0);
/// cfg.beta_limit_deg = 45.0;
/// cfg.initial = InitialState { theta_deg: 5.0, ..Default::default() };
/// cfg.t_end = 60.0;
/// let run = simulate(&cfg)?;
/// let last = run.crossings.last().unwrap();
/// let orbit = find_orbit(&cfg, last.y, 2.9, &OrbitSettings::default())?;
/// assert_eq!(orbit.stability, OrbitStability::Stable);
/// assert!((orbit.w - 2.1585).abs() < 1e-3 && (orbit.sigma - 1.0674).abs() < 1e-3);
/// # Ok::<(), dfstab::Error>(())
/// ```
///
/// # Errors
///
/// Invalid `cfg` or settings ([`Error::InvalidParameter`]); no convergence within `max_iter`
/// iterations, a return map that diverges or does not return, a singular Newton matrix, or
/// convergence to the equilibrium instead of an oscillation ([`Error::NoConvergence`]).
pub fn find_orbit(
    cfg: &SimConfig,
    guess: [f64; 5],
    period: f64,
    settings: &OrbitSettings,
) -> Result<PeriodicOrbit> {
    cfg.validate()?;
    require_positive("period", period)?;
    require_positive("tol", settings.tol)?;
    require_positive("fd_step", settings.fd_step)?;
    require_positive("rtol", settings.rtol)?;
    if !(settings.max_return.is_finite() && settings.max_return > 1.0) {
        return Err(Error::invalid(
            "max_return",
            settings.max_return,
            "must be a finite number > 1",
        ));
    }
    for (i, v) in guess.iter().enumerate() {
        if !v.is_finite() {
            return Err(Error::invalid(
                format!("guess[{i}]"),
                *v,
                "must be a finite number",
            ));
        }
    }
    let bl = cfg.beta_limit_deg.to_radians();
    let sys = cfg.loop_system(0.0, 0.0);
    let hs = HybridSettings {
        ode: OdeSettings {
            rtol: settings.rtol,
            atol: settings.rtol * 1e-3,
            h_max: cfg.settings.h_max,
            ..OdeSettings::default()
        },
        ..HybridSettings::default()
    };
    let mut map = ReturnMap {
        sys: &sys,
        hs,
        max_time: settings.max_return * period,
        evals: 0,
    };
    let no_conv = |detail: String| Error::NoConvergence {
        solver: "periodic_orbit",
        detail,
    };
    let mut u = section(&full(&section(&guess), bl));
    let mut ret = map.run(full(&u, bl), false)?;
    let w = 2.0 * PI / ret.end.t;
    let mut r = residual(&u, &ret.end.y);
    let mut norm = scaled_norm(&r, &scales(&u, bl, w));
    let mut iterations = 0;
    while norm > settings.tol {
        if iterations >= settings.max_iter {
            return Err(no_conv(format!(
                "no periodic orbit within {} Newton iterations (scaled residual {norm:.2e})",
                settings.max_iter
            )));
        }
        iterations += 1;
        let dp = jacobian(&mut map, &u, &ret.end.y, bl, settings.fd_step)?;
        let a = dp - Matrix4::identity();
        let Some(inv) = a.try_inverse() else {
            return Err(no_conv(
                "singular Newton matrix DP - I (a multiplier at 1)".into(),
            ));
        };
        let step = -(inv * nalgebra::Vector4::from(r));
        // Halving line search on the scaled residual.
        let mut lambda = 1.0;
        let mut accepted = false;
        for _ in 0..8 {
            let trial: [f64; 4] = std::array::from_fn(|i| u[i] + lambda * step[i]);
            let trial = section(&full(&trial, bl));
            if let Ok(tr) = map.run(full(&trial, bl), false) {
                let tw = 2.0 * PI / tr.end.t;
                let trr = residual(&trial, &tr.end.y);
                let tn = scaled_norm(&trr, &scales(&trial, bl, tw));
                if tn < norm {
                    u = trial;
                    ret = tr;
                    r = trr;
                    norm = tn;
                    accepted = true;
                    break;
                }
            }
            lambda *= 0.5;
        }
        if !accepted {
            return Err(no_conv(format!(
                "Newton's method stalled at scaled residual {norm:.2e} (a non-smooth return map?)"
            )));
        }
    }
    // Multipliers at the fixed point.
    let dp = jacobian(&mut map, &u, &ret.end.y, bl, settings.fd_step)?;
    let multipliers = eigenvalues(dp).ok_or_else(|| {
        no_conv("the eigenvalues of the return-map Jacobian did not converge".into())
    })?;
    let spectral_radius = multipliers.first().map_or(0.0, |m| m.abs);
    let stability = if spectral_radius < 1.0 {
        OrbitStability::Stable
    } else {
        OrbitStability::Unstable
    };
    // One period with its pieces for the measurement.
    let y0 = full(&u, bl);
    let last = map.run(y0, true)?;
    let t = last.end.t;
    let wf = 2.0 * PI / t;
    let (i0, ic, is, stop) = integrals(&last.pieces, &sys, 0.0, t, wf);
    let amp = (2.0 / t) * ic.hypot(is);
    let (bmax, bmin) = extremes(&last.pieces, &sys, None, 0.0, t).unwrap_or((0.0, 0.0));
    let (tmax, tmin) = extremes(&last.pieces, &sys, Some(1), 0.0, t).unwrap_or((0.0, 0.0));
    if amp <= 1e-9 * bl || 0.5 * (tmax - tmin) <= 1e-9 {
        return Err(no_conv(format!(
            "Newton's method converged to the equilibrium (sigma {:.1e}), not to an oscillation",
            amp / bl
        )));
    }
    Ok(PeriodicOrbit {
        state: y0,
        period: t,
        w: wf,
        sigma: amp / bl,
        beta0_deg: amp.to_degrees(),
        sigma_peak: 0.5 * (bmax - bmin) / bl,
        mean_deg: (i0 / t).to_degrees(),
        stop_fraction: stop / t,
        theta_amp_deg: (0.5 * (tmax - tmin)).to_degrees(),
        impacts: last.counts.0,
        touches: last.counts.1,
        releases: last.counts.2,
        multipliers,
        spectral_radius,
        stability,
        residual: norm,
        iterations,
        map_evaluations: map.evals,
    })
}

fn residual(u: &[f64; 4], end: &[f64; 5]) -> [f64; 4] {
    let p = section(end);
    std::array::from_fn(|i| p[i] - u[i])
}

/// `DP` by one-sided differences; a component on a stop (`|beta| = beta_l`, or `beta' = 0` there)
/// is perturbed inward.
fn jacobian(
    map: &mut ReturnMap,
    u: &[f64; 4],
    pu: &[f64; 5],
    bl: f64,
    fd: f64,
) -> Result<Matrix4<f64>> {
    let p0 = section(pu);
    let floor = [1.0, 1e-4, 1e-2 * bl, 1e-2 * bl];
    let mut m = Matrix4::zeros();
    for j in 0..4 {
        let mut h = fd * u[j].abs().max(floor[j]);
        let on_stop = u[2].abs() == bl;
        if on_stop && (j == 2 || j == 3) {
            // Inward: beta towards zero, beta' away from the stop.
            h = -h.copysign(u[2]);
        }
        let mut v = *u;
        v[j] += h;
        let pv = section(&map.run(full(&v, bl), false)?.end.y);
        for i in 0..4 {
            m[(i, j)] = (pv[i] - p0[i]) / h;
        }
    }
    Ok(m)
}

/// Eigenvalues of a 4x4 matrix, largest modulus first.
fn eigenvalues(m: Matrix4<f64>) -> Option<Vec<Multiplier>> {
    let schur = nalgebra::Schur::try_new(m, f64::EPSILON, 2000)?;
    let mut ev: Vec<Complex64> = schur.complex_eigenvalues().iter().copied().collect();
    ev.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    Some(
        ev.into_iter()
            .map(|z| Multiplier {
                re: z.re,
                im: z.im,
                abs: z.norm(),
            })
            .collect(),
    )
}

/// The periodic orbit near the end of a run: Newton from its last section crossing, with the
/// interval between its last two crossings as the period guess.
///
/// # Errors
///
/// A diverged run, a run that settles to the equilibrium, or fewer than two crossings in the run ([`Error::NoConvergence`]: nothing periodic to start from),
/// and those of [`find_orbit`].
pub fn orbit_from_run(
    cfg: &SimConfig,
    run: &Simulation,
    settings: &OrbitSettings,
) -> Result<PeriodicOrbit> {
    let c = &run.crossings;
    if run.result.outcome == Outcome::Diverged {
        return Err(Error::NoConvergence {
            solver: "periodic_orbit",
            detail: format!(
                "the run diverged at t = {:.4} s: no orbit near its end (start closer to the cycle)",
                run.result.t_final
            ),
        });
    }
    if run.result.outcome == Outcome::Equilibrium {
        return Err(Error::NoConvergence {
            solver: "periodic_orbit",
            detail: "the run settles to the equilibrium: no oscillation to follow".into(),
        });
    }
    if c.len() < 2 {
        return Err(Error::NoConvergence {
            solver: "periodic_orbit",
            detail:
                "the run crosses the section theta' = 0 fewer than twice: no orbit to start from"
                    .into(),
        });
    }
    let (a, b) = (c[c.len() - 2], c[c.len() - 1]);
    find_orbit(cfg, b.y, b.t - a.t, settings)
}

/// The periodic orbit near the start of a run (Newton from its first, then its second section
/// crossing, with `period` the guessed period): for a run started on a predicted cycle that does
/// not stay there (it decays or diverges), whether an exact orbit is nearby, and its stability.
///
/// # Errors
///
/// No crossing in the run, or no convergence from either crossing ([`Error::NoConvergence`], with
/// the reason of the last attempt); invalid `cfg` or settings as in [`find_orbit`].
pub fn orbit_near_start(
    cfg: &SimConfig,
    run: &Simulation,
    period: f64,
    settings: &OrbitSettings,
) -> Result<PeriodicOrbit> {
    let mut last = Error::NoConvergence {
        solver: "periodic_orbit",
        detail: "the run never crosses the section theta' = 0: no orbit to start from".into(),
    };
    for c in run.crossings.iter().take(2) {
        match find_orbit(cfg, c.y, period, settings) {
            Ok(o) => return Ok(o),
            Err(e @ Error::NoConvergence { .. }) => last = e,
            Err(e) => return Err(e),
        }
    }
    Err(last)
}

/// The saddle cycle between two runs started just below and just above a threshold (see the module
/// docs), given by their section crossings ([`Simulation::crossings`], or those of a
/// [`crate::simulate::Threshold`]): candidates are the section crossings of `above` while it is still within a few per cent
/// of `below` at the same crossing index (the first two always), taken in order of least
/// cycle-to-cycle change; the first of at most six candidates from which Newton converges to an
/// unstable orbit is returned.
///
/// # Errors
///
/// [`Error::NoConvergence`] when no candidate gives an unstable orbit (the reason of the last
/// attempt is given); invalid `cfg` or settings as in [`find_orbit`].
pub fn saddle_between(
    cfg: &SimConfig,
    below: &[SectionCrossing],
    above: &[SectionCrossing],
    settings: &OrbitSettings,
) -> Result<PeriodicOrbit> {
    cfg.validate()?;
    let bl = cfg.beta_limit_deg.to_radians();
    let (ca, cb) = (above, below);
    let n = ca.len().min(cb.len());
    let mut cand: Vec<(f64, usize)> = Vec::new();
    for k in 0..n {
        if k + 1 >= ca.len() {
            break;
        }
        let x = section(&ca[k].y);
        let period = ca[k + 1].t - ca[k].t;
        let w = 2.0 * PI / period;
        let sc = scales(&x, bl, w);
        let apart = scaled_norm(&residual(&x, &cb[k].y), &sc);
        // The first two crossings are always tried: a strongly unstable saddle parts the runs
        // within a cycle or two.
        if apart > 0.05 && k > 1 {
            break;
        }
        let change = scaled_norm(&residual(&x, &ca[k + 1].y), &sc);
        cand.push((change, k));
    }
    cand.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut last_err = Error::NoConvergence {
        solver: "saddle_between",
        detail: "the runs below and above the threshold part before a whole cycle".into(),
    };
    for &(_, k) in cand.iter().take(6) {
        let period = ca[k + 1].t - ca[k].t;
        match find_orbit(cfg, ca[k].y, period, settings) {
            Ok(o) if o.stability == OrbitStability::Unstable => return Ok(o),
            Ok(o) => {
                last_err = Error::NoConvergence {
                    solver: "saddle_between",
                    detail: format!(
                        "Newton from the threshold runs found a stable orbit (sigma {:.4}, w {:.4}), \
                         not the saddle",
                        o.sigma, o.w
                    ),
                };
            }
            Err(e @ Error::NoConvergence { .. }) => last_err = e,
            Err(e) => return Err(e),
        }
    }
    Err(last_err)
}
