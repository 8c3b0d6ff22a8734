//! The exact monodromy matrix of the general loop: variational equations beside the state,
//! saltation matrices at every event, and the derivative of the Poincaré section's event map.
//!
//! # Method
//!
//! A run of the return map (see [`crate::time::orbit`]) is recorded as its pieces: intervals
//! `[t0, t1]` of one mode with the dense output of the state. Along the pieces the fundamental
//! matrix `Phi` (in the active coordinates: the `n` linear states, then the element states) solves
//! the variational equation `Phi' = J_m(y(t)) Phi`, `Phi(0) = I`, with `J_m` the Jacobian of the
//! mode's vector field `f_m`:
//!
//! - **Piecewise-linear modes** (saturation, dead zone, relays, backlash, rate limiter, the engine
//!   with `u = beta`, and the engine on a stop): `J_m` is constant, and `Phi` over a whole mode
//!   interval of length `dt` is `exp(J_m dt)` (one matrix exponential per interval, exact).
//! - **Smooth nonlinear modes** (`u = sin(beta)` with the engine free, the sine element): the
//!   sixth-order Magnus step of Blanes, Casas & Ros on each dense-output step (and sub-steps of
//!   at most [`MAGNUS_STEP`] s), with `J` at the three Gauss–Legendre nodes taken on the
//!   interpolant and `Phi <- exp(Omega) Phi` (`Omega` as in `magnus6`). It is exact when `J` is
//!   constant and of order `h^7` per step otherwise.
//!
//! At an event with surface `h(y) = 0` (gradient `n`), reset `y+ = R(y-)` (Jacobian `R_y`),
//! vector fields `f-` before and `f+ = f(y+)` after, the fundamental matrix jumps by the
//! saltation matrix (Aizerman & Gantmakher 1958; Leine & Nijmeijer 2004, eq. (3.63);
//! di Bernardo et al. 2008, sec. 2.5):
//!
//! ```text
//! S = R_y + (f+ - R_y f-) n^T / (n^T f-),    Phi(t+) = S Phi(t-).
//! ```
//!
//! Without a reset (`R_y = I`) this is `S = I + (f+ - f-) n^T / (n^T f-)`. The events of
//! [`crate::time::element`] give:
//!
//! | event | `h` | `R_y` |
//! |-------|-----|-------|
//! | saturation / dead-zone breakpoint, relay switch | `e -+ d` (`n = -C`) | `I` |
//! | hysteresis switch | `e -+ h` | `I` with the level's row zero (the level is set to `+-M`) |
//! | backlash engaged to free | `e'` of the engaged mode | the held output's row: `d u / d y` of the engaged mode |
//! | backlash free to engaged | `k (e -+ b) - u` | `I` |
//! | rate limiter tracking to slewing | `e' -+ rate` | the output's row: `-C` (`u = e`) |
//! | rate limiter slewing to tracking | `e - u` | `I` |
//! | engine impact or touch (arrival at a stop) | `beta -+ beta_l` | `I` with the rows of `beta, beta'` zero |
//! | engine release (end of a dwell), or a dwell from rest | drive `beta_c -+ beta_l` | `S = I`: both fields agree there |
//!
//! After an impact the rows of `beta` and `beta'` of `S` vanish (`f+` has no engine motion), and
//! they stay zero during the dwell (`J` has zero rows there): the dwell forgets the engine's
//! perturbations, which is the collapse of [`crate::hybrid`]'s "collapsed maps". A start at rest
//! on a stop takes `Phi(0) = I` with those two columns zero (a perturbation that keeps the engine
//! in the admissible set returns to the stop at once; its effect is of higher order).
//!
//! At the section `g(y) = e'(y) = 0` reached at the return time `T(y0)`, the derivative of the
//! return map `P(y0) = y(T(y0))` is the projection along the flow (the event-map derivative):
//!
//! ```text
//! DP = (I - f(T) g_y^T / (g_y^T f(T))) Phi(T).
//! ```
//!
//! When the crossing is a jump of `e'` at an event (a relay switch with `C B != 0`), the return
//! time is that of the event and `DP = Phi(T+) - f+ n^T Phi(T-) / (n^T f-)`.
//!
//! # Hazards
//!
//! - **Grazing.** At a tangential event `n^T f- -> 0` and `S` is unbounded (the return map has a
//!   square-root singularity there, Nordmark 1991); `|n^T f-|` below `1e-12` of its scale is an
//!   [`Error::Numerical`] naming the event.
//! - **Sliding** is not handled (the drivers refuse it).
//! - The exponential of `J dt` is computed by scaling and squaring with a Padé approximant
//!   (Higham 2005), backward stable to unit roundoff, in coordinates scaled by the ranges of the
//!   states over the run (a diagonal similarity by powers of two, exact): there the Magnus
//!   exponents of the paper's loop have 1-norms of 0.1 to 0.2 (about 20 unscaled); the modes here
//!   have `|J| dt` of order 10 at most, well within its accuracy.
//! - The accuracy of `Phi` is that of the dense output (about `rtol`) in the piecewise-linear
//!   modes, plus the Magnus error in the smooth ones (located flip and Neimark–Sacker points
//!   move by less than 1e-8 relative in the gain, see [`MAGNUS_STEP`]).
//!
//! # References
//!
//! - R. I. Leine, H. Nijmeijer, *Dynamics and Bifurcations of Non-Smooth Mechanical Systems*,
//!   Springer 2004, ch. 3 (saltation matrix, eq. (3.63)).
//! - M. di Bernardo, C. J. Budd, A. R. Champneys, P. Kowalczyk, *Piecewise-smooth Dynamical
//!   Systems*, Springer 2008, sec. 2.5 and ch. 6.
//! - A. Iserles, S. P. Nørsett, On the solution of linear differential equations in Lie groups,
//!   Phil. Trans. R. Soc. A 357 (1999) (Magnus methods).
//! - S. Blanes, F. Casas, J. Ros, Improved high order integrators based on the Magnus expansion,
//!   BIT 40 (2000) 434-450; S. Blanes, F. Casas, J. A. Oteo, J. Ros, The Magnus expansion and
//!   some of its applications, Phys. Rep. 470 (2009) 151-238 (the sixth-order step).
//! - N. J. Higham, The scaling and squaring method for the matrix exponential revisited, SIAM
//!   J. Matrix Anal. Appl. 26 (2005) (the exponential).
//! - A. B. Nordmark, Non-periodic motion caused by grazing incidence in an impact oscillator,
//!   J. Sound Vib. 145 (1991).

// Exact comparisons are intended: the drivers put states exactly on stops and surfaces.
#![allow(clippy::float_cmp)]

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::hybrid::Mode;
use crate::nonlinearity::{Coupling, Element};
use crate::ode::DenseStep;
use crate::statics::StaticNonlinearity;
use crate::time::element::{ElementMode, Model};

/// Largest Magnus sub-step in the smooth nonlinear modes, s (the sixth-order step of the module docs).
///
/// Measured on the 40 exact curves of `dfstab report --exact` against a fourth-order run with
/// 0.01 s sub-steps (whose own error is about 1e-9 in the gain): every flip and Neimark–Sacker
/// point lies within 1e-8 relative in the gain at 0.05 s, where five do not at 0.07 s. The
/// fourth-order step this replaced needed 0.02 s and was then off by 1e-8 to 6e-8.
pub const MAGNUS_STEP: f64 = 0.05;

/// One recorded piece of a run: a mode on `[t0, t1]` with the step's dense output.
#[derive(Clone, Copy)]
pub(crate) struct Rec<const N: usize> {
    pub(crate) t0: f64,
    pub(crate) t1: f64,
    pub(crate) mode: ElementMode,
    pub(crate) step: DenseStep<N>,
}

/// A vector of the active coordinates in the first `k` entries of a capacity-`N` array (the rest
/// zero).
type Vect<const N: usize> = [f64; N];

/// A `k x k` matrix (`k <= N`) on the stack, in the active coordinates: the monodromy is a product
/// of some hundred small matrices per return, and heap matrices spent most of their time in the
/// allocator. Column-major (`col[j][i]` is row `i`, column `j`); every entry outside the leading
/// `k x k` block is zero, so the innermost loops may run over the whole fixed-length column
/// (vectorised) without changing the result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Mat<const N: usize> {
    k: usize,
    col: [[f64; N]; N],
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
    fn scale_entries(&mut self, f: &[[f64; N]; N]) {
        for (c, g) in self.col.iter_mut().zip(f).take(self.k) {
            for i in 0..N {
                c[i] *= g[i];
            }
        }
    }

    /// `self += s I`.
    fn add_identity(&mut self, s: f64) {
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
    fn mul_vec(&self, v: &Vect<N>) -> Vect<N> {
        let mut out = [0.0; N];
        for (c, &s) in self.col.iter().zip(v).take(self.k) {
            for i in 0..N {
                out[i] += c[i] * s;
            }
        }
        out
    }

    /// `v^T self` (as a vector).
    fn vec_mul(&self, v: &Vect<N>) -> Vect<N> {
        let mut out = [0.0; N];
        for (o, c) in out.iter_mut().zip(&self.col).take(self.k) {
            *o = dot(c, v);
        }
        out
    }

    /// `self += s u v^T`.
    fn add_outer(&mut self, s: f64, u: &Vect<N>, v: &Vect<N>) {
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
    fn solve(&self, b: &Self) -> Option<Self> {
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

    fn to_dmatrix(self) -> DMatrix<f64> {
        DMatrix::from_fn(self.k, self.k, |i, j| self.col[j][i])
    }
}

#[inline]
fn dot<const N: usize>(a: &Vect<N>, b: &Vect<N>) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm<const N: usize>(a: &Vect<N>) -> f64 {
    dot(a, a).sqrt()
}

/// The active coordinates of a capacity-`N` state: `n` linear states, then `m` element states,
/// as vectors and matrices of capacity `M >= n + m` (see [`return_jacobian`]).
struct Coords<'a, const N: usize, const M: usize> {
    model: &'a Model<N>,
    k: usize,
}

impl<'a, const N: usize, const M: usize> Coords<'a, N, M> {
    fn new(model: &'a Model<N>) -> Self {
        Self {
            model,
            k: model.n + model.m,
        }
    }
    fn vec(&self, y: &[f64; N]) -> Vect<M> {
        let mut v = [0.0; M];
        for (d, i) in v.iter_mut().zip(self.model.active()) {
            *d = y[i];
        }
        v
    }
    /// `-C` in the active coordinates (the gradient of `e`).
    fn grad_e(&self) -> Vect<M> {
        let mut g = [0.0; M];
        for (gi, ci) in g.iter_mut().zip(&self.model.c) {
            *gi = -ci;
        }
        g
    }
    /// The gradient of `e' = -C A x - C B u` in `mode`.
    fn grad_edot(&self, mode: ElementMode, y: &[f64; N]) -> Vect<M> {
        let m = self.model;
        let (ue, us) = output_partials(m, mode, y);
        let mut g = [0.0; M];
        for ((gi, ca), c) in g.iter_mut().zip(&m.ca).zip(&m.c) {
            *gi = ca - m.cb * ue * c;
        }
        for (j, d) in us.iter().enumerate().take(m.m) {
            g[m.n + j] = m.cb * d;
        }
        g
    }
}
/// `(du/de, [du/ds0, du/ds1])` of the element output in `mode`.
fn output_partials<const N: usize>(
    m: &Model<N>,
    mode: ElementMode,
    y: &[f64; N],
) -> (f64, [f64; 2]) {
    use ElementMode as M;
    match (m.element, mode) {
        (Element::Static { element }, mode) => match (element, mode) {
            (StaticNonlinearity::Saturation { slope, .. }, M::Inner) => (slope, [0.0; 2]),
            (StaticNonlinearity::Saturation { .. }, _) => (0.0, [0.0; 2]),
            (StaticNonlinearity::DeadZone { slope, .. }, M::Upper | M::Lower) => (slope, [0.0; 2]),
            (StaticNonlinearity::DeadZone { .. }, _) => (0.0, [0.0; 2]),
            (StaticNonlinearity::Relay { .. } | StaticNonlinearity::RelayHysteresis { .. }, _) => {
                (0.0, [0.0; 2])
            }
            (StaticNonlinearity::Backlash { slope, .. }, M::EngagedUp | M::EngagedDown) => {
                (slope, [0.0; 2])
            }
            (StaticNonlinearity::Backlash { .. }, _) => (0.0, [1.0, 0.0]),
            (StaticNonlinearity::Sine, _) => (m.e(y).cos(), [0.0; 2]),
            (other, mode) => (crate::time::shapes::slope(&other, mode, m.e(y)), [0.0; 2]),
        },
        (Element::RateLimit { .. }, M::Tracking) => (1.0, [0.0; 2]),
        (Element::RateLimit { .. }, _) => (0.0, [1.0, 0.0]),
        (Element::Engine { coupling, .. }, _) => match coupling {
            Coupling::Sine => (0.0, [y[N - 2].cos(), 0.0]),
            Coupling::Identity => (0.0, [1.0, 0.0]),
        },
    }
}

/// Whether the Jacobian of `mode` is constant (the mode's field is affine).
fn affine<const N: usize>(m: &Model<N>, mode: ElementMode) -> bool {
    !matches!(
        (m.element, mode),
        (
            Element::Static {
                element: StaticNonlinearity::Sine | StaticNonlinearity::Polynomial { .. },
            },
            _,
        ) | (
            Element::Engine {
                coupling: Coupling::Sine,
                ..
            },
            ElementMode::Engine(Mode::Free),
        )
    )
}

/// The Jacobian of the vector field of `mode` at `y`, in the active coordinates.
fn jacobian<const N: usize, const M: usize>(
    m: &Model<N>,
    mode: ElementMode,
    y: &[f64; N],
) -> Mat<M> {
    let (n, k) = (m.n, m.n + m.m);
    let mut j = Mat::zeros(k);
    let (ue, us) = output_partials(m, mode, y);
    // Linear rows: A x + B u(e, s).
    for r in 0..n {
        for c in 0..n {
            j.set(r, c, m.a[r * n + c] - m.b[r] * ue * m.c[c]);
        }
        for (q, d) in us.iter().enumerate().take(m.m) {
            j.set(r, n + q, m.b[r] * d);
        }
    }
    // The gradient of e' in this mode (row vector over x and s).
    let edot = |j: &mut Mat<M>, row: usize, scale: f64| {
        for c in 0..n {
            j.set(row, c, scale * (m.ca[c] - m.cb * ue * m.c[c]));
        }
        for (q, d) in us.iter().enumerate().take(m.m) {
            j.set(row, n + q, scale * m.cb * d);
        }
    };
    match (m.element, mode) {
        (
            Element::Static {
                element: StaticNonlinearity::Backlash { slope, .. },
            },
            ElementMode::EngagedUp | ElementMode::EngagedDown,
        ) => edot(&mut j, n, slope),
        (Element::RateLimit { .. }, ElementMode::Tracking) => edot(&mut j, n, 1.0),
        (Element::Engine { wn, xi, .. }, ElementMode::Engine(Mode::Free)) => {
            j.set(n, n + 1, 1.0);
            for c in 0..n {
                j.set(n + 1, c, -wn * wn * m.c[c]);
            }
            j.set(n + 1, n, -wn * wn);
            j.set(n + 1, n + 1, -2.0 * xi * wn);
        }
        _ => {}
    }
    j
}

/// The surface normal and reset Jacobian of the event from `from` to `to` at `y-`, or `None`
/// when the two fields agree there (the saltation matrix is `I`).
fn event<const N: usize, const M: usize>(
    c: &Coords<N, M>,
    from: ElementMode,
    to: ElementMode,
    ym: &[f64; N],
) -> Option<(Vect<M>, Mat<M>)> {
    use ElementMode as Em;
    let m = c.model;
    let (n, k) = (m.n, c.k);
    let id = Mat::identity(k);
    match m.element {
        Element::Engine { .. } => match (from, to) {
            (Em::Engine(Mode::Free), Em::Engine(_)) => {
                if ym[N - 1] == 0.0 {
                    // A dwell from rest (the drive turned outward): the fields agree.
                    return None;
                }
                let mut nv = [0.0; M];
                nv[n] = 1.0;
                let mut r = id;
                r.set(n, n, 0.0);
                r.set(n + 1, n + 1, 0.0);
                Some((nv, r))
            }
            _ => None,
        },
        Element::Static { element } => match element {
            StaticNonlinearity::Saturation { .. }
            | StaticNonlinearity::DeadZone { .. }
            | StaticNonlinearity::Relay { .. } => Some((c.grad_e(), id)),
            StaticNonlinearity::RelayHysteresis { .. } => {
                let mut r = id;
                r.set(n, n, 0.0);
                Some((c.grad_e(), r))
            }
            StaticNonlinearity::Backlash { slope, .. } => match from {
                Em::EngagedUp | Em::EngagedDown => {
                    let mut r = id;
                    r.set(n, n, 0.0);
                    for q in 0..n {
                        r.set(n, q, -slope * m.c[q]);
                    }
                    Some((c.grad_edot(from, ym), r))
                }
                _ => {
                    let mut nv = c.grad_e();
                    for x in nv.iter_mut() {
                        *x *= slope;
                    }
                    nv[n] = -1.0;
                    Some((nv, id))
                }
            },
            StaticNonlinearity::Sine | StaticNonlinearity::Polynomial { .. } => None,
            _ => Some((c.grad_e(), id)),
        },
        Element::RateLimit { .. } => match from {
            Em::Tracking => {
                let mut r = id;
                r.set(n, n, 0.0);
                for q in 0..n {
                    r.set(n, q, -m.c[q]);
                }
                Some((c.grad_edot(from, ym), r))
            }
            _ => {
                let mut nv = c.grad_e();
                nv[n] = -1.0;
                Some((nv, id))
            }
        },
    }
}

/// The saltation matrix `S = R_y + (f+ - R_y f-) n^T / (n^T f-)` (see the module docs), with
/// `n^T f-` returned for the event-map derivative.
fn saltation<const N: usize>(
    nv: &Vect<N>,
    r: &Mat<N>,
    fm: &Vect<N>,
    fp: &Vect<N>,
    t: f64,
) -> Result<(Mat<N>, f64)> {
    let nf = dot(nv, fm);
    let scale = norm(nv) * norm(fm);
    if nf.abs() <= 1e-12 * scale || !nf.is_finite() {
        return Err(Error::Numerical {
            what: "exact monodromy",
            detail: format!(
                "grazing event at t = {t}: the flow is tangent to the event surface (n^T f = {nf:.2e}), \
                 the saltation matrix is unbounded"
            ),
        });
    }
    let rf = r.mul_vec(fm);
    let d: Vect<N> = std::array::from_fn(|i| fp[i] - rf[i]);
    let mut s = *r;
    s.add_outer(1.0 / nf, &d, nv);
    Ok((s, nf))
}

/// The coefficients `b_0..b_m` of the diagonal Padé approximants `r_m = q_m(-A)^-1 q_m(A)` of
/// `exp` used by [`expm`] (Higham 2005, eq. (2.2) and table 2.3).
const PADE3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
const PADE5: [f64; 6] = [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0];
const PADE7: [f64; 8] = [
    17_297_280.0,
    8_648_640.0,
    1_995_840.0,
    277_200.0,
    25_200.0,
    1_512.0,
    56.0,
    1.0,
];
const PADE9: [f64; 10] = [
    17_643_225_600.0,
    8_821_612_800.0,
    2_075_673_600.0,
    302_702_400.0,
    30_270_240.0,
    2_162_160.0,
    110_880.0,
    3_960.0,
    90.0,
    1.0,
];
const PADE13: [f64; 14] = [
    64_764_752_532_480_000.0,
    32_382_376_266_240_000.0,
    7_771_770_303_897_600.0,
    1_187_353_796_428_800.0,
    129_060_195_264_000.0,
    10_559_470_521_600.0,
    670_442_572_800.0,
    33_522_128_640.0,
    1_323_241_920.0,
    40_840_800.0,
    960_960.0,
    16_380.0,
    182.0,
    1.0,
];

/// The largest 1-norms for which the Padé approximants of degree 3, 5, 7, 9 and 13 give `exp` to
/// unit roundoff in backward error (Higham 2005, table 2.3, `theta_m`).
const THETA: [f64; 5] = [
    1.495_585_217_958_292e-2,
    2.539_398_330_063_23e-1,
    9.504_178_996_162_932e-1,
    2.097_847_961_257_068,
    5.371_920_351_148_152,
];

/// The commutator `[a, b] = a b - b a`.
fn commutator<const N: usize>(a: &Mat<N>, b: &Mat<N>) -> Mat<N> {
    let mut c = a.mul(b);
    c.axpy(-1.0, &b.mul(a));
    c
}

/// The exponent `Omega` of one sixth-order Magnus step of length `h` for `Phi' = J(t) Phi`, with
/// `j(c)` the Jacobian at `t0 + c h`: three-point Gauss–Legendre nodes
/// `c = 1/2 - sqrt(15)/10, 1/2, 1/2 + sqrt(15)/10` and the scheme of Blanes, Casas & Ros (2000),
/// in the form of Blanes, Casas, Oteo & Ros (2009, eq. 253): with `A_i = h J(c_i)`,
///
/// ```text
/// a1 = A2,  a2 = sqrt(15)/3 (A3 - A1),  a3 = 10/3 (A3 - 2 A2 + A1),
/// C1 = [a1, a2],  C2 = -1/60 [a1, 2 a3 + C1],
/// Omega = a1 + a3/12 + 1/240 [-20 a1 - a3 + C1, a2 + C2].
/// ```
///
/// Its local error is `O(h^7)`; the fourth-order step it replaced (two nodes, one commutator)
/// needed two and a half times the steps for the same accuracy of the multipliers (see
/// [`MAGNUS_STEP`]). For the engine the differences `A3 - A1` and `A3 - 2 A2 + A1` have one
/// non-zero column (only `cos(beta)` varies), so `C1` costs little.
fn magnus6<const N: usize>(h: f64, j: impl Fn(f64) -> Mat<N>) -> Mat<N> {
    let r = 15f64.sqrt() / 10.0;
    let (j1, j2, j3) = (j(0.5 - r), j(0.5), j(0.5 + r));
    let a1 = j2.scaled(h);
    let mut a2 = j3;
    a2.axpy(-1.0, &j1);
    let a2 = a2.scaled(h * 15f64.sqrt() / 3.0);
    let mut a3 = j3;
    a3.axpy(-2.0, &j2);
    a3.axpy(1.0, &j1);
    let a3 = a3.scaled(h * 10.0 / 3.0);
    let c1 = commutator(&a1, &a2);
    let mut inner = a3.scaled(2.0);
    inner.axpy(1.0, &c1);
    let c2 = commutator(&a1, &inner).scaled(-1.0 / 60.0);
    let mut left = a1.scaled(-20.0);
    left.axpy(-1.0, &a3);
    left.axpy(1.0, &c1);
    let mut right = a2;
    right.axpy(1.0, &c2);
    let mut omega = a1;
    omega.axpy(1.0 / 12.0, &a3);
    omega.axpy(1.0 / 240.0, &commutator(&left, &right));
    omega
}

/// The matrix exponential by scaling and squaring with a diagonal Padé approximant of degree 3,
/// 5, 7, 9 or 13 chosen by the 1-norm (Higham 2005, algorithm 2.3, as in MATLAB's and SciPy's
/// `expm`): backward error at unit roundoff. A Magnus step needs degree 5 or 7 (three or four
/// matrix products and one solve), where the Taylor polynomial of degree 16 it replaces
/// (`expm_taylor` in the tests, kept as the oracle) took sixteen products and a few squarings.
///
/// # References
///
/// N. J. Higham, The scaling and squaring method for the matrix exponential revisited, SIAM J.
/// Matrix Anal. Appl. 26 (2005) 1179-1193.
pub(crate) fn expm<const N: usize>(a: &Mat<N>) -> Mat<N> {
    let norm = a.norm1();
    let k = a.k;
    // q_m(+-A) = V +- U with U the odd and V the even part; r_m = (V - U)^-1 (V + U).
    let pade = |u: Mat<N>, v: Mat<N>| -> Mat<N> {
        let mut num = v;
        num.axpy(1.0, &u);
        let mut den = v;
        den.axpy(-1.0, &u);
        // The denominator is regular for these norms (its eigenvalues are near b_0 > 0); a
        // non-finite input gives a non-finite result, which the callers' checks catch.
        den.solve(&num).unwrap_or_else(|| {
            let mut m = Mat::zeros(k);
            for c in m.col.iter_mut().take(k) {
                c[..k].fill(f64::NAN);
            }
            m
        })
    };
    // Degrees 3 to 9: U = A sum b_{2i+1} A^{2i}, V = sum b_{2i} A^{2i}.
    let low = |b: &[f64], a: &Mat<N>| -> Mat<N> {
        let a2 = a.mul(a);
        let mut pw = a2;
        let (mut u, mut v) = (Mat::zeros(k), Mat::zeros(k));
        u.add_identity(b[1]);
        v.add_identity(b[0]);
        for i in 1..b.len() / 2 {
            pw = if i == 1 { a2 } else { pw.mul(&a2) };
            u.axpy(b[2 * i + 1], &pw);
            v.axpy(b[2 * i], &pw);
        }
        pade(a.mul(&u), v)
    };
    for (&theta, b) in THETA.iter().zip([&PADE3[..], &PADE5, &PADE7, &PADE9]) {
        if norm <= theta {
            return low(b, a);
        }
    }
    let s = if norm > THETA[4] {
        (norm / THETA[4]).log2().ceil().max(0.0) as i32
    } else {
        0
    };
    let a = a.scaled(2f64.powi(-s));
    let b = &PADE13;
    let a2 = a.mul(&a);
    let a4 = a2.mul(&a2);
    let a6 = a4.mul(&a2);
    // Higham's evaluation of the degree-13 parts, odd (j = 1; U is A times it) and even (j = 0):
    // A6 (b[12+j] A6 + b[10+j] A4 + b[8+j] A2) + b[6+j] A6 + b[4+j] A4 + b[2+j] A2 + b[j] I.
    let part = |j: usize| -> Mat<N> {
        let mut inner = a6.scaled(b[12 + j]);
        inner.axpy(b[10 + j], &a4);
        inner.axpy(b[8 + j], &a2);
        let mut p = a6.mul(&inner);
        p.axpy(b[6 + j], &a6);
        p.axpy(b[4 + j], &a4);
        p.axpy(b[2 + j], &a2);
        p.add_identity(b[j]);
        p
    };
    let u = a.mul(&part(1));
    let mut r = pade(u, part(0));
    for _ in 0..s {
        r = r.mul(&r);
    }
    r
}

/// Diagonal similarity scales `d` of the active coordinates: the largest magnitude of each over
/// the recorded run, rounded to a power of two (so that scaling by them is exact), 1 for a
/// coordinate that stays 0.
fn balance<const N: usize, const M: usize>(model: &Model<N>, pieces: &[Rec<N>]) -> Vect<M> {
    let mut d = [0.0f64; M];
    for p in pieces {
        for (dj, i) in d.iter_mut().zip(model.active()) {
            *dj = dj.max(p.step.y0[i].abs()).max(p.step.y1[i].abs());
        }
    }
    for x in d.iter_mut() {
        *x = if x.is_finite() && *x > 1e-250 && *x < 1e250 {
            2f64.powi(x.log2().round() as i32)
        } else {
            1.0
        };
    }
    d
}

/// The entrywise factors of a diagonal similarity `D = diag(d)`: `to[j][i] = d_j / d_i` (for
/// `D^-1 A D`) and `from[j][i] = d_i / d_j` (back); exact, the `d_i` being powers of two.
struct Balance<const N: usize> {
    to: [[f64; N]; N],
    from: [[f64; N]; N],
}

impl<const N: usize> Balance<N> {
    fn new(d: &Vect<N>, k: usize) -> Self {
        let mut b = Self {
            to: [[0.0; N]; N],
            from: [[0.0; N]; N],
        };
        for j in 0..k {
            for i in 0..k {
                b.to[j][i] = d[j] / d[i];
                b.from[j][i] = d[i] / d[j];
            }
        }
        b
    }

    /// `exp(A) = D exp(D^-1 A D) D^-1`: in coordinates scaled by their ranges the Magnus
    /// exponents of the paper's loop have 1-norms of 0.1 to 0.2 instead of about 20, which takes a
    /// lower Padé degree, no squarings, and less rounding.
    fn expm(&self, a: &Mat<N>) -> Mat<N> {
        let mut b = *a;
        b.scale_entries(&self.to);
        let mut e = expm(&b);
        e.scale_entries(&self.from);
        e
    }
}

/// The exact derivative of the return map over the recorded `pieces` of a run from their first
/// start to the section crossing at time `t` (state `end` there), in the active coordinates
/// (`n + m` square; see the module docs).
///
/// The matrices are held at the smallest capacity of 5, 8 or `N` that has the `n + m` active
/// coordinates, not at the state's capacity `N`: the paper's loop (`n + m = 5` in a capacity-8
/// state) then multiplies 5-entry columns and copies 25-entry matrices instead of 64. The entries
/// beyond the active block are zero at every capacity, so the result is the same to the bit.
pub(crate) fn return_jacobian<const N: usize>(
    model: &Model<N>,
    pieces: &[Rec<N>],
    t: f64,
    end: &[f64; N],
) -> Result<DMatrix<f64>> {
    match model.n + model.m {
        k if k <= 5 && N > 5 => return_jacobian_in::<N, 5>(model, pieces, t, end),
        k if k <= 8 && N > 8 => return_jacobian_in::<N, 8>(model, pieces, t, end),
        _ => return_jacobian_in::<N, N>(model, pieces, t, end),
    }
}

/// [`return_jacobian`] with matrices of capacity `M >= n + m`.
fn return_jacobian_in<const N: usize, const M: usize>(
    model: &Model<N>,
    pieces: &[Rec<N>],
    t: f64,
    end: &[f64; N],
) -> Result<DMatrix<f64>> {
    let c = Coords::<N, M>::new(model);
    let k = c.k;
    let n = model.n;
    let mut phi = Mat::<M>::identity(k);
    let bal = Balance::new(&balance::<N, M>(model, pieces), k);
    let Some(first) = pieces.first() else {
        return Err(Error::Numerical {
            what: "exact monodromy",
            detail: "no recorded motion".into(),
        });
    };
    if matches!(
        first.mode,
        ElementMode::Engine(Mode::OnUpperStop | Mode::OnLowerStop)
    ) {
        for r in 0..k {
            phi.set(r, n, 0.0);
            phi.set(r, n + 1, 0.0);
        }
    }
    // Time accumulated in the current affine mode, not yet applied.
    let mut pending = 0.0;
    let mut pending_j: Option<Mat<M>> = None;
    let flush = |phi: &mut Mat<M>, pending: &mut f64, pj: &mut Option<Mat<M>>| {
        if let Some(j) = pj.take() {
            if *pending > 0.0 {
                *phi = bal.expm(&j.scaled(*pending)).mul(phi);
            }
        }
        *pending = 0.0;
    };
    // The last event: (time, n, n^T f-, n^T Phi before it).
    let mut last_event: Option<(f64, f64, Vect<M>)> = None;
    let mut prev: Option<&Rec<N>> = None;
    for p in pieces {
        if p.t0 >= t {
            break;
        }
        if let Some(q) = prev {
            let cut = q.t1 < q.step.t1;
            let ym = if cut { q.step.eval(q.t1) } else { q.step.y1 };
            let yp = p.step.y0;
            let jump = model
                .active()
                .any(|i| (ym[i] - yp[i]).abs() > 1e-12 * (1.0 + ym[i].abs()));
            if cut || q.mode != p.mode || jump {
                flush(&mut phi, &mut pending, &mut pending_j);
                if let Some((nv, r)) = event(&c, q.mode, p.mode, &ym) {
                    let fm = c.vec(&model.flow(q.mode, &ym));
                    let fp = c.vec(&model.flow(p.mode, &yp));
                    let (s, nf) = saltation(&nv, &r, &fm, &fp, p.t0)?;
                    last_event = Some((p.t0, nf, phi.vec_mul(&nv)));
                    phi = s.mul(&phi);
                }
            }
        }
        prev = Some(p);
        let t1 = p.t1.min(t);
        if t1 <= p.t0 {
            continue;
        }
        if affine(model, p.mode) {
            if pending_j.is_none() {
                pending_j = Some(jacobian(model, p.mode, &p.step.y0));
            }
            pending += t1 - p.t0;
        } else {
            flush(&mut phi, &mut pending, &mut pending_j);
            let subs = ((t1 - p.t0) / MAGNUS_STEP).ceil().max(1.0) as usize;
            let h = (t1 - p.t0) / subs as f64;
            for q in 0..subs {
                let ta = p.t0 + q as f64 * h;
                let omega = magnus6(h, |c| jacobian(model, p.mode, &p.step.eval(ta + c * h)));
                phi = bal.expm(&omega).mul(&phi);
            }
        }
    }
    flush(&mut phi, &mut pending, &mut pending_j);
    let last_mode = prev.map_or(first.mode, |p| p.mode);
    // The crossing is a jump of e' at an event: the return time is the event's.
    if let Some((te, nf, n_phi)) = &last_event {
        if *te == t {
            let fp = c.vec(&model.flow(last_mode, end));
            phi.add_outer(-1.0 / *nf, &fp, n_phi);
            return Ok(phi.to_dmatrix());
        }
    }
    let f = c.vec(&model.flow(last_mode, end));
    let g = c.grad_edot(last_mode, end);
    let gf = dot(&g, &f);
    if gf.abs() <= 1e-14 * norm(&g) * norm(&f) || !gf.is_finite() {
        return Err(Error::Numerical {
            what: "exact monodromy",
            detail: format!(
                "the flow is tangent to the section e' = 0 at t = {t} (g^T f = {gf:.2e})"
            ),
        });
    }
    let g_phi = phi.vec_mul(&g);
    phi.add_outer(-1.0 / gf, &f, &g_phi);
    Ok(phi.to_dmatrix())
}

#[cfg(test)]
mod tests {
    use super::{expm, magnus6, return_jacobian_in, Mat, Rec};
    use crate::feedback::Loop;
    use crate::nonlinearity::Element;
    use crate::poly::Poly;
    use crate::statics::StaticNonlinearity;
    use crate::tf::Tf;
    use crate::time::element::{Model, Runner};
    use crate::time::TimeLoop;
    use nalgebra::DMatrix;

    /// The capacity of the monodromy's matrices does not change a bit of the result: the
    /// paper's engine loop (5 active coordinates in a capacity-8 state, 10 s with stop events at
    /// `beta_l = 45`) and a 3-state saturation loop, at matrix capacities 5, 6 and 8.
    #[test]
    fn matrix_capacity_leaves_every_bit() {
        fn pieces<const N: usize>(model: &Model<N>, y0: [f64; N], t_end: f64) -> Vec<Rec<N>> {
            let mut r = Runner::new(model, 0.0, y0, Default::default()).unwrap();
            let mut recs = Vec::new();
            r.run(t_end, |seg| {
                recs.push(Rec {
                    t0: seg.t0,
                    t1: seg.t1,
                    mode: seg.mode,
                    step: *seg.step,
                });
                crate::hybrid::Control::Continue
            })
            .unwrap();
            recs
        }
        fn check<const N: usize>(lp: &TimeLoop, y0: &[f64]) {
            let model = Model::<N>::new(lp);
            let recs = pieces(&model, model.pack(y0), 10.0);
            assert!(recs.windows(2).any(|w| w[0].mode != w[1].mode), "no event");
            let last = recs.last().unwrap();
            let (t, end) = (last.t1, last.step.y1);
            let m8 = return_jacobian_in::<N, 8>(&model, &recs, t, &end).unwrap();
            for m in [
                return_jacobian_in::<N, 5>(&model, &recs, t, &end).unwrap(),
                return_jacobian_in::<N, 6>(&model, &recs, t, &end).unwrap(),
            ] {
                assert_eq!(m.shape(), m8.shape());
                for (a, b) in m.iter().zip(m8.iter()) {
                    assert_eq!(a.to_bits(), b.to_bits(), "{a:e} vs {b:e}");
                }
            }
            assert!(m8.iter().all(|x| x.is_finite()) && m8.norm() > 0.0);
        }
        let vehicle = crate::vehicle::Vehicle::max_q();
        let paper = Loop::lester(&vehicle, 20.0, 35.0, 0.4, 2.0, 45.0)
            .unwrap()
            .time_loop()
            .unwrap();
        assert_eq!(paper.order() + paper.element_states(), 5);
        // The engine just short of the 45-degree stop and swinging onto it.
        check::<8>(&paper, &[0.0, 0.0, 0.0, 0.78, 1.0]);
        let tf = Tf::new(Poly::new(vec![10.0]), Poly::new(vec![0.0, 2.0, 3.0, 1.0])).unwrap();
        let sat = Element::Static {
            element: StaticNonlinearity::Saturation {
                slope: 1.0,
                breakpoint: 1.0,
            },
        };
        let sat = Loop::siso(&tf, sat, "k", 1.0).unwrap().time_loop().unwrap();
        check::<8>(&sat, &[3.0, 0.0, 0.0]);
    }

    /// The matrix exponential by scaling and squaring of a Taylor polynomial of degree 16
    /// (`|A| / 2^s <= 1/2`: truncation below `1e-19` relative): the slow, obvious form that
    /// [`expm`] replaced, kept as its oracle.
    pub(super) fn expm_taylor(a: &DMatrix<f64>) -> DMatrix<f64> {
        let k = a.nrows();
        let norm = a.iter().fold(0.0f64, |m, x| m.max(x.abs())) * k as f64;
        let mut s = 0i32;
        if norm > 0.5 {
            s = (norm / 0.5).log2().ceil() as i32;
        }
        let a = a / 2f64.powi(s);
        // Horner: I + A (I + A/2 (I + A/3 (...))).
        let mut p = DMatrix::identity(k, k);
        for j in (1..=16).rev() {
            p = DMatrix::identity(k, k) + (&a * p) / j as f64;
        }
        for _ in 0..s {
            p = &p * &p;
        }
        p
    }

    fn mat<const N: usize>(a: &DMatrix<f64>) -> Mat<N> {
        let mut m = Mat::zeros(a.nrows());
        for i in 0..a.nrows() {
            for j in 0..a.ncols() {
                m.set(i, j, a[(i, j)]);
            }
        }
        m
    }

    /// The exponential of a rotation generator is the rotation (checks the scaling and squaring).
    #[test]
    fn expm_of_a_rotation() {
        let w = 7.3;
        let a = DMatrix::from_row_slice(2, 2, &[0.0, w, -w, 0.0]);
        let e = expm(&mat::<8>(&a)).to_dmatrix();
        let r = DMatrix::from_row_slice(2, 2, &[w.cos(), w.sin(), -w.sin(), w.cos()]);
        assert!((e - r).amax() < 1e-13);
    }

    /// The Padé exponential against the Taylor oracle on random 5 x 5 and 14 x 14 matrices whose
    /// 1-norms span every degree (3, 5, 7, 9, 13) and the scaling (up to 80): agreement to 1e-13
    /// relative to the largest entry of the exponential. The padding of the capacity stays zero.
    #[test]
    fn pade_expm_matches_taylor() {
        let mut next = crate::ode::uniform_sequence(0x9e37_79b9_7f4a_7c15);
        let mut worst = 0.0f64;
        for (k, target) in [5usize, 14]
            .iter()
            .flat_map(|&k| [1e-3, 1e-2, 0.2, 0.8, 2.0, 5.0, 20.0, 80.0].map(|t| (k, t)))
        {
            let a = DMatrix::from_fn(k, k, |_, _| next());
            let n1 = a.column_iter().map(|c| c.abs().sum()).fold(0.0, f64::max);
            let a = a * (target / n1);
            let want = expm_taylor(&a);
            let got = expm(&mat::<16>(&a));
            let err = (got.to_dmatrix() - &want).amax() / want.amax();
            worst = worst.max(err);
            assert!(err < 1e-13, "k {k}, norm {target}: {err:e}");
            for j in 0..16 {
                for i in 0..16 {
                    if i >= k || j >= k {
                        assert_eq!(got.get(i, j), 0.0);
                    }
                }
            }
        }
        eprintln!("Padé vs Taylor expm: worst relative difference {worst:.2e}");
    }

    /// The sixth-order Magnus step on `Phi' = J(t) Phi` with a smooth, non-commuting `J(t)`
    /// against a tight DOP853 integration of the same equation: halving the step divides the
    /// error by about `2^6` (order six), and 20 steps over one unit of time are accurate to 1e-9.
    #[test]
    fn magnus6_is_of_order_six() {
        fn jm(t: f64) -> DMatrix<f64> {
            DMatrix::from_row_slice(
                3,
                3,
                &[
                    -0.3,
                    1.0 + 0.5 * (2.0 * t).sin(),
                    0.2,
                    -1.0,
                    -0.1 * t.cos(),
                    0.7 * (3.0 * t).cos(),
                    0.4 * t.sin(),
                    0.0,
                    -0.5 + 0.3 * (1.5 * t).cos(),
                ],
            )
        }
        struct Var;
        impl crate::ode::OdeSystem<9> for Var {
            fn rhs(&self, t: f64, y: &[f64; 9]) -> [f64; 9] {
                let phi = DMatrix::from_column_slice(3, 3, y);
                let d = jm(t) * phi;
                std::array::from_fn(|i| d[i])
            }
        }
        let mut id = [0.0; 9];
        for i in 0..3 {
            id[4 * i] = 1.0;
        }
        let settings = crate::ode::OdeSettings {
            rtol: 1e-14,
            atol: 1e-16,
            ..crate::ode::OdeSettings::default()
        };
        let mut ode = crate::ode::Dop853::new(&Var, 0.0, id, settings).unwrap();
        while ode.t() < 1.0 {
            ode.step(&Var, 1.0).unwrap();
        }
        let want = DMatrix::from_column_slice(3, 3, ode.y());
        let err = |n: usize| {
            let h = 1.0 / n as f64;
            let mut phi = Mat::<4>::identity(3);
            for q in 0..n {
                let t0 = q as f64 * h;
                let om = magnus6(h, |c| mat::<4>(&jm(t0 + c * h)));
                phi = expm(&om).mul(&phi);
            }
            (phi.to_dmatrix() - &want).amax()
        };
        let (e10, e20) = (err(10), err(20));
        let ratio = e10 / e20;
        eprintln!("Magnus 6: error {e10:.2e} (10 steps), {e20:.2e} (20 steps), ratio {ratio:.1}");
        assert!(e20 < 1e-9, "{e20:e}");
        assert!((48.0..80.0).contains(&ratio), "order ratio {ratio}");
    }

    /// The stack solve against nalgebra's LU.
    #[test]
    fn stack_solve_matches_lu() {
        let a = DMatrix::from_fn(6, 6, |i, j| {
            ((i * 7 + j * 3) % 11) as f64 - 5.0 + 0.1 * j as f64
        });
        let b = DMatrix::from_fn(6, 6, |i, j| (i as f64 - j as f64).sin());
        let want = a.clone().lu().solve(&b).unwrap();
        let got = mat::<8>(&a).solve(&mat::<8>(&b)).unwrap().to_dmatrix();
        assert!((got - want).amax() < 1e-12);
    }
}
