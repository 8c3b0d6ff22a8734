//! The events of a chain's stages, the resets on entering a mode and the modes a run starts in
//! (the rules are in the [parent module's docs](super)).

// Exact comparisons are intended: resets put the state exactly on the event surfaces.
#![allow(clippy::float_cmp)]

use super::code::*;
use super::{ChainModel, ChainModes, Kind};
use crate::error::{Error, Result};
use crate::nonlinearity::chain::MAX_STAGES;
use crate::ode::{locate_first_event, DenseStep, Direction, EventSettings};
use crate::time::element::Model;

/// An event function of a stage, on its input `v`, its rate `v'`, its state `s` or `beta`.
#[derive(Debug, Clone, Copy)]
pub(crate) enum ChainEv {
    /// `v - level`.
    V(f64),
    /// `v' - level`.
    VDot(f64),
    /// `k (v - offset) - s`.
    Edge(f64, f64),
    /// `v - s`.
    CatchUp,
    /// `beta - level`.
    Beta(f64),
}

/// An event of the chain: (stage, function, direction, the stage's next mode).
pub(crate) type Transition = (usize, ChainEv, Direction, u8);

/// What an event did to an engine stage (for the counts of impacts, touches and releases).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum EngineEvent {
    /// No engine event.
    None,
    /// Arrival on a stop, staying there.
    Impact,
    /// Arrival on a stop, leaving it at once (the command is back inside).
    Touch,
    /// Leaving a stop.
    Release,
}

type Signals = [f64; MAX_STAGES + 1];

/// What drives a chain's first stage: its input `v_0` and the rate `v_0'`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Feed {
    /// The loop's own `e = -C x`, its rate `e'` from the chain's output (no delay).
    Own,
    /// The delayed input `w = e(t - tau)` and its rate `w'`, read from the history
    /// ([`crate::time::delayed`]): they do not depend on the state.
    Delayed(f64, f64),
}

impl Feed {
    /// The first stage's input at `y`.
    #[inline]
    pub(crate) fn input<const N: usize>(self, model: &Model<N>, y: &[f64; N]) -> f64 {
        match self {
            Feed::Own => model.e(y),
            Feed::Delayed(w, _) => w,
        }
    }
}

impl ChainModel {
    /// The stages' inputs and their rates at `y` in modes `m` fed by `feed`: `(v, v')`, `v_0 = e`
    /// (or the delayed `w`).
    pub(crate) fn signals<const N: usize>(
        &self,
        model: &Model<N>,
        m: &ChainModes,
        y: &[f64; N],
        feed: Feed,
    ) -> (Signals, Signals) {
        let v = self.values(m, y, feed.input(model, y));
        let ed = match feed {
            Feed::Own => model.e_dot_from_u(y, v[self.stages.len()]),
            Feed::Delayed(_, wd) => wd,
        };
        let vd = self.rates(m, y, &v, ed);
        (v, vd)
    }

    /// Every event that ends the modes `m`.
    pub(crate) fn transitions(&self, m: &ChainModes) -> Vec<Transition> {
        use ChainEv as E;
        use Direction::{Falling as F, Rising as R};
        let mut t = Vec::with_capacity(2 * self.stages.len());
        for (i, k) in self.stages.iter().enumerate() {
            let mi = m.0[i];
            match *k {
                Kind::Saturation { d, .. } | Kind::DeadZone { w: d, .. } => match mi {
                    UPPER => t.push((i, E::V(d), F, INNER)),
                    LOWER => t.push((i, E::V(-d), R, INNER)),
                    _ => {
                        t.push((i, E::V(d), R, UPPER));
                        t.push((i, E::V(-d), F, LOWER));
                    }
                },
                Kind::Relay { .. } => match mi {
                    HIGH => t.push((i, E::V(0.0), F, LOW)),
                    _ => t.push((i, E::V(0.0), R, HIGH)),
                },
                Kind::Hysteresis { h, .. } => match mi {
                    HIGH => t.push((i, E::V(-h), F, LOW)),
                    _ => t.push((i, E::V(h), R, HIGH)),
                },
                Kind::Backlash { k, b, .. } => match mi {
                    ENGAGED_UP => t.push((i, E::VDot(0.0), F, FREE)),
                    ENGAGED_DOWN => t.push((i, E::VDot(0.0), R, FREE)),
                    _ => {
                        t.push((i, E::Edge(k, b), R, ENGAGED_UP));
                        t.push((i, E::Edge(k, -b), F, ENGAGED_DOWN));
                    }
                },
                Kind::Rate { r, .. } => match mi {
                    SLEW_UP => t.push((i, E::CatchUp, F, TRACKING)),
                    SLEW_DOWN => t.push((i, E::CatchUp, R, TRACKING)),
                    _ => {
                        t.push((i, E::VDot(r), R, SLEW_UP));
                        t.push((i, E::VDot(-r), F, SLEW_DOWN));
                    }
                },
                Kind::Engine { bl, .. } => match mi {
                    ON_UPPER => t.push((i, E::V(bl), F, ENGINE_FREE)),
                    ON_LOWER => t.push((i, E::V(-bl), R, ENGINE_FREE)),
                    _ => {
                        t.push((i, E::Beta(bl), R, ON_UPPER));
                        t.push((i, E::Beta(-bl), F, ON_LOWER));
                    }
                },
                Kind::Linear { .. } => {}
            }
        }
        t
    }

    /// The first event of `step` in modes `m`, the first stage fed by `feed(t)` (the loop's own
    /// `e`, or the delayed input at `t`): its time and the stage and mode it enters. One search
    /// for the undelayed driver (`driver.rs`) and the delayed one (`delayed.rs`).
    pub(crate) fn first_event<const N: usize>(
        &self,
        model: &Model<N>,
        m: &ChainModes,
        step: &DenseStep<N>,
        feed: impl Fn(f64) -> Feed,
        settings: &EventSettings,
    ) -> Option<(f64, (usize, u8))> {
        let tr: Vec<Transition> = self.transitions(m);
        if tr.is_empty() {
            return None;
        }
        let dirs: Vec<Direction> = tr.iter().map(|x| x.2).collect();
        locate_first_event(
            step,
            &dirs,
            |i, t, y: &[f64; N]| self.event_value(model, (tr[i].0, tr[i].1), m, y, feed(t)),
            settings,
        )
        .map(|h| (h.t, (tr[h.index].0, tr[h.index].3)))
    }

    /// The value of event function `ev` of stage `i` at `y` in modes `m` fed by `feed`.
    pub(crate) fn event_value<const N: usize>(
        &self,
        model: &Model<N>,
        (i, ev): (usize, ChainEv),
        m: &ChainModes,
        y: &[f64; N],
        feed: Feed,
    ) -> f64 {
        let slot = self.slot(i);
        let e = feed.input(model, y);
        match ev {
            ChainEv::V(l) => self.values(m, y, e)[i] - l,
            ChainEv::VDot(l) => self.signals(model, m, y, feed).1[i] - l,
            ChainEv::Edge(k, b) => k * (self.values(m, y, e)[i] - b) - y[slot],
            ChainEv::CatchUp => self.values(m, y, e)[i] - y[slot],
            ChainEv::Beta(l) => y[slot] - l,
        }
    }

    /// Whether the modes `m` no longer fit the state `y` fed by `feed`, after a jump of the
    /// delayed input at a breaking point ([`crate::time::delayed`]): an event function of `m`
    /// strictly past its surface, or a stage whose output follows its input in its mode (a rate
    /// limiter tracking, a backlash engaged) away from its state. The modes are then taken
    /// afresh ([`ChainModel::initial`]), as for one element.
    pub(crate) fn jumped<const N: usize>(
        &self,
        model: &Model<N>,
        m: &ChainModes,
        y: &[f64; N],
        feed: Feed,
    ) -> bool {
        let v = self.values(m, y, feed.input(model, y));
        let off = |a: f64, b: f64| (a - b).abs() > 1e-9 * (1.0 + a.abs().max(b.abs()));
        let follows_away = self
            .stages
            .iter()
            .enumerate()
            .any(|(i, k)| match (k, m.0[i]) {
                (Kind::Rate { slot, .. }, TRACKING)
                | (Kind::Backlash { slot, .. }, ENGAGED_UP | ENGAGED_DOWN) => {
                    off(v[i + 1], y[*slot])
                }
                _ => false,
            });
        follows_away
            || self.transitions(m).iter().any(|&(i, ev, dir, _)| {
                let g = self.event_value(model, (i, ev), m, y, feed);
                match dir {
                    Direction::Rising => g > 0.0,
                    Direction::Falling => g < 0.0,
                    Direction::Either => false,
                }
            })
    }

    /// The slot of stage `i`'s first state (0 for a stage without one).
    fn slot(&self, i: usize) -> usize {
        match self.stages[i] {
            Kind::Hysteresis { slot, .. }
            | Kind::Backlash { slot, .. }
            | Kind::Rate { slot, .. }
            | Kind::Engine { slot, .. }
            | Kind::Linear { slot, .. } => slot,
            _ => 0,
        }
    }

    /// Enters mode `to` of stage `j` at an event at `y`, time `t` (the chain fed by `feed`):
    /// resets the stage's state, applies the entry rules, and settles the stages after a jump of
    /// the stage's output.
    pub(crate) fn enter<const N: usize>(
        &self,
        (model, feed): (&Model<N>, Feed),
        m: &mut ChainModes,
        (j, to): (usize, u8),
        y: &mut [f64; N],
        t: f64,
    ) -> Result<EngineEvent> {
        let from = *m;
        let (v, _) = self.signals(model, &from, y, feed);
        let mut what = EngineEvent::None;
        match self.stages[j] {
            Kind::Saturation { .. } | Kind::DeadZone { .. } => m.0[j] = to,
            Kind::Relay { .. } => {
                m.0[j] = to;
                self.settle((model, feed), m, j + 1, y, t)?;
                let vd = self.signals(model, m, y, feed).1[j];
                let back = if to == HIGH { vd < 0.0 } else { vd > 0.0 };
                if back {
                    return Err(Error::Numerical {
                        what: "chain loop",
                        detail: format!(
                            "sliding mode at t = {t}: after the relay of stage {j} switched, its \
                             input's rate {vd:.3e} points back across 0 (infinitely fast \
                             switching, Zeno); the loop has no ordinary solution here"
                        ),
                    });
                }
            }
            Kind::Hysteresis { m: lvl, slot, .. } => {
                m.0[j] = to;
                y[slot] = if to == HIGH { lvl } else { -lvl };
                self.settle((model, feed), m, j + 1, y, t)?;
            }
            Kind::Backlash { slot, .. } => {
                y[slot] = v[j + 1];
                m.0[j] = to;
            }
            Kind::Rate { r, slot } => {
                y[slot] = v[j + 1];
                m.0[j] = to;
                if to == TRACKING {
                    let vd = self.signals(model, m, y, feed).1[j];
                    m.0[j] = if vd > r {
                        SLEW_UP
                    } else if vd < -r {
                        SLEW_DOWN
                    } else {
                        TRACKING
                    };
                }
            }
            Kind::Engine { bl, slot, .. } => match to {
                ON_UPPER | ON_LOWER => {
                    let edge = if to == ON_UPPER { bl } else { -bl };
                    y[slot] = edge;
                    y[slot + 1] = 0.0;
                    let pushes = if to == ON_UPPER {
                        v[j] >= bl
                    } else {
                        v[j] <= -bl
                    };
                    if pushes {
                        m.0[j] = to;
                        what = EngineEvent::Impact;
                    } else {
                        m.0[j] = ENGINE_FREE;
                        what = EngineEvent::Touch;
                    }
                }
                _ => {
                    m.0[j] = ENGINE_FREE;
                    what = EngineEvent::Release;
                }
            },
            Kind::Linear { .. } => {}
        }
        Ok(what)
    }

    /// The modes a run starts in at `y` fed by `feed` (may adjust the stages' states: clamping,
    /// exact levels).
    pub(crate) fn initial<const N: usize>(
        &self,
        model: &Model<N>,
        y: &mut [f64; N],
        feed: Feed,
    ) -> Result<ChainModes> {
        let mut m = ChainModes([0; MAX_STAGES], self.stages.len() as u8);
        for (i, k) in self.stages.iter().enumerate() {
            m.0[i] = match *k {
                Kind::Relay { .. } => HIGH,
                Kind::Hysteresis { slot, .. } => {
                    if y[slot] >= 0.0 {
                        HIGH
                    } else {
                        LOW
                    }
                }
                Kind::Backlash { .. } => FREE,
                Kind::Rate { .. } => TRACKING,
                Kind::Engine { .. } => ENGINE_FREE,
                _ => INNER,
            };
        }
        self.settle((model, feed), &mut m, 0, y, 0.0)?;
        Ok(m)
    }

    /// Gives the stages `from..` the modes their inputs at `y` give them (see the module docs).
    fn settle<const N: usize>(
        &self,
        (model, feed): (&Model<N>, Feed),
        m: &mut ChainModes,
        from: usize,
        y: &mut [f64; N],
        t: f64,
    ) -> Result<()> {
        for i in from..self.stages.len() {
            let (v, vd) = self.signals(model, m, y, feed);
            let (x, xd) = (v[i], vd[i]);
            m.0[i] = match self.stages[i] {
                Kind::Saturation { d, .. } | Kind::DeadZone { w: d, .. } => {
                    if x > d || (x == d && xd > 0.0) {
                        UPPER
                    } else if x < -d || (x == -d && xd < 0.0) {
                        LOWER
                    } else {
                        INNER
                    }
                }
                Kind::Relay { .. } => {
                    if x > 0.0 {
                        HIGH
                    } else if x < 0.0 {
                        LOW
                    } else {
                        // On the switching surface: the level that moves `v` away from 0.
                        let mut hi = *m;
                        hi.0[i] = HIGH;
                        if self.signals(model, &hi, y, feed).1[i] >= 0.0 {
                            HIGH
                        } else {
                            let mut lo = *m;
                            lo.0[i] = LOW;
                            if self.signals(model, &lo, y, feed).1[i] > 0.0 {
                                return Err(Error::Numerical {
                                    what: "chain loop",
                                    detail: format!(
                                        "sliding mode at t = {t}: the relay of stage {i} starts on \
                                         its switching surface with either level moving its input \
                                         back across 0"
                                    ),
                                });
                            }
                            LOW
                        }
                    }
                }
                Kind::Hysteresis { m: lvl, h, slot } => {
                    let high = if x >= h {
                        true
                    } else if x <= -h {
                        false
                    } else {
                        y[slot] >= 0.0
                    };
                    y[slot] = if high { lvl } else { -lvl };
                    if high {
                        HIGH
                    } else {
                        LOW
                    }
                }
                Kind::Backlash { k, b, slot } => {
                    let (lo, hi) = (k * (x - b), k * (x + b));
                    let s = y[slot].max(lo).min(hi);
                    y[slot] = s;
                    if s == lo && xd > 0.0 {
                        ENGAGED_UP
                    } else if s == hi && xd < 0.0 {
                        ENGAGED_DOWN
                    } else {
                        FREE
                    }
                }
                Kind::Rate { r, slot } => {
                    let s = y[slot];
                    if s == x {
                        if xd > r {
                            SLEW_UP
                        } else if xd < -r {
                            SLEW_DOWN
                        } else {
                            TRACKING
                        }
                    } else if s < x {
                        SLEW_UP
                    } else {
                        SLEW_DOWN
                    }
                }
                Kind::Engine { bl, slot, .. } => {
                    let cur = m.0[i];
                    if cur == ON_UPPER && x < bl || cur == ON_LOWER && x > -bl {
                        ENGINE_FREE
                    } else if cur == ENGINE_FREE && y[slot] >= bl && x >= bl {
                        y[slot] = bl;
                        y[slot + 1] = 0.0;
                        ON_UPPER
                    } else if cur == ENGINE_FREE && y[slot] <= -bl && x <= -bl {
                        y[slot] = -bl;
                        y[slot + 1] = 0.0;
                        ON_LOWER
                    } else {
                        cur
                    }
                }
                Kind::Linear { .. } => INNER,
            };
        }
        Ok(())
    }
}
