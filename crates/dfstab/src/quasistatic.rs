//! The control engine's quasi-static limit: commands slow against the engine (`Omega -> 0`).
//!
//! When the forcing period is many engine periods long, the closed form of Appendix A is still exact
//! but its cost grows as `1/Omega`: the contact search samples the free motion at a fraction of the
//! engine's damped period ([`crate::actuator`]), about `1/Omega` samples per forcing period. At
//! `Omega = 1e-8` one value took minutes. This module gives the limit form used there instead.
//!
//! # The limit
//!
//! Between contacts the engine's motion is the particular solution of eq. (3),
//! `delta_p = A sin(theta - phi_2)` (eq. (A9), `A`, `phi_2` of eq. (A11)), plus a homogeneous part
//! started at each release from a stop. On the stop the engine rests while driven outward (eq. (4)),
//! and is released when the command turns inward. Write `epsilon = Omega` and let the forcing be slow:
//!
//! * at a release the engine starts from rest on the stop while `delta_p` has moved on by
//!   `O(epsilon)`; the homogeneous part this starts has amplitude `O(epsilon sigma)` and decays as
//!   `exp(-xi wn t)`, i.e. within `O(epsilon/xi)` of the forcing phase, so it changes the harmonics by
//!   `O(sigma epsilon^2 / xi)`;
//! * the release itself comes `phi_2 = O(epsilon)` of phase before `delta_p` leaves the stop, where
//!   the two differ by `O(epsilon)`: again `O(epsilon^2)` in the harmonics;
//! * the arrival at the stop is that of `delta_p` once the homogeneous part has decayed, which needs a
//!   free flight long against an engine period: `sigma Omega` small.
//!
//! So, to `O(sigma Omega^2)`, the engine's output is the clipped particular solution
//! `beta/beta_l = sat(sigma A sin(theta - phi_2))`, and the describing function of the engine followed
//! by `gamma = sin(beta)` (eq. (9)) is that of the static composite `sin(beta_l sat(y))` at amplitude
//! `Y = sigma A`, turned by the linear lag:
//!
//! `N = e^{-j phi_2} (4/pi) [ int_0^{u_c} sin(beta_l Y sin u) sin u du + sin(beta_l) cos u_c ] / (sigma beta_l)`,
//! `u_c = asin(1/Y)` (for `Y <= 1` the bracket is `pi J1(beta_l Y)/2`, eq. (A9)'s linear value).
//!
//! This bounds the error by `O(sigma Omega^2)`. Measured against the closed form
//! (`tests/quasi_static.rs`, `xi` 0.2-0.7, `sigma` 1.001-20, `Omega` 1e-3 and 1e-4) it is of third
//! order, at most `0.6 sigma^2 Omega^3` relative (2.3e-10 at `sigma = 20`, `Omega = 1e-4`). The limit
//! is used where [`applies`]: `Omega < OMEGA_LIMIT` and `sigma Omega < OMEGA_LIMIT` with the engine
//! reaching its stops (`sigma A > 1`), so its error there is below `0.6 (sigma Omega)^2 Omega < 1e-12`. The steady state is the paper's impacting one: a
//! rest on each stop for `sigma > 1` ([`SteadyKind::Dwell`]), a touch for `1/A < sigma <= 1`
//! ([`SteadyKind::Touch`]); it attracts. Coexisting attractors (the jump band) would need the released
//! engine to reach a stop again, which below grazing (`sigma A < 1`) its decaying homogeneous part of
//! size `O(epsilon sigma)` cannot do except within `O(Omega)` of grazing; none are reported.
//!
//! # References
//!
//! Lester, H. C., "A describing-function analysis of the stability of a launch vehicle with nonlinear
//! thrust vectoring", NASA TN, 1965: eqs. (3), (4), (9) and Appendix A, eqs. (A9)-(A11).

use crate::actuator::{EngineParams, SteadyKind};
use crate::error::Result;
use crate::labels::{BranchKind, BranchLabel};
use num_complex::Complex64;
use std::f64::consts::{FRAC_PI_2, PI};

/// Below this frequency ratio `Omega`, and with `sigma Omega` below it too, the engine's describing
/// function is the quasi-static limit of this module (see [`applies`]).
pub(crate) const OMEGA_LIMIT: f64 = 1e-4;

/// Gauss-Legendre nodes per subinterval of the integrals.
const NODES: usize = 16;

/// Whether the quasi-static limit is used at `p`: `Omega < OMEGA_LIMIT`, `sigma Omega < OMEGA_LIMIT`
/// and the engine reaches its stops (`sigma A > 1`; below that the exact linear response is cheap).
pub fn applies(p: &EngineParams) -> bool {
    p.omega_ratio < OMEGA_LIMIT
        && p.sigma * p.omega_ratio < OMEGA_LIMIT
        && p.linear_amplitude() > p.limit()
}

/// The kind of steady state the limit stands for: a rest on each stop for `sigma > 1`, else a touch.
pub fn kind(p: &EngineParams) -> SteadyKind {
    if p.sigma > 1.0 {
        SteadyKind::Dwell
    } else {
        SteadyKind::Touch
    }
}

/// The branch label of the limit's steady state (as [`crate::actuator::SteadyState::branch`]).
pub(crate) fn branch_label(p: &EngineParams) -> BranchLabel {
    BranchLabel::of(match kind(p) {
        SteadyKind::Dwell => BranchKind::Dwell,
        _ => BranchKind::Touch,
    })
}

/// Sine coefficients `b_k`, `k = 1..=k_max`, of `g(u) = sin(beta_l sat(y sin u))` over one period
/// (`g(u) = sum b_k sin(k u)`; only odd `k` are nonzero, `g` being odd and quarter-wave symmetric).
/// `beta_l` in radians, `y > 0`.
///
/// # Errors
///
/// None in practice (the Gauss-Legendre rule is fixed); typed as the rule's constructor is.
pub fn clipped_sine_harmonics(y: f64, beta_l_rad: f64, k_max: usize) -> Result<Vec<f64>> {
    let (x, w) = crate::quadrature::gauss_legendre(NODES)?;
    let uc = if y > 1.0 { (1.0 / y).asin() } else { FRAC_PI_2 };
    // Enough subintervals that each holds at most about a quarter wave of sin(k u).
    let m = (k_max / 2).max(2);
    let h = uc / m as f64;
    let top = beta_l_rad.sin();
    let mut b = vec![0.0; k_max];
    for (i, bk) in b.iter_mut().enumerate() {
        let k = (i + 1) as f64;
        if (i + 1) % 2 == 0 {
            continue;
        }
        let mut s = 0.0;
        for j in 0..m {
            let mid = (j as f64 + 0.5) * h;
            for (xn, wn) in x.iter().zip(&w) {
                let u = mid + 0.5 * h * xn;
                s += 0.5 * h * wn * (beta_l_rad * y * u.sin()).sin() * (k * u).sin();
            }
        }
        // on the stop: g = sin(beta_l), integrated in closed form
        if y > 1.0 {
            s += top * ((k * uc).cos() - (k * FRAC_PI_2).cos()) / k;
        }
        *bk = 4.0 * s / PI;
    }
    Ok(b)
}

/// The complex fundamental `a_1 + j b_1` of `gamma = sin(beta)` in the limit (the convention of
/// [`crate::describing::fundamental`]: `N = (a_1 + j b_1)/(sigma beta_l)`), `beta_l` in radians.
///
/// # Errors
///
/// As [`clipped_sine_harmonics`].
pub fn fundamental(p: &EngineParams, beta_l_rad: f64) -> Result<Complex64> {
    let y = p.sigma * p.linear_amplitude();
    let b1 = clipped_sine_harmonics(y, beta_l_rad, 1)?[0];
    Ok(Complex64::from_polar(b1, -p.linear_phase()))
}

/// Harmonic amplitudes `gamma_k`, `k = 1..=k_max`, of `gamma = sin(beta)` in the limit (a delay does
/// not change them), `beta_l` in radians.
///
/// # Errors
///
/// As [`clipped_sine_harmonics`].
pub(crate) fn harmonic_amplitudes(
    p: &EngineParams,
    beta_l_rad: f64,
    k_max: usize,
) -> Result<Vec<f64>> {
    let y = p.sigma * p.linear_amplitude();
    Ok(clipped_sine_harmonics(y, beta_l_rad, k_max)?
        .into_iter()
        .map(f64::abs)
        .collect())
}
