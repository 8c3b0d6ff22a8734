//! Tests of the ideal rate limiter (`dfstab::ratelimit`): the closed-form describing function against
//! the event-exact integration oracle, the regimes and their boundary, extreme inputs, the waveform
//! and its harmonics, and properties (proptest).

use std::f64::consts::PI;

use dfstab::ratelimit::{RateLimiter, Regime, RHO_TRIANGLE};
use dfstab::Error;
use num_complex::Complex64;
use proptest::prelude::*;

/// `(A, w)` with `R/(A w) = rho` for a limiter of rate `rate` at frequency `w`.
fn amplitude_for(rate: f64, w: f64, rho: f64) -> f64 {
    rate / (rho * w)
}

/// Closed form vs oracle at one point: (absolute error on N, relative error on |N|).
fn errors(rl: &RateLimiter, a: f64, w: f64) -> (f64, f64) {
    let fast = rl.describing_function(a, w).unwrap();
    let slow = rl.describing_function_by_integration(a, w).unwrap();
    let abs = (fast - slow).norm();
    let rel = (fast.norm() - slow.norm()).abs() / slow.norm();
    (abs, rel)
}

#[test]
fn closed_form_matches_event_exact_oracle_on_a_rho_grid() {
    let rl = RateLimiter::new(2.0).unwrap();
    let w = 3.0;
    let mut rhos: Vec<f64> = (0..=60)
        .map(|i| 0.01 + (1.2 - 0.01) * i as f64 / 60.0)
        .collect();
    // the regime change, both sides and on it; rho = 1 and just below; deep partial tracking
    for d in [0.0, 1e-12, 1e-9, 1e-6, 1e-3] {
        rhos.push(RHO_TRIANGLE + d);
        rhos.push(RHO_TRIANGLE - d);
    }
    rhos.extend([
        1.0,
        1.0 - 1e-9,
        1.0 - 1e-6,
        1.0 - 1e-4,
        0.999,
        0.99,
        0.9,
        1.0 + 1e-12,
    ]);
    let (mut max_abs, mut max_rel, mut worst) = (0.0f64, 0.0f64, 0.0);
    let clock = std::time::Instant::now();
    for &rho in &rhos {
        let a = amplitude_for(rl.rate, w, rho);
        let (abs, rel) = errors(&rl, a, w);
        if abs > max_abs {
            worst = rho;
        }
        max_abs = max_abs.max(abs);
        max_rel = max_rel.max(rel);
        if std::env::var_os("RATE_LIMIT_VERBOSE").is_some() {
            println!("rho {rho:.15}: abs {abs:.3e} rel {rel:.3e}");
        }
        assert!(
            abs < 1e-8 && rel < 1e-8,
            "rho {rho}: abs {abs:e} rel {rel:e}"
        );
    }
    println!(
        "closed form vs oracle over {} rho values: max |dN| = {max_abs:e} (at rho {worst}), \
         max rel d|N| = {max_rel:e} ({:.2} s)",
        rhos.len(),
        clock.elapsed().as_secs_f64()
    );
}

#[test]
fn oracle_settles_at_rho_one_to_rounding() {
    // Regression: with A w exceeding R by one rounding (rho = 1 - 1 ulp), the oracle started
    // slewing, found the catch-up at once, turned round at every event and never settled (it ran
    // its full event budget). A zero-length slew now means tracking.
    let rl = RateLimiter::new(2.0).unwrap();
    for &a in &[
        2.0 / 3.0,
        2.0 / 3.0 * (1.0 + f64::EPSILON),
        2.0 / 3.0 * (1.0 - f64::EPSILON),
    ] {
        let n = rl.describing_function_by_integration(a, 3.0).unwrap();
        assert!((n - 1.0).norm() < 1e-12, "{a}: {n}");
    }
}

#[test]
fn oracle_agrees_at_other_scales_of_amplitude_frequency_and_rate() {
    // the oracle runs in physical time: the same rho at very different A, w, R gives the same N
    for &(rate, w) in &[(1e-3, 50.0), (40.0, 0.02), (1.0, 1.0), (1e4, 1e3)] {
        let rl = RateLimiter::new(rate).unwrap();
        for &rho in &[0.05, 0.4, RHO_TRIANGLE, 0.7, 0.97] {
            let a = amplitude_for(rate, w, rho);
            let (abs, rel) = errors(&rl, a, w);
            assert!(
                abs < 1e-8 && rel < 1e-8,
                "R {rate} w {w} rho {rho}: {abs:e} {rel:e}"
            );
        }
    }
}

#[test]
fn regime_changes_at_two_over_sqrt_four_plus_pi_squared() {
    assert!((RHO_TRIANGLE - 2.0 / (4.0 + PI * PI).sqrt()).abs() < 1e-16);
    let rl = RateLimiter::new(1.0).unwrap();
    let regime = |rho: f64| rl.steady_state(1.0 / rho, 1.0).unwrap().regime;
    assert!(matches!(
        regime(RHO_TRIANGLE * (1.0 - 1e-9)),
        Regime::Triangle { .. }
    ));
    assert!(matches!(
        regime(RHO_TRIANGLE * (1.0 + 1e-9)),
        Regime::PartialTracking { .. }
    ));
    assert!(matches!(regime(1.0), Regime::Tracking));
    assert!(matches!(regime(0.999_999), Regime::PartialTracking { .. }));
    // continuous across the boundary: the tracking arc shrinks to nothing
    let below = rl
        .describing_function(1.0 / (RHO_TRIANGLE - 1e-10), 1.0)
        .unwrap();
    let above = rl
        .describing_function(1.0 / (RHO_TRIANGLE + 1e-10), 1.0)
        .unwrap();
    assert!((below - above).norm() < 1e-8, "{below} {above}");
    // and equal to 2 rho^2 (1 - 2j/pi) there
    let r2 = RHO_TRIANGLE * RHO_TRIANGLE;
    let at = Complex64::new(2.0 * r2, -4.0 * r2 / PI);
    assert!((below - at).norm() < 1e-8);
    if let Regime::PartialTracking {
        exit_phase,
        catch_up_phase,
    } = regime(RHO_TRIANGLE * (1.0 + 1e-12))
    {
        // catch-up at 2 pi - theta1, exit at pi - theta1: exactly half a period apart
        assert!((catch_up_phase - exit_phase - PI).abs() < 1e-5);
    } else {
        panic!("expected partial tracking");
    }
}

#[test]
fn rho_at_least_one_gives_exactly_unity() {
    let rl = RateLimiter::new(3.0).unwrap();
    for &(a, w) in &[
        (1.0, 3.0),
        (0.5, 1.0),
        (1e-300, 1e-300),
        (1e-300, 1.0),
        (1.0, 1e-300),
    ] {
        let n = rl.describing_function(a, w).unwrap();
        assert!(n == Complex64::new(1.0, 0.0), "{a} {w}: {n}");
    }
    // onset amplitude R/w: the first amplitude that limits
    assert!((rl.onset_amplitude(2.0) - 1.5).abs() < 1e-15);
    let n = rl.describing_function(1.5, 2.0).unwrap();
    assert!(n == Complex64::new(1.0, 0.0));
    assert!((rl.small_signal_gain() - 1.0).abs() < f64::EPSILON);
}

#[test]
fn small_rho_is_the_triangle_wave_lagging_ninety_degrees() {
    // fundamental amplitude (8/pi^2) (R pi/(2 w)), phase -> -90 degrees
    let rl = RateLimiter::new(2.0).unwrap();
    let w = 5.0;
    for &rho in &[1e-3, 1e-6, 1e-12] {
        let a = amplitude_for(rl.rate, w, rho);
        let n = rl.describing_function(a, w).unwrap();
        let fundamental = n.norm() * a;
        let triangle = 8.0 / (PI * PI) * (rl.rate * PI / (2.0 * w));
        assert!((fundamental / triangle - 1.0).abs() < 1e-12, "{rho}");
        let lag = -n.arg();
        assert!(
            (lag - (PI / 2.0 - (rho * PI / 2.0).asin())).abs() < 1e-12,
            "{rho}"
        );
        assert!((lag - PI / 2.0).abs() < 2.0 * rho, "{rho}");
        let h = rl.harmonics(a, w, 5).unwrap();
        assert!((h[0] / triangle - 1.0).abs() < 1e-12);
        assert!((h[2] * 9.0 / triangle - 1.0).abs() < 1e-12);
        assert!((h[4] * 25.0 / triangle - 1.0).abs() < 1e-12);
    }
}

#[test]
fn extreme_inputs_give_finite_answers_or_typed_errors() {
    let big = [1e-300, 1e-150, 1e-12, 1.0, 1e12, 1e150, 1e300];
    for &r in &big {
        let rl = RateLimiter::new(r).unwrap();
        for &a in &big {
            for &w in &big {
                let n = rl.describing_function(a, w).unwrap();
                assert!(
                    n.re.is_finite() && n.im.is_finite(),
                    "R {r} A {a} w {w}: {n}"
                );
                assert!(n.norm() <= 1.0 + 1e-12);
                let h = rl.harmonics(a, w, 3).unwrap();
                assert!(h.iter().all(|x| x.is_finite() && *x >= 0.0), "{r} {a} {w}");
                for &t in &[0.0, 0.3, -7.0, 1e10] {
                    match rl.steady_output(a, w, t) {
                        Ok(u) => assert!(
                            u.is_finite() && u.abs() <= a * (1.0 + 1e-12),
                            "{r} {a} {w} {t}: {u}"
                        ),
                        // only a phase w t that overflows is refused
                        Err(Error::InvalidParameter { ref name, .. })
                            if name == "t" && !(w * t).is_finite() => {}
                        Err(e) => panic!("{r} {a} {w} {t}: {e}"),
                    }
                }
            }
        }
    }
    // bad values are typed errors naming the parameter
    let rl = RateLimiter::new(1.0).unwrap();
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(RateLimiter::new(bad), Err(Error::InvalidParameter { ref name, .. }) if name == "rate")
        );
        assert!(
            matches!(rl.describing_function(bad, 1.0), Err(Error::InvalidParameter { ref name, .. }) if name == "amplitude")
        );
        assert!(
            matches!(rl.describing_function(1.0, bad), Err(Error::InvalidParameter { ref name, .. }) if name == "w")
        );
        assert!(rl.describing_function_by_integration(bad, 1.0).is_err());
    }
    assert!(
        matches!(rl.steady_output(1.0, 1.0, f64::NAN), Err(Error::InvalidParameter { ref name, .. }) if name == "t")
    );
    assert!(
        matches!(rl.steady_output(1.0, 1e300, 1e300), Err(Error::InvalidParameter { ref name, .. }) if name == "t")
    );
    assert!(rl.harmonics(2.0, 1.0, 0).is_err());
    assert!(rl.harmonics(2.0, 1.0, usize::MAX).is_err());
    // a public field set by hand is checked too
    let hand = RateLimiter { rate: -1.0 };
    assert!(hand.describing_function(1.0, 1.0).is_err());
    // onset amplitude is total
    assert!(rl.onset_amplitude(0.0).is_infinite() && rl.onset_amplitude(f64::NAN).is_infinite());
    assert!(rl.onset_amplitude(f64::INFINITY).abs() < f64::MIN_POSITIVE);
}

/// `(b_k, a_k)` of `u(t)` by the midpoint rule on `n` points of a period (the waveform is continuous
/// with kinks, so the error is O(1/n^2)).
fn fourier_by_sampling(rl: &RateLimiter, a: f64, w: f64, k: usize, n: usize) -> (f64, f64) {
    let (mut b, mut c) = (0.0, 0.0);
    for i in 0..n {
        let th = 2.0 * PI * (i as f64 + 0.5) / n as f64;
        let u = rl.steady_output(a, w, th / w).unwrap();
        b += u * (k as f64 * th).sin();
        c += u * (k as f64 * th).cos();
    }
    (2.0 * b / n as f64, 2.0 * c / n as f64)
}

#[test]
fn harmonics_and_waveform_agree_with_each_other() {
    let rl = RateLimiter::new(1.0).unwrap();
    let w = 2.0;
    for &rho in &[0.1, 0.5, RHO_TRIANGLE, 0.6, 0.8, 0.95, 0.999] {
        let a = amplitude_for(rl.rate, w, rho);
        let h = rl.harmonics(a, w, 9).unwrap();
        let n = rl.describing_function(a, w).unwrap();
        assert!((h[0] - a * n.norm()).abs() < 1e-13 * a, "{rho}");
        for k in 1..=9 {
            let (b, c) = fourier_by_sampling(&rl, a, w, k, 40_000);
            let amp = b.hypot(c);
            assert!(
                (amp - h[k - 1]).abs() < 1e-7 * a,
                "rho {rho} k {k}: {amp} vs {}",
                h[k - 1]
            );
            if k == 1 {
                // the phase too: the waveform's fundamental is N A
                assert!((Complex64::new(b, c) / a - n).norm() < 1e-7, "{rho}");
            }
            if k % 2 == 0 {
                assert!(h[k - 1].abs() < f64::MIN_POSITIVE);
            }
        }
    }
}

#[test]
fn steady_output_respects_the_rate_and_tracks_where_it_can() {
    let rl = RateLimiter::new(1.5).unwrap();
    let w = 0.7;
    for &rho in &[0.2, 0.55, 0.9] {
        let a = amplitude_for(rl.rate, w, rho);
        let period = 2.0 * PI / w;
        let n = 4000;
        let dt = period / n as f64;
        let mut prev = rl.steady_output(a, w, 0.0).unwrap();
        for i in 1..=n {
            let t = i as f64 * dt;
            let u = rl.steady_output(a, w, t).unwrap();
            assert!(
                (u - prev).abs() <= rl.rate * dt * (1.0 + 1e-9),
                "rho {rho} t {t}"
            );
            // never beyond the input's range
            assert!(u.abs() <= a * (1.0 + 1e-12));
            prev = u;
        }
        // periodic: the end of the period meets the start (continuity across the wrap)
        let u0 = rl.steady_output(a, w, 0.0).unwrap();
        assert!((rl.steady_output(a, w, period).unwrap() - u0).abs() < 1e-12 * a);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn gain_at_most_one_and_phase_a_lag(ln_rho in -12.0f64..1.0, rate in 0.01f64..100.0, w in 0.01f64..100.0) {
        let rho = ln_rho.exp();
        let rl = RateLimiter::new(rate).unwrap();
        let n = rl.describing_function(amplitude_for(rate, w, rho), w).unwrap();
        prop_assert!(n.norm() <= 1.0 + 1e-14, "rho {} |N| {}", rho, n.norm());
        prop_assert!(n.im <= 1e-15, "rho {} N {}", rho, n);
        prop_assert!(n.re >= 0.0);
    }

    #[test]
    fn tends_to_one_continuously_as_rho_tends_to_one(ln_d in -25.0f64..-2.0) {
        // |N(1 - d) - 1| -> 0 with d; and the gain and the lag are monotone in rho there
        let d = ln_d.exp();
        let rl = RateLimiter::new(1.0).unwrap();
        let n = rl.describing_function(1.0 / (1.0 - d), 1.0).unwrap();
        prop_assert!((n - 1.0).norm() <= 2.0 * d, "d {} N {}", d, n);
        let n2 = rl.describing_function(1.0 / (1.0 - 2.0 * d), 1.0).unwrap();
        prop_assert!(n2.norm() <= n.norm() + 1e-15 && n2.arg() <= n.arg() + 1e-15);
    }

    #[test]
    fn waveform_is_half_wave_antisymmetric(rho in 0.01f64..1.3, t in -50.0f64..50.0, w in 0.1f64..10.0) {
        let rl = RateLimiter::new(1.0).unwrap();
        let a = amplitude_for(1.0, w, rho);
        let u = rl.steady_output(a, w, t).unwrap();
        let v = rl.steady_output(a, w, t + PI / w).unwrap();
        prop_assert!((u + v).abs() <= 1e-11 * a, "rho {} t {}: {} {}", rho, t, u, v);
    }

    #[test]
    fn depends_only_on_rho(rho in 0.01f64..1.3, ln_s in -30.0f64..30.0, w in 0.1f64..10.0) {
        // scale A by s and w by 1/s: A w fixed, N unchanged
        let s = ln_s.exp();
        let rl = RateLimiter::new(2.0).unwrap();
        let a = amplitude_for(2.0, w, rho);
        let n = rl.describing_function(a, w).unwrap();
        let m = rl.describing_function(a * s, w / s).unwrap();
        prop_assert!((n - m).norm() < 1e-12, "rho {} s {}: {} {}", rho, s, n, m);
    }

    #[test]
    fn monotone_in_rho(r1 in 0.001f64..1.2, r2 in 0.001f64..1.2) {
        // more rate (larger rho) never lowers the gain nor increases the lag
        let (lo, hi) = if r1 < r2 { (r1, r2) } else { (r2, r1) };
        let rl = RateLimiter::new(1.0).unwrap();
        let nlo = rl.describing_function(1.0 / lo, 1.0).unwrap();
        let nhi = rl.describing_function(1.0 / hi, 1.0).unwrap();
        prop_assert!(nhi.norm() >= nlo.norm() - 1e-15 && nhi.arg() >= nlo.arg() - 1e-15);
    }
}
