//! Period doubling of loop orbits (issue 11, item 3): the paper's loop at beta_l = 90, a0 20,
//! wn 2, xi 0.4, whose settled orbit at a1 = 12 has the multiplier -1.195 (README). Continued
//! down in a1 the multiplier passes -1 (a flip near a1 = 11.97); the period-doubled branch is
//! switched onto and continued on the two-return map.

use dfstab::feedback::Loop;
use dfstab::time::continuation::{
    continue_orbit, continue_period_doubled_loop, BifurcationKind, ContinuationSettings,
};
use dfstab::time::orbit::{orbit_from_run, return_map, JacobianMethod};
use dfstab::time::orbit::{OrbitSettings, OrbitStability};
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::vehicle::Vehicle;

/// The scaled gap `|P(y) - y|` (largest component over its magnitude on the orbit, at least
/// 1e-9 of the largest) of one return from `y`.
fn gap(l: &Loop, y: &[f64], period: f64) -> f64 {
    let tl = l.time_loop().unwrap();
    let r = return_map(
        &tl,
        y,
        period,
        &OrbitSettings::default(),
        JacobianMethod::Exact,
    )
    .unwrap();
    let big = y.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    y.iter()
        .zip(&r.end)
        .map(|(a, b)| (a - b).abs() / a.abs().max(1e-3 * big))
        .fold(0.0, f64::max)
}

/// The flip is located (multiplier -1 to 1e-6); the period-two branch leaves it: at its first
/// point (eps 1e-3 from the flip) the two returns nearly coincide and its multipliers are the
/// squares of the period-one orbit's at the flip (to 5e-3: the first point is O(eps) away), along
/// it the two returns are distinct (gap above 1e-6) and grow away from the flip, its gain stays
/// on the side where the period-one orbit is unstable (supercritical: a1 > a1_flip), and a plain
/// simulation started on a stable period-two orbit stays on it: its section point recurs every
/// second crossing to 1e-7 (relative to the largest state) for 40 periods, while successive crossings differ.
#[test]
fn flip_of_the_paper_loop_and_its_period_two_branch() {
    let l = Loop::lester(&Vehicle::max_q(), 20.0, 12.0, 0.4, 2.0, 90.0).unwrap();
    let tl = l.time_loop().unwrap();
    let run = simulate(
        &tl,
        &[0.2, 0.0, 0.0, 0.0, 0.0],
        300.0,
        &TimeSimSettings::default(),
    )
    .unwrap();
    let o = orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap();
    assert!((o.multipliers[0].re + 1.1954).abs() < 1e-3);
    let s = ContinuationSettings {
        gain_min: 11.0,
        gain_max: 13.0,
        ..ContinuationSettings::default()
    };
    let c = continue_orbit(&l, &o, -1.0, &s).unwrap();
    let flip = c
        .bifurcations
        .iter()
        .find(|b| b.kind == BifurcationKind::Flip)
        .expect("a flip below a1 = 12");
    let mf = &flip.point.orbit.multipliers;
    eprintln!("flip at a1 = {:.10}, multipliers {mf:?}", flip.point.gain);
    assert!((mf[0].re + 1.0).abs() < 1e-6 && mf[0].im == 0.0);
    let d = continue_period_doubled_loop(&l, flip, &s).unwrap();
    let br = &d.branches[0];
    assert_eq!(br.returns, 2);
    assert!(br.points.len() >= 5, "{} points", br.points.len());
    let first = &br.points[0];
    // The squares of the period-one multipliers at the flip against the first point's.
    let mut sq: Vec<f64> = mf.iter().map(|m| m.abs * m.abs).collect();
    sq.sort_by(|a, b| b.total_cmp(a));
    for (a, m) in sq.iter().zip(&first.orbit.multipliers) {
        eprintln!("  mu^2 {a:.6} against {:.6}", m.abs);
        assert!((a - m.abs).abs() < 5e-3);
    }
    let mut gaps = Vec::new();
    for p in &br.points {
        let lg = l.with_gain(p.gain);
        let g = gap(&lg, &p.orbit.state, 0.5 * p.orbit.period);
        eprintln!(
            "  a1 {:.8} period {:.6} rho {:.6} {:?} gap {g:.2e}",
            p.gain, p.orbit.period, p.orbit.spectral_radius, p.orbit.stability
        );
        assert!(p.gain >= flip.point.gain - 1e-9);
        assert!(g > 1e-6);
        gaps.push(g);
    }
    assert!(gaps[0] < 0.02);
    assert!(gaps.last().unwrap() > &(2.0 * gaps[0]));
    // A stable period-two orbit, simulated.
    let p = br
        .points
        .iter()
        .rev()
        .find(|p| p.orbit.stability == OrbitStability::Stable)
        .unwrap();
    let tl = l.with_gain(p.gain).time_loop().unwrap();
    let run = simulate(
        &tl,
        &p.orbit.state,
        40.0 * p.orbit.period,
        &TimeSimSettings::default(),
    )
    .unwrap();
    let y0 = &p.orbit.state;
    let big = y0.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let dist = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs() / big)
            .fold(0.0, f64::max)
    };
    let cr = &run.crossings;
    assert!(cr.len() >= 78);
    let mut worst: f64 = 0.0;
    for i in 0..cr.len() - 2 {
        worst = worst.max(dist(&cr[i].state, &cr[i + 2].state));
        assert!(
            dist(&cr[i].state, &cr[i + 1].state) > 1e-5,
            "crossings {i}, {} coincide",
            i + 1
        );
    }
    eprintln!(
        "period-two orbit at a1 {}: recurrence every second crossing to {worst:.1e}",
        p.gain
    );
    assert!(worst < 1e-7);
}
