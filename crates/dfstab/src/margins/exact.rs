//! Exact margins: the gain factor and the extra delay at which the exact picture of the loop
//! changes, the exact counterpart of the describing-function margins ([`super::describing`]).
//!
//! # What is searched
//!
//! Along each axis (the factor `g` on the linear part upward and downward, the extra delay `d`)
//! the region of the nominal picture (a stable equilibrium, no periodic orbit of amplitude
//! `<= amplitude`) is bounded by the nearest of:
//!
//! - **the equilibrium's crossing**: a root of the linearised loop reaches the imaginary axis,
//!   exactly (the quasi-polynomial's certified crossings of [`Loop::linear_margins`]; the element
//!   is its small-signal linearisation at the equilibrium, so this is the exact equilibrium's);
//! - **an exact periodic orbit of amplitude `<= amplitude`** (the engine's `sigma`, the element
//!   input's fundamental otherwise, as the describing-function margins measure it): the end of
//!   its branch nearest the nominal point, a **fold** (a multiplier at `+1`, the branch turns
//!   back), a **period doubling** (`-1`), a **torus** (a complex pair on the unit circle), or
//!   the point where the orbit's amplitude reaches the bound (**amplitude bound**).
//!
//! # How
//!
//! The orbit is found by Newton from the describing-function margin's cycle just beyond that
//! margin (a relative step [`BEYOND`] in `ln g`; in the factors only), or else from a run (from
//! the time-domain margins' state disturbance, [`super::time`]) just beyond the
//! describing-function margin and just beyond the crossing (the same step, in `ln g` or in `d`),
//! whichever first ends in an oscillation: [`crate::time::orbit::orbit_from_run`] gives its
//! exact orbit (Newton on the return map; with a
//! delay on the discretised history, [`crate::time::delayed::orbit`]). That orbit's branch is
//! followed towards the nominal point:
//!
//! - **By pseudo-arclength**, on every axis, with or without a delay (`crate::arclength`'s one
//!   driver through [`crate::time::continuation`]; a loop with a delay, or the extra delay of
//!   one without, on the delayed return map's palc core, `time/continuation/delayed.rs`, the
//!   history on 24 Chebyshev nodes), in `g` within `[1, far]` or `[far, 1]`, or in `d` within
//!   `[0, far]` (from `1e-9 far` when the loop has no delay of its own: the continuation
//!   needs one), `far` just beyond the crossing and the seeds: the branch is followed round
//!   its folds, which are located (the zero of the tangent's parameter component, to 1e-10
//!   relative), until it reaches the nominal point or `far`, shrinks to the equilibrium or its
//!   corrector fails. A seed whose amplitude is beyond the bound is followed away from the
//!   nominal point too. The region's bound is the nearest to the nominal point of: a located
//!   fold whose orbit is inside the amplitude bound (**fold**), the point where the orbit's
//!   amplitude passes the bound (located by regula falsi on exact orbits at fixed factor or
//!   delay: **amplitude bound**), and the branch's open end.
//! - **By natural continuation** (`ln g` or `d`) only when the pseudo-arclength corrector fails
//!   at the seed: secant predictor on the section point and the period, Newton corrector
//!   ([`crate::time::orbit::find_orbit`]); a failed or jumping step (amplitude changed by more
//!   than a third) is halved, an accepted one grows by 1.5. The branch ends when the step falls
//!   below `resolution` times the seed's distance from the nominal point.
//!
//! An open end's event is read off the last orbit's multipliers (within [`UNIT_CIRCLE`] of `+1`,
//! `-1` or the unit circle). An end within the resolution of the crossing is the crossing (the
//! orbit is born there). An open end with no multiplier near the unit circle, nearer than every
//! other candidate, is **unresolved** ([`ExactSearch::Unresolved`]): the search does not guess.
//!
//! # Hazards
//!
//! - Natural-parameter continuation (the fallback when the arclength corrector fails at the
//!   seed) does not turn round a fold: the unstable orbits beyond a fold are not followed
//!   there, so an unstable orbit of amplitude `<= amplitude` reached only through a fold of
//!   larger amplitude is not found (the answer is then the fold if it is nearer, else the
//!   crossing).
//! - A delayed branch's orbits are on the 24-node history (their multipliers' accuracy is
//!   that of [`crate::time::continuation::continue_orbit_by`]); the seeds' and the amplitude
//!   bound's orbits on [`crate::time::delayed::orbit`]'s.
//! - Only the branch reached by the seeds is followed; orbits no seed reaches (saddles far from
//!   both seeds, other branches) are not searched.
//! - Resolution: a fold is located to 1e-10 relative, the amplitude bound to the orbits'
//!   tolerance; the end of a naturally continued branch (the fallback) to `resolution`
//!   relative (the last step).

use serde::{Deserialize, Serialize};

use crate::delay::DelayMargin;
use crate::error::{Error, Result};
use crate::feedback::Loop;
use crate::time::measure::Outcome;
use crate::time::orbit::{find_orbit, orbit_from_run, LoopOrbit, Multiplier, OrbitSettings};
use crate::time::sim::simulate;
use crate::time::TimeLoop;

use super::time::{disturbed_start, scaled_loop};
use super::{DfMargins, LinearMargins, TimeMarginSettings};

/// The seed runs' distance beyond a predicted bound, relative (in `ln g`, or in `d`).
pub const BEYOND: f64 = 0.02;

/// A multiplier within this distance of `+1`, `-1` or the unit circle names a branch end's event.
pub const UNIT_CIRCLE: f64 = 0.15;

/// The settings of the exact margins.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExactMarginSettings {
    /// The seed runs and bounds: `amplitude` (the disturbance and the orbits' amplitude bound),
    /// `t_end` (each seed run), `resolution` (of a branch's end), `factor_max`, `delay_max`, `sim`.
    pub runs: TimeMarginSettings,
    /// Most orbits computed per margin, `[4, 10000]` (default 200).
    pub max_orbits: usize,
    /// The orbits' settings.
    pub orbit: OrbitSettings,
}

impl Default for ExactMarginSettings {
    fn default() -> Self {
        Self {
            runs: TimeMarginSettings::default(),
            max_orbits: 200,
            orbit: OrbitSettings::default(),
        }
    }
}

impl ExactMarginSettings {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<()> {
        self.runs.validate()?;
        if !(4..=10_000).contains(&self.max_orbits) {
            return Err(Error::invalid(
                "max_orbits",
                self.max_orbits as f64,
                "must be in [4, 10000]",
            ));
        }
        self.orbit.validate()
    }
}

/// What bounds the region along one axis (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExactEvent {
    /// A root of the linearised loop reaches the imaginary axis.
    Crossing,
    /// The orbit's branch turns back: a multiplier at `+1`.
    Fold,
    /// A multiplier at `-1` where the branch ends.
    PeriodDoubling,
    /// A complex pair of multipliers on the unit circle where the branch ends.
    Torus,
    /// The orbit's amplitude reaches the bound.
    AmplitudeBound,
}

impl ExactEvent {
    /// The name in the tables (as in JSON).
    pub fn name(self) -> &'static str {
        match self {
            ExactEvent::Crossing => "crossing",
            ExactEvent::Fold => "fold",
            ExactEvent::PeriodDoubling => "period_doubling",
            ExactEvent::Torus => "torus",
            ExactEvent::AmplitudeBound => "amplitude_bound",
        }
    }
}

/// The exact orbit at a branch's end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EndOrbit {
    /// Its amplitude (`sigma` for the engine, the input's fundamental otherwise).
    pub amplitude: f64,
    /// Its frequency, rad/s.
    pub w: f64,
    /// Its non-trivial multipliers, largest modulus first.
    pub multipliers: Vec<Multiplier>,
}

/// One exact margin (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "result")]
pub enum ExactSearch {
    /// The region ends at `value` (a factor, or an extra delay in s) by `event`.
    Event {
        /// The margin.
        value: f64,
        /// What bounds the region there.
        event: ExactEvent,
        /// Its resolution: the width (in the factor, relative; in the delay, s) of the last step.
        bracket: f64,
        /// The exact orbit there (`None` at a crossing no followed branch reaches).
        orbit: Option<EndOrbit>,
        /// Exact orbits computed.
        orbits: usize,
    },
    /// No crossing and no orbit of amplitude `<= amplitude` up to the bound.
    NoneToBound {
        /// The bound searched.
        bound: f64,
        /// Exact orbits computed.
        orbits: usize,
    },
    /// The nominal equilibrium is unstable: no margin.
    NominalUnstable {
        /// Roots in the right half-plane.
        rhp_roots: usize,
    },
    /// The nominal loop already has an exact orbit of amplitude `<= amplitude`: no margin.
    NominalOrbit {
        /// That orbit.
        orbit: EndOrbit,
    },
    /// A branch ended nearer the nominal point than any event it could be named by: the search
    /// does not guess.
    Unresolved {
        /// Where it ended (a factor, or an extra delay in s).
        at: f64,
        /// Why.
        reason: String,
    },
    /// No exact margin for this loop (why).
    Unavailable {
        /// Why.
        reason: String,
    },
}

impl ExactSearch {
    /// The margin's value when an event bounds the region.
    pub fn value(&self) -> Option<f64> {
        match self {
            ExactSearch::Event { value, .. } => Some(*value),
            _ => None,
        }
    }
}

/// The exact margins of a loop (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExactMargins {
    /// The amplitude bound of the orbits (and the seed runs' disturbance).
    pub amplitude: f64,
    /// The resolution of a branch's end, relative.
    pub resolution: f64,
    /// The upward gain factor.
    pub gain_up: ExactSearch,
    /// The downward gain factor.
    pub gain_down: ExactSearch,
    /// The extra delay, s.
    pub delay: ExactSearch,
}

/// An axis of the search: `u = ln g` upward or downward, or `u = d`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Axis {
    Up,
    Down,
    Delay,
}

impl Axis {
    fn param(self, u: f64) -> f64 {
        match self {
            Axis::Delay => u,
            _ => u.exp(),
        }
    }
    fn coord(self, p: f64) -> f64 {
        match self {
            Axis::Delay => p,
            _ => p.ln(),
        }
    }
    fn factor_delay(self, u: f64) -> (f64, f64) {
        match self {
            Axis::Delay => (1.0, u),
            _ => (u.exp(), 0.0),
        }
    }
}

mod arclength;
use arclength::{TraceEnd, Traced};

/// One point of a followed branch.
#[derive(Clone)]
struct Tracked {
    u: f64,
    orbit: LoopOrbit,
    amp: f64,
}

fn measure(o: &LoopOrbit) -> f64 {
    o.sigma().unwrap_or(o.amplitude)
}

fn end_orbit(t: &Tracked) -> EndOrbit {
    EndOrbit {
        amplitude: t.amp,
        w: t.orbit.w,
        multipliers: t.orbit.multipliers.clone(),
    }
}

/// The event a branch's last orbit names by its multipliers.
fn named_by(ms: &[Multiplier]) -> Option<ExactEvent> {
    let dist = |re: f64, im: f64| {
        ms.iter()
            .map(|m| (m.re - re).hypot(m.im - im))
            .fold(f64::INFINITY, f64::min)
    };
    let plus = dist(1.0, 0.0);
    let minus = dist(-1.0, 0.0);
    let ring = ms
        .iter()
        .filter(|m| m.im.abs() > 1e-9)
        .map(|m| (m.abs - 1.0).abs())
        .fold(f64::INFINITY, f64::min);
    [
        (plus, ExactEvent::Fold),
        (minus, ExactEvent::PeriodDoubling),
        (ring, ExactEvent::Torus),
    ]
    .into_iter()
    .filter(|(d, _)| *d <= UNIT_CIRCLE)
    .min_by(|a, b| a.0.total_cmp(&b.0))
    .map(|(_, e)| e)
}

struct Searcher<'a> {
    lp: &'a Loop,
    base: TimeLoop,
    tau: f64,
    x0: Vec<f64>,
    s: &'a ExactMarginSettings,
    orbits: usize,
}

impl Searcher<'_> {
    fn at(&self, axis: Axis, u: f64) -> Result<TimeLoop> {
        let (g, d) = axis.factor_delay(u);
        scaled_loop(&self.base, self.tau, g, d)
    }

    /// The exact orbit a run from the disturbance reaches at `u`, if it oscillates.
    fn seed(&mut self, axis: Axis, u: f64) -> Result<Option<Tracked>> {
        let tl = self.at(axis, u)?;
        let run = simulate(&tl, &self.x0, self.s.runs.t_end, &self.s.runs.sim)?;
        if !matches!(
            run.result.outcome,
            Outcome::LimitCycle | Outcome::Oscillation
        ) {
            return Ok(None);
        }
        self.orbits += 1;
        Ok(orbit_from_run(&tl, &run, &self.s.orbit)
            .ok()
            .map(|orbit| Tracked {
                u,
                amp: measure(&orbit),
                orbit,
            }))
    }

    /// The exact orbit Newton finds at `u` from the harmonic-balance cycle `(amplitude, w)` of
    /// the factor `g_df` (the linearised cycle's start, [`Loop::cycle_start`], its linear states
    /// scaled by the factor, brought onto the section by a run of at most 1.5 periods): this
    /// reaches unstable orbits no run settles on.
    fn seed_df(
        &mut self,
        axis: Axis,
        u: f64,
        g_df: f64,
        amplitude: f64,
        w: f64,
    ) -> Result<Option<Tracked>> {
        let Ok(mut x) = self.lp.cycle_start(amplitude, w) else {
            return Ok(None);
        };
        for xi in x.iter_mut().take(self.base.linear.order()) {
            *xi *= g_df;
        }
        let tl = self.at(axis, u)?;
        let period = std::f64::consts::TAU / w;
        let run = simulate(
            &tl,
            &x,
            1.5 * period,
            &crate::time::sim::TimeSimSettings {
                max_step_growth: 10.0,
                ..self.s.runs.sim
            },
        )?;
        let Some(c) = run.crossings.first() else {
            return Ok(None);
        };
        self.orbits += 1;
        Ok(find_orbit(&tl, &c.state, period, &self.s.orbit)
            .ok()
            .map(|orbit| Tracked {
                u,
                amp: measure(&orbit),
                orbit,
            }))
    }

    /// Follows the branch of `seed` towards `u = 0` by pseudo-arclength ([`arclength`]), or
    /// by natural continuation when its corrector fails at the seed (module docs). `far`
    /// bounds the pseudo-arclength trace in `u`.
    fn branch(&mut self, axis: Axis, seed: Tracked, far: f64) -> Result<Traced> {
        if let Some(t) = self.follow_arclength(axis, &seed, far)? {
            return Ok(t);
        }
        let seed_u = seed.u;
        let (pts, nominal) = self.follow(axis, seed)?;
        Ok(Traced {
            seed_u,
            pts,
            folds: Vec::new(),
            end: if nominal {
                TraceEnd::Nominal
            } else {
                TraceEnd::Open
            },
        })
    }

    /// Follows the branch of `seed` towards `u = 0` by natural continuation (module docs); the
    /// points in order, and whether the last one is the nominal point.
    fn follow(&mut self, axis: Axis, seed: Tracked) -> Result<(Vec<Tracked>, bool)> {
        let dir = -seed.u.signum();
        let span = seed.u.abs();
        let h_min = self.s.runs.resolution * span;
        let h_max = 0.1 * span;
        let mut h = (0.02 * span).max(h_min);
        let mut pts = vec![seed];
        loop {
            if self.orbits >= self.s.max_orbits {
                return Err(self.over_budget());
            }
            let last = &pts[pts.len() - 1];
            let mut u = last.u + dir * h;
            let nominal = u * last.u <= 0.0;
            if nominal {
                u = 0.0;
            }
            if axis == Axis::Delay && self.tau + u <= 0.0 {
                // No delay at all: the undelayed orbit is another problem; stop short of it.
                return Ok((pts, false));
            }
            let (guess, period) = match pts.len() {
                1 => (last.orbit.state.clone(), last.orbit.period),
                n => {
                    let prev = &pts[n - 2];
                    let r = (u - last.u) / (last.u - prev.u);
                    let g: Vec<f64> = last
                        .orbit
                        .state
                        .iter()
                        .zip(&prev.orbit.state)
                        .map(|(a, b)| a + r * (a - b))
                        .collect();
                    let p = last.orbit.period + r * (last.orbit.period - prev.orbit.period);
                    (g, if p > 0.0 { p } else { last.orbit.period })
                }
            };
            self.orbits += 1;
            let tl = self.at(axis, u)?;
            let found = find_orbit(&tl, &guess, period, &self.s.orbit)
                .ok()
                .map(|o| (measure(&o), o))
                .filter(|(a, _)| {
                    a.is_finite() && *a > 0.0 && (a / last.amp - 1.0).abs() <= 1.0 / 3.0
                });
            match found {
                Some((amp, orbit)) => {
                    pts.push(Tracked { u, orbit, amp });
                    if nominal {
                        return Ok((pts, true));
                    }
                    h = (1.5 * h).min(h_max);
                }
                None => {
                    h *= 0.5;
                    if h < h_min {
                        return Ok((pts, false));
                    }
                }
            }
        }
    }

    /// One axis's margin; `crossing` the equilibrium's (in `u`), `df` the describing-function
    /// margin's (in `u`), `bound` the search's (in `u`).
    fn axis(
        &mut self,
        axis: Axis,
        crossing: Option<f64>,
        df: Option<(f64, f64, f64)>,
        bound: f64,
    ) -> Result<ExactSearch> {
        self.orbits = 0;
        let bound_value = axis.param(bound);
        // The traces need not go past the crossing (it bounds the region) nor the seeds.
        let far_of = |u: f64| (u.abs() * (1.0 + 2.0 * BEYOND)).min(bound.abs()) * bound.signum();
        let far = match (crossing, df) {
            (Some(c), Some(d)) => far_of(c.abs().max(d.0.abs())),
            (Some(c), None) => far_of(c),
            _ => bound,
        };
        let mut branch = None;
        // The harmonic-balance cycle first (it may be a saddle), then runs beyond it and beyond
        // the crossing.
        if let Some((u, amplitude, w)) = df.filter(|_| axis != Axis::Delay) {
            let beyond = u * (1.0 + BEYOND);
            if beyond.abs() <= bound.abs() {
                if let Some(t) = self.seed_df(axis, beyond, axis.param(u), amplitude, w)? {
                    branch = Some(self.branch(axis, t, far)?);
                }
            }
        }
        let mut seeds: Vec<f64> = [df.map(|d| d.0), crossing].into_iter().flatten().collect();
        seeds.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
        seeds.dedup();
        for u in seeds.into_iter().filter(|_| branch.is_none()) {
            let beyond = u * (1.0 + BEYOND);
            if beyond.abs() > bound.abs() {
                continue;
            }
            if let Some(t) = self.seed(axis, beyond)? {
                branch = Some(self.branch(axis, t, far)?);
                break;
            }
        }
        let cross = |orbits: usize, orbit: Option<EndOrbit>, bracket: f64| match crossing {
            Some(c) => ExactSearch::Event {
                value: axis.param(c),
                event: ExactEvent::Crossing,
                bracket,
                orbit,
                orbits,
            },
            None => ExactSearch::NoneToBound {
                bound: bound_value,
                orbits,
            },
        };
        let Some(tr) = branch else {
            return Ok(cross(self.orbits, None, 0.0));
        };
        let amp_bound = self.s.runs.amplitude;
        let pts = &tr.pts;
        let last = &pts[pts.len() - 1];
        if tr.end == TraceEnd::Nominal && last.amp <= amp_bound {
            return Ok(ExactSearch::NominalOrbit {
                orbit: end_orbit(last),
            });
        }
        let span = tr.seed_u.abs();
        let res = self.s.runs.resolution * span;
        // The points of the branch nearest the nominal point with an orbit inside the bound:
        // where its amplitude passes the bound, its folds inside the bound, and its end.
        let mut found: Vec<(f64, ExactEvent, Option<EndOrbit>, f64)> = Vec::new();
        for w in pts.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            if (a.amp <= amp_bound) != (b.amp <= amp_bound) {
                let (u, inside, bracket) = self.amplitude_crossing(axis, a, b, amp_bound)?;
                found.push((
                    u,
                    ExactEvent::AmplitudeBound,
                    Some(end_orbit(&inside)),
                    bracket,
                ));
            }
        }
        for (f, bracket) in tr.folds.iter().filter(|(f, _)| f.amp <= amp_bound) {
            found.push((f.u, ExactEvent::Fold, Some(end_orbit(f)), *bracket));
        }
        let nearest_found = found
            .iter()
            .map(|f| f.0.abs())
            .fold(f64::INFINITY, f64::min);
        if last.amp <= amp_bound && tr.end == TraceEnd::Open {
            let near_crossing = crossing.is_some_and(|c| (last.u - c).abs() <= 10.0 * res);
            let ev = if near_crossing {
                Some(ExactEvent::Crossing)
            } else {
                named_by(&last.orbit.multipliers)
            };
            match ev {
                Some(ev) => found.push((last.u, ev, Some(end_orbit(last)), res)),
                None => {
                    if crossing.is_none_or(|c| last.u.abs() < c.abs())
                        && last.u.abs() < nearest_found
                    {
                        return Ok(ExactSearch::Unresolved {
                            at: axis.param(last.u),
                            reason: format!(
                                "the orbit branch (amplitude {:.6}) ends there with no multiplier \
                                 within {UNIT_CIRCLE} of the unit circle (the corrector failed)",
                                last.amp
                            ),
                        });
                    }
                }
            }
        }
        let nearest = found
            .into_iter()
            .min_by(|a, b| a.0.abs().total_cmp(&b.0.abs()));
        Ok(match (nearest, crossing) {
            (Some((u, ev, orbit, bracket)), c)
                if c.is_none_or(|c| u.abs() < c.abs() - 2.0 * res) =>
            {
                ExactSearch::Event {
                    value: axis.param(u),
                    event: ev,
                    bracket,
                    orbit,
                    orbits: self.orbits,
                }
            }
            (Some((_, _, orbit, _)), Some(_)) => cross(self.orbits, orbit, res),
            _ => cross(self.orbits, None, 0.0),
        })
    }
}

impl Loop {
    /// The exact margins of the loop at its gain and delay (module docs); `linear` and `df` are
    /// the loop's linear and describing-function margins (for the amplitude of `s`).
    ///
    /// # Errors
    ///
    /// Bad settings (naming the field), a loop without a time domain, a seed run that fails,
    /// more than `max_orbits` orbits for one margin ([`Error::NoConvergence`]), a user's
    /// initial history (naming `history`, as [`Loop::time_margins`]).
    pub fn exact_margins(
        &self,
        linear: Option<&LinearMargins>,
        df: &DfMargins,
        s: &ExactMarginSettings,
    ) -> Result<ExactMargins> {
        s.validate()?;
        self.require_default_history("margins --time/--exact")?;
        let out = |up, down, delay| ExactMargins {
            amplitude: s.runs.amplitude,
            resolution: s.runs.resolution,
            gain_up: up,
            gain_down: down,
            delay,
        };
        let Some(lin) = linear else {
            let r = || ExactSearch::Unavailable {
                reason: "the element has no small-signal gain: the equilibrium's crossing is \
                         undefined"
                    .into(),
            };
            return Ok(out(r(), r(), r()));
        };
        if lin.rhp_roots > 0 {
            let r = || ExactSearch::NominalUnstable {
                rhp_roots: lin.rhp_roots,
            };
            return Ok(out(r(), r(), r()));
        }
        let (base, x0) = disturbed_start(self, s.runs.amplitude)?;
        let mut sr = Searcher {
            lp: self,
            base,
            tau: self.delay(),
            x0,
            s,
            orbits: 0,
        };
        let fmax = s.runs.factor_max;
        let up = sr.axis(
            Axis::Up,
            lin.gain_up
                .filter(|g| g.factor <= fmax)
                .map(|g| Axis::Up.coord(g.factor)),
            df.gain_up.map(|g| (Axis::Up.coord(g.factor), g.sigma, g.w)),
            fmax.ln(),
        )?;
        let down = sr.axis(
            Axis::Down,
            lin.gain_down
                .filter(|g| g.factor >= 1.0 / fmax)
                .map(|g| Axis::Down.coord(g.factor)),
            df.gain_down
                .map(|g| (Axis::Down.coord(g.factor), g.sigma, g.w)),
            -fmax.ln(),
        )?;
        let delay = sr.axis(
            Axis::Delay,
            match lin.delay_margin {
                DelayMargin::Extra { delay, .. } if delay <= s.runs.delay_max => Some(delay),
                _ => None,
            },
            df.delay.map(|d| (d.extra_delay, d.sigma, d.w)),
            s.runs.delay_max,
        )?;
        Ok(out(up, down, delay))
    }
}
