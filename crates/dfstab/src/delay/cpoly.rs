//! Complex polynomials of one variable, with rigorous bounds on a disk from a Taylor expansion.
//!
//! The certified scans of [`super`] need, on a short piece of a line, an upper bound of `|p|`,
//! `|p'|` and `|p''|` for the polynomials that make up the quasi-polynomial. The bound used here
//! expands `p` about the centre `c` of the piece, `p(c + h) = sum_i t_i h^i` (exact Taylor
//! coefficients by repeated synthetic division), so for `|h| <= r`
//!
//! ```text
//! |p^(d)(c + h)| <= sum_{i >= d} i!/(i - d)! |t_i| r^(i - d),
//! ```
//!
//! which is tight for short pieces (the leading term is the value at the centre) and never
//! underestimates. [`crate::poly::Poly`] holds real coefficients in `s`; the polynomials here are
//! those composed with `s = j w` (complex coefficients in the real frequency `w`) or real
//! polynomials evaluated at complex centres.

use num_complex::Complex64;

use crate::poly::Poly;

/// A polynomial with complex coefficients, ascending powers.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct CPoly {
    c: Vec<Complex64>,
}

impl CPoly {
    /// The real polynomial `p(s)` with complex coefficients (to evaluate at complex `s`).
    pub(crate) fn from_real(p: &Poly) -> Self {
        CPoly {
            c: p.coeffs().iter().map(|&x| Complex64::new(x, 0.0)).collect(),
        }
    }

    /// `w -> p(j w)`: coefficient `i` is `p_i j^i`.
    pub(crate) fn on_axis(p: &Poly) -> Self {
        let c = p
            .coeffs()
            .iter()
            .enumerate()
            .map(|(i, &x)| match i % 4 {
                0 => Complex64::new(x, 0.0),
                1 => Complex64::new(0.0, x),
                2 => Complex64::new(-x, 0.0),
                _ => Complex64::new(0.0, -x),
            })
            .collect();
        CPoly { c }
    }

    /// The polynomial with conjugated coefficients: for real `w`, `conj(p(w))`.
    pub(crate) fn conj(&self) -> Self {
        CPoly {
            c: self.c.iter().map(|z| z.conj()).collect(),
        }
    }

    /// `z p`.
    pub(crate) fn scale(&self, z: Complex64) -> Self {
        CPoly {
            c: self.c.iter().map(|x| x * z).collect(),
        }
    }

    /// The product.
    pub(crate) fn mul(&self, o: &CPoly) -> Self {
        if self.c.is_empty() || o.c.is_empty() {
            return CPoly::default();
        }
        let mut c = vec![Complex64::new(0.0, 0.0); self.c.len() + o.c.len() - 1];
        for (i, a) in self.c.iter().enumerate() {
            for (j, b) in o.c.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        CPoly { c }
    }

    /// The derivative.
    pub(crate) fn derivative(&self) -> Self {
        CPoly {
            c: self
                .c
                .iter()
                .enumerate()
                .skip(1)
                .map(|(i, z)| z * i as f64)
                .collect(),
        }
    }

    /// Value at a real point (Horner).
    pub(crate) fn eval(&self, w: f64) -> Complex64 {
        self.c
            .iter()
            .rev()
            .fold(Complex64::new(0.0, 0.0), |acc, &k| acc * w + k)
    }

    /// Value at a complex point (Horner).
    pub(crate) fn eval_c(&self, z: Complex64) -> Complex64 {
        self.c
            .iter()
            .rev()
            .fold(Complex64::new(0.0, 0.0), |acc, &k| acc * z + k)
    }

    /// Upper bounds of `|p|`, `|p'|`, `|p''|` on the disk `|z - c| <= r` (module docs).
    pub(crate) fn bounds(&self, c: Complex64, r: f64) -> [f64; 3] {
        // Taylor coefficients at c by repeated synthetic division (Horner's scheme n times).
        let mut t = self.c.clone();
        let n = t.len();
        for k in 0..n {
            for i in (k..n - 1).rev() {
                let next = t[i + 1];
                t[i] += next * c;
            }
        }
        let mut out = [0.0; 3];
        let mut rp = 1.0; // r^(i - d) for d = 0, built up as i grows
        let mut powers = Vec::with_capacity(n);
        for _ in 0..n {
            powers.push(rp);
            rp *= r;
        }
        for (i, ti) in t.iter().enumerate() {
            let m = ti.norm();
            out[0] += m * powers[i];
            if i >= 1 {
                out[1] += i as f64 * m * powers[i - 1];
            }
            if i >= 2 {
                out[2] += (i * (i - 1)) as f64 * m * powers[i - 2];
            }
        }
        out
    }
}

/// `|p(j w)|^2` as a real polynomial in `x = w^2`: `p(s) p(-s)` is even in `s`, and `s^2 = -x`.
pub(crate) fn norm_sqr_on_axis(p: &Poly) -> Poly {
    let minus: Vec<f64> = p
        .coeffs()
        .iter()
        .enumerate()
        .map(|(i, &x)| if i % 2 == 0 { x } else { -x })
        .collect();
    let prod = p * &Poly::new(minus);
    Poly::new(
        prod.coeffs()
            .iter()
            .step_by(2)
            .enumerate()
            .map(|(i, &x)| if i % 2 == 0 { x } else { -x })
            .collect(),
    )
}

/// The smallest `x0 >= 0` with `h(x) > 0` for every `x > x0`, for a real polynomial `h` with a
/// positive leading coefficient, from the bound `h(x) >= g(x) = h_n x^n - sum_{i<n} max(0, -h_i) x^i`
/// on `x >= 0`: `g` has one sign change, so one positive root (Descartes), beyond which it is
/// positive. Returns that root (found by bisection to a relative `1e-15`, then the upper end), 0
/// when no coefficient is negative, or `None` if the leading coefficient is not positive or the root
/// is not finite.
pub(crate) fn positive_beyond(h: &Poly) -> Option<f64> {
    let n = h.degree()?;
    let lead = h.leading();
    if !(lead > 0.0 && lead.is_finite()) {
        return None;
    }
    let neg: Vec<f64> = (0..n).map(|i| (-h.coeff(i)).max(0.0)).collect();
    if neg.iter().all(|&x| x == 0.0) {
        return Some(0.0);
    }
    // g(x)/x^n = lead - sum neg_i x^(i - n) is increasing in x > 0: bisection on it.
    let g = |x: f64| {
        lead - neg
            .iter()
            .enumerate()
            .map(|(i, &c)| c * x.powi(i as i32 - n as i32))
            .sum::<f64>()
    };
    // Cauchy-type upper bound: x = 1 + sum(neg)/lead makes g > 0.
    let mut hi = 1.0 + neg.iter().sum::<f64>() / lead;
    if !hi.is_finite() {
        return None;
    }
    let mut lo = 0.0;
    while g(hi) <= 0.0 {
        hi *= 2.0;
        if !hi.is_finite() {
            return None;
        }
    }
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if hi - lo <= 1e-15 * hi {
            break;
        }
        if g(m) > 0.0 {
            hi = m;
        } else {
            lo = m;
        }
    }
    Some(hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_hold_and_are_tight_at_the_centre() {
        let p = CPoly::on_axis(&Poly::new(vec![0.3, -1.0, 2.0, 0.5, -0.25, 1.5]));
        let (c, r) = (1.3, 0.2);
        let [b0, b1, b2] = p.bounds(Complex64::new(c, 0.0), r);
        let (d1, d2) = (p.derivative(), p.derivative().derivative());
        for i in 0..=100 {
            let w = c - r + 2.0 * r * i as f64 / 100.0;
            assert!(p.eval(w).norm() <= b0 * (1.0 + 1e-14));
            assert!(d1.eval(w).norm() <= b1 * (1.0 + 1e-14));
            assert!(d2.eval(w).norm() <= b2 * (1.0 + 1e-14));
        }
        let [z0, z1, _] = p.bounds(Complex64::new(c, 0.0), 0.0);
        assert!((z0 - p.eval(c).norm()).abs() <= 1e-12 * z0);
        assert!((z1 - d1.eval(c).norm()).abs() <= 1e-12 * z1);
    }

    #[test]
    fn norm_on_axis_is_the_modulus_squared() {
        let p = Poly::new(vec![0.3, -1.0, 2.0, 0.5, -0.25, 1.5]);
        let h = norm_sqr_on_axis(&p);
        for w in [0.0, 0.4, 1.7, 5.0] {
            let want = p.eval_jw(w).norm_sqr();
            assert!((h.eval(w * w) - want).abs() <= 1e-12 * want.max(1.0));
        }
    }

    #[test]
    fn positive_beyond_bounds_the_last_sign_change() {
        // (x - 1)(x - 4)(x + 2) = x^3 - 3 x^2 - 6 x + 8: positive beyond 4.
        let h = Poly::new(vec![8.0, -6.0, -3.0, 1.0]);
        let x0 = positive_beyond(&h).unwrap();
        assert!((4.0..10.0).contains(&x0), "{x0}");
        assert_eq!(positive_beyond(&Poly::new(vec![1.0, 2.0, 1.0])), Some(0.0));
        assert_eq!(positive_beyond(&Poly::new(vec![1.0, -1.0])), None);
    }
}
