//! Bracketed scalar root finding (Brent–Dekker), written once and used by every module that needs a
//! switching time or a fixed point.
//!
//! Brent's method combines bisection, the secant step and inverse quadratic interpolation and keeps a
//! sign-changing bracket at every step, so it cannot wander off the way an unguarded Newton step can.
//! A call without a sign change, or one that exhausts its iteration cap, returns
//! [`Error::NoConvergence`]: the caller always learns that the root was not found.
//!
//! # References
//!
//! R. P. Brent, *Algorithms for Minimization without Derivatives*, Prentice-Hall, 1973, chapter 4.

use crate::error::{Error, Result};

/// Iteration cap of [`brent`]; bisection alone halves a bracket of width 10 to 1e-15 in about 54 steps.
pub const MAX_ITERATIONS: usize = 200;

/// Finds a root of `f` in `[a, b]`, given `fa = f(a)` and `fb = f(b)` of opposite signs (or one zero).
///
/// Stops when the bracket is narrower than `2 * (4 eps |x| + tol / 2)` or `f` is exactly zero.
/// Returns [`Error::NoConvergence`] when the bracket holds no sign change, when `f` returns a
/// non-finite value, or after [`MAX_ITERATIONS`] iterations.
pub fn brent<F: FnMut(f64) -> f64>(
    mut f: F,
    a: f64,
    b: f64,
    fa: f64,
    fb: f64,
    tol: f64,
) -> Result<f64> {
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    if !(fa.is_finite() && fb.is_finite()) {
        return Err(Error::NoConvergence {
            solver: "brent",
            detail: format!("non-finite function value at the bracket [{a}, {b}]"),
        });
    }
    if fa == 0.0 {
        return Ok(a);
    }
    if fb == 0.0 {
        return Ok(b);
    }
    if fa.signum() == fb.signum() {
        return Err(Error::NoConvergence {
            solver: "brent",
            detail: format!("no sign change in [{a}, {b}] (f = {fa:e}, {fb:e})"),
        });
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..MAX_ITERATIONS {
        if fb.signum() == fc.signum() {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 4.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            return Ok(b);
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            // exact identity test: `c` was copied from `a` (secant step), not a tolerance question
            #[allow(clippy::float_cmp)]
            let secant = a == c;
            if secant {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            let min1 = 3.0 * xm * q - (tol1 * q).abs();
            let min2 = (e * q).abs();
            if 2.0 * p < min1.min(min2) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b);
        if !fb.is_finite() {
            return Err(Error::NoConvergence {
                solver: "brent",
                detail: format!("non-finite function value at x = {b}"),
            });
        }
    }
    Err(Error::NoConvergence {
        solver: "brent",
        detail: format!("{MAX_ITERATIONS} iterations without meeting tolerance {tol:e}"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_cubic_root() {
        let f = |x: f64| x * x * x - 2.0;
        let r = brent(f, 0.0, 2.0, f(0.0), f(2.0), 1e-15).unwrap();
        assert!((r - 2f64.cbrt()).abs() < 1e-14);
    }

    #[test]
    fn refuses_bracket_without_sign_change() {
        let f = |x: f64| x * x + 1.0;
        assert!(brent(f, -1.0, 1.0, f(-1.0), f(1.0), 1e-12).is_err());
    }
}
