//! The history of the element's input `e` for a loop with a delay ([`crate::time::delayed`]).
//!
//! A delayed loop's element sees `e(t - tau)`: the recent past of `e` is part of the state. It
//! is kept as the dense output of every accepted step projected on `e` (the order-7 interpolant
//! of DOP853 is linear in the state, so the projection of its coefficients is the interpolant of
//! `e`), over the last `tau` and a margin; before the start it is the [`InitialHistory`].
//!
//! [`Delay`] is what a [`crate::time::TimeLoop`] carries: the delay and the history before `t = 0`.

use std::cell::Cell;
use std::collections::VecDeque;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
pub use crate::initial_history::{HistorySamples, InitialHistory};
use crate::ode::DenseStep;

/// The delay of a time loop's element input: `u(t) = N(e(t - tau))`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Delay {
    /// The delay `tau`, s (finite, `> 0`).
    pub tau: f64,
    /// `e(t)` for `t < 0`.
    pub history: InitialHistory,
}

impl Delay {
    /// A checked delay: `tau` finite and `> 0`, the history checked for it
    /// ([`InitialHistory::check`]: a constant finite, samples covering `[-tau, 0]`).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `delay` or `history`.
    pub fn new(tau: f64, history: InitialHistory) -> Result<Self> {
        if !(tau.is_finite() && tau > 0.0) {
            return Err(Error::invalid(
                "delay",
                tau,
                "must be a finite number of seconds > 0 (a zero delay is no delay)",
            ));
        }
        history.check(tau)?;
        Ok(Self { tau, history })
    }
}

impl crate::feedback::Loop {
    /// The loop with `history` as the delayed signal before the start of its time-domain runs
    /// ([`InitialHistory`]; units of the element's input, rad for the engine's command),
    /// checked against the loop's delay. [`crate::feedback::Loop::simulation_loop`] runs it;
    /// a later change of the delay is checked again there.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `history` ([`InitialHistory::check`]: no delay,
    /// samples not covering `[-delay, 0]`, a value not finite).
    pub fn with_history(&self, history: InitialHistory) -> Result<Self> {
        history.check(self.delay())?;
        let mut l = self.clone();
        l.history = history;
        Ok(l)
    }

    /// Refuses a user's initial history for `what`, an analysis whose runs start from states of
    /// its own (periodic orbits' histories are part of their unknown, margins start from their
    /// disturbance with the start held, verification from the predicted cycle).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `history` when the loop has one but the default.
    pub fn require_default_history(&self, what: &str) -> Result<()> {
        let n = match &self.history {
            InitialHistory::Hold => return Ok(()),
            InitialHistory::Constant(_) => 1,
            InitialHistory::Samples(s) => s.times().len(),
        };
        Err(Error::invalid(
            "history",
            n as f64,
            format!(
                "{what} does not take an initial history (the value is its number of samples): \
                 it applies to simulations (simulate, and the start run of orbit)"
            ),
        ))
    }
}

/// The units of a history's values: the element's input, or for a vehicle loop the engine
/// command in degrees (as a loop file's `[linear] history` and `[autopilot] history`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HistoryUnits {
    /// The element's input in its own units (CSV column `value`).
    Input,
    /// The engine command `beta_c` in degrees (CSV column `value_deg`), stored in rad.
    Degrees,
}

impl HistoryUnits {
    /// The units of `l`'s history: degrees for a vehicle loop (one with a plant, the paper's
    /// included), the element's input otherwise.
    pub fn of(l: &crate::feedback::Loop) -> Self {
        if l.plant.is_some() {
            HistoryUnits::Degrees
        } else {
            HistoryUnits::Input
        }
    }

    /// The column of the values (`value` or `value_deg`).
    pub fn column(self) -> &'static str {
        match self {
            HistoryUnits::Input => "value",
            HistoryUnits::Degrees => "value_deg",
        }
    }
}

/// An initial history read from CSV text (the CLI's `--history FILE.csv`): a header naming the
/// columns `t` (s) and `units.column()` (`value`, or `value_deg` for a vehicle loop), in either
/// order and nothing else, then one sample a line; blank lines and lines starting with `#` are
/// skipped. The samples are checked as a loop file's ([`HistorySamples::new`]); the check
/// against the loop's delay is [`crate::feedback::Loop::with_history`]'s.
///
/// # Errors
///
/// [`Error::InvalidParameter`] naming `history`: a missing, repeated or unknown column, a line
/// with the wrong number of fields or a field that is not a finite number (the value is the
/// line's number), and the errors of [`HistorySamples::new`].
pub fn history_from_csv(text: &str, units: HistoryUnits) -> Result<InitialHistory> {
    let want = units.column();
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let bad = |line: usize, what: String| Error::invalid("history", line as f64, what);
    let Some((hl, header)) = lines.next() else {
        return Err(bad(
            0,
            format!("the CSV is empty: it needs a header `t,{want}` and the samples"),
        ));
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let col = |name: &str| names.iter().position(|&n| n == name);
    let (Some(it), Some(iv)) = (col("t"), col(want)) else {
        return Err(bad(
            hl,
            format!(
                "line {hl}: the header `{header}` needs the columns `t` (s) and `{want}` \
                 (the value is the line's number)"
            ),
        ));
    };
    if names.len() != 2 {
        return Err(bad(
            hl,
            format!(
                "line {hl}: the header `{header}` must have exactly the columns `t` and \
                 `{want}` (the value is the line's number)"
            ),
        ));
    }
    let (mut t, mut v) = (Vec::new(), Vec::new());
    let scale = match units {
        HistoryUnits::Input => 1.0,
        HistoryUnits::Degrees => 1f64.to_radians(),
    };
    for (n, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != 2 {
            return Err(bad(
                n,
                format!(
                    "line {n}: {} fields, the header has 2 (the value is the line's number)",
                    fields.len()
                ),
            ));
        }
        let num = |k: usize| match fields[k].parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(bad(
                n,
                format!(
                    "line {n}: `{}` is not a finite number (the value is the line's number)",
                    fields[k]
                ),
            )),
        };
        t.push(num(it)?);
        v.push(num(iv)? * scale);
    }
    HistorySamples::new(t, v).map(InitialHistory::Samples)
}

/// The interpolant of `e` over one step (or the part of it before an event).
#[derive(Debug, Clone, Copy)]
struct Piece {
    /// Where the piece is used: `[ta, tb]` (inside its step's `[t0, t1]`).
    ta: f64,
    tb: f64,
    step: DenseStep<1>,
}

/// A history given on nodes: the polynomial through `(t_j, e_j)` (barycentric form), `e(t)`
/// for `t` in `[t_min, t_max]` of the nodes, held at the end values outside (the periodic
/// orbits' discretised history, [`crate::time::delayed`]'s `orbit`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct NodeHistory {
    t: Vec<f64>,
    v: Vec<f64>,
    w: Vec<f64>,
    /// The nodes' span `[min t, max t]` (computed once: every evaluation needs it).
    span: (f64, f64),
}

impl NodeHistory {
    /// The polynomial through `(t[j], v[j])` (distinct times, at least one) with the
    /// barycentric weights `w` (`w[j] = prod_{i != j} 1 / (t_j - t_i)` up to a common factor).
    pub(crate) fn new(t: Vec<f64>, v: Vec<f64>, w: Vec<f64>) -> Self {
        let span = t
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        Self { t, v, w, span }
    }

    /// `(e(t), e'(t))` (outside the nodes' span the end value, with slope 0).
    #[allow(clippy::float_cmp)]
    pub(crate) fn eval(&self, t: f64) -> (f64, f64) {
        let (lo, hi) = self.span;
        if !(lo..=hi).contains(&t) {
            return (self.eval(t.clamp(lo, hi)).0, 0.0);
        }
        if let Some(k) = self.t.iter().position(|&x| x == t) {
            // At a node: the value, and the row of the differentiation matrix.
            let (tk, vk, wk) = (self.t[k], self.v[k], self.w[k]);
            let d: f64 = (0..self.t.len())
                .filter(|&j| j != k)
                .map(|j| self.w[j] / wk * (self.v[j] - vk) / (tk - self.t[j]))
                .sum();
            return (vk, d);
        }
        let (mut num, mut den) = (0.0, 0.0);
        for ((&x, &v), &w) in self.t.iter().zip(&self.v).zip(&self.w) {
            let c = w / (t - x);
            num += c * v;
            den += c;
        }
        let p = num / den;
        let mut dn = 0.0;
        for ((&x, &v), &w) in self.t.iter().zip(&self.v).zip(&self.w) {
            dn += w * (p - v) / ((t - x) * (t - x));
        }
        (p, dn / den)
    }
}

/// `e(t)` before the start of a run.
#[derive(Debug, Clone)]
enum Before {
    /// A constant.
    Constant(f64),
    /// A function on nodes.
    Nodes(Arc<NodeHistory>),
    /// The user's samples, their time 0 at `start` ([`HistorySamples`]).
    Samples { h: Arc<HistorySamples>, start: f64 },
}

impl Before {
    /// `(e(t), e'(t))`; at a kink of samples the segment after it (from the left, `left`: the
    /// one before it).
    fn eval(&self, t: f64, left: bool) -> (f64, f64) {
        match self {
            Before::Constant(v) => (*v, 0.0),
            Before::Nodes(h) => h.eval(t),
            Before::Samples { h, start } => h.eval(t - start, left),
        }
    }
}

/// The recorded input `e` over the recent past, and its value before the start.
#[derive(Debug, Clone)]
pub(crate) struct InputHistory {
    /// `e(t)` for `t < start`.
    before: Before,
    /// The start of the run.
    start: f64,
    /// How far back pieces are kept, s.
    keep: f64,
    pieces: VecDeque<Piece>,
    /// The index of the piece the last evaluation used: the delayed input is asked for at
    /// nearly increasing times (the stages of a step, then the next step), so the piece sought
    /// is almost always this one or a neighbour, and the binary search is skipped
    /// ([`InputHistory::last_where`]).
    hint: Cell<usize>,
}

impl InputHistory {
    /// An empty history from `start`, with `e(t) = before` for `t < start`; pieces older than
    /// `keep` before the latest are dropped.
    pub(crate) fn new(start: f64, before: f64, keep: f64) -> Self {
        Self {
            before: Before::Constant(before),
            start,
            keep,
            pieces: VecDeque::new(),
            hint: Cell::new(0),
        }
    }

    /// An empty history from `start`, with `e(t)` for `t < start` the user's samples (their
    /// time 0 at `start`).
    pub(crate) fn with_samples(start: f64, before: Arc<HistorySamples>, keep: f64) -> Self {
        Self {
            before: Before::Samples { h: before, start },
            start,
            keep,
            pieces: VecDeque::new(),
            hint: Cell::new(0),
        }
    }

    /// An empty history from `start`, with `e(t)` for `t < start` the polynomial `before`.
    pub(crate) fn with_nodes(start: f64, before: NodeHistory, keep: f64) -> Self {
        Self {
            before: Before::Nodes(Arc::new(before)),
            start,
            keep,
            pieces: VecDeque::new(),
            hint: Cell::new(0),
        }
    }

    /// Appends the interpolant of `e` over `[ta, tb]` (the part of `step` in use, `e` its
    /// projection on the input: `e(y) = e_lin(y) + off`, `e_lin` linear).
    pub(crate) fn push<const N: usize>(
        &mut self,
        step: &DenseStep<N>,
        ta: f64,
        tb: f64,
        e_lin: impl Fn(&[f64; N]) -> f64,
        off: f64,
    ) {
        let mut coef = [[0.0; 1]; 7];
        for (c, s) in coef.iter_mut().zip(&step.coef) {
            c[0] = e_lin(s);
        }
        let p = DenseStep {
            t0: step.t0,
            t1: step.t1,
            y0: [e_lin(&step.y0) + off],
            y1: [e_lin(&step.y1) + off],
            coef,
        };
        self.pieces.push_back(Piece { ta, tb, step: p });
        while self
            .pieces
            .front()
            .is_some_and(|f| f.tb < tb - self.keep && self.pieces.len() > 1)
        {
            self.pieces.pop_front();
            self.hint.set(self.hint.get().saturating_sub(1));
        }
    }

    /// The last recorded value of `e` (at the end of the latest piece), or the value before the
    /// start when nothing is recorded yet.
    pub(crate) fn last(&self) -> f64 {
        self.pieces.back().map_or_else(
            || self.before.eval(self.start, true).0,
            |p| p.step.eval_component(p.tb, 0),
        )
    }

    /// `(e(t), e'(t))` from the recorded pieces (`e(t) = before`, `e' = 0` before the start).
    /// At a time shared by two pieces the later one is used (the value just after an event).
    pub(crate) fn eval(&self, t: f64) -> (f64, f64) {
        if t < self.start || self.pieces.is_empty() {
            return self.before.eval(t.min(self.start), false);
        }
        // The last piece that starts at or before `t`.
        let p = &self.pieces[self.last_where(|p| p.ta <= t)];
        value_and_slope(&p.step, t)
    }

    /// `partition_point(pred).saturating_sub(1)` over the pieces (`pred` true on a prefix of
    /// them): the last piece where `pred` holds, or the first when it holds on none. The hint
    /// and its two neighbours are tried first; each is the answer exactly when the predicate
    /// says so (it holds there and not on the next piece, or it is the first piece and holds
    /// nowhere), so the result is the binary search's, to the index.
    fn last_where(&self, pred: impl Fn(&Piece) -> bool) -> usize {
        let n = self.pieces.len();
        let h = self.hint.get();
        let is_answer = |j: usize| {
            if pred(&self.pieces[j]) {
                j + 1 == n || !pred(&self.pieces[j + 1])
            } else {
                j == 0
            }
        };
        let found = [h, h + 1, h.wrapping_sub(1)]
            .into_iter()
            .find(|&j| j < n && is_answer(j))
            .unwrap_or_else(|| self.pieces.partition_point(&pred).saturating_sub(1));
        self.hint.set(found);
        found
    }
}

impl InputHistory {
    /// [`InputHistory::eval`] from the left: at a time shared by two pieces (to a few rounding
    /// errors) the earlier one, and at the start the value before it. A step that ends where
    /// the delayed input jumps (a breaking point `tau` after a jump of `e`) evaluates its last
    /// stage and its events there from the left: the jump belongs to the next step.
    pub(crate) fn eval_left(&self, t: f64) -> (f64, f64) {
        let tol = 8.0 * f64::EPSILON * t.abs().max(1.0);
        if t <= self.start + tol || self.pieces.is_empty() {
            return self.before.eval(t.min(self.start), true);
        }
        let p = &self.pieces[self.last_where(|p| p.ta < t - tol)];
        value_and_slope(&p.step, t)
    }

    /// The delayed input at `t - tau` in a step that ends at `edge`: from the left there
    /// ([`InputHistory::eval_left`]), else [`InputHistory::eval`].
    #[inline]
    pub(crate) fn delayed(&self, t: f64, tau: f64, edge: f64) -> (f64, f64) {
        #[allow(clippy::float_cmp)]
        if t == edge {
            self.eval_left(t - tau)
        } else {
            self.eval(t - tau)
        }
    }
}

/// The value and the time derivative of a one-component interpolant at `t` (the nested form of
/// [`DenseStep::eval`] differentiated term by term).
fn value_and_slope(s: &DenseStep<1>, t: f64) -> (f64, f64) {
    let h = s.t1 - s.t0;
    let x = (t - s.t0) / h;
    let x1 = 1.0 - x;
    let c = &s.coef;
    let (mut v, mut d) = (c[6][0] * x, c[6][0]);
    for (k, cc) in c[..6].iter().rev().enumerate() {
        // k = 0: coefficient 5 (times x1), 1: 4 (times x), ... alternating.
        let w = v + cc[0];
        if k % 2 == 0 {
            d = d * x1 - w;
            v = w * x1;
        } else {
            d = d * x + w;
            v = w * x;
        }
    }
    (s.y0[0] + v, d / h)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The slope of the interpolant against a central difference, and the value against
    /// [`DenseStep::eval_component`], on a step with arbitrary coefficients.
    #[test]
    fn slope_matches_the_interpolant() {
        let s = DenseStep {
            t0: 0.5,
            t1: 0.9,
            y0: [0.3],
            y1: [0.0],
            coef: [[1.0], [-0.7], [0.4], [0.25], [-0.6], [0.15], [0.9]],
        };
        for k in 0..=10 {
            let t = 0.5 + 0.04 * k as f64;
            let (v, d) = value_and_slope(&s, t);
            assert!((v - s.eval_component(t, 0)).abs() < 1e-15);
            let hh = 1e-6;
            let fd = (s.eval_component(t + hh, 0) - s.eval_component(t - hh, 0)) / (2.0 * hh);
            assert!((d - fd).abs() < 1e-8, "t = {t}: {d} vs {fd}");
        }
    }

    /// The polynomial through 6 Chebyshev points of a quintic is the quintic: its value and
    /// slope at the nodes and between them, and the end values held outside.
    #[test]
    fn node_history_is_the_interpolating_polynomial() {
        let f = |t: f64| 0.3 - 1.2 * t + 0.5 * t.powi(3) - 0.2 * t.powi(5);
        let df = |t: f64| -1.2 + 1.5 * t * t - t.powi(4);
        let m = 5;
        let t: Vec<f64> = (0..=m)
            .map(|j| -0.5 * (1.0 - (std::f64::consts::PI * j as f64 / m as f64).cos()))
            .collect();
        let w: Vec<f64> = (0..=m)
            .map(|j| {
                let s = if j % 2 == 0 { 1.0 } else { -1.0 };
                if j == 0 || j == m {
                    0.5 * s
                } else {
                    s
                }
            })
            .collect();
        let h = NodeHistory::new(t.clone(), t.iter().map(|&x| f(x)).collect(), w);
        for x in t.iter().copied().chain([-0.9, -0.55, -0.123, -0.01]) {
            let (v, d) = h.eval(x);
            assert!((v - f(x)).abs() < 1e-13, "{x}: {v} vs {}", f(x));
            assert!((d - df(x)).abs() < 1e-11, "{x}: {d} vs {}", df(x));
        }
        let (v, d) = h.eval(-2.0);
        assert!((v - f(-1.0)).abs() < 1e-15 && d.abs() < 1e-300, "{v} {d}");
        let hist = InputHistory::with_nodes(0.0, h, 1.0);
        assert!((hist.last() - f(0.0)).abs() < 1e-15);
        assert!((hist.eval(-0.3).0 - f(-0.3)).abs() < 1e-13);
    }

    /// The hinted search finds the binary search's piece for every time, in any order of the
    /// asks (forwards, backwards, jumps, ties at a piece's start, before the first and after the
    /// last), while old pieces are dropped.
    #[test]
    fn hinted_search_is_the_binary_search() {
        let step = |t0: f64, t1: f64| DenseStep {
            t0,
            t1,
            y0: [t0],
            y1: [t1],
            coef: [[0.0]; 7],
        };
        let mut h = InputHistory::new(0.0, 0.0, 3.0);
        // Piece starts 0, 0.1, ..., with a zero-length piece (an event) at 1.0.
        let mut ends: Vec<f64> = (1..=40).map(|k| 0.1 * k as f64).collect();
        ends.insert(10, ends[9]);
        let mut ta = 0.0;
        let mut asks = 0;
        for &tb in &ends {
            h.push(&step(ta, tb), ta, tb, |y: &[f64; 1]| y[0], 0.0);
            ta = tb;
            let back = h.pieces.back().map_or(0.0, |p| p.tb);
            let times = [
                back,
                back - 0.05,
                back - 0.31,
                1.0,
                back - 2.9,
                -1.0,
                back + 1.0,
            ];
            for &t in times.iter().chain(&[back - 0.01, back - 0.02, back - 0.15]) {
                for pred in [
                    &(|p: &Piece| p.ta <= t) as &dyn Fn(&Piece) -> bool,
                    &(|p: &Piece| p.ta < t - 1e-12),
                ] {
                    let want = h.pieces.partition_point(pred).saturating_sub(1);
                    assert_eq!(h.last_where(pred), want, "t = {t}");
                    asks += 1;
                }
            }
        }
        assert!(asks > 500 && h.pieces.front().is_some_and(|p| p.ta > 0.5));
    }

    #[test]
    fn bad_delays_are_refused() {
        for tau in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = Delay::new(tau, InitialHistory::Hold).unwrap_err();
            assert!(e.to_string().contains("delay"), "{e}");
        }
        let e = Delay::new(0.1, InitialHistory::Constant(f64::NAN)).unwrap_err();
        assert!(e.to_string().contains("history"), "{e}");
    }
}
