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
//! no describing-function branch comes near is not found.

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
/// and stop angle `beta_limit_deg` (see the module docs).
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
            let l = Loop::lester(vehicle, df.a0, seed.a1, df.xi, df.wn, beta_limit_deg)?;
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

/// What makes an edge of a verdict interval (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EdgeSource {
    /// An end of the gain range compared.
    RangeEnd,
    /// A crossing of the linear stability boundary ([`crate::linear::stable_set`]).
    LinearCrossing,
    /// An end or turn of a describing-function branch, at a sample point.
    DfBranch,
    /// A change of the describing-function stability between two samples (their midpoint).
    DfStabilityChange,
    /// An end or turn of an exact branch, at a continuation point; `end` says why the branch
    /// ended when it is its last point.
    ExactBranch {
        /// Why the branch ended (its last point only).
        end: Option<BranchEnd>,
    },
    /// A change of the exact stability between two points with no bifurcation located between
    /// them (spectral radius 1, interpolated linearly).
    ExactStabilityChange,
    /// A located bifurcation of an exact branch.
    Bifurcation {
        /// Its kind.
        bifurcation: BifurcationKind,
    },
}

/// An edge of a verdict interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Edge {
    /// Rate gain, s.
    pub a1: f64,
    /// How far the true edge may be from `a1`, s (see the module docs).
    pub resolution: f64,
    /// What makes it.
    pub source: EdgeSource,
}

/// One gain interval of constant verdict kinds ([`verdict_comparison`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VerdictPiece {
    /// Lower edge.
    pub lo: Edge,
    /// Upper edge.
    pub hi: Edge,
    /// The gain at which the two verdicts (their amplitudes) are given, s: the middle of the
    /// widest stretch between candidate edges inside the interval.
    pub a1_sample: f64,
    /// The describing function's verdict there.
    pub df: Verdict,
    /// The exact branches' verdict there.
    pub exact: Verdict,
    /// Whether the two verdicts are of the same kind.
    pub agrees: bool,
    /// Whether an edge is the last point of an exact branch that stopped short (corrector
    /// failure or point limit): the exact picture may be incomplete there.
    pub exact_branch_stopped: bool,
    /// Whether the interval is wider than the sum of its edges' resolutions plus 1e-6 relative
    /// (else it may be an artefact of where the branches were sampled, or of where they meet
    /// the linear boundary, whose gains agree only to about that).
    pub resolved: bool,
    /// Whether a describing-function cycle inside the interval lies at a gain that no exact
    /// branch seeded from its branch reaches (the seed failed, converged onto a branch already
    /// found, or its branch stopped before): the exact counterpart of that cycle was not
    /// followed there, so the exact verdict may miss it.
    pub df_branch_unmatched: bool,
}

impl VerdictPiece {
    /// Whether the describing function is shown wrong here beyond doubt: the verdicts differ,
    /// the interval is resolved, no exact branch stopped short at its edges and every
    /// describing-function cycle in it has an exact branch seeded from its branch.
    pub fn established(&self) -> bool {
        !self.agrees && self.resolved && !self.exact_branch_stopped && !self.df_branch_unmatched
    }
}

/// One point of a branch as the verdict comparison sees it: gain, cycle, stability (`None` at
/// a point where it changes, a located bifurcation or an indeterminate harmonic-balance point)
/// and, for exact points, the spectral radius of the multipliers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackPoint {
    /// Rate gain, s.
    pub a1: f64,
    /// Amplitude ratio.
    pub sigma: f64,
    /// Frequency, rad/s.
    pub w: f64,
    /// Stable (`Some(true)`), unstable (`Some(false)`) or changing here (`None`).
    pub stable: Option<bool>,
    /// Spectral radius of the Floquet multipliers (exact points only).
    pub rho: Option<f64>,
    /// What this point is as an edge.
    pub source: EdgeSource,
    /// Its resolution; `None`: the larger `a1` step of the adjacent segments.
    pub resolution: Option<f64>,
}

/// The describing-function branches of `df` as tracks.
pub fn df_tracks(df: &BoundaryCurves) -> Vec<Vec<TrackPoint>> {
    df.branches
        .iter()
        .map(|b| {
            b.points
                .iter()
                .map(|p| TrackPoint {
                    a1: p.a1,
                    sigma: p.sigma,
                    w: p.w,
                    stable: match p.stability {
                        Stability::Stable => Some(true),
                        Stability::Unstable => Some(false),
                        Stability::Indeterminate => None,
                    },
                    rho: None,
                    source: EdgeSource::DfBranch,
                    resolution: None,
                })
                .collect()
        })
        .collect()
}

/// The exact branches of `ex` as tracks, with their located bifurcations inserted between the
/// points they lie between (points without `sigma` are left out).
pub fn exact_tracks(ex: &ExactCurve) -> Vec<Vec<TrackPoint>> {
    ex.branches
        .iter()
        .enumerate()
        .map(|(bi, b)| {
            let n = b.branch.points.len();
            let mut out = Vec::with_capacity(n);
            for (i, p) in b.branch.points.iter().enumerate() {
                if let Some(sigma) = p.sigma {
                    out.push(TrackPoint {
                        a1: p.gain,
                        sigma,
                        w: p.orbit.w,
                        stable: Some(p.orbit.stability == OrbitStability::Stable),
                        rho: Some(p.orbit.spectral_radius),
                        source: EdgeSource::ExactBranch {
                            end: (i + 1 == n).then_some(b.branch.end),
                        },
                        resolution: None,
                    });
                }
                for bf in ex
                    .bifurcations
                    .iter()
                    .filter(|bf| bf.branch == bi && bf.after == i && i + 1 < n)
                {
                    if let Some(sigma) = bf.point.sigma {
                        out.push(TrackPoint {
                            a1: bf.point.gain,
                            sigma,
                            w: bf.point.orbit.w,
                            stable: None,
                            rho: Some(bf.point.orbit.spectral_radius),
                            source: EdgeSource::Bifurcation {
                                bifurcation: bf.kind,
                            },
                            resolution: Some(bf.gain_bracket),
                        });
                    }
                }
            }
            out
        })
        .collect()
}

/// A straight piece of a branch with one stability.
#[derive(Debug, Clone, Copy)]
struct Segment {
    a: (f64, f64, f64),
    b: (f64, f64, f64),
    stable: bool,
}

impl Segment {
    /// `(sigma, w)` where the segment crosses `a1`, if it does.
    fn at(&self, a1: f64) -> Option<(f64, f64)> {
        let (lo, hi) = if self.a.0 <= self.b.0 {
            (self.a, self.b)
        } else {
            (self.b, self.a)
        };
        if !(lo.0 <= a1 && a1 <= hi.0) {
            return None;
        }
        if hi.0 <= lo.0 {
            return Some((lo.1.min(hi.1), if lo.1 <= hi.1 { lo.2 } else { hi.2 }));
        }
        let t = (a1 - lo.0) / (hi.0 - lo.0);
        Some((lo.1 + t * (hi.1 - lo.1), lo.2 + t * (hi.2 - lo.2)))
    }
}

/// Splits tracks into segments of one stability; pushes every candidate edge.
fn segments(tracks: &[Vec<TrackPoint>], exact: bool, edges: &mut Vec<Edge>) -> Vec<Segment> {
    let mut segs = Vec::new();
    for t in tracks {
        for (i, p) in t.iter().enumerate() {
            let step = |j: Option<usize>| {
                j.and_then(|j| t.get(j))
                    .map_or(0.0, |q| (q.a1 - p.a1).abs())
            };
            edges.push(Edge {
                a1: p.a1,
                resolution: p
                    .resolution
                    .unwrap_or_else(|| step(i.checked_sub(1)).max(step(Some(i + 1)))),
                source: p.source,
            });
        }
        for w in t.windows(2) {
            let (p, q) = (&w[0], &w[1]);
            let (Some(sp), Some(sq)) = (p.stable.or(q.stable), q.stable.or(p.stable)) else {
                continue;
            };
            let (pa, qa) = ((p.a1, p.sigma, p.w), (q.a1, q.sigma, q.w));
            if sp == sq {
                segs.push(Segment {
                    a: pa,
                    b: qa,
                    stable: sp,
                });
                continue;
            }
            let s = match (p.rho, q.rho) {
                (Some(rp), Some(rq)) if exact && (rq - rp).abs() > 0.0 => {
                    ((1.0 - rp) / (rq - rp)).clamp(0.0, 1.0)
                }
                _ => 0.5,
            };
            let m = (
                p.a1 + s * (q.a1 - p.a1),
                p.sigma + s * (q.sigma - p.sigma),
                p.w + s * (q.w - p.w),
            );
            edges.push(Edge {
                a1: m.0,
                resolution: (m.0 - p.a1).abs().max((q.a1 - m.0).abs()),
                source: if exact {
                    EdgeSource::ExactStabilityChange
                } else {
                    EdgeSource::DfStabilityChange
                },
            });
            segs.push(Segment {
                a: pa,
                b: m,
                stable: sp,
            });
            segs.push(Segment {
                a: m,
                b: qa,
                stable: sq,
            });
        }
    }
    segs
}

/// A track whose exact branch ended shrinking to the equilibrium (its orbit `sigma -> 0`),
/// closed at the linear crossing nearest to its last point when that lies within the last
/// step (or 1e-3 relative): the branch is born there (a Hopf point: the loop is linear at small
/// amplitude), and without the closing point the sliver between its last point and the crossing
/// would read as a gain without the cycle.
fn close_at_crossing(t: &[TrackPoint], crossings: &[f64]) -> Vec<TrackPoint> {
    let mut out = t.to_vec();
    let (Some(last), Some(prev)) = (t.last(), t.len().checked_sub(2).map(|i| &t[i])) else {
        return out;
    };
    if last.source
        != (EdgeSource::ExactBranch {
            end: Some(BranchEnd::Equilibrium),
        })
    {
        return out;
    }
    let reach = (last.a1 - prev.a1).abs().max(1e-3 * last.a1.abs());
    let near = crossings
        .iter()
        .copied()
        .min_by(|a, b| (a - last.a1).abs().total_cmp(&(b - last.a1).abs()));
    if let Some(c) = near.filter(|c| (c - last.a1).abs() <= reach) {
        out.push(TrackPoint {
            a1: c,
            sigma: 0.0,
            source: EdgeSource::LinearCrossing,
            resolution: Some(0.0),
            ..*last
        });
    }
    out
}

/// The figure-11 verdict at `a1` from the cycles of `segs` and the linear stability (the rule
/// of [`crate::balance::verdict`]: the lowest unstable cycle bounds the region of attraction of
/// a linearly stable loop, the lowest stable cycle is where a linearly unstable one settles).
fn verdict_at(segs: &[Segment], linearly_stable: bool, a1: f64) -> Verdict {
    let lowest = |stable: bool| {
        segs.iter()
            .filter(|s| s.stable == stable)
            .filter_map(|s| s.at(a1))
            .min_by(|x, y| x.0.total_cmp(&y.0))
    };
    if linearly_stable {
        lowest(false).map_or(Verdict::Stable, |(sigma, _)| Verdict::StableBelow { sigma })
    } else {
        lowest(true).map_or(Verdict::Divergent, |(sigma, w)| Verdict::StableLimitCycle {
            sigma,
            w,
        })
    }
}

fn same_kind(a: &Verdict, b: &Verdict) -> bool {
    std::mem::discriminant(a) == std::mem::discriminant(b)
}

/// The verdict comparison over the gain range `[a1_lo, a1_hi]` (see the module docs) from
/// describing-function and exact tracks and the linearly stable `a1` intervals: the range cut
/// into intervals of constant verdict kinds, ascending, each with both verdicts and its edges.
/// A pure function of its inputs (no solver runs).
///
/// `seeded[i]` lists the exact tracks seeded from describing-function track `i` (a missing
/// entry: none); a describing-function cycle at a gain none of them reaches is unmatched there
/// ([`VerdictPiece::df_branch_unmatched`]).
pub fn compare_tracks(
    df: &[Vec<TrackPoint>],
    seeded: &[Vec<usize>],
    exact: &[Vec<TrackPoint>],
    stable_a1: &[Interval],
    (a1_lo, a1_hi): (f64, f64),
) -> Vec<VerdictPiece> {
    if a1_lo.is_nan() || a1_hi.is_nan() || a1_lo >= a1_hi {
        return Vec::new();
    }
    let mut edges = vec![
        Edge {
            a1: a1_lo,
            resolution: 0.0,
            source: EdgeSource::RangeEnd,
        },
        Edge {
            a1: a1_hi,
            resolution: 0.0,
            source: EdgeSource::RangeEnd,
        },
    ];
    for iv in stable_a1 {
        for a1 in std::iter::once(iv.lo).chain(iv.hi) {
            edges.push(Edge {
                a1,
                resolution: 0.0,
                source: EdgeSource::LinearCrossing,
            });
        }
    }
    let crossings: Vec<f64> = stable_a1
        .iter()
        .flat_map(|iv| std::iter::once(iv.lo).chain(iv.hi))
        .filter(|a| *a > 0.0 && a.is_finite())
        .collect();
    let exact: Vec<Vec<TrackPoint>> = exact
        .iter()
        .map(|t| close_at_crossing(t, &crossings))
        .collect();
    let ds = segments(df, false, &mut edges);
    let es = segments(&exact, true, &mut edges);
    let per_track = |tracks: &[Vec<TrackPoint>], exact: bool| -> Vec<Vec<Segment>> {
        tracks
            .iter()
            .map(|t| segments(std::slice::from_ref(t), exact, &mut Vec::new()))
            .collect()
    };
    let (dft, ext) = (per_track(df, false), per_track(&exact, true));
    let covers = |segs: &[Segment], a1: f64| segs.iter().any(|s| s.at(a1).is_some());
    let unmatched_at = |a1: f64| {
        dft.iter().enumerate().any(|(i, d)| {
            covers(d, a1)
                && !seeded
                    .get(i)
                    .into_iter()
                    .flatten()
                    .any(|&j| ext.get(j).is_some_and(|e| covers(e, a1)))
        })
    };
    edges.retain(|e| e.a1.is_finite() && a1_lo <= e.a1 && e.a1 <= a1_hi);
    // At a gain both a linear crossing and a branch end (a branch born there), the crossing.
    // Ascending; of edges at the same gain the best resolved first, and only it kept.
    edges.sort_by(|x, y| {
        x.a1.total_cmp(&y.a1)
            .then(x.resolution.total_cmp(&y.resolution))
    });
    edges.dedup_by(|later, kept| later.a1 - kept.a1 <= 1e-12 * kept.a1.abs().max(1.0));
    let linear = |a1: f64| stable_a1.iter().any(|iv| iv.contains(a1));
    let stopped = |e: &Edge| {
        matches!(
            e.source,
            EdgeSource::ExactBranch {
                end: Some(BranchEnd::CorrectorFailed | BranchEnd::MaxPoints)
            }
        )
    };
    let mut out: Vec<(VerdictPiece, f64)> = Vec::new();
    for w in edges.windows(2) {
        let (lo, hi) = (w[0], w[1]);
        let mid = 0.5 * (lo.a1 + hi.a1);
        let ls = linear(mid);
        let (d, x) = (verdict_at(&ds, ls, mid), verdict_at(&es, ls, mid));
        let width = hi.a1 - lo.a1;
        let um = unmatched_at(mid);
        match out.last_mut() {
            Some((last, widest)) if same_kind(&last.df, &d) && same_kind(&last.exact, &x) => {
                last.hi = hi;
                last.df_branch_unmatched |= um;
                if width > *widest {
                    *widest = width;
                    last.a1_sample = mid;
                    last.df = d;
                    last.exact = x;
                }
            }
            _ => out.push((
                VerdictPiece {
                    lo,
                    hi,
                    a1_sample: mid,
                    df: d,
                    exact: x,
                    agrees: same_kind(&d, &x),
                    exact_branch_stopped: false,
                    resolved: false,
                    df_branch_unmatched: um,
                },
                width,
            )),
        }
    }
    out.into_iter()
        .map(|(mut p, _)| {
            p.exact_branch_stopped = stopped(&p.lo) || stopped(&p.hi);
            p.resolved = p.hi.a1 - p.lo.a1
                > p.lo.resolution + p.hi.resolution + 1e-6 * p.hi.a1.abs().max(1.0);
            p
        })
        .collect()
}

/// [`compare_tracks`] for a describing-function curve and its exact curve (the exact branches
/// seeded from a branch of `df` are those whose seed names it), with the linearly
/// stable rate gains `stable_a1` of the same `(xi, wn, a0)`, over `[a1_lo, a1_hi]`.
pub fn verdict_comparison(
    df: &BoundaryCurves,
    exact: &ExactCurve,
    stable_a1: &[Interval],
    range: (f64, f64),
) -> Vec<VerdictPiece> {
    let seeded: Vec<Vec<usize>> = (0..df.branches.len())
        .map(|i| {
            (0..exact.branches.len())
                .filter(|&j| exact.branches[j].seed.df_branch == i)
                .collect()
        })
        .collect();
    compare_tracks(
        &df_tracks(df),
        &seeded,
        &exact_tracks(exact),
        stable_a1,
        range,
    )
}

#[cfg(test)]
// The hand-made inputs have answers exact in binary floating point.
#[allow(clippy::float_cmp)]
mod tests {
    use super::*;

    /// A track of sample points `(a1, sigma, stable)` (`w = 1`), exact (with spectral radii
    /// 0.5 / 1.5) or describing-function.
    fn track(pts: &[(f64, f64, Option<bool>)], exact: bool) -> Vec<TrackPoint> {
        let n = pts.len();
        pts.iter()
            .enumerate()
            .map(|(i, &(a1, sigma, stable))| TrackPoint {
                a1,
                sigma,
                w: 1.0,
                stable,
                rho: exact.then(|| if stable == Some(true) { 0.5 } else { 1.5 }),
                source: if exact {
                    EdgeSource::ExactBranch {
                        end: (i + 1 == n).then_some(BranchEnd::GainBound),
                    }
                } else {
                    EdgeSource::DfBranch
                },
                resolution: None,
            })
            .collect()
    }

    /// The stable-cycle verdict's `sigma`, `w` to 1e-12.
    fn assert_cycle(v: Verdict, sigma: f64, w: f64) {
        let Verdict::StableLimitCycle { sigma: s, w: x } = v else {
            panic!("{v:?}")
        };
        assert!((s - sigma).abs() < 1e-12 && (x - w).abs() < 1e-12, "{v:?}");
    }

    fn kinds(p: &[VerdictPiece]) -> Vec<(f64, f64, bool)> {
        p.iter().map(|p| (p.lo.a1, p.hi.a1, p.agrees)).collect()
    }

    /// Linearly unstable everywhere; the describing function's stable cycle covers [2, 8], the
    /// exact one [3, 10]: wrong on [2, 3] (a stable cycle predicted, none exact: divergent) and
    /// on [8, 10] (divergence predicted, a stable exact cycle). Edges from the branch ends with
    /// the adjacent steps as resolution.
    #[test]
    fn shifted_stable_branches_give_two_wrong_intervals() {
        let df = [track(
            &[
                (2.0, 1.0, Some(true)),
                (5.0, 1.2, Some(true)),
                (8.0, 1.4, Some(true)),
            ],
            false,
        )];
        let ex = [track(
            &[
                (3.0, 0.9, Some(true)),
                (6.0, 1.1, Some(true)),
                (10.0, 1.3, Some(true)),
            ],
            true,
        )];
        let p = compare_tracks(&df, &[], &ex, &[], (1.0, 10.0));
        assert_eq!(
            kinds(&p),
            [
                (1.0, 2.0, true),
                (2.0, 3.0, false),
                (3.0, 8.0, true),
                (8.0, 10.0, false)
            ]
        );
        // The widest stretch of [2, 3] is all of it: the middle, 2.5.
        assert_cycle(p[1].df, 1.0 + 0.2 * 0.5 / 3.0, 1.0);
        assert_eq!(p[1].exact, Verdict::Divergent);
        assert_eq!(p[1].lo.source, EdgeSource::DfBranch);
        assert_eq!(p[1].lo.resolution, 3.0);
        assert_eq!(p[1].hi.resolution, 3.0);
        assert_eq!(p[3].df, Verdict::Divergent);
        assert!(matches!(p[3].exact, Verdict::StableLimitCycle { .. }));
        // The exact branch's last point is at the range end: the range end (resolution 0) wins.
        assert_eq!(p[3].hi.source, EdgeSource::RangeEnd);
        assert!(p.iter().all(|p| !p.exact_branch_stopped));
        // Both wrong intervals are narrower than their edges' resolutions (the samples are 3
        // apart): not resolved, not established.
        assert!(!p[1].resolved && !p[3].resolved && !p[1].established());
    }

    /// Linearly stable everywhere; the describing function has an unstable cycle throughout
    /// (stable below it), the exact branch is stable up to a1 = 5 (spectral radius 0.5 at 4,
    /// 1.5 at 6: 1 at 5 by interpolation) and unstable above: wrong on [1, 5] (no exact
    /// threshold there: every disturbance decays), right on [5, 9], edge at 5 to within 1.
    #[test]
    fn interpolated_stability_change_is_an_edge() {
        let df = [track(
            &[(1.0, 2.0, Some(false)), (9.0, 2.0, Some(false))],
            false,
        )];
        let ex = [track(
            &[
                (1.0, 1.0, Some(true)),
                (4.0, 1.0, Some(true)),
                (6.0, 1.0, Some(false)),
                (9.0, 1.0, Some(false)),
            ],
            true,
        )];
        let stable = [Interval { lo: 0.0, hi: None }];
        let p = compare_tracks(&df, &[], &ex, &stable, (1.0, 9.0));
        assert_eq!(kinds(&p), [(1.0, 5.0, false), (5.0, 9.0, true)]);
        assert_eq!(p[0].df, Verdict::StableBelow { sigma: 2.0 });
        assert_eq!(p[0].exact, Verdict::Stable);
        assert_eq!(p[0].hi.source, EdgeSource::ExactStabilityChange);
        assert_eq!(p[0].hi.resolution, 1.0);
        assert_eq!(p[1].exact, Verdict::StableBelow { sigma: 1.0 });
    }

    /// A fold of the exact branch located at a1 = 8 (bracket 1e-9): the stable and unstable
    /// cycles exist below it, none above. Linearly unstable: the exact verdict is a stable
    /// cycle below 8 and divergence above; the describing function's stable cycle reaches 10.
    /// Wrong on [8, 10], edged by the fold to 1e-9, and flagged when the upper exact end had
    /// stopped short.
    #[test]
    fn located_fold_is_an_edge_with_its_bracket() {
        let df = [track(
            &[(0.0, 1.0, Some(true)), (10.0, 1.0, Some(true))],
            false,
        )];
        let mut ex = track(
            &[
                (2.0, 1.0, Some(true)),
                (6.0, 1.2, Some(true)),
                (8.0, 1.5, None),
                (6.0, 1.8, Some(false)),
                (7.0, 2.5, Some(false)),
            ],
            true,
        );
        ex[2].source = EdgeSource::Bifurcation {
            bifurcation: BifurcationKind::Fold,
        };
        ex[2].resolution = Some(1e-9);
        let p = compare_tracks(&df, &[], &[ex], &[], (2.0, 10.0));
        assert_eq!(kinds(&p), [(2.0, 8.0, true), (8.0, 10.0, false)]);
        assert_eq!(p[1].lo.resolution, 1e-9);
        assert_eq!(
            p[1].lo.source,
            EdgeSource::Bifurcation {
                bifurcation: BifurcationKind::Fold
            }
        );
        assert_eq!(p[1].exact, Verdict::Divergent);
        // Candidate edges in [2, 8] at 2, 6, 7, 8: the verdict is given at 4, the middle of the
        // widest stretch, on the lowest (stable) exact cycle there.
        assert_eq!(p[0].a1_sample, 4.0);
        assert_cycle(p[0].exact, 1.1, 1.0);
        // An exact branch that stopped on a corrector failure at 6 edges a wrong interval
        // [6, 10] that may be an artefact: flagged (as is the piece below it).
        let mut short = track(&[(2.0, 1.0, Some(true)), (6.0, 1.2, Some(true))], true);
        short[1].source = EdgeSource::ExactBranch {
            end: Some(BranchEnd::CorrectorFailed),
        };
        let q = compare_tracks(&df, &[], &[short], &[], (2.0, 10.0));
        assert_eq!(kinds(&q), [(2.0, 6.0, true), (6.0, 10.0, false)]);
        assert!(q[1].exact_branch_stopped && q[0].exact_branch_stopped);
        assert!(p.iter().all(|p| !p.exact_branch_stopped));
    }

    /// A stable exact branch that shrinks to the equilibrium at a1 = 4.9999 beside the linear
    /// crossing at 5 (linearly unstable above 5, the cycle born there) is closed at the
    /// crossing: no sliver [4.9999, 5] without the cycle; the describing function's branch
    /// reaches the crossing too, so the two agree on the whole range. Far from any crossing
    /// (the crossing at 3) the branch is not closed and the gap is a (resolved) wrong interval.
    #[test]
    fn branch_shrinking_to_the_equilibrium_closes_at_the_crossing() {
        let stable = [Interval {
            lo: 0.0,
            hi: Some(5.0),
        }];
        let df = [track(
            &[(5.0, 0.0, Some(true)), (9.0, 1.0, Some(true))],
            false,
        )];
        let mut ex = track(
            &[
                (9.0, 1.1, Some(true)),
                (7.0, 0.5, Some(true)),
                (5.0001, 1e-6, Some(true)),
            ],
            true,
        );
        ex[2].source = EdgeSource::ExactBranch {
            end: Some(BranchEnd::Equilibrium),
        };
        let p = compare_tracks(&df, &[], &[ex.clone()], &stable, (1.0, 9.0));
        assert_eq!(kinds(&p), [(1.0, 5.0, true), (5.0, 9.0, true)]);
        assert!(p.iter().all(|p| p.resolved));
        let stable3 = [Interval {
            lo: 0.0,
            hi: Some(3.0),
        }];
        let df3 = [track(
            &[(3.0, 0.0, Some(true)), (9.0, 1.0, Some(true))],
            false,
        )];
        let q = compare_tracks(&df3, &[], &[ex], &stable3, (1.0, 9.0));
        assert_eq!(
            kinds(&q),
            [(1.0, 3.0, true), (3.0, 5.0001, false), (5.0001, 9.0, true)]
        );
        assert!(q[1].resolved);
    }

    /// An unstable describing-function branch that seeded no exact branch (unmatched) makes the
    /// describing function's verdict `stable_below` where the exact one is `stable`: wrong,
    /// but not established (the exact saddle may just not have been found); with an exact
    /// branch seeded from it over the same gains, the wrong interval is established. The 1e-6 relative floor makes a
    /// 1e-7 wide interval unresolved.
    #[test]
    fn unmatched_branches_and_slivers_are_not_established() {
        let stable = [Interval { lo: 0.0, hi: None }];
        let df = [track(
            &[
                (2.0, 4.0, Some(false)),
                (2.1, 4.1, Some(false)),
                (5.9, 4.4, Some(false)),
                (6.0, 4.5, Some(false)),
            ],
            false,
        )];
        let p = compare_tracks(&df, &[], &[], &stable, (1.0, 9.0));
        assert_eq!(
            kinds(&p),
            [(1.0, 2.0, true), (2.0, 6.0, false), (6.0, 9.0, true)]
        );
        assert!(
            p[1].df_branch_unmatched && p[1].resolved && !p[1].established(),
            "{:?}",
            p[1]
        );
        assert!(!p[0].df_branch_unmatched && !p[2].df_branch_unmatched);
        // Seeded an exact branch that is stable (no threshold) over the same gains: matched.
        let ex = [track(
            &[(1.5, 1.0, Some(true)), (6.5, 1.0, Some(true))],
            true,
        )];
        let q = compare_tracks(&df, &[vec![0]], &ex, &stable, (1.0, 9.0));
        assert!(q[1].established(), "{:?}", q[1]);
        // The same exact branch stopping at 4 (range end at its last point is a gain bound):
        // its part [4, 6] is unmatched, so the wrong interval [2, 6] is not established.
        let ex4 = [track(
            &[(1.5, 1.0, Some(true)), (4.0, 1.0, Some(true))],
            true,
        )];
        let r4 = compare_tracks(&df, &[vec![0]], &ex4, &stable, (1.0, 9.0));
        assert_eq!(kinds(&r4), kinds(&q));
        assert!(r4[1].df_branch_unmatched && !r4[1].established());
        let sliver = [track(
            &[(5.0, 4.0, Some(false)), (5.0 + 1e-7, 4.0, Some(false))],
            false,
        )];
        let r = compare_tracks(&sliver, &[], &[], &stable, (1.0, 9.0));
        assert!(r[1].df_branch_unmatched);
        assert_eq!(r.len(), 3);
        assert!(!r[1].agrees && !r[1].resolved && !r[1].established());
    }

    /// No cycles at all; linearly stable above a1 = 5 only: both verdicts are divergent below
    /// and stable above; they agree everywhere, and the cut is the linear crossing (exact).
    #[test]
    fn linear_crossing_cuts_without_disagreement() {
        let stable = [Interval { lo: 5.0, hi: None }];
        let p = compare_tracks(&[], &[], &[], &stable, (1.0, 9.0));
        assert_eq!(kinds(&p), [(1.0, 5.0, true), (5.0, 9.0, true)]);
        assert_eq!(p[0].df, Verdict::Divergent);
        assert_eq!(p[1].exact, Verdict::Stable);
        assert_eq!(p[0].hi.source, EdgeSource::LinearCrossing);
        assert_eq!(p[0].hi.resolution, 0.0);
        assert!(compare_tracks(&[], &[], &[], &stable, (3.0, 3.0)).is_empty());
    }
}
