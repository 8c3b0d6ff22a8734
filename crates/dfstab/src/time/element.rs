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
//!   [`Error::Numerical`] rather than chattering.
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

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::hybrid::{Control, EngineSystem, HybridDriver, HybridSettings, Mode, RunEnd};
use crate::labels::EventKind;
use crate::nonlinearity::{Coupling, Element};
use crate::ode::{locate_first_event, DenseStep, Direction, Dop853, OdeSystem};
use crate::statics::StaticNonlinearity;
use crate::time::delayed::{DelayState, DelayedDriver};
use crate::time::measure::StopEvents;
use crate::time::TimeLoop;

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
}

impl<const N: usize> Model<N> {
    pub(crate) fn new(lp: &TimeLoop) -> Self {
        let n = lp.order();
        let l = &lp.linear;
        let a = (0..n * n).map(|k| l.a[(k / n, k % n)]).collect();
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
            m: lp.element_states(),
            theta: lp.vehicle.as_ref().map(|_| crate::time::THETA),
            coupling: match lp.element {
                Element::Engine { coupling, .. } => Some(coupling),
                _ => None,
            },
            neg_c_pad: std::array::from_fn(|i| if i < n { -l.c[i] } else { 0.0 }),
            ca_pad,
            offset: false,
            off_x: vec![0.0; n],
            off_e: 0.0,
            off_ed: 0.0,
            delay: lp.delay,
            norm_len: crate::time::norm_capacity(n),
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
        (0..self.n).chain((0..self.m).map(|k| N - 2 + k))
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

    /// The element output `u` in `mode` from `e` and the first element state.
    #[inline]
    pub(crate) fn output_of(&self, mode: ElementMode, e: f64, s: f64) -> f64 {
        use ElementMode as M;
        // The engine first: it is the paper's, and the hot one.
        match self.coupling {
            Some(Coupling::Sine) => return sin_engine(s),
            Some(Coupling::Identity) => return s,
            None => {}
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
        self.output_of(mode, self.e(y), y[N - 2])
    }

    /// Writes `A x + B u` into `dy[0..n]` and returns `e' = -C (A x + B u)`.
    #[inline(always)]
    pub(crate) fn linear_rhs(&self, y: &[f64; N], u: f64, dy: &mut [f64; N]) -> f64 {
        self.linear_rhs_only(y, u, dy);
        let mut ed = 0.0;
        for &(j, c) in &self.c_nz {
            ed -= c * dy[j];
        }
        ed
    }

    /// [`Model::linear_rhs`] without `e'` (the engine's right-hand side does not need it);
    /// returns `e = -C x` instead, from the same pass over `A` (as its row `n`, `-C`).
    ///
    /// Every row `i` of `A x` is summed from `-0.0` in the order of `j`, as the row-by-row dot
    /// product `row.iter().zip(x).map(|(a, x)| a * x).sum()` ([`Model::linear_rhs_by_rows`], kept
    /// as the test oracle), in one of two forms chosen by [`Model::new`]:
    ///
    /// - **Sparse** (at most `n N / 2` nonzero entries, as in vehicle loops, whose `A` is a few
    ///   coupled blocks, and in companion forms): the nonzero entries only, the rows grouped by
    ///   their number of entries ([`SparseRows`]). A skipped term is `0 x_j = +-0`, which leaves
    ///   a sum unchanged for finite `x_j`, except for the sign of an exactly zero sum. On the
    ///   12th-order vehicle loop (29 entries, `n N = 192`) the 300 s simulation takes 8-10 % less
    ///   time than with the columns; summed row after row in one loop (a branch on each row's
    ///   length) the same entries gained only 1 %.
    /// - **Columns** (a dense `A`, or a small loop: `n N <= 32`): `sum_j A[., j] x_j` with the
    ///   innermost loop over the `N` padded rows of column `j` (contiguous, fixed length,
    ///   vectorised), `-c_j` in its last entry (row `N - 1` of `A x` is unused: it is the engine
    ///   rate's slot), the same operations in the same order per row, without a chain of dependent
    ///   additions per row; `B u` is added over the `N - 2` padded rows in one fixed-length loop.
    ///   On the paper's loop (3 states at capacity 8, 9 nonzero entries) the right-hand side
    ///   costs about half the instructions of the sparse rows' bookkeeping (callgrind).
    ///
    /// The returned `sum_j (-c_j) x_j` is [`Model::e`] (rounding is symmetric in sign), up to the
    /// sign of an exactly zero sum.
    #[inline(always)]
    fn linear_rhs_only(&self, y: &[f64; N], u: f64, dy: &mut [f64; N]) -> f64 {
        let e = self.linear_rhs_plain(y, u, dy);
        if self.offset {
            for (d, f) in dy.iter_mut().zip(&self.off_x) {
                *d += f;
            }
            e + self.off_e
        } else {
            e
        }
    }

    /// [`Model::linear_rhs_only`] without the segment's constant input.
    #[inline(always)]
    fn linear_rhs_plain(&self, y: &[f64; N], u: f64, dy: &mut [f64; N]) -> f64 {
        let n = self.n;
        match &self.ax {
            AxForm::Sparse(rows) => self.sparse_rhs(rows, y, u, dy),
            AxForm::Columns(cols) => {
                let mut ax = [-0.0f64; N];
                for (col, &xj) in cols.iter().zip(&y[..n]) {
                    for i in 0..N {
                        ax[i] += col[i] * xj;
                    }
                }
                // Rows `n..N - 2` are zero (padding) and the element's slots are left alone.
                for i in 0..N - 2 {
                    dy[i] = self.b_pad[i] * u + ax[i];
                }
                ax[N - 1]
            }
        }
    }

    /// The sparse form of [`Model::linear_rhs_plain`] (out of line: the right-hand side is
    /// inlined into every stage of the integrator, this path's loops need not be).
    #[inline(never)]
    fn sparse_rhs(&self, rows: &SparseRows, y: &[f64; N], u: f64, dy: &mut [f64; N]) -> f64 {
        let b = &self.b;
        sum_rows(&rows.r0, y, b, u, dy);
        sum_rows(&rows.r1, y, b, u, dy);
        sum_rows(&rows.r2, y, b, u, dy);
        sum_rows(&rows.r3, y, b, u, dy);
        sum_rows(&rows.r4, y, b, u, dy);
        for (i, r) in &rows.long {
            dy[i % N] = self.b[*i] * u + sparse_dot(r, y);
        }
        sparse_dot(&rows.e, y)
    }

    /// [`Model::output`], out of line.
    #[inline(never)]
    fn output_out_of_line(&self, mode: ElementMode, y: &[f64; N]) -> f64 {
        self.output(mode, y)
    }

    /// [`Model::linear_rhs`] as row-by-row dot products: the obvious form, kept to test the fast
    /// one against (bit for bit).
    #[cfg(test)]
    fn linear_rhs_by_rows(&self, y: &[f64; N], u: f64, dy: &mut [f64; N]) -> f64 {
        let n = self.n;
        let x = &y[..n];
        let mut ed = 0.0;
        for (i, row) in self.a.chunks_exact(n).enumerate() {
            let v = self.b[i] * u + row.iter().zip(x).map(|(a, x)| a * x).sum::<f64>();
            dy[i] = v;
            ed -= self.c[i] * v;
        }
        ed
    }

    /// `e'` of a state in `mode`.
    #[inline]
    pub(crate) fn e_dot(&self, mode: ElementMode, y: &[f64; N]) -> f64 {
        self.e_dot_of(mode, self.ca_x(y), self.e(y), y[N - 2])
    }

    /// `-C A x`.
    #[inline]
    pub(crate) fn ca_x(&self, y: &[f64; N]) -> f64 {
        sparse_dot(&self.ca_nz, y)
    }

    /// `(-C x, -C A x)` of a state or an increment (no disturbance constant): at capacity 8 as
    /// dot products over the padded rows in the order of `j` (the zero entries add `+-0`, which
    /// leaves the sums of [`Model::e_linear`] and [`Model::ca_x`] unchanged but for the sign of an
    /// exactly zero sum; no loop bookkeeping for the few entries of a small loop), else those.
    #[inline(always)]
    pub(crate) fn e_ca_x(&self, y: &[f64; N]) -> (f64, f64) {
        if N <= 8 {
            let (mut e, mut ca) = (-0.0, -0.0);
            for ((c, a), v) in self.neg_c_pad.iter().zip(&self.ca_pad).zip(y) {
                e += c * v;
                ca += a * v;
            }
            (e, ca)
        } else {
            (self.e_linear(y), self.ca_x(y))
        }
    }

    /// `e'` from `-C A x`, `e` and the first element state.
    #[inline]
    pub(crate) fn e_dot_of(&self, mode: ElementMode, ca_x: f64, e: f64, s: f64) -> f64 {
        // The engine's output inline (it is [`Model::output_of`]'s first case).
        let u = match self.coupling {
            Some(Coupling::Sine) => sin_engine(s),
            Some(Coupling::Identity) => s,
            None => self.output_of(mode, e, s),
        };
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
    fn rhs_mode(&self, mode: ElementMode, y: &[f64; N]) -> [f64; N] {
        let mut dy = [0.0; N];
        self.rhs_mode_into(mode, y, &mut dy);
        dy
    }

    /// [`Model::rhs_mode`] written into `dy` (every entry: the unused slots are zeroed).
    #[inline]
    fn rhs_mode_into(&self, mode: ElementMode, y: &[f64; N], dy: &mut [f64; N]) {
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

    fn event_value(&self, ev: Ev, mode: ElementMode, y: &[f64; N]) -> f64 {
        match ev {
            Ev::E(l) => self.e(y) - l,
            Ev::EDot(l) => self.e_dot(mode, y) - l,
            Ev::Edge(k, b) => k * (self.e(y) - b) - y[N - 2],
            Ev::CatchUp => self.e(y) - y[N - 2],
        }
    }

    /// Enters `to` from `from` at state `y`: resets the element state and applies the entry rules
    /// (the rate limiter slews at once if `|e'| > rate`; a relay that would slide is an error).
    fn enter(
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
                    let high = if e >= half_width {
                        true
                    } else if e <= -half_width {
                        false
                    } else {
                        y[N - 2] >= 0.0
                    };
                    y[N - 2] = if high { level } else { -level };
                    if high {
                        M::High
                    } else {
                        M::Low
                    }
                }
                StaticNonlinearity::Backlash { slope, half_gap } => {
                    let (lo, hi) = (slope * (e - half_gap), slope * (e + half_gap));
                    let u = y[N - 2].max(lo).min(hi);
                    y[N - 2] = u;
                    if u == lo && self.e_dot(M::EngagedUp, y) > 0.0 {
                        M::EngagedUp
                    } else if u == hi && self.e_dot(M::EngagedDown, y) < 0.0 {
                        M::EngagedDown
                    } else {
                        M::Free
                    }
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

impl<const N: usize> EngineSystem<N> for Model<N> {
    const BETA: usize = N - 2;
    const BETA_DOT: usize = N - 1;
    fn wn(&self) -> f64 {
        match self.element {
            Element::Engine { wn, .. } => wn,
            _ => 1.0,
        }
    }
    fn xi(&self) -> f64 {
        match self.element {
            Element::Engine { xi, .. } => xi,
            _ => 0.0,
        }
    }
    fn beta_limit(&self) -> f64 {
        self.beta_limit
    }
    #[inline]
    fn beta_command(&self, _t: f64, y: &[f64; N]) -> f64 {
        self.e(y)
    }
    #[inline]
    fn other_rhs(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        self.other_rhs_and_command(t, y, dy);
    }
    // Inlined into every stage of the integrator (no call per stage); the bulky paths (sparse
    // rows, other elements) stay out of line.
    #[inline(always)]
    fn other_rhs_and_command(&self, _t: f64, y: &[f64; N], dy: &mut [f64; N]) -> f64 {
        // The engine's output needs beta only (not e): `output` without computing `e = -C x`,
        // which comes out of the pass over the columns of `A` (row `N - 1`).
        let beta = y[N - 2];
        let u = match self.coupling {
            Some(Coupling::Sine) => sin_engine(beta),
            Some(Coupling::Identity) => beta,
            None => self.output_out_of_line(ElementMode::Engine(Mode::Free), y),
        };
        self.linear_rhs_only(y, u, dy)
    }
    #[inline]
    fn norm_len(&self) -> usize {
        self.norm_len
    }
}

/// Largest `n N` for which [`Model::new`] takes the columns form of `A x` whatever the
/// sparsity: the paper's loop (3 states at capacity 8) and every loop of up to 4 states.
const SMALL: usize = 32;

/// The two forms of `A x` of [`Model::linear_rhs_only`].
enum AxForm<const N: usize> {
    /// The nonzero entries of the rows of `A` and of `-C`.
    Sparse(SparseRows),
    /// The columns of `A`, padded with zeros to `N` entries, with `-c_j` in the last one.
    Columns(Vec<[f64; N]>),
}

/// A row `i` with its `K` nonzero entries `(j, a_ij)`.
type Row<const K: usize> = (usize, [(usize, f64); K]);

/// The nonzero entries `(j, a_ij)` of the rows of `A`, each row in the order of `j`, grouped by
/// how many they are: the rows of up to four entries (nearly all of a vehicle loop's: the modes'
/// `q' = q'`, their accelerations, the rigid body) are summed by loops of fixed length, with no
/// branch that depends on the row. Rows are independent, so the order of the rows is free; the
/// order within a row is what fixes the bits.
struct SparseRows {
    r0: Vec<Row<0>>,
    r1: Vec<Row<1>>,
    r2: Vec<Row<2>>,
    r3: Vec<Row<3>>,
    r4: Vec<Row<4>>,
    long: Vec<(usize, Vec<(usize, f64)>)>,
    /// The nonzero entries of `-C`.
    e: Vec<(usize, f64)>,
}

impl SparseRows {
    /// From the nonzero entries of the `n` rows of `A`, then of `-C`.
    fn new(mut rows: Vec<Vec<(usize, f64)>>) -> Self {
        let e = rows.pop().unwrap_or_default();
        let mut s = SparseRows {
            r0: Vec::new(),
            r1: Vec::new(),
            r2: Vec::new(),
            r3: Vec::new(),
            r4: Vec::new(),
            long: Vec::new(),
            e,
        };
        fn take<const K: usize>(i: usize, r: &[(usize, f64)]) -> Row<K> {
            (i, std::array::from_fn(|k| r[k]))
        }
        for (i, r) in rows.into_iter().enumerate() {
            match r.len() {
                0 => s.r0.push(take(i, &r)),
                1 => s.r1.push(take(i, &r)),
                2 => s.r2.push(take(i, &r)),
                3 => s.r3.push(take(i, &r)),
                4 => s.r4.push(take(i, &r)),
                _ => s.long.push((i, r)),
            }
        }
        s
    }
}

/// `dy_i = b_i u + sum_j a_ij y_j` for rows of `K` entries (a loop of fixed length per row).
#[inline(always)]
fn sum_rows<const K: usize, const N: usize>(
    rows: &[Row<K>],
    y: &[f64; N],
    b: &[f64],
    u: f64,
    dy: &mut [f64; N],
) {
    for (i, r) in rows {
        dy[i % N] = b[*i] * u + sparse_dot(r, y);
    }
}

/// The nonzero entries `(j, v_j)` of a sequence, in its order.
fn nonzero(v: impl Iterator<Item = f64>) -> Vec<(usize, f64)> {
    v.enumerate().filter(|&(_, x)| x != 0.0).collect()
}

/// `sum (a x_j)` over the entries `(j, a)` (every `j < N`), from `-0.0` in their order.
#[inline(always)]
fn sparse_dot<const N: usize>(entries: &[(usize, f64)], y: &[f64; N]) -> f64 {
    let mut s = -0.0;
    for &(j, a) in entries {
        // `j % N == j`; written so that the index needs no bounds check (`N` is a power of two:
        // a mask).
        s += a * y[j % N];
    }
    s
}

/// `sin x` for the engine's coupling `u = sin(beta)`, evaluated on every right-hand side.
///
/// On `|x| <= pi/4` (the engine between stops of up to 45 degrees, where it spends its time) it
/// is the odd minimax polynomial of fdlibm's `__kernel_sin` (error below one unit in the last
/// place; about a third of the cost of a general `sin`, which must first reduce its argument);
/// elsewhere it is [`f64::sin`]. The test `sin_engine_is_within_one_ulp_of_libm` holds it to
/// within one unit in the last place of [`f64::sin`] on a dense grid of `[-pi/4, pi/4]`.
///
/// # References
///
/// Sun Microsystems, fdlibm 5.3, `k_sin.c` (the coefficients `S1`..`S6`).
#[inline]
#[allow(clippy::excessive_precision)] // the coefficients keep the digits they were published with
fn sin_engine(x: f64) -> f64 {
    const S1: f64 = -1.666_666_666_666_663_243_48e-1;
    const S2: f64 = 8.333_333_333_322_489_461_24e-3;
    const S3: f64 = -1.984_126_982_985_794_931_34e-4;
    const S4: f64 = 2.755_731_370_707_006_767_89e-6;
    const S5: f64 = -2.505_076_025_340_686_341_95e-8;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    let a = x.abs();
    if a < 7.450_580_596_923_828e-9 {
        // |x| < 2^-27: sin x = x to rounding (and the sign of a zero is kept).
        x
    } else if a <= std::f64::consts::FRAC_PI_4 {
        let z = x * x;
        let v = z * x;
        let r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
        x + v * (S1 + z * r)
    } else {
        x.sin()
    }
}

/// The right-hand side of a non-engine loop in one mode.
struct ModeRhs<'a, const N: usize> {
    model: &'a Model<N>,
    mode: ElementMode,
}

impl<const N: usize> OdeSystem<N> for ModeRhs<'_, N> {
    #[inline]
    fn rhs(&self, _t: f64, y: &[f64; N]) -> [f64; N] {
        self.model.rhs_mode(self.mode, y)
    }

    #[inline]
    fn rhs_into(&self, _t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        self.model.rhs_mode_into(self.mode, y, dy);
    }

    #[inline]
    fn norm_len(&self) -> usize {
        self.model.norm_len
    }
}

/// One accepted step, or its part before an event, as shown to an observer.
pub(crate) struct Seg<'a, const N: usize> {
    pub(crate) t0: f64,
    pub(crate) t1: f64,
    pub(crate) mode: ElementMode,
    pub(crate) step: &'a DenseStep<N>,
}

/// The driver of the non-engine elements.
pub(crate) struct ModeDriver<'a, const N: usize> {
    model: &'a Model<N>,
    ode: Dop853<N>,
    mode: ElementMode,
    settings: HybridSettings,
    event_times: Vec<f64>,
}

/// The driver of a loop: [`HybridDriver`] for the engine, [`ModeDriver`] for the others.
pub(crate) enum Runner<'a, const N: usize> {
    Engine(HybridDriver<'a, Model<N>, N>),
    Modes(ModeDriver<'a, N>),
    /// A loop with a delay ([`crate::time::delayed`]).
    Delayed(DelayedDriver<'a, N>),
}

impl<'a, const N: usize> Runner<'a, N> {
    /// A driver at `(t0, y0)`; the mode follows from the state.
    pub(crate) fn new(
        model: &'a Model<N>,
        t0: f64,
        y0: [f64; N],
        settings: HybridSettings,
    ) -> Result<Self> {
        if let Some(d) = model.delay {
            return Err(Error::invalid(
                "delay",
                d.tau,
                "is taken by simulations only (periodic orbits, attractors and continuation \
                 of a delayed loop are not available)",
            ));
        }
        if let Element::Engine { .. } = model.element {
            return Ok(Runner::Engine(HybridDriver::new(model, t0, y0, settings)?));
        }
        if settings.max_events == 0 {
            return Err(Error::invalid("max_events", 0.0, "must be >= 1"));
        }
        let mut y = y0;
        let mode = model.initial_mode(&mut y)?;
        let ode = Dop853::new(&ModeRhs { model, mode }, t0, y, settings.ode)?;
        Ok(Runner::Modes(ModeDriver {
            model,
            ode,
            mode,
            settings,
            event_times: Vec::new(),
        }))
    }

    /// [`Runner::new`], or for a loop with a delay its driver, continuing `carried` (the
    /// previous disturbance segment of the run) when given.
    pub(crate) fn continuing(
        model: &'a Model<N>,
        t0: f64,
        y0: [f64; N],
        settings: HybridSettings,
        carried: Option<DelayState>,
    ) -> Result<Self> {
        if model.delay.is_some() {
            return Ok(Runner::Delayed(DelayedDriver::new(
                model, t0, y0, settings, carried,
            )?));
        }
        Self::new(model, t0, y0, settings)
    }

    /// What a delayed run's next segment continues (`None` without a delay).
    pub(crate) fn into_delay_state(self) -> Option<DelayState> {
        match self {
            Runner::Delayed(d) => Some(d.into_state()),
            _ => None,
        }
    }

    /// Current state.
    pub(crate) fn state(&self) -> [f64; N] {
        match self {
            Runner::Engine(d) => d.state(),
            Runner::Modes(d) => *d.ode.y(),
            Runner::Delayed(d) => d.state(),
        }
    }

    /// Current time.
    pub(crate) fn t(&self) -> f64 {
        match self {
            Runner::Engine(d) => d.t(),
            Runner::Modes(d) => d.ode.t(),
            Runner::Delayed(d) => d.t(),
        }
    }

    /// Accepted steps so far.
    pub(crate) fn steps(&self) -> usize {
        match self {
            Runner::Engine(d) => d.counts().ode.accepted,
            Runner::Modes(d) => d.ode.stats().accepted,
            Runner::Delayed(d) => d.steps(),
        }
    }

    /// The engine's impacts, touches and releases so far (none for other elements).
    pub(crate) fn stop_events(&self) -> StopEvents {
        match self {
            Runner::Engine(d) => {
                let c = d.counts();
                StopEvents {
                    impacts: c.impacts,
                    touches: c.touches,
                    releases: c.releases,
                }
            }
            Runner::Delayed(d) => d.stop_events(),
            Runner::Modes(_) => StopEvents::default(),
        }
    }

    /// The engine's impacts, touches and releases before `t`.
    pub(crate) fn stop_events_before(&self, t: f64) -> StopEvents {
        let mut ev = StopEvents::default();
        if let Runner::Engine(d) = self {
            for e in d.events().iter().filter(|e| e.t < t) {
                match e.kind {
                    EventKind::Arrive => ev.impacts += 1,
                    EventKind::Touch => ev.touches += 1,
                    EventKind::Release => ev.releases += 1,
                }
            }
        }
        ev
    }

    /// Times of every event so far.
    pub(crate) fn event_times(&self) -> Vec<f64> {
        match self {
            Runner::Engine(d) => d.events().iter().map(|e| e.t).collect(),
            Runner::Modes(d) => d.event_times.clone(),
            Runner::Delayed(d) => d.event_times(),
        }
    }

    /// Integrates to `t_end`, showing every piece to `observer` (which may stop the run).
    pub(crate) fn run<O>(&mut self, t_end: f64, mut observer: O) -> Result<RunEnd>
    where
        O: FnMut(&Seg<N>) -> Control,
    {
        match self {
            Runner::Engine(d) => d.run(t_end, |p| {
                observer(&Seg {
                    t0: p.t0,
                    t1: p.t1,
                    mode: ElementMode::Engine(p.mode),
                    step: p.step,
                })
            }),
            Runner::Modes(d) => d.run(t_end, observer),
            Runner::Delayed(d) => d.run(t_end, observer),
        }
    }
}

impl<const N: usize> ModeDriver<'_, N> {
    fn run<O>(&mut self, t_end: f64, mut observer: O) -> Result<RunEnd>
    where
        O: FnMut(&Seg<N>) -> Control,
    {
        let model = self.model;
        let mut same_time = 0usize;
        let mut last_event = f64::NEG_INFINITY;
        // One interpolant, refilled by every step (as in `HybridDriver::run`).
        let mut step = DenseStep::zeroed();
        while self.ode.t() < t_end {
            let mode = self.mode;
            self.ode
                .step_into(&ModeRhs { model, mode }, t_end, &mut step)?;
            let st = &step;
            let (tr, k) = model.transitions(mode);
            let hit = if k == 0 {
                None
            } else {
                let dirs = [tr[0].1, tr[1].1];
                locate_first_event(
                    st,
                    &dirs[..k],
                    |i, _t, y: &[f64; N]| model.event_value(tr[i].0, mode, y),
                    &self.settings.events,
                )
            };
            let t1 = hit.map_or(st.t1, |h| h.t);
            let control = if t1 > st.t0 {
                observer(&Seg {
                    t0: st.t0,
                    t1,
                    mode,
                    step: st,
                })
            } else {
                Control::Continue
            };
            if let Some(h) = hit {
                if self.event_times.len() >= self.settings.max_events {
                    return Err(Error::NoConvergence {
                        solver: "loop driver",
                        detail: format!(
                            "more than max_events = {} events by t = {}",
                            self.settings.max_events, h.t
                        ),
                    });
                }
                if h.t - last_event <= 8.0 * f64::EPSILON * h.t.abs().max(1.0) {
                    same_time += 1;
                    if same_time > 16 {
                        return Err(Error::Numerical {
                            what: "loop driver",
                            detail: format!("chattering: more than 16 events at t = {}", h.t),
                        });
                    }
                } else {
                    same_time = 0;
                }
                last_event = h.t;
                self.event_times.push(h.t);
                let mut y = st.eval(h.t);
                self.mode = model.enter(mode, tr[h.index].2, &mut y, h.t)?;
                self.ode.restart(
                    &ModeRhs {
                        model,
                        mode: self.mode,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::StateSpace;

    /// The polynomial of [`sin_engine`] against the library's `sin`: within one unit in the last
    /// place on 2 000 001 points of `[-pi/4, pi/4]` (and the tiny and boundary arguments), and the
    /// library's value outside.
    #[test]
    fn sin_engine_is_within_one_ulp_of_libm() {
        let q = std::f64::consts::FRAC_PI_4;
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).abs();
        let mut worst = 0;
        let m = 1_000_000;
        for k in -m..=m {
            let x = q * k as f64 / m as f64;
            let d = ulps(sin_engine(x), x.sin());
            worst = worst.max(d);
        }
        for x in [
            1e-300,
            -1e-300,
            1e-8,
            0.0,
            -0.0,
            q,
            -q,
            f64::from_bits(q.to_bits() - 1),
        ] {
            assert!(ulps(sin_engine(x), x.sin()) <= 1, "x = {x:e}");
        }
        assert!(worst <= 1, "worst {worst} ulps");
        for x in [f64::from_bits(q.to_bits() + 1), 1.0, -1.5, 3.0, 100.0] {
            assert_eq!(sin_engine(x).to_bits(), x.sin().to_bits());
        }
    }

    /// Both forms of `A x` of [`Model::linear_rhs`] give the bits of the row-by-row dot products
    /// they replaced (the paper's report and the regression digest depend on every bit), up to
    /// the sign of an exactly zero sum, on the 12th-order vehicle loop (29 nonzero entries in its
    /// 12 x 12 `A`: sparse), a 3-state loop (sparse), a dense 12-state loop (columns) and an
    /// 8-state loop with rows of 0 to 7 entries (every group of the sparse form), at states with
    /// entries of mixed signs and magnitudes, zeros included.
    #[test]
    fn sparse_and_column_sums_match_row_dot_products_bit_for_bit() {
        fn check<const N: usize>(lp: &TimeLoop, sparse: bool) {
            let model = Model::<N>::new(lp);
            assert_eq!(matches!(model.ax, AxForm::Sparse(_)), sparse);
            // Equal values, and equal bits but for the sign of a zero.
            let same = |a: f64, b: f64| a == b && a.abs().to_bits() == b.abs().to_bits();
            let mut next = crate::ode::uniform_sequence(0x2545_f491_4f6c_dd1d);
            for trial in 0..200 {
                let mut y = [0.0; N];
                for (k, v) in y.iter_mut().enumerate() {
                    let r = next();
                    *v = if (trial + k) % 7 == 0 {
                        0.0
                    } else {
                        r * 10f64.powi((k % 5) as i32 - 2)
                    };
                }
                let u = next();
                let (mut d1, mut d2) = ([0.0; N], [0.0; N]);
                let e1 = model.linear_rhs(&y, u, &mut d1);
                let e2 = model.linear_rhs_by_rows(&y, u, &mut d2);
                assert!(same(e1, e2), "trial {trial}: {e1:e} vs {e2:e}");
                for i in 0..N {
                    assert!(same(d1[i], d2[i]), "trial {trial} row {i}");
                }
                // The fused pass gives `e = -C x` as the serial dot product does, and `e` and
                // `-C A x` over the nonzero entries are the dense dot products.
                let mut d3 = [0.0; N];
                let e = model.linear_rhs_only(&y, u, &mut d3);
                let e_dense = -model.c.iter().zip(&y).map(|(c, x)| c * x).sum::<f64>();
                let ca_dense: f64 = model.ca.iter().zip(&y).map(|(a, x)| a * x).sum();
                assert!(same(e, model.e(&y)), "trial {trial}");
                assert!(same(e, e_dense), "trial {trial}: {e:e} vs {e_dense:e}");
                assert!(same(model.ca_x(&y), ca_dense), "trial {trial}");
            }
        }
        let twelfth = crate::loopfile::LoopSpec::Vehicle {
            plant: crate::plant::example_12th_order(),
            a0: 20.0,
            a1: 35.0,
            xi: 0.4,
            wn: 2.0,
            beta_limit_deg: 45.0,
        }
        .build()
        .unwrap()
        .time_loop()
        .unwrap();
        assert_eq!(twelfth.order(), 12);
        check::<16>(&twelfth, true);
        // A dense `A` (every entry nonzero) of the same order: the column form.
        let dense = {
            let mut next = crate::ode::uniform_sequence(0x9e37_79b9_7f4a_7c15);
            let mut ss = twelfth.linear.clone();
            ss.a = ss.a.map(|_| next());
            TimeLoop::new(ss, twelfth.element).unwrap()
        };
        check::<16>(&dense, false);
        // Rows of every length from 0 to 7 (row i has i entries): each group of
        // `SparseRows`, the long rows included.
        let staircase = {
            let mut next = crate::ode::uniform_sequence(0x1234_5678_9abc_def1);
            let a = nalgebra::DMatrix::from_fn(8, 8, |i, j| if j < i { next() } else { 0.0 });
            let b = nalgebra::DVector::from_fn(8, |_, _| next());
            let c = nalgebra::DVector::from_fn(8, |i, _| if i % 3 == 0 { next() } else { 0.0 });
            TimeLoop::new(StateSpace::new(a, b, c, 0.0).unwrap(), twelfth.element).unwrap()
        };
        let model = Model::<16>::new(&staircase);
        match &model.ax {
            AxForm::Sparse(r) => {
                let groups = [r.r0.len(), r.r1.len(), r.r2.len(), r.r3.len(), r.r4.len()];
                assert_eq!((groups, r.long.len(), r.e.len()), ([1; 5], 3, 3));
            }
            AxForm::Columns(_) => panic!("the staircase is sparse"),
        }
        check::<16>(&staircase, true);
        let tf = crate::tf::Tf::new(
            crate::poly::Poly::new(vec![10.0]),
            crate::poly::Poly::new(vec![0.0, 2.0, 3.0, 1.0]),
        )
        .unwrap();
        let sat = StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 1.0,
        };
        let small = TimeLoop::new(
            StateSpace::from_tf(&tf).unwrap(),
            Element::Static { element: sat },
        )
        .unwrap();
        check::<8>(&small, false);
        // Beyond `SMALL` the same sparse loop takes the rows: 5 states, 7 nonzero entries.
        let tf5 = crate::tf::Tf::new(
            crate::poly::Poly::new(vec![10.0]),
            crate::poly::Poly::new(vec![0.0, 2.0, 3.0, 1.0, 0.5, 0.1]),
        )
        .unwrap();
        let five = TimeLoop::new(
            StateSpace::from_tf(&tf5).unwrap(),
            Element::Static { element: sat },
        )
        .unwrap();
        check::<8>(&five, true);
    }
}
