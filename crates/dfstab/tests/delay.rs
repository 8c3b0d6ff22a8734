//! The exact linear numerics of a delay (issue 23) against closed forms derived here, against the
//! exact polynomial path at `tau = 0` (bit for bit where the two compute the same thing), and the
//! refusal of bad input.
#![allow(clippy::float_cmp)] // exact values are intended: bit-for-bit identity with the undelayed path

use std::f64::consts::{FRAC_PI_2, PI};

use dfstab::delay::{DelayLoop, DelayMargin, DelayedTf, Direction, GainSweep};
use dfstab::feedback::Loop;
use dfstab::linear::{self, LoopParams};
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::vehicle::Vehicle;
use dfstab::Error;

/// `k e^{-s tau}/(T s + 1)`: `A = T s + 1`, `B0 = 0`, `B1 = 1`.
fn first_order(t: f64, tau: f64) -> DelayLoop {
    DelayLoop::new(
        Poly::new(vec![1.0, t]),
        Poly::default(),
        Poly::constant(1.0),
        tau,
    )
    .unwrap()
}

/// `k e^{-s tau}/s`.
fn integrator(tau: f64) -> DelayLoop {
    DelayLoop::new(
        Poly::new(vec![0.0, 1.0]),
        Poly::default(),
        Poly::constant(1.0),
        tau,
    )
    .unwrap()
}

/// Bisection to the last bit on a bracket `[a, b]` where `f` changes sign.
fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa = f(a);
    assert!(fa * f(b) < 0.0, "no sign change in [{a}, {b}]");
    for _ in 0..2000 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if (f(m) > 0.0) == (fa > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// The right-half-plane count of every segment of a sweep.
fn counts(sweep: &GainSweep) -> Vec<usize> {
    sweep.segments.iter().map(|s| s.rhp_roots).collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn first_order_plant_with_delay_is_stable_exactly_between_minus_one_and_k_star() {
    // T s + 1 + k e^{-s tau} = 0 at s = jw (w > 0): k e^{-j w tau} = -(1 + j T w), so
    // k = |1 + j T w| (k > 0) and w tau = pi - atan(T w) (the smallest w > 0): the first crossing
    // w* solves w tau + atan(T w) = pi on (0, pi/tau), k* = sqrt(1 + T^2 w*^2). At s = 0,
    // 1 + k = 0: the real root crosses at k = -1. Stable (all roots left at k = 0) in between.
    for (t, tau) in [(1.0, 1.0), (1.0, 0.1), (0.2, 1.5), (5.0, 0.02), (1.0, 1e-3)] {
        let w_star = bisect(|w| w * tau + (t * w).atan() - PI, 1e-12, PI / tau);
        let k_star = (1.0 + t * t * w_star * w_star).sqrt();
        let sweep = first_order(t, tau).gain_sweep(-5.0, k_star + 3.0).unwrap();
        assert_eq!(sweep.stable.len(), 1, "T {t} tau {tau}: {sweep:?}");
        let iv = sweep.stable[0];
        assert!(rel(iv.lo, -1.0) < 1e-14, "T {t} tau {tau}: {iv:?}");
        let hi = iv.hi.unwrap();
        assert!(rel(hi, k_star) < 1e-12, "T {t} tau {tau}: {hi} vs {k_star}");
        let c = sweep
            .crossings
            .iter()
            .find(|c| c.crossing.w > 0.0 && c.crossing.a1 > 0.0)
            .unwrap();
        assert!(
            rel(c.crossing.w, w_star) < 1e-12,
            "T {t} tau {tau}: {} vs {w_star}",
            c.crossing.w
        );
        assert_eq!(c.direction, Direction::Entering);
        assert_eq!(c.count_change, 2);
        // Just below -1 one real root is unstable.
        let below = sweep.segments.iter().find(|s| s.hi == iv.lo).unwrap();
        assert_eq!(below.rhp_roots, 1);
    }
}

#[test]
fn integrator_with_delay_has_the_closed_form_boundary_and_delay_margin() {
    // s + k e^{-s tau}: a crossing at s = jw needs |k| = w and -w tau = arg(-jw/k): for k > 0,
    // w = k and k tau = pi/2 (+ 2 pi m): stable for 0 < k < pi/(2 tau). The delay margin of
    // k/s without delay is tau* = pi/(2 k).
    for tau in [0.01, 0.5, 2.0] {
        let sweep = integrator(tau).gain_sweep(0.0, 10.0 / tau).unwrap();
        assert_eq!(sweep.stable.len(), 1, "{sweep:?}");
        assert_eq!(sweep.stable[0].lo, 0.0);
        assert!(rel(sweep.stable[0].hi.unwrap(), FRAC_PI_2 / tau) < 1e-13);
        // Every crossing with k < 10/tau: k tau = pi/2 + 2 pi m, each entering.
        let ks: Vec<f64> = sweep
            .crossings
            .iter()
            .map(|c| c.crossing.a1 * tau)
            .collect();
        assert_eq!(ks.len(), 2, "{ks:?}");
        for (m, kt) in ks.iter().enumerate() {
            assert!(rel(*kt, FRAC_PI_2 + 2.0 * PI * m as f64) < 1e-13, "{ks:?}");
        }
        assert!(sweep
            .crossings
            .iter()
            .all(|c| c.direction == Direction::Entering));
        assert_eq!(counts(&sweep), vec![0, 2, 4]);
    }
    for (k, tau0) in [(2.0, 0.0), (0.5, 0.0), (3.0, 0.1), (1.0, 1.2)] {
        let m = integrator(tau0).delay_margin(k).unwrap();
        let DelayMargin::Extra { delay, w } = m.margin else {
            panic!("{m:?}")
        };
        assert!(rel(delay, FRAC_PI_2 / k - tau0) < 1e-13, "{m:?}");
        assert!(rel(w, k) < 1e-14);
        assert_eq!(m.crossovers.len(), 1);
        assert_eq!(m.crossovers[0].direction, Direction::Entering);
        assert!(rel(m.crossovers[0].period, 2.0 * PI / k) < 1e-14);
    }
    // Beyond the margin the loop is unstable.
    let m = integrator(1.0).delay_margin(2.0).unwrap();
    assert_eq!(m.margin, DelayMargin::Unstable { rhp_roots: 2 });
}

#[test]
fn first_order_plant_has_the_closed_form_delay_margin() {
    // 1 + k e^{-s tau}/(s + 1): |k| = |1 + j w| at w_c = sqrt(k^2 - 1) (k > 1); there
    // arg(L) = -atan(w_c) - w_c tau, PM = pi - atan(w_c) - w_c tau0, tau* = PM / w_c.
    for (k, tau0) in [(2.0, 0.0), (1.5, 0.0), (5.0, 0.2), (1.0001, 0.0)] {
        let wc = (k * k - 1.0_f64).sqrt();
        let m = first_order(1.0, tau0).delay_margin(k).unwrap();
        let DelayMargin::Extra { delay, w } = m.margin else {
            panic!("{m:?}")
        };
        assert!(rel(w, wc) < 1e-12, "{w} {wc}");
        let want = (PI - wc.atan()) / wc - tau0;
        assert!(rel(delay, want) < 1e-12, "k {k}: {delay} vs {want}");
    }
    // |k| < 1: |L| < 1 everywhere, stable for every delay.
    let m = first_order(1.0, 0.3).delay_margin(0.7).unwrap();
    assert_eq!(m.margin, DelayMargin::Unlimited);
    assert!(m.crossovers.is_empty());
    // k < -1: a real root in the right half-plane already.
    let m = first_order(1.0, 0.3).delay_margin(-1.5).unwrap();
    assert_eq!(m.margin, DelayMargin::Unstable { rhp_roots: 1 });
}

/// The paper's linear loop at `a0 = 10`, `wn = 2`, `xi = 0.4` (stable for 4.76 < a1 < 18.37
/// without delay).
fn paper(a0: f64, tau: f64) -> (Tf, LoopParams, DelayLoop) {
    let plant = Vehicle::max_q().plant().unwrap();
    let p = LoopParams::new(0.4, 2.0, a0).unwrap();
    let d = DelayLoop::lester(&plant, &p, tau).unwrap();
    (plant, p, d)
}

#[test]
fn delay_margin_is_the_phase_margin_over_the_crossover_frequency() {
    // The phase margin from the exact crossover, found here by bisection on |L(jw)| = 1 with the
    // transfer function of `linear` (the open loop E G at tau = 0) over a fine grid, and by
    // `linear::margins` (its own grid and bisection): PM / w_c is the delay margin to 1e-12, at
    // every crossover, and the smallest of them is the margin.
    let (plant, p, d) = paper(10.0, 0.0);
    let mut checked = 0;
    for a1 in [6.0, 8.0, 12.0, 16.0] {
        let l = linear::linear_open_loop(&plant, &p, a1);
        let f = l.factored();
        let lm = |w: f64| l.mag(w).ln();
        let ws = linear::log_grid(1e-3, 1e3, 20_000).unwrap();
        let mut exact = Vec::new();
        for win in ws.windows(2) {
            if lm(win[0]) * lm(win[1]) < 0.0 {
                let w = bisect(lm, win[0], win[1]);
                let pm = (PI + f.phase(w)).rem_euclid(2.0 * PI);
                exact.push((w, pm));
            }
        }
        let m = d.delay_margin(a1).unwrap();
        assert_eq!(m.rhp_roots, 0, "a1 {a1}");
        assert_eq!(m.crossovers.len(), exact.len(), "a1 {a1}: {m:?} {exact:?}");
        for (c, (w, pm)) in m.crossovers.iter().zip(&exact) {
            assert!(rel(c.w, *w) < 1e-13, "a1 {a1}: {} vs {w}", c.w);
            assert!(
                rel(c.extra_delay, pm / w) < 1e-12,
                "a1 {a1}: {} vs {}",
                c.extra_delay,
                pm / w
            );
            checked += 1;
        }
        let best = exact
            .iter()
            .map(|(w, pm)| pm / w)
            .fold(f64::INFINITY, f64::min);
        let DelayMargin::Extra { delay, .. } = m.margin else {
            panic!("{m:?}")
        };
        assert!(rel(delay, best) < 1e-12);
        // linear::margins' phase margins (degrees) at its crossovers.
        let lin = linear::margins(&plant, &p, a1, 1e-3, 1e3).unwrap();
        assert_eq!(lin.phase_margins.len(), m.crossovers.len());
        for ((w, pm_deg), c) in lin.phase_margins.iter().zip(&m.crossovers) {
            assert!(rel(*w, c.w) < 1e-12);
            assert!((pm_deg - c.phase_margin_deg).abs() < 1e-9, "{pm_deg} {c:?}");
        }
    }
    assert!(checked >= 4);
}

#[test]
fn delay_margin_with_a_delay_already_in_the_loop_is_the_remaining_delay() {
    // The total delay at which the root crosses does not depend on the delay already there.
    let (_, _, d0) = paper(10.0, 0.0);
    let m0 = d0.delay_margin(8.0).unwrap();
    let DelayMargin::Extra { delay: t0, .. } = m0.margin else {
        panic!()
    };
    for tau in [0.02, 0.1, 0.5 * t0, 0.99 * t0] {
        let m = d0.with_delay(tau).unwrap().delay_margin(8.0).unwrap();
        let DelayMargin::Extra { delay, .. } = m.margin else {
            panic!("{m:?}")
        };
        assert!((delay + tau - t0).abs() < 1e-12 * t0, "{tau}: {delay}");
    }
    // Just past it the loop has a pair of roots in the right half-plane, just before none.
    let d = d0.with_delay(t0 * (1.0 + 1e-6)).unwrap();
    assert_eq!(d.rhp_roots(8.0).unwrap(), 2);
    let d = d0.with_delay(t0 * (1.0 - 1e-6)).unwrap();
    assert_eq!(d.rhp_roots(8.0).unwrap(), 0);
}

#[test]
fn without_delay_the_stable_gains_are_the_exact_paths_bit_for_bit() {
    let plant = Vehicle::max_q().plant().unwrap();
    for xi in [0.2, 0.4, 0.7] {
        for wn in [1.0, 2.0, 5.0] {
            for a0 in [2.0, 10.0, 20.0, 40.0] {
                let p = LoopParams::new(xi, wn, a0).unwrap();
                let d = DelayLoop::lester(&plant, &p, 0.0).unwrap();
                let (p0, p1) = linear::char_poly_parts(&plant, &p);
                assert_eq!(d.undelayed_parts(), (p0, p1));
                let set = linear::stable_set(&plant, &p);
                let (stable, crossings) = d.stable_gains(1.0).unwrap();
                assert_eq!(stable, set.stable_a1);
                assert_eq!(crossings, set.crossings);
            }
        }
    }
    // The general loop: Loop::lester and Loop::siso, through Loop::char_poly_parts and
    // Loop::stable_gains.
    let v = Vehicle::max_q();
    let l = Loop::lester(&v, 10.0, 8.0, 0.4, 2.0, 90.0).unwrap();
    let p = LoopParams::new(0.4, 2.0, 10.0).unwrap();
    let d = DelayLoop::lester(&l.linear.tf, &p, 0.0).unwrap();
    assert_eq!(d.undelayed_parts(), l.char_poly_parts().unwrap());
    let g = l.stable_gains().unwrap();
    assert_eq!(d.stable_gains(1.0).unwrap(), (g.stable, g.crossings));
    let tf = Tf::new(
        Poly::new(vec![1.0, 0.5]),
        &Poly::new(vec![1.0, 1.0]) * &Poly::new(vec![4.0, 0.4, 1.0]),
    )
    .unwrap();
    let sat = Element::Static {
        element: StaticNonlinearity::Saturation {
            slope: 2.0,
            breakpoint: 1.0,
        },
    };
    let l = Loop::siso(&tf, sat, "k", 1.0).unwrap();
    let d = DelayLoop::from_affine(&l.affine(), &l.linearisation().unwrap(), 0.0).unwrap();
    assert_eq!(d.undelayed_parts(), l.char_poly_parts().unwrap());
    let g = l.stable_gains().unwrap();
    assert_eq!(d.stable_gains(1.0).unwrap(), (g.stable, g.crossings));
}

#[test]
fn without_delay_the_scan_agrees_with_the_exact_crossings() {
    // The certified scan at tau = 0 is a second method for the polynomial crossings: the same
    // gains to 1e-12, and the same stable intervals (the exact ones cut at the range's end).
    let plant = Vehicle::max_q().plant().unwrap();
    let mut compared = 0;
    for xi in [0.2, 0.4, 0.7, 1.2] {
        for wn in [1.0, 2.0, 3.0, 5.0, 8.0] {
            for a0 in [2.0, 10.0, 20.0, 40.0, 80.0] {
                let p = LoopParams::new(xi, wn, a0).unwrap();
                let d = DelayLoop::lester(&plant, &p, 0.0).unwrap();
                let k_max = 100.0;
                let sweep = d.gain_sweep(0.0, k_max).unwrap();
                let set = linear::stable_set(&plant, &p);
                let exact: Vec<_> = set
                    .crossings
                    .iter()
                    .filter(|c| c.a1 < k_max && c.w.is_finite())
                    .collect();
                assert_eq!(
                    sweep.crossings.len(),
                    exact.len(),
                    "{p:?}: {sweep:?} {set:?}"
                );
                for (c, e) in sweep.crossings.iter().zip(&exact) {
                    assert!(rel(c.crossing.a1, e.a1) < 1e-12, "{p:?}: {c:?} {e:?}");
                    assert!((c.crossing.w - e.w).abs() < 1e-12 * e.w.max(1.0), "{p:?}");
                    compared += 1;
                }
                let cut: Vec<_> = set
                    .stable_a1
                    .iter()
                    .filter(|iv| iv.lo < k_max)
                    .map(|iv| (iv.lo, iv.hi.map_or(k_max, |h| h.min(k_max))))
                    .collect();
                assert_eq!(sweep.stable.len(), cut.len(), "{p:?}");
                for (s, (lo, hi)) in sweep.stable.iter().zip(cut) {
                    assert!((s.lo - lo).abs() <= 1e-12 * lo.max(1.0));
                    assert!((s.hi.unwrap() - hi).abs() <= 1e-12 * hi);
                }
            }
        }
    }
    assert!(compared > 40, "{compared}");
}

#[test]
fn a_vanishing_delay_tends_to_the_undelayed_boundaries() {
    // The boundary moves by O(tau): at tau = 1e-10 it is the undelayed one to 1e-8.
    let (_, _, d) = paper(10.0, 1e-10);
    let sweep = d.gain_sweep(0.0, 30.0).unwrap();
    let (plant, p, _) = paper(10.0, 0.0);
    let set = linear::stable_set(&plant, &p);
    assert_eq!(sweep.stable.len(), 1);
    assert!(rel(sweep.stable[0].lo, set.stable_a1[0].lo) < 1e-8);
    assert!(rel(sweep.stable[0].hi.unwrap(), set.stable_a1[0].hi.unwrap()) < 1e-8);
}

#[test]
fn frequency_response_carries_the_delays_whole_phase() {
    let (plant, p, _) = paper(10.0, 0.0);
    let l = linear::linear_open_loop(&plant, &p, 8.0);
    let ws = linear::log_grid(1e-2, 1e2, 500).unwrap();
    // tau = 0: linear::gain_phase bit for bit.
    let d0 = DelayedTf::new(l.clone(), 0.0).unwrap();
    assert_eq!(d0.gain_phase(&ws), linear::gain_phase(&l, &ws));
    for &w in &ws {
        assert_eq!(d0.eval_jw(w), l.eval_jw(w));
    }
    let tau = 0.3;
    let d = DelayedTf::new(l.clone(), tau).unwrap();
    let f = d.factored();
    let gp = d.gain_phase(&ws);
    let mut prev = (ws[0], f.phase(ws[0]));
    for (g, &w) in gp.iter().zip(&ws) {
        let ph = f.phase(w);
        // The delay's lag w tau, exactly, on top of the rational part.
        assert!((ph - (l.factored().phase(w) - w * tau)).abs() < 1e-13 * (1.0 + ph.abs()));
        assert!((g.phase_deg - ph.to_degrees()).abs() < 1e-12 * (1.0 + g.phase_deg.abs()));
        assert_eq!(g.mag, l.mag(w));
        // The continuous phase is a branch of the argument of the value.
        let v = d.eval_jw(w);
        let diff = (ph - v.arg()).rem_euclid(2.0 * PI);
        assert!(diff.min(2.0 * PI - diff) < 1e-9, "w {w}");
        // No jump: the change from the previous frequency is the delay's plus a small rest.
        assert!(
            (ph - prev.1).abs() < 0.1 + tau * (w - prev.0),
            "jump at w {w}"
        );
        assert!((v.norm() - g.mag).abs() < 1e-12 * g.mag);
        assert!((f.eval_jw(w) - v).norm() < 1e-9 * v.norm());
        prev = (w, ph);
    }
    // Phase keeps falling past -180 deg many times (the delay), no wrapping.
    assert!(f.phase(100.0) < -10.0 * PI);
}

#[test]
fn phase_stays_continuous_through_an_unstable_complex_pole() {
    // L = (s + 2) e^{-0.2 s}/((s - 0.5)^2 + 4): the pole 0.5 + 2j makes the principal argument of
    // its factor jump by 2 pi at w = 2. Reference: the argument of L(jw) unwrapped along a grid
    // fine enough that no step changes it by more than 0.1 rad, from the same start.
    let tf = Tf::new(Poly::new(vec![2.0, 1.0]), Poly::new(vec![4.25, -1.0, 1.0])).unwrap();
    let d = DelayedTf::new(tf, 0.2).unwrap();
    let f = d.factored();
    let n = 40_000;
    let mut unwrapped = f.phase(0.0);
    let mut prev = d.eval_jw(0.0);
    for i in 1..=n {
        let w = 10.0 * i as f64 / n as f64;
        let v = d.eval_jw(w);
        let step = (v / prev).arg();
        assert!(step.abs() < 0.1);
        unwrapped += step;
        prev = v;
        assert!(
            (f.phase(w) - unwrapped).abs() < 1e-9,
            "w {w}: {} vs {unwrapped}",
            f.phase(w)
        );
    }
}

#[test]
fn bad_input_is_refused_with_the_parameter_named() {
    let name_of = |e: Error| match e {
        Error::InvalidParameter { name, .. } => name,
        other => panic!("not an invalid parameter: {other}"),
    };
    let a = Poly::new(vec![1.0, 1.0]);
    for tau in [-0.1, f64::NAN, f64::INFINITY, -0.0 - 1e-300] {
        let e = DelayLoop::new(a.clone(), Poly::default(), Poly::constant(1.0), tau).unwrap_err();
        assert_eq!(name_of(e), "delay");
        let tf = Tf::new(Poly::constant(1.0), a.clone()).unwrap();
        assert_eq!(name_of(DelayedTf::new(tf, tau).unwrap_err()), "delay");
        assert_eq!(
            name_of(first_order(1.0, 0.1).with_delay(tau).unwrap_err()),
            "delay"
        );
    }
    // A delay on a loop with a direct feedthrough (neutral type) and an improper loop.
    let e = DelayLoop::new(a.clone(), Poly::default(), Poly::new(vec![0.0, 2.0]), 0.1).unwrap_err();
    assert!(e.to_string().contains("neutral"), "{e}");
    assert_eq!(name_of(e), "delay");
    let e = DelayLoop::new(
        a.clone(),
        Poly::new(vec![0.0, 0.0, 1.0]),
        Poly::default(),
        0.0,
    )
    .unwrap_err();
    assert_eq!(name_of(e), "num");
    let e = DelayLoop::new(a.clone(), Poly::new(vec![f64::NAN]), Poly::default(), 0.0).unwrap_err();
    assert_eq!(name_of(e), "num");
    let e = DelayLoop::new(Poly::constant(2.0), Poly::default(), Poly::default(), 0.0).unwrap_err();
    assert_eq!(name_of(e), "den");
    // Bounds that make the search unbounded or empty.
    let q = first_order(1.0, 0.5);
    for (lo, hi, name) in [
        (0.0, f64::INFINITY, "gain-max"),
        (f64::NEG_INFINITY, 1.0, "gain-min"),
        (0.0, f64::NAN, "gain-max"),
        (2.0, 1.0, "gain-max"),
        (0.0, 1e300, "gain-max"),
        (0.0, 1e12, "gain-max"),
    ] {
        let e = q.gain_sweep(lo, hi).unwrap_err();
        assert_eq!(name_of(e), name, "[{lo}, {hi}]");
    }
    assert_eq!(name_of(q.rhp_roots(f64::NAN).unwrap_err()), "gain");
    assert_eq!(name_of(q.delay_margin(f64::INFINITY).unwrap_err()), "gain");
    assert_eq!(
        name_of(q.rightmost_roots(1.0, f64::NAN).unwrap_err()),
        "sigma-min"
    );
    assert_eq!(
        name_of(q.rightmost_roots(1.0, -1e6).unwrap_err()),
        "sigma-min"
    );
    // A polynomial loop with a direct feedthrough has no delay scan (the exact path serves it).
    let p = DelayLoop::new(a, Poly::default(), Poly::new(vec![0.0, 2.0]), 0.0).unwrap();
    assert_eq!(name_of(p.gain_sweep(0.0, 1.0).unwrap_err()), "num");
    assert!(p.stable_gains(1.0).is_ok());
}

#[test]
fn a_root_on_the_axis_makes_the_count_an_error_not_a_number() {
    // s + 1 + k e^{-s}: at k = -1 a root sits at s = 0; at k = k* a pair sits at +-j w*.
    let q = first_order(1.0, 1.0);
    assert!(matches!(
        q.rhp_roots(-1.0),
        Err(Error::NoConvergence { .. })
    ));
    let k_star = q.gain_sweep(0.0, 3.0).unwrap().crossings[0].crossing.a1;
    assert!(q.rhp_roots(k_star).is_err());
    assert_eq!(q.rhp_roots(k_star * (1.0 - 1e-9)).unwrap(), 0);
    assert_eq!(q.rhp_roots(k_star * (1.0 + 1e-9)).unwrap(), 2);
}

/// Regressions found by `tests/delay_properties.rs` (each once failed, the reason beside it).
#[test]
fn regressions_from_the_property_tests() {
    // A with unstable complex roots (0.907 +- 1.303j): the tail's arg A was taken from
    // `Factored::phase`, which jumps by 2 pi at w = Im r for such a root: counts of 0 where the
    // polynomial has 2 unstable roots.
    let a = Poly::new(vec![
        8.911704634378221,
        12.906786073014974,
        2.131897906136833,
        1.1945341277576196,
        3.1425573459707117,
        1.0,
    ]);
    let b1 = Poly::new(vec![
        -1.961459440149126,
        0.045395293393670696,
        0.7617359838185352,
    ]);
    let q = DelayLoop::new(a.clone(), Poly::default(), b1.clone(), 0.0).unwrap();
    for k in [0.0, 1.0, 4.0, 4.6, 10.0] {
        let p = &a + &b1.scale(k);
        let want = p.roots().iter().filter(|r| r.re > 0.0).count();
        assert_eq!(q.rhp_roots(k).unwrap(), want, "k {k}");
    }
    assert!(q.gain_sweep(0.0, 19.85).is_ok());
    // A = s (s^2 + 0.04): at k = 0 a real root and a pair are on the axis together; the pair's
    // gain came out as 1e-18 (not grouped with the real root's -0) or was dropped by a residual
    // test scaled by the vanishing terms at k = 0.
    let q = DelayLoop::new(
        Poly::new(vec![0.0, 0.04, 0.0, 1.0]),
        Poly::default(),
        Poly::constant(1.6317771846041962),
        0.0,
    )
    .unwrap();
    let sweep = q.gain_sweep(-14.24445823281819, 14.24445823281819).unwrap();
    assert_eq!(sweep.crossings.len(), 2, "{sweep:?}");
    assert_eq!(counts(&sweep), vec![1, 2]);
    // The same pair on the axis at k = 0, with the range starting at 0: the crossing at 6e-17 is
    // at the range's end (a probe at 3e-17 had a root within rounding of the axis).
    let q = DelayLoop::new(
        &Poly::new(vec![2.239104430654599, 1.0]) * &Poly::new(vec![0.04, 0.0, 1.0]),
        Poly::default(),
        Poly::new(vec![0.0, -0.43151600976773924]),
        0.0,
    )
    .unwrap();
    let sweep = q.gain_sweep(0.0, 19.851232992926914).unwrap();
    assert!(sweep.crossings.is_empty(), "{sweep:?}");
    assert_eq!(sweep.segments[0].rhp_roots, 2);
    // s + 2.93 - 9.0 e^{-1.97 s}: 40 roots right of Re s = -1; the grid refinement once took
    // minutes and kept a copy of a root accurate to only 4e-9.
    let q = DelayLoop::new(
        Poly::new(vec![2.9288560692413212, 1.0]),
        Poly::default(),
        Poly::constant(-1.102090111538098),
        1.966234279039048,
    )
    .unwrap();
    let r = q.rightmost_roots(-8.174702946645892, -1.0).unwrap();
    assert_eq!(r.roots.len(), r.count);
    assert!(r.count >= 30);
    assert!(r
        .roots
        .iter()
        .all(|x| x.error <= 1e-13 * x.s.norm().max(1.0)));
}
