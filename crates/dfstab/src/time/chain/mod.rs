//! The time domain of a chain of stages (issue 24 item 1): every stage's state and events,
//! simulated event-exactly by the chain's driver (`driver.rs`), behind the same runner as one
//! element's.
//!
//! # The chain in the loop
//!
//! A [`Chain`] of more than one stage sits where the single element sits in
//! [`crate::time::element`]: `v_0 = e = -C x`, `v_{i+1} = stage_i(v_i)`, `u = v_len`. Each stage is
//! in a mode ([`ChainModes`], one code per stage); in a combination of modes the right-hand side is
//! smooth, and the chain's output `u` and every stage input `v_i` are functions of the state alone
//! (the linear part has `D = 0`, so `e' = -C A x - C B u` follows once `u` is known, and the
//! inputs' rates `v_i'` follow stage by stage from it).
//!
//! | stage | state | modes | events (on its input `v`, `v'` and its state `s`) |
//! |-------|-------|-------|------------------------------------------------|
//! | saturation, dead zone | none | inner, upper, lower | `v = +-d` |
//! | relay | none | high, low | `v = 0`; sliding (Zeno) is an error |
//! | relay with hysteresis | the level | high, low | `v = -h` falling, `v = +h` rising |
//! | backlash | `s` | engaged up/down, free | `v' = 0` (engaged to free), `k (v -+ b) = s` (free to engaged) |
//! | rate limiter | `s` | tracking, slewing up/down | `v' = +-rate`, `v = s` (back to tracking; at once slewing if `|v'| > rate`) |
//! | linear block | its states `z` | one | none |
//! | engine (last stage only) | `beta, beta'` | free, on the upper / lower stop | `beta = +-beta_l` (inelastic impact), `v = +-beta_l` (release) |
//!
//! These are the rules of the single element ([`crate::time::element`]) with the stage's input
//! `v` in place of `e`. After a stage whose output jumps (a relay switching), the stages after it
//! take the mode their new input gives them (a saturation its piece, a tracking rate limiter
//! starts slewing towards its new input, an engine on a stop is released if its command crossed
//! back).
//!
//! # The state
//!
//! The state vector is the linear part's `n` states, then the last stage's states (so that an
//! engine at the end of the chain has `beta`, `beta'` where an engine loop has them, and every
//! engine measurement applies), then the other stages' states in stage order. In the integration
//! array the last stage's states sit in the last two slots (as a single element's) and the others
//! right after the linear states; the capacity takes `n + pre + 2` entries (`pre` the states of
//! the stages but the last).
//!
//! # The delay
//!
//! A loop `L(s) e^{-s tau}` with a chain has its delay where one element's is
//! ([`crate::time::delayed`]: `u(t) = N(e(t - tau))`): on the linear part's output, so the
//! chain's first stage sees `v_0 = w(t) = e(t - tau)` and the stages after it follow without a
//! delay. The chain's rules are unchanged with `w`, `w'` read from the history's dense output in
//! place of `e`, `e'` (`delayed.rs`, on the delayed driver of the elements with a state: one
//! event loop, the steps of at most `tau`, the breaking points a delay after every stage's event,
//! a jump of `w` there settled as at a start). Every stage's event is located on the step's dense
//! output with `w` of the same time, so the first stage's switches are as exact as the crossings
//! of `e` they follow. `w` is also carried in a slot of its own after the stages' states
//! (`n + pre`, reset to the history's value at every restart; the capacity takes one entry more),
//! so that the measurements read the chain's output from the state; the state vectors reported
//! are the linear part's and the stages' states, as without a delay. The exact orbits are the
//! delayed ones ([`crate::time::delayed::orbit`]: the history in the state, the multipliers'
//! accuracy by refinement), and the delayed continuation, margins and attractors follow.
//!
//! # One path
//!
//! A chain of one stage never comes here: it is its element ([`Chain::single`]) and runs the
//! element's own code, bit for bit (with a delay too). What a longer chain does not take yet is
//! refused by name: shaped elements, the `sin x` element and an engine before the last stage
//! (refused when the loop is built, [`crate::time::TimeLoop::with_chain`]). Periodic orbits and
//! their continuation take the chain ([`orbit`]: the chain's driver, with the exact monodromy of
//! `monodromy.rs`, a saltation matrix at every stage's event; with a delay the delayed orbits).

// Exact comparisons are intended: resets put the state exactly on the event surfaces.
#![allow(clippy::float_cmp)]

pub mod balance;
pub mod biased;
pub(crate) mod delayed;
pub mod df;
pub(crate) mod driver;
pub mod linear_range;
pub(crate) mod monodromy;
pub mod orbit;
mod stages;
mod start;
pub mod table;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::lti::StateSpace;
use crate::nonlinearity::chain::MAX_STAGES;
use crate::nonlinearity::{Chain, Coupling, Element, Stage};
use crate::statics::StaticNonlinearity;
use crate::time::element::Model;

/// The modes of a chain's stages, one code per stage in stage order (unused entries 0); the
/// codes are those of [`crate::time::ElementMode`]'s regimes, stage by stage (the module docs).
/// Serialised as the stages' mode names joined by ` > ` (`slew-up > upper`), as the CSV
/// history's `mode` column shows them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChainModes(pub [u8; MAX_STAGES], pub u8);

/// The names of the mode codes ([`code`]), in code order.
const MODE_NAMES: [&str; 14] = [
    "inner",
    "upper",
    "lower",
    "high",
    "low",
    "engaged-up",
    "engaged-down",
    "free",
    "tracking",
    "slew-up",
    "slew-down",
    "engine-free",
    "on-upper-stop",
    "on-lower-stop",
];

impl Serialize for ChainModes {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let names: Vec<&str> = self.0[..usize::from(self.1).min(MAX_STAGES)]
            .iter()
            .map(|&c| MODE_NAMES.get(usize::from(c)).copied().unwrap_or("?"))
            .collect();
        s.serialize_str(&names.join(" > "))
    }
}

impl<'de> Deserialize<'de> for ChainModes {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        let mut m = [0u8; MAX_STAGES];
        let parts: Vec<&str> = text.split(" > ").collect();
        if parts.len() > MAX_STAGES {
            return Err(serde::de::Error::custom(
                "more modes than stages of a chain",
            ));
        }
        for (k, p) in parts.iter().enumerate() {
            let c = MODE_NAMES
                .iter()
                .position(|n| n == p)
                .ok_or_else(|| serde::de::Error::custom(format!("unknown chain mode `{p}`")))?;
            m[k] = c as u8;
        }
        Ok(ChainModes(m, parts.len() as u8))
    }
}

/// The mode codes of [`ChainModes`].
pub(crate) mod code {
    /// Saturation or dead zone between its breakpoints; a linear block.
    pub const INNER: u8 = 0;
    /// Saturation or dead zone above its upper breakpoint.
    pub const UPPER: u8 = 1;
    /// Saturation or dead zone below its lower breakpoint.
    pub const LOWER: u8 = 2;
    /// Relay at `+M`.
    pub const HIGH: u8 = 3;
    /// Relay at `-M`.
    pub const LOW: u8 = 4;
    /// Backlash driven by the upper side of its gap.
    pub const ENGAGED_UP: u8 = 5;
    /// Backlash driven by the lower side of its gap.
    pub const ENGAGED_DOWN: u8 = 6;
    /// Backlash inside its gap.
    pub const FREE: u8 = 7;
    /// Rate limiter following its input.
    pub const TRACKING: u8 = 8;
    /// Rate limiter slewing up.
    pub const SLEW_UP: u8 = 9;
    /// Rate limiter slewing down.
    pub const SLEW_DOWN: u8 = 10;
    /// Engine between its stops.
    pub const ENGINE_FREE: u8 = 11;
    /// Engine on its upper stop.
    pub const ON_UPPER: u8 = 12;
    /// Engine on its lower stop.
    pub const ON_LOWER: u8 = 13;
}

impl ChainModes {
    /// Whether an engine of the chain rests on a stop.
    pub fn on_engine_stop(&self) -> bool {
        self.0
            .iter()
            .any(|&c| c == code::ON_UPPER || c == code::ON_LOWER)
    }
}

/// One stage of the time-domain chain, with the slot of its first state in the integration array.
#[derive(Debug, Clone)]
pub(crate) enum Kind {
    Saturation {
        k: f64,
        d: f64,
    },
    DeadZone {
        k: f64,
        w: f64,
    },
    Relay {
        m: f64,
    },
    Hysteresis {
        m: f64,
        h: f64,
        slot: usize,
    },
    Backlash {
        k: f64,
        b: f64,
        slot: usize,
    },
    Rate {
        r: f64,
        slot: usize,
    },
    Engine {
        wn: f64,
        xi: f64,
        bl: f64,
        sine: bool,
        slot: usize,
    },
    Linear {
        /// Its order and its `A` (row-major), `B`, `C`, `D`.
        ord: usize,
        a: Vec<f64>,
        b: Vec<f64>,
        c: Vec<f64>,
        d: f64,
        slot: usize,
    },
}

/// A chain of more than one stage in the time domain (see the module docs).
#[derive(Debug, Clone)]
pub(crate) struct ChainModel {
    pub(crate) stages: Vec<Kind>,
    /// States of the stages but the last, in the slots `n..n + pre`.
    pub(crate) pre: usize,
    /// States of the last stage (0, 1 or 2), in the slots `N - 2..`; 0 when the last stage is a
    /// linear block (whose states are then among the `pre`).
    pub(crate) last: usize,
    /// The last stage is the engine.
    pub(crate) engine_last: bool,
    /// With a delay, the slot `n + pre` (after the stages' states) carrying the delayed input
    /// `w = e(t - tau)` the first stage sees (the module docs' *The delay*); `None` without one.
    pub(crate) input_slot: Option<usize>,
}

/// The number of states a stage of a chain has in the time domain.
fn stage_states(s: &Stage) -> Result<usize> {
    Ok(match s {
        Stage::Linear(b) => StateSpace::from_tf(&b.tf)?.order(),
        Stage::Element(e) => super::states_of(e),
    })
}

/// The last stage's states go to the end slots when it is an element (see the module docs).
fn last_in_end_slots(chain: &Chain) -> bool {
    matches!(chain.stages().last(), Some(Stage::Element(_)))
}

/// `(pre, last)`: the states of the stages but the last, and of the last (see [`ChainModel`]).
pub(crate) fn layout(chain: &Chain) -> Result<(usize, usize)> {
    let mut counts = Vec::with_capacity(chain.len());
    for s in chain.stages() {
        counts.push(stage_states(s)?);
    }
    let total: usize = counts.iter().sum();
    if last_in_end_slots(chain) {
        let last = counts.last().copied().unwrap_or(0);
        Ok((total - last, last))
    } else {
        Ok((total, 0))
    }
}

/// The names of a chain's states, in state-vector order (the last stage's, then the others'):
/// `beta`, `beta_dot` of an engine, `u<i>` of a rate limiter or backlash of stage `i`, `level<i>`
/// of a relay with hysteresis, `z<i>_<k>` of a linear block.
pub(crate) fn state_names(chain: &Chain) -> Result<Vec<String>> {
    let names = |i: usize, s: &Stage| -> Result<Vec<String>> {
        Ok(match s {
            Stage::Element(Element::Engine { .. }) => vec!["beta".into(), "beta_dot".into()],
            Stage::Element(Element::Static {
                element: StaticNonlinearity::RelayHysteresis { .. },
            }) => vec![format!("level{i}")],
            Stage::Linear(_) => (0..stage_states(s)?).map(|k| format!("z{i}_{k}")).collect(),
            _ => (0..stage_states(s)?).map(|_| format!("u{i}")).collect(),
        })
    };
    let st = chain.stages();
    let mut v = Vec::new();
    let end = last_in_end_slots(chain);
    if end {
        v.extend(names(st.len() - 1, &st[st.len() - 1])?);
    }
    let upto = if end { st.len() - 1 } else { st.len() };
    for (i, s) in st[..upto].iter().enumerate() {
        v.extend(names(i, s)?);
    }
    Ok(v)
}

/// Checks that the time domain takes `chain` (see the module docs).
///
/// # Errors
///
/// [`Error::InvalidParameter`] naming `nonlinearity[i]` for a stage it does not take.
pub(crate) fn check(chain: &Chain) -> Result<()> {
    let len = chain.len();
    for (i, s) in chain.stages().iter().enumerate() {
        let refuse = |why: &str| {
            Err(Error::invalid(
                format!("nonlinearity[{i}]"),
                i as f64,
                format!("the time domain of a chain {why}"),
            ))
        };
        match s {
            Stage::Element(Element::Engine { .. }) if i + 1 != len => {
                return refuse("takes the engine as its last stage only");
            }
            Stage::Element(Element::Static { element }) => match element {
                StaticNonlinearity::Saturation { .. }
                | StaticNonlinearity::DeadZone { .. }
                | StaticNonlinearity::Relay { .. }
                | StaticNonlinearity::RelayHysteresis { .. }
                | StaticNonlinearity::Backlash { .. } => {}
                other => {
                    return refuse(&format!(
                        "takes saturation, dead zone, relays, backlash, rate limits, linear \
                         blocks and a last engine so far, not {}",
                        Element::Static { element: *other }.kind().name()
                    ));
                }
            },
            _ => {}
        }
    }
    Ok(())
}

impl ChainModel {
    /// The chain for a loop of order `n` integrated at capacity `cap` (checked by [`check`]),
    /// with the slot of the delayed input when `delayed` (the module docs' *The delay*).
    pub(crate) fn new(chain: &Chain, n: usize, cap: usize, delayed: bool) -> Result<Self> {
        check(chain)?;
        let (pre, last) = layout(chain)?;
        if n + pre + usize::from(delayed) + 2 > cap {
            return Err(Error::invalid(
                "nonlinearity",
                (n + pre) as f64,
                format!("the chain's states do not fit the integration capacity {cap}"),
            ));
        }
        let end = last_in_end_slots(chain);
        let len = chain.len();
        let mut next = n;
        let mut stages = Vec::with_capacity(len);
        for (i, s) in chain.stages().iter().enumerate() {
            let k = stage_states(s)?;
            let slot = if end && i + 1 == len { cap - 2 } else { next };
            if !(end && i + 1 == len) {
                next += k;
            }
            stages.push(match s {
                Stage::Linear(b) => {
                    let ss = StateSpace::from_tf(&b.tf)?;
                    let o = ss.order();
                    Kind::Linear {
                        ord: o,
                        a: (0..o * o).map(|q| ss.a[(q / o, q % o)]).collect(),
                        b: ss.b.iter().copied().collect(),
                        c: ss.c.iter().copied().collect(),
                        d: ss.d,
                        slot,
                    }
                }
                Stage::Element(e) => match *e {
                    Element::RateLimit { rate } => Kind::Rate { r: rate, slot },
                    Element::Engine {
                        xi,
                        wn,
                        beta_limit_deg,
                        coupling,
                    } => Kind::Engine {
                        wn,
                        xi,
                        bl: beta_limit_deg.to_radians(),
                        sine: coupling == Coupling::Sine,
                        slot,
                    },
                    Element::Static { element } => match element {
                        StaticNonlinearity::Saturation { slope, breakpoint } => Kind::Saturation {
                            k: slope,
                            d: breakpoint,
                        },
                        StaticNonlinearity::DeadZone { slope, half_width } => Kind::DeadZone {
                            k: slope,
                            w: half_width,
                        },
                        StaticNonlinearity::Relay { level } => Kind::Relay { m: level },
                        StaticNonlinearity::RelayHysteresis { level, half_width } => {
                            Kind::Hysteresis {
                                m: level,
                                h: half_width,
                                slot,
                            }
                        }
                        StaticNonlinearity::Backlash { slope, half_gap } => Kind::Backlash {
                            k: slope,
                            b: half_gap,
                            slot,
                        },
                        // Refused by `check`.
                        _ => unreachable!("checked by chain::check"),
                    },
                },
            });
        }
        Ok(ChainModel {
            stages,
            pre,
            last,
            engine_last: matches!(stages_last(chain), Some(Element::Engine { .. })),
            input_slot: delayed.then_some(n + pre),
        })
    }

    /// The first stage's input `v_0` of a state: `e = -C x`, or with a delay the delayed input
    /// carried in its slot.
    #[inline]
    pub(crate) fn input<const N: usize>(&self, model: &Model<N>, y: &[f64; N]) -> f64 {
        match self.input_slot {
            Some(s) => y[s],
            None => model.e(y),
        }
    }

    /// The output of stage `i` of kind `k` in mode `m` from its input `v`.
    #[inline]
    fn out<const N: usize>(k: &Kind, m: u8, v: f64, y: &[f64; N]) -> f64 {
        use code::*;
        match *k {
            Kind::Saturation { k, d } => match m {
                UPPER => k * d,
                LOWER => -k * d,
                _ => k * v,
            },
            Kind::DeadZone { k, w } => match m {
                UPPER => k * (v - w),
                LOWER => k * (v + w),
                _ => 0.0,
            },
            Kind::Relay { m: lvl } | Kind::Hysteresis { m: lvl, .. } => {
                if m == HIGH {
                    lvl
                } else {
                    -lvl
                }
            }
            Kind::Backlash { k, b, slot } => match m {
                ENGAGED_UP => k * (v - b),
                ENGAGED_DOWN => k * (v + b),
                _ => y[slot],
            },
            Kind::Rate { slot, .. } => match m {
                TRACKING => v,
                _ => y[slot],
            },
            Kind::Engine { sine, slot, .. } => {
                if sine {
                    y[slot].sin()
                } else {
                    y[slot]
                }
            }
            Kind::Linear {
                ord,
                ref c,
                d,
                slot,
                ..
            } => d * v + (0..ord).map(|q| c[q] * y[slot + q]).sum::<f64>(),
        }
    }

    /// The inputs `v_0 = e, ..., v_len = u` of the stages in modes `m` at state `y`.
    #[inline]
    pub(crate) fn values<const N: usize>(
        &self,
        m: &ChainModes,
        y: &[f64; N],
        e: f64,
    ) -> [f64; MAX_STAGES + 1] {
        let mut v = [0.0; MAX_STAGES + 1];
        v[0] = e;
        for (i, k) in self.stages.iter().enumerate() {
            v[i + 1] = Self::out(k, m.0[i], v[i], y);
        }
        v
    }

    /// The rates `v_0' = e', ..., v_len' = u'` from the inputs `v` (of [`ChainModel::values`]).
    pub(crate) fn rates<const N: usize>(
        &self,
        m: &ChainModes,
        y: &[f64; N],
        v: &[f64; MAX_STAGES + 1],
        e_dot: f64,
    ) -> [f64; MAX_STAGES + 1] {
        use code::*;
        let mut vd = [0.0; MAX_STAGES + 1];
        vd[0] = e_dot;
        for (i, k) in self.stages.iter().enumerate() {
            let (mi, x, xd) = (m.0[i], v[i], vd[i]);
            vd[i + 1] = match *k {
                Kind::Saturation { k, .. } => {
                    if mi == INNER {
                        k * xd
                    } else {
                        0.0
                    }
                }
                Kind::DeadZone { k, .. } => {
                    if mi == INNER {
                        0.0
                    } else {
                        k * xd
                    }
                }
                Kind::Relay { .. } | Kind::Hysteresis { .. } => 0.0,
                Kind::Backlash { k, .. } => {
                    if mi == FREE {
                        0.0
                    } else {
                        k * xd
                    }
                }
                Kind::Rate { r, .. } => match mi {
                    TRACKING => xd,
                    SLEW_UP => r,
                    _ => -r,
                },
                Kind::Engine { sine, slot, .. } => {
                    let bd = if mi == ENGINE_FREE { y[slot + 1] } else { 0.0 };
                    if sine {
                        y[slot].cos() * bd
                    } else {
                        bd
                    }
                }
                Kind::Linear {
                    ord,
                    ref a,
                    ref b,
                    ref c,
                    d,
                    slot,
                } => {
                    let mut s = d * xd;
                    for p in 0..ord {
                        let zd =
                            b[p] * x + (0..ord).map(|q| a[p * ord + q] * y[slot + q]).sum::<f64>();
                        s += c[p] * zd;
                    }
                    s
                }
            };
        }
        vd
    }

    /// Writes the stages' state derivatives into `dy` from the inputs `v` and rates `vd`.
    pub(crate) fn state_rhs<const N: usize>(
        &self,
        m: &ChainModes,
        y: &[f64; N],
        v: &[f64; MAX_STAGES + 1],
        vd: &[f64; MAX_STAGES + 1],
        dy: &mut [f64; N],
    ) {
        use code::*;
        for (i, k) in self.stages.iter().enumerate() {
            let mi = m.0[i];
            match *k {
                Kind::Saturation { .. } | Kind::DeadZone { .. } | Kind::Relay { .. } => {}
                Kind::Hysteresis { slot, .. } => dy[slot] = 0.0,
                Kind::Backlash { k, slot, .. } => {
                    dy[slot] = if mi == FREE { 0.0 } else { k * vd[i] };
                }
                Kind::Rate { r, slot } => {
                    dy[slot] = match mi {
                        TRACKING => vd[i],
                        SLEW_UP => r,
                        _ => -r,
                    };
                }
                Kind::Engine { wn, xi, slot, .. } => {
                    if mi == ENGINE_FREE {
                        dy[slot] = y[slot + 1];
                        dy[slot + 1] = wn * wn * (v[i] - y[slot]) - 2.0 * xi * wn * y[slot + 1];
                    } else {
                        dy[slot] = 0.0;
                        dy[slot + 1] = 0.0;
                    }
                }
                Kind::Linear {
                    ord,
                    ref a,
                    ref b,
                    slot,
                    ..
                } => {
                    for p in 0..ord {
                        dy[slot + p] = b[p] * v[i]
                            + (0..ord).map(|q| a[p * ord + q] * y[slot + q]).sum::<f64>();
                    }
                }
            }
        }
    }

    /// The gradient of the chain's output `u` with respect to the state in modes `m` (exact where
    /// every stage is affine in its mode, as all but the engine's `sin(beta)` are), given the
    /// gradient `ge` of `e`.
    pub(crate) fn output_gradient<const N: usize>(
        &self,
        m: &ChainModes,
        y: &[f64; N],
        ge: [f64; N],
    ) -> [f64; N] {
        let mut g = ge;
        for (i, k) in self.stages.iter().enumerate() {
            g = Self::stage_gradient(k, m.0[i], &g, y);
        }
        g
    }

    /// The gradient of a stage's output in mode `mi` from the gradient `g` of its input (the
    /// step of [`ChainModel::output_gradient`], and of the chain's monodromy).
    pub(crate) fn stage_gradient<const N: usize>(
        k: &Kind,
        mi: u8,
        g: &[f64; N],
        y: &[f64; N],
    ) -> [f64; N] {
        use code::*;
        let g = *g;
        let unit = |slot: usize| {
            let mut u = [0.0; N];
            u[slot] = 1.0;
            u
        };
        let scale = |g: [f64; N], k: f64| g.map(|x| k * x);
        match *k {
            Kind::Saturation { k, .. } => scale(g, if mi == INNER { k } else { 0.0 }),
            Kind::DeadZone { k, .. } => scale(g, if mi == INNER { 0.0 } else { k }),
            Kind::Relay { .. } | Kind::Hysteresis { .. } => [0.0; N],
            Kind::Backlash { k, slot, .. } => {
                if mi == FREE {
                    unit(slot)
                } else {
                    scale(g, k)
                }
            }
            Kind::Rate { slot, .. } => {
                if mi == TRACKING {
                    g
                } else {
                    unit(slot)
                }
            }
            Kind::Engine { sine, slot, .. } => {
                scale(unit(slot), if sine { y[slot].cos() } else { 1.0 })
            }
            Kind::Linear {
                ord,
                ref c,
                d,
                slot,
                ..
            } => {
                let mut h = scale(g, d);
                for q in 0..ord {
                    h[slot + q] += c[q];
                }
                h
            }
        }
    }
}

/// The chain's last stage when it is an element.
fn stages_last(chain: &Chain) -> Option<Element> {
    match chain.stages().last() {
        Some(Stage::Element(e)) => Some(*e),
        _ => None,
    }
}
