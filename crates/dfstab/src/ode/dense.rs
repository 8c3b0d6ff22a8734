//! Dense output: the order-7 interpolant of one accepted DOP853 step ([`DenseStep`]).

/// The interpolant of one accepted step: the order-7 continuous extension of DOP853.
///
/// `eval(t0) == y0` exactly; `eval(t1)` agrees with `y1` to rounding. Valid on `[t0, t1]` (it can be
/// evaluated slightly outside, with growing error).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseStep<const N: usize> {
    /// Start of the step.
    pub t0: f64,
    /// End of the step.
    pub t1: f64,
    /// State at `t0`.
    pub y0: [f64; N],
    /// State at `t1` (as computed by the step, not by the interpolant).
    pub y1: [f64; N],
    /// Interpolation coefficients (the `F` rows of the DOP853 dense output).
    pub(crate) coef: [[f64; N]; 7],
}

impl<const N: usize> DenseStep<N> {
    /// An empty step (all zeros) for [`Dop853::step_into`] to fill.
    pub(crate) fn zeroed() -> Self {
        DenseStep {
            t0: 0.0,
            t1: 0.0,
            y0: [0.0; N],
            y1: [0.0; N],
            coef: [[0.0; N]; 7],
        }
    }

    /// Step length `t1 - t0`.
    pub fn h(&self) -> f64 {
        self.t1 - self.t0
    }

    /// The interpolated state at `t`.
    pub fn eval(&self, t: f64) -> [f64; N] {
        let (x, x1) = self.abscissa(t);
        let mut y = [0.0; N];
        for (i, v) in y.iter_mut().enumerate() {
            *v = self.component_at(x, x1, i);
        }
        y
    }

    /// A rigorous enclosure `(lo, hi)` of component `i` of the interpolant over the step (and of the
    /// step-end state `y1`), up to rounding: with `x` and `1 - x` in `[0, 1]` the nested form is
    /// bounded by the sum of the coefficients' magnitudes. Cheap; used to skip event searches on
    /// steps that cannot reach an event surface.
    pub fn component_range(&self, i: usize) -> (f64, f64) {
        let r: f64 = self.coef.iter().map(|c| c[i].abs()).sum();
        let r = r * (1.0 + 8.0 * f64::EPSILON);
        let y0 = self.y0[i];
        let (lo, hi) = (y0 - r, y0 + r);
        (lo.min(self.y1[i]), hi.max(self.y1[i]))
    }

    /// One component of the interpolated state at `t` (cheaper than [`DenseStep::eval`]).
    #[inline]
    pub fn eval_component(&self, t: f64, i: usize) -> f64 {
        let (x, x1) = self.abscissa(t);
        self.component_at(x, x1, i)
    }

    /// Components `i` and `j` of the interpolated state at `t`, each bit for bit
    /// [`DenseStep::eval_component`] (the abscissa computed once).
    #[inline]
    pub fn eval_components(&self, t: f64, i: usize, j: usize) -> (f64, f64) {
        let (x, x1) = self.abscissa(t);
        (self.component_at(x, x1, i), self.component_at(x, x1, j))
    }

    /// The step's abscissa `x = (t - t0) / h` of `t` and `1 - x`.
    #[inline(always)]
    fn abscissa(&self, t: f64) -> (f64, f64) {
        let h = self.t1 - self.t0;
        let x = (t - self.t0) / h;
        (x, 1.0 - x)
    }

    /// Component `i` of the interpolant at the abscissa `(x, 1 - x)`.
    #[inline(always)]
    fn component_at(&self, x: f64, x1: f64, i: usize) -> f64 {
        let c = &self.coef;
        let mut v = c[6][i] * x;
        v = (v + c[5][i]) * x1;
        v = (v + c[4][i]) * x;
        v = (v + c[3][i]) * x1;
        v = (v + c[2][i]) * x;
        v = (v + c[1][i]) * x1;
        v = (v + c[0][i]) * x;
        self.y0[i] + v
    }
}
