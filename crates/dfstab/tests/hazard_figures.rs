//! The figures quoted on the numerical-hazards page (`src/hazards.md`): each test prints them
//! (`cargo test -p dfstab --release --test hazard_figures -- --nocapture`) and asserts the page's
//! claim with a margin of about ten times the quoted figure, so a change that moves a figure far
//! fails here.

use dfstab::actuator::{band_edges, EngineParams};
use dfstab::balance::SearchBox;
use dfstab::describing::{all_branches, by_integration, describing_function};
use dfstab::feedback::Loop;
use dfstab::linear::{char_poly, stable_set, LoopParams};
use dfstab::nonlinearity::Element;
use dfstab::ode::Tolerances;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::vehicle::Vehicle;
use num_complex::Complex64;

#[test]
fn companion_roots_conditioning() {
    // Roots 1..n rebuilt from the expanded polynomial (Wilkinson's example).
    let mut errs = Vec::new();
    for n in [5usize, 10, 15, 20] {
        let exact: Vec<Complex64> = (1..=n).map(|k| Complex64::new(k as f64, 0.0)).collect();
        let p = Poly::from_roots(&exact);
        let mut r = p.roots();
        r.sort_by(|a, b| a.re.total_cmp(&b.re));
        let err = r
            .iter()
            .zip(&exact)
            .map(|(a, b)| (a - b).norm() / b.norm())
            .fold(0.0, f64::max);
        println!("wilkinson n = {n}: max relative root error {err:.1e}");
        // The page: 2.2e-14, 2.9e-11, 2.0e-8, 7.5e-4; the error grows with n.
        let bound = match n {
            5 => 1e-12,
            10 => 1e-9,
            15 => 1e-6,
            _ => 1e-2,
        };
        assert!(err < bound, "n = {n}: {err:e}");
        errs.push(err);
    }
    assert!(errs.windows(2).all(|w| w[0] < w[1]), "{errs:?}");
}

#[test]
fn crossing_accuracy_paper_vehicle() {
    let plant = Vehicle::max_q().plant().unwrap();
    for (xi, wn, a0) in [(0.4, 2.0, 20.0), (0.4, 3.0, 20.0), (0.4, 10.0, 5.0)] {
        let p = LoopParams::new(xi, wn, a0).unwrap();
        let s = stable_set(&plant, &p);
        for c in &s.crossings {
            let cp = char_poly(&plant, &p, c.a1);
            let max_re = cp.roots().iter().map(|z| z.re).fold(f64::MIN, f64::max);
            let jw = Complex64::new(0.0, c.w);
            let scale: f64 = cp
                .coeffs()
                .iter()
                .enumerate()
                .map(|(k, a)| a.abs() * c.w.powi(k as i32))
                .sum();
            println!(
                "xi {xi} wn {wn} a0 {a0}: deg P = {}, crossing a1 = {:.6}, w = {:.6}: |P(jw)|/sum|p_k|w^k = {:.1e}, max Re(root) = {:.1e}",
                cp.degree().unwrap(),
                c.a1,
                c.w,
                cp.eval_c(jw).norm() / scale,
                max_re
            );
            // The page: residuals 2.6e-17 to 5.1e-17, largest real parts up to 5.5e-16.
            if c.w.is_finite() && c.w > 0.0 {
                assert!(cp.eval_c(jw).norm() / scale < 1e-14, "a1 {}", c.a1);
                assert!(max_re.abs() < 1e-12, "a1 {}: max Re {max_re:e}", c.a1);
            }
        }
        println!("  stable a1: {:?}", s.stable_a1);
    }
}

#[test]
fn harmonic_ratio_worked_example() {
    let v = Vehicle::max_q();
    let mut seen = Vec::new();
    for bl in [90.0, 45.0] {
        for a1 in [35.0, 12.0] {
            let lp = Loop::lester(&v, 20.0, a1, 0.4, 2.0, bl).unwrap();
            let case = lp.case(SearchBox::default(), true).unwrap();
            for c in &case.limit_cycles.cycles {
                println!(
                    "beta_l {bl} a1 {a1}: sigma {:.4} w {:.4} {:?} branch {} harmonic_ratio {:?} residual {:.1e}",
                    c.sigma, c.w, c.stability, c.branch, c.harmonic_ratio, c.residual
                );
                // The page: 0.016 to 0.063; residuals 1.0e-15 to 4.5e-12.
                let h = c.harmonic_ratio.expect("harmonics of the engine");
                assert!(h < 0.2 && c.residual < 1e-10, "{c:?}");
                seen.push((c.w, h));
            }
        }
    }
    // The ratio is largest for the low-frequency dwell cycle (0.063 at w 0.64).
    let lowest_w = seen.iter().min_by(|a, b| a.0.total_cmp(&b.0)).unwrap();
    assert!(seen.iter().all(|s| s.1 <= lowest_w.1), "{seen:?}");
}

#[test]
fn harmonic_ratio_static_elements() {
    // L = 1/(s+1)^3 with a relay and with a saturation, and L = 10/(s (s+1)(s+2)) with a relay.
    let cubic = Tf::new(Poly::new(vec![1.0]), Poly::new(vec![1.0, 3.0, 3.0, 1.0])).unwrap();
    let type1 = Tf::new(Poly::new(vec![10.0]), Poly::new(vec![0.0, 2.0, 3.0, 1.0])).unwrap();
    let relay = Element::Static {
        element: StaticNonlinearity::Relay { level: 1.0 },
    };
    let sat = Element::Static {
        element: StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 1.0,
        },
    };
    for (name, tf, el, k) in [
        ("1/(s+1)^3 relay", &cubic, relay, 1.0),
        ("1/(s+1)^3 saturation k=20", &cubic, sat, 20.0),
        ("10/(s(s+1)(s+2)) relay", &type1, relay, 1.0),
        ("10/(s(s+1)(s+2)) saturation", &type1, sat, 1.0),
    ] {
        let lp = Loop::siso(tf, el, "k", k).unwrap();
        let case = lp.case(lp.search_box(), false).unwrap();
        for c in &case.limit_cycles.cycles {
            println!(
                "{name}: amplitude {:.4} w {:.4} {:?} harmonic_ratio {:?}",
                c.sigma, c.w, c.stability, c.harmonic_ratio
            );
            // The page: 0.016 to 0.023.
            assert!(c.harmonic_ratio.is_some_and(|h| h < 0.1), "{name}: {c:?}");
        }
        assert!(!case.limit_cycles.cycles.is_empty(), "{name}");
    }
}

#[test]
fn coexistence_and_grazing() {
    for (xi, om) in [(0.4, 1.2), (0.2, 1.0), (0.2, 1.5), (0.1, 1.5)] {
        let b = band_edges(xi, om).unwrap();
        println!(
            "xi {xi} Omega {om}: 1/A = {:.5}, jump band {:?}, symmetry breaking {:?}, no period-one attractor {:?}",
            b.sigma_grazing, b.coexistence, b.symmetry_breaking, b.no_period_one_attractor
        );
        // N just below and just above grazing, and every branch in the jump band.
        let mut phases = Vec::new();
        for f in [0.999, 1.001] {
            let s = f * b.sigma_grazing;
            let d = describing_function(xi, om, s, 90.0).unwrap();
            phases.push(d.value.n_phase_deg());
            println!(
                "  sigma = {f} / A: default branch {} |N| {:.5} psi {:.3} deg",
                d.value.branch,
                d.value.n_mag(),
                d.value.n_phase_deg()
            );
        }
        // The page: N jumps at grazing (-114.62 to -91.63 deg at xi 0.4, Omega 1.2).
        if (xi, om) == (0.4, 1.2) {
            assert!((phases[1] - phases[0]).abs() > 10.0, "{phases:?}");
            assert!(
                b.coexistence.is_some(),
                "the jump band at xi 0.4, Omega 1.2"
            );
        }
        if let Some((lo, hi)) = b.coexistence {
            assert!(lo < hi && hi <= b.sigma_grazing * (1.0 + 1e-9), "{lo} {hi}");
            let s = 0.5 * (lo + hi);
            let all = all_branches(xi, om, s, 90.0).unwrap();
            assert!(
                all.iter().filter(|d| d.value.attracting).count() >= 2,
                "two attractors in the band"
            );
            for d in all {
                println!(
                    "  in the band, sigma {s:.5}: branch {} attracting {} |N| {:.5} psi {:.3} deg",
                    d.value.branch,
                    d.value.attracting,
                    d.value.n_mag(),
                    d.value.n_phase_deg()
                );
            }
        }
    }
}

#[test]
fn closed_form_against_integration() {
    // The closed form (Newton on the period map) against the event-driven integrator (DOP853,
    // rtol 1e-10, located events), near and away from grazing.
    for (xi, om, sg) in [
        (0.4, 1.2, 2.0),
        (0.2, 0.6, 1.0),
        (0.2, 1.0, 0.5),
        (0.4, 0.5, 3.0),
    ] {
        let cf = describing_function(xi, om, sg, 90.0).unwrap();
        let p = EngineParams::new(xi, om, sg).unwrap();
        let g = 1.0 / p.linear_amplitude();
        match by_integration(xi, om, sg, 90.0, false) {
            Ok(v) => {
                assert!(
                    v.iter().any(|d| d.value.branch == cf.value.branch),
                    "{}",
                    cf.value.branch
                );
                for d in v.iter().filter(|d| d.value.branch == cf.value.branch) {
                    // The page: 8.3e-15 to 5.6e-13.
                    assert!((d.n() - cf.n()).norm() / cf.value.n_mag() < 1e-11);
                    println!(
                        "xi {xi} Omega {om} sigma {sg} (1/A = {g:.4}) {}: |dN|/|N| = {:.1e}",
                        cf.value.branch,
                        (d.n() - cf.n()).norm() / cf.value.n_mag()
                    );
                }
            }
            Err(e) => panic!("xi {xi} Omega {om} sigma {sg}: integration: {e}"),
        }
    }
}

#[test]
fn simulation_tolerance() {
    use dfstab::time::input::InitialState;
    use dfstab::time::sim::{simulate, TimeSimSettings};
    let tl = dfstab::feedback::Loop::lester(
        &dfstab::vehicle::Vehicle::max_q(),
        20.0,
        35.0,
        0.4,
        2.0,
        90.0,
    )
    .unwrap()
    .time_loop()
    .unwrap();
    let x0 = InitialState {
        theta_deg: 5.0,
        ..InitialState::default()
    }
    .to_state(&tl)
    .unwrap();
    let mut runs = Vec::new();
    for rtol in [1e-8, 1e-10, 1e-12] {
        let s = TimeSimSettings {
            tolerances: Tolerances::new(rtol, 1e-12),
            ..TimeSimSettings::default()
        };
        let r = simulate(&tl, &x0, 300.0, &s).unwrap().result;
        println!(
            "rtol {rtol:e}: {:?} sigma {:?} w {:?} steps {} events {} cycle_change {:?}",
            r.outcome,
            r.sigma(),
            r.w,
            r.steps,
            r.events,
            r.cycle_change
        );
        runs.push((r.sigma().expect("sigma"), r.w.expect("w"), r.steps));
    }
    // The page: 1e-10 against 1e-12 differ by 2.8e-12 (sigma) and 1.2e-11 (w); the steps grow.
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(
        rel(runs[1].0, runs[2].0) < 1e-9 && rel(runs[1].1, runs[2].1) < 1e-9,
        "{runs:?}"
    );
    assert!(runs[0].2 < runs[1].2 && runs[1].2 < runs[2].2, "{runs:?}");
}
