//! Tests of the exact figures' verdict comparison on hand-made tracks.

// The hand-made inputs have answers exact in binary floating point.
#![allow(clippy::float_cmp)]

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
