//! Small stack matrices and vectors in the active coordinates of a capacity-`N` state.

use nalgebra::DMatrix;

/// A vector of the active coordinates in the first `k` entries of a capacity-`N` array (the rest
/// zero).
pub(super) type Vect<const N: usize> = [f64; N];

/// A `k x k` matrix (`k <= N`) on the stack, in the active coordinates: the monodromy is a product
/// of some hundred small matrices per return, and heap matrices spent most of their time in the
/// allocator. Column-major (`col[j][i]` is row `i`, column `j`); every entry outside the leading
/// `k x k` block is zero, so the innermost loops may run over the whole fixed-length column
/// (vectorised) without changing the result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Mat<const N: usize> {
    pub(super) k: usize,
    pub(super) col: [[f64; N]; N],
}

impl<const N: usize> Mat<N> {
    pub(crate) fn zeros(k: usize) -> Self {
        Self {
            k,
            col: [[0.0; N]; N],
        }
    }

    pub(crate) fn identity(k: usize) -> Self {
        let mut m = Self::zeros(k);
        for i in 0..k {
            m.col[i][i] = 1.0;
        }
        m
    }

    #[inline]
    #[cfg(test)]
    pub(crate) fn get(&self, i: usize, j: usize) -> f64 {
        self.col[j][i]
    }

    #[inline]
    pub(crate) fn set(&mut self, i: usize, j: usize, v: f64) {
        self.col[j][i] = v;
    }

    /// `self * b`.
    pub(crate) fn mul(&self, b: &Self) -> Self {
        let mut out = Self::zeros(self.k);
        // Zero columns of `self` (and zero entries of `b`) contribute nothing: skipped.
        let mut live = [false; N];
        for (l, c) in live.iter_mut().zip(&self.col).take(self.k) {
            *l = c.iter().any(|&x| x != 0.0);
        }
        for (oc, bc) in out.col.iter_mut().zip(&b.col).take(self.k) {
            for ((ac, &s), &l) in self.col.iter().zip(bc).zip(&live).take(self.k) {
                if !l || s == 0.0 {
                    continue;
                }
                for i in 0..N {
                    oc[i] += ac[i] * s;
                }
            }
        }
        out
    }

    /// `self * s`.
    pub(crate) fn scaled(&self, s: f64) -> Self {
        let mut out = *self;
        for c in out.col.iter_mut().take(self.k) {
            for x in c.iter_mut() {
                *x *= s;
            }
        }
        out
    }

    /// `self += s * b`.
    pub(crate) fn axpy(&mut self, s: f64, b: &Self) {
        for (c, d) in self.col.iter_mut().zip(&b.col).take(self.k) {
            for i in 0..N {
                c[i] += s * d[i];
            }
        }
    }

    /// `self_ij *= f[j][i]` (entrywise).
    pub(super) fn scale_entries(&mut self, f: &[[f64; N]; N]) {
        for (c, g) in self.col.iter_mut().zip(f).take(self.k) {
            for i in 0..N {
                c[i] *= g[i];
            }
        }
    }

    /// `self += s I`.
    pub(super) fn add_identity(&mut self, s: f64) {
        for i in 0..self.k {
            self.col[i][i] += s;
        }
    }

    /// The 1-norm (largest column sum of magnitudes).
    pub(crate) fn norm1(&self) -> f64 {
        self.col
            .iter()
            .take(self.k)
            .map(|c| c.iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }

    /// `self * v`.
    pub(super) fn mul_vec(&self, v: &Vect<N>) -> Vect<N> {
        let mut out = [0.0; N];
        for (c, &s) in self.col.iter().zip(v).take(self.k) {
            for i in 0..N {
                out[i] += c[i] * s;
            }
        }
        out
    }

    /// `v^T self` (as a vector).
    pub(super) fn vec_mul(&self, v: &Vect<N>) -> Vect<N> {
        let mut out = [0.0; N];
        for (o, c) in out.iter_mut().zip(&self.col).take(self.k) {
            *o = dot(c, v);
        }
        out
    }

    /// `self += s u v^T`.
    pub(super) fn add_outer(&mut self, s: f64, u: &Vect<N>, v: &Vect<N>) {
        for (c, &vj) in self.col.iter_mut().zip(v).take(self.k) {
            let f = s * vj;
            for i in 0..N {
                c[i] += u[i] * f;
            }
        }
    }

    /// `X` with `self X = b`, by Gaussian elimination with partial pivoting on the `k x k`
    /// block (column-oriented: every inner loop runs down a contiguous column); `None` when a
    /// pivot is zero or not finite.
    pub(super) fn solve(&self, b: &Self) -> Option<Self> {
        let k = self.k;
        let (mut a, mut x) = (*self, *b);
        for p in 0..k {
            let (piv, big) = (p..k)
                .map(|r| (r, a.col[p][r].abs()))
                .fold((p, -1.0), |m, c| if c.1 > m.1 { c } else { m });
            if !(big.is_finite() && big > 0.0) {
                return None;
            }
            if piv != p {
                for c in 0..k {
                    a.col[c].swap(p, piv);
                    x.col[c].swap(p, piv);
                }
            }
            // The multipliers l_r = a_rp / a_pp of the rows below the pivot.
            let inv = 1.0 / a.col[p][p];
            let mut l = [0.0; N];
            for (lr, &ar) in l.iter_mut().zip(&a.col[p]).take(k).skip(p + 1) {
                *lr = ar * inv;
            }
            for c in a.col[p + 1..k].iter_mut().chain(x.col[..k].iter_mut()) {
                let f = c[p];
                if f != 0.0 {
                    for r in p + 1..k {
                        c[r] -= l[r] * f;
                    }
                }
            }
        }
        for c in x.col[..k].iter_mut() {
            for r in (0..k).rev() {
                let v = c[r] / a.col[r][r];
                c[r] = v;
                let u = &a.col[r];
                for q in 0..r {
                    c[q] -= u[q] * v;
                }
            }
        }
        Some(x)
    }

    pub(super) fn to_dmatrix(self) -> DMatrix<f64> {
        DMatrix::from_fn(self.k, self.k, |i, j| self.col[j][i])
    }
}

#[inline]
pub(super) fn dot<const N: usize>(a: &Vect<N>, b: &Vect<N>) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
