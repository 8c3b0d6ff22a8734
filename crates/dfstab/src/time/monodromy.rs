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
//!   fourth-order Magnus step on each dense-output step (and sub-steps of at most
//!   [`MAGNUS_STEP`] s), with `J` at the two Gauss–Legendre nodes `c = 1/2 -+ sqrt(3)/6` taken on
//!   the interpolant: `Omega = h/2 (J1 + J2) + sqrt(3)/12 h^2 [J2, J1]`, `Phi <- exp(Omega) Phi`.
//!   It is exact when `J` is constant and of order `h^5` per step otherwise.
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
//! - The exponential of `J dt` is computed by scaling and squaring; the modes here have
//!   `|J| dt` of order 10 at most, well within its accuracy.
//! - The accuracy of `Phi` is that of the dense output (about `rtol`) in the piecewise-linear
//!   modes, plus the Magnus error (about `1e-10` at the default sub-step) in the smooth ones.
//!
//! # References
//!
//! - R. I. Leine, H. Nijmeijer, *Dynamics and Bifurcations of Non-Smooth Mechanical Systems*,
//!   Springer 2004, ch. 3 (saltation matrix, eq. (3.63)).
//! - M. di Bernardo, C. J. Budd, A. R. Champneys, P. Kowalczyk, *Piecewise-smooth Dynamical
//!   Systems*, Springer 2008, sec. 2.5 and ch. 6.
//! - A. Iserles, S. P. Nørsett, On the solution of linear differential equations in Lie groups,
//!   Phil. Trans. R. Soc. A 357 (1999) (the fourth-order Magnus method).
//! - A. B. Nordmark, Non-periodic motion caused by grazing incidence in an impact oscillator,
//!   J. Sound Vib. 145 (1991).

// Exact comparisons are intended: the drivers put states exactly on stops and surfaces.
#![allow(clippy::float_cmp)]

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::hybrid::Mode;
use crate::nonlinearity::{Coupling, Element};
use crate::ode::DenseStep;
use crate::statics::StaticNonlinearity;
use crate::time::element::{ElementMode, Model};

/// Largest Magnus sub-step in the smooth nonlinear modes, s.
pub const MAGNUS_STEP: f64 = 0.02;

/// One recorded piece of a run: a mode on `[t0, t1]` with the step's dense output.
#[derive(Clone, Copy)]
pub(crate) struct Rec<const N: usize> {
    pub(crate) t0: f64,
    pub(crate) t1: f64,
    pub(crate) mode: ElementMode,
    pub(crate) step: DenseStep<N>,
}

/// The active coordinates of a capacity-`N` state: `n` linear states, then `m` element states.
struct Coords<'a, const N: usize> {
    model: &'a Model<N>,
    k: usize,
}

impl<'a, const N: usize> Coords<'a, N> {
    fn new(model: &'a Model<N>) -> Self {
        Self {
            model,
            k: model.n + model.m,
        }
    }
    fn vec(&self, y: &[f64; N]) -> DVector<f64> {
        DVector::from_iterator(self.k, self.model.active().map(|i| y[i]))
    }
    /// `-C` in the active coordinates (the gradient of `e`).
    fn grad_e(&self) -> DVector<f64> {
        let mut g = DVector::zeros(self.k);
        for i in 0..self.model.n {
            g[i] = -self.model.c[i];
        }
        g
    }
    /// The gradient of `e' = -C A x - C B u` in `mode`.
    fn grad_edot(&self, mode: ElementMode, y: &[f64; N]) -> DVector<f64> {
        let m = self.model;
        let (ue, us) = output_partials(m, mode, y);
        let mut g = DVector::zeros(self.k);
        for i in 0..m.n {
            g[i] = m.ca[i] - m.cb * ue * m.c[i];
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
                element: StaticNonlinearity::Sine,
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
fn jacobian<const N: usize>(m: &Model<N>, mode: ElementMode, y: &[f64; N]) -> DMatrix<f64> {
    let (n, k) = (m.n, m.n + m.m);
    let mut j = DMatrix::zeros(k, k);
    let (ue, us) = output_partials(m, mode, y);
    // Linear rows: A x + B u(e, s).
    for r in 0..n {
        for c in 0..n {
            j[(r, c)] = m.a[r * n + c] - m.b[r] * ue * m.c[c];
        }
        for (q, d) in us.iter().enumerate().take(m.m) {
            j[(r, n + q)] = m.b[r] * d;
        }
    }
    // The gradient of e' in this mode (row vector over x and s).
    let edot = |j: &mut DMatrix<f64>, row: usize, scale: f64| {
        for c in 0..n {
            j[(row, c)] = scale * (m.ca[c] - m.cb * ue * m.c[c]);
        }
        for (q, d) in us.iter().enumerate().take(m.m) {
            j[(row, n + q)] = scale * m.cb * d;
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
            j[(n, n + 1)] = 1.0;
            for c in 0..n {
                j[(n + 1, c)] = -wn * wn * m.c[c];
            }
            j[(n + 1, n)] = -wn * wn;
            j[(n + 1, n + 1)] = -2.0 * xi * wn;
        }
        _ => {}
    }
    j
}

/// The surface normal and reset Jacobian of the event from `from` to `to` at `y-`, or `None`
/// when the two fields agree there (the saltation matrix is `I`).
fn event<const N: usize>(
    c: &Coords<N>,
    from: ElementMode,
    to: ElementMode,
    ym: &[f64; N],
) -> Option<(DVector<f64>, DMatrix<f64>)> {
    use ElementMode as M;
    let m = c.model;
    let (n, k) = (m.n, c.k);
    let id = DMatrix::identity(k, k);
    match m.element {
        Element::Engine { .. } => match (from, to) {
            (M::Engine(Mode::Free), M::Engine(_)) => {
                if ym[N - 1] == 0.0 {
                    // A dwell from rest (the drive turned outward): the fields agree.
                    return None;
                }
                let mut nv = DVector::zeros(k);
                nv[n] = 1.0;
                let mut r = id;
                r[(n, n)] = 0.0;
                r[(n + 1, n + 1)] = 0.0;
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
                r[(n, n)] = 0.0;
                Some((c.grad_e(), r))
            }
            StaticNonlinearity::Backlash { slope, .. } => match from {
                M::EngagedUp | M::EngagedDown => {
                    let mut r = id;
                    r[(n, n)] = 0.0;
                    for q in 0..n {
                        r[(n, q)] = -slope * m.c[q];
                    }
                    Some((c.grad_edot(from, ym), r))
                }
                _ => {
                    let mut nv = c.grad_e() * slope;
                    nv[n] = -1.0;
                    Some((nv, id))
                }
            },
            StaticNonlinearity::Sine => None,
        },
        Element::RateLimit { .. } => match from {
            M::Tracking => {
                let mut r = id;
                r[(n, n)] = 0.0;
                for q in 0..n {
                    r[(n, q)] = -m.c[q];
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
fn saltation(
    nv: &DVector<f64>,
    r: &DMatrix<f64>,
    fm: &DVector<f64>,
    fp: &DVector<f64>,
    t: f64,
) -> Result<(DMatrix<f64>, f64)> {
    let nf = nv.dot(fm);
    let scale = nv.norm() * fm.norm();
    if nf.abs() <= 1e-12 * scale || !nf.is_finite() {
        return Err(Error::Numerical {
            what: "exact monodromy",
            detail: format!(
                "grazing event at t = {t}: the flow is tangent to the event surface (n^T f = {nf:.2e}), \
                 the saltation matrix is unbounded"
            ),
        });
    }
    let d = fp - r * fm;
    Ok((r + (d * nv.transpose()) / nf, nf))
}

/// The matrix exponential by scaling and squaring of a Taylor polynomial of degree 16
/// (`|A| / 2^s <= 1/2`: truncation below `1e-19` relative).
pub(crate) fn expm(a: &DMatrix<f64>) -> DMatrix<f64> {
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

/// The exact derivative of the return map over the recorded `pieces` of a run from their first
/// start to the section crossing at time `t` (state `end` there), in the active coordinates
/// (`n + m` square; see the module docs).
pub(crate) fn return_jacobian<const N: usize>(
    model: &Model<N>,
    pieces: &[Rec<N>],
    t: f64,
    end: &[f64; N],
) -> Result<DMatrix<f64>> {
    let c = Coords::new(model);
    let k = c.k;
    let n = model.n;
    let mut phi = DMatrix::identity(k, k);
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
            phi[(r, n)] = 0.0;
            phi[(r, n + 1)] = 0.0;
        }
    }
    // Time accumulated in the current affine mode, not yet applied.
    let mut pending = 0.0;
    let mut pending_j: Option<DMatrix<f64>> = None;
    let flush = |phi: &mut DMatrix<f64>, pending: &mut f64, pj: &mut Option<DMatrix<f64>>| {
        if let Some(j) = pj.take() {
            if *pending > 0.0 {
                *phi = expm(&(j * *pending)) * &*phi;
            }
        }
        *pending = 0.0;
    };
    // The last event: (time, n, n^T f-, Phi before it).
    let mut last_event: Option<(f64, DVector<f64>, f64, DMatrix<f64>)> = None;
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
                    let before = phi.clone();
                    phi = s * phi;
                    last_event = Some((p.t0, nv, nf, before));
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
            let r3 = 3f64.sqrt();
            for q in 0..subs {
                let ta = p.t0 + q as f64 * h;
                let j1 = jacobian(model, p.mode, &p.step.eval(ta + (0.5 - r3 / 6.0) * h));
                let j2 = jacobian(model, p.mode, &p.step.eval(ta + (0.5 + r3 / 6.0) * h));
                let comm = &j2 * &j1 - &j1 * &j2;
                let omega = (&j1 + &j2) * (0.5 * h) + comm * (r3 / 12.0 * h * h);
                phi = expm(&omega) * phi;
            }
        }
    }
    flush(&mut phi, &mut pending, &mut pending_j);
    let last_mode = prev.map_or(first.mode, |p| p.mode);
    // The crossing is a jump of e' at an event: the return time is the event's.
    if let Some((te, nv, nf, before)) = &last_event {
        if *te == t {
            let fp = c.vec(&model.flow(last_mode, end));
            return Ok(&phi - fp * (nv.transpose() * before) / *nf);
        }
    }
    let f = c.vec(&model.flow(last_mode, end));
    let g = c.grad_edot(last_mode, end);
    let gf = g.dot(&f);
    if gf.abs() <= 1e-14 * g.norm() * f.norm() || !gf.is_finite() {
        return Err(Error::Numerical {
            what: "exact monodromy",
            detail: format!(
                "the flow is tangent to the section e' = 0 at t = {t} (g^T f = {gf:.2e})"
            ),
        });
    }
    Ok(&phi - (f * (g.transpose() * &phi)) / gf)
}

#[cfg(test)]
mod tests {
    use super::expm;
    use nalgebra::DMatrix;

    /// The exponential of a rotation generator is the rotation (checks the scaling and squaring).
    #[test]
    fn expm_of_a_rotation() {
        let w = 7.3;
        let a = DMatrix::from_row_slice(2, 2, &[0.0, w, -w, 0.0]);
        let e = expm(&a);
        let r = DMatrix::from_row_slice(2, 2, &[w.cos(), w.sin(), -w.sin(), w.cos()]);
        assert!((e - r).amax() < 1e-13);
    }
}
