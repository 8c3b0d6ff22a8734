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
//! [`StateSpace`] is `x' = A x + B u`, `y = C x + D u` for one input and one output, with
//! [`StateSpace::transfer_function`] (exact coefficients of `C (sI - A)^-1 B + D`),
//! [`StateSpace::poles`], [`StateSpace::series`] and [`StateSpace::closed_loop_with_gain`].
//!
//! # From state space to a transfer function
//!
//! [`StateSpace::transfer_function`] balances `A` (a diagonal similarity by powers of 2,
//! Parlett-Reinsch, exact in floating point), then reduces `(A, B, C)` by orthogonal similarity to the
//! controller-Hessenberg form (Householder reflections: `Q^T B = beta e1`, `H = Q^T A Q` upper
//! Hessenberg), then reads both polynomials off `H` by the Hessenberg determinant recurrence:
//! the denominator is `det(sI - H)` and, because `B` is a multiple of `e1`, the numerator is
//! `beta sum_i c~_i (h21 h32 ... h(i,i-1)) det(sI - H[i+1.., i+1..])` plus `D det(sI - H)`. The
//! orthogonal reduction does not amplify errors and the recurrence is the method recommended over
//! Faddeev-LeVerrier, whose error grows quickly with the order, and over expanding computed
//! eigenvalues, which loses accuracy at defective or clustered eigenvalues (a companion matrix
//! with a repeated root has eigenvalues accurate only to `sqrt(eps)` while its coefficients are
//! exact).
//!
//! # References
//!
//! P. Misra, E. Quintana, P. M. Van Dooren, "Numerically reliable computation of characteristic
//! polynomials", Proc. American Control Conference, 1995. P. Misra, R. V. Patel, "Computation of
//! transfer function matrices of linear multivariable systems", Automatica 23(5), 1987.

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
    pub(crate) fn gain_times(tf: &Tf) -> Result<Self> {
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
}

/// Largest magnitude of a state-space entry [`StateSpace::new`] accepts: sums of squares of up to
/// 1e8 such entries stay finite.
pub const MAX_ENTRY: f64 = 1e150;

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
        // Sums of squares of the entries must stay finite: the balancing, the reflections and
        // the norms of `transfer_function` need them. With `|a_ij|` near 1e200 nalgebra's
        // Parlett-Reinsch balancing never ended (found by fuzzing, `tests/fuzz_regressions.rs`).
        for (name, v) in [
            ("a", a.iter().copied().find(|v| v.abs() > MAX_ENTRY)),
            ("b", b.iter().copied().find(|v| v.abs() > MAX_ENTRY)),
            ("c", c.iter().copied().find(|v| v.abs() > MAX_ENTRY)),
            ("d", Some(d).filter(|v| v.abs() > MAX_ENTRY)),
        ] {
            if let Some(v) = v {
                return Err(Error::invalid(
                    name,
                    v,
                    format!("entries must be at most {MAX_ENTRY:e} in magnitude"),
                ));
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
        if let Some(v) = a_c.iter().chain(&b_c).find(|v| !v.is_finite()) {
            return Err(Error::invalid(
                "den",
                lead,
                format!("leading coefficient too small against the others: the realisation overflows (a coefficient over it is {v})"),
            ));
        }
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

    /// The transfer function `C (sI - A)^-1 B + D` with the denominator `det(sI - A)` (monic, of
    /// degree [`StateSpace::order`]); common factors (uncontrollable or unobservable modes) are
    /// kept, use [`Tf::cancel`] to remove them. Controller-Hessenberg reduction and the Hessenberg
    /// determinant recurrence (module docs).
    ///
    /// ```
    /// use dfstab::{lti::StateSpace, poly::Poly, tf::Tf};
    /// let tf = Tf::new(Poly::new(vec![1.0, 2.0]), Poly::new(vec![6.0, 5.0, 1.0])).unwrap();
    /// let back = StateSpace::from_tf(&tf).unwrap().transfer_function();
    /// assert!((back.num.coeff(1) - 2.0).abs() < 1e-14 && (back.den.coeff(0) - 6.0).abs() < 1e-14);
    /// ```
    pub fn transfer_function(&self) -> Tf {
        let n = self.order();
        let (h, b1, c) = self.controller_hessenberg();
        // Trailing char polys t_i = det(sI - H[i.., i..]), i = 0..=n, from the leading recurrence
        // on the reversed matrix Hr = (J H J)^T, whose leading k-block has the char poly of the
        // trailing k-block of H.
        let hr = DMatrix::from_fn(n, n, |i, j| h[(n - 1 - j, n - 1 - i)]);
        let lead = hessenberg_leading_char_polys(&hr);
        let trailing = |i: usize| &lead[n - i];
        let den = trailing(0).clone();
        let mut num = den.scale(self.d);
        let mut sub = b1;
        for i in 0..n {
            if i > 0 {
                sub *= h[(i, i - 1)];
            }
            num = &num + &trailing(i + 1).scale(c[i] * sub);
        }
        Tf { num, den }
    }

    /// The controller-Hessenberg form of the balanced system: `(H, beta, Q^T D C)` with
    /// `Q^T D^-1 B = beta e1`, `H = Q^T D^-1 A D Q` upper Hessenberg (`D` diagonal, powers of 2;
    /// `Q` orthogonal).
    fn controller_hessenberg(&self) -> (DMatrix<f64>, f64, DVector<f64>) {
        let n = self.order();
        let mut a = self.a.clone();
        if n == 0 {
            return (a, 0.0, self.c.clone());
        }
        // Balancing first (Parlett-Reinsch, powers of 2, so exact): x = D x~ gives
        // (D^-1 A D, D^-1 B, C D) with the same transfer function and entries of like size, which
        // physical models (inches and radians side by side) need.
        // The balancing loops forever when a squared row or column norm overflows (`new` refuses
        // such entries; `series` of two accepted systems can still reach them): skip it then.
        let dscale = if a.norm_squared().is_finite() {
            nalgebra::linalg::balancing::balance_parlett_reinsch(&mut a)
        } else {
            DVector::from_element(n, 1.0)
        };
        let b = self.b.component_div(&dscale);
        let mut c = self.c.component_mul(&dscale);
        let bn = b.norm();
        if bn == 0.0 {
            return (a, 0.0, c);
        }
        // Reflector P0 = I - 2 v v^T / v^T v with P0 b = beta e1, beta = -sign(b1) |b|.
        let sign = if b[0] >= 0.0 { 1.0 } else { -1.0 };
        let mut v = b;
        v[0] += sign * bn;
        let beta = -sign * bn;
        reflect(&mut a, &mut c, &v, 0);
        // Householder reduction of the remaining columns; each reflector acts on rows/columns
        // k+1.. and so keeps e1 (and with it Q^T B) fixed.
        for k in 0..n.saturating_sub(2) {
            let x = a.view((k + 1, k), (n - k - 1, 1)).clone_owned();
            let xn = x.norm();
            if xn == 0.0 {
                continue;
            }
            let sign = if x[0] >= 0.0 { 1.0 } else { -1.0 };
            let mut v = DVector::zeros(n);
            for i in 0..n - k - 1 {
                v[k + 1 + i] = x[i];
            }
            v[k + 1] += sign * xn;
            reflect(&mut a, &mut c, &v, k + 1);
            for i in k + 2..n {
                a[(i, k)] = 0.0;
            }
        }
        (a, beta, c)
    }

    /// The poles: eigenvalues of `A` (real Schur form), sorted by real then imaginary part.
    /// Errors when the Schur iteration does not converge.
    pub fn poles(&self) -> Result<Vec<Complex64>> {
        eigenvalues(&self.a)
    }

    /// The series connection `other * self`: `u -> self -> other -> y`, states `[x_self; x_other]`.
    pub fn series(&self, other: &StateSpace) -> StateSpace {
        let (n1, n2) = (self.order(), other.order());
        let n = n1 + n2;
        let mut a = DMatrix::zeros(n, n);
        a.view_mut((0, 0), (n1, n1)).copy_from(&self.a);
        a.view_mut((n1, n1), (n2, n2)).copy_from(&other.a);
        // x2' = A2 x2 + B2 (C1 x1 + D1 u)
        a.view_mut((n1, 0), (n2, n1))
            .copy_from(&(&other.b * self.c.transpose()));
        let mut b = DVector::zeros(n);
        b.rows_mut(0, n1).copy_from(&self.b);
        b.rows_mut(n1, n2).copy_from(&(&other.b * self.d));
        // y = C2 x2 + D2 (C1 x1 + D1 u)
        let mut c = DVector::zeros(n);
        c.rows_mut(0, n1).copy_from(&(&self.c * other.d));
        c.rows_mut(n1, n2).copy_from(&other.c);
        StateSpace {
            a,
            b,
            c,
            d: other.d * self.d,
        }
    }

    /// The loop closed through a static gain in negative feedback, `u = r - k y`, as the system
    /// from `r` to `y`: with `g = 1/(1 + k D)`, `A - g k B C^T`, `g B`, `g C`, `g D`. Errors when
    /// `1 + k D = 0` (an algebraic loop without solution) or `k` is not finite.
    pub fn closed_loop_with_gain(&self, k: f64) -> Result<StateSpace> {
        let den = 1.0 + k * self.d;
        if !k.is_finite() || den == 0.0 || !den.is_finite() {
            return Err(Error::invalid(
                "k",
                k,
                "must be finite with 1 + k D != 0 (well-posed feedback)",
            ));
        }
        let g = 1.0 / den;
        let a = &self.a - (&self.b * self.c.transpose()) * (g * k);
        Self::new(a, &self.b * g, &self.c * g, self.d * g)
    }
}

/// Applies the reflector `P = I - 2 v v^T / v^T v` (non-zero only from index `from`) as the
/// similarity `A <- P A P` and to the output vector `c <- P c`.
fn reflect(a: &mut DMatrix<f64>, c: &mut DVector<f64>, v: &DVector<f64>, from: usize) {
    let n = a.nrows();
    let vv = v.norm_squared();
    if vv == 0.0 {
        return;
    }
    let tau = 2.0 / vv;
    let vs = v.rows(from, n - from).clone_owned();
    // Rows: A[from.., :] -= tau v (v^T A[from.., :])
    let w = vs.transpose() * a.rows(from, n - from);
    let upd = &vs * w * tau;
    let mut rows = a.rows_mut(from, n - from);
    rows -= upd;
    // Columns: A[:, from..] -= tau (A[:, from..] v) v^T
    let w = a.columns(from, n - from) * &vs;
    let upd = w * vs.transpose() * tau;
    let mut cols = a.columns_mut(from, n - from);
    cols -= upd;
    let cv = vs.dot(&c.rows(from, n - from)) * tau;
    let mut cr = c.rows_mut(from, n - from);
    cr -= &vs * cv;
}

/// `det(sI - H[..k, ..k])` for `k = 0..=n` of an upper Hessenberg `H`, by the recurrence
/// `p_k = (s - h_kk) p_(k-1) - sum_(i<k) h_ik (h_(i+1,i) ... h_(k,k-1)) p_(i-1)` (1-based).
fn hessenberg_leading_char_polys(h: &DMatrix<f64>) -> Vec<Poly> {
    let n = h.nrows();
    let mut p = Vec::with_capacity(n + 1);
    p.push(Poly::constant(1.0));
    for k in 1..=n {
        let j = k - 1;
        let mut next = &Poly::new(vec![-h[(j, j)], 1.0]) * &p[j];
        let mut prod = 1.0;
        for i in (0..j).rev() {
            prod *= h[(i + 1, i)];
            if prod == 0.0 {
                break;
            }
            next = &next - &p[i].scale(h[(i, j)] * prod);
        }
        p.push(next);
    }
    p
}

/// Eigenvalues of a real square matrix, sorted by real then imaginary part: Parlett-Reinsch
/// balancing (an exact diagonal similarity by powers of 2), then the real Schur form.
///
/// Balancing matters for physical state matrices, whose entries span many decades (in/s^2 per rad
/// next to rad/s^2 per in/s): without it a slow eigenvalue near the origin of a 14-state vehicle
/// loop was off by 1e-8 relative, with it by 1e-12.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex64>> {
    let n = a.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    if n != a.ncols() {
        return Err(Error::invalid(
            "a",
            a.ncols() as f64,
            format!("must be square ({n} rows)"),
        ));
    }
    if let Some(v) = a.iter().find(|v| !v.is_finite()) {
        return Err(Error::invalid("a", *v, "entries must be finite"));
    }
    let mut a = a.clone();
    nalgebra::linalg::balancing::balance_parlett_reinsch(&mut a);
    let schur =
        nalgebra::Schur::try_new(a, f64::EPSILON, 1000 * n).ok_or_else(|| Error::Numerical {
            what: "eigenvalues",
            detail: format!("the real Schur iteration did not converge ({n} x {n} matrix)"),
        })?;
    let mut v: Vec<Complex64> = schur.complex_eigenvalues().iter().copied().collect();
    v.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    Ok(v)
}
