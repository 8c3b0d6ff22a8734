//! Thresholds between two outcomes of the loop, and the saddle cycle that separates the basins
//! there.
//!
//! # Method
//!
//! [`bisect_threshold`] bisects on the size `k` of an excitation (an initial state of a given
//! shape, a disturbance scaled by `k`, or both: [`Excitation`]) for the `k` at which the outcome
//! of a run changes ([`crate::roots::Bisection`]). [`saddle_between`] takes the two runs just below
//! and just above the threshold: both follow the saddle cycle's stable manifold, linger near it
//! and then leave it in opposite directions, so the section crossing where the upper run changes
//! least while the two runs are still together lies near the saddle; Newton
//! ([`crate::time::orbit::find_orbit`]) from there converges to it.
//! `threshold_and_saddle` narrows the threshold in stages while the saddle is not found
//! (closer to the threshold the runs follow the saddle for longer).
//!
//! # Hazards
//!
//! - A run that has not diverged by `t_end` counts as bounded, so a longer `t_end` can move a
//!   threshold between boundedness and divergence.
//! - The bisection assumes one threshold in the bracket; with several it finds one of them.
//! - A strongly unstable saddle parts the runs within a cycle or two; the first two crossings are
//!   always tried.

use crate::error::{Error, Result};
use crate::roots::Bisection;
use crate::time::input::Disturbance;
use crate::time::measure::Outcome;
use crate::time::orbit::{find_orbit, LoopOrbit, OrbitSettings, OrbitStability};
use crate::time::sim::{simulate_disturbed, LoopCrossing, TimeSimSettings};
use crate::time::TimeLoop;

/// What starts a run: the initial state and a disturbance from `t = 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct Excitation {
    /// The initial state vector (linear states, then element states).
    pub initial: Vec<f64>,
    /// The disturbance.
    pub disturbance: Disturbance,
}

impl Excitation {
    /// A start from `initial` without a disturbance.
    pub fn state(initial: Vec<f64>) -> Self {
        Self {
            initial,
            disturbance: Disturbance::None,
        }
    }
}

/// A threshold found by [`bisect_threshold`]: the final bracket, its outcomes, and (as
/// [`Bisection::at_lower`], [`Bisection::at_upper`]) the section crossings of the runs at its two
/// ends.
pub type Threshold = Bisection<Outcome, Vec<LoopCrossing>>;

/// Bisection on the size `k` in `[lo, hi]` of the excitation `make(k)` of runs of `tl` (length
/// `t_end`, settings `sim`) for the `k` at which the outcome changes. Every size whose outcome is
/// the one at `lo` moves the lower end, any other outcome the upper end. Stops when
/// `upper - lower <= rel_tol * upper` or after `max_runs` runs (at least 2).
///
/// # Errors
///
/// A bad bracket or tolerance ([`Error::InvalidParameter`]); the same outcome at both ends
/// ([`Error::NoConvergence`], with the outcome); errors of `make` or of the runs.
#[allow(clippy::too_many_arguments)]
pub fn bisect_threshold<F>(
    tl: &TimeLoop,
    make: F,
    lo: f64,
    hi: f64,
    rel_tol: f64,
    max_runs: usize,
    t_end: f64,
    sim: &TimeSimSettings,
) -> Result<Threshold>
where
    F: Fn(f64) -> Result<Excitation>,
{
    if !(rel_tol > 0.0 && rel_tol < 1.0) {
        return Err(Error::invalid("rel_tol", rel_tol, "must be in (0, 1)"));
    }
    let mut eval = threshold_eval(tl, make, t_end, sim);
    let mut b = Bisection::start("bisect_threshold", &mut eval, lo, hi)?;
    b.refine(&mut eval, rel_tol, max_runs)?;
    Ok(b)
}

/// The evaluation of a threshold bisection: the run of `tl` from `make(k)`, its outcome and
/// section crossings.
pub(crate) fn threshold_eval<'a, F>(
    tl: &'a TimeLoop,
    make: F,
    t_end: f64,
    sim: &'a TimeSimSettings,
) -> impl FnMut(f64) -> Result<(Outcome, Vec<LoopCrossing>)> + 'a
where
    F: Fn(f64) -> Result<Excitation> + 'a,
{
    move |k| {
        let x = make(k)?;
        let s = simulate_disturbed(tl, &x.initial, &x.disturbance, t_end, sim)?;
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

/// The saddle cycle between two runs started just below and just above a threshold, from their
/// section crossings (those of a [`Threshold`]; see the module docs): the crossings of `above`
/// while it is within 5 % (scaled) of `below` at the same index (the first two always) are
/// candidates, in order of least cycle-to-cycle change; the first of at most six from which
/// Newton ([`find_orbit`], the period guessed from the next crossing) converges to an unstable
/// orbit that the runs pass near (a section crossing of either within `PASSES_NEAR` of its
/// section point, scaled per component) is returned.
///
/// # Errors
///
/// [`Error::NoConvergence`] when no candidate gives an unstable orbit (with the reason of the last
/// attempt); bad settings as in [`find_orbit`].
pub fn saddle_between(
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
        solver: "saddle_between",
        detail: "the runs below and above the threshold part before a whole cycle".into(),
    };
    for &(_, k) in cand.iter().take(6) {
        let period = above[k + 1].t - above[k].t;
        match find_orbit(tl, &above[k].state, period, settings) {
            Ok(o) if o.stability == OrbitStability::Unstable => {
                // The saddle between the runs is one they pass near.
                let near = above
                    .iter()
                    .chain(below)
                    .map(|c| scaled_apart(&o.state, &c.state))
                    .fold(f64::INFINITY, f64::min);
                if near <= PASSES_NEAR {
                    return Ok(o);
                }
                last = Error::NoConvergence {
                    solver: "saddle_between",
                    detail: format!(
                        "Newton from the threshold runs found an unstable orbit (amplitude {:.4}, \
                         w {:.4}) that neither run passes near (scaled distance {near:.2}): not \
                         the saddle between them",
                        o.amplitude, o.w
                    ),
                };
            }
            Ok(o) => {
                last = Error::NoConvergence {
                    solver: "saddle_between",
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

/// Largest scaled distance ([`scaled_apart`]) from the nearest section crossing of either run at
/// which an unstable orbit counts as the saddle between them. Along figures 12-13 the saddles the
/// runs linger near lie within 7e-4 to 0.19 of a crossing, strongly unstable ones (`rho` in the
/// hundreds and thousands) within 0.02 to 0.11; the unstable ripple orbits Newton reaches from
/// the threshold runs of the slow dwell cycles (`w` about 0.1 rad/s at `a1` about 63) lie 0.98
/// away (`tests/time_paper.rs` checks both).
const PASSES_NEAR: f64 = 0.5;

/// How [`threshold_and_saddle`] narrows the bracket and looks for the saddle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SaddleSearch {
    /// The bracket of the size.
    pub(crate) bracket: (f64, f64),
    /// Relative width at which the bisection first stops.
    pub(crate) bisection_tol: f64,
    /// Largest number of runs of that bisection.
    pub(crate) max_runs: usize,
    /// Whether the saddle is looked for at all.
    pub(crate) find_saddle: bool,
    /// The finest relative width the search narrows to while the saddle is not found.
    pub(crate) saddle_bisection_tol: f64,
}

/// A threshold's final bracket and, when it was looked for, the saddle search's result.
pub(crate) type ThresholdSaddle<S> = (Threshold, Option<Result<S>>);

/// Each stage of the saddle search narrows the threshold's bracket by this factor.
const SADDLE_STAGE: f64 = 1e-3;

/// Bisection runs allowed beyond `max_runs` when the saddle is to be found.
const SADDLE_RUNS: usize = 40;

/// The threshold and, with `find_saddle`, the saddle cycle there.
///
/// The bisection goes to `bisection_tol` within `max_runs` runs. With `find_saddle` the saddle is
/// then looked for between the runs on either side (`saddle`); while it is not found, the bracket
/// is narrowed by [`SADDLE_STAGE`] and the search tried again, down to `saddle_bisection_tol` and
/// at most [`SADDLE_RUNS`] runs more. A saddle found early ends the bisection there; one never
/// found ends it on the same bracket as a bisection straight to `saddle_bisection_tol`.
///
/// # Errors
///
/// Those of [`Bisection`]: the same outcome at both ends is [`Error::NoConvergence`].
pub(crate) fn threshold_and_saddle<F, S>(
    eval: &mut F,
    search: &SaddleSearch,
    saddle: impl Fn(&Threshold) -> Result<S>,
) -> Result<ThresholdSaddle<S>>
where
    F: FnMut(f64) -> Result<(Outcome, Vec<LoopCrossing>)>,
{
    let mut b = Bisection::start("bisect_threshold", eval, search.bracket.0, search.bracket.1)?;
    b.refine(eval, search.bisection_tol, search.max_runs)?;
    if !search.find_saddle {
        return Ok((b, None));
    }
    let finest = search.bisection_tol.min(search.saddle_bisection_tol);
    let budget = search.max_runs + SADDLE_RUNS;
    let mut tol = search.bisection_tol;
    loop {
        let found = saddle(&b);
        if found.is_ok() || b.is_within(finest) || b.runs >= budget {
            return Ok((b, Some(found)));
        }
        tol = (tol * SADDLE_STAGE).max(finest);
        b.refine(eval, tol, budget)?;
    }
}
