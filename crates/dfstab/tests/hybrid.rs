//! Tests of the hybrid (stop-limited engine) driver and the integrated steady state
//! (`dfstab::hybrid`).

use dfstab::hybrid::{
    engine_steady_state, Control, EngineSystem, EventKind, HybridDriver, HybridSettings, Mode,
    ResponseKind, RunEnd, SinusoidalEngine, SteadyStateSettings, Stop,
};
use dfstab::Error;
use std::f64::consts::PI;

/// Eqs. (A10)-(A11): linear amplitude and lag.
fn linear_response(xi: f64, om: f64) -> (f64, f64) {
    let a = 1.0 / (4.0 * xi * xi * om * om + (1.0 - om * om).powi(2)).sqrt();
    let phi2 = (2.0 * xi * om).atan2(1.0 - om * om);
    (a, phi2)
}

fn wrap(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

#[test]
fn paper_points_converge() {
    let s = SteadyStateSettings::default();
    for &(xi, om, sigma) in &[
        (0.4, 1.2, 2.0),
        (0.2, 0.6, 1.0),
        (0.2, 1.0, 0.5),
        (0.4, 2.0, 0.5),
    ] {
        let o = engine_steady_state(xi, om, sigma, PI / 4.0, [0.0, 0.0], &s).unwrap();
        println!(
            "xi {xi} Om {om} sigma {sigma}: kind {:?} periods {} steps {} residual {:e} rho {:?} \
             delta1 {:?} gamma1 {:?} mean {:e} events {:?}",
            o.kind,
            o.periods,
            o.steps,
            o.periodicity_residual,
            o.monodromy_radius,
            o.delta_fundamental,
            o.gamma_fundamental,
            o.gamma_mean,
            o.events
        );
        assert!(o.periodicity_residual <= 1e-12);
    }
}
