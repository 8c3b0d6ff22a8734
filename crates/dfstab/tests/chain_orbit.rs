//! Exact periodic orbits of chain loops and rings (issue 24 item 3): Newton on the return map
//! through the chain's driver, with the exact monodromy (a saltation matrix at every event of
//! every stage).
//!
//! - The exact derivative of the return map against central differences of it, and its
//!   multipliers against theirs (to 1e-5), on the rate limit then saturation loop and on the
//!   ring of two saturations; a perturbed run's distance from the orbit shrinks per return at
//!   the rate of the largest multiplier.
//! - The ring of two saturations (`1/(s+1)` between them, `10/(s(s+2))` closing): the exact
//!   orbit against a long simulation to 1e-6, stable, as the perturbed run shows.
//! - A rate limit 0.5 then a saturation 1 before `2/(s(s+1))`: the exact stable orbit against
//!   the long run from above the threshold (settling at A = 4.7074, w = 0.4356) to 1e-6.
//! - A rate limit of 1e6 before the saturation gives the saturation loop's exact orbit to 1e-9.

#[path = "ring_common/mod.rs"]
#[allow(dead_code)]
mod ring_common;

#[path = "common/central.rs"]
mod central;
use central::central_differences;
use dfstab::feedback::Loop;
use dfstab::nonlinearity::{Chain, Element};
use dfstab::ode::Tolerances;
use dfstab::poly::Poly;
use dfstab::tf::Tf;
use dfstab::time::chain::orbit::element_amplitudes;
use dfstab::time::measure::Outcome;
use dfstab::time::orbit::{
    find_orbit, orbit_from_run, orbit_near_cycle, return_map, JacobianMethod, LoopOrbit,
    OrbitSettings, OrbitStability,
};
use dfstab::time::sim::{simulate, TimeSimResult, TimeSimSettings, TimeSimulation};
use dfstab::time::TimeLoop;
use nalgebra::DMatrix;
use ring_common::{ring, sat};

/// `num/den` (ascending).
fn tf(num: &[f64], den: &[f64]) -> Tf {
    Tf::new(Poly::new(num.to_vec()), Poly::new(den.to_vec())).unwrap()
}

/// The rate limit `rate` then the unit saturation before `2/(s (s + 1))`.
fn rate_sat(rate: f64) -> Loop {
    let c = Chain::new(vec![
        dfstab::nonlinearity::Stage::Element(Element::RateLimit { rate }),
        dfstab::nonlinearity::Stage::Element(sat(1.0)),
    ])
    .unwrap();
    Loop::siso(&tf(&[1.0], &[0.0, 1.0, 1.0]), c, "k", 2.0).unwrap()
}

/// The ring of two saturations (1, then 0.5) with `1/(s+1)` between them, `10/(s(s+2))` closing.
fn two_saturations() -> Loop {
    Loop::from_ring(&ring(sat(1.0), sat(0.5)), "k", 10.0).unwrap()
}

/// A run of `tl` from rest but for `e(0) = e0`, `t_end` s, at tight tolerances.
fn run(tl: &TimeLoop, e0: f64, t_end: f64) -> TimeSimulation {
    let mut x = vec![0.0; tl.state_len()];
    let j = (0..tl.order()).find(|&j| tl.linear.c[j] != 0.0).unwrap();
    x[j] = 1.0;
    x[j] = e0 / tl.error_signal(&x);
    let s = TimeSimSettings {
        tolerances: Tolerances::new(1e-12, 1e-14),
        ..TimeSimSettings::default()
    };
    simulate(tl, &x, t_end, &s).unwrap()
}

fn settings() -> OrbitSettings {
    OrbitSettings {
        tol: 1e-11,
        tolerances: Tolerances::relative(1e-12),
        ..OrbitSettings::default()
    }
}

/// The orbit near the end of a run of `tl` from `e0`.
fn orbit(tl: &TimeLoop, e0: f64, t_end: f64) -> (LoopOrbit, TimeSimResult) {
    let r = run(tl, e0, t_end);
    let o = orbit_from_run(tl, &r, &settings()).unwrap();
    (o, r.result)
}

/// Eigenvalues by modulus, largest first.
fn eigs(m: &DMatrix<f64>) -> Vec<num_complex::Complex64> {
    let mut v: Vec<_> = m.complex_eigenvalues().iter().copied().collect();
    v.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    v
}

/// The exact `DP` at the orbit's section point against central differences, entry by entry
/// (scaled by the largest) and by its eigenvalues; returns the largest eigenvalue's modulus.
fn check_monodromy(tl: &TimeLoop, o: &LoopOrbit, what: &str) -> f64 {
    let s = settings();
    let ex = return_map(tl, &o.state, o.period, &s, JacobianMethod::Exact).unwrap();
    let fd = OrbitSettings { fd_step: 1e-5, ..s };
    let cd = central_differences(tl, o, &fd, 1e-5);
    let big = ex.jacobian.amax();
    let diff = (&ex.jacobian - &cd).amax();
    eprintln!("{what}: exact DP vs central differences: {diff:.2e} of {big:.2e}");
    assert!(diff < 1e-5 * big, "{what}: {}\n{}", ex.jacobian, cd);
    let (a, b) = (eigs(&ex.jacobian), eigs(&cd));
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).norm() < 1e-5, "{what}: eigenvalues {a:?} vs {b:?}");
    }
    // The orbit's multipliers are the exact DP's non-trivial eigenvalues (the trivial one is 0).
    for (m, x) in o.multipliers.iter().zip(&a) {
        assert!((m.abs - x.norm()).abs() < 1e-8, "{what}: {m:?} vs {x}");
    }
    a[0].norm()
}

/// The distance of successive section points of a run from `o`'s, started off the orbit by
/// `eps` (relative) in every state: the ratio per return over the returns after the first few.
fn decay_per_return(tl: &TimeLoop, o: &LoopOrbit, eps: f64, returns: usize) -> Vec<f64> {
    let y0: Vec<f64> = o.state.iter().map(|x| x * (1.0 + eps)).collect();
    let s = TimeSimSettings {
        tolerances: Tolerances::new(1e-12, 1e-14),
        ..TimeSimSettings::default()
    };
    let r = simulate(tl, &y0, (returns as f64 + 0.5) * o.period, &s).unwrap();
    let scale = o.state.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    r.crossings
        .iter()
        .map(|c| {
            c.state
                .iter()
                .zip(&o.state)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                / scale
        })
        .collect()
}

/// The mean ratio per return of the distances `d` from the second to the last above 1e-10 (the
/// run's own accuracy is about 1e-13).
fn rate_over(d: &[f64]) -> f64 {
    let last = d.iter().rposition(|&x| x > 1e-10).unwrap();
    assert!(last >= 3, "{d:?}");
    (d[last] / d[1]).powf(1.0 / (last - 1) as f64)
}

#[test]
fn the_ring_of_two_saturations_has_its_exact_orbit() {
    let l = two_saturations();
    let tl = l.simulation_loop().unwrap();
    let (o, long) = orbit(&tl, 1.0, 600.0);
    eprintln!(
        "ring orbit: A {} w {} multipliers {:?}; long run A {:?} w {:?}",
        o.amplitude, o.w, o.multipliers, long.amplitude, long.w
    );
    assert_eq!(long.outcome, Outcome::LimitCycle);
    assert_eq!(o.stability, OrbitStability::Stable);
    let (a, w) = (long.amplitude.unwrap(), long.w.unwrap());
    assert!((o.amplitude - a).abs() < 1e-6 * a, "{} vs {a}", o.amplitude);
    assert!((o.w - w).abs() < 1e-6 * w, "{} vs {w}", o.w);
    let rho = check_monodromy(&tl, &o, "ring");
    assert!((rho - o.spectral_radius).abs() < 1e-8);
    // A perturbed run settles at the rate the largest multiplier gives.
    let d = decay_per_return(&tl, &o, 1e-3, 12);
    let rate = rate_over(&d);
    eprintln!("ring: distances {d:?}, per return {rate:.4} vs rho {rho:.4}");
    assert!((rate - rho).abs() < 0.05 * rho, "{rate} vs {rho}");
    // Every element's input amplitude: the first is the orbit's own.
    let amps = element_amplitudes(&tl, &o, &settings()).unwrap();
    assert_eq!(amps.len(), 2);
    assert!(
        (amps[0] - o.amplitude).abs() < 1e-9 * o.amplitude,
        "{amps:?}"
    );
}

#[test]
fn a_rate_limit_then_a_saturation_has_its_exact_stable_orbit() {
    let l = rate_sat(0.5);
    let tl = l.simulation_loop().unwrap();
    // From above the threshold (harmonic balance: 1.61), the run settles on the stable cycle.
    let (o, long) = orbit(&tl, 2.5, 800.0);
    eprintln!(
        "rate+sat orbit: A {} w {} multipliers {:?} events {}; long run A {:?} w {:?}",
        o.amplitude, o.w, o.multipliers, o.events, long.amplitude, long.w
    );
    assert_eq!(long.outcome, Outcome::LimitCycle);
    assert_eq!(o.stability, OrbitStability::Stable);
    let (a, w) = (long.amplitude.unwrap(), long.w.unwrap());
    assert!((o.amplitude - a).abs() < 1e-6 * a, "{} vs {a}", o.amplitude);
    assert!((o.w - w).abs() < 1e-6 * w, "{} vs {w}", o.w);
    // The run of tests/chain_balance.rs (default tolerances) settled at A = 4.7074, w = 0.4356.
    assert!((o.amplitude - 4.7074).abs() < 5e-4 && (o.w - 0.4356).abs() < 5e-4);
    let rho = check_monodromy(&tl, &o, "rate+sat");
    assert!(rho < 1.0);
    let d = decay_per_return(&tl, &o, 1e-3, 14);
    let rate = rate_over(&d);
    eprintln!("rate+sat: distances {d:?}, per return {rate:.4} vs rho {rho:.4}");
    assert!((rate - rho).abs() < 0.05 * rho, "{rate} vs {rho}");
    let amps = element_amplitudes(&tl, &o, &settings()).unwrap();
    assert_eq!(amps.len(), 2);
    assert!(
        (amps[0] - o.amplitude).abs() < 1e-9 * o.amplitude,
        "{amps:?}"
    );
    // The saturation's input is the rate limiter's triangle-like output: smaller than e's.
    assert!(amps[1] < amps[0], "{amps:?}");
}

#[test]
fn a_far_rate_limit_gives_the_saturation_loops_exact_orbit() {
    // K/(s (s + 1) (s + 2)) with K = 10 and a unit saturation: a stable cycle near w = sqrt 2.
    let plant = tf(&[1.0], &[0.0, 2.0, 3.0, 1.0]);
    let single = Loop::siso(&plant, sat(1.0), "k", 10.0).unwrap();
    let tls = single.simulation_loop().unwrap();
    let (os, _) = orbit(&tls, 1.0, 300.0);
    let c = Chain::new(vec![
        dfstab::nonlinearity::Stage::Element(Element::RateLimit { rate: 1e6 }),
        dfstab::nonlinearity::Stage::Element(sat(1.0)),
    ])
    .unwrap();
    let chained = Loop::siso(&plant, c, "k", 10.0).unwrap();
    let tlc = chained.simulation_loop().unwrap();
    // The same section point, the rate limiter's output at its input.
    let mut guess = os.state.clone();
    guess.push(tlc.error_signal(&os.state));
    let oc = find_orbit(&tlc, &guess, os.period, &settings()).unwrap();
    eprintln!(
        "saturation alone: A {} w {}; behind a rate limit of 1e6: A {} w {} ({:?})",
        os.amplitude, os.w, oc.amplitude, oc.w, oc.multipliers
    );
    assert!((oc.amplitude - os.amplitude).abs() < 1e-9 * os.amplitude);
    assert!((oc.w - os.w).abs() < 1e-9 * os.w);
    assert!((oc.period - os.period).abs() < 1e-9 * os.period);
    // The rate limiter tracks: its multiplier is 0, the others are the saturation loop's.
    for (a, b) in os.multipliers.iter().zip(&oc.multipliers) {
        assert!((a.abs - b.abs).abs() < 1e-7, "{os:?}\n{oc:?}");
    }
    assert_eq!(os.stability, oc.stability);
}

/// The start from a harmonic-balance cycle builds every stage's state (the stages driven by
/// the cycle's sine to their steady state): from each cycle Newton finds an exact orbit, the
/// stable cycles' the orbits the long runs settle on.
#[test]
fn harmonic_balance_cycles_of_chains_and_rings_lead_to_their_exact_orbits() {
    let l = rate_sat(0.5);
    let case = l.chain_case().unwrap();
    let tl = l.simulation_loop().unwrap();
    let (settled, _) = orbit(&tl, 2.5, 800.0);
    for c in &case.cycles {
        let o = orbit_near_cycle(&l, c.cycle.sigma, c.cycle.w, &settings()).unwrap();
        eprintln!(
            "rate+sat: harmonic balance A {:.5} w {:.5} ({:?}) -> exact A {:.6} w {:.6} rho {:.4} ({:?})",
            c.cycle.sigma, c.cycle.w, c.cycle.stability, o.amplitude, o.w, o.spectral_radius, o.stability
        );
        if c.cycle.stability == dfstab::balance::Stability::Stable {
            assert!((o.amplitude - settled.amplitude).abs() < 1e-8 * o.amplitude);
            assert_eq!(o.stability, OrbitStability::Stable);
        } else {
            // The basin's edge: a saddle orbit.
            assert_eq!(o.stability, OrbitStability::Unstable);
            assert!(o.amplitude < settled.amplitude);
        }
    }
    let r = two_saturations();
    let case = r.ring_case().unwrap();
    let tl = r.simulation_loop().unwrap();
    let (settled, _) = orbit(&tl, 1.0, 600.0);
    let c = &case.cycles[0].cycle;
    let o = orbit_near_cycle(&r, c.sigma, c.w, &settings()).unwrap();
    eprintln!(
        "ring: harmonic balance A {:.5} w {:.5} -> exact A {:.6} w {:.6}",
        c.sigma, c.w, o.amplitude, o.w
    );
    assert!((o.amplitude - settled.amplitude).abs() < 1e-8 * o.amplitude);
}
