//! Exact linear stability boundaries against independent checks: the imaginary-axis root at each
//! boundary, stability just inside and outside, and a dense root scan (the slow oracle).

use dfstab::linear::{char_poly, stable_set, LoopParams};
use dfstab::vehicle::Vehicle;

/// The slow oracle: stability decided from the computed roots of the characteristic polynomial.
fn stable_by_roots(plant: &dfstab::tf::Tf, p: &LoopParams, a1: f64) -> bool {
    char_poly(plant, p, a1).roots().iter().all(|r| r.re < 0.0)
}

fn cases() -> Vec<LoopParams> {
    let mut v = Vec::new();
    for xi in [0.2, 0.4, 0.7, 1.2] {
        for wn in [1.0, 2.0, 3.0, 4.0, 5.0, 8.0] {
            for a0 in [2.0, 10.0, 20.0, 30.0, 40.0, 50.0, 80.0] {
                v.push(LoopParams::new(xi, wn, a0).unwrap());
            }
        }
    }
    v
}

#[test]
fn boundaries_put_a_root_on_the_imaginary_axis() {
    let plant = Vehicle::max_q().plant().unwrap();
    let mut checked = 0;
    for p in cases() {
        let s = stable_set(&plant, &p);
        for iv in &s.stable_a1 {
            for edge in [Some(iv.lo), iv.hi]
                .into_iter()
                .flatten()
                .filter(|&x| x > 0.0)
            {
                let roots = char_poly(&plant, &p, edge).roots();
                let best = roots
                    .iter()
                    .map(|r| r.re.abs() / r.norm().max(1e-300))
                    .fold(f64::INFINITY, f64::min);
                assert!(best < 1e-9, "{p:?} a1 = {edge}: min |Re|/|s| = {best}");
                checked += 1;
            }
        }
    }
    assert!(checked > 50, "only {checked} boundaries checked");
}

#[test]
fn just_inside_is_stable_and_just_outside_is_not() {
    let plant = Vehicle::max_q().plant().unwrap();
    for p in cases() {
        let s = stable_set(&plant, &p);
        for iv in &s.stable_a1 {
            if iv.lo > 0.0 {
                assert!(stable_by_roots(&plant, &p, iv.lo * 1.001), "{p:?} {iv:?}");
                assert!(!stable_by_roots(&plant, &p, iv.lo * 0.999), "{p:?} {iv:?}");
            }
            if let Some(h) = iv.hi {
                assert!(stable_by_roots(&plant, &p, h * 0.999), "{p:?} {iv:?}");
                assert!(!stable_by_roots(&plant, &p, h * 1.001), "{p:?} {iv:?}");
            }
        }
    }
}

#[test]
fn agrees_with_a_dense_root_scan() {
    let plant = Vehicle::max_q().plant().unwrap();
    let mut stable_points = 0;
    for p in cases() {
        let s = stable_set(&plant, &p);
        // Dense scan of a1 in (0, 200]: log-spaced from 1e-3 plus linear.
        let mut grid: Vec<f64> = (0..400)
            .map(|i| 1e-3 * 10f64.powf(i as f64 / 80.0))
            .collect();
        grid.extend((1..=400).map(|i| i as f64 * 0.5));
        for a1 in grid {
            let near_edge = s.crossings.iter().any(|c| (c.a1 - a1).abs() < 1e-6 * a1);
            if near_edge {
                continue;
            }
            let exact = s.stable_a1.iter().any(|iv| iv.contains(a1));
            let scan = stable_by_roots(&plant, &p, a1);
            assert_eq!(exact, scan, "{p:?} a1 = {a1}");
            stable_points += exact as usize;
        }
    }
    assert!(
        stable_points > 1000,
        "scan found only {stable_points} stable points"
    );
}
