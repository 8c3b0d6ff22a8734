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

mod expm;
mod mat;

pub(crate) use expm::expm;
use expm::magnus6;
use mat::{dot, Mat, Vect};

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
            k: model.n + model.m + model.pre,
        }
    }
    /// A matrix over the full state (rows) in the active coordinates.
    fn mat(&self, rows: &crate::time::chain::monodromy::Rows<N>) -> Mat<M> {
        let mut j = Mat::zeros(self.k);
        for (r, a) in self.model.active().enumerate() {
            for (c, b) in self.model.active().enumerate() {
                j.set(r, c, rows[a][b]);
            }
        }
        j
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
        if let Some((ch, cm)) = chain_of(m, mode) {
            return self.vec(&ch.grad_edot(m, &cm, y));
        }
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
/// The chain model and modes of a chain loop's `mode` ([`crate::time::chain::monodromy`]).
fn chain_of<const N: usize>(
    m: &Model<N>,
    mode: ElementMode,
) -> Option<(
    &crate::time::chain::ChainModel,
    crate::time::chain::ChainModes,
)> {
    match (&m.chain, mode) {
        (Some(Ok(c)), ElementMode::Chain(cm)) => Some((c, cm)),
        _ => None,
    }
}

/// The vector field of `mode` (a chain's from its stages).
fn flow<const N: usize>(m: &Model<N>, mode: ElementMode, y: &[f64; N]) -> [f64; N] {
    match chain_of(m, mode) {
        Some((ch, cm)) => ch.flow(m, &cm, y),
        None => m.flow(mode, y),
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
    if let Some((ch, cm)) = chain_of(m, mode) {
        return ch.affine(&cm);
    }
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
    if let Some((ch, cm)) = chain_of(m, mode) {
        return Coords::<N, M>::new(m).mat(&ch.jacobian(m, &cm, y));
    }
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

/// The surface normal and reset Jacobian of the event from `from` (at `y-`) to `to` (at
/// `y+`, time `t`), or `None` when the two fields agree there (the saltation matrix is `I`);
/// a chain's from its stages ([`crate::time::chain::monodromy`]).
fn event_at<const N: usize, const M: usize>(
    c: &Coords<N, M>,
    from: ElementMode,
    to: ElementMode,
    ym: &[f64; N],
    yp: &[f64; N],
    t: f64,
) -> Result<Option<(Vect<M>, Mat<M>)>> {
    match (chain_of(c.model, from), chain_of(c.model, to)) {
        (Some((ch, a)), Some((_, b))) => Ok(ch
            .event(c.model, &a, &b, ym, yp, t)?
            .map(|(nv, r)| (c.vec(&nv), c.mat(&r)))),
        _ => Ok(event(c, from, to, ym)),
    }
}

/// [`event_at`] of a single element.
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
    // Against its terms (invariant under a diagonal scaling of the states, unlike `|n| |f|`).
    let scale: f64 = nv.iter().zip(fm).map(|(x, y)| (x * y).abs()).sum();
    if nf.abs() <= 1e-12 * scale || !nf.is_finite() {
        return Err(Error::Numerical {
            what: "exact monodromy",
            detail: format!(
                "grazing event at t = {t}: the flow is tangent to the event surface (n^T f = {nf:.2e} \
                 against terms summing to {scale:.2e} in size), the saltation matrix is unbounded"
            ),
        });
    }
    let rf = r.mul_vec(fm);
    let d: Vect<N> = std::array::from_fn(|i| fp[i] - rf[i]);
    let mut s = *r;
    s.add_outer(1.0 / nf, &d, nv);
    Ok((s, nf))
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
    let full = match model.n + model.m {
        k if k + model.pre <= 5 && N > 5 => return_jacobian_in::<N, 5>(model, pieces, t, end, true),
        k if k + model.pre <= 8 && N > 8 => return_jacobian_in::<N, 8>(model, pieces, t, end, true),
        _ => return_jacobian_in::<N, N>(model, pieces, t, end, true),
    }?;
    full.ok_or_else(|| Error::Numerical {
        what: "exact monodromy",
        detail: "no matrix from the full pass".into(),
    })
}

/// Whether [`return_jacobian`] of the same run succeeds, without computing it: the same walk
/// over the pieces and the same checks in the same order (no recorded motion, a grazing event,
/// a flow tangent to the section), the same error, but no matrix exponential, Magnus step or
/// product (at the capacity `N`: the checks do not depend on it). A return-map run checks this
/// at once and leaves the matrix to when a Newton step asks for it ([`crate::time::orbit`]): a
/// trial point the line search rejects never needs it.
pub(crate) fn check_return_jacobian<const N: usize>(
    model: &Model<N>,
    pieces: &[Rec<N>],
    t: f64,
    end: &[f64; N],
) -> Result<()> {
    return_jacobian_in::<N, N>(model, pieces, t, end, false).map(drop)
}

/// [`return_jacobian`] with matrices of capacity `M >= n + m`; with `full` false only its checks
/// ([`check_return_jacobian`]), `None`.
fn return_jacobian_in<const N: usize, const M: usize>(
    model: &Model<N>,
    pieces: &[Rec<N>],
    t: f64,
    end: &[f64; N],
    full: bool,
) -> Result<Option<DMatrix<f64>>> {
    let c = Coords::<N, M>::new(model);
    let k = c.k;
    let n = model.n;
    let mut phi = Mat::<M>::identity(k);
    let bal = if full {
        Balance::new(&balance::<N, M>(model, pieces), k)
    } else {
        Balance::new(&[1.0; M], k)
    };
    let Some(first) = pieces.first() else {
        return Err(Error::Numerical {
            what: "exact monodromy",
            detail: "no recorded motion".into(),
        });
    };
    if let Some((ch, cm)) = chain_of(model, first.mode) {
        if let Some(p) = ch.start_projection(model, &cm, &first.step.y0) {
            phi = c.mat(&p);
        }
    }
    if first.mode.on_engine_stop() {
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
            if full && *pending > 0.0 {
                *phi = bal.expm(&j.scaled(*pending)).mul(phi);
            }
        }
        *pending = 0.0;
    };
    // The last event: (time, n, n^T f-, n^T Phi before it).
    let mut last_event: Option<(f64, f64, Vect<M>)> = None;
    let mut prev: Option<&Rec<N>> = None;
    for p in pieces {
        // A piece starting at `t` carries the event there (the crossing may be its jump of e').
        if p.t0 > t {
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
                if let Some((nv, r)) = event_at(&c, q.mode, p.mode, &ym, &yp, p.t0)? {
                    let fm = c.vec(&flow(model, q.mode, &ym));
                    let fp = c.vec(&flow(model, p.mode, &yp));
                    let (s, nf) = saltation(&nv, &r, &fm, &fp, p.t0)?;
                    if full {
                        last_event = Some((p.t0, nf, phi.vec_mul(&nv)));
                        phi = s.mul(&phi);
                    } else {
                        last_event = Some((p.t0, nf, [0.0; M]));
                    }
                }
            }
        }
        prev = Some(p);
        let t1 = p.t1.min(t);
        if t1 <= p.t0 {
            continue;
        }
        if !full {
            // The checks need no matrix of the flow.
        } else if affine(model, p.mode) {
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
            let fp = c.vec(&flow(model, last_mode, end));
            phi.add_outer(-1.0 / *nf, &fp, n_phi);
            return Ok(full.then(|| phi.to_dmatrix()));
        }
    }
    let f = c.vec(&flow(model, last_mode, end));
    let g = c.grad_edot(last_mode, end);
    let gf = dot(&g, &f);
    let terms: f64 = g.iter().zip(&f).map(|(x, y)| (x * y).abs()).sum();
    if gf.abs() <= 1e-14 * terms || !gf.is_finite() {
        return Err(Error::Numerical {
            what: "exact monodromy",
            detail: format!(
                "the flow is tangent to the section e' = 0 at t = {t} (g^T f = {gf:.2e})"
            ),
        });
    }
    if !full {
        return Ok(None);
    }
    let g_phi = phi.vec_mul(&g);
    phi.add_outer(-1.0 / gf, &f, &g_phi);
    Ok(Some(phi.to_dmatrix()))
}

#[cfg(test)]
mod tests;
