//! The control engine in the delayed time domain: the delay sits between the autopilot's
//! output and the engine command, `beta_c(t) = e(t - tau)`.
//!
//! # Method
//!
//! The engine's states are driven by the delayed command read from the history's dense output
//! ([`crate::time::history`]); its stops are events on its own states, handled by the
//! undelayed loop's [`HybridDriver`] unchanged (impact, dwell, release: eqs. (3)-(4)), on an
//! [`EngineSystem`] whose command is the history's value at `t - tau`. The steps are at most
//! `tau` long (the method of steps), and every accepted piece is appended to the history.
//!
//! Breaking points: an impact or a release at `t_s` kinks `u = sin(beta)` (the rate is reset),
//! so the command is not smooth at `t_s + tau` (and, less, at `t_s + 2 tau`, ...). The driver
//! stops there and restarts ([`HybridDriver::reset`], which also settles a dwell whose command
//! has jumped: a constant history other than the start, or a disturbance's step, reaches the
//! engine `tau` later as a jump of its command).

use std::cell::{Cell, RefCell};

use super::{capped, DelayState, Start};
use crate::error::Result;
use crate::hybrid::{Control, EngineSystem, HybridDriver, HybridSettings, Mode, RunEnd};
use crate::labels::EventKind;
use crate::time::element::{ElementMode, Model, Seg};
use crate::time::history::InputHistory;
use crate::time::measure::StopEvents;

/// The loop's engine with the delayed command.
struct Sys<'a, const N: usize> {
    model: &'a Model<N>,
    hist: RefCell<InputHistory>,
    tau: f64,
    /// The end of the run being taken (a breaking point): the command from the left there.
    edge: Cell<f64>,
}

impl<const N: usize> EngineSystem<N> for Sys<'_, N> {
    const BETA: usize = N - 2;
    const BETA_DOT: usize = N - 1;
    fn wn(&self) -> f64 {
        self.model.wn()
    }
    fn xi(&self) -> f64 {
        self.model.xi()
    }
    fn beta_limit(&self) -> f64 {
        self.model.beta_limit
    }
    #[inline]
    fn beta_command(&self, t: f64, _y: &[f64; N]) -> f64 {
        self.hist.borrow().delayed(t, self.tau, self.edge.get()).0
    }
    #[inline]
    fn other_rhs(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        self.model.other_rhs(t, y, dy);
    }
}

/// The driver of a delayed engine loop (module docs).
pub(crate) struct EngineDriver<'a, const N: usize> {
    model: &'a Model<N>,
    tau: f64,
    t: f64,
    y: [f64; N],
    settings: HybridSettings,
    state: DelayState,
    steps: usize,
    events: Vec<(f64, EventKind)>,
}

impl<'a, const N: usize> EngineDriver<'a, N> {
    /// A driver at `(t0, y0)`, continuing `carried` or starting with the loop's history.
    pub(super) fn new(start: Start<'a, '_, N>) -> Result<Self> {
        let Start(model, tau, history, t0, y0, settings, carried) = start;
        let state = DelayState::begin(carried, history, (model.e(&y0), t0, tau), |_| {
            ElementMode::Engine(Mode::Free)
        });
        let mut settings = settings;
        settings.ode = capped(&settings, tau);
        // The checks of the engine and of the start, once.
        let sys = Sys {
            model,
            hist: RefCell::new(state.hist.clone()),
            tau,
            edge: Cell::new(f64::INFINITY),
        };
        HybridDriver::new(&sys, t0, y0, settings)?;
        Ok(Self {
            model,
            tau,
            t: t0,
            y: y0,
            settings,
            state,
            steps: 0,
            events: Vec::new(),
        })
    }

    pub(super) fn state(&self) -> [f64; N] {
        self.y
    }

    pub(super) fn t(&self) -> f64 {
        self.t
    }

    pub(super) fn steps(&self) -> usize {
        self.steps
    }

    /// Times of every stop event so far.
    pub(super) fn event_times(&self) -> Vec<f64> {
        self.events.iter().map(|e| e.0).collect()
    }

    /// The impacts, touches and releases so far.
    pub(super) fn stop_events(&self) -> StopEvents {
        let mut ev = StopEvents::default();
        for (_, k) in &self.events {
            match k {
                EventKind::Arrive => ev.impacts += 1,
                EventKind::Touch => ev.touches += 1,
                EventKind::Release => ev.releases += 1,
            }
        }
        ev
    }

    pub(super) fn into_state(self) -> DelayState {
        self.state
    }

    /// Integrates to `t_end`, showing every piece to `observer` (which may stop the run).
    pub(super) fn run<O>(&mut self, t_end: f64, mut observer: O) -> Result<RunEnd>
    where
        O: FnMut(&Seg<N>) -> Control,
    {
        let placeholder = InputHistory::new(0.0, 0.0, 0.0);
        let sys = Sys {
            model: self.model,
            hist: RefCell::new(std::mem::replace(&mut self.state.hist, placeholder)),
            tau: self.tau,
            edge: Cell::new(f64::INFINITY),
        };
        let out = self.run_with(&sys, t_end, &mut observer);
        self.state.hist = sys.hist.into_inner();
        out
    }

    fn run_with<O>(&mut self, sys: &Sys<'_, N>, t_end: f64, observer: &mut O) -> Result<RunEnd>
    where
        O: FnMut(&Seg<N>) -> Control,
    {
        let model = self.model;
        let mut drv = HybridDriver::new(sys, self.t, self.y, self.settings)?;
        let mut end = RunEnd::ReachedEnd;
        loop {
            let now = drv.t();
            if self.state.due(now, self.tau).is_some() {
                self.collect(&drv);
                sys.edge.set(f64::INFINITY);
                let was = drv.mode();
                drv.reset(now, drv.state())?;
                // A dwell the command's jump has ended is a release.
                if was != Mode::Free && drv.mode() == Mode::Free {
                    self.events.push((now, EventKind::Release));
                }
            }
            if now >= t_end {
                break;
            }
            let target = self.state.queue.first().map_or(t_end, |s| s.t.min(t_end));
            let before = drv.events().len();
            sys.edge.set(target);
            let r = drv.run(target, |p| {
                sys.hist.borrow_mut().push(
                    p.step,
                    p.t0,
                    p.t1,
                    |y| model.e_linear(y),
                    model.e_offset(),
                );
                observer(&Seg {
                    t0: p.t0,
                    t1: p.t1,
                    mode: ElementMode::Engine(p.mode),
                    step: p.step,
                })
            })?;
            for ev in &drv.events()[before..] {
                super::schedule(
                    &mut self.state.queue,
                    ev.t + self.tau,
                    super::What::Restart(1),
                );
            }
            if r == RunEnd::StoppedByObserver {
                end = r;
                break;
            }
        }
        self.collect(&drv);
        self.t = drv.t();
        self.y = drv.state();
        self.state.mode = ElementMode::Engine(drv.mode());
        Ok(end)
    }

    /// Adds the driver's events and steps (before a reset clears them).
    fn collect(&mut self, drv: &HybridDriver<'_, Sys<'_, N>, N>) {
        self.events
            .extend(drv.events().iter().map(|e| (e.t, e.kind)));
        self.steps += drv.counts().ode.accepted;
    }
}
