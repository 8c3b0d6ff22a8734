//! Tests of the closed-form steady states of the engine with stops (Appendix A).

use std::f64::consts::{PI, TAU};

use dfstab::actuator::{
    all_steady_states, integrate_from_stop, steady_state, EngineParams, Piece, SteadyKind,
    SteadyState,
};
use dfstab::labels::{Attraction, EventKind, Stop};
use dfstab::Error;
use proptest::prelude::*;

fn params(xi: f64, om: f64, sg: f64) -> EngineParams {
    EngineParams::new(xi, om, sg).unwrap()
}

/// A slow, independent oracle: fixed-step RK4 on eq. (A6) in the phase theta, with the stop handled
/// by bisection to the contact, velocity reset to zero, and rest while the drive pushes outward.
/// Returns `delta` sampled at `n` points of the last period after `periods` periods.
fn rk4_oracle(p: &EngineParams, x0: f64, v0: f64, periods: usize, n: usize) -> Vec<f64> {
    let l = p.limit();
    let w2 = 1.0 / (p.omega_ratio * p.omega_ratio);
    let a2 = 2.0 * p.xi / p.omega_ratio;
    let acc = |t: f64, x: f64, v: f64| -a2 * v + w2 * (t.sin() - x);
    let rk = |t: f64, x: f64, v: f64, h: f64| {
        let (k1x, k1v) = (v, acc(t, x, v));
        let (k2x, k2v) = (
            v + 0.5 * h * k1v,
            acc(t + 0.5 * h, x + 0.5 * h * k1x, v + 0.5 * h * k1v),
        );
        let (k3x, k3v) = (
            v + 0.5 * h * k2v,
            acc(t + 0.5 * h, x + 0.5 * h * k2x, v + 0.5 * h * k2v),
        );
        let (k4x, k4v) = (v + h * k3v, acc(t + h, x + h * k3x, v + h * k3v));
        (
            x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x),
            v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
        )
    };
    let (mut x, mut v) = (x0, v0);
    let mut resting: Option<f64> = None;
    let h = TAU / n as f64;
    let mut out = Vec::new();
    for i in 0..periods * n {
        let t = i as f64 * h;
        if i >= (periods - 1) * n {
            out.push(x);
        }
        if let Some(s) = resting {
            // stays while the drive pushes into the stop
            if s * (t.sin() - s * l) > 0.0 {
                continue;
            }
            resting = None;
        }
        let (xn, vn) = rk(t, x, v, h);
        if xn.abs() > l {
            let s = xn.signum();
            // bisect for the contact inside the step
            let (mut lo, mut hi) = (0.0, h);
            for _ in 0..50 {
                let m = 0.5 * (lo + hi);
                if rk(t, x, v, m).0.abs() > l {
                    hi = m;
                } else {
                    lo = m;
                }
            }
            let tc = t + hi;
            x = s * l;
            v = 0.0;
            if s * (tc.sin() - s * l) > 0.0 {
                resting = Some(s);
            } else {
                // leave at once and finish the step
                let (xr, vr) = rk(tc, x, v, h - hi);
                x = xr.clamp(-l, l);
                v = vr;
            }
        } else {
            x = xn;
            v = vn;
        }
    }
    out
}

fn max_diff_to_oracle(st: &SteadyState, periods: usize) -> f64 {
    let n = 4000;
    let (x0, v0) = st.delta_and_rate(0.0);
    let p = st.params;
    let samples = rk4_oracle(&p, x0, v0 / TAU, periods, n);
    samples
        .iter()
        .enumerate()
        .map(|(k, x)| (x - st.delta(k as f64 / n as f64)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn linear_mode_equals_a9_to_a11() {
    let p = params(0.4, 1.2, 0.5);
    let st = steady_state(&p).unwrap();
    assert_eq!(st.mode, SteadyKind::Linear);
    let w: f64 = 1.2;
    let a = 1.0 / (4.0 * 0.16 * w * w + (1.0 - w * w).powi(2)).sqrt();
    let phi2 = PI - (2.0f64 * 0.4 * w / (w * w - 1.0)).atan(); // above resonance: angle in (pi/2, pi)
    assert!((p.linear_amplitude() - a).abs() < 1e-15);
    assert!((p.linear_phase() - phi2).abs() < 1e-15);
    for k in 0..50 {
        let tau = k as f64 / 50.0;
        let exact = a * (TAU * tau - phi2).sin();
        assert!((st.delta(tau) - exact).abs() < 1e-15);
    }
    // below resonance phi2 is the ordinary arctangent, at resonance pi/2
    assert!((params(0.4, 0.5, 0.1).linear_phase() - (0.4f64 / 0.75).atan()).abs() < 1e-15);
    assert!((params(0.4, 1.0, 0.1).linear_phase() - PI / 2.0).abs() < 1e-15);
}

#[test]
fn figure4_modes_and_switching_times() {
    // (a) xi = 0.4, Omega = 1.2, sigma = 2: dwell; tau_2 = 1/2 - tau_0 (eq. (A24)).
    let st = steady_state(&params(0.4, 1.2, 2.0)).unwrap();
    assert_eq!(st.mode, SteadyKind::Dwell);
    assert!(st.paper_branch && st.attracting());
    let [t1, t2, t3, t4] = st.paper_times().unwrap();
    let tau0 = 0.5f64.asin() / TAU;
    assert!((t2 - (0.5 - tau0)).abs() < 1e-14);
    assert!(t1 < t2 && (t3 - t1 - 0.5).abs() < 1e-14 && (t4 - t2 - 0.5).abs() < 1e-14);
    // (b) xi = 0.2, Omega = 0.6, sigma = 1: touch (sigma <= 1).
    let st = steady_state(&params(0.2, 0.6, 1.0)).unwrap();
    assert_eq!(st.mode, SteadyKind::Touch);
    // (c) xi = 0.2, Omega = 1, sigma = 0.5: cusped; tau_3 - tau_2 = 1/2 (eq. (A26)).
    let st = steady_state(&params(0.2, 1.0, 0.5)).unwrap();
    assert_eq!(st.mode, SteadyKind::Touch);
    let [_, t2, t3, _] = st.paper_times().unwrap();
    assert!((t3 - t2 - 0.5).abs() < 1e-14);
    let fig = dfstab::actuator::figure4(64).unwrap();
    assert_eq!(fig.len(), 3);
    assert_eq!(fig[2].samples.len(), 64);
}

#[test]
fn closed_form_agrees_with_rk4_oracle() {
    // every kind of orbit against an independent fixed-step integration started on the orbit
    for (xi, om, sg) in [
        (0.4, 1.2, 2.0),  // dwell
        (0.2, 1.0, 0.5),  // touch
        (0.7, 1.0, 1.5),  // touch although sigma > 1
        (0.2, 0.3, 1.05), // dwell with an extra touch
        (0.4, 0.7, 0.76), // one-sided
    ] {
        let st = steady_state(&params(xi, om, sg)).unwrap();
        let d = max_diff_to_oracle(&st, 12);
        eprintln!("ORACLE {xi} {om} {sg} {:?}: {d:e}", st.mode);
        assert!(d < 2e-6);
    }
}

#[test]
fn dwell_that_is_not() {
    // xi = 0.7, Omega = 1, sigma = 1.5: (A25) has no root with tau_3 <= tau_4; the engine touches.
    let p = params(0.7, 1.0, 1.5);
    let all = all_steady_states(&p).unwrap();
    assert!(all.iter().all(|s| s.mode != SteadyKind::Dwell));
    let st = steady_state(&p).unwrap();
    assert_eq!(st.mode, SteadyKind::Touch);
    assert!(st.attracting() && !st.paper_branch);
    // the touch happens outside the rest window: sin(2 pi tau) < 1/sigma at the upper touch
    let up = st
        .events
        .iter()
        .find(|e| e.stop == Stop::Upper && e.kind == EventKind::Touch)
        .unwrap();
    assert!((TAU * up.tau).sin() < p.limit());
}

#[test]
fn hit_leave_hit_again() {
    // sigma just above 1 at low Omega: touch the stop while the drive points inward, leave, come
    // back inside the rest window: 4 contacts a period, still the symmetric dwell orbit.
    let st = steady_state(&params(0.2, 0.3, 1.05)).unwrap();
    assert_eq!(st.mode, SteadyKind::Dwell);
    assert_eq!(st.contacts_per_period, 4);
    let kinds: Vec<EventKind> = st
        .events
        .iter()
        .filter(|e| e.stop == Stop::Upper)
        .map(|e| e.kind)
        .collect();
    assert_eq!(
        kinds,
        vec![EventKind::Touch, EventKind::Arrive, EventKind::Release]
    );
}

#[test]
fn coexistence_band_at_xi_04_omega_12() {
    // Above resonance, linear and impacting responses both attract for sigma just below 1/A = 1.056.
    for sg in [0.995, 1.02, 1.05] {
        let all = all_steady_states(&params(0.4, 1.2, sg)).unwrap();
        let lin = all
            .iter()
            .any(|s| s.mode == SteadyKind::Linear && s.attracting());
        let imp = all
            .iter()
            .any(|s| s.mode != SteadyKind::Linear && s.attracting());
        let saddle = all.iter().any(|s| s.stability == Attraction::Unstable);
        assert!(lin && imp && saddle, "sigma = {sg}");
    }
    // outside the band: only the linear response below, only an impacting one above 1/A
    let all = all_steady_states(&params(0.4, 1.2, 0.97)).unwrap();
    assert_eq!(all.iter().filter(|s| s.attracting()).count(), 1);
    assert_eq!(all[0].mode, SteadyKind::Linear);
    let all = all_steady_states(&params(0.4, 1.2, 1.06)).unwrap();
    assert!(all.iter().all(|s| s.mode != SteadyKind::Linear));
    assert!(all.iter().any(SteadyState::attracting));
}

#[test]
fn symmetry_breaking() {
    // xi = 0.4, Omega = 0.7, sigma A = 1.005: the symmetric touch exists but does not attract
    // (half-period multiplier below -1); the attractor is a pair of one-sided orbits.
    let p0 = params(0.4, 0.7, 1.0);
    let sg = 1.005 / p0.linear_amplitude();
    let p = params(0.4, 0.7, sg);
    let all = all_steady_states(&p).unwrap();
    let touch = all.iter().find(|s| s.mode == SteadyKind::Touch).unwrap();
    assert_eq!(touch.stability, Attraction::Unstable);
    assert!(touch.half_period_multiplier.unwrap() < -1.0);
    let one: Vec<&SteadyState> = all
        .iter()
        .filter(|s| s.mode == SteadyKind::OneSided)
        .collect();
    assert_eq!(one.len(), 2);
    assert!(one.iter().all(|s| s.attracting() && !s.symmetric));
    let st = steady_state(&p).unwrap();
    assert_eq!(st.mode, SteadyKind::OneSided);
    // the one-sided orbit is a real attractor: the oracle started on it stays on it
    assert!(max_diff_to_oracle(&st, 12) < 2e-6);
}

#[test]
fn multiplier_matches_finite_difference_of_the_map() {
    // symmetric touch: half-period map u -> (next contact on the lower stop) - pi
    let p = params(0.2, 1.0, 0.5);
    let st = steady_state(&p).unwrap();
    let u = st.paper_times().unwrap()[1];
    let eps = 1e-6;
    let next = |tau: f64| integrate_from_stop(&p, Stop::Upper, tau, 0.6).unwrap()[0].tau;
    let fd = (next(u + eps) - next(u - eps)) / (2.0 * eps);
    let mu = st.half_period_multiplier.unwrap();
    assert!((fd - mu).abs() < 1e-6, "fd {fd} vs {mu}");
}

#[test]
fn iterated_map_converges_to_attractor_and_leaves_saddle() {
    let p = params(0.4, 1.2, 1.02);
    let all = all_steady_states(&p).unwrap();
    let att = all
        .iter()
        .find(|s| s.mode == SteadyKind::Touch && s.attracting())
        .unwrap();
    let sad = all
        .iter()
        .find(|s| s.stability == Attraction::Unstable)
        .unwrap();
    let touch_tau = |s: &SteadyState| s.events.iter().find(|e| e.stop == Stop::Upper).unwrap().tau;
    // start 1e-3 periods off the attractor: after 20 periods the upper contacts are on it
    let ev = integrate_from_stop(&p, Stop::Upper, touch_tau(att) + 1e-3, 20.0).unwrap();
    let last = ev.iter().rev().find(|e| e.stop == Stop::Upper).unwrap();
    let d = (last.tau - touch_tau(att)).rem_euclid(1.0);
    assert!(d.min(1.0 - d) < 1e-9, "{d}");
    // start 1e-6 off the saddle: after 10 periods it is far from it
    let ev = integrate_from_stop(&p, Stop::Upper, touch_tau(sad) + 1e-6, 10.0).unwrap();
    let far = match ev.iter().rev().find(|e| e.stop == Stop::Upper) {
        None => true, // left for the linear response: no contact any more
        Some(e) => {
            let d = (e.tau - touch_tau(sad)).rem_euclid(1.0);
            d.min(1.0 - d) > 1e-3
        }
    };
    assert!(far);
}

#[test]
fn fast_path_agrees_with_full_search() {
    for &xi in &[0.2, 0.4, 0.7] {
        for i in 0..12 {
            let om = 0.2 + 0.25 * i as f64;
            for j in 0..10 {
                let sg = 0.3 + 0.45 * j as f64;
                let p = params(xi, om, sg);
                let fast = steady_state(&p).unwrap();
                let all = all_steady_states(&p).unwrap();
                assert!(
                    all.iter().any(|s| s.mode == fast.mode
                        && s.events.len() == fast.events.len()
                        && s.events
                            .iter()
                            .zip(&fast.events)
                            .all(|(a, b)| { a.stop == b.stop && (a.tau - b.tau).abs() < 1e-9 })),
                    "{xi} {om} {sg}: fast {:?} not among {:?}",
                    fast.mode,
                    all.iter().map(|s| s.mode).collect::<Vec<_>>()
                );
            }
        }
    }
}

#[test]
fn bad_input_names_the_parameter() {
    let name = |r: dfstab::Result<EngineParams>| match r {
        Err(Error::InvalidParameter { name, .. }) => name,
        other => panic!("expected an error, got {other:?}"),
    };
    assert_eq!(name(EngineParams::new(0.0, 1.0, 1.0)), "xi");
    assert_eq!(name(EngineParams::new(1.0, 1.0, 1.0)), "xi");
    assert_eq!(name(EngineParams::new(f64::NAN, 1.0, 1.0)), "xi");
    assert_eq!(name(EngineParams::new(0.4, 0.0, 1.0)), "omega-ratio");
    assert_eq!(
        name(EngineParams::new(0.4, f64::INFINITY, 1.0)),
        "omega-ratio"
    );
    assert_eq!(name(EngineParams::new(0.4, 1.0, -1.0)), "sigma");
    assert_eq!(name(EngineParams::new(0.4, 1.0, f64::NAN)), "sigma");
    // the solvers validate too (a struct literal bypasses `new`)
    let bad = EngineParams {
        xi: 0.4,
        omega_ratio: 1.0,
        sigma: 0.0,
    };
    assert!(matches!(
        steady_state(&bad),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        all_steady_states(&bad),
        Err(Error::InvalidParameter { .. })
    ));
}

fn check_invariants(st: &SteadyState) -> Result<(), TestCaseError> {
    let l = st.params.limit();
    // continuity at piece boundaries and zero velocity at contacts and on rests
    for w in st.pieces.windows(2) {
        let t = w[0].span().1;
        prop_assert!((w[0].span().1 - w[1].span().0).abs() < 1e-15);
        let before = st.delta_and_rate(t - 1e-9);
        let after = st.delta_and_rate(t + 1e-9);
        prop_assert!((before.0 - after.0).abs() < 1e-7, "jump at {t}");
    }
    for pc in &st.pieces {
        if let Piece::Free {
            tau_start, from, ..
        } = *pc
        {
            let (x, v) = st.delta_and_rate(tau_start + 1e-12);
            prop_assert!((x - from.sign() * l).abs() < 1e-12);
            prop_assert!(v.abs() < 1e-8);
        }
        if let Piece::Rest {
            tau_start,
            tau_end,
            stop,
        } = *pc
        {
            let (x, v) = st.delta_and_rate(0.5 * (tau_start + tau_end));
            prop_assert!((x - stop.sign() * l).abs() < 1e-15 && v.abs() < 1e-15);
        }
    }
    for k in 0..200 {
        let tau = k as f64 / 200.0;
        let x = st.delta(tau);
        prop_assert!(x.abs() <= l * (1.0 + 1e-12), "|delta| > 1/sigma at {tau}");
        prop_assert!((st.delta(tau + 1.0) - x).abs() < 1e-12);
        if st.symmetric {
            prop_assert!(
                (st.delta(tau + 0.5) + x).abs() < 1e-9,
                "antisymmetry at {tau}"
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn waveform_invariants(xi in 0.05f64..0.95, om in 0.1f64..3.0, sg in 0.05f64..5.0) {
        let p = params(xi, om, sg);
        for st in all_steady_states(&p).unwrap() {
            check_invariants(&st)?;
        }
    }
}

#[test]
fn band_edges_at_xi_04_omega_12() {
    // NOTES: jump band about 0.99 < sigma < 1.056 at xi = 0.4, Omega = 1.2
    let b = dfstab::actuator::band_edges(0.4, 1.2).unwrap();
    let (lo, hi) = b.coexistence.unwrap();
    assert!(lo > 0.98 && lo < 1.0, "{lo}");
    assert!((hi - b.sigma_grazing).abs() < 1e-8 && (hi - 1.056).abs() < 1e-3);
    assert!(b.symmetry_breaking.is_none());
    // symmetry breaking at Omega = 0.7 extends to about sigma A = 1.01
    let b = dfstab::actuator::band_edges(0.4, 0.7).unwrap();
    let (lo, hi) = b.symmetry_breaking.unwrap();
    assert!(
        lo > b.sigma_grazing
            && hi / b.sigma_grazing - 1.0 > 5e-3
            && hi / b.sigma_grazing - 1.0 < 3e-2
    );
}

#[test]
fn impacting_attractors_are_the_cheap_subset_of_the_full_search() {
    use dfstab::actuator::impacting_attractors;
    // Around grazing (0.61 <= sigma A <= 1.32) on a grid: every state the cheap search returns is
    // an attracting state of the full search, with the same mode, branch label and multiplier.
    let mut found_below_grazing = 0;
    for xi in [0.2, 0.4, 0.7] {
        for k in 0..12 {
            let om = 0.4 + 0.15 * k as f64;
            let a = params(xi, om, 1.0).linear_amplitude();
            for j in 0..15 {
                // Off grazing itself (sigma A = 1), where the orbit is degenerate.
                let sa = 0.613 + 0.05 * j as f64;
                let p = params(xi, om, sa / a);
                let cheap = impacting_attractors(&p).unwrap();
                let full = all_steady_states(&p).unwrap();
                for st in &cheap {
                    assert!(st.attracting());
                    assert_ne!(st.mode, SteadyKind::Linear);
                    assert!(
                        full.iter().any(|f| f.attracting()
                            && f.mode == st.mode
                            && f.branch == st.branch
                            && (f.floquet_multiplier - st.floquet_multiplier).abs() < 1e-9),
                        "xi {xi} om {om} sigma A {sa}: {} ({:?}, {}) not in the full search {:?}",
                        st.branch,
                        st.mode,
                        st.floquet_multiplier,
                        full.iter()
                            .map(|f| (&f.branch, f.mode, f.floquet_multiplier, f.attracting()))
                            .collect::<Vec<_>>()
                    );
                }
                if sa < 1.0 && !cheap.is_empty() {
                    found_below_grazing += 1;
                }
            }
        }
    }
    // The jump band: at xi = 0.4, Omega = 1.2 it spans 0.9913 < sigma < 1.0560 (grazing), where
    // a touching orbit attracts besides the linear response; below the band there is none.
    let inside = impacting_attractors(&params(0.4, 1.2, 1.02)).unwrap();
    assert!(
        inside.iter().any(|s| s.mode == SteadyKind::Touch),
        "{:?}",
        inside.iter().map(|s| &s.branch).collect::<Vec<_>>()
    );
    assert!(impacting_attractors(&params(0.4, 1.2, 0.95))
        .unwrap()
        .is_empty());
    assert!(found_below_grazing > 0, "no coexistence found on the grid");
}
