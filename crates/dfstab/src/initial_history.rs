//! The initial history of a delayed loop: the delayed signal before the start, over `[-tau, 0]`.
//!
//! A loop with a delay `tau` ([`crate::time::delayed`]) has the element driven by `e(t - tau)`,
//! so over its first interval `[0, tau]` the element sees the signal's past, which is part of
//! the initial condition. [`InitialHistory`] says what it is:
//!
//! - [`InitialHistory::Hold`] (the default): the start held, `e(t) = e(0)` for `t < 0`;
//! - [`InitialHistory::Constant`]: `e(t) = value` for `t < 0`;
//! - [`InitialHistory::Samples`]: the user's samples `(t_i, v_i)`, `t` increasing, covering
//!   `[-tau, 0]`, interpolated **piecewise linearly** ([`HistorySamples`]).
//!
//! The signal is the element's input in its own units (vehicle loops: the engine command, rad;
//! loop files give it in degrees, [`crate::loopfile`]). A history whose value at `0` differs from
//! `e(0)` makes the delayed input jump at `t = tau`, as a constant history does.
//!
//! # Why piecewise linear
//!
//! It is what sampled data mean when nothing else is said, it keeps the history's range (no
//! overshoot of the samples, so a breakpoint the samples do not reach is not crossed), and its
//! crossings of an element's breakpoints and its kinks are known exactly: each kink `t_i` is a
//! breaking point of the delayed input at `t_i + tau`, where the integrator restarts (as at a
//! switch), so the run is as exact as with a constant history. A smooth function is sampled by the
//! caller: at spacing `h` the interpolant is within `h^2 max|e''| / 8` of it.
//!
//! This module imports nothing but the error type: [`crate::feedback::Loop`] carries a history
//! and [`crate::time`] runs it.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Most samples a history takes: every kink restarts the integrator (three times, at
/// `t_i + tau`, `+ 2 tau`, `+ 3 tau`), so a history is data, not a fine grid of a formula.
pub const MAX_HISTORY_SAMPLES: usize = 100_000;

/// How close a sampled history function must be to the function at the midpoints
/// ([`HistorySamples::from_fn`]), relative to `max(1, max |f|)`.
pub const FN_TOLERANCE: f64 = 1e-9;

/// The delayed signal before the start of a run, `e(t)` for `t < 0` (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum InitialHistory {
    /// The start held: `e(t) = e(0)` for `t < 0` (the default), where `e(0)` is the input at the
    /// start (with a reference disturbance that acts at `t = 0`, its value included).
    #[default]
    Hold,
    /// A constant `e(t) = value` for `t < 0` (input units). A value other than `e(0)` is a jump
    /// of the delayed input at `t = tau`.
    Constant(f64),
    /// Samples interpolated piecewise linearly ([`HistorySamples`]).
    Samples(HistorySamples),
}

impl InitialHistory {
    /// Whether this is the default, [`InitialHistory::Hold`].
    pub fn is_hold(&self) -> bool {
        matches!(self, InitialHistory::Hold)
    }

    /// Checks the history for a delay `tau` (s): a constant finite; samples covering
    /// `[-tau, 0]` ([`HistorySamples::check_covers`]); anything but the default needs a delay.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `history`.
    pub fn check(&self, tau: f64) -> Result<()> {
        match self {
            InitialHistory::Hold => Ok(()),
            _ if !(tau.is_finite() && tau > 0.0) => Err(Error::invalid(
                "history",
                tau,
                "an initial history needs a delay > 0 (it is the delayed signal over [-delay, 0]; \
                 the value is the delay)",
            )),
            InitialHistory::Constant(v) if !v.is_finite() => {
                Err(Error::invalid("history", *v, "must be a finite number"))
            }
            InitialHistory::Constant(_) => Ok(()),
            InitialHistory::Samples(s) => s.check_covers(tau),
        }
    }
}

/// A history given by samples `(t_i, v_i)`, `t_0 < t_1 < ... <= 0`, `e(t)` the piecewise-linear
/// interpolant, the end values held outside `[t_0, t_last]` (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HistorySamples {
    t: Vec<f64>,
    value: Vec<f64>,
}

impl HistorySamples {
    /// Checked samples: `t` and `value` of one length, 2 to [`MAX_HISTORY_SAMPLES`], every entry
    /// finite, `t` strictly increasing and `<= 0` (s; the signal before the start).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `history` with the offending value.
    pub fn new(t: Vec<f64>, value: Vec<f64>) -> Result<Self> {
        let bad = |v: f64, allowed: &str| Err(Error::invalid("history", v, allowed));
        if t.len() != value.len() {
            return bad(
                value.len() as f64,
                &format!(
                    "needs one value per time ({} times; the value is the number of values)",
                    t.len()
                ),
            );
        }
        if !(2..=MAX_HISTORY_SAMPLES).contains(&t.len()) {
            return bad(
                t.len() as f64,
                &format!(
                    "needs 2 to {MAX_HISTORY_SAMPLES} samples (the value is their number; \
                     one value is a constant history)"
                ),
            );
        }
        if let Some(&x) = t.iter().chain(&value).find(|x| !x.is_finite()) {
            return bad(x, "times and values must be finite numbers");
        }
        if let Some(w) = t.windows(2).find(|w| w[1] <= w[0]) {
            return bad(
                w[1],
                &format!(
                    "times must be strictly increasing (this one follows {})",
                    w[0]
                ),
            );
        }
        let last = t[t.len() - 1];
        if last > 0.0 {
            return bad(
                last,
                "times must be <= 0 s: the history is the signal before the start",
            );
        }
        Ok(Self { t, value })
    }

    /// Checks that the samples cover `[-tau, 0]`: first time `<= -tau`, last `0` (each to a
    /// relative `1e-9` of `tau`, so `linspace(-tau, 0, n)` in any rounding passes).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `history` with the first or last time.
    pub fn check_covers(&self, tau: f64) -> Result<()> {
        let slack = 1e-9 * tau;
        let (first, last) = (self.t[0], self.t[self.t.len() - 1]);
        if first > -tau + slack {
            return Err(Error::invalid(
                "history",
                first,
                format!(
                    "must cover [-delay, 0] = [{}, 0]: its first time is later",
                    -tau
                ),
            ));
        }
        if last < -slack {
            return Err(Error::invalid(
                "history",
                last,
                format!(
                    "must cover [-delay, 0] = [{}, 0]: its last time must be 0",
                    -tau
                ),
            ));
        }
        Ok(())
    }

    /// A smooth function `f` on `[-tau, 0]` as samples: `f` at `2^j + 1` equally spaced times,
    /// `j = 6, 7, ...`, until the piecewise-linear interpolant is within [`FN_TOLERANCE`] (times
    /// `max(1, max |f|)`) of `f` at every midpoint, at most [`MAX_HISTORY_SAMPLES`] times. The
    /// midpoint miss of a smooth `f` is its interpolation error, `h^2 |f''| / 8` (so it falls by
    /// 4 a doubling and the check is the error); a jump or a kink never gets there and is
    /// refused: give it as samples, with the kink a sample time. Each try reuses the last one's
    /// values (`f` is called at most about `2^(j+1)` times in all).
    ///
    /// # Errors
    ///
    /// `tau` not finite and `> 0` (`delay`); `f`'s own errors; a value not finite, or no
    /// convergence by the largest grid (`history`).
    pub fn from_fn(tau: f64, mut f: impl FnMut(f64) -> Result<f64>) -> Result<Self> {
        if !(tau.is_finite() && tau > 0.0) {
            return Err(Error::invalid(
                "delay",
                tau,
                "a history function needs a delay > 0 (it is sampled on [-delay, 0])",
            ));
        }
        let mut call = |t: f64| -> Result<f64> {
            let v = f(t)?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(Error::invalid(
                    "history",
                    v,
                    format!("the history function must return finite numbers (at t = {t})"),
                ))
            }
        };
        let time = |k: usize, n: usize| {
            if k == n {
                0.0
            } else {
                -tau + tau * k as f64 / n as f64
            }
        };
        let mut n = 64;
        let mut v: Vec<f64> = (0..=n).map(|k| call(time(k, n))).collect::<Result<_>>()?;
        let mut miss = f64::INFINITY;
        while 2 * n < MAX_HISTORY_SAMPLES {
            // The midpoints of the current grid: the next grid's odd points.
            let mids: Vec<f64> = (0..n)
                .map(|k| call(time(2 * k + 1, 2 * n)))
                .collect::<Result<_>>()?;
            let scale = v.iter().chain(&mids).fold(1.0f64, |a, x| a.max(x.abs()));
            miss = mids
                .iter()
                .enumerate()
                .map(|(k, m)| (m - 0.5 * (v[k] + v[k + 1])).abs())
                .fold(0.0, f64::max)
                / scale;
            let mut next = Vec::with_capacity(2 * n + 1);
            for k in 0..n {
                next.push(v[k]);
                next.push(mids[k]);
            }
            next.push(v[n]);
            v = next;
            n *= 2;
            if miss <= FN_TOLERANCE {
                let t = (0..=n).map(|k| time(k, n)).collect();
                return Self::new(t, v);
            }
        }
        Err(Error::invalid(
            "history",
            miss,
            format!(
                "a history function must be smooth on [-delay, 0]: its piecewise-linear \
                 interpolant on {} points still misses it by this much (relative) at the \
                 midpoints, above {FN_TOLERANCE}; give a jump or a kink as samples (t, value)",
                n + 1
            ),
        ))
    }

    /// The sample times, s.
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// The sample values (input units).
    pub fn values(&self) -> &[f64] {
        &self.value
    }

    /// `(e(t), e'(t))` of the interpolant: at a sample the segment after it (from the left,
    /// `left`: the one before it, a sample within a few rounding errors of `t` counting as at
    /// `t`, so a breaking point `t_i + tau` reached in floating point reads `t_i` from the
    /// left); before the first sample and after the last the end value, slope 0.
    pub fn eval(&self, t: f64, left: bool) -> (f64, f64) {
        let n = self.t.len();
        // The number of samples before `t` (right: at or before).
        let i = if left {
            let probe = t - 8.0 * f64::EPSILON * t.abs().max(1.0);
            self.t.partition_point(|&x| x < probe)
        } else {
            self.t.partition_point(|&x| x <= t)
        };
        if i == 0 {
            return (self.value[0], 0.0);
        }
        if i == n {
            return (self.value[n - 1], 0.0);
        }
        let (ta, tb, va, vb) = (self.t[i - 1], self.t[i], self.value[i - 1], self.value[i]);
        let slope = (vb - va) / (tb - ta);
        // From the nearer end, so a sample time returns the sample exactly.
        let v = if t - ta <= tb - t {
            va + slope * (t - ta)
        } else {
            vb - slope * (tb - t)
        };
        (v, slope)
    }

    /// The kinks inside `(from, to)`: the interior sample times where the slope changes (a
    /// collinear sample is none).
    // Exact: only an exactly collinear sample is skipped; a nearly collinear one is a harmless
    // breaking point.
    #[allow(clippy::float_cmp)]
    pub fn kinks(&self, from: f64, to: f64) -> Vec<f64> {
        let slope = |i: usize| (self.value[i + 1] - self.value[i]) / (self.t[i + 1] - self.t[i]);
        (1..self.t.len() - 1)
            .filter(|&i| self.t[i] > from && self.t[i] < to && slope(i - 1) != slope(i))
            .map(|i| self.t[i])
            .collect()
    }

    /// The crossings of the level `l` inside `[from, to]`: `(time, rising)`, in time order, by
    /// the rule of the driver's crossings on a step (a rise from below to at or above `l`, a
    /// fall from above to at or below it), exact on each linear segment.
    pub fn crossings(&self, l: f64, from: f64, to: f64) -> Vec<(f64, bool)> {
        // The segments' ends inside [from, to], with the range's ends.
        let mut ts = vec![from];
        ts.extend(self.t.iter().copied().filter(|&x| x > from && x < to));
        ts.push(to);
        let mut out = Vec::new();
        for w in ts.windows(2) {
            let (a, b) = (w[0], w[1]);
            let ga = self.eval(a, false).0 - l;
            let gb = self.eval(b, true).0 - l;
            let rising = if ga < 0.0 && gb >= 0.0 {
                true
            } else if ga > 0.0 && gb <= 0.0 {
                false
            } else {
                continue;
            };
            let tc = if gb == 0.0 {
                b
            } else {
                (a + ga / (ga - gb) * (b - a)).clamp(a, b)
            };
            out.push((tc, rising));
        }
        out
    }
}
