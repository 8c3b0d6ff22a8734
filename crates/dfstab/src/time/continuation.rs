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
    admissible, check_settings, finish, map_jacobian, return_map_for, variables, JacobianMethod,
    LoopOrbit,
};
use crate::time::orbit::{Multiplier, OrbitSettings, OrbitStability};
use crate::time::sim::start_state;
use crate::time::{dispatch, TimeLoop};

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
        check_settings(&self.orbit)?;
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

/// Why a branch ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BranchEnd {
    /// It left the gain interval.
    GainBound,
    /// It reached `max_points`.
    MaxPoints,
    /// The corrector failed with the step at `ds_min`.
    CorrectorFailed,
    /// The orbit shrank to the equilibrium.
    Equilibrium,
}

/// A continued branch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Branch<P = BranchPoint> {
    /// The points in the order of continuation.
    pub points: Vec<P>,
    /// Why it ended.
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
    let tl = lp.time_loop()?;
    dispatch!(tl.order(), continue_n(lp, &tl, start, direction, settings))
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

// ---------------------------------------------------------------------------------------------
// The continuation core, shared by every problem: predictor, corrector, step control,
// bifurcation detection and location.

/// What the core reads of a point record.
trait OnBranch: Clone {
    fn gain(&self) -> f64;
    fn set_gain(&mut self, g: f64);
    fn events(&self) -> usize;
    fn symmetric(&self) -> bool;
    /// Reverses the recorded tangent (its gain component).
    fn flip_tangent(&mut self);
}

impl OnBranch for BranchPoint {
    fn gain(&self) -> f64 {
        self.gain
    }
    fn set_gain(&mut self, g: f64) {
        self.gain = g;
    }
    fn events(&self) -> usize {
        self.orbit.events
    }
    fn symmetric(&self) -> bool {
        self.symmetric
    }
    fn flip_tangent(&mut self) {
        self.tangent_gain = -self.tangent_gain;
    }
}

/// `F` at a point, its scaled Jacobian `[D_y F, D_p F]`, the scaled residual and what the
/// problem keeps of the run.
struct Eval<D> {
    f: DVector<f64>,
    jf: DMatrix<f64>,
    resid: f64,
    data: D,
}

/// A zero problem `F(z) = 0`, `z = (y / r, p / r_p)` in scaled coordinates.
trait Problem {
    type Data;
    type Point: OnBranch;
    fn settings(&self) -> &ContinuationSettings;
    /// Number of state unknowns (`z` has one more, the gain).
    fn k(&self) -> usize;
    /// Scale of the gain.
    fn rp(&self) -> f64;
    fn eval(&self, z: &DVector<f64>) -> Result<Eval<Self::Data>>;
    /// The point record at a converged `z` with unit tangent `tau`, the test values `det(M - I)`,
    /// `det(M + I)`, the Neimark–Sacker product, and the counts outside the unit circle.
    fn record(
        &self,
        z: &DVector<f64>,
        ev: &Eval<Self::Data>,
        tau: &DVector<f64>,
    ) -> Result<(Self::Point, [f64; 3], [usize; 3])>;
    /// Whether the point is the equilibrium (the branch ends there).
    fn equilibrium(&self, p: &Self::Point) -> bool;
    /// Returns to the section (or forcing periods) per period of the orbits.
    fn returns(&self) -> usize {
        1
    }
}

/// A converged point in the working coordinates.
#[derive(Clone)]
struct Pt<P> {
    z: DVector<f64>,
    tau: DVector<f64>,
    point: P,
    /// Section matrix test values: `det(M - I)`, `det(M + I)`, the Neimark–Sacker product.
    tests: [f64; 3],
    /// Counts outside the unit circle: real positive, real negative, complex.
    config: [usize; 3],
}

/// Newton on `F = 0`, `tau^T (z - zp) = 0` from `zp`, for at most `max_iter` iterations.
fn correct<Q: Problem>(
    pr: &Q,
    zp: &DVector<f64>,
    tau: &DVector<f64>,
) -> Result<(DVector<f64>, Eval<Q::Data>, usize)> {
    correct_with(pr, zp, tau, false)
}

/// [`correct`], giving up early when `stop_on_stall` and the corrector has [`stalled`]: for a
/// continuation step, which is then retried with half the step (a closer predictor). Locating a
/// bifurcation keeps every iteration: next to a branch point `DF` is nearly singular and Newton
/// converges only linearly.
fn correct_with<Q: Problem>(
    pr: &Q,
    zp: &DVector<f64>,
    tau: &DVector<f64>,
    stop_on_stall: bool,
) -> Result<(DVector<f64>, Eval<Q::Data>, usize)> {
    let k = pr.k();
    let s = pr.settings();
    let mut z = zp.clone();
    let mut resids: Vec<f64> = Vec::new();
    let why = loop {
        let it = resids.len();
        let ev = pr.eval(&z)?;
        if !ev.resid.is_finite() {
            break "a residual that is not finite".to_string();
        }
        if ev.resid <= s.orbit.tol {
            return Ok((z, ev, it));
        }
        if it == s.orbit.max_iter {
            break format!(
                "no convergence within {} iterations (scaled residual {:.1e})",
                s.orbit.max_iter, ev.resid
            );
        }
        if stop_on_stall && stalled(&resids, ev.resid) {
            break format!(
                "stalled at scaled residual {:.1e} after {it} iterations",
                ev.resid
            );
        }
        resids.push(ev.resid);
        let mut a = DMatrix::zeros(k + 1, k + 1);
        a.view_mut((0, 0), (k, k + 1)).copy_from(&ev.jf);
        a.view_mut((k, 0), (1, k + 1)).copy_from(&tau.transpose());
        let mut rhs = DVector::zeros(k + 1);
        rhs.rows_mut(0, k).copy_from(&(-&ev.f));
        rhs[k] = -tau.dot(&(&z - zp));
        let Some(dz) = a.lu().solve(&rhs) else {
            break "a singular extended Jacobian".to_string();
        };
        if !dz.iter().all(|x| x.is_finite()) || dz.amax() > 0.5 {
            break format!(
                "a Newton step of {:.2} (scaled) after {it} iterations",
                dz.amax()
            );
        }
        z += dz;
    };
    Err(Error::NoConvergence {
        solver: "orbit continuation corrector",
        detail: why,
    })
}

/// Whether a corrector whose earlier residuals were `prev` has stalled at `resid`: after three
/// iterations it has not halved the least of the last three residuals. Newton with the exact
/// Jacobian converges quadratically on a smooth stretch; a corrector that cycles, stagnates or
/// creeps (at a corner of the piecewise-smooth map) would otherwise spend every iteration of
/// `max_iter` before the step is halved anyway.
fn stalled(prev: &[f64], resid: f64) -> bool {
    let n = prev.len();
    n >= 3 && resid > 0.5 * prev[n - 3..].iter().fold(f64::INFINITY, |m, &r| m.min(r))
}

/// The unit tangent at a point with `[D_y F, D_p F] = jf`, oriented along `prev`.
fn tangent(k: usize, jf: &DMatrix<f64>, prev: &DVector<f64>) -> Result<DVector<f64>> {
    let mut a = DMatrix::zeros(k + 1, k + 1);
    a.view_mut((0, 0), (k, k + 1)).copy_from(jf);
    a.view_mut((k, 0), (1, k + 1)).copy_from(&prev.transpose());
    let mut rhs = DVector::zeros(k + 1);
    rhs[k] = 1.0;
    let t = a.lu().solve(&rhs).ok_or_else(|| Error::Numerical {
        what: "orbit continuation",
        detail: "singular extended Jacobian (a branch point)".into(),
    })?;
    let n = t.norm();
    if !(n.is_finite() && n > 0.0) {
        return Err(Error::Numerical {
            what: "orbit continuation",
            detail: "no tangent".into(),
        });
    }
    Ok(t / n)
}

fn make<Q: Problem>(
    pr: &Q,
    z: DVector<f64>,
    ev: Eval<Q::Data>,
    prev_tau: &DVector<f64>,
) -> Result<Pt<Q::Point>> {
    let tau = tangent(pr.k(), &ev.jf, prev_tau)?;
    let (point, tests, config) = pr.record(&z, &ev, &tau)?;
    Ok(Pt {
        z,
        tau,
        point,
        tests,
        config,
    })
}

/// Follows the branch from `z0` (corrected at fixed gain first), the first step along `e_p`.
fn trace<Q: Problem>(
    pr: &Q,
    z0: &DVector<f64>,
    e_p: &DVector<f64>,
) -> Result<Continuation<Q::Point>> {
    let (z, ev, _) = correct(pr, z0, e_p)?;
    let first = make(pr, z, ev, e_p)?;
    trace_from(pr, first)
}

/// Follows the branch from its first point `first` along its tangent.
fn trace_from<Q: Problem>(pr: &Q, first: Pt<Q::Point>) -> Result<Continuation<Q::Point>> {
    let s = pr.settings();
    let k = pr.k();
    let mut pts = vec![first];
    let mut bifs = Vec::new();
    let mut ds = s.ds;
    let mut end = BranchEnd::MaxPoints;
    let mut detail = None;
    while pts.len() < s.max_points {
        let cur = pts.last().cloned().ok_or_else(|| Error::Numerical {
            what: "orbit continuation",
            detail: "empty branch".into(),
        })?;
        let zp = &cur.z + &cur.tau * ds;
        let next = correct_with(pr, &zp, &cur.tau, true)
            .and_then(|(z, ev, it)| make(pr, z, ev, &cur.tau).map(|p| (p, it)));
        match next {
            // A sharper turn is accepted at small steps: a corner of a piecewise-smooth branch.
            Ok((mut p, it)) if p.tau.dot(&cur.tau) >= 0.866 || ds <= 1e-4 => {
                if p.tau.dot(&cur.tau) < 0.866 && p.tau.dot(&(&p.z - &cur.z)) < 0.0 {
                    // Past a corner (grazing) the branch may turn by more than 90 degrees: the
                    // tangent is oriented along the secant, away from the corner.
                    p.tau = -p.tau;
                    p.point.flip_tangent();
                }
                let g = p.point.gain();
                if pr.equilibrium(&p.point) {
                    end = BranchEnd::Equilibrium;
                    break;
                }
                if !(s.gain_min..=s.gain_max).contains(&g) {
                    // The last point exactly on the bound: corrected at fixed gain from the
                    // chord's crossing of the bound.
                    let bound = if g > s.gain_max {
                        s.gain_max
                    } else {
                        s.gain_min
                    };
                    let (g0, g1) = (cur.point.gain(), g);
                    let frac = ((bound - g0) / (g1 - g0)).clamp(0.0, 1.0);
                    let mut zb = &cur.z + (&p.z - &cur.z) * frac;
                    zb[k] = bound / pr.rp();
                    let mut e_b = DVector::zeros(k + 1);
                    e_b[k] = 1.0;
                    let last =
                        correct(pr, &zb, &e_b).and_then(|(z, ev, _)| make(pr, z, ev, &cur.tau));
                    if let Ok(mut last) = last {
                        last.point.set_gain(bound);
                        if s.detect {
                            let mut found = Vec::new();
                            locate_all(pr, &cur, &p, pts.len() - 1, &mut found);
                            found.retain(|b| {
                                (b.point.gain() - bound) * (b.point.gain() - g0) <= 0.0
                            });
                            bifs.extend(found);
                        }
                        pts.push(last);
                    }
                    end = BranchEnd::GainBound;
                    break;
                }
                if s.detect {
                    locate_all(pr, &cur, &p, pts.len() - 1, &mut bifs);
                }
                pts.push(p);
                if it <= 3 {
                    ds = (ds * 1.5).min(s.ds_max);
                } else if it > 5 {
                    ds *= 0.7;
                }
            }
            other => {
                if let Err(e) = other {
                    detail = Some(e.to_string());
                } else {
                    detail = Some("the tangent turned by more than 30 degrees".into());
                }
                ds *= 0.5;
                if ds < s.ds_min {
                    end = BranchEnd::CorrectorFailed;
                    break;
                }
            }
        }
    }
    if matches!(end, BranchEnd::MaxPoints | BranchEnd::GainBound) {
        detail = None;
    }
    Ok(Continuation {
        branches: vec![Branch {
            points: pts.into_iter().map(|p| p.point).collect(),
            end,
            detail,
            returns: pr.returns(),
        }],
        bifurcations: bifs,
    })
}

/// Detects the bifurcations between consecutive points `a` and `b` and locates each.
fn locate_all<Q: Problem>(
    pr: &Q,
    a: &Pt<Q::Point>,
    b: &Pt<Q::Point>,
    after: usize,
    out: &mut Vec<Bifurcation<Q::Point>>,
) {
    let k = pr.k();
    let mut kinds: Vec<(BifurcationKind, usize)> = Vec::new();
    let fold = a.tau[k].signum() != b.tau[k].signum();
    if a.point.events() != b.point.events() {
        // A grazing: the branch is not smooth there, so the smooth test functions do not apply
        // across it; a turn of the gain across it is a fold at the grazing point (where an
        // impacting orbit is born from a non-impacting one). Both are located by bisection on
        // the event count.
        if fold {
            kinds.push((BifurcationKind::Fold, 4));
        }
        kinds.push((BifurcationKind::Grazing, 4));
        for (kind, test) in kinds {
            if let Some((point, bracket)) = locate(pr, a, b, test) {
                out.push(Bifurcation {
                    kind,
                    branch: 0,
                    after,
                    point,
                    gain_bracket: bracket,
                });
            }
        }
        return;
    }
    let out_a: usize = a.config.iter().sum();
    let out_b: usize = b.config.iter().sum();
    let flips = |t: usize| a.tests[t].signum() != b.tests[t].signum();
    if fold {
        kinds.push((BifurcationKind::Fold, 3));
    } else if out_a != out_b && flips(0) {
        let kind = if a.point.symmetric() {
            BifurcationKind::SymmetryBreaking
        } else {
            BifurcationKind::BranchPoint
        };
        kinds.push((kind, 0));
    }
    if out_a != out_b && flips(1) {
        kinds.push((BifurcationKind::Flip, 1));
    }
    if out_a != out_b && flips(2) && a.config[2] + b.config[2] > 0 {
        kinds.push((BifurcationKind::NeimarkSacker, 2));
    }
    for (kind, test) in kinds {
        if let Some((point, bracket)) = locate(pr, a, b, test) {
            out.push(Bifurcation {
                kind,
                branch: 0,
                after,
                point,
                gain_bracket: bracket,
            });
        }
    }
}

/// Locates the zero of test `test` (0..3: the entries of [`Pt::tests`]; 3: `tau_p`; 4: the event
/// count, by bisection) between `a` and `b` (see the module docs).
fn locate<Q: Problem>(
    pr: &Q,
    a: &Pt<Q::Point>,
    b: &Pt<Q::Point>,
    test: usize,
) -> Option<(Q::Point, f64)> {
    let k = pr.k();
    let s = pr.settings();
    let value = |p: &Pt<Q::Point>| -> f64 {
        match test {
            0..=2 => p.tests[test],
            3 => p.tau[k],
            _ => p.point.events() as f64 - a.point.events() as f64 - 0.5,
        }
    };
    // Trial points on hyperplanes normal to the chord from a to b: the branch crosses each once
    // also when it turns by more than 90 degrees between them (a corner at a grazing).
    let chord = &b.z - &a.z;
    let len = chord.norm();
    if !(len.is_finite() && len > 0.0) {
        return None;
    }
    let dir = chord / len;
    let at = |sv: f64| -> Option<Pt<Q::Point>> {
        let zp = &a.z + &dir * sv;
        let (z, ev, _) = correct(pr, &zp, &dir).ok()?;
        make(pr, z, ev, &a.tau).ok()
    };
    let (mut sa, mut fa, mut ga) = (0.0, value(a), a.point.gain());
    let (mut sb, mut fb, mut gb) = (len, value(b), b.point.gain());
    let mut best = b.clone();
    let mut side = 0i32;
    for _ in 0..s.max_locate {
        let tol = s.locate_tol * ga.abs().max(1.0);
        if (gb - ga).abs() <= tol || (sb - sa).abs() <= 1e-14 {
            break;
        }
        let sm = if test == 4 {
            0.5 * (sa + sb)
        } else {
            let x = (sa * fb - sb * fa) / (fb - fa);
            if x.is_finite() && x > sa && x < sb {
                x
            } else {
                0.5 * (sa + sb)
            }
        };
        // A trial that fails (the corrector near a grazing) ends the search with the bracket so far.
        let Some(pm) = at(sm) else {
            break;
        };
        let fm = value(&pm);
        if fm.signum() == fa.signum() {
            (sa, fa, ga) = (sm, fm, pm.point.gain());
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            (sb, fb, gb) = (sm, fm, pm.point.gain());
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
        best = pm;
    }
    Some((best.point, (gb - ga).abs()))
}

/// The test functions and the counts outside the unit circle of a multiplier set.
fn tests_of(mu: &[Multiplier]) -> ([f64; 3], [usize; 3]) {
    use num_complex::Complex64 as C;
    let z: Vec<C> = mu.iter().map(|m| C::new(m.re, m.im)).collect();
    let one = C::new(1.0, 0.0);
    let fold = z.iter().fold(one, |a, &m| a * (m - one)).re;
    let flip = z.iter().fold(one, |a, &m| a * (m + one)).re;
    let mut ns = one;
    for i in 0..z.len() {
        for j in i + 1..z.len() {
            ns *= z[i] * z[j] - one;
        }
    }
    let mut config = [0usize; 3];
    for m in mu {
        if m.abs > 1.0 {
            let real = m.im.abs() <= 1e-9 * m.abs.max(1e-300);
            let slot = match (real, m.re > 0.0) {
                (true, true) => 0,
                (true, false) => 1,
                _ => 2,
            };
            config[slot] += 1;
        }
    }
    ([fold, flip, ns.re], config)
}

// ---------------------------------------------------------------------------------------------
// Exact orbits of the general loop.

struct Ctx<'a, const N: usize> {
    lp: &'a Loop,
    s: &'a ContinuationSettings,
    vars: Vec<usize>,
    /// Scales of the variables and of the gain.
    r: Vec<f64>,
    rp: f64,
    /// A full state for the non-variable entries.
    base: [f64; N],
    /// The period of the last recorded point: the return map looks for the section crossing
    /// after half of it. A fixed start period failed once the period had halved along the
    /// branch (the paper's loop at `beta_l = 45` from `a1 = 35` up: the period falls from 2.91 s
    /// to 1.456 s at `a1 = 403`, where the crossing after one period met the bound `t_min` and
    /// the corrector failed).
    period: std::cell::Cell<f64>,
    beta_limit: Option<f64>,
}

impl<const N: usize> Ctx<'_, N> {
    fn gain(&self, z: &DVector<f64>) -> f64 {
        z[self.vars.len()] * self.rp
    }
    fn state(&self, z: &DVector<f64>) -> [f64; N] {
        let mut y = self.base;
        for (j, &v) in self.vars.iter().enumerate() {
            y[v] = z[j] * self.r[j];
        }
        y
    }
    fn time_loop(&self, p: f64) -> Result<TimeLoop> {
        self.lp.with_gain(p).time_loop()
    }
    /// The return map of `model` from the last recorded period, its derivative by `method`.
    fn map_for<'m>(
        &self,
        model: &'m Model<N>,
        method: JacobianMethod,
    ) -> crate::time::orbit::ReturnMap<'m, N> {
        return_map_for(model, self.period.get(), &self.s.orbit, method)
    }
    /// The scaled residual `F = (end - y) / r`, its derivative `[D_y F, D_p F]` from the
    /// unscaled map derivative `dp` and the end `end_h` of a run at the gain `p + h`, and the
    /// residual's largest entry.
    fn scaled_system(
        &self,
        y: &[f64; N],
        end: &[f64; N],
        dp: &DMatrix<f64>,
        end_h: &[f64; N],
        h: f64,
    ) -> (DVector<f64>, DMatrix<f64>, f64) {
        let k = self.k();
        let f = DVector::from_iterator(
            k,
            self.vars
                .iter()
                .zip(&self.r)
                .map(|(&v, r)| (end[v] - y[v]) / r),
        );
        let mut jf = DMatrix::zeros(k, k + 1);
        for i in 0..k {
            for j in 0..k {
                jf[(i, j)] = dp[(i, j)] * self.r[j] / self.r[i] - if i == j { 1.0 } else { 0.0 };
            }
            let v = self.vars[i];
            jf[(i, k)] = (end_h[v] - end[v]) / h * self.rp / self.r[i];
        }
        let resid = f.amax();
        (f, jf, resid)
    }
    /// The forward-difference step in the gain at `p`.
    fn gain_h(&self, p: f64) -> f64 {
        self.s.gain_step * p.abs().max(1.0)
    }
    /// The orbit of a corrected point: the unscaled map derivative from the scaled `D_y F` of
    /// `jf`, the orbit's measures and multipliers by [`finish`] from the state `y`.
    fn orbit_of(
        &self,
        model: &Model<N>,
        jf: &DMatrix<f64>,
        y: [f64; N],
        resid: f64,
    ) -> Result<LoopOrbit> {
        let k = self.k();
        let mut map = self.map_for(model, JacobianMethod::FiniteDifferences);
        let dp = DMatrix::from_fn(k, k, |i, j| {
            (jf[(i, j)] + if i == j { 1.0 } else { 0.0 }) * self.r[i] / self.r[j]
        });
        let big = self.r.iter().fold(0.0f64, |m, &x| m.max(x));
        finish(model, &mut map, &self.vars, &self.r, y, &dp, resid, 0, big)
    }
}

impl<const N: usize> Problem for Ctx<'_, N> {
    /// The state at `z`.
    type Data = [f64; N];
    type Point = BranchPoint;

    fn settings(&self) -> &ContinuationSettings {
        self.s
    }
    fn k(&self) -> usize {
        self.vars.len()
    }
    fn rp(&self) -> f64 {
        self.rp
    }

    /// `F` and `[D_y F, D_p F]` (scaled) at `z`.
    fn eval(&self, z: &DVector<f64>) -> Result<Eval<[f64; N]>> {
        let p = self.gain(z);
        let tl = self.time_loop(p)?;
        let model = Model::<N>::new(&tl);
        let mut map = self.map_for(&model, JacobianMethod::Exact);
        let y = admissible(&model, self.state(z));
        let ret = map.run(y, false)?;
        let dp = map_jacobian(
            &mut map,
            &self.vars,
            &self.r,
            self.s.orbit.fd_step,
            JacobianMethod::Exact,
            &y,
            &ret,
        )?;
        // D_p F by a forward difference in the gain.
        let h = self.gain_h(p);
        let tl2 = self.time_loop(p + h)?;
        let model2 = Model::<N>::new(&tl2);
        let end2 = self
            .map_for(&model2, JacobianMethod::FiniteDifferences)
            .run(y, false)?
            .end;
        let (f, jf, resid) = self.scaled_system(&y, &ret.end, &dp, &end2, h);
        Ok(Eval {
            f,
            jf,
            resid,
            data: y,
        })
    }

    fn record(
        &self,
        z: &DVector<f64>,
        ev: &Eval<[f64; N]>,
        tau: &DVector<f64>,
    ) -> Result<(BranchPoint, [f64; 3], [usize; 3])> {
        let k = self.k();
        let p = self.gain(z);
        let tl = self.time_loop(p)?;
        let model = Model::<N>::new(&tl);
        let orbit = self.orbit_of(&model, &ev.jf, ev.data, ev.resid)?;
        self.period.set(orbit.period);
        let sigma = self.beta_limit.map(|bl| orbit.amplitude / bl);
        let symmetric = orbit.bias.abs() <= 1e-7 * orbit.amplitude;
        let (tests, config) = tests_of(&orbit.multipliers);
        Ok((
            BranchPoint {
                gain: p,
                sigma,
                symmetric,
                tangent_gain: tau[k],
                orbit,
            },
            tests,
            config,
        ))
    }

    fn equilibrium(&self, p: &BranchPoint) -> bool {
        p.orbit.amplitude <= 1e-7 * self.r.iter().fold(0.0f64, |m, &x| m.max(x))
    }
}

/// The working context of a loop continuation from `start` (scales from its period) and its
/// scaled start point.
fn loop_ctx<'a, const N: usize>(
    lp: &'a Loop,
    tl: &TimeLoop,
    start: &LoopOrbit,
    s: &'a ContinuationSettings,
) -> Result<(Ctx<'a, N>, DVector<f64>)> {
    let model = Model::<N>::new(tl);
    let y0 = start_state(&model, tl, &start.state)?;
    let vars = variables(&model);
    let k = vars.len();
    // Scales: the largest magnitude of each variable over the start orbit's period.
    let mut map = return_map_for(
        &model,
        start.period,
        &s.orbit,
        JacobianMethod::FiniteDifferences,
    );
    let ret = map.run(admissible(&model, y0), false)?;
    let big = vars.iter().fold(0.0f64, |m, &i| m.max(ret.range[i]));
    let r: Vec<f64> = vars
        .iter()
        .map(|&i| ret.range[i].max(1e-6 * big).max(f64::MIN_POSITIVE))
        .collect();
    let p0 = lp.gain.value;
    let beta_limit = match lp.element {
        Element::Engine { beta_limit_deg, .. } => Some(beta_limit_deg.to_radians()),
        _ => None,
    };
    let ctx = Ctx::<N> {
        lp,
        s,
        vars,
        r,
        rp: p0.abs().max(1.0),
        base: y0,
        period: std::cell::Cell::new(start.period),
        beta_limit,
    };
    let mut z0 = DVector::zeros(k + 1);
    for j in 0..k {
        z0[j] = y0[ctx.vars[j]] / ctx.r[j];
    }
    z0[k] = p0 / ctx.rp;
    Ok((ctx, z0))
}

fn continue_n<const N: usize>(
    lp: &Loop,
    tl: &TimeLoop,
    start: &LoopOrbit,
    direction: f64,
    s: &ContinuationSettings,
) -> Result<Continuation> {
    let (ctx, z0) = loop_ctx::<N>(lp, tl, start, s)?;
    let mut e_p = DVector::zeros(z0.len());
    e_p[z0.len() - 1] = direction.signum();
    trace(&ctx, &z0, &e_p)
}

/// Switches at a located symmetry breaking (or branch point) `bif` of a loop branch onto the
/// branch that crosses there, and continues it (within the gain interval of `settings`): the
/// new branch leaves along the null vector `v` of `DP - I` (scaled; the multiplier +1), so its
/// first point is corrected on the hyperplane `v^T (z - z_b) = eps` (`eps` 1e-3 scaled, then
/// 1e-2 and 1e-4, each sign), which excludes the old branch near the point; a first point that
/// is still half-wave symmetric is rejected at a symmetry breaking. At a symmetry breaking the
/// new branch is one of the pair of mirror-image one-sided orbits.
///
/// # Errors
///
/// Bad settings, or `bif` not a symmetry breaking or branch point ([`Error::InvalidParameter`]);
/// no crossing branch found ([`Error::NoConvergence`]).
pub fn switch_branch(
    lp: &Loop,
    bif: &Bifurcation,
    settings: &ContinuationSettings,
) -> Result<Continuation> {
    settings.validate()?;
    if !matches!(
        bif.kind,
        BifurcationKind::SymmetryBreaking | BifurcationKind::BranchPoint
    ) {
        return Err(Error::invalid(
            "bif.kind",
            0.0,
            "must be a symmetry breaking or a branch point",
        ));
    }
    let l = lp.with_gain(bif.point.gain);
    let tl = l.time_loop()?;
    dispatch!(tl.order(), switch_n(&l, &tl, bif, settings))
}

fn switch_n<const N: usize>(
    lp: &Loop,
    tl: &TimeLoop,
    bif: &Bifurcation,
    s: &ContinuationSettings,
) -> Result<Continuation> {
    let (ctx, zb) = loop_ctx::<N>(lp, tl, &bif.point.orbit, s)?;
    let k = ctx.k();
    let ev = ctx.eval(&zb)?;
    let dir = null_direction(ev.jf.columns(0, k).into_owned(), "branch switching")?;
    let want_asym = bif.kind == BifurcationKind::SymmetryBreaking;
    switch_onto(&ctx, &zb, &dir, "branch switching", |first| {
        if want_asym && first.point.symmetric {
            Some("the corrector returned to a symmetric orbit")
        } else {
            None
        }
    })
}

/// The unit right singular vector of the smallest singular value of the square `m`, padded
/// with a zero gain component: the direction of a crossing branch.
fn null_direction(m: DMatrix<f64>, what: &'static str) -> Result<DVector<f64>> {
    let k = m.ncols();
    let svd = m.svd(false, true);
    let vt = svd.v_t.ok_or_else(|| Error::Numerical {
        what,
        detail: "no singular vectors".into(),
    })?;
    let (imin, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .ok_or_else(|| Error::Numerical {
            what,
            detail: "empty Jacobian".into(),
        })?;
    let mut dir = DVector::zeros(k + 1);
    for j in 0..k {
        dir[j] = vt[(imin, j)];
    }
    Ok(dir)
}

/// Moves from `zb` onto the branch leaving along `dir`: the first point corrected on the
/// hyperplane `dir^T (z - zb) = eps` (`eps` 1e-3 scaled, then 1e-2 and 1e-4, each sign) and not
/// rejected by `reject` (which says why), then the branch traced from it.
fn switch_onto<Q: Problem>(
    pr: &Q,
    zb: &DVector<f64>,
    dir: &DVector<f64>,
    solver: &'static str,
    reject: impl Fn(&Pt<Q::Point>) -> Option<&'static str>,
) -> Result<Continuation<Q::Point>> {
    let mut last = None;
    for eps in [1e-3f64, -1e-3, 1e-2, -1e-2, 1e-4, -1e-4] {
        let d = dir * eps.signum();
        let zp = zb + dir * eps;
        match correct(pr, &zp, &d).and_then(|(z, ev, _)| make(pr, z, ev, &d)) {
            Ok(first) => match reject(&first) {
                None => return trace_from(pr, first),
                Some(why) => {
                    last = Some(Error::NoConvergence {
                        solver,
                        detail: why.into(),
                    })
                }
            },
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or(Error::NoConvergence {
        solver,
        detail: "no crossing branch".into(),
    }))
}

// ---------------------------------------------------------------------------------------------
// The engine alone, forced (non-autonomous: the period is the forcing's).

/// One point of a branch of periodic responses of the forced engine (see
/// [`continue_forced_engine`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ForcedPoint {
    /// The command amplitude ratio `sigma = beta0 / beta_l` (the continuation parameter).
    pub sigma: f64,
    /// The forcing phase `tau_s` (periods) of the section: where the start motion is farthest
    /// from the stops (at a step end of its first period), the same for the whole branch.
    pub phase: f64,
    /// The state `[x, dx/dtau]` at `tau = tau_s`, `x = beta / beta_l = sigma delta`.
    pub state: [f64; 2],
    /// Forcing periods per period of the orbit (1; 2 on a period-doubled branch).
    pub periods: usize,
    /// The state at `tau = tau_s + 1/2`.
    pub half_state: [f64; 2],
    /// Both Floquet multipliers (eigenvalues of the one-period map's Jacobian), largest modulus
    /// first.
    pub multipliers: Vec<Multiplier>,
    /// Largest modulus of the multipliers.
    pub spectral_radius: f64,
    /// Stable or unstable, from the multipliers.
    pub stability: OrbitStability,
    /// Events (touches, impacts, releases) in one period.
    pub events: usize,
    /// Whether `x(tau + 1/2) = -x(tau)` (to 1e-7).
    pub symmetric: bool,
    /// The `sigma` component of the unit tangent (scaled coordinates); its sign change is a fold.
    pub tangent_gain: f64,
}

impl OnBranch for ForcedPoint {
    fn gain(&self) -> f64 {
        self.sigma
    }
    fn set_gain(&mut self, g: f64) {
        self.sigma = g;
    }
    fn events(&self) -> usize {
        self.events
    }
    fn symmetric(&self) -> bool {
        self.symmetric
    }
    fn flip_tangent(&mut self) {
        self.tangent_gain = -self.tangent_gain;
    }
}

/// The forced engine in the units of [`ForcedPoint`]: `x'' + 2 xi (2 pi / Omega) x' +
/// (2 pi / Omega)^2 x = (2 pi / Omega)^2 sigma sin(2 pi tau)`, `|x| <= 1` (eqs. (A6)-(A8) times
/// `sigma`, so that the stops stay at `+-1` and `sigma` enters the forcing only).
struct Forced<'a> {
    xi: f64,
    omega_ratio: f64,
    s: &'a ContinuationSettings,
    hs: HybridSettings,
    /// Scales of `x` and `dx/dtau`.
    r: [f64; 2],
    rp: f64,
    /// `exp(A)`, the exact one-period map's matrix of the free engine.
    phi: DMatrix<f64>,
    /// The forcing phase `tau_s` of the stroboscopic section.
    phase: f64,
    /// Forcing periods per map (1; 2 on a period-doubled branch).
    periods: usize,
}

/// One period of the forced engine from `y`.
struct ForcedRun {
    y: [f64; 2],
    end: [f64; 2],
    half: [f64; 2],
    events: usize,
}

/// The free engine's matrix over one forcing period in `tau`: `x'' + 2 xi wn x' + wn^2 x = 0`,
/// `wn = 2 pi / Omega`.
fn free_matrix(xi: f64, omega_ratio: f64) -> DMatrix<f64> {
    let wn = TAU / omega_ratio;
    DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * xi * wn])
}

impl<'a> Forced<'a> {
    /// The one-period problem of the free engine at `(xi, Omega)`, with the amplitude scale `rp`
    /// and the section at forcing phase `phase`.
    fn new(
        xi: f64,
        omega_ratio: f64,
        settings: &'a ContinuationSettings,
        rp: f64,
        phase: f64,
    ) -> Self {
        let mut hs = HybridSettings::default();
        hs.ode.rtol = settings.orbit.rtol;
        hs.ode.atol = settings.orbit.rtol * 1e-3;
        hs.ode.h_max = 1.0 / 16.0;
        Forced {
            xi,
            omega_ratio,
            s: settings,
            hs,
            r: [1.0, TAU],
            rp,
            phi: free_matrix(xi, omega_ratio).exp(),
            phase,
            periods: 1,
        }
    }

    fn engine(&self, sigma: f64) -> SinusoidalEngine {
        SinusoidalEngine {
            wn: TAU / self.omega_ratio,
            xi: self.xi,
            beta_limit: 1.0,
            beta0: sigma,
            omega: TAU,
        }
    }

    fn period(&self, sigma: f64, y: [f64; 2]) -> Result<ForcedRun> {
        self.period_observed(sigma, y, |_, _| {})
    }

    /// One period from `y` at the section phase; `obs(tau, state)` sees the state at the end of
    /// every step (`tau` from the section).
    fn period_observed(
        &self,
        sigma: f64,
        y: [f64; 2],
        mut obs: impl FnMut(f64, [f64; 2]),
    ) -> Result<ForcedRun> {
        let sys = self.engine(sigma);
        let t0 = self.phase;
        let mut d = HybridDriver::new(&sys, t0, y, self.hs)?;
        let mut half = None;
        let t1 = t0 + self.periods as f64;
        d.run(t1, |piece| {
            if half.is_none() && piece.t0 <= t0 + 0.5 && t0 + 0.5 <= piece.t1 {
                half = Some(piece.step.eval(t0 + 0.5));
            }
            obs(piece.t1 - t0, piece.step.eval(piece.t1));
            Control::Continue
        })?;
        let end = d.state();
        if !(end.iter().all(|x| x.is_finite()) && (d.t() - t1).abs() <= 1e-12) {
            return Err(Error::NoConvergence {
                solver: "forced engine period map",
                detail: format!("the period from {y:?} did not end one period later"),
            });
        }
        Ok(ForcedRun {
            y,
            end,
            half: half.unwrap_or(end),
            events: d.events().len(),
        })
    }
}

impl Problem for Forced<'_> {
    type Data = ForcedRun;
    type Point = ForcedPoint;

    fn settings(&self) -> &ContinuationSettings {
        self.s
    }
    fn k(&self) -> usize {
        2
    }
    fn rp(&self) -> f64 {
        self.rp
    }

    /// `F = (P(y) - y) / r`. For a period without events the map is affine,
    /// `P = exp(A) y + sigma b`, so `D_y P = exp(A)` and `D_sigma P = (P - exp(A) y) / sigma`
    /// exactly (finite differences there would cross the grazing of an orbit just inside the
    /// stops). Otherwise `D_y F` by central differences (step `fd_step` scaled; the engine on a
    /// stop is perturbed inward only) and `D_sigma F` by a forward difference.
    fn eval(&self, z: &DVector<f64>) -> Result<Eval<ForcedRun>> {
        let sigma = z[2] * self.rp;
        let mut y = [z[0] * self.r[0], z[1] * self.r[1]];
        if y[0].abs() > 1.0 {
            return Err(Error::Numerical {
                what: "forced engine continuation",
                detail: format!("x = {} beyond the stops", y[0]),
            });
        }
        if y[0].abs() == 1.0 && y[0] * y[1] > 0.0 {
            y[1] = 0.0;
        }
        let run = self.period(sigma, y)?;
        let mut jf = DMatrix::zeros(2, 3);
        let f = DVector::from_fn(2, |i, _| (run.end[i] - y[i]) / self.r[i]);
        if run.events == 0 {
            let py = &self.phi * DVector::from_column_slice(&y);
            for i in 0..2 {
                for j in 0..2 {
                    jf[(i, j)] =
                        self.phi[(i, j)] * self.r[j] / self.r[i] - if i == j { 1.0 } else { 0.0 };
                }
                jf[(i, 2)] = (run.end[i] - py[i]) / sigma * self.rp / self.r[i];
            }
            let resid = f.amax();
            return Ok(Eval {
                f,
                jf,
                resid,
                data: run,
            });
        }
        for j in 0..2 {
            let h = self.s.orbit.fd_step * self.r[j];
            let (mut a, mut b) = (y, y);
            a[j] += h;
            b[j] -= h;
            let (pa, pb, den) = if a[0].abs() > 1.0 {
                (run.end, self.period(sigma, b)?.end, h)
            } else if b[0].abs() > 1.0 {
                (self.period(sigma, a)?.end, run.end, h)
            } else {
                (
                    self.period(sigma, a)?.end,
                    self.period(sigma, b)?.end,
                    2.0 * h,
                )
            };
            for i in 0..2 {
                jf[(i, j)] =
                    (pa[i] - pb[i]) / den * self.r[j] / self.r[i] - if i == j { 1.0 } else { 0.0 };
            }
        }
        let hp = self.s.gain_step * sigma.abs().max(1.0);
        let e2 = self.period(sigma + hp, y)?.end;
        for i in 0..2 {
            jf[(i, 2)] = (e2[i] - run.end[i]) / hp * self.rp / self.r[i];
        }
        let resid = f.amax();
        Ok(Eval {
            f,
            jf,
            resid,
            data: run,
        })
    }

    fn record(
        &self,
        z: &DVector<f64>,
        ev: &Eval<ForcedRun>,
        tau: &DVector<f64>,
    ) -> Result<(ForcedPoint, [f64; 3], [usize; 3])> {
        use num_complex::Complex64 as C;
        let dp = |i: usize, j: usize| {
            (ev.jf[(i, j)] + if i == j { 1.0 } else { 0.0 }) * self.r[i] / self.r[j]
        };
        // Eigenvalues of the 2x2 DP.
        let tr = dp(0, 0) + dp(1, 1);
        let det = dp(0, 0) * dp(1, 1) - dp(0, 1) * dp(1, 0);
        let disc = C::new(0.25 * tr * tr - det, 0.0).sqrt();
        let mut multipliers: Vec<Multiplier> = [0.5 * tr + disc, 0.5 * tr - disc]
            .iter()
            .map(|m| Multiplier {
                re: m.re,
                im: m.im,
                abs: m.norm(),
            })
            .collect();
        multipliers.sort_by(|a, b| b.abs.total_cmp(&a.abs));
        if !multipliers.iter().all(|m| m.abs.is_finite()) {
            return Err(Error::Numerical {
                what: "forced engine continuation",
                detail: "multipliers not finite".into(),
            });
        }
        let spectral_radius = multipliers[0].abs;
        let run = &ev.data;
        let sym = (0..2).fold(0.0f64, |m, i| {
            m.max((run.half[i] + run.y[i]).abs() / self.r[i])
        });
        let (tests, config) = tests_of(&multipliers);
        Ok((
            ForcedPoint {
                sigma: z[2] * self.rp,
                phase: self.phase,
                periods: self.periods,
                state: run.y,
                half_state: run.half,
                multipliers,
                spectral_radius,
                stability: if spectral_radius < 1.0 {
                    OrbitStability::Stable
                } else {
                    OrbitStability::Unstable
                },
                events: run.events,
                symmetric: sym <= 1e-7,
                tangent_gain: tau[2],
            },
            tests,
            config,
        ))
    }

    fn equilibrium(&self, _p: &ForcedPoint) -> bool {
        false
    }
    fn returns(&self) -> usize {
        self.periods
    }
}

/// Continues the periodic response of the engine alone under `beta_c = sigma beta_l
/// sin(2 pi tau)` (eqs. (A1)-(A8)) in `sigma`, from the state `start = [x, dx/dtau]` at `tau = 0`
/// (`x = beta / beta_l`) at `sigma0`, towards increasing `sigma` if `direction > 0`, within the
/// gain interval of `settings` (in `sigma`). The period is the forcing's, so the map is the
/// one-period (stroboscopic) map; its Jacobian is taken by central differences (a 2x2 problem).
/// The same predictor, corrector, step control and bifurcation tests as [`continue_orbit`]; the
/// Appendix A closed form of [`crate::actuator`] is the oracle of the tests (the two folds of the
/// jump band).
///
/// # Errors
///
/// Bad parameters or settings ([`Error::InvalidParameter`]); no orbit at the start
/// ([`Error::NoConvergence`]).
pub fn continue_forced_engine(
    xi: f64,
    omega_ratio: f64,
    sigma0: f64,
    start: [f64; 2],
    direction: f64,
    settings: &ContinuationSettings,
) -> Result<Continuation<ForcedPoint>> {
    settings.validate()?;
    check_direction(direction)?;
    require_positive("xi", xi)?;
    require_positive("omega_ratio", omega_ratio)?;
    require_positive("sigma0", sigma0)?;
    for (i, v) in start.iter().enumerate() {
        if !v.is_finite() {
            return Err(Error::invalid(
                format!("start[{i}]"),
                *v,
                "must be a finite number",
            ));
        }
    }
    if start[0].abs() > 1.0 {
        return Err(Error::invalid(
            "start[0]",
            start[0],
            "must satisfy |beta / beta_l| <= 1",
        ));
    }
    let pr = Forced::new(xi, omega_ratio, settings, sigma0.abs().max(1.0), 0.0);
    // The section where the start motion is farthest from the stops (the map is not smooth
    // where a contact crosses the section), with the state there.
    let (mut best, mut phase, mut y0) = (f64::INFINITY, 0.0, start);
    pr.period_observed(sigma0, start, |tau, y| {
        if y[0].abs() < best && tau < 1.0 {
            (best, phase, y0) = (y[0].abs(), tau, y);
        }
    })?;
    let pr = Forced { phase, ..pr };
    let z0 = DVector::from_vec(vec![y0[0] / pr.r[0], y0[1] / pr.r[1], sigma0 / pr.rp]);
    let mut e_p = DVector::zeros(3);
    e_p[2] = direction.signum();
    trace(&pr, &z0, &e_p)
}

/// The period-doubled branch born at a flip of the forced engine's branch (`flip`, a located
/// [`BifurcationKind::Flip`] point of [`continue_forced_engine`]), continued in `sigma` within the
/// gain interval of `settings`. Branch switching: the eigenvector `v` of the one-period map's
/// Jacobian for the multiplier at -1 is the direction of the new branch at the flip (it leaves
/// perpendicular to the gain, `sigma - sigma_f ~ w^2` along `w v`), so the first point is
/// corrected on the hyperplane `v^T (z - z_f) = eps` of the two-period map (`eps` 1e-3 scaled,
/// then 1e-2 and 1e-4 if that fails; the hyperplane excludes the period-one orbit at the flip),
/// and the continuation goes on from there away from the flip.
///
/// # Errors
///
/// Bad settings or a point that is not a period-one flip ([`Error::InvalidParameter`]); no
/// period-two orbit near the flip ([`Error::NoConvergence`]).
pub fn continue_period_doubled(
    xi: f64,
    omega_ratio: f64,
    flip: &ForcedPoint,
    settings: &ContinuationSettings,
) -> Result<Continuation<ForcedPoint>> {
    settings.validate()?;
    require_positive("xi", xi)?;
    require_positive("omega_ratio", omega_ratio)?;
    if flip.periods != 1 {
        return Err(Error::invalid(
            "flip.periods",
            flip.periods as f64,
            "must be 1 (a flip of a period-one branch)",
        ));
    }
    let near = flip
        .multipliers
        .iter()
        .map(|m| ((m.re + 1.0).hypot(m.im), m))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    if !near.is_some_and(|(d, m)| d <= 1e-3 && m.im == 0.0) {
        return Err(Error::invalid(
            "flip.multipliers",
            flip.spectral_radius,
            "must include a real multiplier at -1 (to 1e-3)",
        ));
    }
    let one = Forced::new(
        xi,
        omega_ratio,
        settings,
        flip.sigma.abs().max(1.0),
        flip.phase,
    );
    let zf = DVector::from_vec(vec![
        flip.state[0] / one.r[0],
        flip.state[1] / one.r[1],
        flip.sigma / one.rp,
    ]);
    // The null vector of DP + I (scaled) at the flip.
    let ev = one.eval(&zf)?;
    let m = DMatrix::from_fn(2, 2, |i, j| {
        ev.jf[(i, j)] + 2.0 * f64::from(u8::from(i == j))
    });
    let (r0, r1) = (m.row(0).norm(), m.row(1).norm());
    let row = if r0 >= r1 { m.row(0) } else { m.row(1) };
    let v = DVector::from_vec(vec![row[1], -row[0]]);
    let vn = v.norm();
    if !(vn.is_finite() && vn > 0.0) {
        return Err(Error::Numerical {
            what: "period doubling",
            detail: "no eigenvector for the multiplier -1".into(),
        });
    }
    let mut dir = DVector::zeros(3);
    dir[0] = v[0] / vn;
    dir[1] = v[1] / vn;
    let two = Forced {
        periods: 2,
        phi: (free_matrix(xi, omega_ratio) * 2.0).exp(),
        ..one
    };
    let mut last = None;
    for eps in [1e-3, 1e-2, 1e-4] {
        let zp = &zf + &dir * eps;
        match correct(&two, &zp, &dir).and_then(|(z, ev, _)| make(&two, z, ev, &dir)) {
            Ok(first) => return trace_from(&two, first),
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or(Error::NoConvergence {
        solver: "period doubling",
        detail: "no period-two orbit near the flip".into(),
    }))
}

// ---------------------------------------------------------------------------------------------
// Period doubling of loop orbits: the two-return map.

/// The two-return problem of a loop: `F(y, p) = P(P(y; p); p) - y` in the scaled coordinates of
/// the period-one context `one`, with `D_y F = DP(y_1) DP(y_0) - I` from the exact monodromy
/// of each return and `D_p F` by a forward difference over both returns.
struct Ctx2<'a, const N: usize> {
    one: Ctx<'a, N>,
}

/// Two returns from a state.
struct TwoReturns<const N: usize> {
    /// The (admissible) start state.
    y: [f64; N],
    /// The state after both returns.
    end: [f64; N],
    /// The two return times.
    times: [f64; 2],
    /// `DP(y_1) DP(y_0)` on the variables.
    dp: DMatrix<f64>,
    /// Events over both returns.
    events: usize,
}

impl<const N: usize> Ctx2<'_, N> {
    /// Both returns from the state at `z`, with the derivative of the two-return map.
    fn two_returns(&self, z: &DVector<f64>) -> Result<TwoReturns<N>> {
        let c = &self.one;
        let tl = c.time_loop(c.gain(z))?;
        let model = Model::<N>::new(&tl);
        let mut map = c.map_for(&model, JacobianMethod::Exact);
        let y = admissible(&model, c.state(z));
        let fd = c.s.orbit.fd_step;
        let r1 = map.run(y, false)?;
        let d1 = map_jacobian(&mut map, &c.vars, &c.r, fd, JacobianMethod::Exact, &y, &r1)?;
        let y1 = admissible(&model, r1.end);
        let r2 = map.run(y1, false)?;
        let d2 = map_jacobian(&mut map, &c.vars, &c.r, fd, JacobianMethod::Exact, &y1, &r2)?;
        Ok(TwoReturns {
            y,
            end: r2.end,
            times: [r1.t, r2.t],
            dp: d2 * d1,
            events: r1.events + r2.events,
        })
    }
}

impl<const N: usize> Problem for Ctx2<'_, N> {
    type Data = ([f64; N], [f64; 2], usize);
    type Point = BranchPoint;

    fn settings(&self) -> &ContinuationSettings {
        self.one.s
    }
    fn k(&self) -> usize {
        self.one.vars.len()
    }
    fn rp(&self) -> f64 {
        self.one.rp
    }

    fn eval(&self, z: &DVector<f64>) -> Result<Eval<Self::Data>> {
        let c = &self.one;
        let p = c.gain(z);
        let TwoReturns {
            y,
            end,
            times,
            dp,
            events,
        } = self.two_returns(z)?;
        let h = c.gain_h(p);
        let tl2 = c.time_loop(p + h)?;
        let model2 = Model::<N>::new(&tl2);
        let mut map2 = c.map_for(&model2, JacobianMethod::FiniteDifferences);
        let e1 = map2.run(y, false)?.end;
        let end2 = map2.run(admissible(&model2, e1), false)?.end;
        let (f, jf, resid) = c.scaled_system(&y, &end, &dp, &end2, h);
        Ok(Eval {
            f,
            jf,
            resid,
            data: (y, times, events),
        })
    }

    /// The point record: the orbit's multipliers are those of `DP^2`; its period and frequency
    /// are of the two returns, its events the sum over both; the fundamental, bias and peak are
    /// measured over the first return.
    fn record(
        &self,
        z: &DVector<f64>,
        ev: &Eval<Self::Data>,
        tau: &DVector<f64>,
    ) -> Result<(BranchPoint, [f64; 3], [usize; 3])> {
        let c = &self.one;
        let k = c.k();
        let p = c.gain(z);
        let tl = c.time_loop(p)?;
        let model = Model::<N>::new(&tl);
        let (y, times, events) = ev.data;
        let mut orbit = c.orbit_of(&model, &ev.jf, y, ev.resid)?;
        orbit.period = times[0] + times[1];
        orbit.w = TAU / orbit.period;
        orbit.events = events;
        let sigma = c.beta_limit.map(|bl| orbit.amplitude / bl);
        let (tests, config) = tests_of(&orbit.multipliers);
        Ok((
            BranchPoint {
                gain: p,
                sigma,
                symmetric: false,
                tangent_gain: tau[k],
                orbit,
            },
            tests,
            config,
        ))
    }

    fn equilibrium(&self, p: &BranchPoint) -> bool {
        self.one.equilibrium(p)
    }
    fn returns(&self) -> usize {
        2
    }
}

/// The scaled distance `|P(y) - y|` of the first return of a two-return point: zero on the
/// period-one orbit, the separation of the two returns on the period-doubled one.
fn return_gap<const N: usize>(two: &Ctx2<N>, z: &DVector<f64>) -> Result<f64> {
    let c = &two.one;
    let tl = c.time_loop(c.gain(z))?;
    let model = Model::<N>::new(&tl);
    let mut map = c.map_for(&model, JacobianMethod::FiniteDifferences);
    let y = admissible(&model, c.state(z));
    let end = map.run(y, false)?.end;
    Ok(c.vars
        .iter()
        .zip(&c.r)
        .fold(0.0f64, |m, (&v, r)| m.max(((end[v] - y[v]) / r).abs())))
}

/// The period-doubled branch born at a flip `flip` of a loop branch (a located
/// [`BifurcationKind::Flip`] of [`continue_orbit`]), continued in the gain within the interval of
/// `settings` on the two-return map `P^2` (the branch's [`Branch::returns`] is 2). Branch
/// switching as in [`continue_period_doubled`]: the null vector `v` of `DP + I` (scaled, the
/// multiplier -1) is the direction of the new branch at the flip, so the first point is
/// corrected on the hyperplane `v^T (z - z_f) = eps` of `P^2 - I` (`eps` 1e-3 scaled, each sign,
/// then 1e-2 and 1e-4); a first point whose two returns coincide (scaled gap below 1e-6) is the
/// period-one orbit and is rejected. Each point's orbit has the multipliers of `DP^2` and the
/// period of both returns; its fundamental and bias are those of the first return.
///
/// # Errors
///
/// Bad settings, `flip` not a flip ([`Error::InvalidParameter`]); no period-two orbit near it
/// ([`Error::NoConvergence`]).
pub fn continue_period_doubled_loop(
    lp: &Loop,
    flip: &Bifurcation,
    settings: &ContinuationSettings,
) -> Result<Continuation> {
    settings.validate()?;
    if flip.kind != BifurcationKind::Flip {
        return Err(Error::invalid("flip.kind", 0.0, "must be a flip"));
    }
    let l = lp.with_gain(flip.point.gain);
    let tl = l.time_loop()?;
    dispatch!(tl.order(), doubled_n(&l, &tl, flip, settings))
}

fn doubled_n<const N: usize>(
    lp: &Loop,
    tl: &TimeLoop,
    flip: &Bifurcation,
    s: &ContinuationSettings,
) -> Result<Continuation> {
    let (ctx, zf) = loop_ctx::<N>(lp, tl, &flip.point.orbit, s)?;
    let k = ctx.k();
    let ev = ctx.eval(&zf)?;
    // DP + I (scaled) = D_y F + 2 I; its null vector is the eigenvector of the multiplier -1.
    let m = DMatrix::from_fn(k, k, |i, j| {
        ev.jf[(i, j)] + 2.0 * f64::from(u8::from(i == j))
    });
    let dir = null_direction(m, "period doubling")?;
    let two = Ctx2 { one: ctx };
    // A first point whose two returns coincide is the period-one orbit.
    switch_onto(&two, &zf, &dir, "period doubling", |first| {
        let gap = return_gap(&two, &first.z).unwrap_or(0.0);
        (gap <= 1e-6).then_some("the corrector returned to the period-one orbit")
    })
}

#[cfg(test)]
mod tests {
    use super::stalled;

    /// The residual histories of the report's exact curves: quadratic and fast linear
    /// convergence go on; a corrector cycling between two points, stagnating or creeping by less
    /// than half over three iterations gives up.
    #[test]
    fn a_corrector_stalls_only_without_progress() {
        let go_on = |h: &[f64]| (1..h.len()).all(|n| !stalled(&h[..n], h[n]));
        assert!(go_on(&[1e-2, 3e-4, 3e-5, 3e-6, 7e-9, 3e-12]));
        assert!(go_on(&[4e-3, 5e-5, 7e-5, 2e-5, 5e-7, 1e-11]));
        assert!(go_on(&[2e-4, 7e-5, 3e-5, 1e-5, 4e-6, 2e-6, 6e-7]));
        // Cycling, stagnating, creeping: stalled at the fourth residual.
        for h in [
            [1e-1, 4e-3, 1e-1, 4e-3],
            [6e-7, 6e-7, 6e-7, 6e-7],
            [1e-4, 9e-5, 6e-5, 4e-5],
        ] {
            assert!(go_on(&h[..3]), "{h:?}");
            assert!(stalled(&h[..3], h[3]), "{h:?}");
        }
        // Never before three iterations.
        assert!(!stalled(&[1e-3, 1e-3], 1e-3));
    }
}
