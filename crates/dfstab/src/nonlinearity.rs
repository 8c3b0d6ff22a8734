//! One nonlinearity abstraction for every loop: the element between the linear part's output `e`
//! and its input `u`.
//!
//! [`Element`] names every nonlinearity dfstab knows: the static ones of [`crate::statics`]
//! (saturation, dead zone, relay, relay with hysteresis, backlash, `sin x`), the ideal rate limiter,
//! and the paper's control engine with hard stops followed by its thrust coupling (eqs. (3)-(4),
//! `gamma = sin(beta)`).
//!
//! [`Nonlinearity`] is what harmonic balance asks of an element: its describing function with
//! every branch, each a [`DfPoint`] ([`crate::labels`]), at an amplitude and a frequency.
//!
//! A loop's nonlinearity is a [`Chain`] of elements and linear blocks ([`chain`]); a single
//! element is a chain of one.

pub mod chain;
mod grid;
pub mod ring;

pub use chain::{Chain, LinearBlock, Stage};
pub use grid::DfGrid;
pub use ring::{Block, Ring};

use serde::{Deserialize, Serialize};

use crate::error::{require_open_closed, require_positive, Result};
use crate::labels::{BranchLabel, DfPoint, ElementKind};
use crate::poly::Poly;
use crate::statics::StaticNonlinearity;
use crate::tf::Tf;

/// An amplitude- and frequency-dependent describing function `N(beta0, w)` with branches (eq. (25)).
///
/// `sigma = beta0/beta_l` (eq. (10)), `w` in rad/s. The first branch returned is the default one
/// (the attracting branch the paper uses); further entries are coexisting steady states.
pub trait Nonlinearity: Sync {
    /// Every branch of `N` at `(sigma, w)`; empty where none exists.
    fn branches(&self, sigma: f64, w: f64) -> Result<Vec<DfPoint>>;
    /// Amplitudes `gamma_k`, `k = 1..=k_max`, of the output on `branch` (for the filter hypothesis);
    /// `None` when the nonlinearity cannot give them.
    fn harmonics(
        &self,
        sigma: f64,
        w: f64,
        branch: &BranchLabel,
        k_max: usize,
    ) -> Result<Option<Vec<f64>>>;
    /// The stop (or saturation) angle `beta_l` in radians, to turn `sigma` into `beta0`.
    fn beta_limit_rad(&self) -> f64;
    /// The lower edge of the amplitudes where `N` is defined, when `N` is defined and nonzero on the
    /// edge itself (the relay with hysteresis: `A = h`, below which it never switches); `None`
    /// (the default) when `N` is defined down to zero amplitude. Harmonic balance can have its
    /// solution exactly on such an edge, where the grid search and Newton's method (whose steps
    /// would leave the domain) cannot reach it: [`crate::balance::limit_cycles`] solves the balance
    /// on the edge as well.
    fn domain_edge(&self) -> Option<f64> {
        None
    }
    /// [`Nonlinearity::branches`] at every node of the grid `sigmas x ws`, row by row (node
    /// `i * ws.len() + j` at `(sigmas[i], ws[j])`), rows in parallel: what
    /// [`crate::balance::DfTable`] tabulates. A nonlinearity whose work separates by axis
    /// overrides it with the same values ([`crate::ring::RingDf`]).
    fn tabulate(&self, sigmas: &[f64], ws: &[f64]) -> Result<DfGrid> {
        use rayon::prelude::*;
        let rows = sigmas
            .par_iter()
            .map(|&sigma| {
                let mut row = DfGrid::with_capacity(ws.len());
                for &w in ws {
                    crate::cancel::check()?;
                    row.push(self.branches(sigma, w)?);
                }
                Ok(row)
            })
            .collect::<Result<Vec<DfGrid>>>()?;
        Ok(DfGrid::concat(&rows))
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
///
/// The static variant is the large one (a table holds up to
/// [`crate::statics::shapes::MAX_TABLE_POINTS`] points inline): kept inline so that elements stay
/// `Copy`, as every analysis takes them by value.
#[allow(clippy::large_enum_variant)]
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
                // The element's own domain: what its model (eqs. (3)-(4)) and the linear analyses
                // take. The describing function's searches take less (0 < xi < 1,
                // wn <= MAX_ENGINE_WN): `ElementDf::new` refuses the rest, so harmonic balance,
                // boundaries, verification and studies refuse it at every entry point, while
                // the linear analyses and the time domain keep the wider range.
                crate::linear::require_engine_xi(xi)?;
                if !(wn > 0.0 && wn <= crate::linear::MAX_WN) {
                    return Err(crate::error::Error::invalid(
                        "wn",
                        wn,
                        format!(
                            "must be in (0, {:e}] rad/s (the describing function needs wn <= {} rad/s, see dfstab::limits)",
                            crate::linear::MAX_WN,
                            crate::limits::MAX_ENGINE_WN
                        ),
                    ));
                }
                require_open_closed("beta_limit_deg", beta_limit_deg, 0.0, 90.0)?;
                Ok(())
            }
        }
    }

    /// The lower edge of the element's describing-function domain where `N` is nonzero on the
    /// edge ([`Nonlinearity::domain_edge`]): `h` for a relay with hysteresis of half-width
    /// `h > 0`, `None` for every other element.
    pub fn domain_edge(&self) -> Option<f64> {
        match self {
            Element::Static { element } => element.domain_edge(),
            Element::RateLimit { .. } | Element::Engine { .. } => None,
        }
    }

    /// Whether the element's small-signal gain is zero (a dead zone of half-width `> 0`, a backlash
    /// with a gap): small motions inside the band leave the loop open
    /// ([`crate::linear::small_motions_rest`]).
    pub fn has_dead_band(&self) -> bool {
        if let Element::Static { element } = self {
            if matches!(
                element,
                StaticNonlinearity::Table { .. }
                    | StaticNonlinearity::Polynomial { .. }
                    | StaticNonlinearity::ThreeLevelRelay { .. }
                    | StaticNonlinearity::AsymmetricSaturation { .. }
            ) {
                return element.small_signal_gain().is_ok_and(|g| g == 0.0);
            }
        }
        matches!(
            self,
            Element::Static {
                element: StaticNonlinearity::DeadZone { half_width, .. }
                    | StaticNonlinearity::Backlash {
                        half_gap: half_width,
                        ..
                    }
            } if *half_width > 0.0
        )
    }

    /// The element's kind, without its parameters (printed `saturation`, ..., `rate-limit`,
    /// `engine`).
    pub fn kind(&self) -> ElementKind {
        match self {
            Element::Static { element } => ElementKind::Static(element.kind()),
            Element::RateLimit { .. } => ElementKind::RateLimit,
            Element::Engine { .. } => ElementKind::Engine,
        }
    }

    /// The small-signal linearisation `Nlin(s)` of the element (its describing function as the
    /// amplitude tends to zero): the engine's `wn^2/(s^2 + 2 xi wn s + wn^2)` (times `cos 0 = 1` for
    /// `sin`), the slope of saturation and backlash without gap, 0 for a dead zone or a backlash with
    /// a gap (the loop is open for small signals), 1 for `sin x` and the rate limiter.
    ///
    /// # Errors
    ///
    /// The relays have no small-signal gain (infinite at zero amplitude): linear stability is not
    /// defined for them.
    pub fn linearisation(&self) -> Result<Tf> {
        let k = |g: f64| Tf {
            num: Poly::constant(g),
            den: Poly::constant(1.0),
        };
        Ok(match *self {
            Element::Engine { xi, wn, .. } => crate::linear::engine_tf(xi, wn),
            Element::RateLimit { .. } => k(1.0),
            Element::Static { element } => match element {
                StaticNonlinearity::Saturation { slope, .. } => k(slope),
                StaticNonlinearity::DeadZone { slope, half_width } => {
                    k(if half_width > 0.0 { 0.0 } else { slope })
                }
                StaticNonlinearity::Backlash { slope, half_gap } => {
                    k(if half_gap > 0.0 { 0.0 } else { slope })
                }
                StaticNonlinearity::Sine => k(1.0),
                other @ (StaticNonlinearity::Table { .. }
                | StaticNonlinearity::Polynomial { .. }
                | StaticNonlinearity::ThreeLevelRelay { .. }
                | StaticNonlinearity::AsymmetricSaturation { .. }) => k(other.small_signal_gain()?),
                StaticNonlinearity::Relay { .. } | StaticNonlinearity::RelayHysteresis { .. } => {
                    return Err(crate::error::Error::invalid(
                        "nonlinearity",
                        f64::INFINITY,
                        format!(
                            "a {} has no small-signal gain, so the linear loop is not defined",
                            self.kind().name()
                        ),
                    ))
                }
            },
        })
    }
}
