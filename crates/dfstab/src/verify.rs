//! Predicted limit cycles checked in the time domain, for any loop: the paper's analog-computer
//! checkpoints, with the exact periodic orbits.
//!
//! [`verify_predictions`] checks a list of predicted cycles ([`Prediction`]) of a loop:
//!
//! - a **stable** prediction is run from its linearised cycle ([`Loop::cycle_start`]) for
//!   `t_end` s and the settled fundamental amplitude and frequency of `e` are compared with it
//!   ([`Agreement::Confirmed`] within `rel_tol`, [`Agreement::ConfirmedNotPeriodic`] for a
//!   sustained oscillation that is not periodic, [`Agreement::Mismatch`],
//!   [`Agreement::NotSustained`]); its exact orbit is found from the end of the run (from its
//!   first crossings when the run decays or diverges);
//! - an **unstable** prediction (a basin threshold) is bisected on the start amplitude on the
//!   linearised cycle (its linear states scaled by `k`, the element's states those at `k` times
//!   the amplitude) for `k` in `bracket`, with runs of `threshold_t_end` s
//!   ([`crate::time::threshold`]); with `find_orbits` the saddle cycle is found exactly between
//!   the runs either side, the bisection going on towards `saddle_bisection_tol` while it is not;
//!   its amplitude and frequency give the row's errors.
//!
//! [`verify_loop`] checks every harmonic-balance cycle at given gains, [`verify_branches`] points
//! along boundary branches in the gain ([`Loop::boundaries`], or the paper's figures 12-13,
//! [`crate::balance::boundaries`]), and [`verify_boundaries`] traces the loop's branches first.
//! Every row has the exact periodic orbit of its motion ([`crate::time::orbit`], exact monodromy)
//! with its Floquet multipliers, or the reason there is none. Engine loops add `sigma`
//! (amplitude over `beta_l`) to every row, and the simulated results and orbits carry the
//! engine's and the vehicle's fields ([`crate::time::measure`]).
//!
//! # On the worked example
//!
//! `dfstab verify --a0 20 --wn 2 --xi 0.4 --a1 12,35 --beta-limit 90` (then 45), 300 s runs,
//! default [`LoopVerifySettings`] (errors are `simulated / predicted - 1`; for the unstable row
//! "simulated" is the saddle cycle found at the threshold of the start amplitude on the
//! linearised cycle, `threshold_err = threshold / predicted - 1`). The last columns are the exact
//! periodic orbit of each row's motion and its largest Floquet multiplier `rho` (stable when
//! `rho < 1`):
//!
//! | `beta_l` | `a1` | DF branch | predicted | `sigma` pred | `w` pred | verdict | outcome | `sigma` sim | `w` sim | exact orbit `sigma`, `w` | `rho` |
//! |----|----|-----------------|----------|--------|--------|--------------------------|----------------------|--------|--------|-----------------|--------------------|
//! | 90 | 12 | one-sided-upper | stable   | 0.8045 | 1.1842 | `confirmed_not_periodic` | oscillation          | 0.80   | 1.18   | 0.8031, 1.1830 | 1.195 (flip, unstable) |
//! | 90 | 12 | dwell           | unstable | 2.0520 | 0.6369 | `threshold_found` (threshold 1.8517, -9.8 %) | oscillation/diverged | 1.1680 (saddle) | 0.9483 | 1.1680, 0.9483 | 1.584 (unstable) |
//! | 90 | 35 | touch           | stable   | 0.8918 | 2.0164 | `confirmed_not_periodic` | oscillation          | 0.93   | 1.93   | 0.8931, 2.0134 | 1.650 (unstable) |
//! | 45 | 35 | touch           | stable   | 1.0713 | 2.1566 | `confirmed`              | limit cycle          | 1.0674 | 2.1585 | 1.0674, 2.1585 | 0.773 (stable) |
//!
//! What the exact orbits add: at 90 deg the describing function finds the right orbits (within
//! 0.2 %) but calls them stable, and both are unstable — the symmetric `a1 = 35` cycle with two
//! multipliers outside the unit circle (1.650, 1.199), the one-sided `a1 = 12` cycle by a flip
//! (multiplier -1.195, so its per-cycle bias alternates) — which is why neither run settles. The
//! unstable `a1 = 12` dwell cycle is off by much more: the saddle that bounds the basin of the
//! bounded motion has `sigma = 1.168` (a quarter of the period on the stops), `w = 0.948`, against
//! 2.052 and 0.637 predicted (the paper read 1.5 and 0.8 off figure 10(b)). The non-periodic
//! rows' simulated fundamentals are averages over a switching motion: they depend on where the
//! window's section crossings fall (the section is `e' = 0`, a maximum of `beta_c`), to a few
//! per cent.
//!
//! # References
//!
//! H. C. Lester, NASA TN D-3035 (1965), the analog-computer section and figures 10-13.

use std::f64::consts::PI;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::balance::{CurvePoint, Stability};
use crate::error::{require_positive, Error, Result};
use crate::feedback::Loop;
use crate::labels::BranchLabel;
use crate::time::measure::Outcome;
use crate::time::orbit::{find_orbit, orbit_from_run, LoopOrbit, OrbitSettings, OrbitStability};
use crate::time::sim::{simulate, LoopCrossing, TimeSimResult, TimeSimSettings};
use crate::time::threshold::{
    saddle_between, threshold_and_saddle, threshold_eval, Excitation, SaddleSearch,
};
use crate::time::TimeLoop;

mod chain;

/// A limit cycle predicted by harmonic balance (eq. 28), to be checked in the time domain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Prediction {
    /// The loop's gain (`a1` for vehicle loops).
    pub gain: f64,
    /// Predicted amplitude ratio: the amplitude of `e` over the describing function's scale
    /// ([`crate::nonlinearity::Nonlinearity::beta_limit_rad`]: the engine's `sigma = beta0 / beta_l`, the amplitude
    /// itself for other elements).
    pub sigma: f64,
    /// Predicted frequency, rad/s.
    pub w: f64,
    /// Whether harmonic balance classifies the cycle as stable.
    pub stable: bool,
    /// Describing-function branch of the prediction (`None` for one given by hand).
    pub branch: Option<BranchLabel>,
}

/// How a predicted cycle agrees with the time domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Agreement {
    /// Stable prediction: the run from the linearised cycle settles to a limit cycle with the
    /// amplitude and `w` within the tolerance.
    Confirmed,
    /// Stable prediction: the run settles to a sustained oscillation that is not periodic (e.g. the
    /// switching of `beta_l = 90 deg`) whose fundamental over the window is within the tolerance.
    ConfirmedNotPeriodic,
    /// Stable prediction: the run settles to an oscillation, but the amplitude or `w` is off by
    /// more than the tolerance.
    Mismatch,
    /// Stable prediction: the run goes to equilibrium or diverges.
    NotSustained,
    /// Unstable prediction: a threshold between two outcomes was found by bisection on the start
    /// amplitude.
    ThresholdFound,
    /// Unstable prediction: the same outcome on both sides (no threshold in the bracket), or a
    /// change of outcome that is not a basin boundary but has an exact unstable orbit (see
    /// [`Agreement::NoExactOrbit`]).
    NoThreshold,
    /// Unstable prediction with no exact counterpart: the outcome of the start family changes
    /// only at the edge of the element's dead band (below it the element's output vanishes from
    /// the start and the loop rests; not a basin boundary), and Newton from the prediction and
    /// neighbouring starts finds no unstable periodic orbit. The row's `orbit_note` says why.
    NoExactOrbit,
}

/// Tolerances, bracket and limits of the checks of [`verify_predictions`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VerifySettings {
    /// Relative tolerance on the amplitude and `w` for [`Agreement::Confirmed`] (default 0.1).
    pub rel_tol: f64,
    /// Bracket of the start amplitude for unstable cycles, as multiples of the predicted one
    /// (default `(0.25, 2.0)`).
    pub bracket: (f64, f64),
    /// Relative width at which the bisection stops (default 1e-3).
    pub bisection_tol: f64,
    /// Largest number of simulations per bisection (default 30).
    pub max_runs: usize,
    /// Whether to find the exact periodic orbit of each row ([`crate::time::orbit`]; default
    /// true).
    pub find_orbits: bool,
    /// Unstable predictions with `find_orbits`: the saddle is looked for between the runs on
    /// either side of the threshold once the bisection reaches `bisection_tol`; while it is not
    /// found, the bisection goes on in stages of 1e-3 down to this relative width (at most 40 more
    /// runs than `max_runs`), trying again after each (default 1e-8: along figures 12-13 no
    /// saddle missed at 1e-8 was found by going on to 1e-9).
    pub saddle_bisection_tol: f64,
    /// Settings of the orbit search.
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

/// Settings of [`verify_predictions`]: the run lengths, the simulation's tolerances and those of
/// the checks.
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

impl LoopVerifySettings {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<()> {
        require_positive("t_end", self.t_end)?;
        require_positive("threshold_t_end", self.threshold_t_end)?;
        self.sim.validate()?;
        let vs = &self.verify;
        require_positive("rel_tol", vs.rel_tol)?;
        let (k_lo, k_hi) = vs.bracket;
        if !(k_lo.is_finite() && k_hi.is_finite() && 0.0 < k_lo && k_lo < k_hi) {
            return Err(Error::invalid(
                "bracket",
                k_lo,
                format!("must satisfy 0 < lo < hi (hi = {k_hi})"),
            ));
        }
        if !(vs.bisection_tol > 0.0 && vs.bisection_tol < 1.0) {
            return Err(Error::invalid(
                "bisection_tol",
                vs.bisection_tol,
                "must be in (0, 1)",
            ));
        }
        Ok(())
    }
}

/// The engine's fields of a [`VerifyRow`] (engine loops): the amplitudes as `sigma`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EngineVerify {
    /// Predicted `sigma = beta0 / beta_l`.
    pub predicted_sigma: f64,
    /// Unstable predictions: the threshold of the start amplitude, as `sigma`.
    pub threshold_sigma: Option<f64>,
}

/// One row of [`verify_predictions`]: a predicted cycle checked in the time domain. Amplitudes
/// are of the element's input `e`, in its units; engine loops add [`EngineVerify`]'s fields.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerifyRow {
    /// The gain of the loop.
    pub gain: f64,
    /// Predicted amplitude of `e`.
    pub predicted_amplitude: f64,
    /// Predicted frequency, rad/s.
    pub predicted_w: f64,
    /// Whether harmonic balance calls the cycle stable.
    pub predicted_stable: bool,
    /// Describing-function branch of the prediction (`None`, written as an empty string, for one
    /// given by hand).
    #[serde(serialize_with = "crate::labels::serialize_or_empty")]
    pub branch: Option<BranchLabel>,
    /// The verdict.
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
    /// prediction (near its start when the run decays or diverges; for a run that has not
    /// settled, the unstable orbit it passes near), the saddle cycle between the runs just below
    /// and above the threshold of an unstable one ([`saddle_between`]).
    pub orbit: Option<LoopOrbit>,
    /// Why [`Self::orbit`] is absent, when it was looked for.
    pub orbit_note: Option<String>,
    /// `orbit.amplitude / predicted_amplitude - 1`.
    pub orbit_amplitude_error: Option<f64>,
    /// `orbit.w / predicted_w - 1`.
    pub orbit_w_error: Option<f64>,
    /// Whether the Floquet stability of [`Self::orbit`] agrees with the predicted stability (the
    /// harmonic-balance rule of figure 6 checked without the describing function).
    pub stability_agrees: Option<bool>,
    /// The engine's fields (engine loops).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub engine: Option<EngineVerify>,
}

impl VerifyRow {
    /// The predicted amplitude ratio: `sigma` for the engine, the amplitude for other elements
    /// (what [`Loop::cycle_start`] takes).
    pub fn predicted_ratio(&self) -> f64 {
        self.engine
            .map_or(self.predicted_amplitude, |e| e.predicted_sigma)
    }

    /// The threshold of the start amplitude as `sigma` (engine loops with a threshold).
    pub fn threshold_sigma(&self) -> Option<f64> {
        self.engine.and_then(|e| e.threshold_sigma)
    }
}

/// Every prediction checked in the time domain (see the module docs), on the loop `l` at each
/// prediction's gain. Predictions run in parallel on the rayon pool; rows come back in input
/// order and do not depend on the number of threads.
///
/// ```
/// use dfstab::feedback::Loop;
/// use dfstab::vehicle::Vehicle;
/// use dfstab::verify::{verify_predictions, Agreement, LoopVerifySettings, Prediction};
/// // The worked example with a 45-degree stop: harmonic balance predicts a stable cycle at
/// // sigma 1.0713, w 2.1566; the simulation settles on it within 0.4 %.
/// let l = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 45.0)?;
/// let p = Prediction { gain: 35.0, sigma: 1.0713, w: 2.1566, stable: true, branch: None };
/// let mut s = LoopVerifySettings::default();
/// s.verify.find_orbits = false;
/// let rows = verify_predictions(&l, &[p], &s)?;
/// assert_eq!(rows[0].verdict, Agreement::Confirmed);
/// assert!(rows[0].amplitude_error.unwrap().abs() < 0.01);
/// # Ok::<(), dfstab::Error>(())
/// ```
///
/// # Errors
///
/// Bad settings or predictions ([`Error::InvalidParameter`]), the errors of [`Loop::time_loop`]
/// and [`Loop::cycle_start`], and a failed simulation.
pub fn verify_predictions(
    l: &Loop,
    predictions: &[Prediction],
    settings: &LoopVerifySettings,
) -> Result<Vec<VerifyRow>> {
    settings.validate()?;
    l.require_default_history("verify")?;
    for p in predictions {
        check_prediction(l, p)?;
    }
    let scale = chain::scale(l)?;
    predictions
        .par_iter()
        .map(|p| verify_one(&l.with_gain(p.gain), p, scale, settings))
        .collect()
}

fn check_prediction(l: &Loop, p: &Prediction) -> Result<()> {
    if !p.gain.is_finite() {
        return Err(Error::invalid(
            &l.gain.name,
            p.gain,
            "must be a finite number",
        ));
    }
    require_positive("sigma", p.sigma)?;
    require_positive("w", p.w)?;
    Ok(())
}

/// Every harmonic-balance cycle of the loop at each gain of `gains` (cycles of indeterminate
/// stability, folds, skipped), checked by [`verify_predictions`]. Rows in the order of `gains`,
/// then of [`crate::balance::limit_cycles`] (ascending amplitude).
///
/// # Errors
///
/// Those of [`verify_predictions`] and of the harmonic-balance search.
pub fn verify_loop(
    l: &Loop,
    gains: &[f64],
    settings: &LoopVerifySettings,
) -> Result<Vec<VerifyRow>> {
    use crate::balance::DfTable;
    settings.validate()?;
    l.require_default_history("verify")?;
    if let Some(p) = chain::predictions(l, gains)? {
        return verify_predictions(l, &p, settings);
    }
    let df = l.describing(false)?;
    let table = DfTable::new(&df, l.search_box())?;
    let mut predictions = Vec::new();
    for &k in gains {
        if !k.is_finite() {
            return Err(Error::invalid(&l.gain.name, k, "must be a finite number"));
        }
        for c in l.with_gain(k).case_in(&table)?.limit_cycles.cycles {
            let stable = match c.stability {
                Stability::Stable => true,
                Stability::Unstable => false,
                Stability::Indeterminate => continue,
            };
            predictions.push(Prediction {
                gain: k,
                sigma: c.sigma,
                w: c.w,
                stable,
                branch: Some(c.branch),
            });
        }
    }
    verify_predictions(l, &predictions, settings)
}

fn verify_one(
    l: &Loop,
    p: &Prediction,
    scale: f64,
    settings: &LoopVerifySettings,
) -> Result<VerifyRow> {
    let vs = &settings.verify;
    // With a delay: the runs take it, and so do the exact orbits (the history in their state).
    let tl = l.simulation_loop()?;
    let (sigma, w) = (p.sigma, p.w);
    let pred_a = sigma * scale;
    let bl = tl.beta_limit();
    let mut row = VerifyRow {
        gain: l.gain.value,
        predicted_amplitude: pred_a,
        predicted_w: w,
        predicted_stable: p.stable,
        branch: p.branch,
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
        orbit_amplitude_error: None,
        orbit_w_error: None,
        stability_agrees: None,
        engine: bl.map(|_| EngineVerify {
            predicted_sigma: sigma,
            threshold_sigma: None,
        }),
    };
    let record = |row: &mut VerifyRow, found: Result<LoopOrbit>| match found {
        Ok(o) => {
            row.stability_agrees = Some((o.stability == OrbitStability::Stable) == p.stable);
            row.orbit_amplitude_error = Some(o.amplitude / pred_a - 1.0);
            row.orbit_w_error = Some(o.w / w - 1.0);
            row.orbit = Some(o);
        }
        Err(e) => row.orbit_note = Some(e.to_string()),
    };
    if p.stable {
        let init = l.cycle_start(sigma, w)?;
        let run = simulate(&tl, &init, settings.t_end, &settings.sim)?;
        let r = run.result.clone();
        if vs.find_orbits {
            let found = if matches!(r.outcome, Outcome::LimitCycle | Outcome::Oscillation) {
                orbit_from_run(&tl, &run, &vs.orbit)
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
        let start =
            |k: f64| threshold_start(l, &base, tl.order(), sigma, w, k).map(Excitation::state);
        let mut eval = threshold_eval(&tl, start, settings.threshold_t_end, &settings.sim);
        let search = SaddleSearch {
            bracket: vs.bracket,
            bisection_tol: vs.bisection_tol,
            max_runs: vs.max_runs,
            find_saddle: vs.find_orbits,
            saddle_bisection_tol: vs.saddle_bisection_tol,
        };
        match threshold_and_saddle(&mut eval, &search, |b| {
            saddle_between(&tl, &b.at_lower, &b.at_upper, &vs.orbit)
        }) {
            Ok((t, saddle))
                if !matches!(saddle, Some(Ok(_)))
                    && t.below == Outcome::Equilibrium
                    && l.element
                        .single()
                        .and_then(|e| dead_band_edge(&e))
                        .is_some_and(|b| {
                            t.lower * pred_a <= b * EDGE && t.upper * pred_a * EDGE >= b
                        }) =>
            {
                // The outcome changes where the start family's `e` first leaves the dead band:
                // below it the element's output vanishes from the start and the loop rests.
                row.threshold_outcomes = Some((t.below, t.above));
                row.threshold_runs = Some(t.runs);
                let b = l
                    .element
                    .single()
                    .and_then(|e| dead_band_edge(&e))
                    .unwrap_or(0.0);
                match unstable_orbit_near(l, &tl, sigma, w, &vs.orbit)? {
                    Ok(o) => {
                        row.verdict = Agreement::NoThreshold;
                        record(&mut row, Ok(o));
                    }
                    Err(why) => {
                        row.verdict = Agreement::NoExactOrbit;
                        row.orbit_note = Some(format!(
                            "no exact orbit: the start family's outcome changes only at the edge \
                             of the element's dead band (start amplitude {:.10}, band {b}), where \
                             the element's output stops vanishing, not at a basin boundary; and \
                             Newton from the prediction and neighbouring starts finds no unstable \
                             orbit ({why})",
                            0.5 * (t.lower + t.upper) * pred_a
                        ));
                    }
                }
            }
            Ok((t, saddle)) => {
                row.verdict = Agreement::ThresholdFound;
                let k = 0.5 * (t.lower + t.upper);
                let ta = k * pred_a;
                row.threshold_amplitude = Some(ta);
                row.threshold_error = Some(ta / pred_a - 1.0);
                row.threshold_outcomes = Some((t.below, t.above));
                row.threshold_runs = Some(t.runs);
                if let Some(e) = row.engine.as_mut() {
                    e.threshold_sigma = Some(k * sigma);
                }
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
/// (the engine's linear response put on the stop when it lies beyond it); the element's states of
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

/// Relative slack of the test that a threshold's bracket holds the dead band's edge.
const EDGE: f64 = 1.0 + 1e-9;

/// The half-width of the element's dead band in `e` (dead zone, backlash with a gap; `None`
/// without one): starts with `|e|` below it and the element's output zero leave that output zero.
fn dead_band_edge(element: &crate::nonlinearity::Element) -> Option<f64> {
    use crate::nonlinearity::Element;
    use crate::statics::StaticNonlinearity as S;
    match element {
        Element::Static {
            element: S::DeadZone { half_width: b, .. } | S::Backlash { half_gap: b, .. },
        } if *b > 0.0 => Some(*b),
        _ => None,
    }
}

/// Factors of the predicted amplitude from whose linearised cycles Newton looks for the exact
/// counterpart of an unstable prediction: the prediction and neighbouring starts.
const NEIGHBOURS: [f64; 7] = [1.0, 0.95, 1.05, 0.9, 1.1, 0.8, 1.25];

/// An unstable periodic orbit found by Newton ([`find_orbit`]) from the linearised cycles of
/// the prediction `(sigma, w)` and its neighbours ([`NEIGHBOURS`]), or why there is none (what
/// each start gave). The outer error is a failure other than the search's.
fn unstable_orbit_near(
    l: &Loop,
    tl: &TimeLoop,
    sigma: f64,
    w: f64,
    settings: &OrbitSettings,
) -> Result<std::result::Result<LoopOrbit, String>> {
    let mut stable = Vec::new();
    let mut failed = 0;
    for f in NEIGHBOURS {
        let start = match l.cycle_start(f * sigma, w) {
            Ok(x) => x,
            Err(Error::Numerical { .. }) => {
                failed += 1;
                continue;
            }
            Err(e) => return Err(e),
        };
        match find_orbit(tl, &start, 2.0 * PI / w, settings) {
            Ok(o) if o.stability == OrbitStability::Unstable => return Ok(Ok(o)),
            Ok(o) => stable.push(o.amplitude),
            Err(Error::NoConvergence { .. } | Error::Numerical { .. }) => failed += 1,
            Err(e) => return Err(e),
        }
    }
    let mut why = format!("{failed} of {} starts do not converge", NEIGHBOURS.len());
    if !stable.is_empty() {
        stable.sort_by(f64::total_cmp);
        stable.dedup_by(|a, b| (*a - *b).abs() <= 1e-6 * b.abs());
        let list: Vec<String> = stable.iter().map(|a| format!("{a:.6}")).collect();
        why.push_str(&format!(
            ", the others land on a stable orbit (amplitude {})",
            list.join(", ")
        ));
    }
    Ok(Err(why))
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
        match find_orbit(tl, &c.state, period, settings) {
            Ok(o) => return Ok(o),
            Err(e @ (Error::NoConvergence { .. } | Error::Numerical { .. })) => last = e,
            Err(e) => return Err(e),
        }
    }
    Err(last)
}

/// Settings of [`verify_branches`]: which boundary points are checked and how long each run is.
///
/// The defaults keep the whole figure-12 set (`xi = 0.4`, five `a0`, four `wn`, 50 branches) to
/// about a second on two cores: stable points get one `stable_t_end = 300 s` run; unstable points
/// bisect with `threshold_t_end = 200 s` runs to a relative width of 1e-2, at most 12 runs
/// (instead of 1e-3 and 30 of [`VerifySettings::default`]). A shorter threshold run counts slowly
/// diverging starts as bounded, which moves thresholds ([`crate::time::threshold`]); lengthen
/// both for a careful check of a single point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoundaryVerifySettings {
    /// Largest gain traced by [`verify_boundaries`] (as `dfstab boundaries --a1-max`).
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
    /// The simulation's tolerances ([`TimeSimSettings::default`]).
    #[serde(default)]
    pub sim: TimeSimSettings,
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
            sim: TimeSimSettings::default(),
        }
    }
}

impl BoundaryVerifySettings {
    /// The settings of [`verify_predictions`] for one point.
    fn loop_settings(&self) -> LoopVerifySettings {
        LoopVerifySettings {
            t_end: self.stable_t_end,
            threshold_t_end: self.threshold_t_end,
            sim: self.sim,
            verify: self.verify,
        }
    }
}

/// One row of [`verify_branches`]: a boundary point with its place on the branches.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoundaryVerifyRow {
    /// Index of the branch.
    pub branch_index: usize,
    /// Index of the point along the branch.
    pub point_index: usize,
    /// The check (prediction, verdict, simulated result, relative differences).
    #[serde(flatten)]
    pub row: VerifyRow,
}

/// Picks up to `n` indices of `pts` (eligible ones only), evenly spaced in arclength in
/// `(sigma, ln w, gain / 10)`, in order along the branch and without repeats.
fn pick_points(pts: &[CurvePoint], sigma_min: f64, n: usize) -> Vec<usize> {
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

/// Boundary points of the loop `l` checked in the time domain: up to
/// `settings.points_per_branch` points of every branch in `branches` (boundary branches in the
/// gain, [`Loop::boundaries`] or one curve of [`crate::balance::boundaries`]), evenly in
/// arclength, skipping `sigma < sigma_min` and points of indeterminate stability, each checked
/// by [`verify_predictions`] at its gain (stable points run for `stable_t_end`, unstable ones
/// bisected with runs of `threshold_t_end`).
///
/// All points run in parallel on the rayon pool; rows come back ordered by branch, then point,
/// independent of the thread count. `progress(done, total)` is called once per checked point
/// (from the worker threads).
///
/// # Errors
///
/// Those of [`verify_predictions`].
pub fn verify_branches(
    l: &Loop,
    branches: &[crate::balance::Branch],
    settings: &BoundaryVerifySettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<BoundaryVerifyRow>> {
    let ls = settings.loop_settings();
    ls.validate()?;
    let scale = chain::scale(l)?;
    let mut jobs = Vec::new();
    for (bi, b) in branches.iter().enumerate() {
        for pi in pick_points(&b.points, settings.sigma_min, settings.points_per_branch) {
            let p = &b.points[pi];
            let pred = Prediction {
                gain: p.a1,
                sigma: p.sigma,
                w: p.w,
                stable: p.stability == Stability::Stable,
                branch: Some(p.branch),
            };
            check_prediction(l, &pred)?;
            jobs.push((bi, pi, pred));
        }
    }
    let done = std::sync::atomic::AtomicUsize::new(0);
    let total = jobs.len();
    jobs.par_iter()
        .map(|(bi, pi, pred)| {
            let row = verify_one(&l.with_gain(pred.gain), pred, scale, &ls)?;
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(k, total);
            Ok(BoundaryVerifyRow {
                branch_index: *bi,
                point_index: *pi,
                row,
            })
        })
        .collect()
}

/// [`verify_branches`] along the loop's own boundary branches in its gain up to
/// `settings.a1_max` ([`Loop::boundaries`], default continuation options).
///
/// # Errors
///
/// Those of [`Loop::boundaries`] and [`verify_branches`].
pub fn verify_boundaries(
    l: &Loop,
    settings: &BoundaryVerifySettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<BoundaryVerifyRow>> {
    require_positive("a1_max", settings.a1_max)?;
    l.require_default_history("verify")?;
    let opts = crate::balance::ContinuationOptions {
        a1_max: settings.a1_max,
        ..crate::balance::ContinuationOptions::default()
    };
    let branches = chain::boundaries(l, &opts)?;
    verify_branches(l, &branches, settings, progress)
}
