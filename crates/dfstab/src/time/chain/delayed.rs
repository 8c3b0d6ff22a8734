//! A chain loop with a delay (issues 23 and 24): the chain's stages driven by the delayed
//! input `w(t) = e(t - tau)`, on the delayed driver of the elements with a state
//! ([`crate::time::delayed`]'s `modes`: the same event loop, history, breaking points and
//! restarts).
//!
//! The chain's rules ([`super::stages`]) are unchanged with `w`, `w'` from the history in place
//! of `e`, `e'` ([`Feed::Delayed`]): every stage's event is located on the dense output of the
//! step with the delayed input read at the same time, so the first stage's switches are as exact
//! as the crossings of `e` they follow `tau` later. Since `w'` does not depend on the chain's
//! output, a relay fed by the delayed input cannot slide. The delayed input is also carried in
//! its slot of the state ([`super::ChainModel::input_slot`], reset to the history's value at
//! every restart), so that the measurements take the chain's output from the state alone.

use super::stages::{EngineEvent, Feed};
use super::{ChainModel, ChainModes};
use crate::error::{Error, Result};
use crate::ode::{DenseStep, EventSettings};
use crate::time::delayed::modes::DelayedSwitched;
use crate::time::element::{ElementMode, Model};
use crate::time::measure::StopEvents;

/// A chain loop with a delay as a [`DelayedSwitched`] loop, with the engine's events.
pub(crate) struct DelayedChain<'a, const N: usize> {
    model: &'a Model<N>,
    chain: &'a ChainModel,
    /// `(t, what)` of the engine's events.
    engine_events: Vec<(f64, EngineEvent)>,
}

impl<'a, const N: usize> DelayedChain<'a, N> {
    /// The chain `chain` of `model` (whose delayed input has its slot: a model of a delayed loop).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `delay` when the chain has no slot for its input.
    pub(crate) fn new(model: &'a Model<N>, chain: &'a ChainModel) -> Result<Self> {
        if chain.input_slot.is_none() {
            return Err(Error::invalid(
                "delay",
                0.0,
                "must be > 0 for the delayed chain driver",
            ));
        }
        Ok(Self {
            model,
            chain,
            engine_events: Vec::new(),
        })
    }

    /// The engine's impacts, touches and releases so far.
    pub(crate) fn stop_events(&self) -> StopEvents {
        let mut ev = StopEvents::default();
        for &(_, what) in &self.engine_events {
            match what {
                EngineEvent::Impact => ev.impacts += 1,
                EngineEvent::Touch => ev.touches += 1,
                EngineEvent::Release => ev.releases += 1,
                EngineEvent::None => {}
            }
        }
        ev
    }
}

/// The chain's modes of a mode the driver holds (a chain's is always [`ElementMode::Chain`]).
fn modes_of(mode: ElementMode) -> ChainModes {
    match mode {
        ElementMode::Chain(m) => m,
        _ => ChainModes([0; crate::nonlinearity::chain::MAX_STAGES], 0),
    }
}

impl<const N: usize> DelayedSwitched<N> for DelayedChain<'_, N> {
    /// The stage and the mode it enters.
    type To = (usize, u8);

    fn model(&self) -> &Model<N> {
        self.model
    }

    #[inline]
    fn rhs(&self, mode: ElementMode, (w, wd): (f64, f64), y: &[f64; N], dy: &mut [f64; N]) {
        *dy = [0.0; N];
        let (c, m) = (self.chain, modes_of(mode));
        let v = c.values(&m, y, w);
        self.model.linear_rhs(y, v[c.stages.len()], dy);
        let vd = c.rates(&m, y, &v, wd);
        c.state_rhs(&m, y, &v, &vd, dy);
        if let Some(s) = c.input_slot {
            dy[s] = wd;
        }
    }

    fn initial(&self, (w, wd): (f64, f64), y: &mut [f64; N]) -> Result<ElementMode> {
        self.chain
            .initial(self.model, y, Feed::Delayed(w, wd))
            .map(ElementMode::Chain)
    }

    fn first_event(
        &self,
        mode: ElementMode,
        step: &DenseStep<N>,
        input: &dyn Fn(f64) -> (f64, f64),
        settings: &EventSettings,
    ) -> Option<(f64, (usize, u8))> {
        let feed = |t| {
            let (w, wd) = input(t);
            Feed::Delayed(w, wd)
        };
        self.chain
            .first_event(self.model, &modes_of(mode), step, feed, settings)
    }

    fn enter(
        &mut self,
        mode: ElementMode,
        to: (usize, u8),
        (w, wd): (f64, f64),
        y: &mut [f64; N],
        t: f64,
    ) -> Result<ElementMode> {
        let mut next = modes_of(mode);
        let feed = Feed::Delayed(w, wd);
        let what = self.chain.enter((self.model, feed), &mut next, to, y, t)?;
        if what != EngineEvent::None {
            self.engine_events.push((t, what));
        }
        Ok(ElementMode::Chain(next))
    }

    fn jumped(&self, mode: ElementMode, (w, wd): (f64, f64), y: &[f64; N]) -> bool {
        self.chain
            .jumped(self.model, &modes_of(mode), y, Feed::Delayed(w, wd))
    }

    fn carry(&self, w: f64, y: &mut [f64; N]) {
        if let Some(s) = self.chain.input_slot {
            y[s] = w;
        }
    }
}

/// The modes a delayed chain loop starts in at `y` with the delayed input `w = (w, w')` at the
/// start (the chain's rules); `None` for a single element.
pub(crate) fn start_mode<const N: usize>(
    model: &Model<N>,
    y: &mut [f64; N],
    (w, wd): (f64, f64),
) -> Option<Result<ElementMode>> {
    super::orbit::start_mode_fed(model, y, Feed::Delayed(w, wd))
}
