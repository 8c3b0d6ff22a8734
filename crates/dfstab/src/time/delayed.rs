//! The loop with a delay in the time domain: `x' = A x + B u`, `e = -C x`, `u(t) = N(e(t - tau))`,
//! integrated event-exactly by the method of steps.
//!
//! # Method
//!
//! - **History.** The dense output of every accepted step, projected on `e`, is kept over the
//!   last `tau` (and a margin) ([`crate::time::history`]); before the start `e` is the
//!   [`InitialHistory`] (by default the start held, `e(t) = e(0)`; or a constant, or the user's
//!   samples over `[-tau, 0]`, interpolated piecewise linearly: [`crate::initial_history`]). The
//!   right-hand side at `t` reads the delayed input `w(t) = e(t - tau)` from it.
//! - **The user's samples.** Their crossings of the element's breakpoints are switches at the
//!   crossing plus `tau` (exact on each linear segment), and each kink `t_i` is a breaking point
//!   at `t_i + tau` (the delayed input's slope jumps there, as after a switch); the run starts
//!   in the mode of `w(0) = e(-tau)`. The elements with a state locate their events on `w` read
//!   from the samples, as from the recorded history.
//! - **Steps of at most `tau`.** Every stage of a step `[t0, t0 + h]` with `h <= tau` needs `e` at
//!   times `<= t0` only, which are known: each step is an ordinary ODE step (the method of steps).
//! - **Element events on the delayed input.** The element switches when `w` crosses a breakpoint
//!   (`e(t - tau) = +-d` for saturation and dead zone, `e(t - tau) = 0` for the relay), i.e. at
//!   `t* + tau` where `t*` is a crossing of `e` itself. Every crossing `t*` is located on the
//!   dense output of the step that holds it (samples, then Brent) and the switch is scheduled at
//!   `t* + tau`, where the integrator is stopped, the mode changed and restarted: the switch
//!   times are as exact as the crossings.
//! - **Breaking points.** Where `u` jumps or kinks (a switch at `t_s`, the start, the start of a
//!   disturbance segment), `e'` or a higher derivative jumps, so the delayed input is not smooth
//!   at `t_s + tau`: the integrator is restarted there too, and at the breaking points these
//!   propagate to (`t_s + 2 tau`, `t_s + 3 tau`), after which the jump is in the fourth or a
//!   higher derivative and the step-size control takes care of it.
//! - **What is reported.** The delayed input `w` is carried in the element's first state slot
//!   (integrated from `e'(t - tau)` and reset to the history's value at every restart), so that
//!   the measurements of [`crate::time::measure`] take `u = N(w)` from the state as for the loop
//!   without a delay; the state vectors reported are the linear states alone.
//!
//! # Scope
//!
//! Every element ([`check_element`]): the memoryless saturation, dead zone, relay, sine and
//! the shaped elements (table, polynomial, three-level relay, asymmetric saturation, with
//! their offsets: one mode per piece, `time::shapes`, the breakpoints the levels) here; the
//! relay with hysteresis, the backlash and the rate limiter (`modes`: their events are
//! located on the delayed input read from the history); the engine (`engine`: the delayed command, the stops on its own states);
//! a chain of several stages, and so a ring (on the driver of `modes`, the chain's first stage
//! fed by the delayed input: [`crate::time::chain`]'s *The delay*). The simulations
//! ([`crate::time::sim`]) and the exact periodic orbits ([`orbit`]: the history is part of the
//! state), their continuation and the attractors take a delayed loop.
//!
//! # Hazards
//!
//! - A crossing of `e` is looked for at 8 samples a step: two crossings of one breakpoint closer
//!   than a sample interval (a graze) are missed, as for the loop without a delay.
//! - At exactly a breakpoint at the start, the element is in its inner piece (saturation, dead
//!   zone) or high (relay) until `e` leaves it.

// Exact comparisons are intended: scheduled times are reached exactly.
#![allow(clippy::float_cmp)]

use crate::error::{Error, Result};
use crate::hybrid::{Control, HybridSettings, RunEnd};
use crate::nonlinearity::Element;
use crate::ode::{brent_root, DenseStep, Dop853, OdeSystem};
use crate::statics::StaticNonlinearity;
use crate::time::chain::delayed::DelayedChain;
use crate::time::element::{require_events, ElementMode, Model, Seg};
use crate::time::history::{InitialHistory, InputHistory};

/// Samples of `e` per step for its crossings of the breakpoints.
const CROSSING_SAMPLES: usize = 8;

/// How many breaking points a switch propagates to (`t_s + tau`, ..., `t_s + 3 tau`).
const BREAK_DEPTH: u8 = 3;

mod engine;
pub(crate) mod modes;
pub mod orbit;

/// Checks that `element` can be simulated with the delay `tau` (see the module docs): every
/// element can (the match makes a new kind of element decide), the delay must be finite and
/// `> 0`.
///
/// # Errors
///
/// [`Error::InvalidParameter`] naming `delay`.
pub fn check_element(element: &Element, tau: f64) -> Result<()> {
    if !(tau.is_finite() && tau > 0.0) {
        return Err(Error::invalid(
            "delay",
            tau,
            "must be a finite number of seconds > 0",
        ));
    }
    match element {
        Element::Static { .. } | Element::RateLimit { .. } | Element::Engine { .. } => Ok(()),
    }
}

/// Whether the element is one of the shaped ones ([`crate::time::shapes`]: one mode per piece).
fn is_shaped(element: &Element) -> bool {
    matches!(
        element,
        Element::Static {
            element: StaticNonlinearity::Table { .. }
                | StaticNonlinearity::Polynomial { .. }
                | StaticNonlinearity::ThreeLevelRelay { .. }
                | StaticNonlinearity::AsymmetricSaturation { .. },
        }
    )
}

/// Whether the element keeps a state of its own (the relay with hysteresis, backlash, rate
/// limiter: [`modes`]).
fn has_state(element: &Element) -> bool {
    matches!(
        element,
        Element::Static {
            element: StaticNonlinearity::RelayHysteresis { .. }
                | StaticNonlinearity::Backlash { .. },
        } | Element::RateLimit { .. }
    )
}

/// The switches of a delayed run: their times, the budget `max_events` and the guard against
/// chattering (more than 16 events at one time), as the undelayed drivers apply them.
#[derive(Debug, Clone)]
pub(crate) struct EventLog {
    max: usize,
    times: Vec<f64>,
    same_time: usize,
}

impl EventLog {
    fn new(max: usize) -> Self {
        Self {
            max,
            times: Vec::new(),
            same_time: 0,
        }
    }

    /// Records an event at `t`.
    ///
    /// # Errors
    ///
    /// [`Error::NoConvergence`] past the budget, [`Error::Numerical`] when chattering.
    fn push(&mut self, t: f64) -> Result<()> {
        if self.times.len() >= self.max {
            return Err(Error::NoConvergence {
                solver: "delayed loop driver",
                detail: format!("more than max_events = {} events by t = {t}", self.max),
            });
        }
        let last = self.times.last().copied().unwrap_or(f64::NEG_INFINITY);
        if t - last <= 8.0 * f64::EPSILON * t.abs().max(1.0) {
            self.same_time += 1;
            if self.same_time > 16 {
                return Err(Error::Numerical {
                    what: "delayed loop driver",
                    detail: format!("chattering: more than 16 events at t = {t}"),
                });
            }
        } else {
            self.same_time = 0;
        }
        self.times.push(t);
        Ok(())
    }

    fn times(&self) -> &[f64] {
        &self.times
    }
}

/// A run's history from `t0` on, with `e(t)` before it from `history` (`e0` the input at the
/// start), kept over the last `2 tau`.
fn fresh_history(history: &InitialHistory, e0: f64, t0: f64, tau: f64) -> InputHistory {
    let before = match history {
        InitialHistory::Hold => e0,
        InitialHistory::Constant(v) => *v,
        InitialHistory::Samples(s) => {
            return InputHistory::with_samples(t0, std::sync::Arc::new(s.clone()), 2.0 * tau)
        }
    };
    InputHistory::new(t0, before, 2.0 * tau)
}

/// The user's samples when a run starts afresh from them (not continuing a segment).
fn fresh_samples<'h>(
    carried: &Option<DelayState>,
    history: &'h InitialHistory,
) -> Option<&'h crate::initial_history::HistorySamples> {
    match (carried, history) {
        (None, InitialHistory::Samples(s)) => Some(s),
        _ => None,
    }
}

/// What happens at a scheduled time.
#[derive(Debug, Clone, Copy, PartialEq)]
enum What {
    /// The delayed input crosses a breakpoint: the element enters this mode.
    Switch(ElementMode),
    /// A breaking point of the delayed input (its depth: 1 right after a switch).
    Restart(u8),
}

/// A scheduled time.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sched {
    t: f64,
    what: What,
}

/// What a delayed run carries from one disturbance segment to the next: the history, the
/// scheduled switches and breaking points, the mode.
#[derive(Debug, Clone)]
pub(crate) struct DelayState {
    hist: InputHistory,
    queue: Vec<Sched>,
    mode: ElementMode,
}

/// The right-hand side of the delayed loop in one mode, for the memoryless elements (those
/// with a state and chains: `modes`; the engine: `engine`): the delayed input `w`, `w'` from
/// the history (from the left at the end `edge` of the step being taken), the element's output
/// from `w`, and `w'` as the rate of the element slot that carries `w`.
struct DelayedRhs<'a, const N: usize> {
    model: &'a Model<N>,
    mode: ElementMode,
    hist: &'a InputHistory,
    tau: f64,
    /// The end of the step being taken (`f64::INFINITY`: none).
    edge: f64,
}

impl<'a, const N: usize> DelayedRhs<'a, N> {
    /// The right-hand side of `model` in `mode` with the history `hist`, no step edge.
    fn new(model: &'a Model<N>, mode: ElementMode, hist: &'a InputHistory, tau: f64) -> Self {
        Self {
            model,
            mode,
            hist,
            tau,
            edge: f64::INFINITY,
        }
    }
}

impl<const N: usize> OdeSystem<N> for DelayedRhs<'_, N> {
    fn rhs(&self, t: f64, y: &[f64; N]) -> [f64; N] {
        let mut dy = [0.0; N];
        self.rhs_into(t, y, &mut dy);
        dy
    }

    #[inline]
    fn rhs_into(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        *dy = [0.0; N];
        let (w, wd) = self.hist.delayed(t, self.tau, self.edge);
        let u = self.model.output_of(self.mode, w, w);
        self.model.linear_rhs(y, u, dy);
        dy[N - 2] = wd;
    }

    #[inline]
    fn norm_len(&self) -> usize {
        self.model.norm_len
    }
}

/// The integrator's settings of a delayed run: steps of at most `tau` (the method of steps).
/// A delayed driver's integrator at `(t0, y)` in the mode of `state`, with its history, its steps
/// at most `tau` ([`capped`]).
fn integrator<const N: usize>(
    model: &Model<N>,
    state: &DelayState,
    tau: f64,
    t0: f64,
    y: [f64; N],
    settings: &HybridSettings,
) -> Result<Dop853<N>> {
    Dop853::new(
        &DelayedRhs::new(model, state.mode, &state.hist, tau),
        t0,
        y,
        capped(settings, tau),
    )
}

fn capped(settings: &HybridSettings, tau: f64) -> crate::ode::OdeSettings {
    let mut ode = settings.ode;
    ode.h_max = ode.h_max.min(tau);
    ode
}

impl DelayState {
    /// The state a run starts from at `t0`: `carried` (the previous disturbance segment's), or
    /// a fresh history from `history` (`e0` the input at the start) in the mode `init` gives
    /// from it; with the breaking point at `t0 + tau` (`e'` jumps at a start), and for the
    /// user's samples one at `t_i + tau` for each kink `t_i` inside `(-tau, 0)` (the delayed
    /// input's slope jumps there, as after a switch).
    fn begin(
        carried: Option<DelayState>,
        history: &InitialHistory,
        (e0, t0, tau): (f64, f64, f64),
        init: impl FnOnce(&InputHistory) -> ElementMode,
    ) -> Self {
        let kinks = fresh_samples(&carried, history).map(|s| s.kinks(-tau, 0.0));
        let mut state = carried.unwrap_or_else(|| {
            let hist = fresh_history(history, e0, t0, tau);
            DelayState {
                mode: init(&hist),
                hist,
                queue: Vec::new(),
            }
        });
        schedule(&mut state.queue, t0 + tau, What::Restart(1));
        for k in kinks.unwrap_or_default() {
            schedule(&mut state.queue, t0 + k + tau, What::Restart(1));
        }
        state
    }

    /// Takes what is scheduled at or before `now` off the queue: the breaking points propagate
    /// `tau` later (to [`BREAK_DEPTH`]); the switches due are returned, in order.
    fn due(&mut self, now: f64, tau: f64) -> Option<Vec<ElementMode>> {
        let due = self.queue.partition_point(|s| s.t <= now);
        if due == 0 {
            return None;
        }
        let items: Vec<Sched> = self.queue.drain(..due).collect();
        let mut switches = Vec::new();
        for s in items {
            match s.what {
                What::Switch(mode) => switches.push(mode),
                What::Restart(d) if d < BREAK_DEPTH => {
                    schedule(&mut self.queue, now + tau, What::Restart(d + 1));
                }
                What::Restart(_) => {}
            }
        }
        Some(switches)
    }
}

/// The breakpoints of the element's input: `(level, mode entered rising, mode entered falling)`.
fn levels(el: &Element) -> Vec<(f64, ElementMode, ElementMode)> {
    use ElementMode as M;
    match el {
        Element::Static {
            element:
                StaticNonlinearity::Saturation { breakpoint: d, .. }
                | StaticNonlinearity::DeadZone { half_width: d, .. },
        } => vec![(*d, M::Upper, M::Inner), (-*d, M::Inner, M::Lower)],
        Element::Static {
            element: StaticNonlinearity::Relay { .. },
        } => vec![(0.0, M::High, M::Low)],
        // The shaped elements: piece `i` below the breakpoint `x[i]`, `i + 1` above it (the
        // polynomial has no pieces).
        Element::Static { element } if is_shaped(el) => element
            .pieces()
            .map(|p| {
                (0..p.n)
                    .map(|i| (p.x[i], M::Piece((i + 1) as u8), M::Piece(i as u8)))
                    .collect()
            })
            .unwrap_or_default(),
        _ => Vec::new(),
    }
}

/// The element's mode for the input value `w` (see the module docs for a value on a breakpoint).
fn mode_of(element: &Element, w: f64) -> ElementMode {
    use ElementMode as M;
    match element {
        Element::Static {
            element:
                StaticNonlinearity::Saturation { breakpoint: d, .. }
                | StaticNonlinearity::DeadZone { half_width: d, .. },
        } => {
            if w > *d {
                M::Upper
            } else if w < -*d {
                M::Lower
            } else {
                M::Inner
            }
        }
        Element::Static {
            element: StaticNonlinearity::Relay { .. },
        } => {
            if w < 0.0 {
                M::Low
            } else {
                M::High
            }
        }
        Element::Static { element: st } if is_shaped(element) => {
            st.pieces().map_or(M::Inner, |p| M::Piece(p.index(w) as u8))
        }
        _ => M::Inner,
    }
}

/// Where a delayed driver of each kind starts: `(model, tau, history, t0, y0, settings,
/// carried)`, the loop, its delay and initial history, the time and state, the settings, and
/// the previous disturbance segment's state when the run continues one.
struct Start<'a, 'h, const N: usize>(
    &'a Model<N>,
    f64,
    &'h InitialHistory,
    f64,
    [f64; N],
    HybridSettings,
    Option<DelayState>,
);

/// The driver of a loop with a delay (see the module docs): one for each kind of element.
pub(crate) enum DelayedDriver<'a, const N: usize> {
    /// The memoryless elements.
    Static(StaticDriver<'a, N>),
    /// The elements with a state ([`modes`]).
    Modes(modes::ModesDriver<modes::Stateful<'a, N>, N>),
    /// The engine ([`engine`]).
    Engine(engine::EngineDriver<'a, N>),
    /// A chain of more than one stage ([`crate::time::chain`], on the driver of [`modes`]).
    Chain(modes::ModesDriver<DelayedChain<'a, N>, N>),
}

impl<'a, const N: usize> DelayedDriver<'a, N> {
    /// A driver at `(t0, y0)`, continuing `carried` (the previous disturbance segment's run) or
    /// starting a run with the loop's initial history.
    pub(crate) fn new(
        model: &'a Model<N>,
        t0: f64,
        y0: [f64; N],
        settings: HybridSettings,
        carried: Option<DelayState>,
    ) -> Result<Self> {
        let delay = model
            .delay
            .as_ref()
            .ok_or_else(|| Error::invalid("delay", 0.0, "must be > 0 for the delayed driver"))?;
        check_element(&model.element, delay.tau)?;
        require_events(&settings)?;
        let start = Start(model, delay.tau, &delay.history, t0, y0, settings, carried);
        if let Some(c) = model.chain_model()? {
            let sys = DelayedChain::new(model, c)?;
            return Ok(DelayedDriver::Chain(modes::ModesDriver::new(sys, start)?));
        }
        Ok(if let Element::Engine { .. } = model.element {
            DelayedDriver::Engine(engine::EngineDriver::new(start)?)
        } else if has_state(&model.element) {
            DelayedDriver::Modes(modes::ModesDriver::new(modes::Stateful(model), start)?)
        } else {
            DelayedDriver::Static(StaticDriver::new(start)?)
        })
    }

    /// Current state.
    pub(crate) fn state(&self) -> [f64; N] {
        match self {
            DelayedDriver::Static(d) => d.state(),
            DelayedDriver::Modes(d) => d.state(),
            DelayedDriver::Engine(d) => d.state(),
            DelayedDriver::Chain(d) => d.state(),
        }
    }

    /// Current time.
    pub(crate) fn t(&self) -> f64 {
        match self {
            DelayedDriver::Static(d) => d.t(),
            DelayedDriver::Modes(d) => d.t(),
            DelayedDriver::Engine(d) => d.t(),
            DelayedDriver::Chain(d) => d.t(),
        }
    }

    /// Accepted steps so far.
    pub(crate) fn steps(&self) -> usize {
        match self {
            DelayedDriver::Static(d) => d.steps(),
            DelayedDriver::Modes(d) => d.steps(),
            DelayedDriver::Engine(d) => d.steps(),
            DelayedDriver::Chain(d) => d.steps(),
        }
    }

    /// Times of every switch (the engine: every stop event) so far.
    pub(crate) fn event_times(&self) -> Vec<f64> {
        match self {
            DelayedDriver::Static(d) => d.event_times().to_vec(),
            DelayedDriver::Modes(d) => d.event_times().to_vec(),
            DelayedDriver::Engine(d) => d.event_times(),
            DelayedDriver::Chain(d) => d.event_times().to_vec(),
        }
    }

    /// The engine's impacts, touches and releases so far (none for other elements).
    pub(crate) fn stop_events(&self) -> crate::time::measure::StopEvents {
        match self {
            DelayedDriver::Engine(d) => d.stop_events(),
            DelayedDriver::Chain(d) => d.sys.stop_events(),
            _ => crate::time::measure::StopEvents::default(),
        }
    }

    /// What the next disturbance segment continues.
    pub(crate) fn into_state(self) -> DelayState {
        match self {
            DelayedDriver::Static(d) => d.into_state(),
            DelayedDriver::Modes(d) => d.into_state(),
            DelayedDriver::Engine(d) => d.into_state(),
            DelayedDriver::Chain(d) => d.into_state(),
        }
    }

    /// Integrates to `t_end`, showing every step to `observer` (which may stop the run).
    pub(crate) fn run<O>(&mut self, t_end: f64, observer: O) -> Result<RunEnd>
    where
        O: FnMut(&Seg<N>) -> Control,
    {
        match self {
            DelayedDriver::Static(d) => d.run(t_end, observer),
            DelayedDriver::Modes(d) => d.run(t_end, observer),
            DelayedDriver::Engine(d) => d.run(t_end, observer),
            DelayedDriver::Chain(d) => d.run(t_end, observer),
        }
    }
}

/// The driver of a loop with a memoryless element and a delay (see the module docs).
pub(crate) struct StaticDriver<'a, const N: usize> {
    model: &'a Model<N>,
    tau: f64,
    ode: Dop853<N>,
    state: DelayState,
    levels: Vec<(f64, ElementMode, ElementMode)>,
    events: EventLog,
}

impl<'a, const N: usize> StaticDriver<'a, N> {
    /// A driver at `(t0, y0)`, continuing `carried` (the previous disturbance segment's run) or
    /// starting a run with the loop's initial history.
    fn new(start: Start<'a, '_, N>) -> Result<Self> {
        let Start(model, tau, history, t0, y0, settings, carried) = start;
        let e0 = model.e(&y0);
        let levels = levels(&model.element);
        let samples = fresh_samples(&carried, history);
        let mut state = DelayState::begin(carried, history, (e0, t0, tau), |h| {
            mode_of(&model.element, h.eval(t0 - tau).0)
        });
        // The user's history crosses breakpoints before the start: each crossing `t*` is a
        // switch at `t* + tau` (exact on the samples' linear segments).
        if let Some(s) = samples {
            let mut found: Vec<(f64, ElementMode)> = Vec::new();
            for &(l, up, down) in &levels {
                for (tc, rising) in s.crossings(l, -tau, 0.0) {
                    found.push((t0 + tc + tau, if rising { up } else { down }));
                }
            }
            found.sort_by(|a, b| a.0.total_cmp(&b.0));
            for (t, mode) in found {
                schedule(&mut state.queue, t, What::Switch(mode));
            }
        }
        // The input just before `t0` and at `t0`: a jump across a breakpoint is a crossing at
        // `t0`, and `e'` jumps there in any case (the breaking point at `t0 + tau`, scheduled).
        let prev = state.hist.last();
        for &(l, up, down) in &levels {
            if prev < l && e0 >= l {
                schedule(&mut state.queue, t0 + tau, What::Switch(up));
            } else if prev > l && e0 <= l {
                schedule(&mut state.queue, t0 + tau, What::Switch(down));
            }
        }
        let mut y = y0;
        y[N - 2] = state.hist.eval(t0 - tau).0;
        let ode = integrator(model, &state, tau, t0, y, &settings)?;
        Ok(Self {
            model,
            tau,
            ode,
            state,
            levels,
            events: EventLog::new(settings.max_events),
        })
    }

    /// Current state.
    pub(crate) fn state(&self) -> [f64; N] {
        *self.ode.y()
    }

    /// Current time.
    pub(crate) fn t(&self) -> f64 {
        self.ode.t()
    }

    /// Accepted steps so far.
    pub(crate) fn steps(&self) -> usize {
        self.ode.stats().accepted
    }

    /// Times of every switch so far.
    pub(crate) fn event_times(&self) -> &[f64] {
        self.events.times()
    }

    /// What the next disturbance segment continues.
    pub(crate) fn into_state(self) -> DelayState {
        self.state
    }

    /// Applies everything scheduled at or before the current time, and restarts the integrator
    /// if anything was.
    fn apply_due(&mut self) -> Result<()> {
        let now = self.ode.t();
        let Some(switches) = self.state.due(now, self.tau) else {
            return Ok(());
        };
        for mode in switches {
            self.events.push(now)?;
            self.state.mode = mode;
            schedule(&mut self.state.queue, now + self.tau, What::Restart(1));
        }
        let mut y = *self.ode.y();
        y[N - 2] = self.state.hist.eval(now - self.tau).0;
        self.ode.restart(
            &DelayedRhs::new(self.model, self.state.mode, &self.state.hist, self.tau),
            now,
            y,
        )
    }

    /// Schedules the switches of the crossings of `e` through the breakpoints inside `step`.
    fn crossings(&mut self, step: &DenseStep<N>) {
        let model = self.model;
        let m = CROSSING_SAMPLES;
        let h = step.t1 - step.t0;
        let ts: Vec<f64> = (0..=m)
            .map(|k| match k {
                0 => step.t0,
                k if k == m => step.t1,
                k => step.t0 + h * k as f64 / m as f64,
            })
            .collect();
        let es: Vec<f64> = ts
            .iter()
            .enumerate()
            .map(|(k, &t)| match k {
                0 => model.e(&step.y0),
                k if k == m => model.e(&step.y1),
                _ => model.e(&step.eval(t)),
            })
            .collect();
        let mut found: Vec<(f64, ElementMode)> = Vec::new();
        for &(l, up, down) in &self.levels {
            for k in 0..m {
                let (ga, gb) = (es[k] - l, es[k + 1] - l);
                let mode = if ga < 0.0 && gb >= 0.0 {
                    up
                } else if ga > 0.0 && gb <= 0.0 {
                    down
                } else {
                    continue;
                };
                let g = |t: f64| model.e(&step.eval(t)) - l;
                let tc = if gb == 0.0 {
                    ts[k + 1]
                } else {
                    brent_root(g, ts[k], ts[k + 1], ga, gb)
                };
                found.push((tc, mode));
            }
        }
        found.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (tc, mode) in found {
            schedule(&mut self.state.queue, tc + self.tau, What::Switch(mode));
        }
    }

    /// Integrates to `t_end`, showing every step to `observer` (which may stop the run).
    pub(crate) fn run<O>(&mut self, t_end: f64, mut observer: O) -> Result<RunEnd>
    where
        O: FnMut(&Seg<N>) -> Control,
    {
        let mut step = DenseStep::zeroed();
        while self.ode.t() < t_end {
            self.apply_due()?;
            let target = self.state.queue.first().map_or(t_end, |s| s.t.min(t_end));
            let mode = self.state.mode;
            self.ode.step_into(
                &DelayedRhs::new(self.model, mode, &self.state.hist, self.tau),
                target,
                &mut step,
            )?;
            self.crossings(&step);
            let model = self.model;
            self.state.hist.push(
                &step,
                step.t0,
                step.t1,
                |y| model.e_linear(y),
                model.e_offset(),
            );
            let control = observer(&Seg {
                t0: step.t0,
                t1: step.t1,
                mode,
                step: &step,
            });
            if control == Control::Stop {
                return Ok(RunEnd::StoppedByObserver);
            }
        }
        self.apply_due()?;
        Ok(RunEnd::ReachedEnd)
    }
}

/// Inserts `what` at `t`, keeping the queue in time order (after what is already at `t`).
fn schedule(queue: &mut Vec<Sched>, t: f64, what: What) {
    let i = queue.partition_point(|s| s.t <= t);
    queue.insert(i, Sched { t, what });
}
