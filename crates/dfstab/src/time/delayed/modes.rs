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

use super::{integrator, schedule, DelayState, DelayedRhs, EventLog, Start, What};
use crate::error::Result;
use crate::hybrid::{Control, HybridSettings, RunEnd};
use crate::nonlinearity::Element;
use crate::ode::{locate_first_event, DenseStep, Direction, Dop853};
use crate::statics::StaticNonlinearity;
use crate::time::element::{backlash_start, hysteresis_start, ElementMode, Ev, Model, Seg};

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

/// The driver of a delayed loop whose element has a state (module docs).
pub(crate) struct ModesDriver<'a, const N: usize> {
    model: &'a Model<N>,
    tau: f64,
    ode: Dop853<N>,
    state: DelayState,
    settings: HybridSettings,
    events: EventLog,
}

impl<'a, const N: usize> ModesDriver<'a, N> {
    /// A driver at `(t0, y0)`, continuing `carried` or starting with the loop's history.
    pub(super) fn new(start: Start<'a, '_, N>) -> Result<Self> {
        let Start(model, tau, history, t0, y0, settings, carried) = start;
        let mut y = y0;
        let state = DelayState::begin(carried, history, (model.e(&y0), t0, tau), |h| {
            let (w, wd) = h.eval(t0 - tau);
            initial_mode(model, w, wd, &mut y)
        });
        let ode = integrator(model, &state, tau, t0, y, &settings)?;
        Ok(Self {
            model,
            tau,
            ode,
            state,
            settings,
            events: EventLog::new(settings.max_events),
        })
    }

    pub(super) fn state(&self) -> [f64; N] {
        *self.ode.y()
    }

    pub(super) fn t(&self) -> f64 {
        self.ode.t()
    }

    pub(super) fn steps(&self) -> usize {
        self.ode.stats().accepted
    }

    pub(super) fn event_times(&self) -> &[f64] {
        self.events.times()
    }

    pub(super) fn into_state(self) -> DelayState {
        self.state
    }

    /// The event function `ev` at `(t, y)` with the delayed input (from the left at the end
    /// `edge` of the step).
    fn event_value(&self, ev: Ev, t: f64, y: &[f64; N], edge: f64) -> f64 {
        let (w, wd) = self.state.hist.delayed(t, self.tau, edge);
        match ev {
            Ev::E(l) => w - l,
            Ev::EDot(l) => wd - l,
            Ev::Edge(k, b) => k * (w - b) - y[N - 2],
            Ev::CatchUp => w - y[N - 2],
        }
    }

    /// Enters `to` from `from` at `(t, y)`: the state set to the output exactly, the rate
    /// limiter's entry rule.
    fn enter(&self, from: ElementMode, to: ElementMode, t: f64, y: &mut [f64; N]) -> ElementMode {
        let (w, wd) = self.state.hist.eval(t - self.tau);
        let el = &self.model.element;
        match el {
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
        }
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
    /// start, or a disturbance's step in `e`, arrives `tau` later): a jump across an event
    /// surface, or one that would make the output jump where it cannot (a rate limiter
    /// tracking, a backlash engaged and pulled back), is a switch now, which the search inside
    /// a step cannot see. The mode is then taken afresh from `w`, `w'` and the state, as at a
    /// start.
    fn settle_jump(&mut self, t: f64, y: &mut [f64; N]) -> Result<()> {
        let (w, wd) = self.state.hist.eval(t - self.tau);
        let mode = self.state.mode;
        let s = y[N - 2];
        let u = output(&self.model.element, mode, w, s);
        let output_jumps = (u - s).abs() > 1e-9 * (1.0 + u.abs().max(s.abs()));
        let (tr, k) = self.model.transitions(mode);
        let past = tr[..k].iter().any(|(ev, dir, _)| {
            let v = self.event_value(*ev, t, y, f64::INFINITY);
            match dir {
                Direction::Rising => v > 0.0,
                Direction::Falling => v < 0.0,
                Direction::Either => false,
            }
        });
        if !(output_jumps || past) {
            return Ok(());
        }
        let new = initial_mode(self.model, w, wd, y);
        if new != mode {
            self.events.push(t)?;
            schedule(&mut self.state.queue, t + self.tau, What::Restart(1));
        }
        self.state.mode = new;
        Ok(())
    }

    fn restart(&mut self, t: f64, y: [f64; N]) -> Result<()> {
        self.ode.restart(
            &DelayedRhs::new(self.model, self.state.mode, &self.state.hist, self.tau),
            t,
            y,
        )
    }

    /// Integrates to `t_end`, showing every step (or its part before a switch) to `observer`.
    pub(super) fn run<O>(&mut self, t_end: f64, mut observer: O) -> Result<RunEnd>
    where
        O: FnMut(&Seg<N>) -> Control,
    {
        let model = self.model;
        let mut step = DenseStep::zeroed();
        while self.ode.t() < t_end {
            self.apply_due()?;
            let target = self.state.queue.first().map_or(t_end, |s| s.t.min(t_end));
            let mode = self.state.mode;
            self.ode.step_into(
                &DelayedRhs {
                    edge: target,
                    ..DelayedRhs::new(model, mode, &self.state.hist, self.tau)
                },
                target,
                &mut step,
            )?;
            let (tr, k) = model.transitions(mode);
            let hit = if k == 0 {
                None
            } else {
                let dirs = [tr[0].1, tr[1].1];
                locate_first_event(
                    &step,
                    &dirs[..k],
                    |i, t, y: &[f64; N]| self.event_value(tr[i].0, t, y, target),
                    &self.settings.events,
                )
            };
            let t1 = hit.map_or(step.t1, |h| h.t);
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
            if let Some(h) = hit {
                self.events.push(h.t)?;
                let mut y = step.eval(h.t);
                self.state.mode = self.enter(mode, tr[h.index].2, h.t, &mut y);
                schedule(&mut self.state.queue, h.t + self.tau, What::Restart(1));
                self.restart(h.t, y)?;
            }
            if control == Control::Stop {
                return Ok(RunEnd::StoppedByObserver);
            }
        }
        Ok(RunEnd::ReachedEnd)
    }
}
