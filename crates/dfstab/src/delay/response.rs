//! The frequency response of a transfer function followed by an exact delay, `L(jw) e^{-j w tau}`.
//!
//! The gain is `|L(jw)|` (the delay has unit gain) and the phase is continuous in `w`:
//! `arg L(jw) - w tau`, with `arg L` summed factor by factor over the zeros and poles as
//! [`crate::tf::Factored::phase`] sums it, so it never jumps by 360 degrees and carries the
//! delay's whole lag.
//!
//! One correction: the factor `jw - r` of a root with `Re r > 0` and `Im r > 0` crosses the
//! negative real axis at `w = Im r`, where its principal argument jumps from `-pi` to `pi`;
//! [`DelayedFactored::phase`] takes `2 pi` off it from there on, so the sum stays continuous.
//! [`crate::tf::Factored::phase`] has no such correction (it jumps by 360 degrees there). For
//! every other loop, with `tau = 0`, every value is that of [`crate::tf::Tf`] and
//! [`crate::linear::gain_phase`], bit for bit.

use std::f64::consts::{PI, TAU};

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{require_non_negative, Result};
use crate::linear::GainPhasePoint;
use crate::tf::{Factored, Tf};

/// `L(s) e^{-s tau}`: a rational transfer function and a delay, s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DelayedTf {
    /// The rational part `L`.
    pub tf: Tf,
    /// The delay `tau >= 0`, s.
    pub tau: f64,
}

impl DelayedTf {
    /// `L(s) e^{-s tau}`.
    ///
    /// # Errors
    ///
    /// A negative or non-finite `tau` (`delay`).
    pub fn new(tf: Tf, tau: f64) -> Result<Self> {
        require_non_negative("delay", tau)?;
        Ok(DelayedTf { tf, tau })
    }

    /// Value at `s = jw`.
    pub fn eval_jw(&self, w: f64) -> Complex64 {
        let v = self.tf.eval_jw(w);
        if self.tau == 0.0 {
            v
        } else {
            v * Complex64::from_polar(1.0, -w * self.tau)
        }
    }

    /// Value at a complex `s`.
    pub fn eval_c(&self, s: Complex64) -> Complex64 {
        let v = self.tf.eval_c(s);
        if self.tau == 0.0 {
            v
        } else {
            v * (-s * self.tau).exp()
        }
    }

    /// Gain `|L(jw)|` (that of [`Tf::mag`]).
    pub fn mag(&self, w: f64) -> f64 {
        self.tf.mag(w)
    }

    /// Continuous phase at `s = jw`, radians: `arg L(jw) - w tau` (see [`Tf::phase_unwrapped`]).
    /// Roots are computed once per call; use [`DelayedTf::factored`] for many frequencies.
    pub fn phase(&self, w: f64) -> f64 {
        self.factored().phase(w)
    }

    /// The zero-pole-gain form with the delay, for fast repeated evaluation.
    pub fn factored(&self) -> DelayedFactored {
        DelayedFactored {
            factored: self.tf.factored(),
            tau: self.tau,
        }
    }

    /// Gain-phase data over the given frequencies, as [`crate::linear::gain_phase`] gives it for
    /// `L` alone, with the delay's phase `-w tau` included.
    pub fn gain_phase(&self, ws: &[f64]) -> Vec<GainPhasePoint> {
        let f = self.factored();
        ws.iter()
            .map(|&w| {
                let mag = self.tf.mag(w);
                GainPhasePoint {
                    w,
                    mag,
                    mag_db: 20.0 * mag.log10(),
                    phase_deg: f.phase(w).to_degrees(),
                }
            })
            .collect()
    }
}

/// [`Factored`] with a delay: `k prod (s - z_i) / prod (s - p_i) e^{-s tau}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DelayedFactored {
    /// The rational part in zero-pole-gain form.
    pub factored: Factored,
    /// The delay, s.
    pub tau: f64,
}

impl DelayedFactored {
    /// Continuous phase at `s = jw`, radians: the factors' arguments as in [`Factored::phase`]
    /// (with the correction of the module docs for roots with `Re r > 0`, `Im r > 0`) minus
    /// `w tau`.
    pub fn phase(&self, w: f64) -> f64 {
        let jw = Complex64::new(0.0, w);
        let f = &self.factored;
        let mut ph = if f.gain < 0.0 { PI } else { 0.0 };
        for z in &f.zeros {
            ph += factor_phase(jw, *z);
        }
        for p in &f.poles {
            ph -= factor_phase(jw, *p);
        }
        ph - w * self.tau
    }

    /// Value at `s = jw` from the factors.
    pub fn eval_jw(&self, w: f64) -> Complex64 {
        let v = self.factored.eval_jw(w);
        if self.tau == 0.0 {
            v
        } else {
            v * Complex64::from_polar(1.0, -w * self.tau)
        }
    }
}

/// The continuous argument of `jw - r` for `w >= 0`: the principal value, less `2 pi` once
/// `w >= Im r` for a root with `Re r > 0`, `Im r > 0` (where the principal value jumps).
fn factor_phase(jw: Complex64, r: Complex64) -> f64 {
    let a = (jw - r).arg();
    if r.re > 0.0 && r.im > 0.0 && jw.im >= r.im {
        a - TAU
    } else {
        a
    }
}
