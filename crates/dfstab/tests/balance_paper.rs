//! The paper's worked example (a0 = 20, wn = 2, xi = 0.4; figure 10) with the engine describing
//! function, and figure-12 curves for a few (a0, wn).

use dfstab::balance::{
    boundary_curves, case, growth_rate, limit_cycles, BranchEnd, ContinuationOptions, DfTable,
    LinearPart, SearchBox, Stability, Verdict,
};
use dfstab::describing::EngineDf;
use dfstab::vehicle::Vehicle;

fn lp(a1: f64) -> LinearPart {
    LinearPart::paper(&Vehicle::max_q().plant().unwrap(), 20.0, a1)
}

#[test]
fn worked_example_beta_limit_90() {
    let plant = Vehicle::max_q().plant().unwrap();
    let nl = EngineDf::new(0.4, 2.0, 90.0).unwrap();
    let table = DfTable::new(&nl, SearchBox::default()).unwrap();
    // a1 = 35: the paper's stable limit cycle, sigma about 0.9 at w = 2 rad/s (figure 10(a)).
    let c = case(&table, &plant, 0.4, 2.0, 20.0, 35.0).unwrap();
    assert!(
        !c.linearly_stable,
        "no a1 is linearly stable for a0 = 20, wn = 2"
    );
    assert_eq!(c.limit_cycles.cycles.len(), 1);
    let lc = &c.limit_cycles.cycles[0];
    assert!(
        (lc.sigma - 0.9).abs() < 0.05 * 0.9 && (lc.w - 2.0).abs() < 0.05 * 2.0,
        "{lc:?}"
    );
    assert!((lc.sigma - 0.89182).abs() < 1e-4 && (lc.w - 2.01639).abs() < 1e-4);
    assert_eq!(lc.stability, Stability::Stable);
    assert_eq!(lc.paper_rule, Stability::Stable);
    assert!(lc.residual < 1e-10);
    assert!(matches!(c.verdict, Verdict::StableLimitCycle { .. }));
    // a1 = 12: the paper's unstable limit cycle. It reads sigma = 1.5, w = 0.8 off its graphs; the
    // exact intersection is sigma = 2.052, w = 0.637 (the curves nearly graze there: (1.5, 0.8) misses
    // eq. (28) by only 0.04 dB and 0.6 degrees).
    let c = case(&table, &plant, 0.4, 2.0, 20.0, 12.0).unwrap();
    let un: Vec<_> = c
        .limit_cycles
        .cycles
        .iter()
        .filter(|l| l.stability == Stability::Unstable)
        .collect();
    assert_eq!(un.len(), 1);
    assert!(
        (un[0].sigma - 2.05196).abs() < 1e-4 && (un[0].w - 0.63688).abs() < 1e-4,
        "{:?}",
        un[0]
    );
    assert_eq!(un[0].paper_rule, Stability::Unstable);
    assert_eq!(un[0].branch.to_string(), "dwell");
    let g = (nl_n(&nl, 1.5, 0.8) * lp(12.0).g(0.8)).to_polar();
    assert!((20.0 * g.0.log10()).abs() < 0.05 && (g.1.to_degrees().abs() - 180.0).abs() < 1.0);
    // Below it, a stable limit cycle on the one-sided (symmetry-breaking) branch at sigma = 0.80.
    let st: Vec<_> = c
        .limit_cycles
        .cycles
        .iter()
        .filter(|l| l.stability == Stability::Stable)
        .collect();
    assert_eq!(st.len(), 1);
    assert!((st[0].sigma - 0.80447).abs() < 1e-4 && (st[0].w - 1.18421).abs() < 1e-4);
    // independent check of both classifications: growth rate of the perturbed balance
    for l in &c.limit_cycles.cycles {
        let e_up = growth_rate(&nl, &lp(12.0), l, 1e-3 * l.sigma).unwrap();
        let e_dn = growth_rate(&nl, &lp(12.0), l, -1e-3 * l.sigma).unwrap();
        assert_eq!(
            e_up < 0.0 && e_dn > 0.0,
            l.stability == Stability::Stable,
            "{l:?} {e_up} {e_dn}"
        );
        assert_eq!(e_up > 0.0 && e_dn < 0.0, l.stability == Stability::Unstable);
    }
}

fn nl_n(nl: &EngineDf, s: f64, w: f64) -> num_complex::Complex64 {
    use dfstab::nonlinearity::Nonlinearity;
    nl.branches(s, w).unwrap()[0].n
}

#[test]
fn a1_12_every_branch() {
    // Every coexisting engine steady state as a branch (slow: searched on a smaller box).
    let nl = EngineDf::new(0.4, 2.0, 90.0).unwrap().with_every_branch();
    let bx = SearchBox {
        sigma_min: 0.5,
        sigma_max: 3.0,
        w_min: 0.4,
        w_max: 2.5,
        n_sigma: 24,
        n_w: 30,
        margin: 0.25,
    };
    let table = DfTable::new(&nl, bx).unwrap();
    let lc = limit_cycles(&table, &lp(12.0)).unwrap().cycles;
    let got: Vec<(String, Stability, bool)> = lc
        .iter()
        .map(|l| (l.branch.to_string(), l.stability, l.df_attracting))
        .collect();
    assert_eq!(
        got,
        vec![
            ("one-sided-upper".to_string(), Stability::Stable, true),
            ("touch-unstable".to_string(), Stability::Stable, false),
            ("dwell".to_string(), Stability::Unstable, true),
        ]
    );
}

#[test]
fn worked_example_beta_limit_45() {
    // With 45-degree stops the a1 = 35 limit cycle is at sigma = 1.071, w = 2.157 (beta0 = 48.2 deg,
    // not the paper's 0.9 x 45 = 40.5): 90 degrees reproduces the paper's figures better.
    let plant = Vehicle::max_q().plant().unwrap();
    let nl = EngineDf::new(0.4, 2.0, 45.0).unwrap();
    let table = DfTable::new(&nl, SearchBox::default()).unwrap();
    let c = case(&table, &plant, 0.4, 2.0, 20.0, 35.0).unwrap();
    assert_eq!(c.limit_cycles.cycles.len(), 1);
    let l = &c.limit_cycles.cycles[0];
    assert!(
        (l.sigma - 1.07129).abs() < 1e-4
            && (l.w - 2.15656).abs() < 1e-4
            && (l.beta0_deg - 48.208).abs() < 1e-2
    );
    assert_eq!(l.stability, Stability::Stable);
}

#[test]
fn engine_boundaries_end_on_the_linear_boundary() {
    let plant = Vehicle::max_q().plant().unwrap();
    let opts = ContinuationOptions::default();
    for (a0, wn) in [(10.0, 3.0), (20.0, 2.0)] {
        let nl = EngineDf::new(0.4, wn, 90.0).unwrap();
        let table = DfTable::new(&nl, SearchBox::default()).unwrap();
        let cv = boundary_curves(&table, &plant, 0.4, a0, wn, &opts).unwrap();
        assert!(!cv.branches.is_empty());
        for b in &cv.branches {
            for p in &b.points {
                assert!(p.residual < 1e-9, "{p:?}");
            }
            for e in [b.start, b.end] {
                if let BranchEnd::Linear { a1 } = e {
                    assert!(
                        cv.linear_a1.iter().any(|l| (l - a1).abs() <= 1e-4 * l),
                        "{a1} {:?}",
                        cv.linear_a1
                    );
                }
                assert!(
                    !matches!(e, BranchEnd::Stalled | BranchEnd::MaxPoints),
                    "{a0} {wn}: {e:?} {:?} {:?} {:?} {:?}",
                    b.start,
                    b.end,
                    b.points.first(),
                    b.points.last()
                );
            }
        }
        for l in &cv.linear_a1 {
            assert!(cv.branches.iter().any(|b| [b.start, b.end]
                .iter()
                .any(|e| matches!(e, BranchEnd::Linear { a1 } if (a1 - l).abs() <= 1e-4 * l))));
        }
        // the traced curve through a1 = 35 (a0 = 20, wn = 2) passes the worked example's limit cycle
        if (a0 - 20.0).abs() < 1e-12 {
            assert!(cv.branches.iter().any(|b| b
                .points
                .iter()
                .any(|p| (p.a1 - 35.0).abs() < 2.0 && (p.sigma - 0.89).abs() < 0.05)));
        }
    }
}

#[test]
fn figure_11_map_and_figure_10_overlay() {
    use dfstab::balance::{overlay, region_map, Fate};
    let plant = Vehicle::max_q().plant().unwrap();
    let nl = EngineDf::new(0.4, 2.0, 90.0).unwrap();
    let table = DfTable::new(&nl, SearchBox::default()).unwrap();
    let map = region_map(
        &table,
        &plant,
        0.4,
        2.0,
        20.0,
        &[12.0, 35.0],
        &[0.5, 1.0, 3.0],
    )
    .unwrap();
    let lc = |f: &Fate| match f {
        Fate::LimitCycle { sigma } => *sigma,
        _ => f64::NAN,
    };
    // a1 = 12: small and medium motions settle on the sigma = 0.80 cycle, large ones diverge
    assert!((lc(&map.fates[0][0]) - 0.8045).abs() < 1e-3);
    assert!((lc(&map.fates[0][1]) - 0.8045).abs() < 1e-3);
    assert_eq!(map.fates[0][2], Fate::Diverges);
    // a1 = 35: everything settles on the sigma = 0.89 cycle
    for f in &map.fates[1] {
        assert!((lc(f) - 0.8918).abs() < 1e-3);
    }
    // figure 10(a): at the limit cycle, G and 1/N meet in the gain-phase plane (eq. (28))
    let c = case(&table, &plant, 0.4, 2.0, 20.0, 35.0).unwrap();
    let l = &c.limit_cycles.cycles[0];
    let ov = overlay(&nl, &lp(35.0), &[l.w], &[l.sigma], &[l.w], &[l.sigma]).unwrap();
    let (g, n) = (&ov.g[0], &ov.constant_w[0].points[0]);
    assert!((g.mag_db - n.mag_db).abs() < 1e-8);
    assert!(((g.phase_deg - n.phase_deg).rem_euclid(360.0) + 1e-8).rem_euclid(360.0) < 1e-6);
    assert_eq!(ov.constant_sigma[0].points.len(), 1);
}

#[test]
fn engine_brute_force_finds_nothing_more() {
    // The fast search on the engine's describing function (jumps, seams, one-sided branches) must not
    // miss a root that Newton from every node of a grid of 24 x 28 finds (smaller box and sample than
    // the saturated-engine test in balance.rs: N is costlier).
    use dfstab::balance::brute_force_limit_cycles;
    let bx = SearchBox {
        sigma_min: 0.5,
        sigma_max: 3.0,
        w_min: 0.4,
        w_max: 2.5,
        n_sigma: 12,
        n_w: 14,
        margin: 0.25,
    };
    let fast_bx = SearchBox {
        n_sigma: 72,
        n_w: 110,
        ..bx
    };
    let mut roots = 0;
    for (wn, a0, a1) in [(2.0, 20.0, 12.0)] {
        let nl = EngineDf::new(0.4, wn, 90.0).unwrap();
        let table = DfTable::new(&nl, fast_bx).unwrap();
        let lpa = LinearPart::paper(&Vehicle::max_q().plant().unwrap(), a0, a1);
        let fast = limit_cycles(&table, &lpa).unwrap();
        for (s, w, b) in brute_force_limit_cycles(&nl, &bx, &lpa, 2).unwrap() {
            assert!(
                fast.cycles
                    .iter()
                    .any(|c| (c.sigma - s).abs() < 1e-6 * s && (c.w - w).abs() < 1e-6 * w),
                "missed sigma {s} w {w} ({b}) for wn {wn} a0 {a0} a1 {a1}: {:?}",
                fast.cycles
            );
            roots += 1;
        }
    }
    assert!(roots >= 2);
}
