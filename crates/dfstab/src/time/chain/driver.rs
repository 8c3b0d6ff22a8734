//! The event-driven driver of a chain loop: the chain's stages as a [`Switched`] loop, whose
//! modes' smooth flow [`Switching`] integrates with [`crate::ode::Dop853`], locating the first
//! event of any stage on the dense output, resetting and restarting (the event loop of
//! [`crate::time::element`]'s driver for one element).

use super::stages::{EngineEvent, Feed};
use super::{ChainModel, ChainModes};
use crate::error::Result;
use crate::hybrid::HybridSettings;
use crate::nonlinearity::chain::MAX_STAGES;
use crate::ode::{DenseStep, EventSettings, OdeSystem};
use crate::time::element::{ElementMode, Model, Switched, Switching};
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

/// A chain loop as a [`Switched`] loop, with the engine's events.
pub(crate) struct ChainLoop<'a, const N: usize> {
    model: &'a Model<N>,
    chain: &'a ChainModel,
    /// `(t, what)` of the engine's events.
    engine_events: Vec<(f64, EngineEvent)>,
}

impl<const N: usize> Switched<N> for ChainLoop<'_, N> {
    type Mode = ChainModes;
    /// The stage and the mode it enters.
    type To = (usize, u8);

    fn initial(&self, y: &mut [f64; N]) -> Result<ChainModes> {
        self.chain.initial(self.model, y, Feed::Own)
    }

    fn flow(&self, modes: ChainModes) -> impl OdeSystem<N> + '_ {
        ChainRhs {
            model: self.model,
            chain: self.chain,
            modes,
        }
    }

    fn first_event(
        &self,
        modes: ChainModes,
        step: &DenseStep<N>,
        settings: &EventSettings,
    ) -> Option<(f64, (usize, u8))> {
        self.chain
            .first_event(self.model, &modes, step, |_| Feed::Own, settings)
    }

    fn enter(
        &mut self,
        modes: ChainModes,
        (j, to): (usize, u8),
        y: &mut [f64; N],
        t: f64,
    ) -> Result<ChainModes> {
        let mut next = modes;
        let what = self
            .chain
            .enter((self.model, Feed::Own), &mut next, (j, to), y, t)?;
        if what != EngineEvent::None {
            self.engine_events.push((t, what));
        }
        Ok(next)
    }

    fn shown(modes: ChainModes) -> ElementMode {
        ElementMode::Chain(modes)
    }
}

/// The driver of a loop whose nonlinearity is a chain of more than one stage.
pub(crate) type ChainDriver<'a, const N: usize> = Switching<ChainLoop<'a, N>, N>;

/// A driver of the chain loop at `(t0, y0)`; the modes follow from the state.
pub(crate) fn chain_driver<'a, const N: usize>(
    model: &'a Model<N>,
    chain: &'a ChainModel,
    t0: f64,
    y0: [f64; N],
    settings: HybridSettings,
) -> Result<ChainDriver<'a, N>> {
    let sys = ChainLoop {
        model,
        chain,
        engine_events: Vec::new(),
    };
    Switching::new(sys, t0, y0, settings, ("chain loop driver", 4 * MAX_STAGES))
}

impl<const N: usize> ChainDriver<'_, N> {
    /// The engine's impacts, touches and releases before `t`.
    pub(crate) fn stop_events_before(&self, t: f64) -> StopEvents {
        let mut ev = StopEvents::default();
        for &(_, what) in self.sys.engine_events.iter().filter(|e| e.0 < t) {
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
