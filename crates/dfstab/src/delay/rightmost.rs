//! The rightmost roots of the quasi-polynomial, for a root locus: every root with
//! `Re s >= sigma_min`, counted by the argument principle on a box that provably holds them all and
//! found by Newton's method from a grid of starts in that box (module docs of [`super`],
//! section 5).

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::count::MAX_ARG_STEPS;
use super::DelayLoop;
use crate::error::{require_finite, Error, Result};
use crate::poly::Poly;

/// Most roots [`DelayLoop::rightmost_roots`] looks for (a `sigma_min` far to the left reaches
/// ever more of the root chains of a delayed loop); more is refused.
pub const MAX_BOX_ROOTS: usize = 2_000;

/// Newton iterations from one start.
const NEWTON_ITERATIONS: usize = 60;

/// Grid refinements (each doubles the density in both directions) before giving up.
const REFINEMENTS: usize = 5;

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
    /// ([`Error::NoConvergence`]), and a grid that does not find as many roots as the count
    /// ([`Error::NoConvergence`], e.g. for a multiple root).
    pub fn rightmost_roots(&self, k: f64, sigma_min: f64) -> Result<RightmostRoots> {
        require_finite("gain", k)?;
        require_finite("sigma-min", sigma_min)?;
        self.require_strictly_proper()?;
        let b = self.b_at(k);
        let parts = self.parts_at(k);
        let mut sigma = sigma_min;
        let mut last_err = None;
        let mut counted = None;
        for attempt in 0..6 {
            let rho = self.root_radius(&b, sigma)?;
            let left = sigma.max(-rho);
            let corners = [
                Complex64::new(left, -rho),
                Complex64::new(rho, -rho),
                Complex64::new(rho, rho),
                Complex64::new(left, rho),
            ];
            let mut delta = 0.0;
            let mut failed = None;
            for i in 0..4 {
                match parts.walk(corners[i], corners[(i + 1) % 4], MAX_ARG_STEPS) {
                    Ok(d) => delta += d,
                    Err(e) => {
                        failed = Some(e);
                        break;
                    }
                }
            }
            match failed {
                None => {
                    counted = Some((left, rho, delta / std::f64::consts::TAU));
                    break;
                }
                Some(e) => {
                    // A root on the left edge (the others hold none): move it left.
                    last_err = Some(e);
                    sigma -= 1e-3 * (1.0 + sigma.abs()) * 4f64.powi(attempt);
                }
            }
        }
        let Some((left, rho, turns)) = counted else {
            return Err(last_err.unwrap_or(Error::Numerical {
                what: "rightmost roots",
                detail: "no root-free box edge found".into(),
            }));
        };
        let count = turns.round();
        if (turns - count).abs() > 0.01 || count < 0.0 {
            return Err(Error::Numerical {
                what: "rightmost roots",
                detail: format!("the argument principle on the box gave {turns} roots"),
            });
        }
        if count > MAX_BOX_ROOTS as f64 {
            return Err(Error::invalid(
                "sigma-min",
                sigma_min,
                format!(
                    "{count} roots lie right of it, more than {MAX_BOX_ROOTS}: use a larger sigma-min"
                ),
            ));
        }
        let count = count as usize;
        let roots = self.newton_roots(k, left, rho, count)?;
        Ok(RightmostRoots {
            k,
            sigma_min: left,
            rho,
            count,
            roots,
        })
    }

    /// Newton's method from grids of starts in `[left, rho] x [0, rho]`, refined until the roots
    /// found (with their conjugates) number `count`.
    fn newton_roots(&self, k: f64, left: f64, rho: f64, count: usize) -> Result<Vec<QuasiRoot>> {
        let mut found: Vec<Complex64> = Vec::new();
        let total = |f: &[Complex64]| {
            f.iter()
                .map(|z| if z.im == 0.0 { 1 } else { 2 })
                .sum::<usize>()
        };
        let width = rho - left;
        // Starting density: about 4 starts per expected root and per 1/tau of height, at least
        // a 12 x 12 grid.
        let mut ny = 12usize.max((2.0 * (count as f64).sqrt()).ceil() as usize);
        if self.tau > 0.0 {
            ny = ny.max((4.0 * rho * self.tau).ceil() as usize);
        }
        for _ in 0..=REFINEMENTS {
            if total(&found) >= count {
                break;
            }
            let nx = ((ny as f64 * width / rho).ceil() as usize).max(8);
            for i in 0..=nx {
                for j in 0..=ny {
                    let z0 = Complex64::new(
                        left + width * i as f64 / nx as f64,
                        rho * j as f64 / ny as f64,
                    );
                    let Some(z) = self.newton(k, z0, left, rho) else {
                        continue;
                    };
                    let tol = 1e-7 * (1.0 + z.norm());
                    if !found.iter().any(|r| (r - z).norm() <= tol) {
                        found.push(z);
                    }
                }
            }
            ny *= 2;
        }
        let n_found = total(&found);
        if n_found != count {
            return Err(Error::NoConvergence {
                solver: "rightmost roots",
                detail: format!(
                    "Newton's method found {n_found} roots right of Re s = {left} where the argument principle counts {count} (a multiple root?)"
                ),
            });
        }
        let mut roots: Vec<QuasiRoot> = Vec::with_capacity(count);
        for z in found {
            let (p, dp) = self.eval_with_derivative(k, z);
            let error = (p / dp).norm();
            roots.push(QuasiRoot { s: z, error });
            if z.im != 0.0 {
                roots.push(QuasiRoot { s: z.conj(), error });
            }
        }
        roots.sort_by(|x, y| y.s.re.total_cmp(&x.s.re).then(y.s.im.total_cmp(&x.s.im)));
        Ok(roots)
    }

    /// Newton from `z0`; the root with `Im >= 0` (real roots snapped to the axis) if it converges
    /// inside the box `[left, rho] x [-rho, rho]`.
    fn newton(&self, k: f64, z0: Complex64, left: f64, rho: f64) -> Option<Complex64> {
        let mut z = z0;
        for _ in 0..NEWTON_ITERATIONS {
            let (p, dp) = self.eval_with_derivative(k, z);
            if dp.norm() == 0.0 || !p.re.is_finite() || !p.im.is_finite() {
                return None;
            }
            let step = p / dp;
            z -= step;
            if !(z.re.is_finite() && z.im.is_finite()) || z.norm() > 4.0 * rho + 4.0 * left.abs() {
                return None;
            }
            if step.norm() <= 4.0 * f64::EPSILON * z.norm().max(1e-300) {
                break;
            }
        }
        let (p, dp) = self.eval_with_derivative(k, z);
        let err = (p / dp).norm();
        if !(err <= 1e-9 * (1.0 + z.norm())) {
            return None;
        }
        if z.im.abs() <= 1e-10 * (1.0 + z.norm()) {
            z.im = 0.0;
            // Polish on the real axis (real arithmetic keeps it there).
            for _ in 0..3 {
                let (p, dp) = self.eval_with_derivative(k, z);
                if dp.re == 0.0 {
                    break;
                }
                z = Complex64::new(z.re - p.re / dp.re, 0.0);
            }
        }
        let z = if z.im < 0.0 { z.conj() } else { z };
        let inside = z.re >= left && z.re <= rho && z.im <= rho;
        inside.then_some(z)
    }
}
