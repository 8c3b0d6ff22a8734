//! A pure time delay in a linear loop, exactly: the quasi-polynomial of the loop closed through
//! `e^{-s tau}`, its imaginary-axis crossings in the gain and in the delay, the number of its
//! right-half-plane roots, and its rightmost roots. No Padé approximation anywhere.
//!
//! # The loop
//!
//! A loop `L(s) = (n0 + k n1)/d` (affine in the gain `k`, [`crate::lti::AffineTf`]) with the
//! element's small-signal linearisation `nl/dl`, closed through a delay `tau >= 0`, has the
//! characteristic quasi-polynomial
//!
//! ```text
//! P(s; k, tau) = A(s) + (B0(s) + k B1(s)) e^{-s tau},   A = d dl,  B0 = n0 nl,  B1 = n1 nl,
//! ```
//!
//! ([`DelayLoop`]). For `tau = 0` it is the polynomial `P0 + k P1` of
//! [`crate::lti::AffineTf::char_poly_parts`] and [`crate::linear::char_poly_parts`], with
//! `P0 = A + B0` and `P1 = B1` computed by the same operations, so bit for bit the same
//! polynomials. For `tau > 0` the loop must be of *retarded* type, `deg A > deg B0, deg B1` (a
//! strictly proper delayed part); with `deg B = deg A` it is of neutral type, with root chains
//! that approach a vertical line and stability that a vanishing change of the delay can destroy,
//! which this module refuses. Write `B = B0 + k B1` for one gain and `n = deg A`.
//!
//! # 1. Frequency response ([`DelayedTf`])
//!
//! `L(jw) e^{-j w tau}` has the gain `|L(jw)|` and the continuous phase `arg L(jw) - w tau`, with
//! `arg L` summed factor by factor from the zeros and poles ([`crate::tf::Factored::phase`]).
//!
//! # 2. Crossings in the gain at a fixed delay ([`DelayLoop::gain_sweep`])
//!
//! A root `s = jw` (`w >= 0`) for a real gain `k` means `k = -(A(jw) e^{j w tau} + B0(jw))/B1(jw)`
//! is real. Split off the roots of `B1` at the origin, `B1 = s^m B1'`, and let
//! `G(w) = (-j)^m (A(jw) e^{j w tau} + B0(jw)) conj(B1'(jw)) = U(w) e^{j w tau} + V(w)` with the
//! complex polynomials `U = (-j)^m A(jw) conj B1'(jw)` and `V = (-j)^m B0(jw) conj B1'(jw)` in
//! `w`. Then `k = -G/(w^m |B1'(jw)|^2)`, and the crossings at `w > 0` are the roots of the real,
//! transcendental crossing function
//!
//! ```text
//! F(w) = Im G(w) = Im(U(w) e^{j w tau}) + Im V(w).
//! ```
//!
//! (The factor `w^m` is taken out so that `F` has at most a simple root at `w = 0`, where the
//! crossing of a real root through the origin, `k = -(A(0) + B0(0))/B1(0)`, is handled on its
//! own.) `F` has infinitely many roots, but only finitely many with `|k| <= K`:
//!
//! **Frequency bound.** A crossing needs `|A(jw)| = |B0(jw) + k B1(jw)| <= |B0(jw)| + K |B1(jw)|`,
//! so `|A(jw)|^2 <= 2 |B0(jw)|^2 + 2 K^2 |B1(jw)|^2`. Each `|p(jw)|^2 = p(s) p(-s)` at `s^2 = -x` is
//! a real polynomial in `x = w^2`, so `h(x) = |A|^2 - 2|B0|^2 - 2 K^2 |B1|^2` is one, of degree `n`
//! with leading coefficient `a_n^2 > 0` (retarded type). On `x >= 0`,
//! `h(x) >= g(x) = a_n^2 x^n - sum_{i<n} max(0, -h_i) x^i`, whose coefficients change sign once:
//! by Descartes' rule `g` has exactly one positive root `x*`, and `g > 0` beyond it. So no crossing
//! with `|k| <= K` lies above `w_max(K) = sqrt(x*)` ([`DelayLoop::frequency_bound`]). For large
//! `K`, `x*` grows like `K^(2/(n - deg B1))`: `|k(w)| ~ w^(n - deg B1)` along the crossings.
//!
//! **Certified scan.** On a piece `[a, b]` of `[0, w_max]` with centre `c` and half-width `r`,
//! bounds `M1 >= |F'|` and `M2 >= |F''|` follow from `F' = Im((U' + j tau U) e^{j w tau}) + Im V'`
//! and `F'' = Im((U'' + 2 j tau U' - tau^2 U) e^{j w tau}) + Im V''` with the Taylor bounds of
//! `|U|, |U'|, |U''|, |V'|, |V''|` on the piece. A piece holds no root of `F` if `F(a)`, `F(b)` have
//! one sign and `|F(a)| + |F(b)| > M1 (b - a)` (a root at `z` would give
//! `|F(a)| <= M1 (z - a)` and `|F(b)| <= M1 (b - z)`); it holds exactly the roots of a monotone
//! function if `F'(a)`, `F'(b)` have one sign and `|F'(a)| + |F'(b)| > M2 (b - a)` (the same
//! argument for `F'`): then one root when `F` changes sign, none otherwise. Every other piece is
//! halved. So no sign change of `F` is missed, and each root found is isolated in its piece and
//! refined by Brent's method ([`crate::roots::brent`]). A piece narrower than `1e-13 w` that
//! neither test settles is a (near-)multiple root of `F` and is reported as an error. The bounds
//! are computed in floating point with a safety factor; they are not interval arithmetic.
//!
//! Each root gives `k` (kept if `|k| <= K` and the residual of `P(jw; k)` is at rounding level: a
//! root of `F` at a zero of `B1'(jw)` is no crossing) and the direction of the crossing,
//! `ds/dk = -B1(s) e^{-s tau} / (dP/ds)` at `s = jw`: a pair of roots enters the right half-plane
//! as `k` grows when `Re(ds/dk) > 0` (a count change of `+2`, or `+1` for the real root at `w = 0`).
//!
//! # 3. Counting right-half-plane roots ([`DelayLoop::rhp_roots`])
//!
//! Argument principle on the contour up the imaginary axis and back round a large right
//! half-circle. On the half-circle `|e^{-s tau}| <= 1` and `B/A -> 0`, so `arg P` changes like
//! `arg A`, by `n pi`; with the conjugate symmetry of the axis,
//!
//! ```text
//! Z = n/2 - (1/pi) Delta_{w in [0, inf)} arg P(jw)
//! ```
//!
//! when no root lies on the axis. **Tail.** With `x_t` from the frequency bound applied to
//! `|A|^2 - 4|B|^2`, every `w >= w_t = sqrt(x_t)` has `|B(jw)/A(jw)| < 1/2`: there
//! `P = A (1 + beta)`, `|beta| < 1/2`, so `1 + beta` stays in the disk of radius 1/2 about 1 and
//! does not wind; the tail contributes `Delta arg A` over `[w_t, inf)` minus the principal
//! `arg(1 + beta(w_t))` (`beta -> 0` at infinity). Each factor `jw - r` of `A` turns from the
//! direction `(-Re r, w_t - Im r)` to straight up as `w -> inf`, by less than `pi`, so its share
//! is exactly `atan2(-Re r, w_t - Im r)` (a principal-value phase of `jw - r` would jump by
//! `2 pi` at `w = Im r` for a root with `Re r > 0`, `Im r > 0`). **Body.** On
//! `[0, w_t]` a step `w -> w + h` is taken only when `M1 h <= 0.9 |P(jw)|` with
//! `M1 >= |dP/dw| = |A'(jw) + (B'(jw) - j tau B(jw)) e^{-j w tau}|` bounded on the step: then `P`
//! stays in a disk about `P(jw)` that excludes the origin, and the step's change of the argument
//! is the principal value of `arg(P(j(w + h))/P(jw))`. The count `Z` is the nearest integer to the
//! sum (an error if it is not within 0.01 of one). [`DelayLoop::gain_sweep`] counts every interval
//! between crossings this way and checks the counts against the crossing directions.
//!
//! # 4. Crossings in the delay at a fixed gain ([`DelayLoop::delay_margin`])
//!
//! A root `jw` for some delay needs `|A(jw)| = |B(jw)|`, the gain crossovers of the open loop
//! `(B/A) e^{-s tau}`: the positive roots of the polynomial `|A|^2 - |B|^2` in `x = w^2`, finitely
//! many. At each crossover `w_c` the delays that put a root at `j w_c` are
//! `tau_m = (theta + 2 pi m)/w_c`, `theta = arg(-B/A)` in `[0, 2 pi)`; the extra delay from `tau`
//! to the first of them is `(PM mod 2 pi)/w_c` with `PM = pi + arg(B/A e^{-j w_c tau})` the phase
//! margin at that crossover. The delay margin of a stable loop is the smallest of these over every
//! crossover (the first root to reach the axis as the delay grows from a stable loop must cross
//! into the right half-plane); the direction is `ds/dtau = s B e^{-s tau}/(dP/ds)`.
//!
//! # 5. Rightmost roots ([`DelayLoop::rightmost_roots`])
//!
//! Every root with `Re s >= sigma_min` satisfies `|A(s)| <= |B(s)| e^{tau max(0, -sigma_min)}`,
//! so `|s| <= rho` with `rho` the positive root of
//! `|a_n| r^n - sum_{i<n} |a_i| r^i - e^{tau max(0, -sigma_min)} sum |b_i| r^i`: all of them lie in
//! the box `[sigma_min, rho] x [-rho, rho]`. The argument principle on the box's boundary (steps
//! certified as on the axis) counts them. Newton's method on `P` from a grid of starts over the
//! box's upper half (about 16 per root counted; conjugates added) finds them; where roots are still
//! missing, the box is split in two, each half counted by the argument principle and searched with
//! a local grid of starts, recursively, until every part holds as many roots found as counted.
//! Each root is polished until its Newton steps stop shrinking; its accuracy is its last step
//! `|P/P'|` (quadratic convergence: about the square of the step before), typically `1e-16 |s|`.
//!
//! # Numerical hazards
//!
//! The bounds grow with the loop's order and with `tau w_max`; the scans refuse work beyond their
//! limits ([`MAX_SCAN_PIECES`], [`MAX_ARG_STEPS`]) rather than run without end. A (near-)double
//! root of the crossing function (a crossing where the root only touches the axis) cannot be
//! certified and is an error. A root on the imaginary axis at the gain asked for makes the count
//! undefined (an error naming the frequency).
//!
//! # References
//!
//! K. L. Cooke, P. van den Driessche, "On zeroes of some transcendental equations", Funkcialaj
//! Ekvacioj 29 (1986) 77-90 (crossing directions in the delay). W. Michiels, S.-I. Niculescu,
//! *Stability and Stabilization of Time-Delay Systems*, SIAM, 2007, chapter 1 (retarded and
//! neutral quasi-polynomials, spectrum bounds). R. Bellman, K. L. Cooke, *Differential-Difference
//! Equations*, Academic Press, 1963, chapter 13 (the argument principle for exponential
//! polynomials).

mod count;
mod cpoly;
mod gain;
mod loops;
mod margin;
mod response;
mod rightmost;

pub use gain::{GainCrossing, GainSegment, GainSweep, MAX_SCAN_PIECES};
pub use loops::{check_delay, DEFAULT_GAIN_BOUND_FACTOR, MAX_DELAY};
pub use margin::{Crossover, DelayMargin, DelayMargins};
pub use response::{DelayedFactored, DelayedTf};
pub use rightmost::{QuasiRoot, RightmostRoots, MAX_BOX_ROOTS};

pub use count::MAX_ARG_STEPS;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{require_finite, require_non_negative, Error, Result};
use crate::linear::LoopParams;
use crate::lti::AffineTf;
use crate::poly::Poly;
use crate::tf::Tf;

/// How the count of right-half-plane roots changes at a crossing as the swept parameter grows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Direction {
    /// Roots move into the right half-plane.
    Entering,
    /// Roots move into the left half-plane.
    Leaving,
    /// The root touches the axis (its real part is stationary): no change to first order.
    Tangent,
}

impl Direction {
    /// From the real part of `ds/dp` at the crossing; a derivative smaller than `1e-12` of the
    /// root's speed counts as tangent.
    fn from_rate(ds: Complex64) -> Self {
        if ds.re.abs() <= 1e-12 * ds.norm() || !ds.re.is_finite() {
            Direction::Tangent
        } else if ds.re > 0.0 {
            Direction::Entering
        } else {
            Direction::Leaving
        }
    }
}

/// The quasi-polynomial `P(s; k) = A(s) + (B0(s) + k B1(s)) e^{-s tau}` of a loop closed through a
/// delay (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct DelayLoop {
    a: Poly,
    b0: Poly,
    b1: Poly,
    tau: f64,
    scale: f64,
    a_roots: Vec<Complex64>,
}

impl DelayLoop {
    /// The quasi-polynomial from its parts, with the frequency scale of
    /// [`crate::linear::stable_gain_intervals`] (from `A + B0`).
    ///
    /// # Errors
    ///
    /// A negative or non-finite `tau` (`delay`), non-finite coefficients, `A` constant, an improper
    /// part (`deg B0` or `deg B1 > deg A`), or a delay with a part that is not strictly proper
    /// (`deg B0` or `deg B1 = deg A` with `tau > 0`: a neutral-type loop).
    ///
    /// ```
    /// use dfstab::delay::DelayLoop;
    /// use dfstab::poly::Poly;
    /// // s + k e^{-s tau}: stable for 0 < k < pi/(2 tau).
    /// let q = DelayLoop::new(Poly::new(vec![0.0, 1.0]), Poly::default(), Poly::constant(1.0), 0.5).unwrap();
    /// assert_eq!(q.rhp_roots(1.0).unwrap(), 0);
    /// assert_eq!(q.rhp_roots(3.5).unwrap(), 2);
    /// ```
    pub fn new(a: Poly, b0: Poly, b1: Poly, tau: f64) -> Result<Self> {
        let scale = crate::linear::frequency_scale(&(&a + &b0));
        Self::with_scale(a, b0, b1, tau, scale)
    }

    /// The quasi-polynomial of `L = (n0 + k n1)/d` closed through the linearisation `lin = nl/dl`
    /// and a delay: `A = dl d`, `B0 = nl n0`, `B1 = nl n1`, multiplied in the order of
    /// [`AffineTf::char_poly_parts`] (so `A + B0` and `B1` are its `P0` and `P1` bit for bit).
    ///
    /// # Errors
    ///
    /// As [`DelayLoop::new`].
    pub fn from_affine(l: &AffineTf, lin: &Tf, tau: f64) -> Result<Self> {
        Self::new(&lin.den * &l.d, &lin.num * &l.n0, &lin.num * &l.n1, tau)
    }

    /// The paper's loop (`L = E (a0 + a1 s) A/C`, gain `a1`) closed through a delay:
    /// `A = C D_E`, `B0 = wn^2 a0 A`, `B1 = wn^2 s A`, in the operations of
    /// [`crate::linear::char_poly_parts`] (its `P0 = A + B0` and `P1 = B1` bit for bit), with its
    /// frequency scale `max(wn, 1)`.
    ///
    /// # Errors
    ///
    /// As [`DelayLoop::new`].
    pub fn lester(plant: &Tf, p: &LoopParams, tau: f64) -> Result<Self> {
        let w2 = p.wn * p.wn;
        let de = crate::linear::engine_tf(p.xi, p.wn).den;
        let a = &plant.den * &de;
        let b0 = plant.num.scale(w2 * p.a0);
        let b1 = &Poly::monomial(w2, 1) * &plant.num;
        Self::with_scale(a, b0, b1, tau, p.wn.max(1.0))
    }

    fn with_scale(a: Poly, b0: Poly, b1: Poly, tau: f64, scale: f64) -> Result<Self> {
        require_non_negative("delay", tau)?;
        for (name, p) in [("den", &a), ("num", &b0), ("num", &b1)] {
            if let Some(v) = p.coeffs().iter().find(|v| !v.is_finite()) {
                return Err(Error::invalid(name, *v, "coefficients must be finite"));
            }
        }
        let n = match a.degree() {
            Some(n) if n >= 1 => n,
            _ => {
                return Err(Error::invalid(
                    "den",
                    a.degree().map_or(0.0, |d| d as f64),
                    "the characteristic polynomial's undelayed part must have degree >= 1",
                ))
            }
        };
        for p in [&b0, &b1] {
            let Some(m) = p.degree() else { continue };
            if m > n {
                return Err(Error::invalid(
                    "num",
                    m as f64,
                    format!("numerator degree must not exceed the denominator degree {n} (improper transfer function)"),
                ));
            }
            if m == n && tau > 0.0 {
                return Err(Error::invalid(
                    "delay",
                    tau,
                    format!(
                        "a delay needs a strictly proper loop (delayed part of degree {m} against {n}): \
                         with a direct feedthrough the delayed loop is of neutral type, which is not supported"
                    ),
                ));
            }
        }
        let a_roots = a.roots();
        Ok(DelayLoop {
            a,
            b0,
            b1,
            tau,
            scale,
            a_roots,
        })
    }

    /// The same loop with another delay (validated as in [`DelayLoop::new`]).
    ///
    /// # Errors
    ///
    /// As [`DelayLoop::new`].
    pub fn with_delay(&self, tau: f64) -> Result<Self> {
        require_finite("delay", tau)?;
        Self::with_scale(
            self.a.clone(),
            self.b0.clone(),
            self.b1.clone(),
            tau,
            self.scale,
        )
    }

    /// The undelayed part `A`.
    pub fn a(&self) -> &Poly {
        &self.a
    }

    /// The delayed part independent of the gain, `B0`.
    pub fn b0(&self) -> &Poly {
        &self.b0
    }

    /// The delayed part multiplied by the gain, `B1`.
    pub fn b1(&self) -> &Poly {
        &self.b1
    }

    /// The delay, s.
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// The frequency scale (rad/s) the exact `tau = 0` path uses to tell a root at the origin.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The characteristic polynomial at `tau = 0`, `P0 + k P1` with `P0 = A + B0`, `P1 = B1`.
    pub fn undelayed_parts(&self) -> (Poly, Poly) {
        (&self.a + &self.b0, self.b1.clone())
    }

    /// The bounds of the scans need `deg B0, deg B1 < deg A` (always true with a delay; a
    /// polynomial loop, `tau = 0`, may have a direct feedthrough).
    fn require_strictly_proper(&self) -> Result<()> {
        let n = self.a.degree().unwrap_or(0);
        for p in [&self.b0, &self.b1] {
            if let Some(m) = p.degree().filter(|&m| m >= n) {
                return Err(Error::invalid(
                    "num",
                    m as f64,
                    format!("the delay analyses need a strictly proper loop (degree < {n}); use the exact polynomial methods of `linear` at tau = 0"),
                ));
            }
        }
        Ok(())
    }

    /// `B = B0 + k B1`.
    fn b_at(&self, k: f64) -> Poly {
        &self.b0 + &self.b1.scale(k)
    }

    /// `P(s; k)` at a complex `s`.
    pub fn eval(&self, k: f64, s: Complex64) -> Complex64 {
        let e = (-s * self.tau).exp();
        self.a.eval_c(s) + (self.b0.eval_c(s) + self.b1.eval_c(s) * k) * e
    }

    /// `P(s; k)` and `dP/ds` at a complex `s`.
    pub fn eval_with_derivative(&self, k: f64, s: Complex64) -> (Complex64, Complex64) {
        let e = (-s * self.tau).exp();
        let b = self.b0.eval_c(s) + self.b1.eval_c(s) * k;
        let db = self.b0.derivative().eval_c(s) + self.b1.derivative().eval_c(s) * k;
        let p = self.a.eval_c(s) + b * e;
        let dp = self.a.derivative().eval_c(s) + (db - b * self.tau) * e;
        (p, dp)
    }

    /// The exact stable gains `k > 0` and every crossing, in the form of
    /// [`crate::linear::stable_gain_intervals`].
    ///
    /// With `tau = 0` this is `linear::stable_gain_intervals_scaled` of
    /// [`DelayLoop::undelayed_parts`] with [`DelayLoop::scale`], bit for bit (every `k > 0`;
    /// `k_max` is not used). With `tau > 0`, the intervals of `(0, k_max]` from
    /// [`DelayLoop::gain_sweep`]: a last interval that reaches `k_max` ends there (`hi =
    /// Some(k_max)`) and may go on beyond it.
    ///
    /// # Errors
    ///
    /// Those of [`DelayLoop::gain_sweep`] (for `tau > 0`).
    pub fn stable_gains(
        &self,
        k_max: f64,
    ) -> Result<(Vec<crate::linear::Interval>, Vec<crate::linear::Crossing>)> {
        if self.tau == 0.0 {
            let (p0, p1) = self.undelayed_parts();
            return Ok(crate::linear::stable_gain_intervals_scaled(
                &p0, &p1, self.scale,
            ));
        }
        let sweep = self.gain_sweep(0.0, k_max)?;
        Ok((
            sweep.stable.clone(),
            sweep.crossings.iter().map(|c| c.crossing).collect(),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_bad_delays_and_neutral_loops() {
        let s = Poly::new(vec![1.0, 1.0]);
        for tau in [-1.0, f64::NAN, f64::INFINITY] {
            let e =
                DelayLoop::new(s.clone(), Poly::default(), Poly::constant(1.0), tau).unwrap_err();
            assert!(
                matches!(e, Error::InvalidParameter { ref name, .. } if name == "delay"),
                "{e}"
            );
        }
        // s + 1 + k s e^{-s tau}: neutral type.
        let e =
            DelayLoop::new(s.clone(), Poly::default(), Poly::new(vec![0.0, 1.0]), 0.1).unwrap_err();
        assert!(e.to_string().contains("neutral"), "{e}");
        // Allowed without a delay (a polynomial).
        assert!(DelayLoop::new(s.clone(), Poly::default(), Poly::new(vec![0.0, 1.0]), 0.0).is_ok());
        // Improper.
        let e = DelayLoop::new(s, Poly::new(vec![0.0, 0.0, 1.0]), Poly::constant(1.0), 0.0)
            .unwrap_err();
        assert!(
            matches!(e, Error::InvalidParameter { ref name, .. } if name == "num"),
            "{e}"
        );
    }
}
