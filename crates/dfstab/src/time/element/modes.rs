//! The element's side of [`Model`]: its output, `e'`, the right-hand side in each mode, the
//! events that end a mode, the resets on entering one and the mode a run starts in (the rules
//! are in the [parent module's docs](super)).

// Exact comparisons are intended: resets put the state exactly on the event surfaces.
#![allow(clippy::float_cmp)]

use super::{ElementMode, Ev, Model};
use crate::error::{Error, Result};
use crate::hybrid::Mode;
use crate::nonlinearity::{Coupling, Element};
use crate::ode::Direction;
use crate::statics::StaticNonlinearity;

use super::engine::sin_engine;

impl<const N: usize> Model<N> {
    /// The element output `u` in `mode` from `e` and the first element state.
    #[inline(always)]
    pub(crate) fn output_of(&self, mode: ElementMode, e: f64, s: f64) -> f64 {
        // The engine inline: it is the paper's, and the hot one (the measurement's quadrature
        // and section search call it at every sample); the other elements out of line.
        match self.coupling {
            Some(Coupling::Sine) => sin_engine(s),
            Some(Coupling::Identity) => s,
            None => self.output_other(mode, e, s),
        }
    }

    /// [`Model::output_of`] of every element but a single engine.
    fn output_other(&self, mode: ElementMode, e: f64, s: f64) -> f64 {
        use ElementMode as M;
        if let M::Chain(_) = mode {
            return self.chain_track_output(s);
        }
        // With a delay the element's input is the delayed `e`, in the first element slot; an
        // element with a state has its output there ([`crate::time::delayed`]).
        if self.delay.is_some() && self.m == 1 {
            return s;
        }
        let e = if self.delay.is_some() { s } else { e };
        match (self.element, mode) {
            (Element::Static { element }, mode) => match (element, mode) {
                (StaticNonlinearity::Saturation { slope, .. }, M::Inner) => slope * e,
                (StaticNonlinearity::Saturation { slope, breakpoint }, M::Upper) => {
                    slope * breakpoint
                }
                (StaticNonlinearity::Saturation { slope, breakpoint }, _) => -slope * breakpoint,
                (StaticNonlinearity::DeadZone { slope, half_width }, M::Upper) => {
                    slope * (e - half_width)
                }
                (StaticNonlinearity::DeadZone { slope, half_width }, M::Lower) => {
                    slope * (e + half_width)
                }
                (StaticNonlinearity::DeadZone { .. }, _) => 0.0,
                (StaticNonlinearity::Relay { level }, M::High)
                | (StaticNonlinearity::RelayHysteresis { level, .. }, M::High) => level,
                (StaticNonlinearity::Relay { level }, _)
                | (StaticNonlinearity::RelayHysteresis { level, .. }, _) => -level,
                (StaticNonlinearity::Backlash { slope, half_gap }, M::EngagedUp) => {
                    slope * (e - half_gap)
                }
                (StaticNonlinearity::Backlash { slope, half_gap }, M::EngagedDown) => {
                    slope * (e + half_gap)
                }
                (StaticNonlinearity::Backlash { .. }, _) => s,
                (StaticNonlinearity::Sine, _) => e.sin(),
                (other, mode) => crate::time::shapes::output(&other, mode, e),
            },
            (Element::RateLimit { .. }, M::Tracking) => e,
            (Element::RateLimit { .. }, _) => s,
            (Element::Engine { coupling, .. }, _) => match coupling {
                Coupling::Sine => sin_engine(s),
                Coupling::Identity => s,
            },
        }
    }

    /// The element output `u` of a state in `mode`.
    #[inline]
    pub(crate) fn output(&self, mode: ElementMode, y: &[f64; N]) -> f64 {
        if let ElementMode::Chain(m) = mode {
            return self.chain_output(&m, y);
        }
        self.output_of(mode, self.e(y), y[N - 2])
    }

    /// The output `u` of a chain in modes `m` (0 for a loop without a usable chain, which no
    /// driver runs: [`super::Runner::new`] refuses it).
    fn chain_output(&self, m: &crate::time::chain::ChainModes, y: &[f64; N]) -> f64 {
        match &self.chain {
            Some(Ok(c)) => c.values(m, y, c.input(self, y))[c.stages.len()],
            _ => 0.0,
        }
    }

    /// A chain's `u` from its tracked coordinate `s` ([`Model::track_s`]): `sin(beta)` (or
    /// `beta`) of a last engine, else `s` is `u` itself.
    fn chain_track_output(&self, s: f64) -> f64 {
        match &self.chain {
            Some(Ok(c)) if c.engine_last => match self.element {
                crate::nonlinearity::Element::Engine {
                    coupling: Coupling::Identity,
                    ..
                } => s,
                _ => s.sin(),
            },
            _ => s,
        }
    }

    /// The element coordinate the measurements track ([`crate::time::measure`]'s projections)
    /// of a state (`increment = false`) or of an increment of one (`true`) in `mode`: the first
    /// element slot, except for a chain without a last engine, where it is `u` (affine in the
    /// state within a mode, so the projection of the dense output is exact).
    #[inline(always)]
    pub(crate) fn track_s(&self, mode: ElementMode, y: &[f64; N], increment: bool) -> f64 {
        if self.chain.is_none() {
            return y[N - 2];
        }
        self.chain_track_s(mode, y, increment)
    }

    /// [`Model::track_s`] of a loop with a chain.
    fn chain_track_s(&self, mode: ElementMode, y: &[f64; N], increment: bool) -> f64 {
        match (&self.chain, mode) {
            (Some(Ok(c)), ElementMode::Chain(m)) if !c.engine_last => {
                if increment {
                    let mut ge = [0.0; N];
                    match c.input_slot {
                        // With a delay the chain's input is the carried `w`.
                        Some(s) => ge[s] = 1.0,
                        None => {
                            for (j, cj) in self.c.iter().enumerate() {
                                ge[j] = -cj;
                            }
                        }
                    }
                    let g = c.output_gradient(&m, y, ge);
                    g.iter().zip(y).map(|(a, b)| a * b).sum()
                } else {
                    self.chain_output(&m, y)
                }
            }
            _ => y[N - 2],
        }
    }

    /// `e'` of a state whose element output is `u`.
    #[inline]
    pub(crate) fn e_dot_from_u(&self, y: &[f64; N], u: f64) -> f64 {
        let ed = self.ca_x(y) + self.cb * u;
        if self.offset {
            ed + self.off_ed
        } else {
            ed
        }
    }

    /// [`Model::output`], out of line.
    #[inline(never)]
    pub(super) fn output_out_of_line(&self, mode: ElementMode, y: &[f64; N]) -> f64 {
        self.output(mode, y)
    }

    /// `e'` of a state in `mode`.
    #[inline]
    pub(crate) fn e_dot(&self, mode: ElementMode, y: &[f64; N]) -> f64 {
        if let ElementMode::Chain(m) = mode {
            return self.e_dot_from_u(y, self.chain_output(&m, y));
        }
        self.e_dot_of(mode, self.ca_x(y), self.e(y), y[N - 2])
    }

    /// `e'` from `-C A x`, `e` and the first element state.
    #[inline]
    pub(crate) fn e_dot_of(&self, mode: ElementMode, ca_x: f64, e: f64, s: f64) -> f64 {
        let u = self.output_of(mode, e, s);
        let ed = ca_x + self.cb * u;
        if self.offset {
            ed + self.off_ed
        } else {
            ed
        }
    }

    /// The right-hand side in `mode` for every element (the engine's rows as in
    /// [`crate::hybrid`]: eq. (3) when free, zero on a stop).
    pub(crate) fn flow(&self, mode: ElementMode, y: &[f64; N]) -> [f64; N] {
        match (self.element, mode) {
            (Element::Engine { wn, xi, .. }, ElementMode::Engine(m)) => {
                let mut dy = [0.0; N];
                self.linear_rhs(y, self.output(mode, y), &mut dy);
                if m == Mode::Free {
                    dy[N - 2] = y[N - 1];
                    dy[N - 1] = wn * wn * (self.e(y) - y[N - 2]) - 2.0 * xi * wn * y[N - 1];
                }
                dy
            }
            _ => self.rhs_mode(mode, y),
        }
    }

    /// The right-hand side of the non-engine elements in `mode`.
    pub(super) fn rhs_mode(&self, mode: ElementMode, y: &[f64; N]) -> [f64; N] {
        let mut dy = [0.0; N];
        self.rhs_mode_into(mode, y, &mut dy);
        dy
    }

    /// [`Model::rhs_mode`] written into `dy` (every entry: the unused slots are zeroed).
    #[inline]
    pub(super) fn rhs_mode_into(&self, mode: ElementMode, y: &[f64; N], dy: &mut [f64; N]) {
        *dy = [0.0; N];
        let ed = self.linear_rhs(y, self.output(mode, y), dy);
        dy[N - 2] = match (self.element, mode) {
            (
                Element::Static {
                    element: StaticNonlinearity::Backlash { slope, .. },
                },
                ElementMode::EngagedUp | ElementMode::EngagedDown,
            ) => slope * ed,
            (Element::RateLimit { .. }, ElementMode::Tracking) => ed,
            (Element::RateLimit { rate }, ElementMode::SlewUp) => rate,
            (Element::RateLimit { rate }, ElementMode::SlewDown) => -rate,
            _ => 0.0,
        };
    }

    /// The events that end `mode`: (function, direction, next mode); at most two.
    pub(crate) fn transitions(
        &self,
        mode: ElementMode,
    ) -> ([(Ev, Direction, ElementMode); 2], usize) {
        use Direction::{Falling as F, Rising as R};
        use ElementMode as M;
        let none = (Ev::E(0.0), F, M::Inner);
        let one = |a| ([a, none], 1);
        let two = |a, b| ([a, b], 2);
        match self.element {
            Element::Static { element } => match element {
                StaticNonlinearity::Saturation { breakpoint: d, .. }
                | StaticNonlinearity::DeadZone { half_width: d, .. } => match mode {
                    M::Upper => one((Ev::E(d), F, M::Inner)),
                    M::Lower => one((Ev::E(-d), R, M::Inner)),
                    _ => two((Ev::E(d), R, M::Upper), (Ev::E(-d), F, M::Lower)),
                },
                StaticNonlinearity::Relay { .. } => match mode {
                    M::High => one((Ev::E(0.0), F, M::Low)),
                    _ => one((Ev::E(0.0), R, M::High)),
                },
                StaticNonlinearity::RelayHysteresis { half_width: h, .. } => match mode {
                    M::High => one((Ev::E(-h), F, M::Low)),
                    _ => one((Ev::E(h), R, M::High)),
                },
                StaticNonlinearity::Backlash { slope, half_gap } => match mode {
                    M::EngagedUp => one((Ev::EDot(0.0), F, M::Free)),
                    M::EngagedDown => one((Ev::EDot(0.0), R, M::Free)),
                    _ => two(
                        (Ev::Edge(slope, half_gap), R, M::EngagedUp),
                        (Ev::Edge(slope, -half_gap), F, M::EngagedDown),
                    ),
                },
                StaticNonlinearity::Sine => ([none, none], 0),
                other => crate::time::shapes::transitions(&other, mode),
            },
            Element::RateLimit { rate } => match mode {
                M::SlewUp => one((Ev::CatchUp, F, M::Tracking)),
                M::SlewDown => one((Ev::CatchUp, R, M::Tracking)),
                _ => two(
                    (Ev::EDot(rate), R, M::SlewUp),
                    (Ev::EDot(-rate), F, M::SlewDown),
                ),
            },
            Element::Engine { .. } => ([none, none], 0),
        }
    }

    pub(super) fn event_value(&self, ev: Ev, mode: ElementMode, y: &[f64; N]) -> f64 {
        match ev {
            Ev::E(l) => self.e(y) - l,
            Ev::EDot(l) => self.e_dot(mode, y) - l,
            Ev::Edge(k, b) => k * (self.e(y) - b) - y[N - 2],
            Ev::CatchUp => self.e(y) - y[N - 2],
        }
    }

    /// Enters `to` from `from` at state `y`: resets the element state and applies the entry rules
    /// (the rate limiter slews at once if `|e'| > rate`; a relay that would slide is an error).
    pub(super) fn enter(
        &self,
        from: ElementMode,
        to: ElementMode,
        y: &mut [f64; N],
        t: f64,
    ) -> Result<ElementMode> {
        use ElementMode as M;
        match self.element {
            Element::Static { element } => match element {
                StaticNonlinearity::RelayHysteresis { level, .. } => {
                    y[N - 2] = if to == M::High { level } else { -level };
                }
                StaticNonlinearity::Backlash { .. } => y[N - 2] = self.output(from, y),
                StaticNonlinearity::Relay { .. } => {
                    let ed = self.e_dot(to, y);
                    let back = if to == M::High { ed < 0.0 } else { ed > 0.0 };
                    if back {
                        return Err(Error::Numerical {
                            what: "relay loop",
                            detail: format!(
                                "sliding mode at t = {t}: after the switch e' = {ed:.3e} points back across e = 0 \
                                 (infinitely fast switching, Zeno); the relay loop has no ordinary solution here"
                            ),
                        });
                    }
                }
                other => return self.enter_shape(&other, from, to, y, t),
            },
            Element::RateLimit { rate } => {
                y[N - 2] = self.output(from, y);
                if to == M::Tracking {
                    let ed = self.e_dot(M::Tracking, y);
                    return Ok(if ed > rate {
                        M::SlewUp
                    } else if ed < -rate {
                        M::SlewDown
                    } else {
                        M::Tracking
                    });
                }
            }
            Element::Engine { .. } => {}
        }
        Ok(to)
    }

    /// The mode a run starts in (see the module docs); may adjust the element state (clamping,
    /// exact levels).
    pub(crate) fn initial_mode(&self, y: &mut [f64; N]) -> Result<ElementMode> {
        use ElementMode as M;
        let e = self.e(y);
        Ok(match self.element {
            Element::Static { element } => match element {
                StaticNonlinearity::Saturation { breakpoint: d, .. }
                | StaticNonlinearity::DeadZone { half_width: d, .. } => {
                    if e > d {
                        M::Upper
                    } else if e < -d {
                        M::Lower
                    } else {
                        M::Inner
                    }
                }
                StaticNonlinearity::Sine => M::Inner,
                StaticNonlinearity::Relay { .. } => {
                    if e > 0.0 {
                        M::High
                    } else if e < 0.0 {
                        M::Low
                    } else if self.e_dot(M::High, y) >= 0.0 {
                        M::High
                    } else {
                        self.enter(M::High, M::Low, y, 0.0)?
                    }
                }
                StaticNonlinearity::RelayHysteresis { level, half_width } => {
                    hysteresis_start(level, half_width, e, &mut y[N - 2])
                }
                StaticNonlinearity::Backlash { slope, half_gap } => {
                    let (u, m) = backlash_start(slope, half_gap, e, y[N - 2], |m, u| {
                        y[N - 2] = u;
                        self.e_dot(m, y)
                    });
                    y[N - 2] = u;
                    m
                }
                other => self.initial_shape_mode(&other, y)?,
            },
            Element::RateLimit { .. } => {
                let u = y[N - 2];
                if u == e {
                    self.enter(M::Tracking, M::Tracking, y, 0.0)?
                } else if u < e {
                    M::SlewUp
                } else {
                    M::SlewDown
                }
            }
            Element::Engine { .. } => M::Engine(Mode::Free),
        })
    }
}

/// The relay with hysteresis at a run's start, input `e`: high above `half_width`, low below
/// `-half_width`, inside the band the side the output `out` is on; `out` set to the exact level.
pub(crate) fn hysteresis_start(level: f64, half_width: f64, e: f64, out: &mut f64) -> ElementMode {
    let high = if e >= half_width {
        true
    } else if e <= -half_width {
        false
    } else {
        *out >= 0.0
    };
    *out = if high { level } else { -level };
    if high {
        ElementMode::High
    } else {
        ElementMode::Low
    }
}

/// The backlash at a run's start, input `e`: the output `out` clamped into its gap
/// `[slope (e - half_gap), slope (e + half_gap)]`, engaged on the side the input's rate
/// `rate(mode, clamped)` (the input's derivative were the run in `mode`) drives it, free
/// otherwise. Returns the clamped output and the mode.
pub(crate) fn backlash_start(
    slope: f64,
    half_gap: f64,
    e: f64,
    out: f64,
    mut rate: impl FnMut(ElementMode, f64) -> f64,
) -> (f64, ElementMode) {
    let (lo, hi) = (slope * (e - half_gap), slope * (e + half_gap));
    let u = out.max(lo).min(hi);
    let m = if u == lo && rate(ElementMode::EngagedUp, u) > 0.0 {
        ElementMode::EngagedUp
    } else if u == hi && rate(ElementMode::EngagedDown, u) < 0.0 {
        ElementMode::EngagedDown
    } else {
        ElementMode::Free
    };
    (u, m)
}
