//! The linear part's side of [`Model`]: `A x + B u`, `e = -C x` and `-C A x`, summed in the
//! sparse or the columns form chosen by [`Model::new`], bit for bit the row-by-row dot products.

use super::Model;

impl<const N: usize> Model<N> {
    /// Writes `A x + B u` into `dy[0..n]` and returns `e' = -C (A x + B u)`.
    #[inline(always)]
    pub(crate) fn linear_rhs(&self, y: &[f64; N], u: f64, dy: &mut [f64; N]) -> f64 {
        self.linear_rhs_only(y, u, dy);
        let mut ed = 0.0;
        for &(j, c) in &self.c_nz {
            ed -= c * dy[j];
        }
        ed
    }

    /// [`Model::linear_rhs`] without `e'` (the engine's right-hand side does not need it);
    /// returns `e = -C x` instead, from the same pass over `A` (as its row `n`, `-C`).
    ///
    /// Every row `i` of `A x` is summed from `-0.0` in the order of `j`, as the row-by-row dot
    /// product `row.iter().zip(x).map(|(a, x)| a * x).sum()` ([`Model::linear_rhs_by_rows`], kept
    /// as the test oracle), in one of two forms chosen by [`Model::new`]:
    ///
    /// - **Sparse** (at most `n N / 2` nonzero entries, as in vehicle loops, whose `A` is a few
    ///   coupled blocks, and in companion forms): the nonzero entries only, the rows grouped by
    ///   their number of entries ([`SparseRows`]). A skipped term is `0 x_j = +-0`, which leaves
    ///   a sum unchanged for finite `x_j`, except for the sign of an exactly zero sum. On the
    ///   12th-order vehicle loop (29 entries, `n N = 192`) the 300 s simulation takes 8-10 % less
    ///   time than with the columns; summed row after row in one loop (a branch on each row's
    ///   length) the same entries gained only 1 %.
    /// - **Columns** (a dense `A`, or a small loop: `n N <= 32`): `sum_j A[., j] x_j` with the
    ///   innermost loop over the `N` padded rows of column `j` (contiguous, fixed length,
    ///   vectorised), `-c_j` in its last entry (row `N - 1` of `A x` is unused: it is the engine
    ///   rate's slot), the same operations in the same order per row, without a chain of dependent
    ///   additions per row; `B u` is added over the `N - 2` padded rows in one fixed-length loop.
    ///   On the paper's loop (3 states at capacity 8, 9 nonzero entries) the right-hand side
    ///   costs about half the instructions of the sparse rows' bookkeeping (callgrind).
    ///
    /// The returned `sum_j (-c_j) x_j` is [`Model::e`] (rounding is symmetric in sign), up to the
    /// sign of an exactly zero sum.
    #[inline(always)]
    pub(super) fn linear_rhs_only(&self, y: &[f64; N], u: f64, dy: &mut [f64; N]) -> f64 {
        let e = self.linear_rhs_plain(y, u, dy);
        if self.offset {
            for (d, f) in dy.iter_mut().zip(&self.off_x) {
                *d += f;
            }
            e + self.off_e
        } else {
            e
        }
    }

    /// [`Model::linear_rhs_only`] without the segment's constant input.
    #[inline(always)]
    fn linear_rhs_plain(&self, y: &[f64; N], u: f64, dy: &mut [f64; N]) -> f64 {
        let n = self.n;
        match &self.ax {
            AxForm::Sparse(rows) => self.sparse_rhs(rows, y, u, dy),
            AxForm::Columns(cols) => {
                let mut ax = [-0.0f64; N];
                for (col, &xj) in cols.iter().zip(&y[..n]) {
                    for i in 0..N {
                        ax[i] += col[i] * xj;
                    }
                }
                // Rows `n..N - 2` are zero (padding) and the element's slots are left alone.
                for i in 0..N - 2 {
                    dy[i] = self.b_pad[i] * u + ax[i];
                }
                ax[N - 1]
            }
        }
    }

    /// The sparse form of [`Model::linear_rhs_plain`] (out of line: the right-hand side is
    /// inlined into every stage of the integrator, this path's loops need not be).
    #[inline(never)]
    fn sparse_rhs(&self, rows: &SparseRows, y: &[f64; N], u: f64, dy: &mut [f64; N]) -> f64 {
        let b = &self.b;
        sum_rows(&rows.r0, y, b, u, dy);
        sum_rows(&rows.r1, y, b, u, dy);
        sum_rows(&rows.r2, y, b, u, dy);
        sum_rows(&rows.r3, y, b, u, dy);
        sum_rows(&rows.r4, y, b, u, dy);
        for (i, r) in &rows.long {
            dy[i % N] = self.b[*i] * u + sparse_dot(r, y);
        }
        sparse_dot(&rows.e, y)
    }

    /// [`Model::linear_rhs`] as row-by-row dot products: the obvious form, kept to test the fast
    /// one against (bit for bit).
    #[cfg(test)]
    fn linear_rhs_by_rows(&self, y: &[f64; N], u: f64, dy: &mut [f64; N]) -> f64 {
        let n = self.n;
        let x = &y[..n];
        let mut ed = 0.0;
        for (i, row) in self.a.chunks_exact(n).enumerate() {
            let v = self.b[i] * u + row.iter().zip(x).map(|(a, x)| a * x).sum::<f64>();
            dy[i] = v;
            ed -= self.c[i] * v;
        }
        ed
    }

    /// `-C A x`.
    #[inline]
    pub(crate) fn ca_x(&self, y: &[f64; N]) -> f64 {
        sparse_dot(&self.ca_nz, y)
    }

    /// The `-C A x` of [`Model::e_ca_x`] alone, bit for bit (the same sum in the same order,
    /// without `-C x`): what the section search reads of the steps before the analysis window.
    #[inline(always)]
    pub(crate) fn ca_x_as_paired(&self, y: &[f64; N]) -> f64 {
        if N <= 8 {
            let mut ca = -0.0;
            for (a, v) in self.ca_pad.iter().zip(y) {
                ca += a * v;
            }
            ca
        } else {
            self.ca_x(y)
        }
    }

    /// `(-C x, -C A x)` of a state or an increment (no disturbance constant): at capacity 8 as
    /// dot products over the padded rows in the order of `j` (the zero entries add `+-0`, which
    /// leaves the sums of [`Model::e_linear`] and [`Model::ca_x`] unchanged but for the sign of an
    /// exactly zero sum; no loop bookkeeping for the few entries of a small loop), else those.
    #[inline(always)]
    pub(crate) fn e_ca_x(&self, y: &[f64; N]) -> (f64, f64) {
        if N <= 8 {
            let (mut e, mut ca) = (-0.0, -0.0);
            for ((c, a), v) in self.neg_c_pad.iter().zip(&self.ca_pad).zip(y) {
                e += c * v;
                ca += a * v;
            }
            (e, ca)
        } else {
            (self.e_linear(y), self.ca_x(y))
        }
    }
}

/// Largest `n N` for which [`Model::new`] takes the columns form of `A x` whatever the
/// sparsity: the paper's loop (3 states at capacity 8) and every loop of up to 4 states.
pub(super) const SMALL: usize = 32;

/// The two forms of `A x` of [`Model::linear_rhs_only`].
pub(super) enum AxForm<const N: usize> {
    /// The nonzero entries of the rows of `A` and of `-C`.
    Sparse(SparseRows),
    /// The columns of `A`, padded with zeros to `N` entries, with `-c_j` in the last one.
    Columns(Vec<[f64; N]>),
}

/// A row `i` with its `K` nonzero entries `(j, a_ij)`.
type Row<const K: usize> = (usize, [(usize, f64); K]);

/// The nonzero entries `(j, a_ij)` of the rows of `A`, each row in the order of `j`, grouped by
/// how many they are: the rows of up to four entries (nearly all of a vehicle loop's: the modes'
/// `q' = q'`, their accelerations, the rigid body) are summed by loops of fixed length, with no
/// branch that depends on the row. Rows are independent, so the order of the rows is free; the
/// order within a row is what fixes the bits.
pub(super) struct SparseRows {
    r0: Vec<Row<0>>,
    r1: Vec<Row<1>>,
    r2: Vec<Row<2>>,
    r3: Vec<Row<3>>,
    r4: Vec<Row<4>>,
    long: Vec<(usize, Vec<(usize, f64)>)>,
    /// The nonzero entries of `-C`.
    e: Vec<(usize, f64)>,
}

impl SparseRows {
    /// From the nonzero entries of the `n` rows of `A`, then of `-C`.
    pub(super) fn new(mut rows: Vec<Vec<(usize, f64)>>) -> Self {
        let e = rows.pop().unwrap_or_default();
        let mut s = SparseRows {
            r0: Vec::new(),
            r1: Vec::new(),
            r2: Vec::new(),
            r3: Vec::new(),
            r4: Vec::new(),
            long: Vec::new(),
            e,
        };
        fn take<const K: usize>(i: usize, r: &[(usize, f64)]) -> Row<K> {
            (i, std::array::from_fn(|k| r[k]))
        }
        for (i, r) in rows.into_iter().enumerate() {
            match r.len() {
                0 => s.r0.push(take(i, &r)),
                1 => s.r1.push(take(i, &r)),
                2 => s.r2.push(take(i, &r)),
                3 => s.r3.push(take(i, &r)),
                4 => s.r4.push(take(i, &r)),
                _ => s.long.push((i, r)),
            }
        }
        s
    }
}

/// `dy_i = b_i u + sum_j a_ij y_j` for rows of `K` entries (a loop of fixed length per row).
#[inline(always)]
fn sum_rows<const K: usize, const N: usize>(
    rows: &[Row<K>],
    y: &[f64; N],
    b: &[f64],
    u: f64,
    dy: &mut [f64; N],
) {
    for (i, r) in rows {
        dy[i % N] = b[*i] * u + sparse_dot(r, y);
    }
}

/// The nonzero entries `(j, v_j)` of a sequence, in its order.
pub(super) fn nonzero(v: impl Iterator<Item = f64>) -> Vec<(usize, f64)> {
    v.enumerate().filter(|&(_, x)| x != 0.0).collect()
}

/// `sum (a x_j)` over the entries `(j, a)` (every `j < N`), from `-0.0` in their order.
#[inline(always)]
pub(super) fn sparse_dot<const N: usize>(entries: &[(usize, f64)], y: &[f64; N]) -> f64 {
    let mut s = -0.0;
    for &(j, a) in entries {
        // `j % N == j`; written so that the index needs no bounds check (`N` is a power of two:
        // a mask).
        s += a * y[j % N];
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::StateSpace;
    use crate::nonlinearity::Element;
    use crate::statics::StaticNonlinearity;
    use crate::time::TimeLoop;

    /// Both forms of `A x` of [`Model::linear_rhs`] give the bits of the row-by-row dot products
    /// they replaced (the paper's report and the regression digest depend on every bit), up to
    /// the sign of an exactly zero sum, on the 12th-order vehicle loop (29 nonzero entries in its
    /// 12 x 12 `A`: sparse), a 3-state loop (sparse), a dense 12-state loop (columns) and an
    /// 8-state loop with rows of 0 to 7 entries (every group of the sparse form), at states with
    /// entries of mixed signs and magnitudes, zeros included.
    #[test]
    fn sparse_and_column_sums_match_row_dot_products_bit_for_bit() {
        fn check<const N: usize>(lp: &TimeLoop, sparse: bool) {
            let model = Model::<N>::new(lp);
            assert_eq!(matches!(model.ax, AxForm::Sparse(_)), sparse);
            // Equal values, and equal bits but for the sign of a zero.
            let same = |a: f64, b: f64| a == b && a.abs().to_bits() == b.abs().to_bits();
            let mut next = crate::ode::uniform_sequence(0x2545_f491_4f6c_dd1d);
            for trial in 0..200 {
                let mut y = [0.0; N];
                for (k, v) in y.iter_mut().enumerate() {
                    let r = next();
                    *v = if (trial + k) % 7 == 0 {
                        0.0
                    } else {
                        r * 10f64.powi((k % 5) as i32 - 2)
                    };
                }
                let u = next();
                let (mut d1, mut d2) = ([0.0; N], [0.0; N]);
                let e1 = model.linear_rhs(&y, u, &mut d1);
                let e2 = model.linear_rhs_by_rows(&y, u, &mut d2);
                assert!(same(e1, e2), "trial {trial}: {e1:e} vs {e2:e}");
                for i in 0..N {
                    assert!(same(d1[i], d2[i]), "trial {trial} row {i}");
                }
                // The fused pass gives `e = -C x` as the serial dot product does, and `e` and
                // `-C A x` over the nonzero entries are the dense dot products.
                let mut d3 = [0.0; N];
                let e = model.linear_rhs_only(&y, u, &mut d3);
                let e_dense = -model.c.iter().zip(&y).map(|(c, x)| c * x).sum::<f64>();
                let ca_dense: f64 = model.ca.iter().zip(&y).map(|(a, x)| a * x).sum();
                assert!(same(e, model.e(&y)), "trial {trial}");
                assert!(same(e, e_dense), "trial {trial}: {e:e} vs {e_dense:e}");
                assert!(same(model.ca_x(&y), ca_dense), "trial {trial}");
            }
        }
        let twelfth = crate::loopfile::LoopSpec::Vehicle {
            plant: crate::plant::example_12th_order(),
            a0: 20.0,
            a1: 35.0,
            xi: 0.4,
            wn: 2.0,
            beta_limit_deg: 45.0,
        }
        .build()
        .unwrap()
        .time_loop()
        .unwrap();
        assert_eq!(twelfth.order(), 12);
        check::<16>(&twelfth, true);
        // A dense `A` (every entry nonzero) of the same order: the column form.
        let dense = {
            let mut next = crate::ode::uniform_sequence(0x9e37_79b9_7f4a_7c15);
            let mut ss = twelfth.linear.clone();
            ss.a = ss.a.map(|_| next());
            TimeLoop::new(ss, twelfth.element).unwrap()
        };
        check::<16>(&dense, false);
        // Rows of every length from 0 to 7 (row i has i entries): each group of
        // `SparseRows`, the long rows included.
        let staircase = {
            let mut next = crate::ode::uniform_sequence(0x1234_5678_9abc_def1);
            let a = nalgebra::DMatrix::from_fn(8, 8, |i, j| if j < i { next() } else { 0.0 });
            let b = nalgebra::DVector::from_fn(8, |_, _| next());
            let c = nalgebra::DVector::from_fn(8, |i, _| if i % 3 == 0 { next() } else { 0.0 });
            TimeLoop::new(StateSpace::new(a, b, c, 0.0).unwrap(), twelfth.element).unwrap()
        };
        let model = Model::<16>::new(&staircase);
        match &model.ax {
            AxForm::Sparse(r) => {
                let groups = [r.r0.len(), r.r1.len(), r.r2.len(), r.r3.len(), r.r4.len()];
                assert_eq!((groups, r.long.len(), r.e.len()), ([1; 5], 3, 3));
            }
            AxForm::Columns(_) => panic!("the staircase is sparse"),
        }
        check::<16>(&staircase, true);
        let tf = crate::tf::Tf::new(
            crate::poly::Poly::new(vec![10.0]),
            crate::poly::Poly::new(vec![0.0, 2.0, 3.0, 1.0]),
        )
        .unwrap();
        let sat = StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 1.0,
        };
        let small = TimeLoop::new(
            StateSpace::from_tf(&tf).unwrap(),
            Element::Static { element: sat },
        )
        .unwrap();
        check::<8>(&small, false);
        // Beyond `SMALL` the same sparse loop takes the rows: 5 states, 7 nonzero entries.
        let tf5 = crate::tf::Tf::new(
            crate::poly::Poly::new(vec![10.0]),
            crate::poly::Poly::new(vec![0.0, 2.0, 3.0, 1.0, 0.5, 0.1]),
        )
        .unwrap();
        let five = TimeLoop::new(
            StateSpace::from_tf(&tf5).unwrap(),
            Element::Static { element: sat },
        )
        .unwrap();
        check::<8>(&five, true);
    }
}
