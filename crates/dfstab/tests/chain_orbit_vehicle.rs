//! The paper's vehicle with a rate-limited engine (issue 24 item 4): the exact periodic orbits
//! of the chain `rate limit > engine` (stops, `sin(beta)`) along one figure-12 curve
//! (`a0 = 20`, `wn = 2`, `beta_l = 90`, 100 deg/s), against harmonic balance.
//!
//! The engine's `u = sin(beta)` makes the free-engine mode's field nonlinear: the chain's
//! monodromy takes the sixth-order Magnus step there (with the Jacobian's `cos(beta)` and
//! `-sin(beta) beta'` terms), the exponential in the rate limiter's slewing and the dwell. The
//! exact derivative of the return map is checked against central differences at each orbit, and
//! the orbit against its long run. Harmonic balance's error against the exact orbit is printed
//! and held to what it is (measured: a1 = 25 A 0.1 %, w 0.04 %; a1 = 35 4 %, 4 %; a1 = 50 the
//! run settles far from the prediction, see tests/chain_balance.rs).

#[path = "common/central.rs"]
mod central;
#[path = "common/rate_limited.rs"]
mod rate_limited;
use central::central_differences;
use dfstab::balance::Stability;
use dfstab::ode::Tolerances;
use dfstab::time::measure::Outcome;
use dfstab::time::orbit::{
    orbit_from_run, return_map, JacobianMethod, OrbitSettings, OrbitStability,
};
use dfstab::time::sim::{simulate, TimeSimSettings};
use rate_limited::rate_limited_vehicle;

#[test]
fn exact_orbits_of_the_rate_limited_vehicle_against_harmonic_balance() {
    let scale = 90f64.to_radians();
    for (a1, tol_a, tol_w) in [(25.0, 0.01, 0.01), (35.0, 0.06, 0.06)] {
        let l = rate_limited_vehicle(a1);
        let tl = l.simulation_loop().unwrap();
        let mut x = vec![0.0; tl.state_len()];
        x[0] = 0.01;
        let tight = TimeSimSettings {
            tolerances: Tolerances::new(1e-12, 1e-14),
            ..TimeSimSettings::default()
        };
        let run = simulate(&tl, &x, 900.0, &tight).unwrap();
        assert_eq!(run.result.outcome, Outcome::LimitCycle, "a1 = {a1}");
        let s = OrbitSettings {
            tolerances: Tolerances::relative(1e-12),
            ..OrbitSettings::default()
        };
        let o = orbit_from_run(&tl, &run, &s).unwrap();
        let (a, w) = (run.result.amplitude.unwrap(), run.result.w.unwrap());
        eprintln!(
            "a1 = {a1}: orbit A {} w {} rho {}; 900 s run A {a} w {w}",
            o.amplitude, o.w, o.spectral_radius
        );
        // The orbit against the settled run.
        assert!(
            (o.amplitude - a).abs() < 1e-6 * a,
            "a1 = {a1}: {} vs {a}",
            o.amplitude
        );
        assert!((o.w - w).abs() < 1e-6 * w, "a1 = {a1}: {} vs {w}", o.w);
        assert_eq!(o.stability, OrbitStability::Stable);
        // The exact DP (Magnus in the free engine's modes) against central differences.
        let ex = return_map(&tl, &o.state, o.period, &s, JacobianMethod::Exact).unwrap();
        let fd = OrbitSettings { fd_step: 1e-5, ..s };
        let cd = central_differences(&tl, &o, &fd, 1e-5);
        let big = ex.jacobian.amax();
        let diff = (&ex.jacobian - &cd).amax();
        // Harmonic balance's stable cycle against the exact orbit.
        let case = l.chain_case().unwrap();
        let c = case
            .cycles
            .iter()
            .find(|c| c.cycle.stability == Stability::Stable)
            .unwrap();
        let (a_hb, w_hb) = (c.cycle.sigma * scale, c.cycle.w);
        let (ea, ew) = (a_hb / o.amplitude - 1.0, w_hb / o.w - 1.0);
        eprintln!(
            "a1 = {a1}: exact orbit A {:.6} rad w {:.6} rho {:.4} ({} events); DP vs central \
             differences {diff:.1e} of {big:.1e}; harmonic balance A {a_hb:.4} w {w_hb:.4} \
             (errors {:+.2} %, {:+.2} %)",
            o.amplitude,
            o.w,
            o.spectral_radius,
            o.events,
            100.0 * ea,
            100.0 * ew
        );
        assert!(diff < 1e-4 * big, "a1 = {a1}: {diff} of {big}");
        assert!(ea.abs() < tol_a && ew.abs() < tol_w, "a1 = {a1}: {ea} {ew}");
    }
}
