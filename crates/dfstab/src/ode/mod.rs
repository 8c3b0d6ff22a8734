//! Explicit adaptive Runge–Kutta integration with dense output and event location.
//!
//! # Method
//!
//! [`Dop853`] is the Dormand–Prince 8(5,3) pair of Hairer, Nørsett and Wanner (the `DOP853` code):
//! a 12-stage explicit method of order 8 whose local error is estimated by a blend of an embedded
//! 5th-order and 3rd-order solution, with the first-same-as-last stage reused, and a continuous
//! extension of order 7 that costs three more stages per step. It is the right tool for the smooth,
//! non-stiff problems of this crate at tight tolerances (`rtol` 1e-10 to 1e-12), where it needs several
//! times fewer derivative evaluations than a 5th-order pair.
//!
//! The state is a fixed-size array `[f64; N]` (const generic); a step allocates nothing. The
//! integrator advances forward in time only. Every accepted step is returned as a [`DenseStep`], a
//! self-contained interpolant valid on that step, so that drivers can locate events on it, sample it
//! and take quadratures over it (see [`crate::hybrid`]).
//!
//! Step-size control (all in [`OdeSettings`]): the error of a step is measured in the weighted RMS norm
//! with weights `atol + rtol * max(|y_old|, |y_new|)`; a step is accepted when that norm is at most 1,
//! and the next step is scaled by `safety * err^(-1/8)` clamped to `[0.2, max_growth]` (10 by
//! default; no growth right after a rejection). The step never exceeds `h_max`; a step smaller than
//! `h_min` (or than ten units in the last place of `t`) is an error, and so is exceeding
//! `max_steps`. Non-finite trial states are treated as rejected steps.
//!
//! # Events
//!
//! [`locate_first_event`] looks for sign changes of event functions `g_i(t, y)` inside one step. Each
//! function is sampled at the step ends (with the exact step-end states) and at `samples - 1` interior
//! points of the dense output. A sign change between two samples is refined by Brent's bracketed root
//! finder on the dense output to a few units in the last place of `t` (no unguarded Newton); the
//! returned time lies on the far side of the crossing, so a driver restarting there sees the new
//! sign. A
//! direction filter ([`Direction`]) keeps only rising, only falling or both kinds of crossing, and the
//! earliest crossing of all functions wins (ties: the lowest index).
//!
//! Numerical hazards and how they are handled:
//!
//! - **Zero at the start of a step.** After an event the caller usually resets the state onto the
//!   event surface, so the function is exactly zero at the start of the next step. Such a start is not
//!   a crossing (it must not re-trigger at once), and the function's sign just after the start is taken
//!   from the dense output at a tiny interior probe (`h * 2^-20`), then at the regular samples, until a
//!   non-zero value is seen; a later genuine crossing inside the same step is still found. Only an exact
//!   zero gets this treatment, so drivers should reset states exactly onto the surface.
//! - **Grazing.** A function can dip through zero and come back between two samples (two close roots,
//!   tiny slope). When three consecutive samples of one sign show an interior minimum of `|g|` that is
//!   small compared with the variation between them (or a parabola through the last three samples puts
//!   the minimum inside an end sub-interval), a golden-section search for the minimum of `|g|` on the
//!   dense output looks for a value of the other sign; if one is found, the first root is bracketed and
//!   refined as above. A tangency that stays exactly on one side within rounding is not an event.
//! - **Zero at a sample.** A function that reaches exactly zero at an interior sample counts as a
//!   crossing at that sample in the direction it came from.
//!
//! The integrator is deterministic: the same inputs give bit-identical outputs (no threads, no clocks).
//!
//! # Layout
//!
//! This file holds the settings, the system trait and the statistics; `dop853` the method and its
//! step control, `dense` the interpolant of a step, `events` the event location, `tolerances` the
//! one tolerance type of every settings struct that integrates.
//!
//! # References
//!
//! E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary Differential Equations I: Nonstiff Problems*,
//! 2nd ed., Springer 1993, section II.10 (the DOP853 coefficients and its dense output).
//! R. P. Brent, *Algorithms for Minimization without Derivatives*, Prentice-Hall 1973, ch. 4 (zeroin).

// Exact floating-point comparisons are intended here: an event function that is exactly zero at a
// step start (after an exact reset) is treated differently from a tiny non-zero value.
#![allow(clippy::float_cmp)]
// The method coefficients keep the digits they were published with.
#![allow(clippy::excessive_precision)]

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

mod dense;
mod dop853;
mod events;
mod tolerances;

pub use dense::DenseStep;
pub use dop853::Dop853;
pub use events::{
    brent_root, locate_first_event, Direction, EventHit, EventSettings, Sense, MAX_SAMPLES,
};
pub use tolerances::{Tolerances, ATOL_PER_RTOL, RTOL_MAX, RTOL_MIN};

#[allow(unused_imports)]
use {dop853::*, events::*};

/// Step-size control and limits of the integrator, in one place.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OdeSettings {
    /// Relative and absolute tolerance (per component, weighted RMS norm; keys `rtol`, `atol`).
    #[serde(flatten)]
    pub tolerances: Tolerances,
    /// First step size; `0` selects it automatically (Hairer's estimate).
    pub h_init: f64,
    /// Largest step size (`f64::INFINITY` for no limit).
    pub h_max: f64,
    /// Smallest step size; a step that would need to be smaller is an error.
    pub h_min: f64,
    /// Largest number of steps (accepted plus rejected) over the life of an integrator.
    pub max_steps: usize,
    /// Safety factor of the step-size controller, in `(0, 1)`.
    pub safety: f64,
    /// Largest factor by which a step may exceed the last accepted one, `> 1` (default 10).
    #[serde(default = "default_max_growth")]
    pub max_growth: f64,
}

fn default_max_growth() -> f64 {
    10.0
}

impl Default for OdeSettings {
    fn default() -> Self {
        Self {
            tolerances: Tolerances::new(1e-10, 1e-12),
            h_init: 0.0,
            h_max: f64::INFINITY,
            h_min: 0.0,
            max_steps: 1_000_000,
            safety: 0.9,
            max_growth: default_max_growth(),
        }
    }
}

impl OdeSettings {
    /// Checks every field; the error names the offending field.
    pub fn validate(&self) -> Result<()> {
        self.tolerances.validate()?;
        if !(self.h_init.is_finite() && self.h_init >= 0.0) {
            return Err(Error::invalid(
                "h_init",
                self.h_init,
                "must be a finite number >= 0 (0 = automatic)",
            ));
        }
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return Err(Error::invalid(
                "h_max",
                self.h_max,
                "must be > 0 (may be infinite)",
            ));
        }
        if !(self.h_min.is_finite() && self.h_min >= 0.0 && self.h_min < self.h_max) {
            return Err(Error::invalid(
                "h_min",
                self.h_min,
                "must be finite, >= 0 and < h_max",
            ));
        }
        if self.max_steps == 0 {
            return Err(Error::invalid("max_steps", 0.0, "must be >= 1"));
        }
        if !(self.safety > 0.0 && self.safety < 1.0) {
            return Err(Error::invalid("safety", self.safety, "must be in (0, 1)"));
        }
        if !(self.max_growth.is_finite() && self.max_growth > 1.0) {
            return Err(Error::invalid(
                "max_growth",
                self.max_growth,
                "must be a finite number > 1",
            ));
        }
        Ok(())
    }
}

/// A right-hand side `y' = f(t, y)` for a state of `N` components.
///
/// Implemented for every closure `Fn(f64, &[f64; N]) -> [f64; N]`.
pub trait OdeSystem<const N: usize> {
    /// The derivative of the state at time `t`.
    fn rhs(&self, t: f64, y: &[f64; N]) -> [f64; N];

    /// [`OdeSystem::rhs`] written into `out` (what [`Dop853`] calls: a system that can fill its
    /// stage in place saves the copies of a returned array).
    #[inline]
    fn rhs_into(&self, t: f64, y: &[f64; N], out: &mut [f64; N]) {
        *out = self.rhs(t, y);
    }

    /// The number of components the error norm of [`Dop853`] averages over (default `N`, every
    /// component). A system held in a padded array whose unused components stay zero can give a
    /// fixed count, so that its steps do not depend on the array's length (the general loop's
    /// state is padded, [`crate::time`]'s *Capacity*).
    #[inline]
    fn norm_len(&self) -> usize {
        N
    }
}

impl<F, const N: usize> OdeSystem<N> for F
where
    F: Fn(f64, &[f64; N]) -> [f64; N],
{
    fn rhs(&self, t: f64, y: &[f64; N]) -> [f64; N] {
        self(t, y)
    }
}

/// Work counters of an integrator.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct OdeStats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Evaluations of the right-hand side.
    pub rhs_evals: usize,
}

/// A reproducible sequence of uniform numbers in `[-0.5, 0.5)` from `seed` (xorshift64), for the
/// tests' random cases.
#[cfg(test)]
pub(crate) fn uniform_sequence(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}
