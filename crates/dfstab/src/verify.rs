//! Predicted limit cycles checked against the simulation and the exact periodic orbits: the paper's
//! analog-computer checkpoints.
//!
//! [`verify`] checks a list of predicted cycles (stable: simulate from the linearised cycle of
//! [`crate::simulate::near_cycle_initial`] and compare `sigma`, `w`; unstable: bisect on the start
//! amplitude for the basin boundary ([`crate::simulate::bisect_threshold`]) and measure the saddle
//! cycle there; both: the exact periodic orbit with its Floquet multipliers, from [`crate::orbit`]);
//! [`verify_balance`] checks every harmonic-balance cycle at given gains, and
//! [`verify_boundaries`] points along every branch of the stability boundaries of
//! [`crate::balance::boundaries`]. This module sits above [`crate::simulate`] and [`crate::orbit`]:
//! neither imports it.
//!
//! # `dfstab verify` on the worked example
//!
//! `dfstab verify --a0 20 --wn 2 --xi 0.4 --a1 12,35 --beta-limit 90` (then 45), 300 s runs,
//! default [`VerifySettings`] (harmonic-balance predictions of [`verify_balance`]; errors are
//! `simulated / predicted - 1`). For the stable rows "simulated" is the settled run's fundamental;
//! for the unstable row it is the saddle cycle measured at the threshold (bisection on the start
//! amplitude on the linearised cycle, `threshold_err = threshold / sigma_pred - 1`, and the saddle
//! found exactly between the runs either side, [`crate::orbit`], the bisection continued in stages
//! towards 1e-8 while it is not). The last
//! columns are the exact periodic orbit of each row's motion and its largest Floquet multiplier
//! `rho` (stable when `rho < 1`):
//!
//! | `beta_l` | `a1` | DF branch | predicted | `sigma` pred | `w` pred | verdict | outcome | `sigma` sim | `w` sim | `sigma` err | `w` err | exact orbit `sigma`, `w` | `rho` |
//! |----|----|-----------------|----------|--------|--------|--------------------------|----------------------|--------|--------|----------|----------|-----------------|--------------------|
//! | 90 | 12 | one-sided-upper | stable   | 0.8045 | 1.1842 | `confirmed_not_periodic` | oscillation          | 0.8008 | 1.1839 | -0.46 %  | -0.02 %  | 0.8031, 1.1830 | 1.195 (flip, unstable) |
//! | 90 | 12 | dwell           | unstable | 2.0520 | 0.6369 | `threshold_found` (threshold 1.8517, -9.8 %) | oscillation/diverged | 1.1680 (saddle) | 0.9483 | -43.1 % | +48.9 % | 1.1680, 0.9483 | 1.584 (unstable) |
//! | 90 | 35 | touch           | stable   | 0.8918 | 2.0164 | `confirmed_not_periodic` | oscillation          | 0.9271 | 1.9303 | +4.0 %   | -4.3 %   | 0.8931, 2.0134 | 1.650 (unstable) |
//! | 45 | 35 | touch           | stable   | 1.0713 | 2.1566 | `confirmed`              | limit cycle          | 1.0674 | 2.1585 | -0.36 %  | +0.09 %  | 1.0674, 2.1585 | 0.773 (stable) |
//!
//! What the exact orbits add: at 90 deg the describing function finds the right orbits (within
//! 0.2 % at `a1 = 35`, 0.2 % at `a1 = 12`) but calls them stable, and both are unstable — the
//! symmetric `a1 = 35` cycle with two multipliers outside the unit circle (1.650, 1.199), the
//! one-sided `a1 = 12` cycle by a flip (multiplier -1.195, so its per-cycle bias alternates) —
//! which is why neither run settles. The unstable `a1 = 12` dwell cycle is off by much more: the
//! saddle that bounds the basin of the bounded motion has `sigma = 1.168` (a quarter of the
//! period on the stops), `w = 0.948`, against 2.052 and 0.637 predicted (the paper read 1.5 and
//! 0.8 off figure 10(b)).
//!
//! At `a1 = 12`, `beta_l = 45 deg` harmonic balance finds no cycle (and every start diverges).
//! Along the boundaries ([`verify_boundaries`], `dfstab verify --a0 20 --wn 2`, default
//! [`BoundaryVerifySettings`]) the 90-degree curve has two branches: on the unstable dwell/touch
//! branch 0 the bisection finds thresholds at `a1 = 20.6` (`sigma` 4.42 predicted, 6.89 found;
//! the saddle there is `sigma = 4.529`, `w = 0.266`, +2.5 % and -4.7 % off the prediction, with
//! `rho = 271`) and `a1 = 12.9` (2.77, 3.04; a threshold between two bounded motions, where Newton
//! from the threshold runs finds only the stable cycle `sigma = 0.760`), and none at `a1 = 10.9`
//! (touch, `sigma = 0.90`); the stable touch branch 1 is confirmed at `a1 = 31.0, 50.7, 69.5`
//! within 2.4 % in `sigma` and 2.8 % in `w` (the first not periodic; the exact orbits of the other
//! two are stable, `rho` 0.822 and 0.784). At 45 deg the single branch is confirmed at
//! `a1 = 24.9` (1.0 %, 1.2 %; not periodic, its exact orbit unstable with `rho = 1.093`) and
//! `a1 = 61.2` (0.9 %, 0.3 %; stable, `rho = 0.893`); its unstable dwell point at `a1 = 12.2`
//! shows no threshold in the bracket `(0.25, 2) sigma` with 200 s runs.
//!
//! # References
//!
//! H. C. Lester, NASA TN D-3035 (1965), the analog-computer section and figures 10-13.

// Exact comparisons with the stop angle are intended: resets put `beta` exactly on the stop.
#![allow(clippy::float_cmp)]

use crate::error::{require_positive, Error, Result};
use crate::orbit::{
    orbit_from_run, orbit_near_start, saddle_between, OrbitSettings, OrbitStability, PeriodicOrbit,
};
use crate::roots::Bisection;
use crate::simulate::*;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A limit cycle predicted by harmonic balance (eq. 28), to be checked by simulation with
/// [`verify`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PredictedCycle {
    /// Rate gain `a1`, s, of the loop the prediction belongs to.
    pub a1: f64,
    /// Predicted amplitude ratio `sigma = beta0 / beta_l`.
    pub sigma: f64,
    /// Predicted frequency, rad/s.
    pub w: f64,
    /// Whether harmonic balance classifies the cycle as stable.
    pub stable: bool,
}

/// How a predicted cycle agrees with the simulation ([`verify`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Agreement {
    /// Stable prediction: the run from the linearised cycle settles to a limit cycle with `sigma`
    /// and `w` within the tolerance.
    Confirmed,
    /// Stable prediction: the run settles to a sustained oscillation that is not periodic (e.g. the
    /// switching of `beta_l = 90 deg`) whose fundamental over the window is within the tolerance.
    ConfirmedNotPeriodic,
    /// Stable prediction: the run settles to an oscillation, but `sigma` or `w` is off by more than
    /// the tolerance.
    Mismatch,
    /// Stable prediction: the run goes to equilibrium or diverges.
    NotSustained,
    /// Unstable prediction: a threshold between two outcomes was found by bisection on the start
    /// amplitude (reported as `threshold_sigma`).
    ThresholdFound,
    /// Unstable prediction: the same outcome on both sides (no threshold in the bracket).
    NoThreshold,
}

/// Bisection runs allowed beyond `max_runs` when the saddle is to be found.
const SADDLE_RUNS: usize = 40;

/// Settings of [`verify`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VerifySettings {
    /// Relative tolerance on `sigma` and `w` for [`Agreement::Confirmed`] (default 0.1).
    pub rel_tol: f64,
    /// Bracket of the start amplitude for unstable cycles, as multiples of the predicted `sigma`
    /// (default `(0.25, 2.0)`).
    pub bracket: (f64, f64),
    /// Relative width at which the bisection stops (default 1e-3).
    pub bisection_tol: f64,
    /// Largest number of simulations per bisection (default 30).
    pub max_runs: usize,
    /// Whether to find the exact periodic orbit of each row ([`crate::orbit`]; default true).
    pub find_orbits: bool,
    /// Unstable predictions with `find_orbits`: the saddle is looked for between the runs on
    /// either side of the threshold once the bisection reaches `bisection_tol`; while it is not
    /// found, the bisection goes on in stages of 1e-3 down to this relative width (at most 40 more
    /// runs than `max_runs`), trying again after each (default 1e-8: along figures 12-13 no
    /// saddle missed at 1e-8 was found by going on to 1e-9).
    pub saddle_bisection_tol: f64,
    /// Settings of that search.
    pub orbit: OrbitSettings,
}

impl Default for VerifySettings {
    fn default() -> Self {
        Self {
            rel_tol: 0.1,
            bracket: (0.25, 2.0),
            bisection_tol: 1e-3,
            max_runs: 30,
            find_orbits: true,
            saddle_bisection_tol: 1e-8,
            orbit: OrbitSettings::default(),
        }
    }
}

/// One row of the predicted-versus-simulated table of [`verify`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerifyRow {
    /// The prediction.
    pub predicted: PredictedCycle,
    /// The verdict.
    pub verdict: Agreement,
    /// Stable predictions: the simulation started on the linearised cycle.
    pub simulated: Option<SimResult>,
    /// `sigma_simulated / sigma_predicted - 1`: for a stable prediction the settled run's
    /// fundamental, for an unstable one the saddle cycle measured at the threshold ([`Self::orbit`]).
    pub sigma_error: Option<f64>,
    /// `w_simulated / w_predicted - 1`, as [`Self::sigma_error`].
    pub w_error: Option<f64>,
    /// Unstable predictions: the start amplitude (as `sigma`) at which the outcome changes.
    pub threshold_sigma: Option<f64>,
    /// Unstable predictions: the outcomes below and above the threshold.
    pub threshold_outcomes: Option<(Outcome, Outcome)>,
    /// Describing-function branch of the prediction, when it came from [`verify_balance`].
    pub branch: Option<crate::labels::BranchLabel>,
    /// The exact periodic orbit of the simulated motion ([`crate::orbit`]), with its Floquet
    /// multipliers: for a stable prediction the orbit near the end of the run (Newton from its
    /// last section crossing; for a run that has not settled, the unstable orbit it passes
    /// near; for a run that decays or diverges, the orbit near its start, if any); for an
    /// unstable prediction the saddle cycle between the runs just below and just
    /// above the threshold ([`crate::orbit::saddle_between`]).
    pub orbit: Option<PeriodicOrbit>,
    /// Why [`Self::orbit`] is absent, when it was looked for.
    pub orbit_note: Option<String>,
    /// `orbit.sigma / sigma_predicted - 1`.
    pub orbit_sigma_error: Option<f64>,
    /// `orbit.w / w_predicted - 1`.
    pub orbit_w_error: Option<f64>,
    /// Whether the Floquet stability of [`Self::orbit`] agrees with the predicted stability
    /// (the harmonic-balance rule of figure 6 checked without the describing function).
    pub stability_agrees: Option<bool>,
}

/// Checks predicted limit cycles by simulation (the paper's analog-computer checkpoints).
///
/// For each prediction, the loop of `base` with `a1` replaced by the prediction's:
///
/// - **stable** cycles: start on the linearised cycle ([`near_cycle_initial`]), simulate for
///   `base.t_end`, and compare the measured `sigma` and `w` with the prediction;
/// - **unstable** cycles: bisect ([`bisect_threshold`]) on the amplitude of the linearised-cycle
///   start, `k sigma` for `k` in `settings.bracket`, for the size at which the outcome changes; an
///   unstable cycle separates two basins, so the threshold should lie near the predicted `sigma`.
///   With `settings.find_orbits` the saddle cycle between the runs on either side is found
///   ([`crate::orbit::saddle_between`]), the bisection going on towards `saddle_bisection_tol`
///   while it is not (closer to the threshold the runs follow the saddle for longer); its
///   `sigma`, `w` give the row's `sigma_error`, `w_error`.
///
/// With `settings.find_orbits` (the default) every row also gets the exact periodic orbit of its
/// motion ([`VerifyRow::orbit`], or the reason there is none in [`VerifyRow::orbit_note`]) and
/// whether its Floquet stability agrees with the prediction.
///
/// Predictions run in parallel on the rayon pool; rows come back in input order and do not depend
/// on the number of threads.
///
/// # Errors
///
/// An invalid `base` or prediction ([`Error::InvalidParameter`]), or a failed simulation.
pub fn verify(
    base: &SimConfig,
    cycles: &[PredictedCycle],
    settings: &VerifySettings,
) -> Result<Vec<VerifyRow>> {
    base.validate()?;
    require_positive("rel_tol", settings.rel_tol)?;
    let (k_lo, k_hi) = settings.bracket;
    if !(k_lo.is_finite() && k_hi.is_finite() && 0.0 < k_lo && k_lo < k_hi) {
        return Err(Error::invalid(
            "bracket",
            k_lo,
            format!("must satisfy 0 < lo < hi (hi = {k_hi})"),
        ));
    }
    cycles
        .par_iter()
        .map(|c| verify_one(base, c, settings))
        .collect()
}

fn verify_one(base: &SimConfig, c: &PredictedCycle, vs: &VerifySettings) -> Result<VerifyRow> {
    require_positive("sigma", c.sigma)?;
    require_positive("w", c.w)?;
    if !c.a1.is_finite() {
        return Err(Error::invalid("a1", c.a1, "must be a finite number"));
    }
    let mut cfg = base.clone();
    cfg.a1 = c.a1;
    cfg.disturbance = Disturbance::None;
    let mut row = VerifyRow {
        predicted: *c,
        verdict: Agreement::NoThreshold,
        simulated: None,
        sigma_error: None,
        w_error: None,
        threshold_sigma: None,
        threshold_outcomes: None,
        branch: None,
        orbit: None,
        orbit_note: None,
        orbit_sigma_error: None,
        orbit_w_error: None,
        stability_agrees: None,
    };
    if c.stable {
        cfg.initial = near_cycle_initial(&cfg, c.sigma, c.w)?;
        let run = simulate(&cfg)?;
        let r = run.result.clone();
        if vs.find_orbits {
            let found = if matches!(r.outcome, Outcome::LimitCycle | Outcome::Oscillation) {
                orbit_from_run(&cfg, &run, &vs.orbit)
            } else {
                // The run left the predicted cycle: is there an exact orbit near its start?
                orbit_near_start(&cfg, &run, 2.0 * PI / c.w, &vs.orbit)
            };
            record_orbit(&mut row, found);
        }
        row.verdict = match (r.outcome, r.sigma, r.w) {
            (o @ (Outcome::LimitCycle | Outcome::Oscillation), Some(s), Some(w)) => {
                let es = s / c.sigma - 1.0;
                let ew = w / c.w - 1.0;
                row.sigma_error = Some(es);
                row.w_error = Some(ew);
                if es.abs() > vs.rel_tol || ew.abs() > vs.rel_tol {
                    Agreement::Mismatch
                } else if o == Outcome::LimitCycle {
                    Agreement::Confirmed
                } else {
                    Agreement::ConfirmedNotPeriodic
                }
            }
            _ => Agreement::NotSustained,
        };
        row.simulated = Some(r);
    } else {
        let make = |k: f64| -> Result<SimConfig> {
            let mut x = cfg.clone();
            x.initial = near_cycle_initial(&cfg, k * c.sigma, c.w)?;
            Ok(x)
        };
        let mut eval = threshold_eval(make);
        match threshold_and_saddle(
            "bisect_threshold",
            &mut eval,
            vs,
            |b: &Bisection<Outcome, ThresholdRun>| {
                saddle_between(&cfg, &b.at_lower.1, &b.at_upper.1, &vs.orbit)
            },
        ) {
            Ok((b, saddle)) => {
                row.verdict = Agreement::ThresholdFound;
                row.threshold_sigma = Some(0.5 * (b.lower + b.upper) * c.sigma);
                row.threshold_outcomes = Some((b.below, b.above));
                if let Some(found) = saddle {
                    record_orbit(&mut row, found);
                    row.sigma_error = row.orbit_sigma_error;
                    row.w_error = row.orbit_w_error;
                }
            }
            Err(Error::NoConvergence { .. }) => row.verdict = Agreement::NoThreshold,
            Err(e) => return Err(e),
        }
    }
    Ok(row)
}

/// Puts a found orbit (or the reason there is none) into `row`.
fn record_orbit(row: &mut VerifyRow, found: Result<PeriodicOrbit>) {
    match found {
        Ok(o) => {
            let p = &row.predicted;
            row.orbit_sigma_error = Some(o.sigma / p.sigma - 1.0);
            row.orbit_w_error = Some(o.w / p.w - 1.0);
            row.stability_agrees = Some((o.stability == OrbitStability::Stable) == p.stable);
            row.orbit = Some(o);
        }
        Err(e) => row.orbit_note = Some(e.to_string()),
    }
}

/// A threshold's final bracket and, when it was looked for, the saddle search's result.
type ThresholdSaddle<O, P, S> = (Bisection<O, P>, Option<Result<S>>);

/// Each stage of the saddle search narrows the threshold's bracket by this factor.
const SADDLE_STAGE: f64 = 1e-3;

/// The threshold of an unstable prediction and, with `vs.find_orbits`, the saddle cycle there.
///
/// The bisection ([`Bisection`], bracket `vs.bracket`) goes to `vs.bisection_tol` within
/// `vs.max_runs` runs. With `vs.find_orbits` the saddle is then looked for between the runs on
/// either side (`saddle`); while it is not found, the bracket is narrowed by [`SADDLE_STAGE`]
/// (closer to the threshold the runs follow the saddle for longer, so the crossings near it are
/// better guesses) and the search tried again, down to `vs.saddle_bisection_tol` and at most
/// [`SADDLE_RUNS`] runs more. A saddle found early ends the bisection there; one never found ends
/// it on the same bracket as a bisection straight to `saddle_bisection_tol`.
///
/// # Errors
///
/// Those of [`Bisection`]: the same outcome at both ends is [`Error::NoConvergence`].
fn threshold_and_saddle<O, P, F, S>(
    solver: &'static str,
    eval: &mut F,
    vs: &VerifySettings,
    saddle: impl Fn(&Bisection<O, P>) -> Result<S>,
) -> Result<ThresholdSaddle<O, P, S>>
where
    O: PartialEq + std::fmt::Debug,
    F: FnMut(f64) -> Result<(O, P)>,
{
    let mut b = Bisection::start(solver, eval, vs.bracket.0, vs.bracket.1)?;
    b.refine(eval, vs.bisection_tol, vs.max_runs)?;
    if !vs.find_orbits {
        return Ok((b, None));
    }
    let finest = vs.bisection_tol.min(vs.saddle_bisection_tol);
    let budget = vs.max_runs + SADDLE_RUNS;
    let mut tol = vs.bisection_tol;
    loop {
        let found = saddle(&b);
        if found.is_ok() || b.is_within(finest) || b.runs >= budget {
            return Ok((b, Some(found)));
        }
        tol = (tol * SADDLE_STAGE).max(finest);
        b.refine(eval, tol, budget)?;
    }
}

/// [`verify`] along the harmonic-balance predictions of [`crate::balance`]: for each rate gain in
/// `a1s`, every limit cycle that [`crate::balance::limit_cycles`] finds for the engine describing
/// function ([`crate::describing::EngineDf`], default branch) in the default search box, with the loop,
/// vehicle and stop angle of `base`; cycles of indeterminate stability (folds) are skipped. Rows
/// in the order of `a1s`, then ascending `sigma`, each naming its describing-function branch.
///
/// # Errors
///
/// Those of [`verify`], of the describing-function table (`xi` must lie in (0, 1) for it) and of
/// the harmonic-balance search.
pub fn verify_balance(
    base: &SimConfig,
    a1s: &[f64],
    settings: &VerifySettings,
) -> Result<Vec<VerifyRow>> {
    use crate::balance::{limit_cycles, DfTable, LinearPart, SearchBox, Stability};
    use crate::describing::EngineDf;
    base.validate()?;
    let engine = EngineDf::new(base.xi, base.wn, base.beta_limit_deg)?;
    let table = DfTable::new(&engine, SearchBox::default())?;
    let plant = base.vehicle.plant()?;
    let mut predicted = Vec::new();
    let mut branches = Vec::new();
    for &a1 in a1s {
        if !a1.is_finite() {
            return Err(Error::invalid("a1", a1, "must be a finite number"));
        }
        let lp = LinearPart::paper(&plant, base.a0, a1);
        for c in limit_cycles(&table, &lp)?.cycles {
            let stable = match c.stability {
                Stability::Stable => true,
                Stability::Unstable => false,
                Stability::Indeterminate => continue,
            };
            predicted.push(PredictedCycle {
                a1,
                sigma: c.sigma,
                w: c.w,
                stable,
            });
            branches.push(c.branch);
        }
    }
    let mut rows = verify(base, &predicted, settings)?;
    for (row, b) in rows.iter_mut().zip(branches) {
        row.branch = Some(b);
    }
    Ok(rows)
}

/// Settings of [`verify_boundaries`]: which boundary points are checked and how long each run is.
///
/// The defaults keep the whole figure-12 set (`xi = 0.4`, five `a0`, four `wn`, 50 branches, 150
/// checked points at `beta_l = 90 deg`) to about 1.1 s on two cores: stable points get one
/// `stable_t_end = 300 s` run (as `dfstab verify --t-end`; at 150 s more of the touch-branch
/// cycles are still settling and are labelled [`Outcome::Oscillation`], 52 rather than 33 of 106
/// stable points, with the fundamental within a few per cent either way); unstable points bisect
/// with `threshold_t_end = 200 s` runs to a relative width of 1e-2, at most 12 runs (instead of
/// 1e-3 and 30 of [`VerifySettings::default`]). A shorter threshold run counts slowly diverging
/// starts as bounded, which moves thresholds (see "Thresholds depend on the run length" in the
/// module docs); lengthen both for a careful check of a single point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoundaryVerifySettings {
    /// Largest rate gain traced, s (as `dfstab boundaries --a1-max`).
    pub a1_max: f64,
    /// Points checked per branch at most, evenly spaced in arclength (default 3).
    pub points_per_branch: usize,
    /// Points with `sigma` below this are skipped (the `sigma -> 0` end on the linear boundary,
    /// where the cycle is tiny and its basin degenerate; default 0.05).
    pub sigma_min: f64,
    /// Simulated time of a stable-point run, s (default 300).
    pub stable_t_end: f64,
    /// Simulated time of each bisection run of an unstable point, s (default 200).
    pub threshold_t_end: f64,
    /// Tolerance, bracket and bisection limits (defaults: `rel_tol` 0.1, bracket `(0.25, 2)`,
    /// `bisection_tol` 1e-2, `max_runs` 12).
    pub verify: VerifySettings,
}

impl Default for BoundaryVerifySettings {
    fn default() -> Self {
        Self {
            a1_max: 80.0,
            points_per_branch: 3,
            sigma_min: 0.05,
            stable_t_end: 300.0,
            threshold_t_end: 200.0,
            verify: VerifySettings {
                bisection_tol: 1e-2,
                max_runs: 12,
                ..VerifySettings::default()
            },
        }
    }
}

/// One row of [`verify_boundaries`]: a boundary point with its `(a0, wn, branch)` context.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoundaryVerifyRow {
    /// Attitude gain of the curve.
    pub a0: f64,
    /// Engine natural frequency of the curve, rad/s.
    pub wn: f64,
    /// Index of the branch in [`crate::balance::BoundaryCurves::branches`].
    pub branch_index: usize,
    /// Index of the point along the branch.
    pub point_index: usize,
    /// Describing-function branch label of the point (`touch`, `dwell`, ...); `None` (written as
    /// an empty string) for a prediction given by hand.
    #[serde(serialize_with = "crate::labels::serialize_or_empty")]
    pub df_branch: Option<crate::labels::BranchLabel>,
    /// Unstable points: `threshold_sigma / sigma_predicted - 1` (the bisection's basin boundary
    /// against the predicted saddle amplitude).
    pub threshold_error: Option<f64>,
    /// The check itself (prediction, verdict, simulated result, relative differences).
    #[serde(flatten)]
    pub row: VerifyRow,
}

/// Picks up to `n` indices of `pts` (eligible ones only), evenly spaced in arclength in
/// `(sigma, ln w, a1 / 10)`, in order along the branch and without repeats.
fn pick_points(pts: &[crate::balance::CurvePoint], sigma_min: f64, n: usize) -> Vec<usize> {
    use crate::balance::Stability;
    let ok: Vec<usize> = (0..pts.len())
        .filter(|&i| {
            let p = &pts[i];
            p.sigma >= sigma_min
                && p.stability != Stability::Indeterminate
                && p.sigma.is_finite()
                && p.w > 0.0
        })
        .collect();
    if ok.is_empty() || n == 0 {
        return Vec::new();
    }
    let mut s = vec![0.0; ok.len()];
    for k in 1..ok.len() {
        let (p, q) = (&pts[ok[k - 1]], &pts[ok[k]]);
        let d = ((q.sigma - p.sigma).powi(2)
            + (q.w.ln() - p.w.ln()).powi(2)
            + ((q.a1 - p.a1) / 10.0).powi(2))
        .sqrt();
        s[k] = s[k - 1] + d;
    }
    let total = s[ok.len() - 1];
    let mut out: Vec<usize> = Vec::new();
    for j in 0..n {
        let target = total * (j as f64 + 0.5) / n as f64;
        let k = (0..ok.len())
            .min_by(|&a, &b| (s[a] - target).abs().total_cmp(&(s[b] - target).abs()))
            .unwrap_or(0);
        if !out.contains(&ok[k]) {
            out.push(ok[k]);
        }
    }
    out
}

/// [`verify`] along the nonlinear stability boundaries of [`crate::balance::boundaries`] (figures
/// 12-13): traces the boundary branches for `base.xi`, every `a0` in `a0s` and `wn` in `wns`
/// (engine describing function [`crate::describing::EngineDf`] at `base.beta_limit_deg`, default
/// search box, `settings.a1_max`), picks up to `settings.points_per_branch` points per branch
/// ([`BoundaryVerifySettings`]: evenly in arclength, skipping `sigma < sigma_min` and points of
/// indeterminate stability), and checks each with the loop and vehicle of `base` (its `a0`, `wn`,
/// `a1` and `t_end` replaced): stable points by a run from the linearised cycle, unstable ones by
/// bisection on the start amplitude.
///
/// All points run in parallel on the rayon pool; rows come back ordered by `wn`, then `a0` (the
/// order of [`crate::balance::boundaries`]), branch and point, independent of the thread count.
/// `progress(done, total)` is called once per checked point (from the worker threads).
///
/// # Errors
///
/// Those of [`verify`] and of [`crate::balance::boundaries`] (`xi` in (0, 1), positive `wn`, ...).
pub fn verify_boundaries(
    base: &SimConfig,
    a0s: &[f64],
    wns: &[f64],
    settings: &BoundaryVerifySettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<BoundaryVerifyRow>> {
    use crate::balance::{boundaries, ContinuationOptions, SearchBox};
    use crate::describing::EngineDf;
    check_boundary_settings(base, settings)?;
    let plant = base.vehicle.plant()?;
    let opts = ContinuationOptions {
        a1_max: settings.a1_max,
        ..ContinuationOptions::default()
    };
    let (xi, bl) = (base.xi, base.beta_limit_deg);
    let curves = boundaries(
        |wn| EngineDf::new(xi, wn, bl),
        &plant,
        xi,
        a0s,
        wns,
        SearchBox::default(),
        &opts,
        &|| {},
    )?;
    verify_boundary_curves(base, &curves, settings, progress)
}

fn check_boundary_settings(base: &SimConfig, settings: &BoundaryVerifySettings) -> Result<()> {
    base.validate()?;
    require_positive("stable_t_end", settings.stable_t_end)?;
    require_positive("threshold_t_end", settings.threshold_t_end)?;
    let vs = &settings.verify;
    require_positive("rel_tol", vs.rel_tol)?;
    let (k_lo, k_hi) = vs.bracket;
    if !(k_lo.is_finite() && k_hi.is_finite() && 0.0 < k_lo && k_lo < k_hi) {
        return Err(Error::invalid(
            "bracket",
            k_lo,
            format!("must satisfy 0 < lo < hi (hi = {k_hi})"),
        ));
    }
    Ok(())
}

/// [`verify_boundaries`] on boundary curves already traced (by [`crate::balance::boundaries`] for
/// `base.xi`, `base.beta_limit_deg` and `settings.a1_max`, in its order): the same points and
/// rows, without tracing the curves again (the report traces them once for figures 12-13 and
/// their checkpoints).
///
/// # Errors
///
/// Those of [`verify`].
pub fn verify_boundary_curves(
    base: &SimConfig,
    curves: &[crate::balance::BoundaryCurves],
    settings: &BoundaryVerifySettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<BoundaryVerifyRow>> {
    use crate::balance::Stability;
    check_boundary_settings(base, settings)?;
    let vs = &settings.verify;
    // (config, prediction, a0, wn, branch, point, df label)
    let mut jobs = Vec::new();
    for c in curves {
        for (bi, b) in c.branches.iter().enumerate() {
            for pi in pick_points(&b.points, settings.sigma_min, settings.points_per_branch) {
                let p = &b.points[pi];
                let stable = p.stability == Stability::Stable;
                let mut cfg = base.clone();
                cfg.a0 = c.a0;
                cfg.wn = c.wn;
                cfg.t_end = if stable {
                    settings.stable_t_end
                } else {
                    settings.threshold_t_end
                };
                let pred = PredictedCycle {
                    a1: p.a1,
                    sigma: p.sigma,
                    w: p.w,
                    stable,
                };
                jobs.push((cfg, pred, c.a0, c.wn, bi, pi, p.branch));
            }
        }
    }
    let done = std::sync::atomic::AtomicUsize::new(0);
    let total = jobs.len();
    jobs.par_iter()
        .map(|(cfg, pred, a0, wn, bi, pi, label)| {
            cfg.validate()?;
            let mut row = verify_one(cfg, pred, vs)?;
            row.branch = Some(*label);
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(k, total);
            Ok(BoundaryVerifyRow {
                a0: *a0,
                wn: *wn,
                branch_index: *bi,
                point_index: *pi,
                df_branch: Some(*label),
                threshold_error: row.threshold_sigma.map(|t| t / pred.sigma - 1.0),
                row,
            })
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Any loop

use crate::feedback::Loop;
use crate::time::orbit::{find_orbit as find_loop_orbit, LoopOrbit};
use crate::time::sim::{LoopCrossing, TimeSimResult, TimeSimSettings};
use crate::time::TimeLoop;

/// Settings of [`verify_loop`]: the run lengths, the simulation's tolerances and those of
/// [`verify`] (tolerance, bracket, bisection and saddle search).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LoopVerifySettings {
    /// Simulated time of the run of a stable prediction, s (default 300).
    pub t_end: f64,
    /// Simulated time of each bisection run of an unstable prediction, s (default 300).
    pub threshold_t_end: f64,
    /// The simulation's tolerances ([`TimeSimSettings::default`]).
    pub sim: TimeSimSettings,
    /// Tolerance, bracket, bisection limits and saddle search ([`VerifySettings::default`]).
    pub verify: VerifySettings,
}

impl Default for LoopVerifySettings {
    fn default() -> Self {
        Self {
            t_end: 300.0,
            threshold_t_end: 300.0,
            sim: TimeSimSettings::default(),
            verify: VerifySettings::default(),
        }
    }
}

/// One row of [`verify_loop`]: a harmonic-balance cycle of a general loop checked in the time
/// domain. Amplitudes are of the element's input `e`, in its units (`sigma * beta_l` for the
/// engine).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopVerifyRow {
    /// The gain of the loop.
    pub gain: f64,
    /// Predicted amplitude of `e`.
    pub predicted_amplitude: f64,
    /// Predicted amplitude ratio (amplitude over [`crate::nonlinearity::Nonlinearity::beta_limit_rad`]:
    /// the engine's `sigma`, the amplitude itself for other elements).
    pub predicted_sigma: f64,
    /// Predicted frequency, rad/s.
    pub predicted_w: f64,
    /// Whether harmonic balance calls the cycle stable.
    pub predicted_stable: bool,
    /// Describing-function branch of the prediction.
    pub branch: crate::labels::BranchLabel,
    /// The verdict (as [`verify`]'s).
    pub verdict: Agreement,
    /// Stable predictions: the run from the linearised cycle ([`Loop::cycle_start`]).
    pub simulated: Option<TimeSimResult>,
    /// `simulated / predicted - 1` of the amplitude: for a stable prediction the settled run's
    /// fundamental, for an unstable one the saddle cycle found at the threshold.
    pub amplitude_error: Option<f64>,
    /// `simulated / predicted - 1` of the frequency, as [`Self::amplitude_error`].
    pub w_error: Option<f64>,
    /// Unstable predictions: the start amplitude (of `e`) at which the outcome changes.
    pub threshold_amplitude: Option<f64>,
    /// `threshold_amplitude / predicted_amplitude - 1`.
    pub threshold_error: Option<f64>,
    /// Unstable predictions: the outcomes below and above the threshold.
    pub threshold_outcomes: Option<(Outcome, Outcome)>,
    /// Bisection runs made for the threshold.
    pub threshold_runs: Option<usize>,
    /// The exact periodic orbit ([`crate::time::orbit`]): near the end of the run of a stable
    /// prediction (near its start when the run decays or diverges), the saddle cycle between the
    /// runs just below and above the threshold of an unstable one ([`loop_saddle_between`]).
    pub orbit: Option<LoopOrbit>,
    /// Why [`Self::orbit`] is absent, when it was looked for.
    pub orbit_note: Option<String>,
    /// Whether the Floquet stability of [`Self::orbit`] agrees with the predicted stability.
    pub stability_agrees: Option<bool>,
}

/// A threshold of a general loop found by [`bisect_loop_threshold`]: the final bracket, its
/// outcomes, and (as [`Bisection::at_lower`], [`Bisection::at_upper`]) the section crossings of
/// the runs at its two ends.
pub type LoopThreshold = Bisection<Outcome, Vec<LoopCrossing>>;

/// Bisection on a factor `k` in `[lo, hi]` of the start `start(k)` of runs of `tl` (length
/// `t_end`) for the `k` at which the outcome changes: the general loop's
/// [`crate::simulate::bisect_threshold`]. Stops when `upper - lower <= rel_tol * upper` or after
/// `max_runs` runs (at least 2).
///
/// # Errors
///
/// A bad bracket or tolerance ([`Error::InvalidParameter`]); the same outcome at both ends
/// ([`Error::NoConvergence`]); a failed run.
#[allow(clippy::too_many_arguments)]
pub fn bisect_loop_threshold<F>(
    tl: &TimeLoop,
    start: F,
    lo: f64,
    hi: f64,
    rel_tol: f64,
    max_runs: usize,
    t_end: f64,
    sim: &TimeSimSettings,
) -> Result<LoopThreshold>
where
    F: Fn(f64) -> Result<Vec<f64>>,
{
    if !(rel_tol > 0.0 && rel_tol < 1.0) {
        return Err(Error::invalid("rel_tol", rel_tol, "must be in (0, 1)"));
    }
    let mut eval = loop_threshold_eval(tl, start, t_end, sim);
    let mut b = Bisection::start("bisect_loop_threshold", &mut eval, lo, hi)?;
    b.refine(&mut eval, rel_tol, max_runs)?;
    Ok(b)
}

/// The evaluation of a general loop's threshold bisection: the run of `tl` from `start(k)`, its
/// outcome and section crossings.
fn loop_threshold_eval<'a, F>(
    tl: &'a TimeLoop,
    start: F,
    t_end: f64,
    sim: &'a TimeSimSettings,
) -> impl FnMut(f64) -> Result<(Outcome, Vec<LoopCrossing>)> + 'a
where
    F: Fn(f64) -> Result<Vec<f64>> + 'a,
{
    move |k| {
        let s = crate::time::sim::simulate(tl, &start(k)?, t_end, sim)?;
        Ok((s.result.outcome, s.crossings))
    }
}

/// Largest `|a_i - b_i| / s_i`, with `s_i` the larger magnitude of the two (floored at 1e-9 of
/// the largest entry, so a component at zero does not dominate).
fn scaled_apart(a: &[f64], b: &[f64]) -> f64 {
    let big = a
        .iter()
        .chain(b)
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(1e-300);
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / x.abs().max(y.abs()).max(1e-9 * big))
        .fold(0.0, f64::max)
}

/// The saddle cycle of a general loop between two runs started just below and just above a
/// threshold, from their section crossings (those of a [`LoopThreshold`]): as
/// [`crate::orbit::saddle_between`], the crossings of `above` while it is within 5 % (scaled) of
/// `below` at the same index (the first two always) are candidates, in order of least
/// cycle-to-cycle change; the first of at most six from which Newton
/// ([`crate::time::orbit::find_orbit`], the period guessed from the next crossing) converges to an
/// unstable orbit is returned.
///
/// # Errors
///
/// [`Error::NoConvergence`] when no candidate gives an unstable orbit (with the reason of the last
/// attempt); bad settings as in [`crate::time::orbit::find_orbit`].
pub fn loop_saddle_between(
    tl: &TimeLoop,
    below: &[LoopCrossing],
    above: &[LoopCrossing],
    settings: &OrbitSettings,
) -> Result<LoopOrbit> {
    let n = above.len().min(below.len());
    let mut cand: Vec<(f64, usize)> = Vec::new();
    for k in 0..n {
        if k + 1 >= above.len() {
            break;
        }
        let apart = scaled_apart(&above[k].state, &below[k].state);
        if apart > 0.05 && k > 1 {
            break;
        }
        cand.push((scaled_apart(&above[k].state, &above[k + 1].state), k));
    }
    cand.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut last = Error::NoConvergence {
        solver: "loop_saddle_between",
        detail: "the runs below and above the threshold part before a whole cycle".into(),
    };
    for &(_, k) in cand.iter().take(6) {
        let period = above[k + 1].t - above[k].t;
        match find_loop_orbit(tl, &above[k].state, period, settings) {
            Ok(o) if o.stability == OrbitStability::Unstable => return Ok(o),
            Ok(o) => {
                last = Error::NoConvergence {
                    solver: "loop_saddle_between",
                    detail: format!(
                        "Newton from the threshold runs found a stable orbit (amplitude {:.4}, \
                         w {:.4}), not the saddle",
                        o.amplitude, o.w
                    ),
                };
            }
            Err(e @ (Error::NoConvergence { .. } | Error::Numerical { .. })) => last = e,
            Err(e) => return Err(e),
        }
    }
    Err(last)
}

/// Every harmonic-balance cycle of a general loop at each gain of `gains`, checked in the time
/// domain as [`verify`] does for the paper's loop:
///
/// - a **stable** prediction is run from its linearised cycle ([`Loop::cycle_start`]) for
///   `settings.t_end` s and the settled fundamental amplitude and frequency of `e` are compared
///   with it ([`Agreement::Confirmed`] within `rel_tol`, [`Agreement::ConfirmedNotPeriodic`] for a
///   sustained oscillation that is not periodic, [`Agreement::Mismatch`],
///   [`Agreement::NotSustained`]); its exact orbit is found from the end of the run (from its first
///   crossings when the run decays or diverges);
/// - an **unstable** prediction (a basin threshold) is bisected on the start amplitude on the
///   linearised cycle (its linear states scaled by `k`, the element's states those at `k` times the
///   amplitude) for `k` in `bracket`, with runs of
///   `threshold_t_end` s ([`bisect_loop_threshold`]); with `find_orbits` the saddle cycle is found
///   exactly between the runs either side ([`loop_saddle_between`]; the bisection goes on towards
///   `saddle_bisection_tol` while it is not), whose amplitude and frequency give the row's errors.
///
/// Cycles of indeterminate stability (folds) are skipped. Rows in the order of `gains`, then of
/// [`crate::balance::limit_cycles`] (ascending amplitude); predictions run in parallel on the
/// rayon pool, and the rows do not depend on the thread count.
///
/// # Errors
///
/// Bad settings ([`Error::InvalidParameter`]), the errors of the harmonic-balance search, of
/// [`Loop::time_loop`] and [`Loop::cycle_start`], and a failed simulation.
pub fn verify_loop(
    l: &Loop,
    gains: &[f64],
    settings: &LoopVerifySettings,
) -> Result<Vec<LoopVerifyRow>> {
    use crate::balance::{DfTable, Stability};
    use crate::nonlinearity::Nonlinearity;
    let vs = &settings.verify;
    require_positive("t_end", settings.t_end)?;
    require_positive("threshold_t_end", settings.threshold_t_end)?;
    require_positive("rel_tol", vs.rel_tol)?;
    settings.sim.validate()?;
    let (k_lo, k_hi) = vs.bracket;
    if !(k_lo.is_finite() && k_hi.is_finite() && 0.0 < k_lo && k_lo < k_hi) {
        return Err(Error::invalid(
            "bracket",
            k_lo,
            format!("must satisfy 0 < lo < hi (hi = {k_hi})"),
        ));
    }
    let df = l.describing(false)?;
    let scale = df.beta_limit_rad();
    let table = DfTable::new(&df, l.search_box())?;
    let mut jobs = Vec::new();
    for &k in gains {
        if !k.is_finite() {
            return Err(Error::invalid(&l.gain.name, k, "must be a finite number"));
        }
        let lk = l.with_gain(k);
        for c in lk.case_in(&table)?.limit_cycles.cycles {
            let stable = match c.stability {
                Stability::Stable => true,
                Stability::Unstable => false,
                Stability::Indeterminate => continue,
            };
            jobs.push((k, c.sigma, c.w, stable, c.branch));
        }
    }
    jobs.par_iter()
        .map(|(k, sigma, w, stable, branch)| {
            verify_loop_one(
                &l.with_gain(*k),
                (*sigma, *w, *stable),
                branch,
                scale,
                settings,
            )
        })
        .collect()
}

fn verify_loop_one(
    l: &Loop,
    (sigma, w, stable): (f64, f64, bool),
    branch: &crate::labels::BranchLabel,
    scale: f64,
    settings: &LoopVerifySettings,
) -> Result<LoopVerifyRow> {
    let vs = &settings.verify;
    let tl = l.time_loop()?;
    let pred_a = sigma * scale;
    let mut row = LoopVerifyRow {
        gain: l.gain.value,
        predicted_amplitude: pred_a,
        predicted_sigma: sigma,
        predicted_w: w,
        predicted_stable: stable,
        branch: *branch,
        verdict: Agreement::NoThreshold,
        simulated: None,
        amplitude_error: None,
        w_error: None,
        threshold_amplitude: None,
        threshold_error: None,
        threshold_outcomes: None,
        threshold_runs: None,
        orbit: None,
        orbit_note: None,
        stability_agrees: None,
    };
    let record = |row: &mut LoopVerifyRow, found: Result<LoopOrbit>| match found {
        Ok(o) => {
            row.stability_agrees = Some((o.stability == OrbitStability::Stable) == stable);
            row.orbit = Some(o);
        }
        Err(e) => row.orbit_note = Some(e.to_string()),
    };
    if stable {
        let init = l.cycle_start(sigma, w)?;
        let run = crate::time::sim::simulate(&tl, &init, settings.t_end, &settings.sim)?;
        let r = run.result.clone();
        if vs.find_orbits {
            let found = if matches!(r.outcome, Outcome::LimitCycle | Outcome::Oscillation) {
                crate::time::orbit::orbit_from_run(&tl, &run, &vs.orbit)
            } else {
                near_start(&tl, &run.crossings, 2.0 * PI / w, &vs.orbit)
            };
            record(&mut row, found);
        }
        row.verdict = match (r.outcome, r.amplitude, r.w) {
            (o @ (Outcome::LimitCycle | Outcome::Oscillation), Some(a), Some(sw)) => {
                let ea = a / pred_a - 1.0;
                let ew = sw / w - 1.0;
                row.amplitude_error = Some(ea);
                row.w_error = Some(ew);
                if ea.abs() > vs.rel_tol || ew.abs() > vs.rel_tol {
                    Agreement::Mismatch
                } else if o == Outcome::LimitCycle {
                    Agreement::Confirmed
                } else {
                    Agreement::ConfirmedNotPeriodic
                }
            }
            _ => Agreement::NotSustained,
        };
        row.simulated = Some(r);
    } else {
        let base = l.cycle_start(sigma, w)?;
        let start = |k: f64| threshold_start(l, &base, tl.order(), sigma, w, k);
        let mut eval = loop_threshold_eval(&tl, start, settings.threshold_t_end, &settings.sim);
        match threshold_and_saddle(
            "bisect_loop_threshold",
            &mut eval,
            vs,
            |b: &Bisection<Outcome, Vec<LoopCrossing>>| {
                loop_saddle_between(&tl, &b.at_lower, &b.at_upper, &vs.orbit)
            },
        ) {
            Ok((t, saddle)) => {
                row.verdict = Agreement::ThresholdFound;
                let ta = 0.5 * (t.lower + t.upper) * pred_a;
                row.threshold_amplitude = Some(ta);
                row.threshold_error = Some(ta / pred_a - 1.0);
                row.threshold_outcomes = Some((t.below, t.above));
                row.threshold_runs = Some(t.runs);
                if let Some(found) = saddle {
                    record(&mut row, found);
                    if let Some(o) = &row.orbit {
                        row.amplitude_error = Some(o.amplitude / pred_a - 1.0);
                        row.w_error = Some(o.w / w - 1.0);
                    }
                }
            }
            Err(Error::NoConvergence { .. }) => row.verdict = Agreement::NoThreshold,
            Err(e) => return Err(e),
        }
    }
    Ok(row)
}

/// The start `k` of the threshold bisection of a prediction `(sigma, w)`: the linearised cycle
/// ([`Loop::cycle_start`], `base`) with its `order` linear states scaled by `k` (so `e` starts on
/// `k` times the predicted sine), and the element's states of the linearised cycle at `k sigma`
/// (the engine's linear response put on the stop when it lies beyond it, as
/// [`crate::simulate::near_cycle_initial`] does for the paper's loop); the element's states of
/// `base` where the element has no describing function at `k sigma`.
fn threshold_start(
    l: &Loop,
    base: &[f64],
    order: usize,
    sigma: f64,
    w: f64,
    k: f64,
) -> Result<Vec<f64>> {
    let mut x = match l.cycle_start(k * sigma, w) {
        Ok(x) => x,
        Err(Error::Numerical { .. }) => base.to_vec(),
        Err(e) => return Err(e),
    };
    for (xi, bi) in x.iter_mut().zip(base).take(order) {
        *xi = k * bi;
    }
    Ok(x)
}

/// The exact orbit near the start of a run that left its predicted cycle: Newton from its first
/// two section crossings.
fn near_start(
    tl: &TimeLoop,
    crossings: &[LoopCrossing],
    period: f64,
    settings: &OrbitSettings,
) -> Result<LoopOrbit> {
    let mut last = Error::NoConvergence {
        solver: "loop periodic orbit",
        detail: "the run never crosses the section e' = 0: no orbit to start from".into(),
    };
    for c in crossings.iter().take(2) {
        match find_loop_orbit(tl, &c.state, period, settings) {
            Ok(o) => return Ok(o),
            Err(e @ (Error::NoConvergence { .. } | Error::Numerical { .. })) => last = e,
            Err(e) => return Err(e),
        }
    }
    Err(last)
}
