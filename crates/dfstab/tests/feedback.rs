//! The general loop in the frequency domain: the paper's loop as one constructor, and loops with
//! closed-form limit cycles (relay and saturation), issue 10.

use dfstab::balance::{self, DfTable, Stability};
use dfstab::feedback::Loop;
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::vehicle::Vehicle;
use std::f64::consts::PI;

fn relay_loop(k: f64, a: f64, n: usize, level: f64) -> Loop {
    // L = k / (s + a)^n
    let mut den = Poly::constant(1.0);
    for _ in 0..n {
        den = &den * &Poly::new(vec![a, 1.0]);
    }
    let tf = Tf::new(Poly::constant(1.0), den).unwrap();
    Loop::siso(
        &tf,
        Element::Static {
            element: StaticNonlinearity::Relay { level },
        },
        "k",
        k,
    )
    .unwrap()
}

#[test]
fn the_papers_loop_is_one_constructor_of_the_general_loop() {
    // Loop::lester and the paper's own path give the same limit cycles, bit for bit.
    let v = Vehicle::max_q();
    let plant = v.plant().unwrap();
    for (a1, bl) in [(35.0, 90.0), (12.0, 90.0), (35.0, 45.0)] {
        let l = Loop::lester(&v, 20.0, a1, 0.4, 2.0, bl).unwrap();
        let case = l.case(l.search_box(), false).unwrap();
        let nl = balance::EngineDf::new(0.4, 2.0, bl).unwrap();
        let table = DfTable::new(&nl, balance::SearchBox::default()).unwrap();
        let old = balance::case(&table, &plant, 0.4, 2.0, 20.0, a1).unwrap();
        assert_eq!(
            case.limit_cycles, old.limit_cycles,
            "a1 = {a1}, beta_l = {bl}"
        );
        assert_eq!(case.verdict, old.verdict);
        assert_eq!(case.linearly_stable, Some(old.linearly_stable));
    }
}

#[test]
fn relay_with_k_over_s_plus_a_cubed_matches_the_closed_form_intersection() {
    // Phase crossover of 1/(s+a)^n: n atan(w/a) = pi, w = a tan(pi/n); the relay's N = 4M/(pi A)
    // is real, so A = 4 M |L(jw)| / pi (Gelb & Vander Velde 1968, ch. 2).
    for &(k, a, n, m) in &[
        (2.0, 1.0, 3usize, 1.0),
        (5.0, 0.5, 3, 0.3),
        (1.0, 2.0, 4, 2.0),
    ] {
        let l = relay_loop(k, a, n, m);
        let case = l.case(l.search_box(), false).unwrap();
        let w = a * (PI / n as f64).tan();
        let amp = 4.0 * m / PI * k / (a * a + w * w).powf(n as f64 / 2.0);
        assert_eq!(case.limit_cycles.cycles.len(), 1, "{:?}", case.limit_cycles);
        let c = &case.limit_cycles.cycles[0];
        assert!((c.w - w).abs() <= 1e-9 * w, "w {} vs {w}", c.w);
        assert!(
            (c.sigma - amp).abs() <= 1e-9 * amp,
            "A {} vs {amp}",
            c.sigma
        );
        assert_eq!(c.stability, Stability::Stable);
        assert_eq!(case.linearly_stable, None, "a relay has no linearisation");
    }
}

fn saturation_n(slope: f64, delta: f64, a: f64) -> f64 {
    let d = delta / a;
    2.0 * slope / PI * (d.asin() + d * (1.0 - d * d).sqrt())
}

#[test]
fn saturation_with_a_type_one_third_order_plant_matches_the_closed_form_intersection() {
    // L = K/(s (s+1)(s+2)): the phase crossover is w = sqrt 2 with |L| = K/6; the cycle has
    // N_sat(A) = 6/K, solved here by bisection on the closed form (N falls monotonically in A).
    for &(kgain, slope, delta) in &[(12.0, 1.0, 1.0), (30.0, 1.0, 0.2), (20.0, 0.5, 2.0)] {
        let tf = Tf::new(Poly::constant(1.0), Poly::new(vec![0.0, 2.0, 3.0, 1.0])).unwrap();
        let l = Loop::siso(
            &tf,
            Element::Static {
                element: StaticNonlinearity::Saturation {
                    slope,
                    breakpoint: delta,
                },
            },
            "k",
            kgain,
        )
        .unwrap();
        let case = l.case(l.search_box(), false).unwrap();
        let target = 6.0 / kgain;
        let (mut lo, mut hi) = (delta, 1e6 * delta);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if saturation_n(slope, delta, mid) > target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let amp = 0.5 * (lo + hi);
        assert_eq!(case.limit_cycles.cycles.len(), 1, "{:?}", case.limit_cycles);
        let c = &case.limit_cycles.cycles[0];
        assert!((c.w - 2f64.sqrt()).abs() <= 1e-9 * 2f64.sqrt(), "w {}", c.w);
        assert!(
            (c.sigma - amp).abs() <= 1e-9 * amp,
            "A {} vs {amp}",
            c.sigma
        );
        assert_eq!(c.stability, Stability::Stable);
        // Linearised with the slope, the loop is unstable (K slope > 6): the verdict is a stable
        // limit cycle around an unstable equilibrium.
        assert_eq!(case.linearly_stable, Some(false));
    }
}

#[test]
fn improper_loops_and_bad_elements_are_refused() {
    let tf = Tf::new(Poly::new(vec![1.0, 1.0, 1.0]), Poly::new(vec![1.0, 1.0])).unwrap();
    let e = Element::Static {
        element: StaticNonlinearity::Relay { level: 1.0 },
    };
    let err = Loop::siso(&tf, e, "k", 1.0).unwrap_err().to_string();
    assert!(err.contains("improper"), "{err}");
    let ok = Tf::new(Poly::constant(1.0), Poly::new(vec![1.0, 1.0])).unwrap();
    let bad = Element::Static {
        element: StaticNonlinearity::Relay { level: -1.0 },
    };
    let err = Loop::siso(&ok, bad, "k", 1.0).unwrap_err().to_string();
    assert!(err.contains("level"), "{err}");
    let err = Loop::siso(&ok, e, "k", f64::NAN).unwrap_err().to_string();
    assert!(err.contains("`k`"), "{err}");
}
