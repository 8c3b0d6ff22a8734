//! Bracketed scalar root finding (Brent–Dekker), written once and used by every module that needs a
//! switching time or a fixed point.
//!
//! Brent's method combines bisection, the secant step and inverse quadratic interpolation and keeps a
//! sign-changing bracket at every step, so it cannot wander off the way an unguarded Newton step can.
//! One iteration serves two entry points that differ only in tolerance and in which end of the final
//! bracket they report:
//!
//! * [`brent`], for switching times and fixed points: a caller-given tolerance; a call without a sign
//!   change, with a non-finite value, or that exhausts its iteration cap returns
//!   [`Error::NoConvergence`], so the caller always learns that the root was not found.
//! * [`brent_after_crossing`], for event location in [`crate::ode`]: a few ulps, and the point
//!   returned lies just after the crossing (the sign of `f(b)`), so an integrator restarting there
//!   sees the new sign. It never fails (see its docs for what it returns on a bad bracket).
//!
//! # References
//!
//! R. P. Brent, *Algorithms for Minimization without Derivatives*, Prentice-Hall, 1973, chapter 4.

use crate::error::{Error, Result};

/// Iteration cap of [`brent`] and [`brent_after_crossing`]; bisection alone halves a bracket of width
/// 10 to 1e-15 in about 54 steps.
pub const MAX_ITERATIONS: usize = 200;

/// Which end of the final bracket a converged root is reported at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    /// The best iterate (smallest `|f|` of the two bracket ends).
    Best,
    /// The end where `f` is zero or has the sign of `f(b)` at the start: for an event function, the
    /// point just after the crossing.
    SignOfB,
}

/// When the iteration stops and what it reports: converged when half the bracket is at most
/// `rel_eps * |b| + abs_tol` (or `f(b) = 0`), reporting the end given by `side`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Stopping {
    rel_eps: f64,
    abs_tol: f64,
    side: Side,
}

/// How one run of the Brent–Dekker iteration ended.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Zeroin {
    /// A root to the requested tolerance.
    Root(f64),
    /// `f(a)` and `f(b)` have the same sign.
    NoSignChange,
    /// `f` returned a non-finite value at `x`; `fallback` is the last bracket end on the requested
    /// side.
    NonFinite { x: f64, fallback: f64 },
    /// The iteration cap was reached; `last` is the latest iterate.
    MaxIterations { last: f64 },
}

/// The Brent–Dekker iteration (zeroin) shared by [`brent`] and [`brent_after_crossing`].
fn zeroin<F: FnMut(f64) -> f64>(
    mut f: F,
    a: f64,
    b: f64,
    fa: f64,
    fb: f64,
    stop: Stopping,
) -> Zeroin {
    let Stopping {
        rel_eps,
        abs_tol,
        side,
    } = stop;
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    if fa == 0.0 {
        return Zeroin::Root(a);
    }
    if fb == 0.0 {
        return Zeroin::Root(b);
    }
    if fa.signum() == fb.signum() {
        return Zeroin::NoSignChange;
    }
    let right_positive = fb > 0.0;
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
        let tol1 = rel_eps * b.abs() + abs_tol;
        let xm = 0.5 * (c - b);
        if fb == 0.0 {
            return Zeroin::Root(b);
        }
        if xm.abs() <= tol1 {
            // b and c bracket the root within 2 tol1; c is on the other side of it from b
            return Zeroin::Root(match side {
                Side::SignOfB if (fb > 0.0) != right_positive => c,
                _ => b,
            });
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
            // a (the previous iterate) and c bracket the root; report the one on the wanted side
            let fallback = if (fa > 0.0) == right_positive { a } else { c };
            return Zeroin::NonFinite { x: b, fallback };
        }
    }
    Zeroin::MaxIterations { last: b }
}

/// Finds a root of `f` in `[a, b]`, given `fa = f(a)` and `fb = f(b)` of opposite signs (or one zero).
///
/// Stops when the bracket is narrower than `2 * (4 eps |x| + tol / 2)` or `f` is exactly zero.
/// Returns [`Error::NoConvergence`] when the bracket holds no sign change, when `f` returns a
/// non-finite value, or after [`MAX_ITERATIONS`] iterations.
pub fn brent<F: FnMut(f64) -> f64>(
    f: F,
    a: f64,
    b: f64,
    fa: f64,
    fb: f64,
    tol: f64,
) -> Result<f64> {
    if !(fa.is_finite() && fb.is_finite()) {
        return Err(Error::NoConvergence {
            solver: "brent",
            detail: format!("non-finite function value at the bracket [{a}, {b}]"),
        });
    }
    match zeroin(
        f,
        a,
        b,
        fa,
        fb,
        Stopping {
            rel_eps: 4.0 * f64::EPSILON,
            abs_tol: 0.5 * tol,
            side: Side::Best,
        },
    ) {
        Zeroin::Root(x) => Ok(x),
        Zeroin::NoSignChange => Err(Error::NoConvergence {
            solver: "brent",
            detail: format!("no sign change in [{a}, {b}] (f = {fa:e}, {fb:e})"),
        }),
        Zeroin::NonFinite { x, .. } => Err(Error::NoConvergence {
            solver: "brent",
            detail: format!("non-finite function value at x = {x}"),
        }),
        Zeroin::MaxIterations { .. } => Err(Error::NoConvergence {
            solver: "brent",
            detail: format!("{MAX_ITERATIONS} iterations without meeting tolerance {tol:e}"),
        }),
    }
}

/// Brent's method for event location: a root of `f` on `[a, b]` with `f(a) = fa`, `f(b) = fb` of
/// opposite signs (or one of them zero), to a few ulps (bracket half-width `2 eps |x| + 1e-300`).
/// The returned point lies on the side of `b`: the value there is zero or has the sign of `fb`. For
/// an event function this is the time just after the crossing, so a driver that restarts there sees
/// the new sign.
///
/// Never fails, as an event locator on a bracket it has already checked needs: without a sign change
/// it returns `b`; if `f` turns non-finite, the last bracket end on the side of `b`; after
/// [`MAX_ITERATIONS`], the latest iterate.
pub fn brent_after_crossing<F: FnMut(f64) -> f64>(f: F, a: f64, b: f64, fa: f64, fb: f64) -> f64 {
    match zeroin(
        f,
        a,
        b,
        fa,
        fb,
        Stopping {
            rel_eps: 2.0 * f64::EPSILON,
            abs_tol: 1e-300,
            side: Side::SignOfB,
        },
    ) {
        Zeroin::Root(x) => x,
        Zeroin::NoSignChange => b,
        Zeroin::NonFinite { fallback, .. } => fallback,
        Zeroin::MaxIterations { last } => last,
    }
}

/// A bisection on a size `k` for the point where a discrete outcome changes (the basin boundary
/// between two outcomes of a simulation, say), that can be taken further in stages.
///
/// [`Bisection::start`] evaluates both ends of the bracket, [`Bisection::refine`] halves it until
/// it is narrow enough. The midpoints depend only on the bracket, so refining to `1e-2`, then to
/// `1e-9`, visits the same sizes and ends on the same bracket as refining to `1e-9` at once: a
/// caller can stop as soon as the bracket is good enough for what it needs (see
/// [`crate::verify`]'s saddle search). Every size whose outcome equals the one at the lower end
/// moves the lower end, any other outcome the upper end; `P` is whatever else an evaluation gives
/// that the caller wants kept at the two ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Bisection<O, P> {
    /// Largest size seen with outcome [`Self::below`].
    pub lower: f64,
    /// Smallest size seen with another outcome.
    pub upper: f64,
    /// Outcome at [`Self::lower`] (that of the start's lower end).
    pub below: O,
    /// Outcome at [`Self::upper`].
    pub above: O,
    /// What the evaluation at [`Self::lower`] gave besides the outcome.
    pub at_lower: P,
    /// What the evaluation at [`Self::upper`] gave besides the outcome.
    pub at_upper: P,
    /// Evaluations made.
    pub runs: usize,
}

impl<O: PartialEq + std::fmt::Debug, P> Bisection<O, P> {
    /// Evaluates `eval` at both ends of `[lo, hi]` (two runs).
    ///
    /// # Errors
    ///
    /// `lo`, `hi` not finite with `lo < hi` ([`Error::InvalidParameter`]); the same outcome at
    /// both ends ([`Error::NoConvergence`] from `solver`, naming the outcome); errors of `eval`.
    pub fn start<F>(solver: &'static str, eval: &mut F, lo: f64, hi: f64) -> Result<Self>
    where
        F: FnMut(f64) -> Result<(O, P)>,
    {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(Error::invalid(
                "lo",
                lo,
                format!("must be finite and < hi = {hi}"),
            ));
        }
        let (below, at_lower) = eval(lo)?;
        let (above, at_upper) = eval(hi)?;
        if below == above {
            return Err(Error::NoConvergence {
                solver,
                detail: format!("the same outcome {below:?} at both ends of [{lo}, {hi}]"),
            });
        }
        Ok(Self {
            lower: lo,
            upper: hi,
            below,
            above,
            at_lower,
            at_upper,
            runs: 2,
        })
    }

    /// Halves the bracket until `upper - lower <= rel_tol * |upper|` or `max_runs` evaluations
    /// have been made in all (counting those of [`Self::start`] and of earlier refinements).
    ///
    /// # Errors
    ///
    /// `rel_tol` not in (0, 1) ([`Error::InvalidParameter`]); errors of `eval`.
    pub fn refine<F>(&mut self, eval: &mut F, rel_tol: f64, max_runs: usize) -> Result<()>
    where
        F: FnMut(f64) -> Result<(O, P)>,
    {
        if !(rel_tol > 0.0 && rel_tol < 1.0) {
            return Err(Error::invalid("rel_tol", rel_tol, "must be in (0, 1)"));
        }
        while !self.is_within(rel_tol) && self.runs < max_runs.max(2) {
            let m = 0.5 * (self.lower + self.upper);
            let (o, p) = eval(m)?;
            self.runs += 1;
            if o == self.below {
                self.lower = m;
                self.at_lower = p;
            } else {
                self.upper = m;
                self.above = o;
                self.at_upper = p;
            }
        }
        Ok(())
    }

    /// Whether the bracket is at most `rel_tol` wide, relative to its upper end.
    pub(crate) fn is_within(&self, rel_tol: f64) -> bool {
        self.upper - self.lower <= rel_tol * self.upper.abs()
    }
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
    fn after_crossing_lands_on_the_side_of_b() {
        // falling function: the point returned must have f <= 0 (the sign of f(b))
        let f = |x: f64| 1.0 / 3.0 - x;
        let t = brent_after_crossing(f, 0.0, 1.0, f(0.0), f(1.0));
        assert!(
            f(t) <= 0.0 && (t - 1.0 / 3.0).abs() <= 4.0 * f64::EPSILON,
            "{t}"
        );
        // the same bracket through `brent` converges to within its tolerance
        let r = brent(f, 0.0, 1.0, f(0.0), f(1.0), 1e-15).unwrap();
        assert!((r - 1.0 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn refuses_bracket_without_sign_change() {
        let f = |x: f64| x * x + 1.0;
        assert!(brent(f, -1.0, 1.0, f(-1.0), f(1.0), 1e-12).is_err());
    }

    /// The outcome of `x`: below or above `t`.
    fn side(t: f64) -> impl FnMut(f64) -> Result<(bool, f64)> {
        move |x| Ok((x >= t, x))
    }

    #[test]
    fn bisection_brackets_the_change_of_outcome() {
        let t = 0.7312345;
        let mut eval = side(t);
        let mut b = Bisection::start("test", &mut eval, 0.25, 2.0).unwrap();
        b.refine(&mut eval, 1e-9, 100).unwrap();
        assert!(b.lower < t && t <= b.upper, "{} {}", b.lower, b.upper);
        assert!(b.upper - b.lower <= 1e-9 * b.upper);
        assert_eq!((b.below, b.above), (false, true));
        assert_eq!((b.at_lower, b.at_upper), (b.lower, b.upper));
        // Halving 1.75 to 1e-9 of 0.73 takes 32 midpoints: 1.75 / 2^31 = 8.1e-10 is still
        // wider than 7.3e-10, 1.75 / 2^32 = 4.1e-10 is not.
        assert_eq!(b.runs, 34);
    }

    #[test]
    fn staged_bisection_ends_where_one_refinement_ends() {
        let t = 1.2345678;
        let mut eval = side(t);
        let mut once = Bisection::start("test", &mut eval, 0.25, 2.0).unwrap();
        once.refine(&mut eval, 1e-9, 50).unwrap();
        let mut staged = Bisection::start("test", &mut eval, 0.25, 2.0).unwrap();
        for tol in [1e-2, 1e-5, 1e-8, 1e-9] {
            staged.refine(&mut eval, tol, 50).unwrap();
            assert!(staged.is_within(tol));
        }
        assert_eq!(once, staged);
        // The run budget counts every stage: 12 runs in all, whatever the tolerance.
        let mut capped = Bisection::start("test", &mut eval, 0.25, 2.0).unwrap();
        capped.refine(&mut eval, 1e-2, 6).unwrap();
        capped.refine(&mut eval, 1e-9, 12).unwrap();
        assert_eq!(capped.runs, 12);
        assert!(!capped.is_within(1e-3));
    }

    #[test]
    fn bisection_refuses_bad_brackets_and_tolerances() {
        let mut eval = side(0.5);
        assert!(matches!(
            Bisection::start("test", &mut eval, 0.6, 2.0),
            Err(Error::NoConvergence { solver: "test", .. })
        ));
        assert!(Bisection::start("test", &mut eval, 2.0, 0.6).is_err());
        assert!(Bisection::start("test", &mut eval, f64::NAN, 0.6).is_err());
        let mut b = Bisection::start("test", &mut eval, 0.1, 2.0).unwrap();
        assert!(b.refine(&mut eval, 0.0, 10).is_err());
        assert!(b.refine(&mut eval, 1.0, 10).is_err());
        // A third outcome moves the upper end and is reported there.
        let mut three = |x: f64| {
            Ok((
                if x < 0.5 {
                    0
                } else if x < 1.0 {
                    1
                } else {
                    2
                },
                (),
            ))
        };
        let mut b = Bisection::start("test", &mut three, 0.1, 2.0).unwrap();
        assert_eq!(b.above, 2);
        b.refine(&mut three, 1e-6, 100).unwrap();
        assert_eq!((b.below, b.above), (0, 1));
        assert!((b.upper - 0.5).abs() < 1e-6);
    }
}
