//! Crossings of the imaginary axis in the gain at a fixed delay: the frequency bound, the
//! certified scan of the crossing function `F(w)`, Brent refinement, crossing directions, and the
//! right-half-plane count of every interval between crossings (module docs of [`super`],
//! sections 2 and 3).

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::cpoly::{norm_sqr_on_axis, positive_beyond, CPoly};
use super::{DelayLoop, Direction};
use crate::error::{Error, Result};
use crate::linear::{Crossing, Interval};

/// Most pieces the crossing scan may examine (a bound `w_max` far beyond the loop's bandwidth,
/// from a very large gain bound, or a very long delay); beyond it the scan stops with an error.
pub const MAX_SCAN_PIECES: usize = 1_000_000;

/// Most periods `2 pi / tau` of the delay below the frequency bound that a scan accepts.
const MAX_PERIODS: f64 = 1e5;

/// A crossing of the imaginary axis in the gain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GainCrossing {
    /// The gain ([`Crossing::a1`] holds `k`) and the frequency of the root, rad/s (0 for a real
    /// root through the origin).
    #[serde(flatten)]
    pub crossing: Crossing,
    /// Which way the roots go as the gain grows.
    pub direction: Direction,
    /// The change of the right-half-plane count as the gain grows through it: `+-2` for a pair at
    /// `w > 0`, `+-1` for a real root at `w = 0`, 0 when tangent.
    pub count_change: i32,
}

/// An open interval of gains between consecutive crossings (or the ends of the range), with its
/// constant number of right-half-plane roots.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GainSegment {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// Roots with `Re s > 0`, counted by the argument principle at the midpoint.
    pub rhp_roots: usize,
}

/// The linear stability of a delayed loop over a range of the gain ([`DelayLoop::gain_sweep`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GainSweep {
    /// The delay, s.
    pub tau: f64,
    /// The range's lower end.
    pub k_min: f64,
    /// The range's upper end.
    pub k_max: f64,
    /// The proven frequency bound: no crossing with `|k| <= max(|k_min|, |k_max|)` lies above
    /// it, rad/s.
    pub w_max: f64,
    /// Every crossing with `k_min < k < k_max` (farther than `1e-13 max(|k_min|, |k_max|)` from
    /// the ends), ascending in `k` (then `w`).
    pub crossings: Vec<GainCrossing>,
    /// The intervals between crossings, ascending, covering `[k_min, k_max]`.
    pub segments: Vec<GainSegment>,
    /// The segments with no right-half-plane root. An interval that ends at `k_min` or `k_max`
    /// ends there because the range does, not at a crossing.
    pub stable: Vec<Interval>,
}

/// The crossing function `F(w) = Im(U e^{j w tau}) + Im V` and its derivatives' parts.
struct CrossingFunction {
    u: CPoly,
    du: CPoly,
    v: CPoly,
    dv: CPoly,
    tau: f64,
}

impl CrossingFunction {
    fn value(&self, w: f64) -> f64 {
        let e = Complex64::from_polar(1.0, w * self.tau);
        (self.u.eval(w) * e).im + self.v.eval(w).im
    }

    /// `(F, F', rounding-noise estimate of F, of F')`.
    fn value_and_slope(&self, w: f64) -> (f64, f64, f64, f64) {
        let e = Complex64::from_polar(1.0, w * self.tau);
        let (u, du, v, dv) = (
            self.u.eval(w),
            self.du.eval(w),
            self.v.eval(w),
            self.dv.eval(w),
        );
        let jt = Complex64::new(0.0, self.tau);
        let f = (u * e).im + v.im;
        let df = ((du + jt * u) * e).im + dv.im;
        let eps = 64.0 * f64::EPSILON;
        (
            f,
            df,
            eps * (u.norm() + v.norm()),
            eps * (du.norm() + self.tau * u.norm() + dv.norm()),
        )
    }

    /// Bounds of `|F'|` and `|F''|` on `[c - r, c + r]`.
    fn bounds(&self, c: f64, r: f64) -> (f64, f64) {
        let z = Complex64::new(c, 0.0);
        let [u0, u1, u2] = self.u.bounds(z, r);
        let [_, v1, v2] = self.v.bounds(z, r);
        let t = self.tau;
        let safe = 1.0 + 1e-9;
        (
            safe * (u1 + t * u0 + v1),
            safe * (u2 + 2.0 * t * u1 + t * t * u0 + v2),
        )
    }
}

impl DelayLoop {
    /// The proven frequency bound `w_max(K)`, rad/s: no imaginary-axis root `jw` with a gain
    /// `|k| <= K` has `w > w_max` (module docs, section 2).
    ///
    /// # Errors
    ///
    /// `K` negative or not finite (`gain-max`); a part that is not strictly proper (the bound needs
    /// `deg B0, deg B1 < deg A`, `num`); a bound that overflows.
    pub fn frequency_bound(&self, k_bound: f64) -> Result<f64> {
        crate::error::require_non_negative("gain-max", k_bound)?;
        self.require_strictly_proper()?;
        let h = &(&norm_sqr_on_axis(&self.a) - &norm_sqr_on_axis(&self.b0).scale(2.0))
            - &norm_sqr_on_axis(&self.b1).scale(2.0 * k_bound * k_bound);
        let x = positive_beyond(&h)
            .filter(|x| x.is_finite())
            .ok_or_else(|| {
                Error::invalid(
                    "gain-max",
                    k_bound,
                    "the frequency bound of the crossings overflows: use a smaller gain bound",
                )
            })?;
        Ok(x.sqrt())
    }

    /// The crossing function of this loop, or `None` when `B1 = 0` (no gain dependence).
    fn crossing_function(&self) -> Option<(CrossingFunction, usize)> {
        if self.b1.is_zero() {
            return None;
        }
        let m = self.b1.zero_root_multiplicity();
        let b1r = self.b1.deflate_zero_roots(m);
        // (-j)^m
        let rot = match m % 4 {
            0 => Complex64::new(1.0, 0.0),
            1 => Complex64::new(0.0, -1.0),
            2 => Complex64::new(-1.0, 0.0),
            _ => Complex64::new(0.0, 1.0),
        };
        let cb = CPoly::on_axis(&b1r).conj().scale(rot);
        let u = CPoly::on_axis(&self.a).mul(&cb);
        let v = CPoly::on_axis(&self.b0).mul(&cb);
        Some((
            CrossingFunction {
                du: u.derivative(),
                dv: v.derivative(),
                u,
                v,
                tau: self.tau,
            },
            m,
        ))
    }

    /// Every crossing of the imaginary axis with a gain `k_min < k < k_max`, ascending in `k`, and
    /// the frequency bound used (module docs, section 2).
    ///
    /// # Errors
    ///
    /// As [`DelayLoop::gain_sweep`].
    pub fn gain_crossings(&self, k_min: f64, k_max: f64) -> Result<(Vec<GainCrossing>, f64)> {
        check_range(k_min, k_max)?;
        let k_bound = k_min.abs().max(k_max.abs());
        let w_max = self.frequency_bound(k_bound)?;
        // A crossing within rounding of an end of the range is at that end, not inside.
        let floor = gain_floor(k_min, k_max);
        let inside = |k: f64| k > k_min + floor && k < k_max - floor;
        if self.tau * w_max > MAX_PERIODS * std::f64::consts::TAU {
            return Err(Error::invalid(
                "gain-max",
                k_max,
                format!(
                    "the crossings up to this gain reach w = {w_max:e} rad/s, more than {MAX_PERIODS:e} periods of the delay {}: use a smaller gain bound",
                    self.tau
                ),
            ));
        }
        let mut out = Vec::new();
        let p0 = self.a.coeff(0) + self.b0.coeff(0);
        let Some((f, m)) = self.crossing_function() else {
            return Ok((out, w_max));
        };
        if m > 0 && p0 == 0.0 {
            return Err(Error::Numerical {
                what: "delay gain crossings",
                detail: "a root at s = 0 for every gain: the stability count is undefined".into(),
            });
        }
        // The real root through the origin.
        if m == 0 {
            let k = -p0 / self.b1.coeff(0);
            if inside(k) {
                out.push(self.classify(k, 0.0));
            }
        }
        for w in isolate_roots(&f, w_max)? {
            let s = Complex64::new(0.0, w);
            let e = (-s * self.tau).exp();
            let (a, b0, b1) = (self.a.eval_c(s), self.b0.eval_c(s), self.b1.eval_c(s));
            let kc = -(a / e + b0) / b1;
            let k = kc.re;
            if !(k.is_finite() && inside(k)) {
                continue;
            }
            // A root of F at a zero of B1'(jw) is no crossing: P(jw; k) must vanish, against
            // the size of its terms for the gains of the range (with the size at k alone, a
            // crossing at k = 0 through a root of A on the axis was once dropped).
            let residual = (a + (b0 + b1 * k) * e).norm();
            if residual > 1e-8 * (a.norm() + b0.norm() + b1.norm() * k_bound) {
                continue;
            }
            out.push(self.classify(k, w));
        }
        out.sort_by(|x, y| {
            x.crossing
                .a1
                .total_cmp(&y.crossing.a1)
                .then(x.crossing.w.total_cmp(&y.crossing.w))
        });
        Ok((out, w_max))
    }

    /// The direction of the crossing at `(k, w)`: `ds/dk = -B1 e^{-s tau}/(dP/ds)`.
    fn classify(&self, k: f64, w: f64) -> GainCrossing {
        let s = Complex64::new(0.0, w);
        let (_, dp) = self.eval_with_derivative(k, s);
        let ds = -self.b1.eval_c(s) * (-s * self.tau).exp() / dp;
        let direction = Direction::from_rate(ds);
        let size = if w > 0.0 { 2 } else { 1 };
        GainCrossing {
            crossing: Crossing { a1: k, w },
            direction,
            count_change: match direction {
                Direction::Entering => size,
                Direction::Leaving => -size,
                Direction::Tangent => 0,
            },
        }
    }

    /// The stability of the loop over the gains `[k_min, k_max]` at its delay: every crossing
    /// ([`DelayLoop::gain_crossings`]), the right-half-plane count of every interval between them
    /// ([`DelayLoop::rhp_roots`] at its midpoint), and the stable intervals.
    ///
    /// The counts are checked against the crossings: from one interval to the next the count must
    /// change by the sum of the crossings' [`GainCrossing::count_change`].
    ///
    /// ```
    /// use dfstab::delay::DelayLoop;
    /// use dfstab::poly::Poly;
    /// // s + 1 + k e^{-s}: stable for -1 < k < k*, k* = sqrt(1 + w*^2), w* + atan(w*) = pi.
    /// let q = DelayLoop::new(Poly::new(vec![1.0, 1.0]), Poly::default(), Poly::constant(1.0), 1.0).unwrap();
    /// let sweep = q.gain_sweep(-5.0, 5.0).unwrap();
    /// assert_eq!(sweep.stable.len(), 1);
    /// assert!((sweep.stable[0].lo + 1.0).abs() < 1e-12);
    /// assert!((sweep.stable[0].hi.unwrap() - 2.2618).abs() < 1e-4);
    /// ```
    ///
    /// # Errors
    ///
    /// `k_min`, `k_max` not finite with `k_min < k_max` (`gain-min`, `gain-max`); a frequency bound
    /// beyond the scan's limits (`gain-max`); a part that is not strictly proper (`num`); a root of
    /// the crossing function the scan cannot isolate (a near-multiple root) or more than
    /// [`MAX_SCAN_PIECES`] pieces ([`Error::NoConvergence`]); the errors of
    /// [`DelayLoop::rhp_roots`]; counts that disagree with the crossings ([`Error::Numerical`]).
    pub fn gain_sweep(&self, k_min: f64, k_max: f64) -> Result<GainSweep> {
        let (crossings, w_max) = self.gain_crossings(k_min, k_max)?;
        // Group crossings at the same gain (several roots on the axis at once), to 1e-10
        // relative and 1e-13 of the range (a gain computed as 1e-18 for an exact 0).
        let floor = gain_floor(k_min, k_max);
        let mut groups: Vec<(f64, i32)> = Vec::new();
        for c in &crossings {
            let k = c.crossing.a1;
            match groups.last_mut() {
                Some((g, change)) if (k - *g).abs() <= 1e-10 * k.abs().max(g.abs()) + floor => {
                    *change += c.count_change;
                }
                _ => groups.push((k, c.count_change)),
            }
        }
        let mut edges = vec![k_min];
        edges.extend(groups.iter().map(|g| g.0));
        edges.push(k_max);
        let mut segments = Vec::with_capacity(edges.len() - 1);
        for win in edges.windows(2) {
            let (lo, hi) = (win[0], win[1]);
            let rhp_roots = self.rhp_roots(0.5 * (lo + hi))?;
            segments.push(GainSegment { lo, hi, rhp_roots });
        }
        for (i, (k, change)) in groups.iter().enumerate() {
            let (before, after) = (
                segments[i].rhp_roots as i64,
                segments[i + 1].rhp_roots as i64,
            );
            if after - before != *change as i64 {
                return Err(Error::Numerical {
                    what: "delay gain sweep",
                    detail: format!(
                        "the count goes from {before} to {after} at the gain {k}, but the crossings there change it by {change}"
                    ),
                });
            }
        }
        let stable = segments
            .iter()
            .filter(|s| s.rhp_roots == 0)
            .map(|s| Interval {
                lo: s.lo,
                hi: Some(s.hi),
            })
            .collect();
        Ok(GainSweep {
            tau: self.tau,
            k_min,
            k_max,
            w_max,
            crossings,
            segments,
            stable,
        })
    }
}

/// Gains closer than this are one gain for the sweep: `1e-13` of the range's largest `|k|` (a
/// crossing at `k = 0` through a root of `A` on the axis is computed as `6e-17` or `-0`, and a
/// probe between it and `0` would have a root within rounding of the axis).
fn gain_floor(k_min: f64, k_max: f64) -> f64 {
    1e-13 * k_min.abs().max(k_max.abs())
}

fn check_range(k_min: f64, k_max: f64) -> Result<()> {
    crate::error::require_finite("gain-min", k_min)?;
    crate::error::require_finite("gain-max", k_max)?;
    if k_max <= k_min {
        return Err(Error::invalid(
            "gain-max",
            k_max,
            format!("must be > gain-min = {k_min}"),
        ));
    }
    Ok(())
}

/// The roots of `F` in `(0, w_max]` by the certified scan (module docs, section 2), ascending.
fn isolate_roots(f: &CrossingFunction, w_max: f64) -> Result<Vec<f64>> {
    let mut roots = Vec::new();
    if w_max <= 0.0 {
        return Ok(roots);
    }
    let pieces0 = ((2.0 * w_max * f.tau).ceil() as usize).max(16);
    let mut stack: Vec<(f64, f64)> = (0..pieces0)
        .rev()
        .map(|i| {
            let a = w_max * i as f64 / pieces0 as f64;
            let b = if i + 1 == pieces0 {
                w_max
            } else {
                w_max * (i + 1) as f64 / pieces0 as f64
            };
            (a, b)
        })
        .collect();
    let min_width = |b: f64| 1e-13 * b.max(1e-9 * w_max);
    let mut examined = 0usize;
    while let Some((a, b)) = stack.pop() {
        examined += 1;
        if examined > MAX_SCAN_PIECES {
            return Err(Error::NoConvergence {
                solver: "delay crossing scan",
                detail: format!("{MAX_SCAN_PIECES} pieces examined below w = {w_max}"),
            });
        }
        let (fa, dfa, na, nda) = f.value_and_slope(a);
        let (fb, dfb, nb, ndb) = f.value_and_slope(b);
        let (m1, m2) = f.bounds(0.5 * (a + b), 0.5 * (b - a));
        let h = b - a;
        let same = |x: f64, y: f64| (x > 0.0 && y > 0.0) || (x < 0.0 && y < 0.0);
        // No root: one sign, and too far from zero to reach it with slope M1.
        if same(fa, fb) && fa.abs() + fb.abs() - na - nb > m1 * h {
            continue;
        }
        // Monotone: F' of one sign, too far from zero to reach it with slope M2.
        if same(dfa, dfb) && dfa.abs() + dfb.abs() - nda - ndb > m2 * h {
            if fb == 0.0 {
                roots.push(b);
            } else if (fa < 0.0 && fb > 0.0) || (fa > 0.0 && fb < 0.0) {
                roots.push(crate::roots::brent(|w| f.value(w), a, b, fa, fb, 0.0)?);
            }
            continue;
        }
        if h < min_width(b) {
            return Err(Error::NoConvergence {
                solver: "delay crossing scan",
                detail: format!(
                    "the crossing function has a (near-)multiple root near w = {b}: a root that only touches the imaginary axis cannot be certified"
                ),
            });
        }
        let m = 0.5 * (a + b);
        stack.push((m, b));
        stack.push((a, m));
    }
    roots.sort_by(f64::total_cmp);
    Ok(roots)
}
