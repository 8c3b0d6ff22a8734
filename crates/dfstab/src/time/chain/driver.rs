//! The event-driven driver of a chain loop: integrates the modes' smooth flow with
//! [`Dop853`], locates the first event of any stage on the dense output, resets and restarts
//! (as [`crate::time::element`]'s driver does for one element).

use super::stages::{EngineEvent, Transition};
use super::{ChainModel, ChainModes};
use crate::error::{Error, Result};
use crate::hybrid::{Control, HybridSettings, RunEnd};
use crate::nonlinearity::chain::MAX_STAGES;
use crate::ode::{locate_first_event, DenseStep, Direction, Dop853, OdeSystem};
use crate::time::element::{ElementMode, EventGuard, Model, Seg};
use crate::time::measure::StopEvents;

/// The right-hand side of a chain loop in one combination of modes.
struct ChainRhs<'a, const N: usize> {
    model: &'a Model<N>,
    chain: &'a ChainModel,
    modes: ChainModes,
}

impl<const N: usize> ChainRhs<'_, N> {
    fn eval(&self, y: &[f64; N], dy: &mut [f64; N]) {
        *dy = [0.0; N];
        let c = self.chain;
        let v = c.values(&self.modes, y, self.model.e(y));
        let ed = self.model.linear_rhs(y, v[c.stages.len()], dy);
        let vd = c.rates(&self.modes, y, &v, ed);
        c.state_rhs(&self.modes, y, &v, &vd, dy);
    }
}

impl<const N: usize> OdeSystem<N> for ChainRhs<'_, N> {
    fn rhs(&self, _t: f64, y: &[f64; N]) -> [f64; N] {
        let mut dy = [0.0; N];
        self.eval(y, &mut dy);
        dy
    }

    fn rhs_into(&self, _t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        self.eval(y, dy);
    }

    fn norm_len(&self) -> usize {
        self.model.norm_len
    }
}

/// The driver of a loop whose nonlinearity is a chain of more than one stage.
pub(crate) struct ChainDriver<'a, const N: usize> {
    model: &'a Model<N>,
    chain: &'a ChainModel,
    ode: Dop853<N>,
    modes: ChainModes,
    settings: HybridSettings,
    event_times: Vec<f64>,
    /// `(t, what)` of the engine's events.
    engine_events: Vec<(f64, EngineEvent)>,
}

impl<'a, const N: usize> ChainDriver<'a, N> {
    /// A driver at `(t0, y0)`; the modes follow from the state.
    pub(crate) fn new(
        model: &'a Model<N>,
        chain: &'a ChainModel,
        t0: f64,
        y0: [f64; N],
        settings: HybridSettings,
    ) -> Result<Self> {
        if settings.max_events == 0 {
            return Err(Error::invalid("max_events", 0.0, "must be >= 1"));
        }
        let mut y = y0;
        let modes = chain.initial(model, &mut y)?;
        let ode = Dop853::new(
            &ChainRhs {
                model,
                chain,
                modes,
            },
            t0,
            y,
            settings.ode,
        )?;
        Ok(ChainDriver {
            model,
            chain,
            ode,
            modes,
            settings,
            event_times: Vec::new(),
            engine_events: Vec::new(),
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

    /// The engine's impacts, touches and releases before `t`.
    pub(crate) fn stop_events_before(&self, t: f64) -> StopEvents {
        let mut ev = StopEvents::default();
        for &(_, what) in self.engine_events.iter().filter(|e| e.0 < t) {
            match what {
                EngineEvent::Impact => ev.impacts += 1,
                EngineEvent::Touch => ev.touches += 1,
                EngineEvent::Release => ev.releases += 1,
                EngineEvent::None => {}
            }
        }
        ev
    }

    /// Integrates to `t_end`, showing every piece to `observer` (which may stop the run).
    pub(crate) fn run<O>(&mut self, t_end: f64, mut observer: O) -> Result<RunEnd>
    where
        O: FnMut(&Seg<N>) -> Control,
    {
        let (model, chain) = (self.model, self.chain);
        let mut guard = EventGuard::new("chain loop driver", 4 * MAX_STAGES);
        let mut step = DenseStep::zeroed();
        while self.ode.t() < t_end {
            let modes = self.modes;
            let rhs = ChainRhs {
                model,
                chain,
                modes,
            };
            self.ode.step_into(&rhs, t_end, &mut step)?;
            let st = &step;
            let tr: Vec<Transition> = chain.transitions(&modes);
            let dirs: Vec<Direction> = tr.iter().map(|x| x.2).collect();
            let hit = if tr.is_empty() {
                None
            } else {
                locate_first_event(
                    st,
                    &dirs,
                    |i, _t, y: &[f64; N]| chain.event_value(model, tr[i].0, tr[i].1, &modes, y),
                    &self.settings.events,
                )
            };
            let t1 = hit.map_or(st.t1, |h| h.t);
            let control = if t1 > st.t0 {
                observer(&Seg {
                    t0: st.t0,
                    t1,
                    mode: ElementMode::Chain(modes),
                    step: st,
                })
            } else {
                Control::Continue
            };
            if let Some(h) = hit {
                guard.check(h.t, self.event_times.len(), self.settings.max_events)?;
                self.event_times.push(h.t);
                let mut y = st.eval(h.t);
                let (j, _, _, to) = tr[h.index];
                let mut next = self.modes;
                let what = chain.enter(model, &mut next, j, to, &mut y, h.t)?;
                if what != EngineEvent::None {
                    self.engine_events.push((h.t, what));
                }
                self.modes = next;
                self.ode.restart(
                    &ChainRhs {
                        model,
                        chain,
                        modes: next,
                    },
                    h.t,
                    y,
                )?;
            }
            if control == Control::Stop {
                return Ok(RunEnd::StoppedByObserver);
            }
        }
        Ok(RunEnd::ReachedEnd)
    }
}
