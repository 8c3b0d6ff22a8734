//! Where the describing function's verdict is wrong: the tracks of the branches, their segments
//! and the comparison of the two verdicts gain by gain (see the [`super`] module docs).

use super::*;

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
pub(super) struct Segment {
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
pub(super) fn segments(
    tracks: &[Vec<TrackPoint>],
    exact: bool,
    edges: &mut Vec<Edge>,
) -> Vec<Segment> {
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
pub(super) fn close_at_crossing(t: &[TrackPoint], crossings: &[f64]) -> Vec<TrackPoint> {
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
pub(super) fn verdict_at(segs: &[Segment], linearly_stable: bool, a1: f64) -> Verdict {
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

pub(super) fn same_kind(a: &Verdict, b: &Verdict) -> bool {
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
