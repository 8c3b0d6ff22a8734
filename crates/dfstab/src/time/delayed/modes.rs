//! The elements with a state of their own in the delayed time domain: the relay with
//! hysteresis, the backlash and the rate limiter, driven by the delayed input `w(t) = e(t - tau)`.
//!
//! # Method
//!
//! The element's state (the hysteresis level, the backlash's or the rate limiter's output `u`)
//! is in the first element slot, as without a delay; `w` and `w'` are read from the history's
//! dense output ([`crate::time::history`]) at `t - tau`, which the steps of at most `tau` have
//! recorded already (the method of steps). The modes and their events are those of
//! [`crate::time::element`] with `w` in place of `e`: an event function is evaluated at the
//! dense output's state and at `w(t)`, `w'(t)` of the same time, located by
//! [`locate_first_event`] (samples, then Brent) and the integrator restarted there. The state
//! is set to the element's output exactly at every switch (the output is continuous), so
//! the reported `u` (the state, [`Model::output_of`] with a delay) is the output.
//!
//! Breaking points: a switch at `t_s` kinks or jumps `u`, so `w` is not smooth at `t_s + tau`
//! (and, less, at `t_s + 2 tau`, ...): the integrator is restarted there, as for the memoryless
//! elements ([`super`]). A jump of `w` (a constant history other than the start, a disturbance's
//! step) arrives at such a point: a mode whose event function the jump has carried past its
//! surface is left there.
//!
//! # Hazards
//!
//! - The rate limiter's switch to slewing is `w'` crossing `+-rate`, and the backlash's
//!   reversal `w'` crossing 0: `w'` is the derivative of the history's interpolant, continuous
//!   within a step and continuous to the integration tolerance across steps.
//! - On entering `Tracking` with `|w'| > rate` the limiter slews at once, as without a delay.

// Exact comparisons are intended: scheduled times are reached exactly, states set exactly.
#![allow(clippy::float_cmp)]

use super::{capped, schedule, DelayState, EventLog, Start, What};
use crate::error::Result;
use crate::hybrid::{Control, HybridSettings, RunEnd};
use crate::nonlinearity::Element;
use crate::ode::{locate_first_event, DenseStep, Direction, Dop853, EventSettings, OdeSystem};
use crate::statics::StaticNonlinearity;
use crate::time::element::{backlash_start, hysteresis_start, ElementMode, Ev, Model, Seg};
use crate::time::history::InputHistory;

/// The element's output in `mode` from the delayed input `w` and its state `s`.
pub(super) fn output(element: &Element, mode: ElementMode, w: f64, s: f64) -> f64 {
    use ElementMode as M;
    match (element, mode) {
        (
            Element::Static {
                element: StaticNonlinearity::RelayHysteresis { level, .. },
            },
            mode,
        ) => {
            if mode == M::High {
                *level
            } else {
                -*level
            }
        }
        (
            Element::Static {
                element: StaticNonlinearity::Backlash { slope, half_gap },
            },
            mode,
        ) => match mode {
            M::EngagedUp => slope * (w - half_gap),
            M::EngagedDown => slope * (w + half_gap),
            _ => s,
        },
        (Element::RateLimit { .. }, M::Tracking) => w,
        _ => s,
    }
}

/// The rate of the element's state in `mode` (`w'` the delayed input's).
pub(super) fn state_rate(element: &Element, mode: ElementMode, wd: f64) -> f64 {
    use ElementMode as M;
    match (element, mode) {
        (
            Element::Static {
                element: StaticNonlinearity::Backlash { slope, .. },
            },
            M::EngagedUp | M::EngagedDown,
        ) => slope * wd,
        (Element::RateLimit { .. }, M::Tracking) => wd,
        (Element::RateLimit { rate }, M::SlewUp) => *rate,
        (Element::RateLimit { rate }, M::SlewDown) => -*rate,
        _ => 0.0,
    }
}

/// The mode a run starts in, from the delayed input `(w, w')` at the start and the element's
/// state (adjusted: the hysteresis level exact, the backlash's output clamped into its gap).
pub(super) fn initial_mode<const N: usize>(
    model: &Model<N>,
    w: f64,
    wd: f64,
    y: &mut [f64; N],
) -> ElementMode {
    use ElementMode as M;
    match model.element {
        Element::Static {
            element: StaticNonlinearity::RelayHysteresis { level, half_width },
        } => hysteresis_start(level, half_width, w, &mut y[N - 2]),
        Element::Static {
            element: StaticNonlinearity::Backlash { slope, half_gap },
        } => {
            let (u, m) = backlash_start(slope, half_gap, w, y[N - 2], |_, _| wd);
            y[N - 2] = u;
            m
        }
        Element::RateLimit { rate } => {
            let u = y[N - 2];
            if u == w {
                tracking_or_slewing(rate, wd)
            } else if u < w {
                M::SlewUp
            } else {
                M::SlewDown
            }
        }
        _ => M::Inner,
    }
}

/// `Tracking`, or slewing at once when `|w'| > rate`.
fn tracking_or_slewing(rate: f64, wd: f64) -> ElementMode {
    if wd > rate {
        ElementMode::SlewUp
    } else if wd < -rate {
        ElementMode::SlewDown
    } else {
        ElementMode::Tracking
    }
}

/// A delayed loop integrated mode by mode, driven by the delayed input `(w, w')` read from
/// the history: what [`ModesDriver`] drives (an element with a state here, [`Stateful`]; a
/// chain's stages in `crate::time::chain::delayed`). The mode is an [`ElementMode`] (a chain's
/// is [`ElementMode::Chain`]).
pub(crate) trait DelayedSwitched<const N: usize> {
    /// What an event enters.
    type To: Copy;
    /// The loop's model.
    fn model(&self) -> &Model<N>;
    /// The right-hand side in `mode` with the delayed input `w = (w, w')`.
    fn rhs(&self, mode: ElementMode, w: (f64, f64), y: &[f64; N], dy: &mut [f64; N]);
    /// The mode a run starts in from the delayed input and the state (which it may adjust).
    ///
    /// # Errors
    ///
    /// A start the loop has no ordinary solution from (a chain's relay sliding).
    fn initial(&self, w: (f64, f64), y: &mut [f64; N]) -> Result<ElementMode>;
    /// The first event of `step` in `mode` (`input(t)` the delayed input at `t`, from the
    /// left at the step's end): its time and what it enters.
    fn first_event(
        &self,
        mode: ElementMode,
        step: &DenseStep<N>,
        input: &dyn Fn(f64) -> (f64, f64),
        settings: &EventSettings,
    ) -> Option<(f64, Self::To)>;
    /// Enters `to` from `mode` at `(t, y)` with the delayed input `w`, resetting `y`; the new
    /// mode.
    ///
    /// # Errors
    ///
    /// A chain's relay sliding.
    fn enter(
        &mut self,
        mode: ElementMode,
        to: Self::To,
        w: (f64, f64),
        y: &mut [f64; N],
        t: f64,
    ) -> Result<ElementMode>;
    /// Whether a jump of the delayed input at a breaking point has left `mode` inconsistent
    /// with `y` (see [`ModesDriver`]'s `settle_jump`).
    fn jumped(&self, mode: ElementMode, w: (f64, f64), y: &[f64; N]) -> bool;
    /// Writes the delayed input's value into its slot of `y`, where the loop carries it (a
    /// chain's, for the measurements); an element with a state does not.
    fn carry(&self, _w: f64, _y: &mut [f64; N]) {}
}

/// The right-hand side of a [`DelayedSwitched`] loop in one mode: the delayed input from the
/// history (from the left at the end `edge` of the step being taken).
struct Flow<'s, S, const N: usize> {
    sys: &'s S,
    mode: ElementMode,
    hist: &'s InputHistory,
    tau: f64,
    edge: f64,
}

impl<S: DelayedSwitched<N>, const N: usize> OdeSystem<N> for Flow<'_, S, N> {
    fn rhs(&self, t: f64, y: &[f64; N]) -> [f64; N] {
        let mut dy = [0.0; N];
        self.rhs_into(t, y, &mut dy);
        dy
    }

    #[inline]
    fn rhs_into(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        let w = self.hist.delayed(t, self.tau, self.edge);
        self.sys.rhs(self.mode, w, y, dy);
    }

    #[inline]
    fn norm_len(&self) -> usize {
        self.sys.model().norm_len
    }
}

/// An element with a state of its own as a [`DelayedSwitched`] loop (module docs).
pub(crate) struct Stateful<'a, const N: usize>(pub(crate) &'a Model<N>);

impl<const N: usize> Stateful<'_, N> {
    /// The event function `ev` at `y` with the delayed input `(w, w')`.
    fn event_value(ev: Ev, (w, wd): (f64, f64), y: &[f64; N]) -> f64 {
        match ev {
            Ev::E(l) => w - l,
            Ev::EDot(l) => wd - l,
            Ev::Edge(k, b) => k * (w - b) - y[N - 2],
            Ev::CatchUp => w - y[N - 2],
        }
    }
}

impl<const N: usize> DelayedSwitched<N> for Stateful<'_, N> {
    type To = ElementMode;

    fn model(&self) -> &Model<N> {
        self.0
    }

    #[inline]
    fn rhs(&self, mode: ElementMode, (w, wd): (f64, f64), y: &[f64; N], dy: &mut [f64; N]) {
        *dy = [0.0; N];
        let el = &self.0.element;
        let u = output(el, mode, w, y[N - 2]);
        self.0.linear_rhs(y, u, dy);
        dy[N - 2] = state_rate(el, mode, wd);
    }

    fn initial(&self, (w, wd): (f64, f64), y: &mut [f64; N]) -> Result<ElementMode> {
        Ok(initial_mode(self.0, w, wd, y))
    }

    fn first_event(
        &self,
        mode: ElementMode,
        step: &DenseStep<N>,
        input: &dyn Fn(f64) -> (f64, f64),
        settings: &EventSettings,
    ) -> Option<(f64, ElementMode)> {
        let (tr, k) = self.0.transitions(mode);
        if k == 0 {
            return None;
        }
        let dirs = [tr[0].1, tr[1].1];
        locate_first_event(
            step,
            &dirs[..k],
            |i, t, y: &[f64; N]| Self::event_value(tr[i].0, input(t), y),
            settings,
        )
        .map(|h| (h.t, tr[h.index].2))
    }

    /// The state set to the output exactly, the rate limiter's entry rule.
    fn enter(
        &mut self,
        from: ElementMode,
        to: ElementMode,
        (w, wd): (f64, f64),
        y: &mut [f64; N],
        _t: f64,
    ) -> Result<ElementMode> {
        let el = &self.0.element;
        Ok(match el {
            Element::Static {
                element: StaticNonlinearity::RelayHysteresis { .. },
            } => {
                y[N - 2] = output(el, to, w, y[N - 2]);
                to
            }
            Element::RateLimit { rate } => {
                y[N - 2] = output(el, from, w, y[N - 2]);
                if to == ElementMode::Tracking {
                    tracking_or_slewing(*rate, wd)
                } else {
                    to
                }
            }
            _ => {
                y[N - 2] = output(el, from, w, y[N - 2]);
                to
            }
        })
    }

    /// A jump across an event surface, or one that would make the output jump where it cannot
    /// (a rate limiter tracking, a backlash engaged and pulled back).
    fn jumped(&self, mode: ElementMode, w: (f64, f64), y: &[f64; N]) -> bool {
        let s = y[N - 2];
        let u = output(&self.0.element, mode, w.0, s);
        let output_jumps = (u - s).abs() > 1e-9 * (1.0 + u.abs().max(s.abs()));
        let (tr, k) = self.0.transitions(mode);
        let past = tr[..k].iter().any(|(ev, dir, _)| {
            let v = Self::event_value(*ev, w, y);
            match dir {
                Direction::Rising => v > 0.0,
                Direction::Falling => v < 0.0,
                Direction::Either => false,
            }
        });
        output_jumps || past
    }
}

/// The driver of a delayed [`DelayedSwitched`] loop (module docs): an element with a state, or a
/// chain's stages.
pub(crate) struct ModesDriver<S, const N: usize> {
    /// The loop.
    pub(crate) sys: S,
    tau: f64,
    ode: Dop853<N>,
    state: DelayState,
    settings: HybridSettings,
    events: EventLog,
}

impl<S: DelayedSwitched<N>, const N: usize> ModesDriver<S, N> {
    /// A driver of `sys` at `(t0, y0)`, continuing `carried` or starting with the loop's
    /// history.
    pub(super) fn new(sys: S, start: Start<'_, '_, N>) -> Result<Self> {
        let Start(model, tau, history, t0, y0, settings, carried) = start;
        let mut y = y0;
        let mut init = Ok(ElementMode::Inner);
        let state = DelayState::begin(carried, history, (model.e(&y0), t0, tau), |h| {
            init = sys.initial(h.eval(t0 - tau), &mut y);
            *init.as_ref().unwrap_or(&ElementMode::Inner)
        });
        init?;
        sys.carry(state.hist.eval(t0 - tau).0, &mut y);
        let ode = Dop853::new(
            &Self::flow(&sys, &state, tau, f64::INFINITY),
            t0,
            y,
            capped(&settings, tau),
        )?;
        Ok(Self {
            sys,
            tau,
            ode,
            state,
            settings,
            events: EventLog::new(settings.max_events),
        })
    }

    fn flow<'s>(sys: &'s S, state: &'s DelayState, tau: f64, edge: f64) -> Flow<'s, S, N> {
        Flow {
            sys,
            mode: state.mode,
            hist: &state.hist,
            tau,
            edge,
        }
    }

    pub(crate) fn state(&self) -> [f64; N] {
        *self.ode.y()
    }

    pub(crate) fn t(&self) -> f64 {
        self.ode.t()
    }

    pub(crate) fn steps(&self) -> usize {
        self.ode.stats().accepted
    }

    pub(crate) fn event_times(&self) -> &[f64] {
        self.events.times()
    }

    pub(crate) fn into_state(self) -> DelayState {
        self.state
    }

    /// Applies the breaking points due at the current time (restarting the integrator).
    fn apply_due(&mut self) -> Result<()> {
        let now = self.ode.t();
        if self.state.due(now, self.tau).is_none() {
            return Ok(());
        }
        let mut y = *self.ode.y();
        self.settle_jump(now, &mut y)?;
        self.restart(now, y)
    }

    /// At a breaking point the delayed input may have jumped (a constant history other than the
    /// start, or a disturbance's step in `e`, arrives `tau` later): a jump the search inside a
    /// step cannot see ([`DelayedSwitched::jumped`]) is a switch now. The mode is then taken
    /// afresh from `w`, `w'` and the state, as at a start.
    fn settle_jump(&mut self, t: f64, y: &mut [f64; N]) -> Result<()> {
        let w = self.state.hist.eval(t - self.tau);
        let mode = self.state.mode;
        if !self.sys.jumped(mode, w, y) {
            return Ok(());
        }
        let new = self.sys.initial(w, y)?;
        if new != mode {
            self.events.push(t)?;
            schedule(&mut self.state.queue, t + self.tau, What::Restart(1));
        }
        self.state.mode = new;
        Ok(())
    }

    fn restart(&mut self, t: f64, mut y: [f64; N]) -> Result<()> {
        self.sys.carry(self.state.hist.eval(t - self.tau).0, &mut y);
        self.ode.restart(
            &Self::flow(&self.sys, &self.state, self.tau, f64::INFINITY),
            t,
            y,
        )
    }

    /// Integrates to `t_end`, showing every step (or its part before a switch) to `observer`.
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
                &Self::flow(&self.sys, &self.state, self.tau, target),
                target,
                &mut step,
            )?;
            let (hist, tau) = (&self.state.hist, self.tau);
            let hit = self.sys.first_event(
                mode,
                &step,
                &|t| hist.delayed(t, tau, target),
                &self.settings.events,
            );
            let t1 = hit.map_or(step.t1, |h| h.0);
            let model = self.sys.model();
            if t1 > step.t0 {
                self.state
                    .hist
                    .push(&step, step.t0, t1, |y| model.e_linear(y), model.e_offset());
            }
            let control = if t1 > step.t0 {
                observer(&Seg {
                    t0: step.t0,
                    t1,
                    mode,
                    step: &step,
                })
            } else {
                Control::Continue
            };
            if let Some((t, to)) = hit {
                self.events.push(t)?;
                let mut y = step.eval(t);
                let w = self.state.hist.eval(t - self.tau);
                self.state.mode = self.sys.enter(mode, to, w, &mut y, t)?;
                schedule(&mut self.state.queue, t + self.tau, What::Restart(1));
                self.restart(t, y)?;
            }
            if control == Control::Stop {
                return Ok(RunEnd::StoppedByObserver);
            }
        }
        Ok(RunEnd::ReachedEnd)
    }
}
