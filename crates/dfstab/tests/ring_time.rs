//! The ring's time domain (issue 24 items 2 and 4): a ring of several places runs as its chain
//! `P_0 > G_0 > ... > P_{m-1}` closed by `k G_{m-1}` (the chain driver's stages and events).
//! Tests: a ring of two saturations with `1/(s+1)` between them and `10/(s(s+2))` closing it,
//! against a fixed-step run of the ring written here (the settled peak and period), the
//! harmonic-balance cycle against the long run (the describing function's error, printed), and
//! its stability against runs from either side; a dead zone then a saturation, whose smaller
//! cycle is a threshold, against runs below and above it.

#[path = "ring_common/mod.rs"]
mod ring_common;

use dfstab::balance::Stability;
use dfstab::feedback::Loop;
use dfstab::ode::Tolerances;
use dfstab::time::measure::Outcome;
use dfstab::time::sim::{simulate, TimeSimResult, TimeSimSettings};
use ring_common::*;

/// A run of the ring's loop from rest but for `e0` (the closing link's output), `t_end` s.
fn run(l: &Loop, e0: f64, t_end: f64) -> TimeSimResult {
    let tl = l.simulation_loop().unwrap();
    let mut x = vec![0.0; tl.state_len()];
    let j = (0..tl.order()).find(|&j| tl.linear.c[j] != 0.0).unwrap();
    x[j] = 1.0;
    let e1 = tl.error_signal(&x);
    x[j] = e0 / e1;
    assert!((tl.error_signal(&x) - e0).abs() < 1e-12);
    let s = TimeSimSettings {
        tolerances: Tolerances::new(1e-11, 1e-13),
        ..TimeSimSettings::default()
    };
    simulate(&tl, &x, t_end, &s).unwrap().result
}

/// The ring in a fixed-step classical RK4 run (`dt` s) from `e0` (states: `x` the output of
/// `1/(s+1)`, `y`, `v = y'` of `k/(s(s+2))`; `e0 = -y`): the largest `|e0|` over the last 30 s
/// of `t_end` and the mean period between the upward zero crossings of `e0` there (linear
/// interpolation).
fn rk4_ring(
    f0: impl Fn(f64) -> f64,
    f1: impl Fn(f64) -> f64,
    k: f64,
    e0: f64,
    t_end: f64,
    dt: f64,
) -> (f64, f64) {
    let rhs = |s: [f64; 3]| [-s[0] + f0(-s[1]), s[2], -2.0 * s[2] + k * f1(s[0])];
    let add =
        |a: [f64; 3], b: [f64; 3], h: f64| [a[0] + h * b[0], a[1] + h * b[1], a[2] + h * b[2]];
    let n = (t_end / dt).round() as usize;
    let mut s = [0.0, -e0, 0.0];
    let (mut peak, mut ups): (f64, Vec<f64>) = (0.0, Vec::new());
    for i in 0..n {
        let (k1, e_before) = (rhs(s), -s[1]);
        let k2 = rhs(add(s, k1, 0.5 * dt));
        let k3 = rhs(add(s, k2, 0.5 * dt));
        let k4 = rhs(add(s, k3, dt));
        for (j, x) in s.iter_mut().enumerate() {
            *x += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        let t = (i + 1) as f64 * dt;
        if t > t_end - 30.0 {
            let e = -s[1];
            peak = peak.max(e.abs());
            if e_before < 0.0 && e >= 0.0 {
                ups.push(t - dt * e / (e - e_before));
            }
        }
    }
    let period = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
    (peak, period)
}

#[test]
fn two_saturations_around_a_ring_in_the_time_domain() {
    let (d1, d2, k) = (1.0, 0.5, 10.0);
    let l = Loop::from_ring(&ring(sat(d1), sat(d2)), "k", k).unwrap();
    let case = l.ring_case().unwrap();
    let hb = &case.cycles[0];
    assert_eq!(hb.cycle.stability, Stability::Stable);
    let a_hb = hb.cycle.sigma;
    // The closed form of tests/ring.rs: N1(A0) N2(N1(A0) A0/sqrt 3) k/6 = 1 at w = sqrt 2.
    let a1 = n_sat(d1, a_hb) * a_hb / 3f64.sqrt();
    assert!((n_sat(d1, a_hb) * n_sat(d2, a1) * k / 6.0 - 1.0).abs() < 1e-9);
    // Runs from a small start and from four times the cycle: one stable cycle.
    let t_end = 300.0;
    let small = run(&l, -0.05, t_end);
    let large = run(&l, -4.0 * a_hb, t_end);
    for r in [&small, &large] {
        assert_eq!(r.outcome, Outcome::LimitCycle, "{r:?}");
    }
    let (a_s, a_l) = (small.amplitude.unwrap(), large.amplitude.unwrap());
    let (w_s, w_l) = (small.w.unwrap(), large.w.unwrap());
    assert!((a_s - a_l).abs() < 1e-6 * a_s, "{a_s} vs {a_l}");
    assert!((w_s - w_l).abs() < 1e-6 * w_s, "{w_s} vs {w_l}");
    // Against the fixed-step run of the ring written here: peak and period.
    let (peak, period) = rk4_ring(
        |x| x.clamp(-d1, d1),
        |x| x.clamp(-d2, d2),
        k,
        -0.05,
        t_end,
        2.5e-4,
    );
    let p_lib = small.peak.unwrap();
    let t_lib = small.period.unwrap();
    eprintln!(
        "ring time domain vs RK4 (2.5e-4 s): peak {p_lib} vs {peak} ({:e}), period {t_lib} vs {period} ({:e})",
        p_lib / peak - 1.0,
        t_lib / period - 1.0
    );
    assert!((p_lib / peak - 1.0).abs() < 1e-7, "peak {p_lib} vs {peak}");
    assert!(
        (t_lib / period - 1.0).abs() < 1e-7,
        "period {t_lib} vs {period}"
    );
    // The describing function's error on this ring (its fundamental amplitude and frequency).
    let (ea, ew) = (a_hb / a_s - 1.0, hb.cycle.w / w_s - 1.0);
    eprintln!(
        "harmonic balance vs the run: amplitude {a_hb} vs {a_s} ({ea:+e}), w {} vs {w_s} ({ew:+e})",
        hb.cycle.w
    );
    assert!(ea.abs() < 0.05 && ew.abs() < 0.05, "{ea} {ew}");
}

#[test]
fn a_dead_zone_then_a_saturation_has_its_threshold_in_the_time_domain() {
    // The ring's harmonic balance: a smaller unstable cycle (the threshold) and a larger stable
    // one. Runs from below the threshold come to rest in the dead band; from above, they settle
    // on the larger cycle.
    let l = Loop::from_ring(&ring(dead_zone(0.5), sat(1.0)), "k", 10.0).unwrap();
    let case = l.ring_case().unwrap();
    assert_eq!(case.cycles.len(), 2);
    let (lo, hi) = (&case.cycles[0], &case.cycles[1]);
    assert_eq!(lo.cycle.stability, Stability::Unstable);
    assert_eq!(hi.cycle.stability, Stability::Stable);
    let below = run(&l, -0.7 * lo.cycle.sigma, 200.0);
    assert_eq!(below.outcome, Outcome::Equilibrium, "{below:?}");
    let above = run(&l, -1.5 * lo.cycle.sigma, 300.0);
    assert_eq!(above.outcome, Outcome::LimitCycle, "{above:?}");
    let a = above.amplitude.unwrap();
    eprintln!(
        "dead zone then saturation: the stable cycle {} (harmonic balance) vs {a} (run), {:+e}",
        hi.cycle.sigma,
        hi.cycle.sigma / a - 1.0
    );
    assert!((a - hi.cycle.sigma).abs() < 0.1 * hi.cycle.sigma);
}
