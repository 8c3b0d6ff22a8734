//! The general loop in the frequency domain: the paper's loop as one constructor, and loops with
//! closed-form limit cycles (relay and saturation), issue 10.

#[path = "common/closed_loop.rs"]
mod closed_loop;
use closed_loop::closed_loop_matrix;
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
        let nl = dfstab::describing::EngineDf::new(0.4, 2.0, bl).unwrap();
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

#[test]
fn the_papers_stable_gains_are_linear_stable_set_exactly() {
    let v = Vehicle::max_q();
    let plant = v.plant().unwrap();
    for (xi, wn, a0) in [
        (0.7, 2.0, 10.0),
        (0.4, 3.0, 20.0),
        (0.7, 5.0, 40.0),
        (0.4, 2.0, 20.0),
    ] {
        let l = Loop::lester(&v, a0, 1.0, xi, wn, 90.0).unwrap();
        let g = l.stable_gains().unwrap();
        let set = dfstab::linear::stable_set(
            &plant,
            &dfstab::linear::LoopParams::new(xi, wn, a0).unwrap(),
        );
        assert_eq!(g.stable, set.stable_a1, "xi {xi} wn {wn} a0 {a0}");
        assert_eq!(g.crossings, set.crossings);
        assert_eq!(g.gain, "a1");
    }
}

/// The exact orbit of the paper's loop through the general time domain (physical states of the
/// vehicle builder) equals the paper-loop orbit of `dfstab orbit` (README: 1.067400, 2.158456).
#[test]
fn the_papers_orbit_through_the_general_loop() {
    use dfstab::time::orbit::OrbitSettings;
    use dfstab::time::{orbit::orbit_from_run, sim::simulate, sim::TimeSimSettings};
    let l = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 45.0).unwrap();
    let tl = l.time_loop().unwrap();
    let mut x0 = vec![0.0; tl.state_len()];
    x0[tl.order()] = 0.05; // the engine angle, rad
    let run = simulate(&tl, &x0, 300.0, &TimeSimSettings::default()).unwrap();
    let o = orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap();
    let sigma = o.amplitude / 45f64.to_radians();
    assert!((sigma - 1.067400).abs() < 1e-6, "sigma {sigma}");
    assert!((o.w - 2.158456).abs() < 1e-6, "w {}", o.w);
    assert!(
        (o.spectral_radius - 0.77268).abs() < 1e-4,
        "rho {}",
        o.spectral_radius
    );
}

/// Bending modes: every crossing gain of the loop (its linearisation through the engine) puts an
/// eigenvalue of the independently built closed-loop state matrix on the imaginary axis.
#[test]
fn vehicle_loop_crossings_are_closed_loop_eigenvalues() {
    use dfstab::lti::eigenvalues;
    let plant = dfstab::plant::example_12th_order();
    for (a0, xi, wn) in [(20.0, 0.4, 3.0), (10.0, 0.7, 5.0), (30.0, 0.4, 8.0)] {
        let spec = dfstab::loopfile::LoopSpec::Vehicle {
            plant: plant.clone(),
            a0,
            a1: 1.0,
            xi,
            wn,
            beta_limit_deg: 90.0,
        };
        let l = spec.build().unwrap();
        let g = l.stable_gains().unwrap();
        assert!(!g.crossings.is_empty());
        for c in g.crossings.iter().filter(|c| c.w.is_finite()) {
            let m = closed_loop_matrix(&plant.state_space(a0, c.a1).unwrap(), xi, wn);
            let ev = eigenvalues(&m).unwrap();
            let best = ev
                .iter()
                .map(|z| (z.re.abs() + (z.im.abs() - c.w).abs()) / c.w.max(1.0))
                .fold(f64::INFINITY, f64::min);
            assert!(best < 1e-9, "a0 {a0} a1 {} w {}: {best:e}", c.a1, c.w);
        }
    }
}

/// The 12th-order vehicle loop (rigid body, 3 bending modes, 2 filters): its exact orbit and its
/// harmonic balance agree where the filter hypothesis holds, as for the rigid loop (README: -0.36 %,
/// +0.09 % at 45 degrees).
#[test]
fn twelfth_order_orbit_and_harmonic_balance_agree() {
    use dfstab::time::orbit::OrbitSettings;
    use dfstab::time::{orbit::orbit_from_run, sim::simulate, sim::TimeSimSettings};
    let spec = dfstab::loopfile::LoopSpec::Vehicle {
        plant: dfstab::plant::example_12th_order(),
        a0: 20.0,
        a1: 35.0,
        xi: 0.4,
        wn: 2.0,
        beta_limit_deg: 45.0,
    };
    let l = spec.build().unwrap();
    let case = l.case(l.search_box(), false).unwrap();
    let hb = case
        .limit_cycles
        .cycles
        .iter()
        .find(|c| c.stability == Stability::Stable)
        .expect("a stable cycle");
    assert!(hb.harmonic_ratio.unwrap() < 0.2, "{hb:?}");
    let tl = l.time_loop().unwrap();
    assert_eq!(tl.order(), 12);
    let mut x0 = vec![0.0; tl.state_len()];
    x0[tl.order()] = 0.05;
    let run = simulate(&tl, &x0, 300.0, &TimeSimSettings::default()).unwrap();
    let o = orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap();
    let sigma = o.amplitude / 45f64.to_radians();
    eprintln!(
        "HB sigma {} w {}; orbit sigma {sigma} w {} rho {}",
        hb.sigma, hb.w, o.w, o.spectral_radius
    );
    assert!(
        (sigma / hb.sigma - 1.0).abs() < 0.02,
        "sigma {sigma} vs {}",
        hb.sigma
    );
    assert!((o.w / hb.w - 1.0).abs() < 0.01, "w {} vs {}", o.w, hb.w);
}

/// A rate limiter in a loop: harmonic balance on its closed-form describing function, checked by
/// the exact orbit of the time-domain loop (rate limit before K/(s+1)^3: linearised it is stable
/// for K < 8; at K = 16 the rate limit bounds the growing motion in a triangle-wave cycle).
#[test]
fn rate_limited_loop_balance_and_exact_orbit() {
    use dfstab::time::orbit::OrbitSettings;
    use dfstab::time::{orbit::orbit_from_run, sim::simulate, sim::TimeSimSettings};
    let tf = Tf::new(Poly::constant(1.0), Poly::new(vec![1.0, 3.0, 3.0, 1.0])).unwrap();
    let l = Loop::siso(&tf, Element::RateLimit { rate: 0.5 }, "k", 16.0).unwrap();
    let g = l.stable_gains().unwrap();
    assert!((g.stable[0].hi.unwrap() - 8.0).abs() < 1e-9, "{g:?}");
    let case = l.case(l.search_box(), false).unwrap();
    let hb = case
        .limit_cycles
        .cycles
        .iter()
        .find(|c| c.stability == Stability::Stable)
        .expect("a stable cycle");
    let tl = l.time_loop().unwrap();
    let mut x0 = vec![0.0; tl.state_len()];
    x0[0] = 0.1;
    let run = simulate(&tl, &x0, 400.0, &TimeSimSettings::default()).unwrap();
    let o = orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap();
    assert!(
        (o.amplitude / hb.sigma - 1.0).abs() < 0.05,
        "A {} vs {}",
        o.amplitude,
        hb.sigma
    );
    assert!((o.w / hb.w - 1.0).abs() < 0.05, "w {} vs {}", o.w, hb.w);
    assert!(o.spectral_radius < 1.0);
}

/// The linearised-cycle start of a prediction: `e = -C x` is zero there (the sine starts), and the
/// rate `e' = -C (A x + B u)` is the sine's `A w` up to the describing function's approximation of
/// `u` by its fundamental (exact here for the linear part's response to the fundamental).
#[test]
fn cycle_start_is_on_the_assumed_sine() {
    let tf = Tf::new(Poly::constant(1.0), Poly::new(vec![0.0, 2.0, 3.0, 1.0])).unwrap();
    let sat = Element::Static {
        element: StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 1.0,
        },
    };
    let l = Loop::siso(&tf, sat, "k", 12.0).unwrap();
    let c = l.case(l.search_box(), false).unwrap().limit_cycles.cycles[0].clone();
    let x0 = l.cycle_start(c.sigma, c.w).unwrap();
    let tl = l.time_loop().unwrap();
    assert!(
        tl.error_signal(&x0).abs() < 1e-12 * c.sigma,
        "e(0) = {}",
        tl.error_signal(&x0)
    );
    // e' = -C A x0 - C B u0; C B = 0 (relative degree 3) so e' = -C A x0.
    let ss = &tl.linear;
    let ax = &ss.a * nalgebra::DVector::from_column_slice(&x0);
    let e_dot: f64 = -ss.c.dot(&ax);
    assert!(
        (e_dot / (c.sigma * c.w) - 1.0).abs() < 1e-9,
        "e' = {e_dot} vs {}",
        c.sigma * c.w
    );
    assert!(l.cycle_start(-1.0, 1.0).is_err());
}

/// The engine with the identity coupling (`u = beta`) in a loop file (`coupling = "identity"`):
/// harmonic balance on its describing function (the fundamental of `beta`) and the exact orbit of
/// the time-domain loop agree where the filter hypothesis holds, as for the sine coupling (the
/// paper's vehicle at `a0 = 20`, `a1 = 35`, `xi = 0.4`, `wn = 2`, 45-degree stops); a bad
/// `coupling` value is refused naming the key.
#[test]
fn identity_coupling_loop_balance_and_exact_orbit_agree() {
    use dfstab::nonlinearity::Coupling;
    use dfstab::time::orbit::OrbitSettings;
    use dfstab::time::{orbit::orbit_from_run, sim::simulate, sim::TimeSimSettings};
    let plant = Vehicle::max_q().plant().unwrap();
    let l = plant.mul(&Tf::new(Poly::new(vec![20.0, 35.0]), Poly::constant(1.0)).unwrap());
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let rev = |p: &Poly| p.coeffs().iter().rev().copied().collect::<Vec<f64>>();
    let text = format!(
        "[linear]\nnum = [{}]\nden = [{}]\n[nonlinearity]\nkind = \"engine\"\nxi = 0.4\nwn = 2.0\n\
         beta_limit_deg = 45.0\ncoupling = \"identity\"\n",
        fmt(&rev(&l.num)),
        fmt(&rev(&l.den))
    );
    let spec = dfstab::loopfile::parse(&text).unwrap();
    let lp = spec.build().unwrap();
    assert!(matches!(
        lp.element.single(),
        Some(Element::Engine {
            coupling: Coupling::Identity,
            ..
        })
    ));
    let case = lp.case(lp.search_box(), false).unwrap();
    let hb = case
        .limit_cycles
        .cycles
        .iter()
        .find(|c| c.stability == Stability::Stable)
        .expect("a stable cycle");
    let tl = lp.time_loop().unwrap();
    let mut x0 = vec![0.0; tl.state_len()];
    x0[0] = 1e-3;
    let run = simulate(&tl, &x0, 300.0, &TimeSimSettings::default()).unwrap();
    let o = orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap();
    let sigma = o.amplitude / 45f64.to_radians();
    eprintln!(
        "identity coupling: HB sigma {} w {}; orbit sigma {sigma} w {} rho {}",
        hb.sigma, hb.w, o.w, o.spectral_radius
    );
    assert!(
        (sigma / hb.sigma - 1.0).abs() < 0.02,
        "sigma {sigma} vs {}",
        hb.sigma
    );
    assert!((o.w / hb.w - 1.0).abs() < 0.01, "w {} vs {}", o.w, hb.w);
    assert!(o.spectral_radius < 1.0);
    let bad = text.replace("\"identity\"", "\"cosine\"");
    let err = dfstab::loopfile::parse(&bad).unwrap_err().to_string();
    assert!(err.contains("coupling"), "{err}");
}
