//! The exact counterparts of figures 12 and 13: for every `(a0, wn)` curve of the
//! describing-function boundaries ([`crate::balance::boundaries`]), the exact periodic orbits of
//! the nonlinear closed loop continued in `a1` ([`crate::time::continuation`]), with their
//! bifurcations and the describing function's relative error in `sigma` and `w` along them.
//!
//! # Method
//!
//! Each describing-function branch of a curve seeds exact branches: at every gain of
//! [`ExactSettings::seed_gains`] the branch passes (its `sigma`, `w` interpolated there), or at
//! its middle point when it passes none. A seed is brought onto the Poincaré section by a short
//! run from its linearised cycle and Newton's method
//! ([`crate::time::orbit::orbit_near_cycle`]); a seed whose orbit already lies on an exact
//! branch of the curve (same gain bracket, `sigma` within 1e-3 relative) is dropped; the others
//! are continued both ways in `a1` over `(0, a1_max]`. Seeds whose Newton fails are listed with
//! the reason ([`ExactCurve::failed_seeds`]), not hidden.
//!
//! Curves are computed in parallel (rayon, one task per curve, each curve sequential), so the
//! result does not depend on the number of threads (tested with 1 and 2).
//!
//! # Where the describing function's verdict is wrong
//!
//! [`verdict_comparison`] compares, per rate gain, the figure-11 verdict
//! ([`crate::balance::Verdict`], the rule of [`crate::balance::verdict`]) given by the
//! describing-function branches of a curve with the one given by its exact branches. At a gain
//! `a1` the cycles are where the branches cross the line `a1 = const` (linear interpolation
//! between points), with their stability (harmonic-balance Jacobian sign, or Floquet
//! multipliers); the linear (`sigma -> 0`) stability is the exact one of [`crate::linear`], the
//! same for both. The verdict is then:
//!
//! - linearly stable, no unstable cycle: `stable` (every disturbance decays);
//! - linearly stable, an unstable cycle: `stable_below` the lowest one (smaller disturbances
//!   decay, larger ones do not);
//! - linearly unstable, a stable cycle: `stable_limit_cycle` (the motion settles on the lowest
//!   stable cycle);
//! - linearly unstable, no stable cycle: `divergent`.
//!
//! For the exact branches `divergent` means *no stable periodic orbit among those found*: the
//! motion does not settle on a cycle, but it need not grow without bound (it can wander on a
//! torus or a chaotic set, as at the worked example, `a1 = 35`, `beta_l = 90`, between the
//! one-sided orbits, which are not continued unless a seed lands on them).
//!
//! The describing function is *wrong* on a gain interval where the two verdicts are of
//! different kinds (its amplitudes being off is what [`DfError`] measures). Only the presence
//! of a stable or an unstable cycle matters for the kind, so the kind can change only at a
//! linear crossing, at an end or turn of a branch, or where a branch changes stability: those
//! are the candidate edges ([`Edge`]), each with its resolution in `a1` (how far the true edge
//! may be from the stated one): 0 for a linear crossing (a polynomial root) and for the ends of
//! the gain range; the final bracket of a located bifurcation
//! ([`crate::time::continuation::Bifurcation::gain_bracket`], about 1e-8 relative); the
//! distance to the farther neighbour of a stability change interpolated between two points
//! (spectral radius 1 linearly between the exact points, the midpoint between
//! describing-function samples); the larger `a1` step of the two adjacent segments for an end
//! or turn of a branch at a sample point (the true end or fold lies within about a step of the
//! sample). An interval edged by an exact branch that stopped short (corrector failure, point
//! limit) is flagged ([`VerdictPiece::exact_branch_stopped`]), as is one inside which a
//! describing-function branch that seeded no exact branch has a cycle
//! ([`VerdictPiece::df_branch_unmatched`]) and one narrower than its edges' resolution
//! ([`VerdictPiece::resolved`]): there the exact picture may be incomplete rather than the
//! describing function wrong. [`VerdictPiece::established`] is a wrong interval with none of
//! these flags.
//!
//! # Hazards
//!
//! Those of [`crate::time::continuation`]: branches end at grazing corners the corrector cannot
//! turn, where orbits stop returning to the section, or at `max_points`; an exact branch that
//! no describing-function branch comes near is not found. With a delay, also where an impact on
//! a stop passes through the section (the crate's hazards page, "Exact curves with a delay").

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::balance::{BoundaryCurves, CurvePoint, Stability, Verdict};
use crate::error::{require_positive, Result};
use crate::feedback::Loop;
use crate::linear::Interval;
use crate::time::continuation::{
    continue_orbit, Bifurcation, BifurcationKind, Branch, BranchEnd, ContinuationSettings,
};
use crate::time::orbit::orbit_near_cycle;
use crate::time::orbit::{OrbitSettings, OrbitStability};
use crate::vehicle::Vehicle;

mod verdict;

pub use verdict::{
    compare_tracks, df_tracks, exact_tracks, verdict_comparison, Edge, EdgeSource, TrackPoint,
    VerdictPiece,
};

/// Knobs of the exact curves (one place).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExactSettings {
    /// The continuation settings (the gain interval is set to `(0, a1_max]` per curve).
    pub continuation: ContinuationSettings,
    /// Gains at which describing-function branches seed exact ones (default `[35]`, the worked
    /// example's).
    pub seed_gains: Vec<f64>,
    /// Largest rate gain, s (default 80, as figures 12-13).
    pub a1_max: f64,
}

impl Default for ExactSettings {
    fn default() -> Self {
        Self {
            continuation: ContinuationSettings {
                max_points: 120,
                ..ContinuationSettings::default()
            },
            seed_gains: vec![35.0],
            a1_max: 80.0,
        }
    }
}

/// The describing function's relative error at one exact point: `sigma_df / sigma - 1` and
/// `w_df / w - 1`, with the describing-function branch interpolated linearly in `a1`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DfError {
    /// Rate gain, s.
    pub a1: f64,
    /// `sigma_df / sigma_exact - 1`.
    pub sigma: f64,
    /// `w_df / w_exact - 1`.
    pub w: f64,
}

/// Where an exact branch was seeded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Seed {
    /// Index of the describing-function branch in [`BoundaryCurves::branches`].
    pub df_branch: usize,
    /// Rate gain, s.
    pub a1: f64,
    /// The describing function's `sigma` there.
    pub df_sigma: f64,
    /// The describing function's `w` there, rad/s.
    pub df_w: f64,
}

/// One exact branch with its seed and the describing function's error along it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExactBranch {
    /// Where it was seeded.
    pub seed: Seed,
    /// The continued branch (points in the order of continuation, from the seed).
    pub branch: Branch,
    /// The describing function's error at the points where its seeding branch covers the gain.
    pub df_error: Vec<DfError>,
}

/// The exact curves of one `(xi, a0, wn)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExactCurve {
    /// Engine damping ratio.
    pub xi: f64,
    /// Attitude gain.
    pub a0: f64,
    /// Engine natural frequency, rad/s.
    pub wn: f64,
    /// Stop angle, degrees.
    pub beta_limit_deg: f64,
    /// The exact branches (two per kept seed: up and down in `a1`).
    pub branches: Vec<ExactBranch>,
    /// The bifurcations located on them (`branch` indexes [`ExactCurve::branches`]).
    pub bifurcations: Vec<Bifurcation>,
    /// Seeds whose exact orbit was not found, with the reason.
    pub failed_seeds: Vec<String>,
}

/// `(sigma, w)` of a describing-function branch at `a1`, interpolated linearly between the
/// first pair of consecutive points that brackets it.
fn df_at(points: &[CurvePoint], a1: f64) -> Option<(f64, f64)> {
    points.windows(2).find_map(|p| {
        let (a, b) = (&p[0], &p[1]);
        let (lo, hi) = if a.a1 <= b.a1 { (a, b) } else { (b, a) };
        if lo.a1 <= a1 && a1 <= hi.a1 && hi.a1 > lo.a1 {
            let t = (a1 - lo.a1) / (hi.a1 - lo.a1);
            Some((
                lo.sigma + t * (hi.sigma - lo.sigma),
                lo.w + t * (hi.w - lo.w),
            ))
        } else {
            None
        }
    })
}

/// The exact curves for one describing-function curve `df` of the paper's loop with `vehicle`
/// and stop angle `beta_limit_deg`, without a delay (see the module docs): [`exact_curve_of`]
/// on [`Loop::lester`].
///
/// # Errors
///
/// Bad settings or loop parameters ([`crate::Error::InvalidParameter`]). Seeds that fail are
/// listed, not errors.
pub fn exact_curve(
    vehicle: &Vehicle,
    df: &BoundaryCurves,
    beta_limit_deg: f64,
    settings: &ExactSettings,
) -> Result<ExactCurve> {
    require_positive("a1_max", settings.a1_max)?;
    let base = Loop::lester(
        vehicle,
        df.a0,
        settings.a1_max,
        df.xi,
        df.wn,
        beta_limit_deg,
    )?;
    exact_curve_of(&base, df, settings)
}

/// The exact curves of the paper's loop `base` (the rigid vehicle with one engine, any stop
/// angle and delay) beside its describing-function boundary `branches` and linear crossings
/// `linear_a1` ([`Loop::boundaries`]): [`exact_curve_of`] on the curve they make with the loop's
/// `xi`, `a0` and `wn`. The one entry of `dfstab boundaries --exact` and Python's
/// `Loop.boundaries(exact=True)`, so that both refuse the same loops.
///
/// # Errors
///
/// A loop that is not the paper's (`element`: not one engine, or a vehicle with bending or
/// slosh modes or filters, or no attitude gain); those of [`exact_curve_of`].
pub fn exact_boundaries(
    base: &Loop,
    branches: &[crate::balance::Branch],
    linear_a1: &[f64],
    settings: &ExactSettings,
) -> Result<ExactCurve> {
    let rigid = base
        .plant
        .as_ref()
        .is_some_and(crate::plant::VehicleLoop::is_rigid);
    let (Some(crate::nonlinearity::Element::Engine { xi, wn, .. }), Some(a0), true) =
        (base.element.single(), base.a0, rigid)
    else {
        return Err(crate::Error::invalid(
            "element",
            0.0,
            "the exact branches need the paper's loop (the rigid vehicle with one engine with \
             stops; no modes or filters)",
        ));
    };
    let curve = BoundaryCurves {
        xi,
        a0,
        wn,
        branches: branches.to_vec(),
        linear_a1: linear_a1.to_vec(),
    };
    exact_curve_of(base, &curve, settings)
}

/// The exact curves for one describing-function curve `df` of the paper's loop `base` (its
/// vehicle, stop angle and delay; its gain `a1` is replaced by each seed's), see the module
/// docs. With a delay (`base.delay() > 0`) the orbits are those of the delayed return map
/// ([`crate::time::delayed::orbit`], the history over `[-tau, 0]` part of the state) and their
/// continuation the delayed one ([`crate::time::continuation::continue_orbit`] dispatches to
/// it); each point carries its multipliers' accuracy ([`LoopOrbit::multiplier_accuracy`]).
///
/// # Errors
///
/// Bad settings ([`crate::Error::InvalidParameter`]); a loop that is not an engine loop
/// (`element`); a user's initial history (named `history`: periodic orbits do not depend on
/// it, the search starts from the linearised cycles). Seeds that fail are listed, not errors.
///
/// [`LoopOrbit::multiplier_accuracy`]: crate::time::orbit::LoopOrbit::multiplier_accuracy
pub fn exact_curve_of(
    base: &Loop,
    df: &BoundaryCurves,
    settings: &ExactSettings,
) -> Result<ExactCurve> {
    require_positive("a1_max", settings.a1_max)?;
    base.require_default_history("the exact branches (boundaries --exact)")?;
    let Some(crate::nonlinearity::Element::Engine { beta_limit_deg, .. }) = base.element.single()
    else {
        return Err(crate::Error::invalid(
            "element",
            0.0,
            "the exact curves of figures 12-13 need the paper's loop (one engine with stops)",
        ));
    };
    let cs = ContinuationSettings {
        gain_min: 1e-3 * settings.a1_max,
        gain_max: settings.a1_max,
        ..settings.continuation
    };
    cs.validate()?;
    let bl = beta_limit_deg.to_radians();
    let mut out = ExactCurve {
        xi: df.xi,
        a0: df.a0,
        wn: df.wn,
        beta_limit_deg,
        branches: Vec::new(),
        bifurcations: Vec::new(),
        failed_seeds: Vec::new(),
    };
    for (bi, b) in df.branches.iter().enumerate() {
        let mut seeds: Vec<Seed> = settings
            .seed_gains
            .iter()
            .filter_map(|&g| {
                df_at(&b.points, g).map(|(s, w)| Seed {
                    df_branch: bi,
                    a1: g,
                    df_sigma: s,
                    df_w: w,
                })
            })
            .collect();
        if seeds.is_empty() {
            if let Some(p) = b.points.get(b.points.len() / 2) {
                seeds.push(Seed {
                    df_branch: bi,
                    a1: p.a1,
                    df_sigma: p.sigma,
                    df_w: p.w,
                });
            }
        }
        for seed in seeds {
            if !(seed.a1 > cs.gain_min && seed.a1 <= cs.gain_max) {
                continue;
            }
            let l = base.with_gain(seed.a1);
            let orbit =
                match orbit_near_cycle(&l, seed.df_sigma, seed.df_w, &OrbitSettings::default()) {
                    Ok(o) => o,
                    Err(e) => {
                        out.failed_seeds.push(format!(
                            "describing-function branch {bi} at a1 = {}: {e}",
                            seed.a1
                        ));
                        continue;
                    }
                };
            let sigma = orbit.amplitude / bl;
            let known = out.branches.iter().any(|eb| {
                eb.branch.points.windows(2).any(|p| {
                    let (a, z) = (&p[0], &p[1]);
                    let (lo, hi) = (a.gain.min(z.gain), a.gain.max(z.gain));
                    let (sa, sz) = (a.sigma.unwrap_or(0.0), z.sigma.unwrap_or(0.0));
                    lo <= seed.a1
                        && seed.a1 <= hi
                        && (sa.min(sz) * (1.0 - 1e-3)..=sa.max(sz) * (1.0 + 1e-3)).contains(&sigma)
                })
            });
            if known {
                continue;
            }
            for dir in [1.0, -1.0] {
                let c = continue_orbit(&l, &orbit, dir, &cs)?;
                let offset = out.branches.len();
                for br in c.branches {
                    let df_error = br
                        .points
                        .iter()
                        .filter_map(|p| {
                            let (s, w) = df_at(&b.points, p.gain)?;
                            let se = p.sigma?;
                            Some(DfError {
                                a1: p.gain,
                                sigma: s / se - 1.0,
                                w: w / p.orbit.w - 1.0,
                            })
                        })
                        .collect();
                    out.branches.push(ExactBranch {
                        seed,
                        branch: br,
                        df_error,
                    });
                }
                out.bifurcations
                    .extend(c.bifurcations.into_iter().map(|mut bf| {
                        bf.branch += offset;
                        bf
                    }));
            }
        }
    }
    Ok(out)
}

/// [`exact_curve`] for every curve of `df` (figures 12 or 13), in parallel, in the order of `df`.
///
/// # Errors
///
/// Those of [`exact_curve`].
pub fn exact_curves(
    vehicle: &Vehicle,
    df: &[BoundaryCurves],
    beta_limit_deg: f64,
    settings: &ExactSettings,
) -> Result<Vec<ExactCurve>> {
    df.par_iter()
        .map(|c| exact_curve(vehicle, c, beta_limit_deg, settings))
        .collect()
}

#[cfg(test)]
mod tests;
