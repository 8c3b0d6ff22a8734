//! The time domain of the shaped static elements ([`crate::statics::shapes`]): the table, the
//! three-level relay and the asymmetric saturation are memoryless piecewise-linear curves, one mode
//! [`ElementMode::Piece`] per piece, with an event at every breakpoint; the polynomial is smooth
//! (one mode, [`ElementMode::Inner`]).
//!
//! # Modes and events
//!
//! Piece `i` lies between the breakpoints `x[i-1]` and `x[i]` (the first and last pieces are
//! unbounded). It ends when `e` rises through `x[i]` (into piece `i + 1`) or falls through
//! `x[i-1]` (into piece `i - 1`). Where the curve jumps (the three-level relay's thresholds), the
//! motion can slide along the surface `e = x_i` when `e'` after the jump points back across it:
//! as for the ideal relay, that is an [`Error::Numerical`] rather than chattering.
//!
//! # The mode from the state
//!
//! The piece holding `e`; at a breakpoint with a jump, the piece towards which `e'` (computed
//! with the upper piece's output) moves.

// Exact comparisons are intended: resets put the state exactly on the event surfaces.
#![allow(clippy::float_cmp)]

use crate::error::{Error, Result};
use crate::ode::Direction;
use crate::statics::StaticNonlinearity;
use crate::time::element::{ElementMode, Ev, Model};

/// The output of a shaped element in `mode` at `e`.
#[inline]
pub(crate) fn output(element: &StaticNonlinearity, mode: ElementMode, e: f64) -> f64 {
    match (element, mode) {
        (StaticNonlinearity::Polynomial { .. }, _) => element.shape_value(e),
        (_, ElementMode::Piece(i)) => element
            .pieces()
            .map_or(f64::NAN, |p| p.eval(usize::from(i), e)),
        _ => element.shape_value(e),
    }
}

/// `du/de` of a shaped element in `mode` at `e` (for the monodromy's Jacobian).
pub(crate) fn slope(element: &StaticNonlinearity, mode: ElementMode, e: f64) -> f64 {
    match (element, mode) {
        (
            StaticNonlinearity::Polynomial {
                coefficients,
                input_offset,
                ..
            },
            _,
        ) => coefficients.derivative(e + input_offset),
        (_, ElementMode::Piece(i)) => element.pieces().map_or(0.0, |p| p.piece[usize::from(i)].0),
        _ => 0.0,
    }
}

/// The events that end `mode` (function, direction, next mode); at most two.
pub(crate) fn transitions(
    element: &StaticNonlinearity,
    mode: ElementMode,
) -> ([(Ev, Direction, ElementMode); 2], usize) {
    let none = (Ev::E(0.0), Direction::Falling, ElementMode::Inner);
    let (Some(p), ElementMode::Piece(i)) = (element.pieces(), mode) else {
        return ([none, none], 0);
    };
    let i = usize::from(i);
    let mut out = [none, none];
    let mut k = 0;
    if i > 0 {
        out[k] = (
            Ev::E(p.x[i - 1]),
            Direction::Falling,
            ElementMode::Piece((i - 1) as u8),
        );
        k += 1;
    }
    if i < p.n {
        out[k] = (
            Ev::E(p.x[i]),
            Direction::Rising,
            ElementMode::Piece((i + 1) as u8),
        );
        k += 1;
    }
    (out, k)
}

impl<const N: usize> Model<N> {
    /// Enters piece `to` at `y` (time `t`): an error if the motion would slide on a jump.
    pub(crate) fn enter_shape(
        &self,
        element: &StaticNonlinearity,
        from: ElementMode,
        to: ElementMode,
        y: &[f64; N],
        t: f64,
    ) -> Result<ElementMode> {
        let (Some(p), ElementMode::Piece(a), ElementMode::Piece(b)) = (element.pieces(), from, to)
        else {
            return Ok(to);
        };
        let up = b > a;
        let x = p.x[usize::from(if up { a } else { b })];
        if p.eval(usize::from(a), x) == p.eval(usize::from(b), x) {
            // A kink: e' is continuous, nothing can slide.
            return Ok(to);
        }
        let ed = self.e_dot(to, y);
        let back = if up { ed < 0.0 } else { ed > 0.0 };
        if back {
            return Err(Error::Numerical {
                what: "relay loop",
                detail: format!(
                    "sliding mode at t = {t}: after the jump at e = {x} the rate e' = {ed:.3e} points back across it \
                     (infinitely fast switching, Zeno); the loop has no ordinary solution here"
                ),
            });
        }
        Ok(to)
    }

    /// The mode a run of a shaped element starts in (module docs).
    pub(crate) fn initial_shape_mode(
        &self,
        element: &StaticNonlinearity,
        y: &[f64; N],
    ) -> Result<ElementMode> {
        let Some(p) = element.pieces() else {
            return Ok(ElementMode::Inner);
        };
        let e = self.e(y);
        let i = p.index(e);
        if i > 0 && e == p.x[i - 1] && p.eval(i - 1, e) != p.eval(i, e) {
            let upper = ElementMode::Piece(i as u8);
            if self.e_dot(upper, y) < 0.0 {
                let lower = ElementMode::Piece((i - 1) as u8);
                return self.enter_shape(element, upper, lower, y, 0.0);
            }
            return Ok(upper);
        }
        Ok(ElementMode::Piece(i as u8))
    }
}
