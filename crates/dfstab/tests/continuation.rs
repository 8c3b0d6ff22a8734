//! Exact monodromy (variational equations with saltation matrices) against finite differences,
//! continuation of exact orbits in the gain, and bifurcation detection (issue 11).

use dfstab::feedback::Loop;
use dfstab::lti::StateSpace;
use dfstab::nonlinearity::Element;
use dfstab::orbit::OrbitSettings;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::time::orbit::{orbit_from_run, return_map, JacobianMethod, LoopOrbit};
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::time::TimeLoop;
use dfstab::vehicle::Vehicle;

fn tf(num: &[f64], den: &[f64]) -> Tf {
    Tf::new(Poly::new(num.to_vec()), Poly::new(den.to_vec())).unwrap()
}

fn stat(element: StaticNonlinearity) -> Element {
    Element::Static { element }
}

/// The settled orbit of `lp` from a small start.
fn settled(lp: &TimeLoop, t_end: f64) -> LoopOrbit {
    let mut init = vec![0.0; lp.state_len()];
    init[0] = 0.2;
    let run = simulate(lp, &init, t_end, &TimeSimSettings::default()).unwrap();
    orbit_from_run(lp, &run, &OrbitSettings::default()).unwrap()
}

/// Largest entry of `a - b` relative to the largest entry of `b` (at least 1).
fn rel_diff(a: &nalgebra::DMatrix<f64>, b: &nalgebra::DMatrix<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1.0)
}

/// The exact derivative of the return map agrees with central finite differences (step 1e-4,
/// integration at rtol 1e-12) at the section point of the orbit.
fn check_monodromy(name: &str, lp: &TimeLoop, orbit: &LoopOrbit) -> f64 {
    let s = OrbitSettings {
        rtol: 1e-12,
        fd_step: 1e-4,
        ..OrbitSettings::default()
    };
    let ex = return_map(lp, &orbit.state, orbit.period, &s, JacobianMethod::Exact).unwrap();
    let fd = return_map(
        lp,
        &orbit.state,
        orbit.period,
        &s,
        JacobianMethod::CentralDifferences,
    )
    .unwrap();
    let d = rel_diff(&ex.jacobian, &fd.jacobian);
    eprintln!(
        "{name}: events/period {}, rho {:.6}, |DP_exact - DP_fd| / |DP| = {d:.2e}",
        orbit.events, orbit.spectral_radius
    );
    eprintln!("  exact {:.6}", ex.jacobian);
    eprintln!("  fd    {:.6}", fd.jacobian);
    d
}

/// The paper's loop (a0 20, a1 35, xi 0.4, wn 2, beta_l 45): the engine dwells on its stops;
/// the exact monodromy agrees with central differences to 1e-6.
#[test]
fn monodromy_paper_loop_dwelling() {
    let lp = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 45.0)
        .unwrap()
        .time_loop()
        .unwrap();
    let o = settled(&lp, 200.0);
    assert!(check_monodromy("paper loop", &lp, &o) < 1e-6);
}

/// Saturation with `10 / (s (s + 1) (s + 2))`: breakpoint events (no resets).
#[test]
fn monodromy_saturation() {
    let ss = StateSpace::from_tf(&tf(&[10.0], &[0.0, 2.0, 3.0, 1.0])).unwrap();
    let lp = TimeLoop::new(
        ss,
        stat(StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 1.0,
        }),
    )
    .unwrap();
    let o = settled(&lp, 100.0);
    assert!(check_monodromy("saturation", &lp, &o) < 1e-6);
}

/// Relay with `2 / (s + 1)^3` (Tsypkin's loop): switching events.
#[test]
fn monodromy_relay() {
    let ss = StateSpace::from_tf(&tf(&[2.0], &[1.0, 3.0, 3.0, 1.0])).unwrap();
    let lp = TimeLoop::new(ss, stat(StaticNonlinearity::Relay { level: 1.0 })).unwrap();
    let o = settled(&lp, 100.0);
    assert!(check_monodromy("relay", &lp, &o) < 1e-6);
}
