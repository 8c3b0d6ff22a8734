//! Rational transfer functions `num(s)/den(s)` with real coefficients.
//!
//! Besides arithmetic and evaluation at `s = jw`, a [`Tf`] can cancel common factors of numerator
//! and denominator ([`Tf::cancel`]) and give a phase that is continuous in `w`
//! ([`Tf::phase_unwrapped`]): the phase is summed factor by factor from the roots, so it never jumps
//! by 360 degrees the way a principal-value `atan2` does.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::poly::Poly;

/// A rational function `num(s)/den(s)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tf {
    /// Numerator.
    pub num: Poly,
    /// Denominator (never the zero polynomial).
    pub den: Poly,
}

impl Tf {
    /// Builds `num/den`; the denominator must not be zero.
    pub fn new(num: Poly, den: Poly) -> Result<Self> {
        if den.is_zero() {
            return Err(Error::Numerical {
                what: "transfer function",
                detail: "denominator is the zero polynomial".into(),
            });
        }
        Ok(Tf { num, den })
    }

    /// Value at a complex point.
    pub fn eval_c(&self, s: Complex64) -> Complex64 {
        self.num.eval_c(s) / self.den.eval_c(s)
    }

    /// Value at `s = j w`.
    pub fn eval_jw(&self, w: f64) -> Complex64 {
        self.num.eval_jw(w) / self.den.eval_jw(w)
    }

    /// Product of two transfer functions (no cancellation).
    pub fn mul(&self, o: &Tf) -> Tf {
        Tf {
            num: &self.num * &o.num,
            den: &self.den * &o.den,
        }
    }

    /// Zeros (roots of the numerator).
    pub fn zeros(&self) -> Vec<Complex64> {
        self.num.roots()
    }

    /// Poles (roots of the denominator).
    pub fn poles(&self) -> Vec<Complex64> {
        self.den.roots()
    }

    /// Cancels common factors of numerator and denominator.
    ///
    /// Exact common zero roots (`s^k` factors) are always cancelled exactly. Other root pairs are
    /// cancelled when they agree within `rel_tol * max(1, |r|)`; the cancelled factor is divided out
    /// of both polynomials by polynomial division (real root: `s - r`, complex pair: the real
    /// quadratic). Returns the reduced function and the number of roots cancelled.
    pub fn cancel(&self, rel_tol: f64) -> (Tf, usize) {
        let k = self
            .num
            .zero_root_multiplicity()
            .min(self.den.zero_root_multiplicity());
        let mut num = self.num.deflate_zero_roots(k);
        let mut den = self.den.deflate_zero_roots(k);
        let mut cancelled = k;
        if rel_tol > 0.0 {
            loop {
                let zs = num.roots();
                let ps = den.roots();
                let pair = zs.iter().find_map(|z| {
                    ps.iter()
                        .find(|p| (*z - **p).norm() <= rel_tol * z.norm().max(1.0))
                        .map(|p| (*z + *p) * 0.5)
                });
                let Some(r) = pair else { break };
                let factor = if r.im.abs() <= rel_tol * r.norm().max(1.0) {
                    Poly::linear_factor(r.re)
                } else {
                    Poly::new(vec![r.norm_sqr(), -2.0 * r.re, 1.0])
                };
                let (Some((qn, _)), Some((qd, _))) = (num.div_rem(&factor), den.div_rem(&factor))
                else {
                    break;
                };
                cancelled += factor.degree().unwrap_or(0);
                num = qn;
                den = qd;
            }
        }
        (Tf { num, den }, cancelled)
    }

    /// Magnitude `|G(jw)|`.
    pub fn mag(&self, w: f64) -> f64 {
        self.eval_jw(w).norm()
    }

    /// Phase of `G(jw)` in radians, continuous in `w > 0`.
    ///
    /// Computed as `arg(k) + sum arg(jw - z_i) - sum arg(jw - p_i)` from the zeros `z_i`, poles `p_i`
    /// and the ratio `k` of the leading coefficients. Each term is continuous for `w > 0` unless a root
    /// lies on the positive imaginary axis, so the sum needs no unwrapping. Roots are computed once per
    /// call; use [`Tf::factored`] to evaluate many frequencies.
    pub fn phase_unwrapped(&self, w: f64) -> f64 {
        self.factored().phase(w)
    }

    /// Zero-pole-gain form of this function, for fast repeated evaluation of the continuous phase.
    pub fn factored(&self) -> Factored {
        Factored {
            gain: self.num.leading() / self.den.leading(),
            zeros: self.zeros(),
            poles: self.poles(),
        }
    }
}

/// Zero-pole-gain form `k prod (s - z_i) / prod (s - p_i)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Factored {
    /// Ratio of leading coefficients.
    pub gain: f64,
    /// Zeros.
    pub zeros: Vec<Complex64>,
    /// Poles.
    pub poles: Vec<Complex64>,
}

impl Factored {
    /// Continuous phase at `s = jw` in radians (see [`Tf::phase_unwrapped`]).
    ///
    /// A factor `jw - r` with `r` real and negative starts at phase 0; with `r` real and positive it
    /// starts at `pi` (i.e. `arg(-r)`), and a root at the origin contributes `pi/2`. The branch of each
    /// factor is `atan2`, continuous for `w > 0`.
    pub fn phase(&self, w: f64) -> f64 {
        let jw = Complex64::new(0.0, w);
        let mut ph = if self.gain < 0.0 {
            std::f64::consts::PI
        } else {
            0.0
        };
        for z in &self.zeros {
            ph += (jw - z).arg();
        }
        for p in &self.poles {
            ph -= (jw - p).arg();
        }
        ph
    }

    /// Value at `s = jw` from the factors.
    pub fn eval_jw(&self, w: f64) -> Complex64 {
        let jw = Complex64::new(0.0, w);
        let mut v = Complex64::new(self.gain, 0.0);
        for z in &self.zeros {
            v *= jw - z;
        }
        for p in &self.poles {
            v /= jw - p;
        }
        v
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact values are intended in these tests
mod tests {
    use super::*;

    #[test]
    fn cancel_common_real_root() {
        // (s+1)(s+2) / ((s+1)(s+3)) -> (s+2)/(s+3)
        let n = &Poly::new(vec![1.0, 1.0]) * &Poly::new(vec![2.0, 1.0]);
        let d = &Poly::new(vec![1.0, 1.0]) * &Poly::new(vec![3.0, 1.0]);
        let (t, k) = Tf::new(n, d).unwrap().cancel(1e-9);
        assert_eq!(k, 1);
        assert!((t.num.coeff(0) - 2.0).abs() < 1e-12 && (t.den.coeff(0) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn phase_is_continuous_through_minus_180() {
        // 1/(s+1)^3 passes -180 deg at w = sqrt(3); a principal-value phase would jump there.
        let d = Poly::from_roots(&[Complex64::new(-1.0, 0.0); 3]);
        let t = Tf::new(Poly::constant(1.0), d).unwrap().factored();
        let mut prev = t.phase(0.01);
        for i in 1..1000 {
            let w = 0.01 * 1.01f64.powi(i);
            let ph = t.phase(w);
            assert!((ph - prev).abs() < 0.1);
            let v = t.eval_jw(w);
            let diff = (ph - v.arg()).rem_euclid(2.0 * std::f64::consts::PI);
            assert!(diff.min(2.0 * std::f64::consts::PI - diff) < 1e-9);
            prev = ph;
        }
        assert!((t.phase(1e6) + 1.5 * std::f64::consts::PI).abs() < 1e-5);
    }
}
