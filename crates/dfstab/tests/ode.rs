//! Tests of the DOP853 integrator and of event location (`dfstab::ode`).

// Exact comparisons are what these tests check: steps land on t_end exactly, resets put the
// engine exactly on the stop, and repeated runs must be bit-identical.
#![allow(clippy::float_cmp)]

use dfstab::ode::{
    locate_first_event, DenseStep, Direction, Dop853, EventSettings, OdeSettings, OdeSystem, Sense,
    Tolerances,
};
use proptest::prelude::*;

/// Harmonic oscillator y'' = -y with y(0) = 0, y'(0) = 1: y = sin t.
fn oscillator(_t: f64, y: &[f64; 2]) -> [f64; 2] {
    [y[1], -y[0]]
}

/// Integrates to `t_end` with fixed steps `h` (h_max = h_min-ish: huge tolerance so nothing is
/// rejected, h_init = h_max = h).
fn fixed_step_error(h: f64, t_end: f64) -> f64 {
    let settings = OdeSettings {
        tolerances: Tolerances::new(1e-3, 1e3),
        h_init: h,
        h_max: h,
        ..OdeSettings::default()
    };
    let mut ode = Dop853::new(&oscillator, 0.0, [0.0, 1.0], settings).unwrap();
    while ode.t() < t_end {
        ode.step(&oscillator, t_end).unwrap();
    }
    (ode.y()[0] - t_end.sin())
        .abs()
        .max((ode.y()[1] - t_end.cos()).abs())
}

#[test]
fn order_of_convergence_is_eight() {
    // Global error of an order-p method scales like h^p.
    let t_end = 4.0;
    let e1 = fixed_step_error(0.4, t_end);
    let e2 = fixed_step_error(0.2, t_end);
    let e3 = fixed_step_error(0.1, t_end);
    let p1 = (e1 / e2).log2();
    let p2 = (e2 / e3).log2();
    println!("errors {e1:e} {e2:e} {e3:e}, orders {p1} {p2}");
    assert!((p1 - 8.0).abs() < 0.6, "observed order {p1}");
    assert!((p2 - 8.0).abs() < 0.6, "observed order {p2}");
}

/// Non-autonomous scalar problem y' = cos(t) y, y = exp(sin t): checks the c_i nodes too.
fn nonautonomous(t: f64, y: &[f64; 1]) -> [f64; 1] {
    [t.cos() * y[0]]
}

#[test]
fn order_of_convergence_nonautonomous() {
    let run = |h: f64| {
        let s = OdeSettings {
            tolerances: Tolerances::new(1e-3, 1e3),
            h_init: h,
            h_max: h,
            ..OdeSettings::default()
        };
        let mut ode = Dop853::new(&nonautonomous, 0.0, [1.0], s).unwrap();
        while ode.t() < 3.0 {
            ode.step(&nonautonomous, 3.0).unwrap();
        }
        (ode.y()[0] - 3.0f64.sin().exp()).abs()
    };
    let (e1, e2) = (run(0.3), run(0.15));
    let p = (e1 / e2).log2();
    println!("nonautonomous errors {e1:e} {e2:e} order {p}");
    assert!((p - 8.0).abs() < 0.7, "observed order {p}");
}

#[test]
fn dense_output_is_order_seven_between_steps() {
    // The local interpolation error over one step of length h scales like h^8 (order-7 dense output).
    let local = |h: f64| {
        let s = OdeSettings {
            tolerances: Tolerances::new(1e-3, 1e3),
            h_init: h,
            h_max: h,
            ..OdeSettings::default()
        };
        let t0: f64 = 0.3;
        let y0 = [t0.sin(), t0.cos()];
        let mut ode = Dop853::new(&oscillator, t0, y0, s).unwrap();
        let st = ode.step(&oscillator, 10.0).unwrap();
        let mut worst: f64 = 0.0;
        for k in 1..20 {
            let t = st.t0 + st.h() * k as f64 / 20.0;
            let y = st.eval(t);
            worst = worst
                .max((y[0] - t.sin()).abs())
                .max((y[1] - t.cos()).abs());
        }
        worst
    };
    let (e1, e2) = (local(0.8), local(0.4));
    let p = (e1 / e2).log2();
    println!("dense local errors {e1:e} {e2:e} slope {p}");
    assert!(p > 7.3 && p < 9.0, "dense-output local error slope {p}");
}

#[test]
fn dense_output_accuracy_at_tight_tolerance() {
    let s = OdeSettings {
        tolerances: Tolerances::new(1e-12, 1e-14),
        ..OdeSettings::default()
    };
    let mut ode = Dop853::new(&oscillator, 0.0, [0.0, 1.0], s).unwrap();
    let mut worst: f64 = 0.0;
    let mut steps = 0;
    while ode.t() < 20.0 {
        let st = ode.step(&oscillator, 20.0).unwrap();
        steps += 1;
        assert_eq!(st.eval(st.t0), st.y0);
        for k in 0..=10 {
            let t = st.t0 + st.h() * k as f64 / 10.0;
            let y = st.eval(t);
            worst = worst.max((y[0] - t.sin()).abs());
        }
    }
    println!("worst dense error {worst:e} in {steps} steps");
    assert!(worst < 2e-11, "worst dense error {worst:e}");
    assert_eq!(ode.t(), 20.0);
}

#[test]
fn exponential_decay_closed_form() {
    let lambda = -3.0;
    let f = move |_t: f64, y: &[f64; 1]| [lambda * y[0]];
    let s = OdeSettings {
        tolerances: Tolerances::new(1e-11, 1e-16),
        ..OdeSettings::default()
    };
    let mut ode = Dop853::new(&f, 0.0, [2.0], s).unwrap();
    while ode.t() < 5.0 {
        ode.step(&f, 5.0).unwrap();
    }
    let exact = 2.0 * (lambda * 5.0f64).exp();
    let rel = (ode.y()[0] - exact).abs() / exact;
    assert!(rel < 1e-9, "relative error {rel:e}");
}

#[test]
fn bad_settings_are_errors_naming_the_field() {
    let bad = OdeSettings {
        tolerances: Tolerances::new(-1.0, 1e-12),
        ..OdeSettings::default()
    };
    let e = Dop853::new(&oscillator, 0.0, [0.0, 1.0], bad).unwrap_err();
    assert!(e.to_string().contains("rtol"), "{e}");
    let bad = OdeSettings {
        safety: 1.5,
        ..OdeSettings::default()
    };
    let e = Dop853::new(&oscillator, 0.0, [0.0, 1.0], bad).unwrap_err();
    assert!(e.to_string().contains("safety"), "{e}");
    for g in [1.0, 0.5, f64::NAN, f64::INFINITY] {
        let bad = OdeSettings {
            max_growth: g,
            ..OdeSettings::default()
        };
        let e = Dop853::new(&oscillator, 0.0, [0.0, 1.0], bad).unwrap_err();
        assert!(e.to_string().contains("max_growth"), "{g}: {e}");
    }
    let e = Dop853::new(&oscillator, 0.0, [f64::NAN, 1.0], OdeSettings::default()).unwrap_err();
    assert!(e.to_string().contains("y0[0]"), "{e}");
    let mut ode = Dop853::new(&oscillator, 1.0, [0.0, 1.0], OdeSettings::default()).unwrap();
    assert!(ode.step(&oscillator, 0.5).is_err());
}

/// `max_growth` bounds every accepted step by that factor times the one before (here from a
/// tiny first step, so the limit is what binds), and a looser limit grows the steps faster.
#[test]
fn max_growth_bounds_the_ratio_of_successive_steps() {
    let lambda = -0.5;
    let f = move |_t: f64, y: &[f64; 1]| [lambda * y[0]];
    let run = |g: f64| {
        let s = OdeSettings {
            h_init: 1e-6,
            max_growth: g,
            ..OdeSettings::default()
        };
        let mut ode = Dop853::new(&f, 0.0, [1.0], s).unwrap();
        let mut hs = Vec::new();
        while ode.t() < 10.0 {
            hs.push(ode.step(&f, 10.0).unwrap().h());
        }
        (hs, ode.y()[0])
    };
    let (tight, y_tight) = run(1.05);
    // The last step lands on t_end and may be shortened; every other one grows by at most 1.05.
    let worst = tight[..tight.len() - 1]
        .windows(2)
        .map(|w| w[1] / w[0])
        .fold(0.0f64, f64::max);
    assert!(worst <= 1.05 * (1.0 + 1e-12), "largest ratio {worst}");
    assert!(worst > 1.04, "the limit never bound: largest ratio {worst}");
    let (loose, y_loose) = run(10.0);
    assert!(
        loose.len() < tight.len(),
        "{} vs {}",
        loose.len(),
        tight.len()
    );
    // Both reach the closed form.
    let exact = (lambda * 10.0f64).exp();
    for y in [y_tight, y_loose] {
        assert!((y - exact).abs() < 1e-9 * exact, "{y} vs {exact}");
    }
}

#[test]
fn max_steps_is_an_error_not_a_hang() {
    let s = OdeSettings {
        max_steps: 5,
        h_max: 0.01,
        ..OdeSettings::default()
    };
    let mut ode = Dop853::new(&oscillator, 0.0, [0.0, 1.0], s).unwrap();
    let mut result = Ok(());
    for _ in 0..10 {
        if let Err(e) = ode.step(&oscillator, 100.0) {
            result = Err(e);
            break;
        }
    }
    let e = result.unwrap_err();
    assert!(e.to_string().contains("max_steps"), "{e}");
}

/// Bouncing ball: x'' = -g, impact at x = 0 reverses the velocity with restitution e.
struct Ball {
    g: f64,
}

impl OdeSystem<2> for Ball {
    fn rhs(&self, _t: f64, y: &[f64; 2]) -> [f64; 2] {
        [y[1], -self.g]
    }
}

#[test]
fn bouncing_ball_impact_times_closed_form() {
    let ball = Ball { g: 9.81 };
    let e = 0.8;
    let (x0, v0) = (1.0, 0.0);
    let s = OdeSettings {
        tolerances: Tolerances::new(1e-12, 1e-14),
        ..OdeSettings::default()
    };
    let ev = EventSettings::default();
    let mut ode = Dop853::new(&ball, 0.0, [x0, v0], s).unwrap();
    let mut impacts = Vec::new();
    let t_end = 4.0;
    while ode.t() < t_end && impacts.len() < 12 {
        let st = ode.step(&ball, t_end).unwrap();
        if let Some(hit) = locate_first_event(&st, &[Direction::Falling], |_, _, y| y[0], &ev) {
            assert_eq!(hit.crossing, Sense::Falling);
            let y = st.eval(hit.t);
            impacts.push(hit.t);
            // Reset exactly onto the surface: x = 0, the next step starts with g = 0.
            ode.restart(&ball, hit.t, [0.0, -e * y[1]]).unwrap();
        }
    }
    // Closed form: first fall sqrt(2 x0/g); impact speed v1 = sqrt(2 g x0); each flight 2 e^k v1/g.
    let t1 = (2.0 * x0 / ball.g).sqrt();
    let v1 = (2.0 * ball.g * x0).sqrt();
    let mut exact = vec![t1];
    let mut v = v1;
    while exact.len() < impacts.len() {
        v *= e;
        let last = *exact.last().unwrap();
        exact.push(last + 2.0 * v / ball.g);
    }
    assert!(impacts.len() >= 8, "found {} impacts", impacts.len());
    let worst = impacts
        .iter()
        .zip(&exact)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f64, f64::max);
    println!(
        "bouncing ball: {} impacts, worst time error {worst:e}",
        impacts.len()
    );
    assert!(worst < 1e-10, "worst impact-time error {worst:e}");
}

#[test]
fn zero_at_start_after_reset_neither_retriggers_nor_hides_next_crossing() {
    // g = sin(t) - like function: y' = [cos t]; y(0) = 0 exactly. g(y) = y crosses zero again at pi.
    // Start exactly at zero, rising: with filter Either, the start must not count, and the falling
    // crossing at pi inside the same (long) step must be found.
    let f = |t: f64, _y: &[f64; 1]| [t.cos()];
    let s = OdeSettings {
        tolerances: Tolerances::new(1e-12, 1e-14),
        h_init: 4.0,
        h_max: 4.0,
        ..OdeSettings::default()
    };
    let ev = EventSettings::default();
    let mut ode = Dop853::new(&f, 0.0, [0.0], s).unwrap();
    let mut hits = Vec::new();
    while ode.t() < 7.0 {
        let st = ode.step(&f, 7.0).unwrap();
        if let Some(hit) = locate_first_event(&st, &[Direction::Either], |_, _, y| y[0], &ev) {
            hits.push(hit);
            ode.restart(&f, hit.t, [0.0]).unwrap();
        }
    }
    assert_eq!(hits.len(), 2, "{hits:?}");
    assert_eq!(hits[0].crossing, Sense::Falling);
    assert!(
        (hits[0].t - std::f64::consts::PI).abs() < 1e-12,
        "{:?}",
        hits[0]
    );
    assert_eq!(hits[1].crossing, Sense::Rising);
    assert!(
        (hits[1].t - 2.0 * std::f64::consts::PI).abs() < 1e-12,
        "{:?}",
        hits[1]
    );
}

#[test]
fn zero_at_start_with_flat_start_uses_later_samples() {
    // g = y = t^3 - like start: y' = 3 t^2 - 1.5 t^... use y = t^3 (t - 1): zero at 0 with zero slope
    // and curvature, then negative, crossing rising at t = 1.
    let f = |t: f64, _y: &[f64; 1]| [4.0 * t * t * t - 3.0 * t * t];
    let s = OdeSettings {
        tolerances: Tolerances::new(1e-12, 1e-15),
        h_init: 2.0,
        h_max: 2.0,
        ..OdeSettings::default()
    };
    let mut ode = Dop853::new(&f, 0.0, [0.0], s).unwrap();
    let st = ode.step(&f, 2.0).unwrap();
    let hit = locate_first_event(
        &st,
        &[Direction::Rising],
        |_, _, y| y[0],
        &EventSettings::default(),
    )
    .expect("the rising crossing at t = 1");
    assert!((hit.t - 1.0).abs() < 1e-13, "{hit:?}");
}

#[test]
fn grazing_dip_inside_one_step_is_found() {
    // y' = 2 (t - tc): y = (t - tc)^2 exactly (DOP853 is exact on polynomials of degree <= 8), so a
    // single unit step is taken. g = y - 1e-12 dips below zero on tc -+ 1e-6, a window 60000 times
    // narrower than the sample spacing, with slope 2e-6 at the roots.
    let tc = 0.53;
    let f = move |t: f64, _y: &[f64; 1]| [2.0 * (t - tc)];
    let s = OdeSettings {
        tolerances: Tolerances::new(1e-12, 1e-15),
        h_init: 1.0,
        h_max: 1.0,
        ..OdeSettings::default()
    };
    let mut ode = Dop853::new(&f, 0.0, [tc * tc], s).unwrap();
    let st = ode.step(&f, 1.0).unwrap();
    assert_eq!(st.h(), 1.0);
    let ev = EventSettings::default();
    let hit = locate_first_event(&st, &[Direction::Either], |_, _, y| y[0] - 1e-12, &ev)
        .expect("grazing crossing");
    let exact = tc - 1e-6;
    println!(
        "graze root {} exact {exact} diff {:e}",
        hit.t,
        hit.t - exact
    );
    assert_eq!(hit.crossing, Sense::Falling);
    // Ill-conditioned root (slope 2e-6): g rounding ~1e-17 gives a t error ~1e-11.
    assert!((hit.t - exact).abs() < 1e-9, "{hit:?} vs {exact}");
    // Rising only: the rising root of the dip, tc + 1e-6.
    let hit = locate_first_event(&st, &[Direction::Rising], |_, _, y| y[0] - 1e-12, &ev);
    let h = hit.expect("rising root of the dip");
    assert_eq!(h.crossing, Sense::Rising);
    assert!((h.t - (tc + 1e-6)).abs() < 1e-9, "{h:?}");
    // A function that comes close but stays on one side is not an event.
    let none = locate_first_event(&st, &[Direction::Either], |_, _, y| y[0] + 1e-12, &ev);
    assert!(none.is_none(), "{none:?}");
    // Without the grazing search the dip is missed: the search is what finds it.
    let plain = EventSettings {
        grazing_search: false,
        ..ev
    };
    assert!(
        locate_first_event(&st, &[Direction::Either], |_, _, y| y[0] - 1e-12, &plain).is_none()
    );
}

#[test]
fn earliest_of_several_events_wins() {
    // y = t exactly; one step of length 3.
    let f = |_t: f64, _y: &[f64; 1]| [1.0];
    let s = OdeSettings {
        h_init: 3.0,
        h_max: 3.0,
        ..OdeSettings::default()
    };
    let mut ode = Dop853::new(&f, 0.0, [0.0], s).unwrap();
    let st: DenseStep<1> = ode.step(&f, 3.0).unwrap();
    assert_eq!(st.h(), 3.0);
    let g = |i: usize, _t: f64, y: &[f64; 1]| match i {
        0 => y[0] - 0.9,
        1 => 1.7 - y[0],
        _ => y[0] - 0.5,
    };
    let ev = EventSettings::default();
    let dirs = [Direction::Either, Direction::Either, Direction::Rising];
    let hit = locate_first_event(&st, &dirs, g, &ev).unwrap();
    assert_eq!(hit.index, 2);
    assert!((hit.t - 0.5).abs() < 1e-14, "{hit:?}");
    // With the falling filter on g2, the earliest admitted one is g0.
    let dirs = [Direction::Either, Direction::Either, Direction::Falling];
    let hit = locate_first_event(&st, &dirs, g, &ev).unwrap();
    assert_eq!(hit.index, 0);
    assert!((hit.t - 0.9).abs() < 1e-14, "{hit:?}");
    // Only g1 (falling at 1.7) admitted.
    let dirs = [Direction::Falling, Direction::Falling, Direction::Falling];
    let hit = locate_first_event(&st, &dirs, g, &ev).unwrap();
    assert_eq!((hit.index, hit.crossing), (1, Sense::Falling));
    assert!((hit.t - 1.7).abs() < 1e-14, "{hit:?}");
}

#[test]
fn runs_are_bit_identical() {
    let run = || {
        let s = OdeSettings {
            tolerances: Tolerances::new(1e-11, 1e-12),
            ..OdeSettings::default()
        };
        let f = |t: f64, y: &[f64; 3]| [y[1], -y[0] - 0.1 * y[1] + t.sin(), y[0] * y[1]];
        let mut ode = Dop853::new(&f, 0.0, [1.0, 0.0, 0.5], s).unwrap();
        let mut ts = Vec::new();
        while ode.t() < 10.0 {
            ts.push(ode.step(&f, 10.0).unwrap().t1.to_bits());
        }
        (ts, ode.y().map(f64::to_bits), ode.stats())
    };
    assert_eq!(run(), run());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]
    /// Linear oscillator with any frequency and phase: the dense output matches the closed form.
    #[test]
    fn oscillator_closed_form(w in 0.2f64..5.0, phase in 0.0f64..std::f64::consts::TAU) {
        let f = move |_t: f64, y: &[f64; 2]| [y[1], -w * w * y[0]];
        let s = OdeSettings { tolerances: Tolerances::new(1e-11, 1e-13), ..OdeSettings::default() };
        let mut ode = Dop853::new(&f, 0.0, [phase.sin(), w * phase.cos()], s).unwrap();
        let mut worst: f64 = 0.0;
        while ode.t() < 3.0 {
            let st = ode.step(&f, 3.0).unwrap();
            let tm = 0.5 * (st.t0 + st.t1);
            worst = worst.max((st.eval(tm)[0] - (w * tm + phase).sin()).abs());
        }
        prop_assert!(worst < 1e-9, "worst {:e}", worst);
    }
}

#[test]
fn brent_returns_the_point_after_the_crossing() {
    use dfstab::ode::brent_root;
    // Rising and falling functions with roots that are not representable.
    for &(root, up) in &[
        (0.1f64, true),
        (1.0 / 3.0, false),
        (std::f64::consts::E, true),
    ] {
        let f = |t: f64| if up { t - root } else { root - t };
        let (a, b) = (root - 0.7, root + 0.9);
        let t = brent_root(f, a, b, f(a), f(b));
        assert!(
            (t - root).abs() <= 4.0 * f64::EPSILON * root,
            "{t} vs {root}"
        );
        assert!(
            f(t) == 0.0 || (f(t) > 0.0) == (f(b) > 0.0),
            "wrong side: f({t}) = {}",
            f(t)
        );
    }
    // Cubic with a flat root.
    let f = |t: f64| (t - 0.3).powi(3);
    let t = brent_root(f, 0.0, 1.0, f(0.0), f(1.0));
    assert!((t - 0.3).abs() < 1e-5 && f(t) >= 0.0, "{t}");
}

#[test]
fn component_range_encloses_the_interpolant() {
    let f = |t: f64, y: &[f64; 2]| [y[1], -4.0 * y[0] + (3.0 * t).sin()];
    let s = OdeSettings {
        tolerances: Tolerances::new(1e-6, 1e-12),
        ..OdeSettings::default()
    };
    let mut ode = Dop853::new(&f, 0.0, [0.3, -1.0], s).unwrap();
    while ode.t() < 10.0 {
        let st = ode.step(&f, 10.0).unwrap();
        for i in 0..2 {
            let (lo, hi) = st.component_range(i);
            for k in 0..=64 {
                let v = st.eval_component(st.t0 + st.h() * k as f64 / 64.0, i);
                assert!(
                    lo <= v && v <= hi,
                    "component {i}: {v} outside [{lo}, {hi}]"
                );
            }
            assert!(lo <= st.y1[i] && st.y1[i] <= hi);
        }
    }
}
