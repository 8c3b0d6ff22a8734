//! The paper's figure-8 statements (read off a graph, so about 15 %) and the Appendix B plant.

#![allow(clippy::float_cmp)] // exact zero coefficients and JSON values are intended

use dfstab::linear::{max_stable_a0, stable_set, LoopParams};
use dfstab::vehicle::Vehicle;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn plant_of_appendix_b_before_and_after_cancellation() {
    let v = Vehicle::max_q();
    let (a, c) = v.laplace_determinants();
    // A(s) = 0.0729 s^2 + 1.06974e-3 s
    assert!(rel(a.coeff(2), 0.0729) < 1e-12);
    assert!(rel(a.coeff(1), 1.06974e-3) < 5e-6); // quoted to 6 digits
    assert_eq!(a.coeff(0), 0.0);
    // C(s) = s^4 + 0.035505 s^3 - 0.19902981 s^2 + 8.33167e-3 s
    assert!(rel(c.coeff(4), 1.0) < 1e-15);
    assert!(rel(c.coeff(3), 0.035505) < 1e-12);
    assert!(rel(c.coeff(2), -0.19902981) < 1e-8);
    assert!(rel(c.coeff(1), 8.33167e-3) < 1e-6);
    assert_eq!(c.coeff(0), 0.0);
    let plant = v.plant().unwrap();
    assert_eq!(plant.num.degree(), Some(1), "first-order numerator");
    assert_eq!(plant.den.degree(), Some(3), "cubic denominator");
    assert!(rel(plant.num.coeff(1), 0.0729) < 1e-12);
    assert!(rel(plant.num.coeff(0), 1.06974e-3) < 5e-6);
    assert!(rel(plant.den.coeff(0), 8.33167e-3) < 1e-6);
    // Open loop: the aerodynamic instability (pole near +0.405) and a slow drift-attitude mode
    // (near +0.0426) in the right half plane, one stable pole near -0.483; all real. Their
    // product is -C(0)/s = -8.33167e-3.
    let poles = plant.poles();
    assert_eq!(poles.iter().filter(|p| p.re > 0.0).count(), 2);
    assert!(poles.iter().all(|p| p.im == 0.0));
    let prod: f64 = poles.iter().map(|p| p.re).product();
    assert!(rel(prod, -plant.den.coeff(0)) < 1e-12);
}

#[test]
fn figure_8a_xi07_a0_10_wn2() {
    // Paper: "stable for 0.35 <= mu <= 1.2"; this model gives an upper bound of mu = 1.197.
    let plant = Vehicle::max_q().plant().unwrap();
    let s = stable_set(&plant, &LoopParams::new(0.7, 2.0, 10.0).unwrap());
    assert_eq!(s.stable_mu.len(), 1);
    let iv = s.stable_mu[0];
    assert!(rel(iv.lo, 0.35) < 0.15, "mu lo = {}", iv.lo);
    let hi = iv.hi.unwrap();
    assert!(rel(hi, 1.2) < 0.15, "mu hi = {hi}");
    assert!((hi - 1.197).abs() < 5e-4, "mu hi = {hi}");
}

#[test]
fn figure_8a_xi07_a0_10_wn4() {
    // Paper: "about 0.13 <= mu <= 2.7".
    let plant = Vehicle::max_q().plant().unwrap();
    let s = stable_set(&plant, &LoopParams::new(0.7, 4.0, 10.0).unwrap());
    assert_eq!(s.stable_mu.len(), 1);
    let iv = s.stable_mu[0];
    assert!(rel(iv.lo, 0.13) < 0.15, "mu lo = {}", iv.lo);
    assert!(rel(iv.hi.unwrap(), 2.7) < 0.15, "mu hi = {:?}", iv.hi);
}

#[test]
fn figure_8a_xi07_wn3_max_a0_about_34() {
    let plant = Vehicle::max_q().plant().unwrap();
    let a0 = max_stable_a0(&plant, 0.7, 3.0).unwrap().unwrap();
    assert!(rel(a0, 34.0) < 0.15, "max a0 = {a0}");
    // Just below: stable gains exist; just above: none.
    let below = stable_set(
        &plant,
        &LoopParams::new(0.7, 3.0, a0 * (1.0 - 1e-6)).unwrap(),
    );
    let above = stable_set(
        &plant,
        &LoopParams::new(0.7, 3.0, a0 * (1.0 + 1e-6)).unwrap(),
    );
    assert!(!below.stable_a1.is_empty());
    assert!(above.stable_a1.is_empty());
}

#[test]
fn max_a0_grows_with_engine_frequency() {
    // Paper: "attitude gains greater than a0 = 34 require engine frequencies greater than wn = 3".
    let plant = Vehicle::max_q().plant().unwrap();
    for xi in [0.4, 0.7] {
        let m: Vec<f64> = [2.0, 3.0, 4.0, 5.0]
            .iter()
            .map(|&wn| max_stable_a0(&plant, xi, wn).unwrap().unwrap())
            .collect();
        assert!(m.windows(2).all(|w| w[1] > w[0]), "xi {xi}: {m:?}");
    }
}
