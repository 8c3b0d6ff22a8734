//! The engine's quasi-static limit (`Omega -> 0`, `dfstab::quasistatic`) against the closed form of
//! Appendix A where both can be computed, its order, its static limits, and the library paths that
//! use it (no slow zone, no hang at tiny `Omega`).

use dfstab::actuator::{steady_state, EngineParams, SteadyKind};
use dfstab::describing::{describing_function, of_state, EngineDf};
use dfstab::error::Error;
use dfstab::nonlinearity::Nonlinearity;
use dfstab::quasistatic;
use num_complex::Complex64;
use std::f64::consts::PI;
use std::time::Duration;

const BETA_L: f64 = 90.0;

fn closed_form(xi: f64, om: f64, sigma: f64) -> Complex64 {
    let st = steady_state(&EngineParams::new(xi, om, sigma).unwrap()).unwrap();
    of_state(&st, BETA_L).unwrap().n()
}

fn limit(xi: f64, om: f64, sigma: f64) -> Complex64 {
    let p = EngineParams::new(xi, om, sigma).unwrap();
    quasistatic::fundamental(&p, BETA_L.to_radians()).unwrap() / (sigma * BETA_L.to_radians())
}

/// The limit's error against the closed form is of third order in `Omega` (the argument in
/// `dfstab::quasistatic` bounds it by the second), at most `0.6 sigma^2 Omega^3` relative, on dwelling
/// and touching orbits, for three dampings (measured: 2.3e-10 at `sigma = 20`, `Omega = 1e-4`).
#[test]
fn limit_matches_the_closed_form_to_second_order() {
    let mut worst: f64 = 0.0;
    for xi in [0.2, 0.4, 0.7] {
        for sigma in [1.001, 1.01, 1.1, 2.0, 5.0, 20.0] {
            let err = |om: f64| {
                let exact = closed_form(xi, om, sigma);
                (limit(xi, om, sigma) - exact).norm() / exact.norm()
            };
            let (e3, e4) = (err(1e-3), err(1e-4));
            worst = worst.max(e4);
            assert!(
                e4 < 0.6 * sigma * sigma * 1e-12 + 1e-13,
                "xi {xi} sigma {sigma}: error {e4:e} at Omega = 1e-4"
            );
            // order: a tenfold smaller Omega cuts the error about a thousandfold (where it is above
            // rounding)
            if e4 > 1e-12 {
                let ratio = e3 / e4;
                assert!(
                    (500.0..=2000.0).contains(&ratio),
                    "xi {xi} sigma {sigma}: e(1e-3)/e(1e-4) = {ratio} ({e3:e}, {e4:e})"
                );
            }
        }
    }
    eprintln!("largest relative error at Omega = 1e-4: {worst:e}");
}

/// Below grazing the bracket is the linear value `2 J1(beta_l Y)` (eq. (A9)); for a tiny stop angle
/// the engine is a saturation, whose describing function is known in closed form.
#[test]
fn limit_reduces_to_bessel_and_saturation() {
    for y in [0.1, 0.5, 0.9, 1.0] {
        for bl in [0.3, 1.0, PI / 2.0] {
            let b1 = quasistatic::clipped_sine_harmonics(y, bl, 1).unwrap()[0];
            let j1 = bessel_j1(bl * y);
            assert!(
                (b1 - 2.0 * j1).abs() < 1e-14,
                "y {y} bl {bl}: {b1} vs {}",
                2.0 * j1
            );
        }
    }
    let bl = 1e-6;
    for y in [1.0001, 1.5, 3.0, 100.0] {
        let b1 = quasistatic::clipped_sine_harmonics(y, bl, 1).unwrap()[0];
        let n = b1 / (bl * y);
        let r = 1.0 / y;
        let sat = (2.0 / PI) * (r.asin() + r * (1.0 - r * r).sqrt());
        assert!((n - sat).abs() < 1e-10, "y {y}: {n} vs saturation {sat}");
    }
}

/// The harmonics of the clipped waveform against a fine Riemann sum over the period.
#[test]
fn harmonics_match_a_brute_force_sum() {
    let (y, bl, k_max) = (1.7, 1.2, 9);
    let b = quasistatic::clipped_sine_harmonics(y, bl, k_max).unwrap();
    let m = 1 << 20;
    let h = 2.0 * PI / m as f64;
    for (i, bk) in b.iter().enumerate() {
        let k = (i + 1) as f64;
        let sum: f64 = (0..m)
            .map(|j| {
                let u = (j as f64 + 0.5) * h;
                (bl * (y * u.sin()).clamp(-1.0, 1.0)).sin() * (k * u).sin()
            })
            .sum::<f64>()
            * h
            / PI;
        assert!((bk - sum).abs() < 1e-9, "k {k}: {bk} vs {sum}");
    }
}

/// `describing_function` switches to the limit below `Omega = 1e-4`, continuously, labels it as the
/// closed form labels the orbit there, and answers at once where the closed form would scan 1e8 engine
/// periods (it took over a minute at `sigma = 1.001`, `Omega = 1e-8`).
#[test]
fn describing_function_is_continuous_and_fast_at_tiny_omega() {
    for sigma in [1.001, 1.3, 4.0] {
        let above = describing_function(0.4, 1e-4, sigma, BETA_L).unwrap();
        let below = describing_function(0.4, 0.99999e-4, sigma, BETA_L).unwrap();
        assert!(
            (above.n() - below.n()).norm() < 1e-7 * above.n().norm(),
            "sigma {sigma}: {} vs {}",
            above.n(),
            below.n()
        );
        assert_eq!(above.mode, below.mode);
        assert_eq!(above.value.branch, below.value.branch);
        assert_eq!(below.mode, SteadyKind::Dwell);
    }
    let t = std::time::Instant::now();
    for om in [1e-6, 1e-8, 1e-12, 1e-100, 1e-300] {
        for sigma in [0.9999, 1.0, 1.001, 5.0] {
            let d = describing_function(0.4, om, sigma, BETA_L).unwrap();
            assert!(d.value.n_mag().is_finite() && d.value.n_phase_deg().is_finite());
            // the lag tends to the linear one, 2 xi Omega
            let lag = -d.value.n_phase_deg().to_radians();
            assert!(
                (lag - 0.8 * om).abs() <= 1e-6 * 0.8 * om,
                "lag {lag} at {om}"
            );
        }
    }
    assert!(
        t.elapsed() < Duration::from_secs(5),
        "took {:?}",
        t.elapsed()
    );
}

/// The waveform itself is refused, with the supported range, where its scan would be too long.
#[test]
fn steady_state_refuses_instead_of_scanning_forever() {
    let p = EngineParams::new(0.4, 1e-8, 1.001).unwrap();
    match steady_state(&p) {
        Err(Error::InvalidParameter { name, allowed, .. }) => {
            assert_eq!(name, "omega-ratio");
            assert!(allowed.contains("quasi-static"), "{allowed}");
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
}

/// The engine nonlinearity of harmonic balance uses the limit too: branches and harmonics answer
/// for an engine a million times faster than the loop.
#[test]
fn engine_nonlinearity_answers_for_a_very_fast_engine() {
    let e = EngineDf::new(0.4, 1e6, BETA_L).unwrap();
    let pts = e.branches(2.0, 1.0).unwrap();
    assert_eq!(pts.len(), 1);
    let want = limit(0.4, 1e-6, 2.0);
    assert!((pts[0].n - want).norm() < 1e-13 * want.norm());
    let h = e.harmonics(2.0, 1.0, &pts[0].branch, 7).unwrap().unwrap();
    assert_eq!(h.len(), 7);
    assert!((h[0] - pts[0].n.norm() * 2.0 * BETA_L.to_radians()).abs() < 1e-12);
    assert!(h[1].abs() < 1e-15 && h[2] > 1e-3, "{h:?}");
    // near grazing the linear default has no jump scan below the enumeration floor
    let lin = e.branches(0.99, 1.0).unwrap();
    assert_eq!(lin.len(), 1);
    assert_eq!(lin[0].branch.to_string(), "linear");
}

fn bessel_j1(x: f64) -> f64 {
    // series, converges fast for |x| <= 2
    let mut term = x / 2.0;
    let mut sum = term;
    for k in 1..40 {
        term *= -(x * x / 4.0) / (k as f64 * (k + 1) as f64);
        sum += term;
    }
    sum
}
