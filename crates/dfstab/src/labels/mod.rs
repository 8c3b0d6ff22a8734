//! The library's shared vocabulary: the small typed values that every layer speaks, defined once.
//!
//! This module sits at the bottom of the library: it imports nothing of the crate but
//! [`crate::error`], so every other module may use it.
//!
//! * [`DfPoint`]: the one describing-function value, `N` with its branch and whether the element's
//!   steady state on that branch attracts. Every describing function returns it
//!   ([`crate::nonlinearity::Nonlinearity::branches`]); the sampled tables wrap it with their
//!   coordinates ([`crate::describing::DescribingFunction`] for the engine's `(xi, Omega, sigma)`,
//!   [`crate::statics::DescribingPoint`] for a static element's amplitude,
//!   [`crate::loop_report::DfSample`] for a loop's `(sigma, w)`), and their magnitude and phase
//!   columns are computed from it by its methods, in one place.
//! * [`BranchLabel`] and [`BranchKind`]: which of several coexisting steady states (or
//!   describing-function branches) a value belongs to.
//! * [`BranchEnd`]: why a branch ended, for the traced describing-function curves and the
//!   continued exact orbits alike.
//! * [`Attraction`]: whether a steady state (a branch) attracts.
//! * [`Stop`] and [`EventKind`]: the engine's two stops and what happens at one (touch, arrival
//!   with a rest, release), for the closed form ([`crate::actuator`]) and the event-driven
//!   integration ([`crate::hybrid`]) alike.
//! * [`StaticKind`]: the kind of a static element without its parameters.
//!
//! # Branch labels
//!
//! A [`BranchLabel`] is built where the steady states are found
//! ([`crate::actuator::all_steady_states`] labels the engine's orbits; every other nonlinearity has
//! one branch named after it) and compared field by field. Its [`Display`](std::fmt::Display) form,
//! which is also its serde form, is the label printed in tables, JSON and CSV:
//!
//! ```text
//! base ["-mirror"] ["-marginal" | "-unstable"] ["-" index, index >= 2]
//! base = linear | touch | dwell | multi-impact-N | one-sided-upper | one-sided-lower
//!      | asymmetric-N | saturated | saturation | dead-zone | relay | relay-hysteresis
//!      | backlash | sine | rate-limit | python
//! ```
//!
//! e.g. `touch`, `dwell`, `one-sided-upper`, `asymmetric-4-mirror`, `touch-unstable-2` (the second
//! unstable touching orbit). [`std::str::FromStr`] reads the same form back.
//!
//! ```
//! use dfstab::labels::{Attraction, BranchKind, BranchLabel, Stop};
//! let b = BranchLabel { attraction: Attraction::Unstable, index: 2, ..BranchLabel::of(BranchKind::Touch) };
//! assert_eq!(b.to_string(), "touch-unstable-2");
//! assert_eq!("touch-unstable-2".parse::<BranchLabel>().unwrap(), b);
//! let side = BranchLabel { side: Some(Stop::Lower), ..BranchLabel::of(BranchKind::OneSided) };
//! assert_eq!(side.to_string(), "one-sided-lower");
//! ```

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

mod branch;
mod branch_end;

pub(crate) use branch::serialize_or_empty;
pub use branch::{BranchKind, BranchLabel};
pub use branch_end::BranchEnd;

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

/// Local stability of a steady state (of a branch) from its Floquet multipliers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Attraction {
    /// All multipliers strictly inside the unit circle: nearby motions settle on it.
    Attracting,
    /// A multiplier on the unit circle (to 1e-9): a bifurcation point.
    Marginal,
    /// A multiplier outside the unit circle: it exists but is not observed.
    Unstable,
}

/// One of the engine's two stops: `beta = +beta_l` (upper) or `-beta_l` (lower); in the closed
/// form's units `delta = +-1/sigma`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stop {
    /// `beta = +beta_l` (`delta = +1/sigma`).
    Upper,
    /// `beta = -beta_l` (`delta = -1/sigma`).
    Lower,
}

impl Stop {
    /// +1 for the upper stop, -1 for the lower.
    pub fn sign(self) -> f64 {
        match self {
            Stop::Upper => 1.0,
            Stop::Lower => -1.0,
        }
    }

    /// The other stop.
    pub fn opposite(self) -> Stop {
        match self {
            Stop::Upper => Stop::Lower,
            Stop::Lower => Stop::Upper,
        }
    }
}

/// What happens to the engine at a stop (eqs. (A2)-(A3): the velocity is set to zero on arrival).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EventKind {
    /// Arrives at the stop and leaves at once (the drive already points inward).
    Touch,
    /// Arrives at the stop and rests on it, the drive pushing outward (paper's `tau_1`, `tau_3`).
    Arrive,
    /// Leaves the stop after a rest, when the drive turns inward (paper's `tau_2`, `tau_4`).
    Release,
}

/// The kind of a static nonlinearity, without its parameters (kebab-case names as in files and on
/// the command line; the elements with their parameters are
/// [`crate::statics::StaticNonlinearity`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StaticKind {
    /// Ideal saturation.
    Saturation,
    /// Dead zone.
    DeadZone,
    /// Ideal relay.
    Relay,
    /// Relay with hysteresis.
    RelayHysteresis,
    /// Backlash (play).
    Backlash,
    /// The element `y = sin(x)`.
    Sine,
    /// Piecewise linear through a table of points.
    Table,
    /// A polynomial.
    Polynomial,
    /// Dead zone plus relay.
    ThreeLevelRelay,
    /// Saturation with separate lower and upper limits.
    AsymmetricSaturation,
}

impl StaticKind {
    /// Every kind, in the order of [`crate::statics`]' table.
    pub const ALL: [StaticKind; 10] = [
        StaticKind::Saturation,
        StaticKind::DeadZone,
        StaticKind::Relay,
        StaticKind::RelayHysteresis,
        StaticKind::Backlash,
        StaticKind::Sine,
        StaticKind::Table,
        StaticKind::Polynomial,
        StaticKind::ThreeLevelRelay,
        StaticKind::AsymmetricSaturation,
    ];

    /// The kebab-case name (`saturation`, `dead-zone`, `relay`, `relay-hysteresis`, `backlash`,
    /// `sine`).
    pub fn name(self) -> &'static str {
        match self {
            StaticKind::Saturation => "saturation",
            StaticKind::DeadZone => "dead-zone",
            StaticKind::Relay => "relay",
            StaticKind::RelayHysteresis => "relay-hysteresis",
            StaticKind::Backlash => "backlash",
            StaticKind::Sine => "sine",
            StaticKind::Table => "table",
            StaticKind::Polynomial => "polynomial",
            StaticKind::ThreeLevelRelay => "three-level-relay",
            StaticKind::AsymmetricSaturation => "asymmetric-saturation",
        }
    }
}

impl std::fmt::Display for StaticKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The kind of a loop's nonlinear element, without its parameters (the element with its parameters
/// is [`crate::nonlinearity::Element`]). Printed as the kebab-case name of loop files:
/// `saturation`, ..., `sine`, `rate-limit`, `engine`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ElementKind {
    /// A static element.
    Static(StaticKind),
    /// The ideal rate limiter.
    RateLimit,
    /// The control engine with hard stops.
    Engine,
}

impl ElementKind {
    /// The kebab-case name (`saturation`, ..., `sine`, `rate-limit`, `engine`).
    pub fn name(self) -> &'static str {
        match self {
            ElementKind::Static(k) => k.name(),
            ElementKind::RateLimit => "rate-limit",
            ElementKind::Engine => "engine",
        }
    }
}

impl std::fmt::Display for ElementKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
