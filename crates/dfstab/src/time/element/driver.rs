//! The event-driven driver of [`Model`]: [`Switching`], the event loop of a loop integrated
//! mode by mode ([`Switched`]: the non-engine elements here, a chain's stages in
//! [`crate::time::chain::driver`]), and [`Runner`], which chooses it, [`HybridDriver`] for the
//! engine or the delayed driver.

use super::{ElementMode, Model};
use crate::error::{Error, Result};
use crate::hybrid::{Control, HybridDriver, HybridSettings, RunEnd};
use crate::labels::EventKind;
use crate::nonlinearity::Element;
use crate::ode::{locate_first_event, DenseStep, Dop853, EventSettings, OdeSystem};
use crate::time::chain::driver::{chain_driver, ChainDriver};
use crate::time::delayed::{DelayState, DelayedDriver};
use crate::time::measure::StopEvents;

/// The right-hand side of a non-engine loop in one mode.
struct ModeRhs<'a, const N: usize> {
    model: &'a Model<N>,
    mode: ElementMode,
}

impl<const N: usize> OdeSystem<N> for ModeRhs<'_, N> {
    #[inline]
    fn rhs(&self, _t: f64, y: &[f64; N]) -> [f64; N] {
        self.model.rhs_mode(self.mode, y)
    }

    #[inline]
    fn rhs_into(&self, _t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        self.model.rhs_mode_into(self.mode, y, dy);
    }

    #[inline]
    fn norm_len(&self) -> usize {
        self.model.norm_len
    }
}

/// One accepted step, or its part before an event, as shown to an observer.
pub(crate) struct Seg<'a, const N: usize> {
    pub(crate) t0: f64,
    pub(crate) t1: f64,
    pub(crate) mode: ElementMode,
    pub(crate) step: &'a DenseStep<N>,
}

/// A loop integrated mode by mode: within a mode a smooth flow, between modes events located
/// on the dense output, where the state is reset (what [`Switching`] drives).
pub(crate) trait Switched<const N: usize> {
    /// The regime: the element's mode, or every stage's of a chain.
    type Mode: Copy;
    /// What an event enters.
    type To: Copy;
    /// The mode of a start at `y` (which it may settle onto the mode's surfaces).
    fn initial(&self, y: &mut [f64; N]) -> Result<Self::Mode>;
    /// The right-hand side in `mode`.
    fn flow(&self, mode: Self::Mode) -> impl OdeSystem<N> + '_;
    /// The first event of `step` in `mode`: its time and what it enters.
    fn first_event(
        &self,
        mode: Self::Mode,
        step: &DenseStep<N>,
        settings: &EventSettings,
    ) -> Option<(f64, Self::To)>;
    /// Enters `to` from `mode` at `(t, y)`, resetting `y`; the new mode.
    fn enter(
        &mut self,
        mode: Self::Mode,
        to: Self::To,
        y: &mut [f64; N],
        t: f64,
    ) -> Result<Self::Mode>;
    /// The mode as an observer sees it.
    fn shown(mode: Self::Mode) -> ElementMode;
}

/// The event-driven driver of a [`Switched`] loop: steps in the current mode, cuts a step at
/// its first event, shows the piece before it to the observer, enters the new mode and
/// restarts the integrator there (the event budget and the chattering guard of
/// [`EventGuard`]).
pub(crate) struct Switching<S: Switched<N>, const N: usize> {
    /// The loop.
    pub(crate) sys: S,
    ode: Dop853<N>,
    mode: S::Mode,
    settings: HybridSettings,
    event_times: Vec<f64>,
    /// The driver's name and the events it allows at one time ([`EventGuard::new`]).
    guard: (&'static str, usize),
}

/// The single element of a loop as a [`Switched`] loop.
pub(crate) struct Single<'a, const N: usize>(&'a Model<N>);

impl<const N: usize> Switched<N> for Single<'_, N> {
    type Mode = ElementMode;
    type To = ElementMode;

    fn initial(&self, y: &mut [f64; N]) -> Result<ElementMode> {
        self.0.initial_mode(y)
    }

    fn flow(&self, mode: ElementMode) -> impl OdeSystem<N> + '_ {
        ModeRhs {
            model: self.0,
            mode,
        }
    }

    fn first_event(
        &self,
        mode: ElementMode,
        step: &DenseStep<N>,
        settings: &EventSettings,
    ) -> Option<(f64, ElementMode)> {
        let model = self.0;
        let (tr, k) = model.transitions(mode);
        if k == 0 {
            return None;
        }
        let dirs = [tr[0].1, tr[1].1];
        locate_first_event(
            step,
            &dirs[..k],
            |i, _t, y: &[f64; N]| model.event_value(tr[i].0, mode, y),
            settings,
        )
        .map(|h| (h.t, tr[h.index].2))
    }

    fn enter(
        &mut self,
        mode: ElementMode,
        to: ElementMode,
        y: &mut [f64; N],
        t: f64,
    ) -> Result<ElementMode> {
        self.0.enter(mode, to, y, t)
    }

    fn shown(mode: ElementMode) -> ElementMode {
        mode
    }
}

/// The driver of the non-engine elements.
pub(crate) type ModeDriver<'a, const N: usize> = Switching<Single<'a, N>, N>;

/// The driver of a loop: [`HybridDriver`] for the engine, [`ModeDriver`] for the others.
pub(crate) enum Runner<'a, const N: usize> {
    Engine(HybridDriver<'a, Model<N>, N>),
    Modes(ModeDriver<'a, N>),
    /// A loop with a delay ([`crate::time::delayed`]).
    Delayed(DelayedDriver<'a, N>),
    /// A loop whose nonlinearity is a chain of more than one stage ([`crate::time::chain`]).
    Chain(ChainDriver<'a, N>),
}

impl<'a, const N: usize> Runner<'a, N> {
    /// A driver at `(t0, y0)`; the mode follows from the state.
    pub(crate) fn new(
        model: &'a Model<N>,
        t0: f64,
        y0: [f64; N],
        settings: HybridSettings,
    ) -> Result<Self> {
        if let Some(d) = &model.delay {
            return Err(Error::invalid(
                "delay",
                d.tau,
                "is taken by simulations and periodic orbits (through the delayed driver); \
                 a run of a delayed loop starts through Runner::continuing",
            ));
        }
        if let Some(c) = model.chain_model()? {
            return Ok(Runner::Chain(chain_driver(model, c, t0, y0, settings)?));
        }
        if let Element::Engine { .. } = model.element {
            return Ok(Runner::Engine(HybridDriver::new(model, t0, y0, settings)?));
        }
        Ok(Runner::Modes(Switching::new(
            Single(model),
            t0,
            y0,
            settings,
            ("loop driver", 16),
        )?))
    }

    /// [`Runner::new`], or for a loop with a delay its driver, continuing `carried` (the
    /// previous disturbance segment of the run) when given.
    pub(crate) fn continuing(
        model: &'a Model<N>,
        t0: f64,
        y0: [f64; N],
        settings: HybridSettings,
        carried: Option<DelayState>,
    ) -> Result<Self> {
        if model.delay.is_some() {
            return Ok(Runner::Delayed(DelayedDriver::new(
                model, t0, y0, settings, carried,
            )?));
        }
        Self::new(model, t0, y0, settings)
    }

    /// What a delayed run's next segment continues (`None` without a delay).
    pub(crate) fn into_delay_state(self) -> Option<DelayState> {
        match self {
            Runner::Delayed(d) => Some(d.into_state()),
            _ => None,
        }
    }

    /// Current state.
    pub(crate) fn state(&self) -> [f64; N] {
        match self {
            Runner::Engine(d) => d.state(),
            Runner::Modes(d) => d.state(),
            Runner::Delayed(d) => d.state(),
            Runner::Chain(d) => d.state(),
        }
    }

    /// Current time.
    pub(crate) fn t(&self) -> f64 {
        match self {
            Runner::Engine(d) => d.t(),
            Runner::Modes(d) => d.t(),
            Runner::Delayed(d) => d.t(),
            Runner::Chain(d) => d.t(),
        }
    }

    /// Accepted steps so far.
    pub(crate) fn steps(&self) -> usize {
        match self {
            Runner::Engine(d) => d.counts().ode.accepted,
            Runner::Modes(d) => d.steps(),
            Runner::Delayed(d) => d.steps(),
            Runner::Chain(d) => d.steps(),
        }
    }

    /// The engine's impacts, touches and releases so far (none for other elements).
    pub(crate) fn stop_events(&self) -> StopEvents {
        match self {
            Runner::Engine(d) => {
                let c = d.counts();
                StopEvents {
                    impacts: c.impacts,
                    touches: c.touches,
                    releases: c.releases,
                }
            }
            Runner::Delayed(d) => d.stop_events(),
            Runner::Modes(_) => StopEvents::default(),
            Runner::Chain(d) => d.stop_events_before(f64::INFINITY),
        }
    }

    /// The engine's impacts, touches and releases before `t`.
    pub(crate) fn stop_events_before(&self, t: f64) -> StopEvents {
        let mut ev = StopEvents::default();
        if let Runner::Chain(d) = self {
            return d.stop_events_before(t);
        }
        if let Runner::Engine(d) = self {
            for e in d.events().iter().filter(|e| e.t < t) {
                match e.kind {
                    EventKind::Arrive => ev.impacts += 1,
                    EventKind::Touch => ev.touches += 1,
                    EventKind::Release => ev.releases += 1,
                }
            }
        }
        ev
    }

    /// Times of every event so far.
    pub(crate) fn event_times(&self) -> Vec<f64> {
        match self {
            Runner::Engine(d) => d.events().iter().map(|e| e.t).collect(),
            Runner::Modes(d) => d.event_times(),
            Runner::Delayed(d) => d.event_times(),
            Runner::Chain(d) => d.event_times(),
        }
    }

    /// Integrates to `t_end`, showing every piece to `observer` (which may stop the run).
    pub(crate) fn run<O>(&mut self, t_end: f64, mut observer: O) -> Result<RunEnd>
    where
        O: FnMut(&Seg<N>) -> Control,
    {
        match self {
            Runner::Engine(d) => d.run(t_end, |p| {
                observer(&Seg {
                    t0: p.t0,
                    t1: p.t1,
                    mode: ElementMode::Engine(p.mode),
                    step: p.step,
                })
            }),
            Runner::Modes(d) => d.run(t_end, observer),
            Runner::Delayed(d) => d.run(t_end, observer),
            Runner::Chain(d) => d.run(t_end, observer),
        }
    }
}

impl<S: Switched<N>, const N: usize> Switching<S, N> {
    /// A driver of `sys` at `(t0, y0)`; the mode follows from the state. `guard`: the driver's
    /// name and the events it allows at one time ([`EventGuard::new`]).
    pub(crate) fn new(
        sys: S,
        t0: f64,
        y0: [f64; N],
        settings: HybridSettings,
        guard: (&'static str, usize),
    ) -> Result<Self> {
        require_events(&settings)?;
        let mut y = y0;
        let mode = sys.initial(&mut y)?;
        let ode = Dop853::new(&sys.flow(mode), t0, y, settings.ode)?;
        Ok(Switching {
            sys,
            ode,
            mode,
            settings,
            event_times: Vec::new(),
            guard,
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

    /// Times of every event so far.
    pub(crate) fn event_times(&self) -> Vec<f64> {
        self.event_times.clone()
    }

    /// Integrates to `t_end`, showing every piece to `observer` (which may stop the run).
    pub(crate) fn run<O>(&mut self, t_end: f64, mut observer: O) -> Result<RunEnd>
    where
        O: FnMut(&Seg<N>) -> Control,
    {
        let mut guard = EventGuard::new(self.guard.0, self.guard.1);
        // One interpolant, refilled by every step (as in `HybridDriver::run`).
        let mut step = DenseStep::zeroed();
        while self.ode.t() < t_end {
            let mode = self.mode;
            self.ode.step_into(&self.sys.flow(mode), t_end, &mut step)?;
            let st = &step;
            let hit = self.sys.first_event(mode, st, &self.settings.events);
            let t1 = hit.map_or(st.t1, |h| h.0);
            let control = if t1 > st.t0 {
                observer(&Seg {
                    t0: st.t0,
                    t1,
                    mode: S::shown(mode),
                    step: st,
                })
            } else {
                Control::Continue
            };
            if let Some((t, to)) = hit {
                guard.check(t, self.event_times.len(), self.settings.max_events)?;
                self.event_times.push(t);
                let mut y = st.eval(t);
                self.mode = self.sys.enter(mode, to, &mut y, t)?;
                self.ode.restart(&self.sys.flow(self.mode), t, y)?;
            }
            if control == Control::Stop {
                return Ok(RunEnd::StoppedByObserver);
            }
        }
        Ok(RunEnd::ReachedEnd)
    }
}

/// Refuses an event budget of 0 (the start of every event-driven driver of the general loop:
/// [`Switching`]'s and the delayed one, [`crate::time::delayed`]).
///
/// # Errors
///
/// [`Error::InvalidParameter`] naming `max_events`.
pub(crate) fn require_events(settings: &HybridSettings) -> Result<()> {
    if settings.max_events == 0 {
        return Err(Error::invalid("max_events", 0.0, "must be >= 1"));
    }
    Ok(())
}

/// A driver's event budget and chattering guard ([`Switching`]: the element's driver and the
/// chain's, [`crate::time::chain::driver`]).
struct EventGuard {
    what: &'static str,
    max_same_time: usize,
    same_time: usize,
    last_event: f64,
}

impl EventGuard {
    /// A guard for the driver named `what` that allows `max_same_time` events at one time.
    fn new(what: &'static str, max_same_time: usize) -> Self {
        EventGuard {
            what,
            max_same_time,
            same_time: 0,
            last_event: f64::NEG_INFINITY,
        }
    }

    /// Checks an event at `t` after `count` events so far.
    ///
    /// # Errors
    ///
    /// [`Error::NoConvergence`] at `max_events` events; [`Error::Numerical`] (chattering) at more
    /// than `max_same_time` events at one time.
    fn check(&mut self, t: f64, count: usize, max_events: usize) -> Result<()> {
        if count >= max_events {
            return Err(Error::NoConvergence {
                solver: self.what,
                detail: format!("more than max_events = {max_events} events by t = {t}"),
            });
        }
        if t - self.last_event <= 8.0 * f64::EPSILON * t.abs().max(1.0) {
            self.same_time += 1;
            if self.same_time > self.max_same_time {
                return Err(Error::Numerical {
                    what: self.what,
                    detail: format!(
                        "chattering: more than {} events at t = {t}",
                        self.max_same_time
                    ),
                });
            }
        } else {
            self.same_time = 0;
        }
        self.last_event = t;
        Ok(())
    }
}
