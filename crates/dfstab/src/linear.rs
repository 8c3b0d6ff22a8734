//! The linear loop: engine, autopilot, open loop, closed-loop polynomial, exact stability
//! boundaries (figure 8), gain-phase data (figure 9), margins and root loci.
//!
//! # The loop
//!
//! * Control engine, small angles (section "Linear Stability"): `E(s) = wn^2/(s^2 + 2 xi wn s + wn^2)`.
//! * Autopilot, eqs. (5), (6), (22): `theta_f = theta + theta'/mu`, `mu = a0/a1`, so the forward gain
//!   times the feedback is `a0 (s + mu)/mu = a0 + a1 s`.
//! * Linear elements of the open loop, eq. (24): `G(s) = (a0/mu) (s + mu) A(s)/C(s) = (a0 + a1 s) A/C`.
//! * Linear open loop: `L(s) = E(s) G(s)`; closed-loop characteristic polynomial
//!   `P(s) = C(s) D_E(s) + wn^2 (a0 + a1 s) A(s)`, with `D_E = s^2 + 2 xi wn s + wn^2`.
//!
//! # Exact stability boundaries
//!
//! `P` is affine in the rate gain: `P = P0 + a1 P1` with `P0 = C D_E + wn^2 a0 A` and `P1 = wn^2 s A`.
//! A root crosses the imaginary axis at `s = jw` exactly when `P0(jw) + a1 P1(jw) = 0`, i.e. when
//! `Im(P0(jw) conj P1(jw)) = 0` (a real polynomial in `w`) and then `a1 = -P0(jw)/P1(jw)` (real).
//! The real positive roots of that polynomial, the root at `w = 0` and any `a1` at which the degree of
//! `P` drops give every `a1` where stability can change; between consecutive candidates the number of
//! unstable roots is constant, decided by a Routh-Hurwitz test. No grid scan is involved.
//!
//! Likewise the whole boundary in the `(a0, a1)` plane is the curve `a0 + j a1 w = Q(w)` with
//! `Q(w) = -C(jw) D_E(jw)/(wn^2 A(jw))`, parametrised by the crossing frequency; the largest stable
//! `a0` is a stationary point of `Re Q(w)` ([`max_stable_a0`]).
//!
//! # Numerical hazards
//!
//! The crossing polynomial has degree `2 deg P`; its roots are polished by Newton steps, giving
//! boundaries to about 1e-12 relative for the paper's vehicle. Margins of an open-loop-unstable loop
//! (this vehicle is statically unstable) do not by themselves decide closed-loop stability: the
//! Nyquist encirclement count does. [`margins`] therefore also reports the closed-loop verdict.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{require_open_closed, require_positive, Error, Result};
use crate::poly::Poly;
use crate::tf::Tf;

/// Largest attitude gain `a0` the linear analyses accept (their polynomials stay well scaled).
pub const MAX_A0: f64 = 1e12;

/// Largest engine natural frequency `wn`, rad/s, the linear analyses accept.
pub const MAX_WN: f64 = 1e6;

/// Most points of a frequency grid ([`log_grid`]) or root locus ([`root_locus`]); larger counts
/// are refused before anything is allocated.
pub const MAX_GRID_POINTS: usize = 100_000_000;

/// Engine and autopilot parameters of the linear loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LoopParams {
    /// Engine damping ratio, in (0, 1) for the paper (any positive value allowed here, < 10).
    pub xi: f64,
    /// Engine undamped natural frequency, rad/s.
    pub wn: f64,
    /// Attitude gain `a0` (dimensionless), > 0.
    pub a0: f64,
}

impl LoopParams {
    /// Validated parameters (xi in [0, 10), wn in (0, [`MAX_WN`]], a0 in (0, [`MAX_A0`]], all
    /// finite).
    pub fn new(xi: f64, wn: f64, a0: f64) -> Result<Self> {
        require_engine_xi(xi)?;
        // Beyond these the closed-loop polynomial's coefficients (products of wn^2, a0 and the
        // plant's) overflow or lose every digit: `a0 = 1e308` once gave the stable a1 set
        // (0, inf) beside a largest stable a0 of 15.27.
        require_open_closed("wn", wn, 0.0, MAX_WN)?;
        require_open_closed("a0", a0, 0.0, MAX_A0)?;
        Ok(LoopParams { xi, wn, a0 })
    }
}

/// The engine's damping ratio for the linear analyses: `0 <= xi < 10` (an undamped engine is a
/// model the linear loop and the time domain take; the describing function needs `0 < xi < 1`).
pub(crate) fn require_engine_xi(xi: f64) -> Result<f64> {
    if xi.is_finite() && (0.0..10.0).contains(&xi) {
        Ok(xi)
    } else {
        Err(Error::invalid("xi", xi, "must be in [0, 10)"))
    }
}

/// Engine transfer function `wn^2/(s^2 + 2 xi wn s + wn^2)`.
pub fn engine_tf(xi: f64, wn: f64) -> Tf {
    Tf {
        num: Poly::constant(wn * wn),
        den: engine_den(xi, wn),
    }
}

fn engine_den(xi: f64, wn: f64) -> Poly {
    Poly::new(vec![wn * wn, 2.0 * xi * wn, 1.0])
}

/// Autopilot `a0 + a1 s` (eqs. 5, 6, 22 multiplied by `a0`).
pub fn autopilot(a0: f64, a1: f64) -> Poly {
    Poly::new(vec![a0, a1])
}

/// `G(s) = (a0 + a1 s) A(s)/C(s)`, eq. (24).
pub fn open_loop_g(plant: &Tf, a0: f64, a1: f64) -> Tf {
    Tf {
        num: &autopilot(a0, a1) * &plant.num,
        den: plant.den.clone(),
    }
}

/// Linear open loop `E(s) G(s)`.
pub fn linear_open_loop(plant: &Tf, p: &LoopParams, a1: f64) -> Tf {
    engine_tf(p.xi, p.wn).mul(&open_loop_g(plant, p.a0, a1))
}

/// The two parts of the closed-loop characteristic polynomial `P = P0 + a1 P1`.
pub fn char_poly_parts(plant: &Tf, p: &LoopParams) -> (Poly, Poly) {
    let w2 = p.wn * p.wn;
    let p0 = &(&plant.den * &engine_den(p.xi, p.wn)) + &plant.num.scale(w2 * p.a0);
    let p1 = &Poly::monomial(w2, 1) * &plant.num;
    (p0, p1)
}

/// Closed-loop characteristic polynomial for rate gain `a1`.
pub fn char_poly(plant: &Tf, p: &LoopParams, a1: f64) -> Poly {
    let (p0, p1) = char_poly_parts(plant, p);
    &p0 + &p1.scale(a1)
}

/// Whether small motions of a loop come to rest, from its characteristic polynomial `p` closed
/// through the element's small-signal gain ([`crate::feedback::Loop::char_poly_parts`]).
///
/// Without a dead band that is [`is_hurwitz`]: small motions decay. With one (`dead_band`: the
/// element's small-signal gain is zero, a dead zone or a backlash with a gap) the loop is open for
/// motions inside the band and `p` is the linear part's own denominator. Those motions come to
/// rest when every root of `p` has a negative real part except at most a simple root at `s = 0`
/// (an integrator holds a constant inside the band: the loop is at rest there, not diverging). A
/// double root at 0 drifts out of the band, and a root on the rest of the imaginary axis keeps
/// oscillating: neither comes to rest.
pub fn small_motions_rest(p: &Poly, dead_band: bool) -> bool {
    if !dead_band {
        return is_hurwitz(p);
    }
    let zeros = p.zero_root_multiplicity();
    if zeros > 1 {
        return false;
    }
    let q = p.deflate_zero_roots(zeros);
    match q.degree() {
        None => false,
        Some(0) => true,
        Some(_) => is_hurwitz(&q),
    }
}

/// Routh-Hurwitz test: true when every root of `p` has a strictly negative real part.
///
/// A zero in the first column (a root on the imaginary axis, or a degenerate table) counts as not
/// stable. `p` must have degree >= 1.
pub fn is_hurwitz(p: &Poly) -> bool {
    let Some(n) = p.degree() else { return false };
    if n == 0 {
        return false;
    }
    // Descending coefficients, normalised to a positive leading coefficient.
    let sign = p.leading().signum();
    let c: Vec<f64> = (0..=n).rev().map(|i| p.coeff(i) * sign).collect();
    if c.iter().any(|&x| x <= 0.0) {
        return false;
    }
    let mut r0: Vec<f64> = c.iter().step_by(2).copied().collect();
    let mut r1: Vec<f64> = c.iter().skip(1).step_by(2).copied().collect();
    for _ in 0..n {
        let Some(&lead) = r1.first() else { break };
        if lead <= 0.0 {
            return false;
        }
        let next: Vec<f64> = (0..r0.len().saturating_sub(1))
            .map(|j| r0[j + 1] - r0[0] / lead * r1.get(j + 1).copied().unwrap_or(0.0))
            .collect();
        r0 = std::mem::replace(&mut r1, next);
        if r1.is_empty() {
            break;
        }
    }
    true
}

/// A range of the rate gain `a1`: `(lo, hi)`, `hi = None` when unbounded. Serialized as the pair
/// `[lo, hi]` with `null` for an unbounded end.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "(f64, Option<f64>)", into = "(f64, Option<f64>)")]
pub struct Interval {
    /// Lower end (0 when the interval reaches down to `a1 -> 0+`).
    pub lo: f64,
    /// Upper end, or `None` for no upper bound.
    pub hi: Option<f64>,
}

impl From<(f64, Option<f64>)> for Interval {
    fn from((lo, hi): (f64, Option<f64>)) -> Self {
        Interval { lo, hi }
    }
}

impl From<Interval> for (f64, Option<f64>) {
    fn from(iv: Interval) -> Self {
        (iv.lo, iv.hi)
    }
}

impl Interval {
    /// True when `x` lies strictly inside.
    pub fn contains(&self, x: f64) -> bool {
        x > self.lo && self.hi.is_none_or(|h| x < h)
    }
}

/// The rate gains `a1 > 0` for which the linear closed loop is stable, for one `(xi, wn, a0)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StableSet {
    /// Loop parameters.
    #[serde(flatten)]
    pub params: LoopParams,
    /// Disjoint open intervals of `a1`, ascending (empty: no stable `a1`).
    pub stable_a1: Vec<Interval>,
    /// The same set in `mu = a0/a1` (intervals ascending; `hi = None` when `a1 -> 0`).
    pub stable_mu: Vec<Interval>,
    /// Every boundary: `(a1, crossing frequency w in rad/s)`.
    pub crossings: Vec<Crossing>,
}

/// A rate gain at which a closed-loop root lies on the imaginary axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Crossing {
    /// Rate gain `a1`, s.
    pub a1: f64,
    /// Frequency of the imaginary-axis root, rad/s (0 for a real root at the origin, infinite
    /// when the degree of the characteristic polynomial drops).
    pub w: f64,
}

/// Real and imaginary parts of `p(jw)` as real polynomials in `w`.
fn split_jw(p: &Poly) -> (Poly, Poly) {
    let n = p.coeffs().len();
    let mut re = vec![0.0; n];
    let mut im = vec![0.0; n];
    for (k, &c) in p.coeffs().iter().enumerate() {
        match k % 4 {
            0 => re[k] = c,
            1 => im[k] = c,
            2 => re[k] = -c,
            _ => im[k] = -c,
        }
    }
    (Poly::new(re), Poly::new(im))
}

/// Every `a1 > 0` at which a closed-loop root is on the imaginary axis, ascending
/// ([`crossings_affine`] of [`char_poly_parts`] with the frequency scale `max(wn, 1)`).
pub fn crossings(plant: &Tf, p: &LoopParams) -> Vec<Crossing> {
    let (p0, p1) = char_poly_parts(plant, p);
    crossings_affine(&p0, &p1, p.wn.max(1.0))
}

/// Every gain `k > 0` at which a root of `P = P0 + k P1` lies on the imaginary axis, ascending
/// (the [`Crossing::a1`] field holds `k`): the real roots `w > 0` of `Im(P0(jw) conj P1(jw)) = 0`
/// with `k = -Re(P0(jw)/P1(jw)) > 0`, the root through the origin (`w = 0`) and the degree drop
/// (`w` infinite); see the module docs.
///
/// `scale` is a frequency scale of the loop, rad/s (`max(wn, 1)` for the paper's loop): a root
/// `w^2 < 1e-24 scale^2` of the crossing equation is taken as the root at the origin.
///
/// # Numerical hazards
///
/// The crossing polynomial has degree `2 deg P - 1` in `w`; its roots are found in `x = w^2`
/// from the coefficients and polished by Newton steps on the polynomial in `w`. For high-order
/// loops (bending modes, filters) the coefficients span many decades, and the attainable accuracy
/// of `k` is set by how well the expanded `P0`, `P1` represent the loop.
pub fn crossings_affine(p0: &Poly, p1: &Poly, scale: f64) -> Vec<Crossing> {
    let (r0, i0) = split_jw(p0);
    let (r1, i1) = split_jw(p1);
    // F(w) = Im(P0(jw) conj P1(jw)) is odd in w (even times odd parts), F(w) = w g(w^2):
    // solving g(x) = 0 for x = w^2 > 0 halves the degree and removes the +-w root symmetry that
    // slows the companion-matrix QR iteration.
    let f = &(&i0 * &r1) - &(&r0 * &i1);
    let g = in_square(&f, 1);
    let mut out = Vec::new();
    for x in g.real_roots_in(1e-24 * scale * scale, f64::INFINITY) {
        let w = polish_real_root(&f, x.sqrt());
        let q0 = p0.eval_jw(w);
        let q1 = p1.eval_jw(w);
        if q1.norm() == 0.0 {
            continue;
        }
        let a1 = -(q0 / q1).re;
        if a1 > 0.0 && a1.is_finite() {
            out.push(Crossing { a1, w });
        }
    }
    // A real root through the origin.
    let (c0, c1) = (p0.coeff(0), p1.coeff(0));
    if c1 != 0.0 {
        let a1 = -c0 / c1;
        if a1 > 0.0 {
            out.push(Crossing { a1, w: 0.0 });
        }
    }
    // Degree drop: a root through infinity.
    let n = p0.coeffs().len().max(p1.coeffs().len());
    if n > 0 && p1.coeff(n - 1) != 0.0 {
        let a1 = -p0.coeff(n - 1) / p1.coeff(n - 1);
        if a1 > 0.0 {
            out.push(Crossing {
                a1,
                w: f64::INFINITY,
            });
        }
    }
    out.sort_by(|a, b| a.a1.total_cmp(&b.a1));
    out.dedup_by(|a, b| (a.a1 - b.a1).abs() <= 1e-13 * b.a1);
    out
}

/// The stable gains `k > 0` of `P = P0 + k P1` (disjoint open intervals, ascending) and every
/// crossing, with the frequency scale of [`crossings_affine`] taken from `P0`
/// ([`frequency_scale`]).
///
/// Between consecutive crossings the number of unstable roots is constant, so one Routh-Hurwitz
/// test at the midpoint (at `2 k + 1` past the last crossing) decides each interval exactly.
///
/// ```
/// use dfstab::linear::stable_gain_intervals;
/// use dfstab::poly::Poly;
/// // s^2 + (k - 1) s + 1: stable exactly for k > 1.
/// let (p0, p1) = (Poly::new(vec![1.0, -1.0, 1.0]), Poly::new(vec![0.0, 1.0]));
/// let (stable, crossings) = stable_gain_intervals(&p0, &p1);
/// assert_eq!(stable.len(), 1);
/// assert!((stable[0].lo - 1.0).abs() < 1e-12 && stable[0].hi.is_none());
/// assert!((crossings[0].w - 1.0).abs() < 1e-12);
/// ```
pub fn stable_gain_intervals(p0: &Poly, p1: &Poly) -> (Vec<Interval>, Vec<Crossing>) {
    stable_gain_intervals_scaled(p0, p1, frequency_scale(p0))
}

/// [`stable_gain_intervals`] with an explicit frequency scale (see [`crossings_affine`]).
pub(crate) fn stable_gain_intervals_scaled(
    p0: &Poly,
    p1: &Poly,
    scale: f64,
) -> (Vec<Interval>, Vec<Crossing>) {
    let cr = crossings_affine(p0, p1, scale);
    let stable_at = |k: f64| is_hurwitz(&(p0 + &p1.scale(k)));
    let mut edges: Vec<f64> = vec![0.0];
    edges.extend(cr.iter().map(|c| c.a1));
    let mut intervals = Vec::new();
    for (i, &lo) in edges.iter().enumerate() {
        let hi = edges.get(i + 1).copied();
        let probe = match hi {
            Some(h) => 0.5 * (lo + h),
            None => 2.0 * lo + 1.0,
        };
        if stable_at(probe) {
            intervals.push(Interval { lo, hi });
        }
    }
    (intervals, cr)
}

/// A frequency scale of a polynomial, rad/s: the geometric mean of the magnitudes of its non-zero
/// roots, `|c_z / c_n|^(1/(n - z))` with `z` exact zero roots, and at least 1.
pub fn frequency_scale(p: &Poly) -> f64 {
    let z = p.zero_root_multiplicity();
    let Some(n) = p.degree() else { return 1.0 };
    if n <= z {
        return 1.0;
    }
    let r = (p.coeff(z) / p.leading()).abs().powf(1.0 / (n - z) as f64);
    if r.is_finite() {
        r.max(1.0)
    } else {
        1.0
    }
}

/// For a polynomial with only even (`parity = 0`) or only odd (`parity = 1`) powers,
/// `f(w) = w^parity h(w^2)`: returns `h`. Coefficients of the other parity are ignored (they are
/// exact zeros by construction where this is used).
fn in_square(f: &Poly, parity: usize) -> Poly {
    Poly::new(f.coeffs().iter().skip(parity).step_by(2).copied().collect())
}

fn polish_real_root(f: &Poly, mut x: f64) -> f64 {
    let df = f.derivative();
    for _ in 0..4 {
        let d = df.eval(x);
        if d == 0.0 {
            break;
        }
        let nx = x - f.eval(x) / d;
        if f.eval(nx).abs() < f.eval(x).abs() {
            x = nx;
        } else {
            break;
        }
    }
    x
}

/// The exact set of stable rate gains `a1 > 0` for one `(xi, wn, a0)` (figure 8).
///
/// ```
/// use dfstab::{linear::{stable_set, LoopParams}, vehicle::Vehicle};
/// let plant = Vehicle::max_q().plant().unwrap();
/// let set = stable_set(&plant, &LoopParams::new(0.7, 2.0, 10.0).unwrap());
/// let mu_hi = set.stable_mu[0].hi.unwrap();
/// assert!((mu_hi - 1.197).abs() < 1e-3);
/// ```
pub fn stable_set(plant: &Tf, p: &LoopParams) -> StableSet {
    let (p0, p1) = char_poly_parts(plant, p);
    let (intervals, cr) = stable_gain_intervals_scaled(&p0, &p1, p.wn.max(1.0));
    let stable_mu = mu_intervals(p.a0, &intervals);
    StableSet {
        params: *p,
        stable_a1: intervals,
        stable_mu,
        crossings: cr,
    }
}

/// The stable rate gains `a1` as `mu = a0/a1` (1/s): each interval `(lo, hi)` becomes
/// `(a0/hi, a0/lo)`, ascending in `mu` (`hi = None` where `a1 -> 0`, `lo = 0` where `a1` is
/// unbounded).
pub fn mu_intervals(a0: f64, a1: &[Interval]) -> Vec<Interval> {
    a1.iter()
        .rev()
        .map(|iv| Interval {
            lo: iv.hi.map_or(0.0, |h| a0 / h),
            hi: if iv.lo > 0.0 { Some(a0 / iv.lo) } else { None },
        })
        .collect()
}

/// A point of the linear stability boundary in the `(a0, a1)` plane, parametrised by the frequency
/// of the imaginary-axis root.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoundaryPoint {
    /// Crossing frequency, rad/s.
    pub w: f64,
    /// Attitude gain.
    pub a0: f64,
    /// Rate gain, s.
    pub a1: f64,
    /// `mu = a0/a1`, 1/s.
    pub mu: f64,
}

/// The boundary curve `a0 + j a1 w = Q(w) = -C(jw) D_E(jw)/(wn^2 A(jw))` at the given frequencies
/// (points with `a0 <= 0` or `a1 <= 0` are dropped). Used to draw figure 8.
pub fn boundary_curve(plant: &Tf, xi: f64, wn: f64, ws: &[f64]) -> Vec<BoundaryPoint> {
    let de = engine_den(xi, wn);
    ws.iter()
        .filter(|&&w| w > 0.0)
        .filter_map(|&w| {
            let q = -plant.den.eval_jw(w) * de.eval_jw(w) / (plant.num.eval_jw(w) * (wn * wn));
            let (a0, a1) = (q.re, q.im / w);
            (a0 > 0.0 && a1 > 0.0 && a0.is_finite() && a1.is_finite()).then_some(BoundaryPoint {
                w,
                a0,
                a1,
                mu: a0 / a1,
            })
        })
        .collect()
}

/// The largest attitude gain `a0` for which some `a1 > 0` is stable, for one `(xi, wn)`.
///
/// Candidates are the stationary points of `Re Q(w)` along the boundary curve (see the module docs),
/// found as real roots of a polynomial; the answer is the largest candidate with stable gains just
/// below it and none just above. Returns `Ok(None)` when no `a0 > 0` is stable at all, and an error
/// when stable gains exist above every candidate (no upper limit found).
pub fn max_stable_a0(plant: &Tf, xi: f64, wn: f64) -> Result<Option<f64>> {
    require_engine_xi(xi)?;
    require_positive("wn", wn)?;
    // Re Q(w) = -Re(C D conj(A)) / (wn^2 |A|^2) = N(w)/D(w) as polynomials in w.
    let cd = &plant.den * &engine_den(xi, wn);
    let (rc, ic) = split_jw(&cd);
    let (ra, ia) = split_jw(&plant.num);
    let n = (&(&rc * &ra) + &(&ic * &ia)).scale(-1.0);
    let d = (&(&ra * &ra) + &(&ia * &ia)).scale(wn * wn);
    // N and D are even in w: with x = w^2, stationary points of n(x)/d(x) for x > 0.
    let (nx, dx) = (in_square(&n, 0), in_square(&d, 0));
    let stat = &(&nx.derivative() * &dx) - &(&nx * &dx.derivative());
    let mut cands: Vec<f64> = stat
        .real_roots_in(1e-24, f64::INFINITY)
        .into_iter()
        .map(|x| polish_real_root(&stat, x))
        .filter_map(|x| {
            let dv = dx.eval(x);
            (dv != 0.0).then(|| nx.eval(x) / dv)
        })
        .filter(|a0| *a0 > 0.0 && a0.is_finite())
        .collect();
    cands.sort_by(|a, b| b.total_cmp(a));
    let has_stable = |a0: f64| -> bool {
        LoopParams::new(xi, wn, a0)
            .map(|p| !stable_set(plant, &p).stable_a1.is_empty())
            .unwrap_or(false)
    };
    let eps = 1e-7;
    if let Some(top) = cands.first() {
        if has_stable(top * (1.0 + eps)) || has_stable(top * 10.0) {
            return Err(Error::Numerical {
                what: "max_stable_a0",
                detail: format!(
                    "stable gains exist above a0 = {}; no upper limit found",
                    top * (1.0 + eps)
                ),
            });
        }
    }
    for c in cands {
        if has_stable(c * (1.0 - eps)) && !has_stable(c * (1.0 + eps)) {
            return Ok(Some(c));
        }
    }
    Ok(None)
}

/// One row of gain-phase data.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GainPhasePoint {
    /// Frequency, rad/s.
    pub w: f64,
    /// `|G(jw)|`.
    pub mag: f64,
    /// `20 log10 |G(jw)|`, dB.
    pub mag_db: f64,
    /// Phase of `G(jw)`, degrees, continuous in `w`.
    pub phase_deg: f64,
}

/// Log-spaced frequencies `w_min .. w_max` (both included), `n >= 2` points.
pub fn log_grid(w_min: f64, w_max: f64, n: usize) -> Result<Vec<f64>> {
    require_positive("w-min", w_min)?;
    require_positive("w-max", w_max)?;
    if w_max <= w_min {
        return Err(Error::invalid(
            "w-max",
            w_max,
            format!("must be > w-min = {w_min}"),
        ));
    }
    if !(2..=MAX_GRID_POINTS).contains(&n) {
        return Err(Error::invalid(
            "points",
            n as f64,
            format!("must be in [2, {MAX_GRID_POINTS}]"),
        ));
    }
    let (l0, l1) = (w_min.ln(), w_max.ln());
    Ok((0..n)
        .map(|i| (l0 + (l1 - l0) * i as f64 / (n - 1) as f64).exp())
        .collect())
}

/// Gain-phase data of a transfer function over the given frequencies (phase unwrapped from the
/// factored form, see [`Tf::phase_unwrapped`]).
pub fn gain_phase(tf: &Tf, ws: &[f64]) -> Vec<GainPhasePoint> {
    let f = tf.factored();
    ws.iter()
        .map(|&w| {
            let mag = tf.mag(w);
            GainPhasePoint {
                w,
                mag,
                mag_db: 20.0 * mag.log10(),
                phase_deg: f.phase(w).to_degrees(),
            }
        })
        .collect()
}

/// Margins of the linear open loop `L = E G` at one `a1`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Margins {
    /// Gain crossovers `|L| = 1`: (frequency rad/s, phase margin deg = 180 + arg L wrapped to (-180, 180]).
    pub phase_margins: Vec<(f64, f64)>,
    /// Phase crossovers `arg L = -180 (mod 360)`: (frequency rad/s, gain margin dB = -20 log10 |L|).
    pub gain_margins: Vec<(f64, f64)>,
    /// Closed-loop verdict from the characteristic polynomial (margins alone cannot decide it for an
    /// open-loop-unstable vehicle).
    pub closed_loop_stable: bool,
}

/// Gain and phase margins of the linear loop, searched over `[w_min, w_max]` (crossings bracketed on a
/// dense log grid, then refined by bisection to 1e-12 relative).
pub fn margins(plant: &Tf, p: &LoopParams, a1: f64, w_min: f64, w_max: f64) -> Result<Margins> {
    require_positive("a1", a1)?;
    let l = linear_open_loop(plant, p, a1);
    margins_of(&l, is_hurwitz(&char_poly(plant, p, a1)), w_min, w_max)
}

/// [`margins`] of any linear open loop `l` (for a loop, its linearisation times `L`), searched over
/// `[w_min, w_max]`; `closed_loop_stable` is the verdict of the closed loop's characteristic
/// polynomial, which the margins alone cannot give.
pub fn margins_of(l: &Tf, closed_loop_stable: bool, w_min: f64, w_max: f64) -> Result<Margins> {
    let f = l.factored();
    margins_by(
        &|w| f.eval_jw(w),
        &|w| f.phase(w),
        closed_loop_stable,
        w_min,
        w_max,
    )
}

/// [`margins_of`] of an open loop given by its value and continuous phase at `jw` (a delayed
/// loop's, [`crate::delay::DelayedTf::margins`]).
pub(crate) fn margins_by(
    value: &dyn Fn(f64) -> Complex64,
    phase: &dyn Fn(f64) -> f64,
    closed_loop_stable: bool,
    w_min: f64,
    w_max: f64,
) -> Result<Margins> {
    let ws = log_grid(w_min, w_max, 4000)?;
    let lmag = |w: f64| value(w).norm().ln();
    let pc = |w: f64| {
        let ph = phase(w) + std::f64::consts::PI;
        // distance to the nearest multiple of 2 pi, signed
        ph - (ph / (2.0 * std::f64::consts::PI)).round() * 2.0 * std::f64::consts::PI
    };
    let wrap = |deg: f64| {
        let mut x = deg.rem_euclid(360.0);
        if x > 180.0 {
            x -= 360.0;
        }
        x
    };
    let mut pm = Vec::new();
    let mut gm = Vec::new();
    for win in ws.windows(2) {
        let (a, b) = (win[0], win[1]);
        if lmag(a).signum() != lmag(b).signum() {
            let w = bisect(&lmag, a, b);
            pm.push((w, wrap(180.0 + phase(w).to_degrees())));
        }
        let (pa, pb) = (pc(a), pc(b));
        if pa.signum() != pb.signum() && (pa - pb).abs() < 1.0 {
            let w = bisect(&pc, a, b);
            gm.push((w, -20.0 * value(w).norm().log10()));
        }
    }
    Ok(Margins {
        phase_margins: pm,
        gain_margins: gm,
        closed_loop_stable,
    })
}

fn bisect(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa0 = f(a);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if (b - a) <= 1e-13 * m {
            break;
        }
        if f(m).signum() == fa0.signum() {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Closed-loop roots along a grid of rate gains, ordered so that each branch is continuous.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RootLocus {
    /// Loop parameters.
    pub params: LoopParams,
    /// Rate gains, s.
    pub a1: Vec<f64>,
    /// `branches[k][i]`: the k-th root at `a1[i]`.
    pub branches: Vec<Vec<Complex64>>,
    /// Roots at `a1 = 0` (the loop with attitude feedback only).
    pub start: Vec<Complex64>,
    /// Finite end points as `a1 -> infinity` (roots of `P1`).
    pub end: Vec<Complex64>,
}

/// Root locus of the linear closed loop for `a1` in `[0, a1_max]` with `n >= 2` points; each step
/// assigns roots to the branch whose previous root is nearest (greedy, exact for well-separated roots).
pub fn root_locus(plant: &Tf, p: &LoopParams, a1_max: f64, n: usize) -> Result<RootLocus> {
    require_positive("a1-max", a1_max)?;
    let (p0, p1) = char_poly_parts(plant, p);
    let g = root_locus_affine(&p0, &p1, a1_max, n)?;
    Ok(RootLocus {
        params: *p,
        start: g.start,
        end: g.end,
        a1: g.gains,
        branches: g.branches,
    })
}

/// The root locus of any loop `P = P0 + k P1` for `k` in `[0, k_max]` ([`root_locus`] for the
/// paper's loop).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GainLocus {
    /// The gains, `n` values from 0 to `k_max`.
    pub gains: Vec<f64>,
    /// One continuous branch per root: `branches[r][i]` at `gains[i]`.
    pub branches: Vec<Vec<Complex64>>,
    /// Roots of `P0` (`k = 0`).
    pub start: Vec<Complex64>,
    /// Roots of `P1` (where finite roots go as `k -> infinity`).
    pub end: Vec<Complex64>,
}

/// The closed-loop roots of `P0 + k P1` on `n >= 2` gains from 0 to `k_max`, matched into
/// continuous branches (nearest root to each branch's last point).
pub fn root_locus_affine(p0: &Poly, p1: &Poly, k_max: f64, n: usize) -> Result<GainLocus> {
    require_positive("gain max", k_max)?;
    if !(2..=MAX_GRID_POINTS).contains(&n) {
        return Err(Error::invalid(
            "points",
            n as f64,
            format!("must be in [2, {MAX_GRID_POINTS}]"),
        ));
    }
    let gains: Vec<f64> = (0..n).map(|i| k_max * i as f64 / (n - 1) as f64).collect();
    let mut branches: Vec<Vec<Complex64>> = Vec::new();
    for (i, &k) in gains.iter().enumerate() {
        let roots = (p0 + &p1.scale(k)).roots();
        if i == 0 {
            branches = roots.iter().map(|r| vec![*r]).collect();
            continue;
        }
        let mut free: Vec<Option<Complex64>> = roots.into_iter().map(Some).collect();
        for b in branches.iter_mut() {
            let last = *b.last().unwrap_or(&Complex64::new(0.0, 0.0));
            let (j, _) = free
                .iter()
                .enumerate()
                .filter_map(|(j, r)| r.map(|r| (j, (r - last).norm())))
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .unwrap_or((0, 0.0));
            if let Some(r) = free[j].take() {
                b.push(r);
            }
        }
    }
    Ok(GainLocus {
        gains,
        branches,
        start: p0.roots(),
        end: p1.roots(),
    })
}

/// The largest stable attitude gain for one `(xi, wn)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MaxA0 {
    /// Engine damping ratio.
    pub xi: f64,
    /// Engine natural frequency, rad/s.
    pub wn: f64,
    /// Largest `a0` with a stable `a1`, or `None` if no `a0 > 0` is stable.
    pub a0: Option<f64>,
}
