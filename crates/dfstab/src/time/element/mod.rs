//! Time-domain models of every [`Element`], and the event-driven driver of the general loop.
//!
//! # Modes, events and resets
//!
//! Within a mode the right-hand side is smooth; a mode ends at an event located on the dense
//! output ([`crate::ode::locate_first_event`], Brent-refined), where the state is reset and the
//! integrator restarted. With `e = -C x`, `e' = -C (A x + B u)`:
//!
//! - **Saturation** `u = k clamp(e, -d, d)`: `Inner` (`u = k e`) to `Upper` (`u = k d`) when `e - d`
//!   rises through 0, back when it falls; `Lower` likewise at `e = -d`. **Dead zone**
//!   `u = k (e - clamp(e, -w, w))` has the same modes. **Sine** `u = sin e` is smooth (one mode).
//! - **Relay** `u = M sign e`: `High` to `Low` when `e` falls through 0, back when it rises. If
//!   after a switch `e'` (with the new level) points back across `e = 0`, the motion would slide
//!   along the switching surface (infinitely many switches in finite time): an
//!   [`Error::Numerical`](crate::error::Error::Numerical) rather than chattering.
//! - **Relay with hysteresis** (state: the level `+-M`): `High` to `Low` when `e` falls through
//!   `-h`; `Low` to `High` when `e` rises through `+h`.
//! - **Backlash** (state `u`): `EngagedUp` (`u = k (e - b)`, the state follows with `u' = k e'`)
//!   to `Free` (`u' = 0`) when `e'` falls through 0; `EngagedDown` (`u = k (e + b)`) to `Free` when
//!   `e'` rises through 0; `Free` to `EngagedUp` when `k (e - b) - u` rises through 0, to
//!   `EngagedDown` when `k (e + b) - u` falls through 0. Entering a mode sets the state to the
//!   current output exactly (`u` is continuous), so the next event function starts at exactly 0.
//! - **Rate limiter** (state `u`): `Tracking` (`u = e`) to `SlewUp` (`u' = +rate`) when `e'` rises
//!   through `rate`, to `SlewDown` when it falls through `-rate`; `SlewUp` (`SlewDown`) back to
//!   `Tracking` when `e - u` falls (rises) through 0. On entering `Tracking` with `|e'| > rate`
//!   the limiter slews at once.
//! - **Engine**: eqs. (3)-(4) with inelastic impact, dwell and release, exactly as
//!   [`crate::hybrid`] (whose driver is used unchanged; command `beta_c = e`, `u = sin(beta)` or
//!   `beta`).
//!
//! # The mode from the state
//!
//! [`ElementMode`] is derived from the state when a run starts (so a section point of an orbit
//! is a state vector alone): the piece of saturation and dead zone from `e`; the relay's level
//! from the sign of `e` (at `e = 0`: the level that moves `e` away from 0); the hysteresis level
//! from the sign of its state; backlash: `u` is first clamped into `[k (e - b), k (e + b)]`, and it
//! is engaged if on an edge with `e'` moving it along, else free; rate limiter: tracking if
//! `u = e` (slewing at once if `|e'| > rate`), else slewing towards `e`.
//!
//! # Hazards
//!
//! - A backlash reversal (`EngagedUp` to `Free`) happens exactly at a maximum of `e`, which is the
//!   Poincaré section of [`crate::time::orbit`]: the return map is not smooth there in every
//!   direction, and Newton may stall (it then says so).
//! - Sliding on a relay surface is reported, not regularised: there is no Filippov solution here.
// Exact comparisons are intended: resets put the state exactly on the event surfaces.
#![allow(clippy::float_cmp)]

mod driver;
mod engine;
mod linear;
mod modes;
pub(crate) use modes::{backlash_start, hysteresis_start};

use serde::{Deserialize, Serialize};

use crate::hybrid::Mode;
use crate::nonlinearity::{Coupling, Element};
use crate::time::chain::ChainModel;
use crate::time::TimeLoop;

pub(crate) use driver::{require_events, Runner, Seg, Switched, Switching};
use linear::{nonzero, sparse_dot, AxForm, SparseRows, SMALL};

/// The regime of the element (see the module docs for which element uses which).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ElementMode {
    /// Saturation or dead zone between the breakpoints; the sine element always.
    Inner,
    /// Saturation or dead zone above the upper breakpoint.
    Upper,
    /// Saturation or dead zone below the lower breakpoint.
    Lower,
    /// Relay (with or without hysteresis) at `+M`.
    High,
    /// Relay (with or without hysteresis) at `-M`.
    Low,
    /// Backlash driven by the upper side of the gap, `u = k (e - b)`.
    EngagedUp,
    /// Backlash driven by the lower side of the gap, `u = k (e + b)`.
    EngagedDown,
    /// Backlash inside the gap, `u` held.
    Free,
    /// Rate limiter following its input, `u = e`.
    Tracking,
    /// Rate limiter slewing up at `+rate`.
    SlewUp,
    /// Rate limiter slewing down at `-rate`.
    SlewDown,
    /// The engine in the given regime of [`crate::hybrid`].
    Engine(Mode),
    /// A piecewise-linear shaped element ([`crate::statics::shapes`]) on piece `i`, between its
    /// breakpoints `i - 1` and `i`.
    Piece(u8),
    /// A chain of more than one stage ([`crate::time::chain`]): the mode of every stage
    /// (serialised as their names, `slew-up > upper`).
    #[serde(untagged)]
    Chain(crate::time::chain::ChainModes),
}

impl ElementMode {
    /// Whether the engine (of a chain, its engine) rests on a stop.
    pub fn on_engine_stop(&self) -> bool {
        match self {
            ElementMode::Engine(m) => matches!(m, Mode::OnUpperStop | Mode::OnLowerStop),
            ElementMode::Chain(c) => c.on_engine_stop(),
            _ => false,
        }
    }
}

/// An event function of a mode.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Ev {
    /// `e - level`.
    E(f64),
    /// `e' - level`.
    EDot(f64),
    /// `k (e - offset) - s`.
    Edge(f64, f64),
    /// `e - s`.
    CatchUp,
}

/// The loop on a state of capacity `N`: linear states `0..n`, element states at `N - 2`, `N - 1`.
pub(crate) struct Model<const N: usize> {
    pub(crate) n: usize,
    pub(crate) a: Vec<f64>,
    pub(crate) b: Vec<f64>,
    pub(crate) c: Vec<f64>,
    /// How `A x` is summed ([`Model::linear_rhs_only`]): over the nonzero entries, or over
    /// padded columns when `A` is dense.
    ax: AxForm<N>,
    /// The nonzero entries `(j, c_j)` of `C`, in the order of `j`.
    c_nz: Vec<(usize, f64)>,
    /// `B` padded with zeros to `N` entries (the columns form).
    b_pad: [f64; N],
    /// `-C A` and `-C B`: `e' = -C A x - C B u`.
    pub(crate) ca: Vec<f64>,
    /// The nonzero entries `(j, (-C A)_j)`, in the order of `j`.
    ca_nz: Vec<(usize, f64)>,
    pub(crate) cb: f64,
    pub(crate) element: Element,
    /// The engine's stop angle, rad (0 for other elements).
    pub(crate) beta_limit: f64,
    /// How many element states are in use (0, 1 or 2).
    pub(crate) m: usize,
    /// The attitude's state index of a vehicle loop.
    pub(crate) theta: Option<usize>,
    /// The engine's coupling, for engine loops.
    coupling: Option<Coupling>,
    /// `-C` and `-C A` padded with zeros to `N` entries, for the projections of small loops
    /// ([`Model::e_ca_x`]).
    neg_c_pad: [f64; N],
    ca_pad: [f64; N],
    /// A constant external input over the segment being integrated ([`Model::with_input`]):
    /// `x' = A x + B u + off_x`, `e = -C x + off_e`; `off_ed = -C off_x` is its part of `e'`.
    offset: bool,
    off_x: Vec<f64>,
    off_e: f64,
    off_ed: f64,
    /// The loop's delay ([`crate::time::delayed`]): the element's input is then the delayed
    /// `e(t - tau)`, carried in the first element slot.
    pub(crate) delay: Option<crate::time::history::Delay>,
    /// The components the integrator's error norm averages over: the loop's norm capacity
    /// ([`crate::time`]'s *Capacity*), whatever `N`.
    pub(crate) norm_len: usize,
    /// A chain of more than one stage ([`crate::time::chain`]), or why its model could not be
    /// built at this capacity; `None` for a single element.
    pub(crate) chain: Option<std::result::Result<ChainModel, String>>,
    /// The chain's states in the slots `n..n + pre` (0 for a single element).
    pub(crate) pre: usize,
}

impl<const N: usize> Model<N> {
    /// The chain's model of a loop whose nonlinearity is a chain of several stages, `None` for a
    /// single element: one refusal for every driver and start (the undelayed runner, the delayed
    /// driver, the chain's start modes).
    ///
    /// # Errors
    ///
    /// [`crate::Error::InvalidParameter`] naming `nonlinearity` when the chain's model could not
    /// be built at this capacity (the reason kept in [`Model::chain`]).
    pub(crate) fn chain_model(&self) -> crate::error::Result<Option<&ChainModel>> {
        match &self.chain {
            Some(Ok(c)) => Ok(Some(c)),
            Some(Err(why)) => Err(crate::error::Error::invalid(
                "nonlinearity",
                self.pre as f64,
                why.clone(),
            )),
            None => Ok(None),
        }
    }

    pub(crate) fn new(lp: &TimeLoop) -> Self {
        let n = lp.order();
        let l = &lp.linear;
        let a = (0..n * n).map(|k| l.a[(k / n, k % n)]).collect();
        let chain = lp
            .chain
            .as_ref()
            .map(|c| ChainModel::new(c, n, N, lp.delay.is_some()).map_err(|e| e.to_string()));
        let pre = match &chain {
            Some(Ok(c)) => c.pre,
            _ => 0,
        };
        let beta_limit = match lp.element {
            Element::Engine { beta_limit_deg, .. } => beta_limit_deg.to_radians(),
            _ => 0.0,
        };
        let ca: Vec<f64> = (0..n)
            .map(|j| -(0..n).map(|i| l.c[i] * l.a[(i, j)]).sum::<f64>())
            .collect();
        let cb = -l.c.dot(&l.b);
        let c_nz = nonzero(l.c.iter().copied());
        let ca_nz = nonzero(ca.iter().copied());
        let rows: Vec<Vec<(usize, f64)>> = (0..n)
            .map(|i| nonzero((0..n).map(|j| l.a[(i, j)])))
            .chain(std::iter::once(nonzero(l.c.iter().map(|c| -c))))
            .collect();
        let nnz: usize = rows.iter().map(Vec::len).sum();
        // One scalar multiply-add per nonzero entry against `n N / 2` two-wide vector ones
        // over the padded columns.
        // Small loops (the paper's: 3 states at capacity 8) take the columns whatever their
        // sparsity: a few fixed-length vector loops cost less than the bookkeeping of the rows.
        let ax = if 2 * nnz <= n * N && n * N > SMALL {
            AxForm::Sparse(SparseRows::new(rows))
        } else {
            AxForm::Columns(
                (0..n)
                    .map(|j| {
                        std::array::from_fn(|i| {
                            if i < n {
                                l.a[(i, j)]
                            } else if i == N - 1 {
                                -l.c[j]
                            } else {
                                0.0
                            }
                        })
                    })
                    .collect(),
            )
        };
        let ca_pad = std::array::from_fn(|i| if i < n { ca[i] } else { 0.0 });
        Self {
            n,
            a,
            ax,
            b_pad: std::array::from_fn(|i| if i < n { l.b[i] } else { 0.0 }),
            c_nz,
            ca,
            ca_nz,
            cb,
            b: l.b.iter().copied().collect(),
            c: l.c.iter().copied().collect(),
            element: lp.element,
            beta_limit,
            m: chain.as_ref().map_or(lp.element_states(), |c| {
                c.as_ref().map_or(0, |c: &ChainModel| c.last)
            }),
            theta: lp.vehicle.as_ref().map(|_| crate::time::THETA),
            coupling: match lp.element {
                Element::Engine { coupling, .. } if chain.is_none() => Some(coupling),
                _ => None,
            },
            neg_c_pad: std::array::from_fn(|i| if i < n { -l.c[i] } else { 0.0 }),
            ca_pad,
            offset: false,
            off_x: vec![0.0; n],
            off_e: 0.0,
            off_ed: 0.0,
            delay: lp.delay.clone(),
            norm_len: crate::time::norm_capacity(lp.integration_order()),
            chain,
            pre,
        }
    }

    /// The loop with a constant external input: `x' = A x + B u + fx`, `e = -C x + fe` (one
    /// segment of a disturbed run, [`crate::time::input`]). Without an input (`fx = 0`, `fe = 0`)
    /// it is [`Model::new`], bit for bit.
    pub(crate) fn with_input(lp: &TimeLoop, fx: &[f64], fe: f64) -> Self {
        let mut m = Self::new(lp);
        if fe != 0.0 || fx.iter().any(|&v| v != 0.0) {
            m.offset = true;
            m.off_x = fx.to_vec();
            m.off_e = fe;
            m.off_ed = -m.c.iter().zip(fx).map(|(c, f)| c * f).sum::<f64>();
        }
        m
    }

    /// The indices of the active state entries (linear states, then element states).
    pub(crate) fn active(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.n)
            .chain((0..self.m).map(|k| N - 2 + k))
            .chain(self.n..self.n + self.pre)
    }

    /// A capacity-`N` state from a state vector of `n + m` entries.
    pub(crate) fn pack(&self, v: &[f64]) -> [f64; N] {
        let mut y = [0.0; N];
        for (i, k) in self.active().enumerate() {
            y[k] = v[i];
        }
        y
    }

    /// The state vector of `n + m` entries of a capacity-`N` state.
    pub(crate) fn unpack(&self, y: &[f64; N]) -> Vec<f64> {
        self.active().map(|k| y[k]).collect()
    }

    /// `e = -C x` (the sum over the nonzero entries of `C`, in the order of `j`).
    #[inline]
    pub(crate) fn e(&self, y: &[f64; N]) -> f64 {
        let e = self.e_linear(y);
        if self.offset {
            e + self.off_e
        } else {
            e
        }
    }

    /// The disturbance segment's constant in `e` (0 without one).
    pub(crate) fn e_offset(&self) -> f64 {
        self.off_e
    }

    /// `-C x` alone, without a disturbance segment's constant (for increments of a state).
    #[inline]
    pub(crate) fn e_linear(&self, y: &[f64; N]) -> f64 {
        -sparse_dot(&self.c_nz, y)
    }
}
