//! One nonlinearity abstraction for every loop: the element between the linear part's output `e`
//! and its input `u`.
//!
//! [`Element`] names every nonlinearity dfstab knows: the static ones of [`crate::statics`]
//! (saturation, dead zone, relay, relay with hysteresis, backlash, `sin x`), the ideal rate limiter,
//! and the paper's control engine with hard stops followed by its thrust coupling (eqs. (3)-(4),
//! `gamma = sin(beta)`).
//!
//! [`DfPoint`] is the one describing-function value of the library: `N` with its branch and
//! whether the element's steady state on that branch attracts. Every describing function returns
//! it ([`crate::balance::Nonlinearity::branches`]); the sampled tables wrap it with their
//! coordinates ([`crate::describing::DescribingFunction`] for the engine's `(xi, Omega, sigma)`,
//! [`crate::statics::DescribingPoint`] for a static element's amplitude,
//! [`crate::loop_report::DfSample`] for a loop's `(sigma, w)`), and their magnitude and phase
//! columns are computed from it by the methods below, in one place.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::branch::BranchLabel;
use crate::error::{require_open, require_open_closed, require_positive, Result};
use crate::statics::StaticNonlinearity;

/// One value of a describing function on one branch (eq. (9)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DfPoint {
    /// `N`: the fundamental of the output over the input amplitude (per radian of command for the
    /// engine, `gamma_1/beta0 e^{j psi_1}`).
    pub n: Complex64,
    /// Branch label, stable along a branch (e.g. `linear`, `touch`, `dwell`).
    pub branch: BranchLabel,
    /// Whether the nonlinearity's steady state on this branch attracts.
    pub attracting: bool,
}

impl DfPoint {
    /// `|N|`.
    pub fn n_mag(&self) -> f64 {
        self.n.norm()
    }
    /// `arg N`, degrees in `(-180, 180]` (negative = lag; `psi_1` of the paper).
    pub fn n_phase_deg(&self) -> f64 {
        self.n.arg().to_degrees()
    }
    /// `|1/N| = |-1/N|`; `None` where `N = 0` (dead zone and backlash below the breakpoint).
    pub fn inv_mag(&self) -> Option<f64> {
        let m = self.n_mag();
        (m > 0.0).then(|| 1.0 / m)
    }
    /// `arg(1/N) = -arg N`, degrees in `[-180, 180)`; `None` where `N = 0`.
    pub fn inv_phase_deg(&self) -> Option<f64> {
        // `+ 0.0` turns -0 into +0 for the real describing functions.
        (self.n_mag() > 0.0).then(|| -self.n_phase_deg() + 0.0)
    }
    /// `-1/N`, the critical locus of the describing-function stability test (`1 + N G = 0` where
    /// `G = -1/N`); `None` where `N = 0`.
    pub fn critical(&self) -> Option<Complex64> {
        (self.n_mag() > 0.0).then(|| -self.n.inv())
    }
    /// The phase of `-1/N` as the paper's figure 5 draws it: `180 - psi_1`, degrees in
    /// `[0, 360)`.
    pub fn critical_phase_deg(&self) -> f64 {
        180.0 - self.n_phase_deg()
    }
}

/// How the engine angle `beta` becomes the control input `u` of the linear part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Coupling {
    /// `u = sin(beta)`: the thrust of a swivelling engine (the paper's model, eq. (1)-(2)).
    Sine,
    /// `u = beta`: the small-angle form (the engine with stops alone; its describing function is
    /// the fundamental of `beta` over `beta0`, [`crate::describing::fundamental_of_beta`]; loop
    /// file key `coupling = "identity"`).
    Identity,
}

/// The nonlinear element of a loop, with its parameters (units of the element's input unless said).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Element {
    /// A memoryless or hysteretic static element.
    Static {
        /// The element.
        element: StaticNonlinearity,
    },
    /// The ideal rate limiter: the output follows the input with `|du/dt| <= rate`.
    RateLimit {
        /// Largest output rate, input units per second (> 0).
        rate: f64,
    },
    /// The control engine with hard stops (eqs. (3)-(4)) followed by its coupling.
    Engine {
        /// Damping ratio, `>= 0` (the time domain takes any; the describing function, whose
        /// closed form is written for underdamped engines, refuses those outside (0, 1)).
        xi: f64,
        /// Natural frequency, rad/s (> 0).
        wn: f64,
        /// Stop angle, degrees in (0, 90].
        beta_limit_deg: f64,
        /// `sin(beta)` (the paper) or `beta`.
        coupling: Coupling,
    },
}

impl Element {
    /// The paper's engine: stops at `beta_limit_deg`, `u = sin(beta)`.
    pub fn engine(xi: f64, wn: f64, beta_limit_deg: f64) -> Result<Self> {
        let e = Element::Engine {
            xi,
            wn,
            beta_limit_deg,
            coupling: Coupling::Sine,
        };
        e.validate()?;
        Ok(e)
    }

    /// Checks the parameters; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        match *self {
            Element::Static { element } => element.validate(),
            Element::RateLimit { rate } => require_positive("rate", rate).map(|_| ()),
            Element::Engine {
                xi,
                wn,
                beta_limit_deg,
                ..
            } => {
                crate::error::require_non_negative("xi", xi)?;
                require_positive("wn", wn)?;
                require_open_closed("beta_limit_deg", beta_limit_deg, 0.0, 90.0)?;
                Ok(())
            }
        }
    }

    /// The kebab-case name of the element's kind (`saturation`, ..., `rate-limit`, `engine`).
    pub fn kind_name(&self) -> &'static str {
        match self {
            Element::Static { element } => element.kind().name(),
            Element::RateLimit { .. } => "rate-limit",
            Element::Engine { .. } => "engine",
        }
    }
}
