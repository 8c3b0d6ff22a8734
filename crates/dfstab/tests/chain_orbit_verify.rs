//! `verify` and continuation of the exact orbits for chains and rings (issue 24 item 3).
//!
//! - A rate limit 0.5 then a saturation 1 before `2/(s(s+1))`: `verify_loop` checks both
//!   harmonic-balance cycles as for one element: the stable one (A = 5.3365, w = 0.3980) by a run
//!   from its start (every stage's state from its steady state under the cycle's sine) and the
//!   exact orbit of that run (A = 4.707521, the one tests/chain_orbit.rs holds to the long run);
//!   the unstable one (A = 1.6099) by bisecting the basin threshold, with the saddle orbit there,
//!   unstable, smaller than the stable one.
//! - The ring of two saturations: the exact orbit continued in the gain from 10 to 12 ends on the
//!   orbit Newton finds at 12 from a run (to 1e-8), and every point's multipliers stay inside the
//!   unit circle as the runs show (stable).

#[path = "ring_common/mod.rs"]
#[allow(dead_code)]
mod ring_common;

use dfstab::feedback::Loop;
use dfstab::nonlinearity::{Chain, Element, Stage};
use dfstab::poly::Poly;
use dfstab::tf::Tf;
use dfstab::time::continuation::{continue_orbit, ContinuationSettings};
use dfstab::time::orbit::{orbit_from_run, OrbitSettings, OrbitStability};
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::verify::{verify_loop, Agreement, LoopVerifySettings};
use ring_common::{ring, sat};

fn rate_sat() -> Loop {
    let c = Chain::new(vec![
        Stage::Element(Element::RateLimit { rate: 0.5 }),
        Stage::Element(sat(1.0)),
    ])
    .unwrap();
    let tf = Tf::new(Poly::new(vec![1.0]), Poly::new(vec![0.0, 1.0, 1.0])).unwrap();
    Loop::siso(&tf, c, "k", 2.0).unwrap()
}

#[test]
fn verify_checks_a_chains_cycles_with_their_exact_orbits() {
    let l = rate_sat();
    let s = LoopVerifySettings {
        t_end: 400.0,
        threshold_t_end: 400.0,
        ..LoopVerifySettings::default()
    };
    let rows = verify_loop(&l, &[2.0], &s).unwrap();
    assert_eq!(rows.len(), 2, "{rows:?}");
    for r in &rows {
        eprintln!(
            "predicted A {:.4} w {:.4} stable {}: {:?}, threshold {:?}, orbit A {:?} w {:?} rho {:?}",
            r.predicted_amplitude,
            r.predicted_w,
            r.predicted_stable,
            r.verdict,
            r.threshold_amplitude,
            r.orbit.as_ref().map(|o| o.amplitude),
            r.orbit.as_ref().map(|o| o.w),
            r.orbit.as_ref().map(|o| o.spectral_radius),
        );
    }
    let (small, large) = (&rows[0], &rows[1]);
    assert!(!small.predicted_stable && large.predicted_stable);
    // The stable prediction: the run settles 13 % below it (the describing function's error on
    // this weakly filtering plant), its exact orbit is the long run's.
    let o = large.orbit.as_ref().expect("an exact orbit");
    assert_eq!(o.stability, OrbitStability::Stable);
    assert!((o.amplitude - 4.707521).abs() < 1e-5, "{o:?}");
    assert_eq!(large.stability_agrees, Some(true));
    let sim = large.simulated.as_ref().unwrap();
    assert!((sim.amplitude.unwrap() - o.amplitude).abs() < 1e-4 * o.amplitude);
    // The unstable prediction: a threshold between rest and the stable cycle, and the saddle.
    assert_eq!(small.verdict, Agreement::ThresholdFound, "{small:?}");
    let t = small.threshold_amplitude.unwrap();
    assert!(t > 0.5 * small.predicted_amplitude && t < 2.0 * small.predicted_amplitude);
    let saddle = small.orbit.as_ref().expect("the saddle orbit");
    assert_eq!(saddle.stability, OrbitStability::Unstable);
    assert!(saddle.amplitude < o.amplitude);
    assert_eq!(small.stability_agrees, Some(true));
}

#[test]
fn a_rings_exact_orbit_continues_in_the_gain() {
    let l = Loop::from_ring(&ring(sat(1.0), sat(0.5)), "k", 10.0).unwrap();
    let orbit_at = |k: f64| {
        let lk = l.with_gain(k);
        let tl = lk.simulation_loop().unwrap();
        let mut x = vec![0.0; tl.state_len()];
        let j = (0..tl.order()).find(|&j| tl.linear.c[j] != 0.0).unwrap();
        x[j] = 1.0 / tl.linear.c[j];
        let r = simulate(&tl, &x, 300.0, &TimeSimSettings::default()).unwrap();
        orbit_from_run(&tl, &r, &OrbitSettings::default()).unwrap()
    };
    let start = orbit_at(10.0);
    let s = ContinuationSettings {
        gain_min: 5.0,
        gain_max: 12.0,
        ..ContinuationSettings::default()
    };
    let c = continue_orbit(&l, &start, 1.0, &s).unwrap();
    let b = &c.branches[0];
    let last = b.points.last().unwrap();
    eprintln!(
        "ring continued to k = {}: A {} w {} ({} points, end {:?})",
        last.gain,
        last.orbit.amplitude,
        last.orbit.w,
        b.points.len(),
        b.end
    );
    assert!((last.gain - 12.0).abs() < 1e-9);
    let direct = orbit_at(12.0);
    assert!((last.orbit.amplitude - direct.amplitude).abs() < 1e-8 * direct.amplitude);
    assert!((last.orbit.w - direct.w).abs() < 1e-8 * direct.w);
    assert!(b
        .points
        .iter()
        .all(|p| p.orbit.stability == OrbitStability::Stable));
    assert!(c.bifurcations.is_empty(), "{:?}", c.bifurcations);
}
