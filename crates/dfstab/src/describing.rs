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
//! # References
//!
//! H. C. Lester, NASA TN D-3035 (1965), eqs. (7)-(17) and figure 5.

use std::f64::consts::{PI, TAU};
use std::sync::OnceLock;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::actuator::{self, EngineParams, Piece, SteadyKind, SteadyState};
use crate::error::{require_open_closed, require_positive, Result};
use crate::labels::DfPoint;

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

/// `J_1(c)` by its power series (accurate to round-off for `|c| <= 4`).
pub fn bessel_j1(c: f64) -> f64 {
    let h = 0.5 * c;
    let h2 = h * h;
    let mut term = h;
    let mut sum = term;
    for m in 1..30 {
        term *= -h2 / (m as f64 * (m as f64 + 1.0));
        sum += term;
        if term.abs() < 1e-18 * sum.abs() {
            break;
        }
    }
    sum
}

fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 1 { x } else { p1 };
            let pnm1 = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (x * pn - pnm1) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out
}

fn nodes(n: usize) -> std::borrow::Cow<'static, [(f64, f64)]> {
    static DEFAULT: OnceLock<Vec<(f64, f64)>> = OnceLock::new();
    if n == 12 {
        std::borrow::Cow::Borrowed(DEFAULT.get_or_init(|| gauss_legendre(12)).as_slice())
    } else {
        std::borrow::Cow::Owned(gauss_legendre(n))
    }
}

/// Visits `(theta, weight, gamma)` at quadrature nodes of every free piece in `pieces`, and rests as
/// `(start, end, gamma)`, with `gamma = coupling(beta)` (`sin` for the paper's engine, the identity
/// for the fundamental of `beta` itself).
fn integrate_pieces(
    st: &SteadyState,
    pieces: &[Piece],
    beta_l: f64,
    q: Quadrature,
    coupling: impl Fn(f64) -> f64,
    mut node: impl FnMut(f64, f64, f64, f64),
    mut rest: impl FnMut(f64, f64, f64),
) {
    let p = &st.params;
    let c = beta_l * p.sigma;
    let xi = p.xi;
    let om = p.omega_ratio;
    let a = xi / om;
    let wd = (1.0 - xi * xi).sqrt() / om;
    let amp = p.linear_amplitude();
    let (sp2, cp2) = p.linear_phase().sin_cos();
    let lim = p.limit();
    let gl = nodes(q.nodes.clamp(2, 64));
    let hmax = q.max_subinterval.min(0.25 * TAU / wd);
    for piece in pieces {
        match *piece {
            Piece::Rest {
                tau_start,
                tau_end,
                stop,
            } => rest(
                tau_start * TAU,
                tau_end * TAU,
                coupling(stop.sign() * beta_l),
            ),
            Piece::Free {
                tau_start,
                tau_end,
                from,
            } => {
                let t0 = tau_start * TAU;
                let t1 = tau_end * TAU;
                let (s0, c0) = t0.sin_cos();
                let p0 = amp * (s0 * cp2 - c0 * sp2);
                let dp0 = amp * (c0 * cp2 + s0 * sp2);
                let c1 = from.sign() * lim - p0;
                let c2 = (a * c1 - dp0) / wd;
                let m = ((t1 - t0) / hmax).ceil().max(1.0) as usize;
                let h = (t1 - t0) / m as f64;
                let hh = 0.5 * h;
                // Every subinterval has the same offsets `hh x_k` of its nodes from its midpoint, so
                // the node factors of `sin t`, `sin(w_d s)` and `e^{-a s}` are formed once per piece
                // and combined with the midpoint's by the addition theorems (a few ulps, far below
                // the 1e-10 quadrature budget): per node one `sin` (of `gamma`) is left instead of
                // two `sin_cos`, an `exp` and a `sin`.
                // The rule is symmetric (`x_{n-1-k} = -x_k` to round-off), so half the factors
                // give the other half: sin odd, cos even, exp inverted.
                let n = gl.len();
                let mut off = [(0.0, 0.0, 0.0, 0.0, 0.0); 64];
                for k in 0..n.div_ceil(2) {
                    let y = hh * gl[k].0;
                    let (sx, cx) = y.sin_cos();
                    let (swx, cwx) = (wd * y).sin_cos();
                    let ex = (-a * y).exp();
                    off[k] = (sx, cx, swx, cwx, ex);
                    off[n - 1 - k] = (-sx, cx, -swx, cwx, 1.0 / ex);
                }
                for j in 0..m {
                    let mid = t0 + (j as f64 + 0.5) * h;
                    let (sm, cm) = mid.sin_cos();
                    let (swm, cwm) = (wd * (mid - t0)).sin_cos();
                    let em = (-a * (mid - t0)).exp();
                    for (&(_, w), &(sx, cx, swx, cwx, ex)) in gl.iter().zip(off.iter()) {
                        let st_ = sm * cx + cm * sx;
                        let ct = cm * cx - sm * sx;
                        let sw = swm * cwx + cwm * swx;
                        let cw = cwm * cwx - swm * swx;
                        let delta = amp * (st_ * cp2 - ct * sp2) + em * ex * (c1 * cw + c2 * sw);
                        node(st_, ct, hh * w, coupling(c * delta));
                    }
                }
            }
            Piece::Linear { .. } => {}
        }
    }
}

/// Pieces to integrate and the factor: half a period doubled for symmetric impacting orbits.
fn pieces_for(st: &SteadyState) -> (&[Piece], f64) {
    let n = st.pieces.len();
    if st.symmetric && n >= 2 && n % 2 == 0 && st.mode != SteadyKind::Linear {
        (&st.pieces[..n / 2], 2.0)
    } else {
        (&st.pieces[..], 1.0)
    }
}

/// `a_1 + j b_1` of `gamma = sin(beta_l sigma delta)` (so `N = (a_1 + j b_1)/(sigma beta_l)`),
/// `beta_l` in radians.
pub fn fundamental(st: &SteadyState, beta_l_rad: f64, q: Quadrature) -> Complex64 {
    let p = &st.params;
    if st.mode == SteadyKind::Linear {
        let c = beta_l_rad * p.sigma * p.linear_amplitude();
        return Complex64::from_polar(2.0 * bessel_j1(c), -p.linear_phase());
    }
    fundamental_of_pieces(st, beta_l_rad, q, f64::sin)
}

/// `a_1 + j b_1` of `beta = beta_l sigma delta` itself: the engine's describing function with the
/// identity coupling ([`crate::nonlinearity::Coupling::Identity`]) is this over `beta0 =
/// sigma beta_l`, which depends on `sigma` and `Omega` only (`beta` is homogeneous in the stop
/// angle). On the linear branch it is `beta0 A e^{-j phi}` with `A e^{-j phi}` the engine's
/// response (eq. (A9)): `N` is then the engine's transfer function, exactly.
pub fn fundamental_of_beta(st: &SteadyState, beta_l_rad: f64, q: Quadrature) -> Complex64 {
    let p = &st.params;
    if st.mode == SteadyKind::Linear {
        let c = beta_l_rad * p.sigma * p.linear_amplitude();
        return Complex64::from_polar(c, -p.linear_phase());
    }
    fundamental_of_pieces(st, beta_l_rad, q, |b| b)
}

fn fundamental_of_pieces(
    st: &SteadyState,
    beta_l_rad: f64,
    q: Quadrature,
    coupling: impl Fn(f64) -> f64,
) -> Complex64 {
    let (pieces, factor) = pieces_for(st);
    let (mut sa, mut sb) = (0.0, 0.0);
    let (mut ra, mut rb) = (0.0, 0.0);
    integrate_pieces(
        st,
        pieces,
        beta_l_rad,
        q,
        coupling,
        |s, c, w, g| {
            sa += w * g * s;
            sb += w * g * c;
        },
        |t0, t1, g| {
            ra += g * (t0.cos() - t1.cos());
            rb += g * (t1.sin() - t0.sin());
        },
    );
    Complex64::new(sa + ra, sb + rb) * (factor / PI)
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

/// The same in dimensioned form: engine natural frequency `wn_rad_s`, command amplitude `beta0_deg`,
/// command frequency `w_rad_s` (eq. (7)); `sigma = beta0/beta_l`, `Omega = w/wn` (eq. (10)).
pub fn describing_function_dimensioned(
    wn_rad_s: f64,
    xi: f64,
    beta0_deg: f64,
    w_rad_s: f64,
    beta_limit_deg: f64,
) -> Result<DescribingFunction> {
    require_positive("wn", wn_rad_s)?;
    require_positive("beta0", beta0_deg)?;
    require_positive("w", w_rad_s)?;
    let bl = validate_beta_limit(beta_limit_deg)?;
    describing_function(xi, w_rad_s / wn_rad_s, beta0_deg / bl, bl)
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

/// Harmonic content of `gamma` up to `k_max` (>= 2) for a steady state: mean, `gamma_k`, the largest
/// higher harmonic and the largest even one (eq. (8); even ones vanish only on symmetric orbits).
pub fn harmonics(st: &SteadyState, beta_limit_deg: f64, k_max: usize) -> Result<HarmonicContent> {
    harmonics_with(st, beta_limit_deg, k_max, f64::sin)
}

/// [`harmonics`] of `beta` itself (the identity coupling): `gamma_k` are then the harmonic
/// amplitudes of the engine angle, rad.
pub fn harmonics_of_beta(
    st: &SteadyState,
    beta_limit_deg: f64,
    k_max: usize,
) -> Result<HarmonicContent> {
    harmonics_with(st, beta_limit_deg, k_max, |b| b)
}

fn harmonics_with(
    st: &SteadyState,
    beta_limit_deg: f64,
    k_max: usize,
    coupling: impl Fn(f64) -> f64 + Copy,
) -> Result<HarmonicContent> {
    let bl = validate_beta_limit(beta_limit_deg)?.to_radians();
    validate_beta0(st.params.sigma, bl)?;
    let k_max = k_max.max(2);
    let mut a = vec![0.0; k_max + 1];
    let mut b = vec![0.0; k_max + 1];
    if st.mode == SteadyKind::Linear {
        // the linear waveform is not a flight from a stop: integrate it directly
        let p = &st.params;
        let (amp, phi2) = (p.linear_amplitude(), p.linear_phase());
        let gl = nodes(32);
        let m = 16;
        let h = TAU / m as f64;
        for j in 0..m {
            let mid = (j as f64 + 0.5) * h;
            for &(x, w) in gl.iter() {
                let t = mid + 0.5 * h * x;
                let g = coupling(bl * p.sigma * amp * (t - phi2).sin());
                let (s, c) = t.sin_cos();
                accumulate(&mut a, &mut b, s, c, 0.5 * h * w * g);
            }
        }
    } else {
        let mut rests = Vec::new();
        integrate_pieces(
            st,
            &st.pieces,
            bl,
            Quadrature::default(),
            coupling,
            |s, c, w, g| accumulate(&mut a, &mut b, s, c, w * g),
            |t0, t1, g| rests.push((t0, t1, g)),
        );
        for (t0, t1, g) in rests {
            a[0] += g * (t1 - t0);
            for k in 1..=k_max {
                let kf = k as f64;
                a[k] += g * ((kf * t0).cos() - (kf * t1).cos()) / kf;
                b[k] += g * ((kf * t1).sin() - (kf * t0).sin()) / kf;
            }
        }
    }
    let mean = a[0] / TAU;
    let amplitudes: Vec<f64> = (1..=k_max).map(|k| a[k].hypot(b[k]) / PI).collect();
    let largest = |even: bool| {
        (2..=k_max)
            .filter(|k| !even || k % 2 == 0)
            .map(|k| (k, amplitudes[k - 1]))
            .fold((0, 0.0), |acc, x| if x.1 > acc.1 { x } else { acc })
    };
    Ok(HarmonicContent {
        mean,
        largest_higher: largest(false),
        largest_even: largest(true),
        amplitudes,
    })
}

fn accumulate(a: &mut [f64], b: &mut [f64], s1: f64, c1: f64, wg: f64) {
    // a[0] holds the integral of gamma; a[k], b[k] those of gamma sin k t, gamma cos k t
    a[0] += wg;
    let (mut s, mut c) = (s1, c1);
    for k in 1..a.len() {
        a[k] += wg * s;
        b[k] += wg * c;
        let s_next = s * c1 + c * s1;
        c = c * c1 - s * s1;
        s = s_next;
    }
}

/// A line of figure 5: the inverse describing function along constant `sigma` or constant `Omega`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure5Line {
    /// The value held constant (`sigma` for [`Figure5::constant_sigma`], `Omega` otherwise).
    pub constant: f64,
    /// Default-branch values along the line, in the order of the varying parameter.
    pub points: Vec<DescribingFunction>,
    /// Other attracting branches met along the line (the jump region), from [`all_branches`].
    pub other_attracting: Vec<DescribingFunction>,
}

/// Data of figure 5 for one damping ratio: `1/|N|` against `180 - psi_1` (no plotting here).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure5 {
    /// Damping ratio.
    pub xi: f64,
    /// Stop angle, degrees.
    pub beta_limit_deg: f64,
    /// Lines of constant `sigma` (varying `Omega`).
    pub constant_sigma: Vec<Figure5Line>,
    /// Lines of constant `Omega` (varying `sigma`).
    pub constant_omega: Vec<Figure5Line>,
}

fn figure5_line(
    xi: f64,
    beta_limit_deg: f64,
    constant: f64,
    varying: &[f64],
    sigma_constant: bool,
) -> Result<Figure5Line> {
    use rayon::prelude::*;
    let rows: Vec<(DescribingFunction, Vec<DescribingFunction>)> = varying
        .par_iter()
        .map(|&v| {
            let (om, sg) = if sigma_constant {
                (v, constant)
            } else {
                (constant, v)
            };
            let main = describing_function(xi, om, sg, beta_limit_deg)?;
            let others: Vec<DescribingFunction> = all_branches(xi, om, sg, beta_limit_deg)?
                .into_iter()
                .filter(|b| b.value.attracting && (b.n() - main.n()).norm() > 1e-9)
                .collect();
            Ok((main, others))
        })
        .collect::<Result<_>>()?;
    let mut points = Vec::new();
    let mut other_attracting = Vec::new();
    for (m, o) in rows {
        points.push(m);
        other_attracting.extend(o);
    }
    Ok(Figure5Line {
        constant,
        points,
        other_attracting,
    })
}

/// Figure 5 data: for each `sigma` in `sigmas` a line over `omegas`, and for each `Omega` in `omegas_const`
/// a line over `sigmas_fine`. The paper draws `xi = 0.4` and `0.7`.
pub fn figure5(
    xi: f64,
    beta_limit_deg: f64,
    sigmas: &[f64],
    omegas: &[f64],
    omegas_const: &[f64],
    sigmas_fine: &[f64],
) -> Result<Figure5> {
    let constant_sigma = sigmas
        .iter()
        .map(|&s| figure5_line(xi, beta_limit_deg, s, omegas, true))
        .collect::<Result<_>>()?;
    let constant_omega = omegas_const
        .iter()
        .map(|&o| figure5_line(xi, beta_limit_deg, o, sigmas_fine, false))
        .collect::<Result<_>>()?;
    Ok(Figure5 {
        xi,
        beta_limit_deg,
        constant_sigma,
        constant_omega,
    })
}

/// Figure 5 on default grids for the paper's two damping ratios, `xi = 0.4` and `0.7`: lines of
/// constant `sigma` in {0.25, 0.5, ..., 3} over `Omega` = 0.2..2 (step 0.05), and lines of constant
/// `Omega` in {0.4, 0.6, ..., 2} over `sigma` = 0.25..3 (step 0.05).
pub fn figure5_paper(beta_limit_deg: f64) -> Result<Vec<Figure5>> {
    let sigmas: Vec<f64> = (1..=12).map(|k| 0.25 * k as f64).collect();
    let omegas: Vec<f64> = (0..=36).map(|k| 0.2 + 0.05 * k as f64).collect();
    let omegas_const: Vec<f64> = (0..=8).map(|k| 0.4 + 0.2 * k as f64).collect();
    let sigmas_fine: Vec<f64> = (0..=55).map(|k| 0.25 + 0.05 * k as f64).collect();
    [0.4, 0.7]
        .iter()
        .map(|&xi| {
            figure5(
                xi,
                beta_limit_deg,
                &sigmas,
                &omegas,
                &omegas_const,
                &sigmas_fine,
            )
        })
        .collect()
}

/// What coexists at one `(Omega, sigma)` point (from [`all_branches`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BranchPoint {
    /// Frequency ratio.
    pub omega_ratio: f64,
    /// Amplitude ratio.
    pub sigma: f64,
    /// Modes of the attracting steady states (mirror pairs of one-sided orbits counted once).
    pub attracting: Vec<SteadyKind>,
    /// Number of steady states found, attracting or not (mirror images counted separately).
    pub steady_states: usize,
    /// The linear response and an impacting one both attract (the jump band).
    pub coexistence: bool,
    /// A symmetric impacting orbit exists but none attracts, while a non-symmetric one does.
    pub symmetry_breaking: bool,
    /// Largest `|N_i - N_j|` between attracting branches (0 if only one).
    pub jump: f64,
    /// `|N|` of the default branch minus `|N|` of the paper's branch, when both exist (else 0).
    pub paper_error: f64,
}

/// A contiguous range of `sigma` at one `Omega` where a phenomenon occurs (grid resolution).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Band {
    /// `coexistence` or `symmetry-breaking`.
    pub kind: String,
    /// Frequency ratio.
    pub omega_ratio: f64,
    /// First grid `sigma` of the range.
    pub sigma_lo: f64,
    /// Last grid `sigma` of the range.
    pub sigma_hi: f64,
}

/// Map of coexisting steady states over an `(Omega, sigma)` grid for one `xi`, with the bands of
/// coexistence (jump) and symmetry breaking summarized per `Omega` (data for a later report).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BranchMap {
    /// Damping ratio.
    pub xi: f64,
    /// Stop angle, degrees.
    pub beta_limit_deg: f64,
    /// Every grid point, `Omega` outer, `sigma` inner.
    pub points: Vec<BranchPoint>,
    /// The bands.
    pub bands: Vec<Band>,
}

/// Computes a [`BranchMap`] (parallel over the grid; about a millisecond a point).
pub fn branch_map(
    xi: f64,
    beta_limit_deg: f64,
    omegas: &[f64],
    sigmas: &[f64],
) -> Result<BranchMap> {
    use rayon::prelude::*;
    let grid: Vec<(f64, f64)> = omegas
        .iter()
        .flat_map(|&o| sigmas.iter().map(move |&s| (o, s)))
        .collect();
    let points: Vec<BranchPoint> = grid
        .par_iter()
        .map(|&(om, sg)| {
            let all = all_branches(xi, om, sg, beta_limit_deg)?;
            let att: Vec<&DescribingFunction> = all
                .iter()
                .filter(|b| {
                    b.value.attracting && b.value.branch.side != Some(crate::labels::Stop::Lower)
                })
                .collect();
            let lin = att.iter().any(|b| b.mode == SteadyKind::Linear);
            let imp = att.iter().any(|b| b.mode != SteadyKind::Linear);
            let sym_exists = all.iter().any(|b| {
                matches!(
                    b.mode,
                    SteadyKind::Touch | SteadyKind::Dwell | SteadyKind::MultiImpact
                )
            });
            let sym_att = att.iter().any(|b| {
                matches!(
                    b.mode,
                    SteadyKind::Touch | SteadyKind::Dwell | SteadyKind::MultiImpact
                )
            });
            let asym_att = att
                .iter()
                .any(|b| matches!(b.mode, SteadyKind::OneSided | SteadyKind::Asymmetric));
            let mut jump: f64 = 0.0;
            for i in 0..att.len() {
                for j in i + 1..att.len() {
                    jump = jump.max((att[i].n() - att[j].n()).norm());
                }
            }
            let default = describing_function(xi, om, sg, beta_limit_deg)?;
            let paper_error = all
                .iter()
                .find(|b| b.paper_branch)
                .map_or(0.0, |pb| default.value.n_mag() - pb.value.n_mag());
            Ok(BranchPoint {
                omega_ratio: om,
                sigma: sg,
                attracting: att.iter().map(|b| b.mode).collect(),
                steady_states: all.len(),
                coexistence: lin && imp,
                symmetry_breaking: sym_exists && !sym_att && asym_att,
                jump,
                paper_error,
            })
        })
        .collect::<Result<_>>()?;
    let mut bands = Vec::new();
    for (kind, pick) in [
        (
            "coexistence",
            (|p: &BranchPoint| p.coexistence) as fn(&BranchPoint) -> bool,
        ),
        ("symmetry-breaking", |p: &BranchPoint| p.symmetry_breaking),
    ] {
        for col in points.chunks(sigmas.len().max(1)) {
            let mut start: Option<f64> = None;
            let mut last = 0.0;
            for p in col {
                if pick(p) {
                    start.get_or_insert(p.sigma);
                    last = p.sigma;
                } else if let Some(lo) = start.take() {
                    bands.push(Band {
                        kind: kind.into(),
                        omega_ratio: p.omega_ratio,
                        sigma_lo: lo,
                        sigma_hi: last,
                    });
                }
            }
            if let Some(lo) = start {
                bands.push(Band {
                    kind: kind.into(),
                    omega_ratio: col[0].omega_ratio,
                    sigma_lo: lo,
                    sigma_hi: last,
                });
            }
        }
    }
    Ok(BranchMap {
        xi,
        beta_limit_deg,
        points,
        bands,
    })
}

/// The describing function by event-driven numerical integration ([`crate::hybrid::engine_steady_state`],
/// the slow oracle), branch by branch: for each attracting closed-form steady state (only the default
/// one unless `every_branch`), the integration is started on that orbit's state at `tau = 0`, so it
/// settles on the same branch; the fundamental of `gamma` comes from the integrated orbit. Unstable
/// orbits cannot be reached by integration and are not reported. The mode and branch label are the
/// closed form's, after checking that the integrated orbit meets the stops the same way (rest, touch
/// or none) and has the same symmetry (mean of `gamma` zero or not).
pub fn by_integration(
    xi: f64,
    omega_ratio: f64,
    sigma: f64,
    beta_limit_deg: f64,
    every_branch: bool,
) -> Result<Vec<DescribingFunction>> {
    use crate::hybrid::{engine_steady_state, ResponseKind, SteadyStateSettings};
    let bl = validate_beta_limit(beta_limit_deg)?;
    let p = EngineParams::new(xi, omega_ratio, sigma)?;
    let states = if every_branch {
        actuator::all_steady_states(&p)?
            .into_iter()
            .filter(SteadyState::attracting)
            .collect()
    } else {
        vec![actuator::steady_state(&p)?]
    };
    let settings = SteadyStateSettings::default();
    let mut out = Vec::with_capacity(states.len());
    for st in &states {
        let (x0, v0) = st.delta_and_rate(0.0);
        let orbit =
            engine_steady_state(xi, omega_ratio, sigma, bl.to_radians(), [x0, v0], &settings)?;
        let rests = st
            .events
            .iter()
            .any(|e| e.kind == crate::labels::EventKind::Arrive);
        let expect = match st.mode {
            SteadyKind::Linear => ResponseKind::NonImpacting,
            _ if rests => ResponseKind::Dwelling,
            _ => ResponseKind::Touching,
        };
        let same_symmetry = (orbit.gamma_mean.abs() < 1e-9) == st.symmetric;
        if orbit.kind != expect || !same_symmetry {
            return Err(crate::Error::Numerical {
                what: "describing function by integration",
                detail: format!(
                    "started on branch `{}` at xi = {xi}, omega-ratio = {omega_ratio}, sigma = {sigma}, \
                     the integration settled on a {:?} orbit (gamma mean {:e})",
                    st.branch, orbit.kind, orbit.gamma_mean
                ),
            });
        }
        let g = orbit.gamma_fundamental;
        let f = Complex64::from_polar(g.amplitude, g.phase);
        out.push(from_fundamental(st, bl, f));
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// The engine as a harmonic-balance nonlinearity (crate::balance)
// ---------------------------------------------------------------------------------------------

use crate::error::Error;
use crate::nonlinearity::Nonlinearity;

/// Where the default engine branch is the linear response with `sigma A` at least this (`A` the
/// engine's linear amplitude ratio, grazing at `sigma A = 1`), [`EngineDf`] also looks for the
/// attracting impacting steady states that coexist with it in the jump band.
pub const JUMP_SCAN: f64 = 0.85;

/// The paper's nonlinearity: the control engine with stops followed by `gamma = sin(beta)`
/// ([`crate::describing`], eqs. (7)-(17)), dimensioned by `wn` (`Omega = w/wn`, eq. (10)).
///
/// With `every_branch = false` (the default of [`EngineDf::new`]) the default, attracting steady
/// state of [`crate::describing::describing_function`] is used (about 4 us a value), and, where that
/// is the linear response with `sigma A >= JUMP_SCAN` ([`JUMP_SCAN`]), also the attracting dwell and
/// single-touch states that coexist with it in the jump band ([`crate::actuator::impacting_attractors`],
/// a few microseconds more); with `true`
/// every coexisting steady state ([`crate::describing::all_branches`], about 0.3 ms a value) is a
/// branch, attracting ones first, mirror images (equal `N`) listed once. Where the engine has no
/// period-one steady state (thin windows next to grazing; the actuator reports
/// [`Error::NoConvergence`]) there is no describing function and no branch: continuation ends there
/// with [`crate::balance::BranchEnd::BranchLost`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineDf {
    /// Engine damping ratio, in (0, 1).
    pub xi: f64,
    /// Engine natural frequency, rad/s.
    pub wn: f64,
    /// Stop angle `beta_l`, degrees in (0, 90] (default 90).
    pub beta_limit_deg: f64,
    /// Use every coexisting steady state, not only the default one.
    pub every_branch: bool,
    /// What the engine drives: `gamma = sin(beta)` (the paper's, [`EngineDf::new`]) or `beta`
    /// itself ([`EngineDf::with_coupling`]; then `N` is the fundamental of `beta` over `beta0`,
    /// [`fundamental_of_beta`], on the same steady states and branches).
    pub coupling: crate::nonlinearity::Coupling,
}

impl EngineDf {
    /// The default-branch engine describing function; checks the parameters.
    pub fn new(xi: f64, wn: f64, beta_limit_deg: f64) -> Result<Self> {
        crate::error::require_open("xi", xi, 0.0, 1.0)?;
        require_positive("wn", wn)?;
        crate::error::require_open_closed("beta-limit", beta_limit_deg, 0.0, 90.0)?;
        Ok(EngineDf {
            xi,
            wn,
            beta_limit_deg,
            every_branch: false,
            coupling: crate::nonlinearity::Coupling::Sine,
        })
    }
    /// The same with another coupling.
    pub fn with_coupling(self, coupling: crate::nonlinearity::Coupling) -> Self {
        EngineDf { coupling, ..self }
    }

    /// [`Nonlinearity::branches`] with the identity coupling: the steady states and their order
    /// are those of the sine coupling's branches (the default state, with the attracting impacting
    /// states of the jump band; or every state, attracting paper branch first, equal `N` once),
    /// and `N = fundamental_of_beta / beta0`.
    fn identity_branches(&self, sigma: f64, w: f64) -> Result<Vec<DfPoint>> {
        use crate::actuator::{
            all_steady_states, impacting_attractors, steady_state, EngineParams,
        };
        let bl = self.beta_limit_deg.to_radians();
        let p = EngineParams::new(self.xi, w / self.wn, sigma)?;
        let to = |st: &crate::actuator::SteadyState| DfPoint {
            n: fundamental_of_beta(st, bl, Quadrature::default()) / (sigma * bl),
            branch: st.branch,
            attracting: st.attracting(),
        };
        let states = if self.every_branch {
            let mut all = all_steady_states(&p)?;
            all.sort_by_key(|d| (!(d.attracting() && d.paper_branch), !d.attracting()));
            all
        } else {
            match steady_state(&p) {
                Ok(st) => {
                    let jump =
                        st.mode == SteadyKind::Linear && sigma * p.linear_amplitude() >= JUMP_SCAN;
                    let mut v = vec![st];
                    if jump {
                        v.extend(
                            impacting_attractors(&p)?
                                .into_iter()
                                .filter(|s| s.attracting()),
                        );
                    }
                    v
                }
                Err(Error::NoConvergence {
                    solver: "actuator steady state",
                    ..
                }) => Vec::new(),
                Err(e) => return Err(e),
            }
        };
        let mut out: Vec<DfPoint> = Vec::with_capacity(states.len());
        for st in &states {
            let d = to(st);
            if !out
                .iter()
                .any(|o| (o.n - d.n).norm() <= 1e-12 * d.n.norm().max(1e-300))
            {
                out.push(d);
            }
        }
        Ok(out)
    }
    /// The same with every coexisting branch.
    pub fn with_every_branch(self) -> Self {
        EngineDf {
            every_branch: true,
            ..self
        }
    }
    fn state(
        &self,
        sigma: f64,
        w: f64,
        branch: &crate::labels::BranchLabel,
    ) -> Result<Option<crate::actuator::SteadyState>> {
        use crate::actuator::{all_steady_states, steady_state, EngineParams};
        let p = EngineParams::new(self.xi, w / self.wn, sigma)?;
        let default = if self.every_branch {
            None
        } else {
            Some(steady_state(&p)?)
        };
        match default {
            Some(st) if st.branch == *branch => Ok(Some(st)),
            // the default mode's other branches are the jump band's attractors (cheap searches,
            // any damping)
            Some(_) => Ok(crate::actuator::impacting_attractors(&p)?
                .into_iter()
                .find(|s| s.branch == *branch)),
            None => Ok(all_steady_states(&p)?
                .into_iter()
                .find(|s| s.branch == *branch)),
        }
    }
}

/// `N` rebuilt from `|N|` and its phase in degrees, as harmonic balance has always received the
/// engine's value (the closed form's table rows stored it so before [`DfPoint`] held `N` itself).
///
/// The change is a perturbation of `N` by about one unit in the last place, but the paper's
/// boundaries and checkpoints are not that robust: with `N` passed directly, the continuation of
/// one figure-12 curve (`xi = 0.4, a0 = 30, wn = 3`) takes another path (one branch of 125
/// points instead of a lost branch of 75 and a restart), the stability of a few points next to
/// the linear crossings, where `sigma -> 0` and the Loeb determinant is round-off, flips between
/// `stable`, `unstable` and `indeterminate`, and the checkpoints' finite-difference Floquet
/// multipliers move by up to 2e-4 (measured; `hazards.md`). So the report's digest
/// (`dfstab-cli/tests/regression.rs`) is kept by keeping this path.
fn via_polar_degrees(v: DfPoint) -> DfPoint {
    DfPoint {
        n: Complex64::from_polar(v.n_mag(), v.n_phase_deg().to_radians()),
        ..v
    }
}

impl Nonlinearity for EngineDf {
    fn branches(&self, sigma: f64, w: f64) -> Result<Vec<DfPoint>> {
        use crate::actuator::{impacting_attractors, EngineParams};
        if self.coupling == crate::nonlinearity::Coupling::Identity {
            return self.identity_branches(sigma, w);
        }
        use crate::describing::{all_branches, describing_function, of_state};
        let om = w / self.wn;
        let to = |d: crate::describing::DescribingFunction| via_polar_degrees(d.value);
        if !self.every_branch {
            return match describing_function(self.xi, om, sigma, self.beta_limit_deg) {
                Ok(d) => {
                    let first = to(d);
                    // Below `MIN_ENUMERATION_OMEGA` the jump scan is refused for its cost; there
                    // an impacting attractor can coexist with the linear response only within
                    // O(Omega) of grazing (see `crate::quasistatic`).
                    if first.branch
                        != crate::labels::BranchLabel::of(crate::labels::BranchKind::Linear)
                        || om < crate::actuator::MIN_ENUMERATION_OMEGA
                        || sigma * EngineParams::new(self.xi, om, sigma)?.linear_amplitude()
                            < JUMP_SCAN
                    {
                        return Ok(vec![first]);
                    }
                    // Close below grazing the linear response may coexist with an attracting
                    // impacting one (the jump band): those are branches too.
                    let mut out = vec![first];
                    let ep = EngineParams::new(self.xi, om, sigma)?;
                    for st in impacting_attractors(&ep)? {
                        let p = to(of_state(&st, self.beta_limit_deg)?);
                        if p.attracting
                            && !out
                                .iter()
                                .any(|o| (o.n - p.n).norm() <= 1e-12 * p.n.norm().max(1e-300))
                        {
                            out.push(p);
                        }
                    }
                    Ok(out)
                }
                // No period-one steady state (thin windows next to grazing where the response has a
                // longer period): the describing function does not exist there, which is "no branch".
                Err(Error::NoConvergence {
                    solver: "actuator steady state",
                    ..
                }) => Ok(Vec::new()),
                Err(e) => Err(e),
            };
        }
        let mut all = all_branches(self.xi, om, sigma, self.beta_limit_deg)?;
        all.sort_by_key(|d| (!(d.value.attracting && d.paper_branch), !d.value.attracting));
        let mut out: Vec<DfPoint> = Vec::with_capacity(all.len());
        for d in all {
            let p = to(d);
            if !out
                .iter()
                .any(|o| (o.n - p.n).norm() <= 1e-12 * p.n.norm().max(1e-300))
            {
                out.push(p);
            }
        }
        Ok(out)
    }
    fn harmonics(
        &self,
        sigma: f64,
        w: f64,
        branch: &crate::labels::BranchLabel,
        k_max: usize,
    ) -> Result<Option<Vec<f64>>> {
        let p = crate::actuator::EngineParams::new(self.xi, w / self.wn, sigma)?;
        if !self.every_branch && crate::quasistatic::applies(&p) {
            return Ok((*branch == crate::quasistatic::branch_label(&p)).then_some(
                crate::quasistatic::harmonic_amplitudes(
                    &p,
                    validate_beta_limit(self.beta_limit_deg)?.to_radians(),
                    k_max.max(2),
                )?,
            ));
        }
        match self.state(sigma, w, branch) {
            Ok(Some(st)) => Ok(Some(match self.coupling {
                crate::nonlinearity::Coupling::Sine => {
                    crate::describing::harmonics(&st, self.beta_limit_deg, k_max)?.amplitudes
                }
                crate::nonlinearity::Coupling::Identity => {
                    harmonics_of_beta(&st, self.beta_limit_deg, k_max)?.amplitudes
                }
            })),
            Ok(None) | Err(Error::NoConvergence { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }
    fn beta_limit_rad(&self) -> f64 {
        self.beta_limit_deg.to_radians()
    }
}
