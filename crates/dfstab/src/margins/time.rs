//! Time-domain margins, as SAVANT states them: the gain factor and the extra delay at which a
//! simulated response from a given disturbance stops settling, found by bisection on runs.
//!
//! # The runs
//!
//! Each run is [`crate::time::sim::simulate`] of the loop with the factor `g` on its linear part
//! (`B` scaled by `g`: the factor multiplies the whole open loop, as the linear margins' does) and
//! the delay `tau + d` (the loop's own and an extra one; [`crate::time::delayed`]), for
//! [`TimeMarginSettings::t_end`] seconds, from a **state disturbance**: the linear state along
//! `-C` with `e(0) = amplitude` (in the element input's units; times `beta_l` for the engine, as
//! the describing-function margins' `sigma`), the element's states at zero, and with a delay the
//! start held before `t = 0`. A run **settles** when its outcome is
//! [`Outcome::Equilibrium`] (the rules of [`crate::time::measure`]: a decay visible over the
//! analysis window); a limit cycle, a sustained oscillation or a divergence does not.
//!
//! # The search
//!
//! Upward: the factor is doubled from 1 until a run does not settle (or [`TimeMarginSettings::factor_max`]
//! is passed), then the bracket `[settles, does not]` is bisected (geometrically) until
//! `hi / lo - 1 <= resolution`. Downward the same by halving towards `1/factor_max`. The delay:
//! doubled from `delay_max / 1024` up to [`TimeMarginSettings::delay_max`], then bisected until
//! `hi - lo <= resolution hi`. Each margin reports its bracket, the two runs' outcomes and the
//! number of runs ([`TimeSearch`]). At most [`TimeMarginSettings::max_runs`] runs per margin.
//!
//! # Hazards
//!
//! - The search finds the first change of outcome along the doubling, not every one: a loop that
//!   settles again at a larger factor (conditionally stable) is not followed beyond it.
//! - Near the boundary the decay is slow: a run too short to show it counts as unsettled, so the
//!   found margin is on the safe side of the true one by up to the decay the run could not show
//!   (longer runs sharpen it).
//! - A factor so small that the loop decays more slowly than a run can show (an integrator's
//!   closed-loop pole near 0) counts as unsettled: the downward search of a loop that is stable
//!   down to a zero factor stops there unless `factor_max` bounds it first.
//! - A chain of several stages (and a ring of several nonlinear blocks, which runs as its
//!   chain) is searched by runs of the chain's own time domain ([`crate::time::chain`]), its
//!   delay margin with the delay before the chain's first stage, as for one element.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::feedback::Loop;
use crate::time::history::InitialHistory;
use crate::time::measure::Outcome;
use crate::time::sim::{simulate, TimeSimSettings};
use crate::time::TimeLoop;

/// The settings of the time-domain margins.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TimeMarginSettings {
    /// The disturbance: `e(0)`, in the element's amplitude units (`sigma` for the engine).
    pub amplitude: f64,
    /// Length of every run, s (default 300).
    pub t_end: f64,
    /// Relative resolution of the bisection (default 1e-3), in `[1e-9, 0.5]`.
    pub resolution: f64,
    /// Largest factor searched upward (its inverse downward), `(1, 1e6]` (default 1e3).
    pub factor_max: f64,
    /// Largest extra delay searched, s, `(0, 1000]` (default 10).
    pub delay_max: f64,
    /// Most runs per margin, `[4, 1000]` (default 80).
    pub max_runs: usize,
    /// The runs' settings.
    pub sim: TimeSimSettings,
}

impl Default for TimeMarginSettings {
    fn default() -> Self {
        Self {
            amplitude: 1.0,
            t_end: 300.0,
            resolution: 1e-3,
            factor_max: 1e3,
            delay_max: 10.0,
            max_runs: 80,
            sim: TimeSimSettings::default(),
        }
    }
}

impl TimeMarginSettings {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<()> {
        let a = self.amplitude;
        if !(a.is_finite() && a > 0.0) {
            return Err(Error::invalid(
                "amplitude",
                a,
                "must be a finite number > 0",
            ));
        }
        if !(self.t_end.is_finite() && self.t_end > 0.0 && self.t_end <= 1e6) {
            return Err(Error::invalid("t_end", self.t_end, "must be in (0, 1e6] s"));
        }
        if !(1e-9..=0.5).contains(&self.resolution) {
            return Err(Error::invalid(
                "resolution",
                self.resolution,
                "must be in [1e-9, 0.5]",
            ));
        }
        if !(self.factor_max > 1.0 && self.factor_max <= 1e6) {
            return Err(Error::invalid(
                "factor_max",
                self.factor_max,
                "must be in (1, 1e6]: the search needs a bound",
            ));
        }
        if !(self.delay_max > 0.0 && self.delay_max <= crate::delay::MAX_DELAY) {
            return Err(Error::invalid(
                "delay_max",
                self.delay_max,
                format!(
                    "must be in (0, {}] s: the search needs a bound",
                    crate::delay::MAX_DELAY
                ),
            ));
        }
        if !(4..=1000).contains(&self.max_runs) {
            return Err(Error::invalid(
                "max_runs",
                self.max_runs as f64,
                "must be in [4, 1000]",
            ));
        }
        self.sim.validate()
    }
}

/// One time-domain margin (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "result")]
pub enum TimeSearch {
    /// The margin lies in `[settles, unsettled]` (a factor, or an extra delay in s).
    Bracket {
        /// The margin: the geometric (factor) or arithmetic (delay) middle of the bracket.
        value: f64,
        /// The last value whose run settled.
        settles: f64,
        /// The first value whose run did not.
        unsettled: f64,
        /// That run's outcome.
        unsettled_outcome: Outcome,
        /// Runs made.
        runs: usize,
    },
    /// Every run up to the bound settled.
    SettlesToBound {
        /// The bound searched.
        bound: f64,
        /// Runs made.
        runs: usize,
    },
    /// The nominal loop does not settle: no margin.
    NominalUnsettled {
        /// The nominal run's outcome.
        outcome: Outcome,
    },
}

/// The time-domain margins of a loop (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeMargins {
    /// The disturbance `e(0)`, element amplitude units.
    pub amplitude: f64,
    /// The runs' length, s.
    pub t_end: f64,
    /// The bisection's relative resolution.
    pub resolution: f64,
    /// The nominal run's outcome.
    pub nominal: Outcome,
    /// The upward gain factor.
    pub gain_up: TimeSearch,
    /// The downward gain factor.
    pub gain_down: TimeSearch,
    /// The extra delay, s.
    pub delay: TimeSearch,
}

/// One run's outcome at factor `g` and extra delay `d`.
struct Runner<'a> {
    base: &'a TimeLoop,
    tau: f64,
    s: &'a TimeMarginSettings,
    x0: Vec<f64>,
}

/// The loop `base` (without a delay) with the factor `g` on its linear part and the delay
/// `tau + d`, the start held before `t = 0`.
pub(super) fn scaled_loop(base: &TimeLoop, tau: f64, g: f64, d: f64) -> Result<TimeLoop> {
    let mut tl = base.clone();
    tl.linear.b *= g;
    if tau + d > 0.0 {
        tl.with_delay(tau + d, InitialHistory::Hold)
    } else {
        Ok(tl)
    }
}

/// The loop in the time domain without its delay, and the state disturbance of the module docs
/// (`e(0) = amplitude`, times `beta_l` for the engine).
pub(super) fn disturbed_start(lp: &Loop, amplitude: f64) -> Result<(TimeLoop, Vec<f64>)> {
    let base = lp
        .simulation_loop()?
        .with_delay(0.0, InitialHistory::Hold)?;
    let scale = base.beta_limit().unwrap_or(1.0);
    let c = &base.linear.c;
    let c2 = c.norm_squared();
    let mut x0: Vec<f64> = c.iter().map(|ci| -ci / c2 * amplitude * scale).collect();
    x0.extend(std::iter::repeat_n(0.0, base.element_states()));
    Ok((base, x0))
}

impl Runner<'_> {
    fn outcome(&self, g: f64, d: f64) -> Result<Outcome> {
        let tl = scaled_loop(self.base, self.tau, g, d)?;
        Ok(simulate(&tl, &self.x0, self.s.t_end, &self.s.sim)?
            .result
            .outcome)
    }
}

/// Doubles (`step > 1`) or halves from `start` towards `bound` until a run does not settle, then
/// bisects; `geometric` chooses the middle and the resolution's measure.
fn search(
    mut run: impl FnMut(f64) -> Result<Outcome>,
    start: f64,
    step: f64,
    bound: f64,
    geometric: bool,
    s: &TimeMarginSettings,
) -> Result<TimeSearch> {
    let beyond = |v: f64| if step > 1.0 { v >= bound } else { v <= bound };
    let mut runs = 0usize;
    let mut good = None;
    let mut v = start;
    let (mut bad, mut bad_outcome) = loop {
        if runs >= s.max_runs {
            return Err(Error::NoConvergence {
                solver: "time-domain margin",
                detail: format!("max_runs = {} runs bracketed nothing", s.max_runs),
            });
        }
        let at_bound = beyond(v);
        let v_run = if at_bound { bound } else { v };
        let o = run(v_run)?;
        runs += 1;
        if o != Outcome::Equilibrium {
            break (v_run, o);
        }
        good = Some(v_run);
        if at_bound {
            return Ok(TimeSearch::SettlesToBound { bound, runs });
        }
        v *= step;
    };
    // The first value settles unless the search starts at the nominal point's neighbour: a
    // bracket needs a settled end; the nominal run settled (checked by the caller), at `1`
    // for the factors and `0` for the delay.
    let mut good = good.unwrap_or(if geometric { 1.0 } else { 0.0 });
    let done = |a: f64, b: f64| {
        let (lo, hi) = (a.min(b), a.max(b));
        if geometric {
            hi / lo - 1.0 <= s.resolution
        } else {
            hi - lo <= s.resolution * hi
        }
    };
    while !done(good, bad) {
        if runs >= s.max_runs {
            return Err(Error::NoConvergence {
                solver: "time-domain margin",
                detail: format!(
                    "max_runs = {} reached with the bracket [{good}, {bad}] (resolution {})",
                    s.max_runs, s.resolution
                ),
            });
        }
        let mid = if geometric {
            (good * bad).sqrt()
        } else {
            0.5 * (good + bad)
        };
        let o = run(mid)?;
        runs += 1;
        if o == Outcome::Equilibrium {
            good = mid;
        } else {
            bad = mid;
            bad_outcome = o;
        }
    }
    let value = if geometric {
        (good * bad).sqrt()
    } else {
        0.5 * (good + bad)
    };
    Ok(TimeSearch::Bracket {
        value,
        settles: good,
        unsettled: bad,
        unsettled_outcome: bad_outcome,
        runs,
    })
}

impl Loop {
    /// The time-domain margins of the loop at its gain and delay (module docs).
    ///
    /// # Errors
    ///
    /// Bad settings ([`Error::InvalidParameter`] naming the field), a loop without a time
    /// domain, a run that fails ([`crate::time::sim::simulate`]'s errors), more than
    /// `max_runs` runs for one margin ([`Error::NoConvergence`]), a user's initial history
    /// (the runs start from the disturbance with the start held; naming `history`).
    pub fn time_margins(&self, s: &TimeMarginSettings) -> Result<TimeMargins> {
        s.validate()?;
        self.require_default_history("margins --time/--exact")?;
        let tau = self.delay();
        let (base, x0) = disturbed_start(self, s.amplitude)?;
        let r = Runner {
            base: &base,
            tau,
            s,
            x0,
        };
        let nominal = r.outcome(1.0, 0.0)?;
        let unsettled = |o| TimeSearch::NominalUnsettled { outcome: o };
        if nominal != Outcome::Equilibrium {
            return Ok(TimeMargins {
                amplitude: s.amplitude,
                t_end: s.t_end,
                resolution: s.resolution,
                nominal,
                gain_up: unsettled(nominal),
                gain_down: unsettled(nominal),
                delay: unsettled(nominal),
            });
        }
        let gain_up = search(|g| r.outcome(g, 0.0), 2.0, 2.0, s.factor_max, true, s)?;
        let gain_down = search(|g| r.outcome(g, 0.0), 0.5, 0.5, 1.0 / s.factor_max, true, s)?;
        let delay = search(
            |d| r.outcome(1.0, d),
            s.delay_max / 1024.0,
            2.0,
            s.delay_max,
            false,
            s,
        )?;
        Ok(TimeMargins {
            amplitude: s.amplitude,
            t_end: s.t_end,
            resolution: s.resolution,
            nominal,
            gain_up,
            gain_down,
            delay,
        })
    }
}
