//! The argument principle for `P(s) = A(s) + B(s) e^{-s tau}`: the change of `arg P` along a
//! straight segment of the `s` plane with certified steps, and the count of right-half-plane roots
//! from the walk up the imaginary axis (module docs of [`super`], section 3).

use std::f64::consts::PI;

use num_complex::Complex64;

use super::cpoly::{norm_sqr_on_axis, positive_beyond, CPoly};
use super::DelayLoop;
use crate::error::{Error, Result};

/// Most steps one argument-principle walk may take before it gives up with
/// [`Error::NoConvergence`] (a root very near the path, or a loop whose bounds are very loose).
pub const MAX_ARG_STEPS: usize = 2_000_000;

/// Safety factor on the step condition `M1 h <= SAFE |P|` (below 1 to absorb rounding in the
/// bounds).
const SAFE: f64 = 0.9;

/// `A` and `B` as complex polynomials with the delay: what a walk evaluates.
pub(super) struct QuasiParts {
    pub(super) a: CPoly,
    pub(super) b: CPoly,
    pub(super) tau: f64,
}

impl QuasiParts {
    /// `P(s)`.
    pub(super) fn eval(&self, s: Complex64) -> Complex64 {
        self.a.eval_c(s) + self.b.eval_c(s) * (-s * self.tau).exp()
    }

    /// An upper bound of `|dP/ds|` on the disk `|s - c| <= r`:
    /// `|A'| + (|B'| + tau |B|) max |e^{-s tau}|`, the maximum `e^{-tau (Re c - r)}`.
    fn derivative_bound(&self, c: Complex64, r: f64) -> f64 {
        let [_, a1, _] = self.a.bounds(c, r);
        let [b0, b1, _] = self.b.bounds(c, r);
        a1 + (b1 + self.tau * b0) * (-self.tau * (c.re - r)).exp()
    }

    /// The continuous change of `arg P` from `z0` to `z1` along the segment, with steps for which
    /// `P` provably stays in a disk about its value at the step's start that excludes the origin.
    ///
    /// # Errors
    ///
    /// [`Error::NoConvergence`] when a step would have to be shorter than `1e-14` of the
    /// segment's scale (a root on or very near the segment) or after `max_steps` steps.
    pub(super) fn walk(&self, z0: Complex64, z1: Complex64, max_steps: usize) -> Result<f64> {
        let len = (z1 - z0).norm();
        if len == 0.0 {
            return Ok(0.0);
        }
        let dir = (z1 - z0) / len;
        let tiny = 1e-14 * (z0.norm().max(z1.norm()) + len);
        let mut t = 0.0;
        let mut p = self.eval(z0);
        let mut delta = 0.0;
        let mut h = len / 64.0;
        let mut steps = 0usize;
        while t < len {
            if steps >= max_steps {
                return Err(Error::NoConvergence {
                    solver: "argument principle",
                    detail: format!(
                        "{max_steps} steps from {z0} to {z1} reached {}",
                        z0 + dir * t
                    ),
                });
            }
            let s = z0 + dir * t;
            let pn = p.norm();
            if pn == 0.0 || !pn.is_finite() {
                return Err(root_on_path(s));
            }
            h = h.min(len - t);
            loop {
                let m1 = self.derivative_bound(s + dir * (0.5 * h), 0.5 * h);
                if m1 * h <= SAFE * pn {
                    break;
                }
                h *= 0.5;
                if h < tiny {
                    return Err(root_on_path(s));
                }
            }
            let t_next = if len - t - h <= 1e-15 * len {
                len
            } else {
                t + h
            };
            let q = self.eval(z0 + dir * t_next);
            delta += (q / p).arg();
            p = q;
            t = t_next;
            h *= 2.0;
            steps += 1;
        }
        Ok(delta)
    }
}

fn root_on_path(s: Complex64) -> Error {
    Error::NoConvergence {
        solver: "argument principle",
        detail: format!(
            "a root of the characteristic function lies on or very near the path at s = {s}"
        ),
    }
}

impl DelayLoop {
    /// The walk's parts at gain `k`.
    pub(super) fn parts_at(&self, k: f64) -> QuasiParts {
        QuasiParts {
            a: CPoly::from_real(&self.a),
            b: CPoly::from_real(&self.b_at(k)),
            tau: self.tau,
        }
    }

    /// The number of roots of `P(s; k)` with `Re s > 0` (with multiplicity), by the argument
    /// principle on the imaginary axis (module docs, section 3).
    ///
    /// # Errors
    ///
    /// A non-finite `k` (`gain`); a root on (or within rounding of) the imaginary axis, when the
    /// count is undefined, and a walk beyond [`MAX_ARG_STEPS`] ([`Error::NoConvergence`]); a sum of
    /// argument changes that is not within 0.01 of an integer ([`Error::Numerical`]).
    pub fn rhp_roots(&self, k: f64) -> Result<usize> {
        crate::error::require_finite("gain", k)?;
        let b = self.b_at(k);
        let n = self.a.degree().unwrap_or(0);
        let p0 = self.a.coeff(0) + b.coeff(0);
        if p0 == 0.0 {
            return Err(root_on_path(Complex64::new(0.0, 0.0)));
        }
        // Tail: |B/A| < 1/2 beyond w_t.
        let ht = &norm_sqr_on_axis(&self.a) - &norm_sqr_on_axis(&b).scale(4.0);
        let xt = positive_beyond(&ht).ok_or_else(|| Error::Numerical {
            what: "right-half-plane count",
            detail: format!("no frequency bound beyond which |B/A| < 1/2 (gain {k})"),
        })?;
        let wt = xt.sqrt();
        let parts = self.parts_at(k);
        let body = parts.walk(
            Complex64::new(0.0, 0.0),
            Complex64::new(0.0, wt),
            MAX_ARG_STEPS,
        )?;
        // Delta arg A on [w_t, inf): each factor j w - r sweeps the angle from (-Re r, w_t - Im r)
        // to the upward direction, less than pi, so its principal value is the change.
        let a_tail: f64 = self.a_roots.iter().map(|r| (-r.re).atan2(wt - r.im)).sum();
        let jw = Complex64::new(0.0, wt);
        let beta = b.eval_c(jw) * (-jw * self.tau).exp() / self.a.eval_c(jw);
        let tail = a_tail - (1.0 + beta).arg();
        let z = n as f64 / 2.0 - (body + tail) / PI;
        let zr = z.round();
        if (z - zr).abs() > 0.01 || zr < 0.0 || !z.is_finite() {
            return Err(Error::Numerical {
                what: "right-half-plane count",
                detail: format!(
                    "the argument principle gave {z} roots at gain {k}, not an integer"
                ),
            });
        }
        Ok(zr as usize)
    }
}
