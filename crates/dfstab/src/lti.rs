//! Linear time-invariant parts of a loop: a transfer function affine in one gain, and a state-space
//! realisation for the time domain.
//!
//! # The gain path
//!
//! Every loop of dfstab has one gain `k` that sweeps and continuations run along (`a1` for vehicle
//! loops). The linear part from the nonlinearity's output `u` to its input `e` is
//! `e = -L(s) u` with `L(s) = (n0(s) + k n1(s)) / d(s)` ([`AffineTf`]). With the nonlinearity's
//! small-signal linearisation `Nlin(s) = nn/nd`, the closed-loop characteristic polynomial
//! `P = nd d + nn (n0 + k n1) = P0 + k P1` is affine in `k`, so the exact crossing method of
//! [`crate::linear`] applies unchanged.
//!
//! # State space
//!
//! [`StateSpace`] is `x' = A x + B u`, `y = C x + D u` for one input and one output.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::poly::Poly;
use crate::tf::Tf;

/// `L(s) = (n0(s) + k n1(s)) / d(s)`: a transfer function affine in the gain `k`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AffineTf {
    /// Numerator part independent of the gain.
    pub n0: Poly,
    /// Numerator part multiplied by the gain.
    pub n1: Poly,
    /// Common denominator (never zero).
    pub d: Poly,
}

impl AffineTf {
    /// Checks the parts: a non-zero denominator, finite coefficients and a proper `L` for every gain
    /// (`deg n0, deg n1 <= deg d`).
    pub fn new(n0: Poly, n1: Poly, d: Poly) -> Result<Self> {
        if d.is_zero() {
            return Err(Error::invalid(
                "den",
                0.0,
                "must not be the zero polynomial",
            ));
        }
        for (name, p) in [("num", &n0), ("num", &n1), ("den", &d)] {
            if let Some(v) = p.coeffs().iter().find(|v| !v.is_finite()) {
                return Err(Error::invalid(name, *v, "coefficients must be finite"));
            }
        }
        let dd = d.degree().unwrap_or(0);
        for p in [&n0, &n1] {
            if let Some(dn) = p.degree() {
                if dn > dd {
                    return Err(Error::invalid(
                        "num",
                        dn as f64,
                        format!("numerator degree must not exceed the denominator degree {dd} (improper transfer function)"),
                    ));
                }
            }
        }
        Ok(Self { n0, n1, d })
    }

    /// A fixed transfer function scaled by the gain: `L = k num/den` (`n0 = 0`, `n1 = num`).
    pub fn gain_times(tf: &Tf) -> Result<Self> {
        Self::new(Poly::default(), tf.num.clone(), tf.den.clone())
    }

    /// `L(s)` at gain `k` and a complex `s`.
    pub fn eval_c(&self, k: f64, s: Complex64) -> Complex64 {
        (self.n0.eval_c(s) + self.n1.eval_c(s) * k) / self.d.eval_c(s)
    }

    /// `L(jw)` at gain `k`.
    pub fn eval_jw(&self, k: f64, w: f64) -> Complex64 {
        (self.n0.eval_jw(w) + self.n1.eval_jw(w) * k) / self.d.eval_jw(w)
    }

    /// `L` at gain `k` as one transfer function.
    pub fn at(&self, k: f64) -> Tf {
        Tf {
            num: &self.n0 + &self.n1.scale(k),
            den: self.d.clone(),
        }
    }

    /// The closed-loop characteristic polynomial `P = P0 + k P1` with the linearisation
    /// `lin = nn/nd` of the nonlinearity: `P0 = nd d + nn n0`, `P1 = nn n1`.
    pub fn char_poly_parts(&self, lin: &Tf) -> (Poly, Poly) {
        let p0 = &(&lin.den * &self.d) + &(&lin.num * &self.n0);
        let p1 = &lin.num * &self.n1;
        (p0, p1)
    }

    /// Whether `L` is strictly proper for every gain (no direct feedthrough).
    pub fn is_strictly_proper(&self) -> bool {
        let dd = self.d.degree().unwrap_or(0);
        [&self.n0, &self.n1]
            .iter()
            .all(|p| p.degree().is_none_or(|dn| dn < dd))
    }
}

/// A single-input single-output state-space system `x' = A x + B u`, `y = C x + D u`.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix, `n x n`.
    pub a: DMatrix<f64>,
    /// Input vector, length `n`.
    pub b: DVector<f64>,
    /// Output vector (the row `C` as a column), length `n`.
    pub c: DVector<f64>,
    /// Direct feedthrough.
    pub d: f64,
}

impl StateSpace {
    /// Checks dimensions and finiteness.
    pub fn new(a: DMatrix<f64>, b: DVector<f64>, c: DVector<f64>, d: f64) -> Result<Self> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(Error::invalid(
                "a",
                a.ncols() as f64,
                format!("must be square ({n} rows)"),
            ));
        }
        if b.len() != n {
            return Err(Error::invalid(
                "b",
                b.len() as f64,
                format!("must have {n} entries, one per state"),
            ));
        }
        if c.len() != n {
            return Err(Error::invalid(
                "c",
                c.len() as f64,
                format!("must have {n} entries, one per state"),
            ));
        }
        for (name, v) in [
            ("a", a.iter().copied().find(|v| !v.is_finite())),
            ("b", b.iter().copied().find(|v| !v.is_finite())),
            ("c", c.iter().copied().find(|v| !v.is_finite())),
            ("d", Some(d).filter(|v| !v.is_finite())),
        ] {
            if let Some(v) = v {
                return Err(Error::invalid(name, v, "entries must be finite"));
            }
        }
        Ok(Self { a, b, c, d })
    }

    /// Number of states.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// Controllable canonical realisation of a proper transfer function (the denominator is made
    /// monic).
    pub fn from_tf(tf: &Tf) -> Result<Self> {
        let Some(n) = tf.den.degree() else {
            return Err(Error::invalid(
                "den",
                0.0,
                "must not be the zero polynomial",
            ));
        };
        if tf.num.degree().is_some_and(|m| m > n) {
            return Err(Error::invalid(
                "num",
                tf.num.degree().unwrap_or(0) as f64,
                format!("numerator degree must not exceed the denominator degree {n} (improper transfer function)"),
            ));
        }
        let lead = tf.den.leading();
        let a_c: Vec<f64> = (0..=n).map(|i| tf.den.coeff(i) / lead).collect();
        let b_c: Vec<f64> = (0..=n).map(|i| tf.num.coeff(i) / lead).collect();
        let d = b_c[n];
        let mut a = DMatrix::zeros(n, n);
        for i in 0..n.saturating_sub(1) {
            a[(i, i + 1)] = 1.0;
        }
        for j in 0..n {
            a[(n - 1, j)] = -a_c[j];
        }
        let mut b = DVector::zeros(n);
        if n > 0 {
            b[n - 1] = 1.0;
        }
        let c = DVector::from_iterator(n, (0..n).map(|j| b_c[j] - d * a_c[j]));
        Self::new(a, b, c, d)
    }

    /// `C (sI - A)^-1 B + D` at a complex `s` (LU solve; `None` where `sI - A` is singular).
    pub fn eval_c(&self, s: Complex64) -> Option<Complex64> {
        let n = self.order();
        let m = DMatrix::from_fn(n, n, |i, j| {
            let v = Complex64::new(-self.a[(i, j)], 0.0);
            if i == j {
                v + s
            } else {
                v
            }
        });
        let rhs = DVector::from_iterator(n, self.b.iter().map(|&v| Complex64::new(v, 0.0)));
        let x = m.lu().solve(&rhs)?;
        let y: Complex64 = self.c.iter().zip(x.iter()).map(|(c, x)| x * *c).sum();
        Some(y + self.d)
    }
}
