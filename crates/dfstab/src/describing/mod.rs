//! Describing function of the total nonlinearity: the engine with stops followed by `gamma = sin(beta)`
//! (Lester 1965, eqs. (7)-(9), (16)-(17)).
//!
//! # Definition and conventions
//!
//! The command is `beta_c = beta0 sin(w t)` (eq. (7)); the engine's steady state `delta(tau)` comes from
//! [`crate::actuator`]; the output is `gamma = sin(beta) = sin(beta_l sigma delta)` (eqs. (16)-(17)).
//! Its fundamental is written `gamma_1 sin(w t + psi_1)` (eq. (8)), so a lag is a negative `psi_1`, and
//! `N(beta0, w) = (gamma_1/beta0) e^{j psi_1}` (eq. (9)) with `beta0 = sigma beta_l` **in radians**.
//! In Fourier terms, with `theta = w t`, `a_1 = (1/pi) int gamma sin theta`,
//! `b_1 = (1/pi) int gamma cos theta`, `N = (a_1 + j b_1)/beta0`.
//! The inverse form used in figure 5 and eq. (28) is reported as `inv_mag = 1/|N|` and
//! `inv_phase_deg = 180 - psi_1` (degrees, in [0, 360) when `psi_1` is in (-180, 180]).
//!
//! **`N` depends on `beta_l` itself, not only on `sigma`**: `sin(beta)` is not homogeneous, so two
//! engines with the same `sigma` but different stop angles have different `N`. `beta_l` is therefore
//! an explicit parameter, in degrees in (0, 90], default [`DEFAULT_BETA_LIMIT_DEG`] = 90.
//! As `sigma -> 0`, `sin(beta) -> beta` and `N -> 1/(1 - Omega^2 + 2 j xi Omega)`, the engine's transfer
//! function (tested).
//!
//! # Example
//!
//! ```
//! use dfstab::describing::{all_branches, describing_function};
//! // xi = 0.4, Omega = 1.2, sigma = 2, 90-degree stops: the dwelling engine lags by about 78 degrees.
//! let n = describing_function(0.4, 1.2, 2.0, 90.0)?;
//! assert_eq!(n.value.branch.to_string(), "dwell");
//! assert!((n.value.n_phase_deg() + 77.68).abs() < 0.01);
//! assert!((n.value.critical_phase_deg() - 257.68).abs() < 0.01);
//! // Tiny sigma: N is the engine's transfer function 1/(1 - Omega^2 + 2 j xi Omega).
//! let lin = describing_function(0.4, 1.2, 1e-6, 90.0)?;
//! assert!((lin.value.n_mag() - 1.0 / (0.1936f64 + 0.9216).sqrt()).abs() < 1e-9);
//! // Every coexisting steady state, labelled: linear, touch, touch-unstable.
//! let b = all_branches(0.4, 1.2, 1.02, 90.0)?;
//! assert_eq!(b.len(), 3);
//! # Ok::<(), dfstab::Error>(())
//! ```
//!
//! # Quadrature
//!
//! * Linear mode: exact, `a_1 + j b_1 = 2 J_1(beta_l sigma A) e^{-j phi_2}` (the Jacobi-Anger expansion
//!   of `sin(c sin x)`), with `J_1` summed from its power series (`c <= pi/2`, 14 terms, below 1e-16).
//! * Rests: exact, `gamma = +-sin(beta_l)` is constant.
//! * Free flights: Gauss-Legendre with [`Quadrature::nodes`] nodes on subintervals no longer than
//!   [`Quadrature::max_subinterval`] radians of phase and no longer than a quarter of the damped
//!   period. The integrand is analytic on every piece (the kinks at contacts are piece ends), so the
//!   error falls exponentially; the default (12 nodes, `pi/2`) is about 1e-12 against a 32-node rule on
//!   0.5 rad (measured on a grid of xi in {0.2, 0.4, 0.7}, Omega in [0.1, 3], sigma in [0.05, 5];
//!   required: 1e-10; 10 nodes would give 4e-10).
//! * Symmetric orbits integrate half a period and double it (half-wave antisymmetry).
//!
//! # Branches
//!
//! [`describing_function`] evaluates the default steady state of [`crate::actuator::steady_state`]
//! (the paper's branch where it exists and attracts, see its tie-break rule); [`all_branches`]
//! returns one value per coexisting steady state, each labelled, with `attracting` set.
//! One-sided orbits and their mirror images have the same `N`; they differ in the sign of the mean.
//! [`by_integration`] computes the same values from the event-driven integrator of
//! [`crate::hybrid`] (the slow oracle; agreement about 1e-12, see `tests/actuator_cross_checks.rs`).
//!
//! # Layout
//!
//! This file holds the result types and the entry points; `quadrature` the Fourier integrals,
//! `engine_df` the engine as a harmonic-balance nonlinearity ([`EngineDf`]), `branch_map` the
//! coexistence map, `figure5` the paper's figure 5 and `oracle` the slow check by integration.
//!
//! # References
//!
//! H. C. Lester, NASA TN D-3035 (1965), eqs. (7)-(17) and figure 5.

use std::f64::consts::{PI, TAU};
use std::sync::OnceLock;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::actuator::{self, EngineParams, Piece, SteadyKind, SteadyState};
use crate::error::{require_open_closed, require_positive, Error, Result};
use crate::labels::DfPoint;
use crate::nonlinearity::Nonlinearity;

mod branch_map;
mod engine_df;
mod figure5;
mod oracle;
mod quadrature;

pub use branch_map::{branch_map, Band, BranchMap, BranchPoint};
pub use engine_df::{check_domain, check_wn, EngineDf, JUMP_SCAN};
pub use figure5::{figure5, figure5_paper, Figure5, Figure5Line};
pub use oracle::by_integration;
pub use quadrature::{bessel_j1, fundamental, fundamental_of_beta, harmonics};

#[allow(unused_imports)]
use quadrature::*;

/// Default stop angle `beta_l`, degrees (the paper allows up to 90).
pub const DEFAULT_BETA_LIMIT_DEG: f64 = 90.0;

/// Quadrature settings for free-flight pieces (one place for the accuracy knobs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quadrature {
    /// Gauss-Legendre nodes per subinterval (2..=64).
    pub nodes: usize,
    /// Longest subinterval, radians of phase.
    pub max_subinterval: f64,
}

impl Default for Quadrature {
    fn default() -> Self {
        Self {
            nodes: 12,
            max_subinterval: PI / 2.0,
        }
    }
}

impl Quadrature {
    /// A rule twice as fine in both knobs, used to check the error by refinement.
    pub fn refined(&self) -> Self {
        Self {
            nodes: (2 * self.nodes).min(64),
            max_subinterval: 0.5 * self.max_subinterval,
        }
    }
}

/// The engine's describing function at one point `(xi, Omega, sigma)` of a table: the value
/// [`DfPoint`] (eq. (9)) with the steady state it comes from. Serializes to the row `xi,
/// omega_ratio, sigma, beta_limit_deg, mode, branch, attracting, paper_branch, n_mag, n_phase_deg,
/// inv_mag, inv_phase_deg`, where `inv_mag = 1/|N|` and `inv_phase_deg = 180 - psi_1` are the
/// magnitude and phase of `-1/N` as figure 5 draws them ([`DfPoint::critical_phase_deg`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DescribingFunction {
    /// Damping ratio `xi`.
    pub xi: f64,
    /// Frequency ratio `Omega = w/wn`.
    pub omega_ratio: f64,
    /// Amplitude ratio `sigma = beta0/beta_l`.
    pub sigma: f64,
    /// Stop angle `beta_l`, degrees.
    pub beta_limit_deg: f64,
    /// Kind of steady state.
    pub mode: SteadyKind,
    /// Whether it is the paper's branch.
    pub paper_branch: bool,
    /// `N` (per radian of command), its branch label (see [`SteadyState::branch`]) and whether
    /// that steady state attracts.
    pub value: DfPoint,
}

impl DescribingFunction {
    /// `N` as a complex number.
    pub fn n(&self) -> Complex64 {
        self.value.n
    }
    /// `1/|N|`, the magnitude of `-1/N` (figure 5's ordinate; the engine's `N` is never zero).
    pub fn inv_mag(&self) -> f64 {
        1.0 / self.value.n_mag()
    }
    /// `180 - psi_1`, degrees in `[0, 360)`: the phase of `-1/N` as figure 5 draws it.
    pub fn inv_phase_deg(&self) -> f64 {
        self.value.critical_phase_deg()
    }
}

/// The serialized row of [`DescribingFunction`].
#[derive(Serialize)]
struct EngineRow {
    xi: f64,
    omega_ratio: f64,
    sigma: f64,
    beta_limit_deg: f64,
    mode: SteadyKind,
    branch: crate::labels::BranchLabel,
    attracting: bool,
    paper_branch: bool,
    n_mag: f64,
    n_phase_deg: f64,
    inv_mag: f64,
    inv_phase_deg: f64,
}

impl Serialize for DescribingFunction {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let v = &self.value;
        EngineRow {
            xi: self.xi,
            omega_ratio: self.omega_ratio,
            sigma: self.sigma,
            beta_limit_deg: self.beta_limit_deg,
            mode: self.mode,
            branch: v.branch,
            attracting: v.attracting,
            paper_branch: self.paper_branch,
            n_mag: v.n_mag(),
            n_phase_deg: v.n_phase_deg(),
            inv_mag: self.inv_mag(),
            inv_phase_deg: self.inv_phase_deg(),
        }
        .serialize(s)
    }
}

/// Harmonic content of `gamma` for a steady state (for the filter hypothesis, eq. (8)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HarmonicContent {
    /// Mean of `gamma` (nonzero only for non-symmetric orbits).
    pub mean: f64,
    /// Amplitudes `gamma_k`, `k = 1..=k_max` (index 0 is `k = 1`).
    pub amplitudes: Vec<f64>,
    /// Largest `gamma_k` with `k >= 2`, and its `k`.
    pub largest_higher: (usize, f64),
    /// Largest even harmonic `gamma_k` (`k` even), and its `k`; zero for symmetric orbits.
    pub largest_even: (usize, f64),
}

fn validate_beta_limit(beta_limit_deg: f64) -> Result<f64> {
    let bl = require_open_closed("beta-limit", beta_limit_deg, 0.0, 90.0)?;
    if bl < 1e-300 {
        return Err(Error::invalid(
            "beta-limit",
            bl,
            "must be in [1e-300, 90] degrees for the describing function",
        ));
    }
    Ok(bl)
}

/// Checks that the command amplitude `beta0 = sigma beta_l` (radians) is finite: above that the
/// quadrature's `sin(sigma beta_l delta)` is `sin(inf)` and the value NaN (found by fuzzing,
/// `sigma = f64::MAX`, see `tests/fuzz_regressions.rs`).
fn validate_beta0(sigma: f64, beta_l_rad: f64) -> Result<()> {
    let beta0 = sigma * beta_l_rad;
    if beta0.is_finite() && beta0 < f64::MIN_POSITIVE {
        // subnormal: N = gamma_1/beta0 loses every digit and 0/0 gave NaN (fuzz target `numerics`)
        return Err(Error::invalid(
            "sigma",
            sigma,
            format!(
                "must keep beta0 = sigma beta_l a normal number, at least {:e} rad (sigma >= \
                 {:e} at this beta_l)",
                f64::MIN_POSITIVE,
                f64::MIN_POSITIVE / beta_l_rad
            ),
        ));
    }
    if beta0.is_finite() {
        Ok(())
    } else {
        Err(Error::invalid(
            "sigma",
            sigma,
            format!(
                "must keep beta0 = sigma beta_l finite (sigma < {:e} at this beta_l)",
                f64::MAX / beta_l_rad
            ),
        ))
    }
}

/// The describing function of a given steady state (eq. (9)), `beta_l` in degrees.
pub fn of_state(st: &SteadyState, beta_limit_deg: f64) -> Result<DescribingFunction> {
    let bl = validate_beta_limit(beta_limit_deg)?;
    validate_beta0(st.params.sigma, bl.to_radians())?;
    Ok(from_fundamental(
        st,
        bl,
        fundamental(st, bl.to_radians(), Quadrature::default()),
    ))
}

fn from_fundamental(st: &SteadyState, beta_limit_deg: f64, f: Complex64) -> DescribingFunction {
    let p = &st.params;
    let beta0 = p.sigma * beta_limit_deg.to_radians();
    value(
        p,
        beta_limit_deg,
        (st.mode, st.branch, st.attracting(), st.paper_branch),
        f / beta0,
    )
}

/// The row of one value `n` of `N` at `p`, with its steady state's kind, label, attraction and
/// whether it is the paper's branch.
fn value(
    p: &EngineParams,
    beta_limit_deg: f64,
    (mode, branch, attracting, paper_branch): (SteadyKind, crate::labels::BranchLabel, bool, bool),
    n: Complex64,
) -> DescribingFunction {
    DescribingFunction {
        xi: p.xi,
        omega_ratio: p.omega_ratio,
        sigma: p.sigma,
        beta_limit_deg,
        mode,
        paper_branch,
        value: DfPoint {
            n,
            branch,
            attracting,
        },
    }
}

/// The describing function `N(sigma, Omega)` of the default (attracting) steady state, nondimensional
/// form: `xi` in (0, 1), `omega_ratio > 0`, `sigma > 0`, `beta_limit_deg` in (0, 90].
pub fn describing_function(
    xi: f64,
    omega_ratio: f64,
    sigma: f64,
    beta_limit_deg: f64,
) -> Result<DescribingFunction> {
    validate_beta_limit(beta_limit_deg)?;
    let p = EngineParams::new(xi, omega_ratio, sigma)?;
    if crate::quasistatic::applies(&p) {
        return quasi_static(&p, beta_limit_deg);
    }
    let st = actuator::steady_state(&p)?;
    of_state(&st, beta_limit_deg)
}

/// The describing function in the engine's quasi-static limit ([`crate::quasistatic`]), used by
/// [`describing_function`] where [`crate::quasistatic::applies`].
fn quasi_static(p: &EngineParams, beta_limit_deg: f64) -> Result<DescribingFunction> {
    let bl = validate_beta_limit(beta_limit_deg)?;
    validate_beta0(p.sigma, bl.to_radians())?;
    let n = crate::quasistatic::fundamental(p, bl.to_radians())? / (p.sigma * bl.to_radians());
    let label = crate::quasistatic::branch_label(p);
    Ok(value(
        p,
        bl,
        (crate::quasistatic::kind(p), label, true, true),
        n,
    ))
}

/// One describing-function value per coexisting periodic steady state (see
/// [`actuator::all_steady_states`]), attracting or not, each labelled.
pub fn all_branches(
    xi: f64,
    omega_ratio: f64,
    sigma: f64,
    beta_limit_deg: f64,
) -> Result<Vec<DescribingFunction>> {
    validate_beta_limit(beta_limit_deg)?;
    let p = EngineParams::new(xi, omega_ratio, sigma)?;
    actuator::all_steady_states(&p)?
        .iter()
        .map(|st| of_state(st, beta_limit_deg))
        .collect()
}

/// Describing functions on a grid (parallel, rayon): every combination of `xis`, `omegas`, `sigmas`
/// in that nesting order (xi outer, sigma inner); one value per point from [`describing_function`],
/// or one per steady state from [`all_branches`] if `every_branch`.
pub fn grid(
    xis: &[f64],
    omegas: &[f64],
    sigmas: &[f64],
    beta_limit_deg: f64,
    every_branch: bool,
) -> Result<Vec<DescribingFunction>> {
    grid_with(
        xis,
        omegas,
        sigmas,
        beta_limit_deg,
        every_branch,
        Method::ClosedForm,
    )
}

/// How a describing-function value is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The closed form of Appendix A with Gauss-Legendre quadrature (fast).
    ClosedForm,
    /// Event-driven numerical integration ([`by_integration`]; slow, attracting branches only).
    Integrate,
}

/// [`grid`] with a choice of [`Method`]. With [`Method::Integrate`] and `every_branch`, only the
/// attracting branches are reported (integration cannot settle on an unstable orbit).
pub fn grid_with(
    xis: &[f64],
    omegas: &[f64],
    sigmas: &[f64],
    beta_limit_deg: f64,
    every_branch: bool,
    method: Method,
) -> Result<Vec<DescribingFunction>> {
    use rayon::prelude::*;
    validate_beta_limit(beta_limit_deg)?;
    let pts: Vec<(f64, f64, f64)> = xis
        .iter()
        .flat_map(|&x| {
            omegas
                .iter()
                .flat_map(move |&o| sigmas.iter().map(move |&s| (x, o, s)))
        })
        .collect();
    let rows: Vec<Vec<DescribingFunction>> = pts
        .par_iter()
        .map(|&(x, o, s)| match method {
            Method::Integrate => by_integration(x, o, s, beta_limit_deg, every_branch),
            Method::ClosedForm if every_branch => all_branches(x, o, s, beta_limit_deg),
            Method::ClosedForm => describing_function(x, o, s, beta_limit_deg).map(|d| vec![d]),
        })
        .collect::<Result<_>>()?;
    Ok(rows.into_iter().flatten().collect())
}
