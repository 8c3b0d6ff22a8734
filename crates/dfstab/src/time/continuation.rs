//! Pseudo-arclength continuation of exact periodic orbits of the general loop in its gain, with
//! the detection and location of their bifurcations.
//!
//! # Method
//!
//! A periodic orbit at gain `p` is a zero of `F(y, p) = P(y; p) - y`, `P` the return map of
//! [`crate::time::orbit`] on the Newton variables `y` (the section `e' = 0` falling). In scaled
//! coordinates `z = (y_i / r_i, p / r_p)` (`r_i` the range of component `i` over the first orbit,
//! `r_p = max(|p_0|, 1)`) the branch is followed by Keller's pseudo-arclength method (Kuznetsov
//! 2004, sec. 10.2):
//!
//! - **Predictor** `z_pred = z_j + ds tau_j`, `tau_j` the unit tangent, the null vector of
//!   `[D_y F, D_p F]` oriented by `tau_{j-1}` (`[D_y F, D_p F; tau_{j-1}^T] tau_j = [0; 1]`).
//! - **Corrector**: Newton on `F(z) = 0`, `tau_j^T (z - z_pred) = 0` (a hyperplane through the
//!   predictor). `D_y F = DP - I` is the exact monodromy ([`crate::time::monodromy`]); `D_p F`
//!   is a forward difference in the gain (relative step [`ContinuationSettings::gain_step`]),
//!   which only affects the rate of convergence and the tangent, not the converged orbit.
//! - **Step control**: `ds` grows by 1.5 after a corrector of at most 3 iterations, shrinks by
//!   0.7 after more than 5, is halved after a failure or a turn of the tangent by more than 30
//!   degrees; the branch ends below `ds_min`. At a fold the extended matrix stays regular, so
//!   the branch turns round the fold without special treatment.
//!
//! # Bifurcations
//!
//! Between consecutive points the non-trivial multipliers (eigenvalues of `DP` on the section's
//! tangent space) are counted outside the unit circle: real positive, real negative, complex.
//! The test functions, all smooth along the branch, and what their sign change means:
//!
//! | kind | detected by | located as the zero of |
//! |------|-------------|------------------------|
//! | fold (a multiplier through +1, the branch turns back in the gain) | `tau_p` changes sign | `tau_p` |
//! | symmetry breaking (+1, no turn, half-wave symmetric orbit; else a branch point) | the real positive count changes | `det(M - I)` |
//! | flip (a multiplier through -1) | the real negative count changes | `det(M + I)` |
//! | Neimark–Sacker (a complex pair through the unit circle) | the complex count changes | `prod_{i<j} (mu_i mu_j - 1)` |
//! | grazing (the number of events per period changes) | the event count changes | bisection on the count |
//!
//! Across a grazing the branch is not smooth, so the smooth tests are not applied there; a turn
//! of the gain across it (`tau_p` changes sign) is reported as a fold at the grazing point, both
//! located by bisection on the event count. Trial points of the location lie on hyperplanes
//! normal to the chord between the two points, which the branch crosses once even when it turns
//! by more than 90 degrees at a corner; past such a corner the new tangent is oriented along the
//! secant.
//!
//! # Branch switching
//!
//! At a located symmetry breaking or branch point, [`switch_branch`] moves onto the crossing
//! branch (the null vector of `DP - I`); at a flip of the forced engine,
//! [`continue_period_doubled`] moves onto the period-doubled branch (the eigenvector of the
//! multiplier -1, two forcing periods per map); at a flip of a loop branch,
//! [`continue_period_doubled_loop`] does the same on the two-return map `P^2` (its derivative the
//! product of the two returns' exact monodromies), and the new branch's bifurcations are
//! detected as on any other. On the paper's loop at `beta_l = 90` (a0 20, wn 2, xi 0.4) the
//! settled orbit's multiplier passes -1 at `a1 = 11.96998`; the period-two branch leaves it
//! towards larger `a1`, stable (supercritical), and ends at `a1 = 11.97167` where its corrector
//! fails.
//!
//! # The forced engine
//!
//! [`continue_forced_engine`] runs the same core on the engine alone under a sinusoidal command
//! (non-autonomous: the period is the forcing's, the map is the stroboscopic one-period map at a
//! fixed forcing phase, the continuation parameter is `sigma`). Its tests check fold detection
//! against the Appendix A closed form: at `xi = 0.4, Omega = 1.2` the lower edge of the jump band
//! (a smooth fold of the touching orbits at `sigma = 0.991196429694`) to 1.3e-10, and the upper
//! edge (the linear response grazes the stops at `sigma = 1/A = 1.056030302596`, where the branch
//! ends: the map has a square-root singularity there) to 5e-11.
//!
//! with `M` the section matrix. A zero is located on the segment between the points by the
//! Illinois variant of regula falsi in the arclength `s` (each trial point corrected onto the
//! branch on the hyperplane through `z_j + s tau_j`), to [`ContinuationSettings::locate_tol`]
//! in the gain (relative); grazing by bisection to the same tolerance.
//!
//! # Hazards
//!
//! - Near grazing the return map is not smooth (square-root terms): the corrector may need
//!   small steps; the exact monodromy is refused at the tangency itself.
//! - A branch that shrinks to the equilibrium (a Hopf point of the averaged system) or grows
//!   without bound ends with [`BranchEnd::CorrectorFailed`] or [`BranchEnd::Equilibrium`].
//! - Multipliers near zero after a dwell (collapsed maps) are fine; multipliers of equal moduli
//!   crossing together are reported once per kind.
//!
//! # References
//!
//! - Yu. A. Kuznetsov, *Elements of Applied Bifurcation Theory*, 3rd ed., Springer 2004,
//!   ch. 10 (continuation, test functions).
//! - H. B. Keller, Numerical solution of bifurcation and nonlinear eigenvalue problems, in
//!   *Applications of Bifurcation Theory*, Academic Press 1977 (pseudo-arclength).
//! - M. di Bernardo et al., *Piecewise-smooth Dynamical Systems*, Springer 2008, ch. 8
//!   (grazing of periodic orbits).

// Exact comparisons with the stop angle are intended.
#![allow(clippy::float_cmp)]

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use std::f64::consts::TAU;

use crate::error::{require_positive, Error, Result};
use crate::feedback::Loop;
use crate::hybrid::{Control, HybridDriver, HybridSettings, SinusoidalEngine};
use crate::nonlinearity::Element;
use crate::time::element::Model;
use crate::time::orbit::{
    admissible, finish, map_jacobian, return_map_for, variables, JacobianMethod, LoopOrbit,
};
use crate::time::orbit::{Multiplier, OrbitSettings, OrbitStability};
use crate::time::sim::start_state;
use crate::time::{dispatch, TimeLoop};

mod delayed;
mod doubled;
mod forced;
mod orbits;
mod palc;

use delayed::continue_delayed_n;
pub use delayed::ContinuationParameter;
pub use doubled::continue_period_doubled_loop;
pub use forced::{continue_forced_engine, continue_period_doubled, ForcedPoint};
pub use orbits::switch_branch;
use orbits::{continue_at, continue_n};

/// Tolerances, step bounds and limits of a continuation, in one place.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContinuationSettings {
    /// The orbit settings: `tol` (corrector, scaled residual), `max_iter` (corrector iterations),
    /// `rtol`, `max_return`.
    pub orbit: OrbitSettings,
    /// First step in scaled arclength (default 0.02).
    pub ds: f64,
    /// Smallest step: the branch ends below it (default 1e-6).
    pub ds_min: f64,
    /// Largest step (default 0.1).
    pub ds_max: f64,
    /// Largest number of points of a branch (default 200).
    pub max_points: usize,
    /// Gain interval: the branch ends when it leaves it.
    pub gain_min: f64,
    /// Upper end of the gain interval.
    pub gain_max: f64,
    /// Relative forward-difference step of `D_p F` (default 1e-6).
    pub gain_step: f64,
    /// Relative tolerance in the gain of a located bifurcation (default 1e-10).
    pub locate_tol: f64,
    /// Largest number of trial points when locating one bifurcation (default 60).
    pub max_locate: usize,
    /// Whether bifurcations are detected and located (default true).
    pub detect: bool,
}

impl Default for ContinuationSettings {
    fn default() -> Self {
        Self {
            orbit: OrbitSettings {
                max_iter: 12,
                ..OrbitSettings::default()
            },
            ds: 0.02,
            ds_min: 1e-6,
            ds_max: 0.1,
            max_points: 200,
            gain_min: 0.0,
            gain_max: f64::INFINITY,
            gain_step: 1e-6,
            locate_tol: 1e-10,
            max_locate: 60,
            detect: true,
        }
    }
}

impl ContinuationSettings {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<()> {
        self.orbit.validate()?;
        require_positive("ds", self.ds)?;
        require_positive("ds_min", self.ds_min)?;
        require_positive("ds_max", self.ds_max)?;
        if !(self.ds_min <= self.ds && self.ds <= self.ds_max) {
            return Err(Error::invalid(
                "ds",
                self.ds,
                "must lie in [ds_min, ds_max]",
            ));
        }
        if self.max_points < 2 || self.max_points > 100_000 {
            return Err(Error::invalid(
                "max_points",
                self.max_points as f64,
                "must be in [2, 100000]",
            ));
        }
        if self.gain_min.is_nan() || self.gain_max.is_nan() || self.gain_min >= self.gain_max {
            return Err(Error::invalid(
                "gain_min",
                self.gain_min,
                "must be below gain_max (both not NaN)",
            ));
        }
        require_positive("gain_step", self.gain_step)?;
        require_positive("locate_tol", self.locate_tol)?;
        if self.max_locate == 0 || self.max_locate > 1000 {
            return Err(Error::invalid(
                "max_locate",
                self.max_locate as f64,
                "must be in [1, 1000]",
            ));
        }
        Ok(())
    }
}

/// One point of a branch: the gain and the exact orbit there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BranchPoint {
    /// The gain (the loop's gain path, `a1` for vehicle loops).
    pub gain: f64,
    /// `amplitude / beta_l` for an engine loop (the paper's `sigma`), else `None`.
    pub sigma: Option<f64>,
    /// The orbit (section point, period, fundamental, multipliers, events per period).
    pub orbit: LoopOrbit,
    /// Whether the orbit is half-wave symmetric (`|bias| <= 1e-7 amplitude`).
    pub symmetric: bool,
    /// The gain component of the unit tangent (scaled coordinates); its sign change is a fold.
    pub tangent_gain: f64,
    /// Every nonlinear element's input amplitude over the orbit, from the first (a chain's or
    /// a ring's; `[amplitude]` for one element), once filled by
    /// [`crate::time::chain::orbit::fill_amplitudes`] (`orbit --continue`, Python's
    /// `Loop.continue_orbit`); empty, and not serialised, until then.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub amplitudes: Vec<f64>,
}

/// What kind of bifurcation (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BifurcationKind {
    /// A multiplier through +1 where the branch turns back in the gain: a stable and an unstable
    /// cycle meet.
    Fold,
    /// A multiplier through -1: a period-doubled cycle branches off.
    Flip,
    /// A complex pair of multipliers through the unit circle: a torus branches off.
    NeimarkSacker,
    /// The number of events per period changes: the orbit touches or leaves a stop or surface.
    Grazing,
    /// A multiplier through +1 without a turn on a symmetric orbit: a pair of one-sided orbits
    /// branches off.
    SymmetryBreaking,
    /// A multiplier through +1 without a turn on an asymmetric orbit (transcritical or other).
    BranchPoint,
}

/// A located bifurcation (`P` the point record: [`BranchPoint`] for loops, [`ForcedPoint`] for
/// the forced engine).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bifurcation<P = BranchPoint> {
    /// Its kind.
    pub kind: BifurcationKind,
    /// Which branch of the result.
    pub branch: usize,
    /// It lies between points `after` and `after + 1` of that branch.
    pub after: usize,
    /// The located point.
    pub point: P,
    /// Width of the final bracket in the gain.
    pub gain_bracket: f64,
}

pub use crate::labels::BranchEnd;

/// A continued branch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Branch<P = BranchPoint> {
    /// The points in the order of continuation.
    pub points: Vec<P>,
    /// Why it ended (`{"kind": "gain_bound"}`, [`BranchEnd`]'s one serde form).
    pub end: BranchEnd,
    /// What the last failure said, when it ended on one.
    pub detail: Option<String>,
    /// Returns to the section per period (1; 2 on a period-doubled branch).
    pub returns: usize,
}

/// The branches and the bifurcations found on them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Continuation<P = BranchPoint> {
    /// The branches.
    pub branches: Vec<Branch<P>>,
    /// The located bifurcations, in the order found.
    pub bifurcations: Vec<Bifurcation<P>>,
}

impl<P> Continuation<P> {
    /// Appends the branches and bifurcations of `other` (its bifurcations' branch indices moved
    /// past this one's branches).
    pub fn extend(&mut self, other: Continuation<P>) {
        let offset = self.branches.len();
        self.branches.extend(other.branches);
        self.bifurcations
            .extend(other.bifurcations.into_iter().map(|mut b| {
                b.branch += offset;
                b
            }));
    }
}

/// Continues the orbit `start` of `lp` (at the loop's gain `lp.gain.value`) in the gain, towards
/// increasing gain if `direction > 0` else decreasing, within the gain interval of `settings`.
///
/// # Errors
///
/// Bad settings or start ([`Error::InvalidParameter`]); no orbit at the start
/// ([`Error::NoConvergence`]). Failures along the branch end it ([`Branch::end`]) instead.
pub fn continue_orbit(
    lp: &Loop,
    start: &LoopOrbit,
    direction: f64,
    settings: &ContinuationSettings,
) -> Result<Continuation> {
    settings.validate()?;
    check_direction(direction)?;
    if lp.delay() > 0.0 {
        // The delayed return map ([`delayed`]).
        return continue_orbit_by(lp, ContinuationParameter::Gain, start, direction, settings);
    }
    let tl = lp.exact_loop()?;
    dispatch!(
        tl.integration_order(),
        continue_n(lp, &tl, start, direction, settings)
    )
}

/// [`continue_orbit`] in `parameter`: the gain (as [`continue_orbit`]), or the delay of a loop
/// with one (the gain interval of `settings` then bounds the delay, within `[0, 1000]` s; the
/// branch ends before the delay reaches 0). With a delay the orbits are those of
/// [`crate::time::delayed::orbit`], continued on its finer discretisation of the history
/// (`time/continuation/delayed.rs`), each with its multipliers' accuracy.
///
/// # Errors
///
/// Those of [`continue_orbit`]; the delay as the parameter of a loop without one, or a delay
/// interval outside `[0, 1000]` s, named `delay`.
pub fn continue_orbit_by(
    lp: &Loop,
    parameter: ContinuationParameter,
    start: &LoopOrbit,
    direction: f64,
    settings: &ContinuationSettings,
) -> Result<Continuation> {
    settings.validate()?;
    check_direction(direction)?;
    parameter.check(lp)?;
    let tau = lp.delay();
    match parameter {
        ContinuationParameter::Gain if tau == 0.0 => continue_orbit(lp, start, direction, settings),
        ContinuationParameter::Gain => {
            let at = |k: f64| lp.with_gain(k).simulation_loop();
            let tl = at(lp.gain.value)?;
            dispatch!(
                tl.integration_order(),
                continue_delayed_n(lp, &at, lp.gain.value, start, direction, settings)
            )
        }
        ContinuationParameter::Delay => {
            let max = crate::delay::MAX_DELAY;
            if !(0.0..=max).contains(&settings.gain_min) {
                return Err(Error::invalid(
                    "delay",
                    settings.gain_min,
                    format!("the delay interval must lie in [0, {max}] s"),
                ));
            }
            let s = ContinuationSettings {
                gain_min: settings.gain_min.max(1e-9 * tau),
                gain_max: settings.gain_max.min(max),
                ..*settings
            };
            let at = |d: f64| lp.with_delay(d)?.simulation_loop();
            let tl = at(tau)?;
            dispatch!(
                tl.integration_order(),
                continue_delayed_n(lp, &at, tau, start, direction, &s)
            )
        }
    }
}

/// [`continue_orbit`] in a parameter of the caller's instead of the gain: `at(p)` is the time
/// loop at `p` (with a delay, on the delayed return map), `start` its orbit at `p0`; the gain interval of `settings`
/// bounds `p` (the exact margins' factor on the linear part, [`crate::margins::exact`]).
///
/// # Errors
///
/// Those of [`continue_orbit`].
pub(crate) fn continue_orbit_in(
    lp: &Loop,
    at: &dyn Fn(f64) -> Result<TimeLoop>,
    p0: f64,
    start: &LoopOrbit,
    direction: f64,
    settings: &ContinuationSettings,
) -> Result<Continuation> {
    settings.validate()?;
    check_direction(direction)?;
    let tl = at(p0)?;
    if tl.delay.is_some() {
        return dispatch!(
            tl.integration_order(),
            continue_delayed_n(lp, at, p0, start, direction, settings)
        );
    }
    dispatch!(
        tl.integration_order(),
        continue_at(lp, &tl, (at, p0), start, direction, settings)
    )
}

fn check_direction(direction: f64) -> Result<()> {
    if !(direction.is_finite() && direction != 0.0) {
        return Err(Error::invalid(
            "direction",
            direction,
            "must be a non-zero finite number",
        ));
    }
    Ok(())
}
