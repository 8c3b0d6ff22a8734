//! Properties of the linear analysis on random loops: boundaries are sharp, gain-phase data are
//! consistent with direct evaluation, margins sit on their crossovers, root-locus branches are
//! continuous and end where the theory says.

use dfstab::linear::{
    char_poly, gain_phase, linear_open_loop, log_grid, margins, open_loop_g, root_locus,
    stable_set, LoopParams,
};
use dfstab::vehicle::Vehicle;
use proptest::prelude::*;

fn stable_by_roots(plant: &dfstab::tf::Tf, p: &LoopParams, a1: f64) -> bool {
    char_poly(plant, p, a1).roots().iter().all(|r| r.re < 0.0)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn boundaries_are_sharp(xi in 0.05f64..1.5, wn in 0.5f64..10.0, a0 in 0.5f64..120.0) {
        let plant = Vehicle::max_q().plant().unwrap();
        let p = LoopParams::new(xi, wn, a0).unwrap();
        let s = stable_set(&plant, &p);
        for iv in &s.stable_a1 {
            if iv.lo > 0.0 {
                prop_assert!(stable_by_roots(&plant, &p, iv.lo * 1.001));
                prop_assert!(!stable_by_roots(&plant, &p, iv.lo * 0.999));
            }
            if let Some(h) = iv.hi {
                prop_assert!(stable_by_roots(&plant, &p, h * 0.999));
                prop_assert!(!stable_by_roots(&plant, &p, h * 1.001));
            }
        }
        // mu intervals are the image of the a1 intervals under mu = a0/a1
        prop_assert_eq!(s.stable_a1.len(), s.stable_mu.len());
        for (a, m) in s.stable_a1.iter().zip(s.stable_mu.iter().rev()) {
            if let Some(h) = a.hi { prop_assert!((m.lo - a0 / h).abs() <= 1e-12 * m.lo); }
        }
    }
}

#[test]
fn gain_phase_matches_direct_evaluation_and_is_continuous() {
    let plant = Vehicle::max_q().plant().unwrap();
    let ws = log_grid(0.05, 50.0, 400).unwrap();
    for a1 in [12.0, 35.0] {
        let g = open_loop_g(&plant, 20.0, a1);
        let pts = gain_phase(&g, &ws);
        assert_eq!(pts.len(), 400);
        for w in pts.windows(2) {
            assert!(
                (w[1].phase_deg - w[0].phase_deg).abs() < 10.0,
                "phase jump at {}",
                w[1].w
            );
        }
        for q in &pts {
            let v = g.eval_jw(q.w);
            assert!((q.mag - v.norm()).abs() <= 1e-12 * v.norm());
            assert!((q.mag_db - 20.0 * v.norm().log10()).abs() < 1e-9);
            let d = (q.phase_deg - v.arg().to_degrees()).rem_euclid(360.0);
            assert!(d.min(360.0 - d) < 1e-8, "phase mismatch at w = {}", q.w);
        }
    }
}

#[test]
fn margins_sit_on_their_crossovers() {
    let plant = Vehicle::max_q().plant().unwrap();
    let p = LoopParams::new(0.7, 4.0, 20.0).unwrap();
    for a1 in [10.0, 30.0, 60.0, 80.0] {
        let m = margins(&plant, &p, a1, 0.01, 100.0).unwrap();
        let l = linear_open_loop(&plant, &p, a1);
        assert!(!m.phase_margins.is_empty() && !m.gain_margins.is_empty());
        for (w, _) in &m.phase_margins {
            assert!((l.mag(*w) - 1.0).abs() < 1e-9, "|L| at gain crossover {w}");
        }
        for (w, gm) in &m.gain_margins {
            let v = l.eval_jw(*w);
            assert!(
                v.im.abs() <= 1e-9 * v.norm() && v.re < 0.0,
                "L(j{w}) = {v} not on the negative real axis"
            );
            assert!((gm + 20.0 * v.norm().log10()).abs() < 1e-9);
        }
        assert_eq!(m.closed_loop_stable, stable_by_roots(&plant, &p, a1));
    }
}

#[test]
fn root_locus_branches_are_continuous_and_end_at_the_zeros() {
    let plant = Vehicle::max_q().plant().unwrap();
    let p = LoopParams::new(0.4, 2.0, 20.0).unwrap();
    let rl = root_locus(&plant, &p, 100.0, 2001).unwrap();
    assert_eq!(rl.branches.len(), 5);
    for b in &rl.branches {
        assert_eq!(b.len(), rl.a1.len());
        for w in b.windows(2) {
            assert!(
                (w[1] - w[0]).norm() < 0.2,
                "branch jumps by {}",
                (w[1] - w[0]).norm()
            );
        }
    }
    // Start points are the a1 = 0 roots; two finite zeros (s = 0 and the root of A) attract two branches.
    for (b, s) in rl.branches.iter().zip(&rl.start) {
        assert!((b[0] - s).norm() < 1e-9 || rl.start.iter().any(|r| (b[0] - r).norm() < 1e-9));
    }
    assert_eq!(rl.end.len(), 2);
    for z in &rl.end {
        let nearest = rl
            .branches
            .iter()
            .map(|b| (b.last().unwrap() - z).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(nearest < 0.05, "no branch ends near the zero {z}");
    }
}
