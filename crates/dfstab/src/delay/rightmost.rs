//! The rightmost roots of the quasi-polynomial, for a root locus: every root with
//! `Re s >= sigma_min`, counted by the argument principle on a box that provably holds them all and
//! found by Newton's method from a grid of starts in that box (module docs of [`super`],
//! section 5).

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::count::{QuasiParts, MAX_ARG_STEPS};
use super::DelayLoop;
use crate::error::{require_finite, Error, Result};
use crate::poly::Poly;

/// Most roots [`DelayLoop::rightmost_roots`] looks for (a `sigma_min` far to the left reaches
/// ever more of the root chains of a delayed loop); more is refused.
pub const MAX_BOX_ROOTS: usize = 2_000;

/// Newton iterations from one start.
const NEWTON_ITERATIONS: usize = 60;

/// A root of the quasi-polynomial.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct QuasiRoot {
    /// The root.
    pub s: Complex64,
    /// Its accuracy: the size of the last Newton step, `|P(s)/P'(s)|`.
    pub error: f64,
}

/// Every root with `Re s >= sigma_min` ([`DelayLoop::rightmost_roots`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RightmostRoots {
    /// The gain.
    pub k: f64,
    /// The left edge of the box actually used (at most the `sigma_min` asked for: it is moved left
    /// when a root lies on it).
    pub sigma_min: f64,
    /// The box's right edge and half-height: every root with `Re s >= sigma_min` has
    /// `|s| < rho`.
    pub rho: f64,
    /// The roots in the box counted by the argument principle (with multiplicity).
    pub count: usize,
    /// The roots, rightmost first (conjugate pairs both listed, the one with `Im s > 0` first).
    pub roots: Vec<QuasiRoot>,
}

impl DelayLoop {
    /// A radius `rho` with `|s| < rho` for every root with `Re s >= sigma`: the positive root of
    /// `|a_n| r^n - sum_{i<n} |a_i| r^i - e^{tau max(0, -sigma)} sum |b_i| r^i`, times 1.05.
    fn root_radius(&self, b: &Poly, sigma: f64) -> Result<f64> {
        let n = self.a.degree().unwrap_or(0);
        let grow = (self.tau * (-sigma).max(0.0)).exp();
        let c: Vec<f64> = (0..=n)
            .map(|i| {
                if i == n {
                    self.a.leading().abs()
                } else {
                    -(self.a.coeff(i).abs() + grow * b.coeff(i).abs())
                }
            })
            .collect();
        let r = super::cpoly::positive_beyond(&Poly::new(c))
            .filter(|r| r.is_finite() && grow.is_finite())
            .ok_or_else(|| {
                Error::invalid(
                    "sigma-min",
                    sigma,
                    "the bound on the roots right of it overflows: use a larger sigma-min",
                )
            })?;
        Ok(1.05 * r + 1e-3 * self.scale)
    }

    /// Every root of `P(s; k)` with `Re s >= sigma_min`, rightmost first (module docs, section 5).
    ///
    /// ```
    /// use dfstab::delay::DelayLoop;
    /// use dfstab::poly::Poly;
    /// // s + 1 - e^{-s}/2: the rightmost root is real, s = W(e/2) - 1 (Lambert W).
    /// let q = DelayLoop::new(Poly::new(vec![1.0, 1.0]), Poly::default(), Poly::constant(1.0), 1.0).unwrap();
    /// let r = q.rightmost_roots(-0.5, -3.0).unwrap();
    /// let z = r.roots[0].s.re + 1.0;
    /// assert!((z * z.exp() - std::f64::consts::E / 2.0).abs() < 1e-14 && r.roots[0].s.im == 0.0);
    /// assert_eq!(r.count, r.roots.len());
    /// ```
    ///
    /// # Errors
    ///
    /// A non-finite `k` (`gain`) or `sigma_min` (`sigma-min`), a box with more than
    /// [`MAX_BOX_ROOTS`] roots (`sigma-min`), the errors of the argument-principle walk
    /// ([`Error::NoConvergence`]), and a search that does not find as many roots as the count
    /// ([`Error::NoConvergence`], e.g. for a multiple root).
    pub fn rightmost_roots(&self, k: f64, sigma_min: f64) -> Result<RightmostRoots> {
        require_finite("gain", k)?;
        require_finite("sigma-min", sigma_min)?;
        self.require_strictly_proper()?;
        let b = self.b_at(k);
        let mut search = Search {
            q: self,
            k,
            parts: self.parts_at(k),
            outer: Rect::default(),
            found: Vec::new(),
            walks: 0,
        };
        let mut sigma = sigma_min;
        let mut last_err = None;
        let mut counted = None;
        for attempt in 0..6 {
            let rho = self.root_radius(&b, sigma)?;
            let outer = Rect {
                re0: sigma.max(-rho),
                re1: rho,
                im0: -rho,
                im1: rho,
            };
            match search.count(outer) {
                Ok(n) => {
                    counted = Some((outer, n));
                    break;
                }
                Err(e) => {
                    // A root on the left edge (the others hold none): move it left.
                    last_err = Some(e);
                    sigma -= 1e-3 * (1.0 + sigma.abs()) * 4f64.powi(attempt);
                }
            }
        }
        let Some((outer, count)) = counted else {
            return Err(last_err.unwrap_or(Error::Numerical {
                what: "rightmost roots",
                detail: "no root-free box edge found".into(),
            }));
        };
        if count > MAX_BOX_ROOTS {
            return Err(Error::invalid(
                "sigma-min",
                sigma_min,
                format!(
                    "{count} roots lie right of it, more than {MAX_BOX_ROOTS}: use a larger sigma-min"
                ),
            ));
        }
        search.outer = outer;
        // A grid of starts over the upper half of the box, about 16 per root counted.
        let upper = Rect { im0: 0.0, ..outer };
        let starts = (16 * count + 64).min(MAX_STARTS) as f64;
        let h = (upper.width() * upper.height() / starts).sqrt();
        let nx = ((upper.width() / h).ceil() as usize).max(2);
        let ny = ((upper.height() / h).ceil() as usize).max(2);
        search.grid(upper, nx, ny);
        // Where roots are still missing, split the box and count the parts.
        search.hunt(outer, count, 0)?;
        let mut roots: Vec<QuasiRoot> = Vec::with_capacity(count);
        for &(s, error) in &search.found {
            roots.push(QuasiRoot { s, error });
            if s.im != 0.0 {
                roots.push(QuasiRoot { s: s.conj(), error });
            }
        }
        roots.sort_by(|x, y| y.s.re.total_cmp(&x.s.re).then(y.s.im.total_cmp(&x.s.im)));
        Ok(RightmostRoots {
            k,
            sigma_min: outer.re0,
            rho: outer.re1,
            count,
            roots,
        })
    }

    /// Newton from `z0`, polished while the steps shrink: the root with `Im >= 0` (real roots
    /// snapped to the axis) and its last step `|P/P'|`, if it converges inside `outer`.
    fn newton(&self, k: f64, z0: Complex64, outer: &Rect) -> Option<(Complex64, f64)> {
        let far = 4.0 * (outer.re1 + outer.re0.abs());
        let mut z = z0;
        let mut last = f64::INFINITY;
        let mut settled = 0;
        for _ in 0..NEWTON_ITERATIONS {
            let (p, dp) = self.eval_with_derivative(k, z);
            if dp.norm() == 0.0 || !p.re.is_finite() || !p.im.is_finite() {
                return None;
            }
            let step = p / dp;
            let size = step.norm();
            // Past convergence the steps stop shrinking (rounding): a few more, then stop.
            if size >= last && size <= 1e-10 * (1.0 + z.norm()) {
                settled += 1;
                if settled > 2 {
                    break;
                }
            }
            z -= step;
            last = last.min(size);
            if !(z.re.is_finite() && z.im.is_finite()) || z.norm() > far {
                return None;
            }
            if size == 0.0 {
                break;
            }
        }
        if z.im.abs() <= 1e-10 * (1.0 + z.norm()) {
            z.im = 0.0;
            // Polish on the real axis (real arithmetic keeps it there).
            for _ in 0..4 {
                let (p, dp) = self.eval_with_derivative(k, z);
                if dp.re == 0.0 {
                    break;
                }
                z = Complex64::new(z.re - p.re / dp.re, 0.0);
            }
        }
        let (p, dp) = self.eval_with_derivative(k, z);
        let err = (p / dp).norm();
        if err.is_nan() || err > 1e-10 * (1.0 + z.norm()) {
            return None;
        }
        let z = if z.im < 0.0 { z.conj() } else { z };
        outer.contains(z).then_some((z, err))
    }
}

/// Most Newton starts of the first grid.
const MAX_STARTS: usize = 40_000;

/// Most contour walks of one search.
const MAX_WALKS: usize = 20_000;

/// Deepest splitting of the box.
const MAX_DEPTH: usize = 60;

/// A closed rectangle `[re0, re1] x [im0, im1]` of the `s` plane.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Rect {
    re0: f64,
    re1: f64,
    im0: f64,
    im1: f64,
}

impl Rect {
    fn width(&self) -> f64 {
        self.re1 - self.re0
    }

    fn height(&self) -> f64 {
        self.im1 - self.im0
    }

    fn contains(&self, z: Complex64) -> bool {
        z.re >= self.re0 && z.re <= self.re1 && z.im >= self.im0 && z.im <= self.im1
    }

    /// The two halves across the longer side, split at the fraction `t`.
    fn split(&self, t: f64) -> (Rect, Rect) {
        if self.width() >= self.height() {
            let m = self.re0 + t * self.width();
            (Rect { re1: m, ..*self }, Rect { re0: m, ..*self })
        } else {
            let m = self.im0 + t * self.height();
            (Rect { im1: m, ..*self }, Rect { im0: m, ..*self })
        }
    }
}

/// The roots found so far (the one with `Im >= 0` of each pair, with its accuracy) and the
/// machinery to find more.
struct Search<'a> {
    q: &'a DelayLoop,
    k: f64,
    parts: QuasiParts,
    outer: Rect,
    found: Vec<(Complex64, f64)>,
    walks: usize,
}

impl Search<'_> {
    /// The roots in `r` by the argument principle on its boundary.
    fn count(&mut self, r: Rect) -> Result<usize> {
        let c = [
            Complex64::new(r.re0, r.im0),
            Complex64::new(r.re1, r.im0),
            Complex64::new(r.re1, r.im1),
            Complex64::new(r.re0, r.im1),
        ];
        let mut delta = 0.0;
        for i in 0..4 {
            self.walks += 1;
            if self.walks > MAX_WALKS {
                return Err(Error::NoConvergence {
                    solver: "rightmost roots",
                    detail: format!("{MAX_WALKS} contour walks without finding every root"),
                });
            }
            delta += self.parts.walk(c[i], c[(i + 1) % 4], MAX_ARG_STEPS)?;
        }
        let turns = delta / std::f64::consts::TAU;
        let n = turns.round();
        if (turns - n).abs() > 0.01 || n < 0.0 {
            return Err(Error::Numerical {
                what: "rightmost roots",
                detail: format!("the argument principle on a box gave {turns} roots"),
            });
        }
        Ok(n as usize)
    }

    /// The roots found in `r`, counting conjugates.
    fn inside(&self, r: &Rect) -> usize {
        self.found
            .iter()
            .map(|(z, _)| {
                usize::from(r.contains(*z)) + usize::from(z.im != 0.0 && r.contains(z.conj()))
            })
            .sum()
    }

    /// Newton from every point of an `nx` by `ny` grid over `r` (its mirror image if `r` lies
    /// below the real axis); a root already found is kept in its more accurate copy.
    fn grid(&mut self, r: Rect, nx: usize, ny: usize) {
        let r = if r.im1 <= 0.0 {
            Rect {
                im0: -r.im1,
                im1: -r.im0,
                ..r
            }
        } else {
            r
        };
        for i in 0..=nx {
            for j in 0..=ny {
                let z0 = Complex64::new(
                    r.re0 + r.width() * i as f64 / nx as f64,
                    r.im0.max(0.0) + (r.im1 - r.im0.max(0.0)) * j as f64 / ny as f64,
                );
                let Some((z, err)) = self.q.newton(self.k, z0, &self.outer) else {
                    continue;
                };
                let tol = 1e-7 * (1.0 + z.norm());
                match self.found.iter_mut().find(|(f, _)| (*f - z).norm() <= tol) {
                    Some(f) if err < f.1 => *f = (z, err),
                    Some(_) => {}
                    None => self.found.push((z, err)),
                }
            }
        }
    }

    /// Makes the roots found in `r` as many as `count` (its argument-principle count): a local
    /// grid of starts, then the two halves of `r`, each counted and searched in turn.
    fn hunt(&mut self, r: Rect, count: usize, depth: usize) -> Result<()> {
        let missing = |s: &Self| count as i64 - s.inside(&r) as i64;
        if missing(self) == 0 {
            return Ok(());
        }
        if depth > 0 {
            self.grid(r, 6, 6);
        }
        match missing(self) {
            0 => return Ok(()),
            m if m < 0 => {
                return Err(Error::Numerical {
                    what: "rightmost roots",
                    detail: format!("more roots found than counted in a box ({count})"),
                })
            }
            _ => {}
        }
        if depth >= MAX_DEPTH {
            return Err(Error::NoConvergence {
                solver: "rightmost roots",
                detail: format!(
                    "Newton's method found {} of the {count} roots counted near s = {} (a multiple root?)",
                    self.inside(&r),
                    Complex64::new(0.5 * (r.re0 + r.re1), 0.5 * (r.im0 + r.im1))
                ),
            });
        }
        // Split off the centre (the real axis of the first box), retrying where a root lies on
        // the new edge.
        let mut last = None;
        for t in [0.5123, 0.4877, 0.5371, 0.4629, 0.5617, 0.4383] {
            let (r1, r2) = r.split(t);
            let counted = self
                .count(r1)
                .and_then(|c1| self.count(r2).map(|c2| (c1, c2)));
            match counted {
                Ok((c1, c2)) => {
                    if c1 + c2 != count {
                        return Err(Error::Numerical {
                            what: "rightmost roots",
                            detail: format!("box counts {c1} + {c2} do not add up to {count}"),
                        });
                    }
                    self.hunt(r1, c1, depth + 1)?;
                    return self.hunt(r2, c2, depth + 1);
                }
                Err(e) => last = Some(e),
            }
        }
        Err(last.unwrap_or(Error::Numerical {
            what: "rightmost roots",
            detail: "no root-free split of a box".into(),
        }))
    }
}
