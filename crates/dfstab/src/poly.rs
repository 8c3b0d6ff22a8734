//! Real polynomials in `s`.
//!
//! Coefficients are stored in ascending powers: `c[0] + c[1] s + ... + c[n] s^n`. The leading
//! coefficient is kept non-zero (trailing exact zeros are trimmed), so `degree` is well defined; the
//! zero polynomial has no coefficients.
//!
//! Roots come from the eigenvalues of the companion matrix (nalgebra's real Schur decomposition),
//! polished by a few Newton steps on the original polynomial, with exact zero roots split off first.
//!
//! # Numerical hazards
//!
//! Polynomial roots are ill-conditioned when roots cluster or coefficients span many decades; the
//! plants here are low order (at most degree 5 for the closed loop, 10 for the crossing equation of
//! [`crate::linear`]), where double precision gives roots to about 1e-12 relative. Do not expand
//! high-order products into coefficient form when the factors are known: evaluate the factors.

use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// A real polynomial, coefficients in ascending powers of `s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Poly {
    c: Vec<f64>,
}

impl Poly {
    /// Builds a polynomial from ascending coefficients (trailing zeros are trimmed).
    ///
    /// ```
    /// use dfstab::poly::Poly;
    /// let p = Poly::new(vec![1.0, 2.0, 0.0]); // 1 + 2 s
    /// assert_eq!(p.degree(), Some(1));
    /// assert_eq!(p.eval(3.0), 7.0);
    /// ```
    pub fn new(mut c: Vec<f64>) -> Self {
        while c.last() == Some(&0.0) {
            c.pop();
        }
        Poly { c }
    }

    /// The constant polynomial `k`.
    pub fn constant(k: f64) -> Self {
        Poly::new(vec![k])
    }

    /// The monomial `k s^n`.
    pub(crate) fn monomial(k: f64, n: usize) -> Self {
        let mut c = vec![0.0; n + 1];
        c[n] = k;
        Poly::new(c)
    }

    /// The polynomial `s - r` for a real root `r`.
    pub(crate) fn linear_factor(r: f64) -> Self {
        Poly::new(vec![-r, 1.0])
    }

    /// The monic polynomial with the given roots; complex roots must come in conjugate pairs
    /// (the imaginary parts of the product are discarded).
    pub fn from_roots(roots: &[Complex64]) -> Self {
        let mut c = vec![Complex64::new(1.0, 0.0)];
        for r in roots {
            let mut next = vec![Complex64::new(0.0, 0.0); c.len() + 1];
            for (i, ci) in c.iter().enumerate() {
                next[i + 1] += ci;
                next[i] -= ci * r;
            }
            c = next;
        }
        Poly::new(c.into_iter().map(|z| z.re).collect())
    }

    /// Ascending coefficients.
    pub fn coeffs(&self) -> &[f64] {
        &self.c
    }

    /// Coefficient of `s^i` (zero beyond the degree).
    pub fn coeff(&self, i: usize) -> f64 {
        self.c.get(i).copied().unwrap_or(0.0)
    }

    /// Degree, or `None` for the zero polynomial.
    pub fn degree(&self) -> Option<usize> {
        self.c.len().checked_sub(1)
    }

    /// True for the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.c.is_empty()
    }

    /// Leading coefficient (zero for the zero polynomial).
    pub fn leading(&self) -> f64 {
        self.c.last().copied().unwrap_or(0.0)
    }

    /// Value at a real point (Horner).
    pub fn eval(&self, x: f64) -> f64 {
        self.c.iter().rev().fold(0.0, |acc, &k| acc * x + k)
    }

    /// Value at a complex point (Horner in complex arithmetic).
    pub fn eval_c(&self, z: Complex64) -> Complex64 {
        self.c
            .iter()
            .rev()
            .fold(Complex64::new(0.0, 0.0), |acc, &k| acc * z + k)
    }

    /// Value at `s = j w`, split into even (real) and odd (imaginary) parts without complex
    /// multiplication: `p(jw) = sum c_k (jw)^k`.
    pub fn eval_jw(&self, w: f64) -> Complex64 {
        let mut re = 0.0;
        let mut im = 0.0;
        let mut wk = 1.0;
        for (k, &ck) in self.c.iter().enumerate() {
            match k % 4 {
                0 => re += ck * wk,
                1 => im += ck * wk,
                2 => re -= ck * wk,
                _ => im -= ck * wk,
            }
            wk *= w;
        }
        Complex64::new(re, im)
    }

    /// Derivative `dp/ds`.
    pub fn derivative(&self) -> Poly {
        Poly::new(
            self.c
                .iter()
                .enumerate()
                .skip(1)
                .map(|(i, &k)| i as f64 * k)
                .collect(),
        )
    }

    /// `k p(s)`.
    pub fn scale(&self, k: f64) -> Poly {
        Poly::new(self.c.iter().map(|x| x * k).collect())
    }

    /// Polynomial division `self = q * d + r`; returns `(q, r)`, or `None` if `d` is zero.
    pub(crate) fn div_rem(&self, d: &Poly) -> Option<(Poly, Poly)> {
        let dd = d.degree()?;
        let mut r = self.c.clone();
        let Some(nd) = self.degree() else {
            return Some((Poly::default(), Poly::default()));
        };
        if nd < dd {
            return Some((Poly::default(), self.clone()));
        }
        let mut q = vec![0.0; nd - dd + 1];
        let lead = d.leading();
        for i in (0..=nd - dd).rev() {
            let f = r[i + dd] / lead;
            q[i] = f;
            for (j, &dj) in d.c.iter().enumerate() {
                r[i + j] -= f * dj;
            }
            r[i + dd] = 0.0;
        }
        r.truncate(dd);
        Some((Poly::new(q), Poly::new(r)))
    }

    /// Number of exact zero roots (trailing zero coefficients in ascending order).
    pub(crate) fn zero_root_multiplicity(&self) -> usize {
        self.c.iter().take_while(|&&k| k == 0.0).count()
    }

    /// Divides out `s^k`; `k` must not exceed [`Poly::zero_root_multiplicity`] (extra is ignored).
    pub(crate) fn deflate_zero_roots(&self, k: usize) -> Poly {
        let k = k.min(self.zero_root_multiplicity());
        Poly::new(self.c[k..].to_vec())
    }

    /// All complex roots (with multiplicity), sorted by real part then imaginary part.
    ///
    /// Exact zero roots are split off; the rest are the eigenvalues of the companion matrix of the
    /// monic polynomial, each polished by up to three Newton steps on `p` (a step is kept only if it
    /// reduces `|p|`). The zero polynomial and constants have no roots.
    ///
    /// ```
    /// use dfstab::poly::Poly;
    /// let p = Poly::new(vec![2.0, -3.0, 1.0]); // (s - 1)(s - 2)
    /// let r = p.roots();
    /// assert!((r[0].re - 1.0).abs() < 1e-12 && (r[1].re - 2.0).abs() < 1e-12);
    /// ```
    pub fn roots(&self) -> Vec<Complex64> {
        let Some(n) = self.degree() else {
            return Vec::new();
        };
        let z = self.zero_root_multiplicity();
        let mut roots = vec![Complex64::new(0.0, 0.0); z];
        let p = self.deflate_zero_roots(z);
        let m = n - z;
        if m == 1 {
            roots.push(Complex64::new(-p.c[0] / p.c[1], 0.0));
        } else if m >= 2 {
            // Scale the variable, s = r x, so that the monic polynomial in x has |constant| = 1:
            // this balances the companion matrix when coefficients span many decades.
            let lead = p.leading();
            let r = (p.c[0] / lead).abs().powf(1.0 / m as f64);
            let r = if r.is_finite() && r > 0.0 { r } else { 1.0 };
            let q: Vec<f64> =
                p.c.iter()
                    .enumerate()
                    .map(|(i, &k)| k / lead * r.powi(i as i32 - m as i32))
                    .collect();
            let found = companion_roots(&q).unwrap_or_else(|| aberth_roots(&q));
            let dp = p.derivative();
            for x in found {
                let mut root = x * r;
                for _ in 0..3 {
                    let f = p.eval_c(root);
                    let d = dp.eval_c(root);
                    if d.norm() == 0.0 {
                        break;
                    }
                    let cand = root - f / d;
                    if p.eval_c(cand).norm() < f.norm() {
                        root = cand;
                    } else {
                        break;
                    }
                }
                roots.push(root);
            }
            // Real polynomials have conjugate-symmetric roots; snap tiny imaginary parts.
            for r in roots.iter_mut() {
                if r.im.abs() <= 1e-14 * r.norm().max(1e-300) {
                    r.im = 0.0;
                }
            }
        }
        roots.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        roots
    }

    /// The real roots in `[lo, hi]` (roots whose imaginary part is below `1e-9 (1 + |r|)`), sorted.
    pub fn real_roots_in(&self, lo: f64, hi: f64) -> Vec<f64> {
        let mut out: Vec<f64> = self
            .roots()
            .into_iter()
            .filter(|r| r.im.abs() <= 1e-9 * (1.0 + r.re.abs()))
            .map(|r| r.re)
            .filter(|&x| x >= lo && x <= hi)
            .collect();
        out.sort_by(f64::total_cmp);
        out
    }
}

/// Eigenvalues of the companion matrix of the monic polynomial with ascending coefficients `q`
/// (`q[m] = 1`); `None` if the real Schur iteration does not converge.
fn companion_roots(q: &[f64]) -> Option<Vec<Complex64>> {
    let m = q.len() - 1;
    let mut comp = DMatrix::<f64>::zeros(m, m);
    for i in 1..m {
        comp[(i, i - 1)] = 1.0;
    }
    for i in 0..m {
        comp[(i, m - 1)] = -q[i];
    }
    let schur = nalgebra::Schur::try_new(comp, f64::EPSILON, 200 * m)?;
    let eig = schur.complex_eigenvalues();
    let v: Vec<Complex64> = eig.iter().copied().collect();
    v.iter()
        .all(|z| z.re.is_finite() && z.im.is_finite())
        .then_some(v)
}

/// Roots of the monic polynomial with ascending coefficients `q` by the Aberth-Ehrlich
/// simultaneous iteration (the fallback when the Schur iteration fails); starts on a circle
/// of radius given by the Cauchy bound's geometric-mean estimate.
fn aberth_roots(q: &[f64]) -> Vec<Complex64> {
    let m = q.len() - 1;
    let p = Poly::new(q.to_vec());
    let dp = p.derivative();
    let radius = q[..m]
        .iter()
        .map(|c| c.abs())
        .fold(0.0f64, f64::max)
        .clamp(1e-3, 1e3);
    let mut z: Vec<Complex64> = (0..m)
        .map(|k| {
            let ang = 2.0 * std::f64::consts::PI * (k as f64 + 0.25) / m as f64 + 0.4;
            Complex64::from_polar(radius, ang)
        })
        .collect();
    for _ in 0..500 {
        let mut moved = 0.0f64;
        for k in 0..m {
            let f = p.eval_c(z[k]);
            let d = dp.eval_c(z[k]);
            if f.norm() == 0.0 {
                continue;
            }
            let ratio = f / d;
            let sum: Complex64 = (0..m)
                .filter(|&j| j != k)
                .map(|j| 1.0 / (z[k] - z[j]))
                .sum();
            let w = ratio / (1.0 - ratio * sum);
            if w.re.is_finite() && w.im.is_finite() {
                z[k] -= w;
                moved = moved.max(w.norm() / z[k].norm().max(1e-300));
            }
        }
        if moved < 1e-15 {
            break;
        }
    }
    z
}

impl std::ops::Add for &Poly {
    type Output = Poly;
    fn add(self, o: &Poly) -> Poly {
        let n = self.c.len().max(o.c.len());
        Poly::new((0..n).map(|i| self.coeff(i) + o.coeff(i)).collect())
    }
}

impl std::ops::Sub for &Poly {
    type Output = Poly;
    fn sub(self, o: &Poly) -> Poly {
        let n = self.c.len().max(o.c.len());
        Poly::new((0..n).map(|i| self.coeff(i) - o.coeff(i)).collect())
    }
}

impl std::ops::Mul for &Poly {
    type Output = Poly;
    fn mul(self, o: &Poly) -> Poly {
        if self.is_zero() || o.is_zero() {
            return Poly::default();
        }
        let mut c = vec![0.0; self.c.len() + o.c.len() - 1];
        for (i, a) in self.c.iter().enumerate() {
            for (j, b) in o.c.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        Poly::new(c)
    }
}

impl std::fmt::Display for Poly {
    /// Descending powers, e.g. `0.0729 s^2 + 0.00106974 s`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.is_zero() {
            return write!(f, "0");
        }
        let mut first = true;
        for (i, &k) in self.c.iter().enumerate().rev() {
            if k == 0.0 {
                continue;
            }
            let sign = if k < 0.0 { "-" } else { "+" };
            if first {
                if k < 0.0 {
                    write!(f, "-")?;
                }
            } else {
                write!(f, " {sign} ")?;
            }
            first = false;
            let a = k.abs();
            match i {
                0 => write!(f, "{a}")?,
                1 => write!(f, "{a} s")?,
                _ => write!(f, "{a} s^{i}")?,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact values are intended in these tests
mod tests {
    use super::*;

    #[test]
    fn division_recovers_factors() {
        let a = Poly::new(vec![1.0, 2.0, 3.0]);
        let b = Poly::new(vec![-1.0, 1.0]);
        let p = &a * &b;
        let (q, r) = p.div_rem(&b).unwrap();
        assert!(r.coeffs().iter().all(|x| x.abs() < 1e-14));
        for i in 0..3 {
            assert!((q.coeff(i) - a.coeff(i)).abs() < 1e-14);
        }
    }

    #[test]
    fn eval_jw_matches_complex_horner() {
        let p = Poly::new(vec![0.3, -1.0, 2.0, 0.5, -0.25, 1.5]);
        for w in [0.0, 0.1, 1.0, 3.7] {
            let a = p.eval_jw(w);
            let b = p.eval_c(Complex64::new(0.0, w));
            assert!((a - b).norm() <= 1e-12 * (1.0 + b.norm()));
        }
    }

    #[test]
    fn aberth_fallback_finds_the_roots() {
        // The fallback used when the Schur iteration fails: check it on its own, including a
        // spectrum symmetric about the origin (the case that stalls unshifted QR).
        let cases: Vec<Vec<Complex64>> = vec![
            vec![
                Complex64::new(1.0, 0.0),
                Complex64::new(-1.0, 0.0),
                Complex64::new(2.0, 0.0),
                Complex64::new(-2.0, 0.0),
            ],
            vec![
                Complex64::new(-0.5, 1.5),
                Complex64::new(-0.5, -1.5),
                Complex64::new(0.3, 0.0),
            ],
            vec![
                Complex64::new(3.0, 0.0),
                Complex64::new(-0.2, 0.0),
                Complex64::new(0.0, 1.0),
                Complex64::new(0.0, -1.0),
                Complex64::new(-4.0, 0.0),
            ],
        ];
        for roots in cases {
            let p = Poly::from_roots(&roots);
            let q: Vec<f64> = p.coeffs().to_vec();
            let found = aberth_roots(&q);
            for r in &roots {
                let best = found
                    .iter()
                    .map(|z| (z - r).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(best < 1e-10, "root {r} missed: {found:?}");
            }
        }
    }

    #[test]
    fn display_descending() {
        let p = Poly::new(vec![0.0, 1.06974e-3, 0.0729]);
        assert_eq!(p.to_string(), "0.0729 s^2 + 0.00106974 s");
    }
}
