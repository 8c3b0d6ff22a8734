//! Exact periodic orbits of loops with a delay ([`dfstab::time::delayed::orbit`]) against
//! closed forms (the relay around a delayed first-order plant), the exact switching-time
//! equations of a relay (Tsypkin's method with a delay), and the decay of a perturbed run
//! at the rate the Floquet multipliers give.

use dfstab::error::Error;
use nalgebra::{DMatrix, DVector};

use dfstab::lti::StateSpace;
use dfstab::nonlinearity::Element;
use dfstab::ode::brent_root;
use dfstab::ode::Tolerances;
use dfstab::statics::StaticNonlinearity;
use dfstab::time::delayed::orbit::{find_delayed_orbit, DelayedOrbit};
use dfstab::time::history::InitialHistory;
use dfstab::time::orbit::{orbit_from_run, OrbitSettings, OrbitStability};
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::time::TimeLoop;

fn lp(a: Vec<f64>, b: Vec<f64>, c: Vec<f64>, element: StaticNonlinearity, tau: f64) -> TimeLoop {
    let n = b.len();
    let ss = StateSpace::new(
        DMatrix::from_row_slice(n, n, &a),
        DVector::from_vec(b),
        DVector::from_vec(c),
        0.0,
    )
    .unwrap();
    TimeLoop::new(ss, Element::Static { element })
        .unwrap()
        .with_delay(tau, InitialHistory::Hold)
        .unwrap()
}

fn tight() -> TimeSimSettings {
    TimeSimSettings {
        tolerances: Tolerances::new(1e-12, 1e-14),
        ..TimeSimSettings::default()
    }
}

/// The exact orbit near the end of a settled run.
fn settled(tl: &TimeLoop, x0: &[f64], t_end: f64) -> DelayedOrbit {
    let run = simulate(tl, x0, t_end, &tight()).unwrap();
    let c = &run.crossings;
    let (a, b) = (&c[c.len() - 2], &c[c.len() - 1]);
    find_delayed_orbit(tl, &b.state, b.t - a.t, &OrbitSettings::default()).unwrap()
}

/// The relay `u = M sign e(t - theta)` around `1/(T s + 1)`: the half period
/// `T ln(2 exp(theta/T) - 1)` and the peak `M (1 - exp(-theta/T))` of `x = -e`.
///
/// Derivation: let `x` cross 0 rising at `t*`; the relay switches to `-M` at `t* + theta`,
/// when `x = X = M (1 - exp(-theta/T))` (it rose from 0 towards `M` for `theta`): the peak.
/// Then `x = -M + (X + M) exp(-s/T)` crosses 0 at `s1 = T ln((X + M)/M) = T ln(2 -
/// exp(-theta/T))` and the next switch is `theta` later: the half period is `s1 + theta =
/// T ln(2 exp(theta/T) - 1)`.
#[test]
fn relay_orbit_with_a_delayed_first_order_plant_matches_the_closed_form() {
    for (t_c, theta, m) in [(1.0, 0.5, 1.0), (0.5, 0.2, 2.0), (2.0, 1.5, 0.3)] {
        let tl = lp(
            vec![-1.0 / t_c],
            vec![1.0 / t_c],
            vec![1.0],
            StaticNonlinearity::Relay { level: m },
            theta,
        );
        let half = t_c * (2.0 * (theta / t_c).exp() - 1.0).ln();
        let peak = m * (1.0 - (-theta / t_c).exp());
        let d = settled(&tl, &[0.1 * m], 20.0 * 2.0 * half);
        let o = &d.orbit;
        assert!(
            (o.period - 2.0 * half).abs() < 1e-9 * half,
            "T {t_c} theta {theta}: period {} vs {}",
            o.period,
            2.0 * half
        );
        assert!((o.peak - peak).abs() < 1e-9 * peak, "{} vs {peak}", o.peak);
        // The section point is the relay's switch to +M, at the trough of x: x = -X.
        assert!((o.state[0] + peak).abs() < 1e-9 * peak, "{:?}", o.state);
        assert_eq!(o.stability, OrbitStability::Stable, "{o:?}");
        assert!(d.multiplier_change < 1e-5, "{d:?}");
    }
}

/// `e(-theta)` of the relay's antisymmetric periodic motion of half period `h` around the
/// modal plant `x_i' = -a_i x_i + u`, `e = -sum c_i x_i`, with the relay switched to `+M` at
/// `t = 0` (Tsypkin's method with a delay: the switch at 0 is `theta` after `e` crossed 0
/// rising, so this is 0 at the orbit's half period).
///
/// Over `[0, h)` `u = M`, so `x_i(h) = exp(-a h) x_i(0) + (1 - exp(-a h)) M / a`, and the
/// antisymmetry `x(h) = -x(0)` gives `x_i(0) = -(M / a) tanh(a h / 2)`. Over `[-h, 0)`
/// `u = -M` from `x_i(-h) = x_i(h) = -x_i(0)`, so `x_i(-theta) = exp(-a (h - theta))
/// x_i(-h) - (1 - exp(-a (h - theta))) M / a`.
fn switching_condition(a: &[f64], c: &[f64], m: f64, theta: f64, h: f64) -> f64 {
    a.iter()
        .zip(c)
        .map(|(&a, &c)| {
            let xh = (m / a) * (0.5 * a * h).tanh();
            let q = (-a * (h - theta)).exp();
            -c * (q * xh - (1.0 - q) * m / a)
        })
        .sum()
}

/// The relay around `e^{-theta s} / ((s + 1)(s + 2))` (modal form): the orbit's half period
/// is the root of Tsypkin's switching condition with the delay, to 1e-9. The section
/// (`e' = 0` falling) lies inside a half period here, not at a switch.
#[test]
fn relay_orbit_satisfies_the_switching_time_equations() {
    let (a, c) = ([1.0, 2.0], [1.0, -1.0]);
    for (theta, m) in [(0.3, 1.0), (0.8, 0.5)] {
        let tl = lp(
            vec![-a[0], 0.0, 0.0, -a[1]],
            vec![1.0, 1.0],
            c.to_vec(),
            StaticNonlinearity::Relay { level: m },
            theta,
        );
        let d = settled(&tl, &[0.1, 0.0], 60.0);
        let f = |h: f64| switching_condition(&a, &c, m, theta, h);
        let (lo, hi) = (theta * 1.000_001, 20.0);
        let h = brent_root(f, lo, hi, f(lo), f(hi));
        assert!(
            (d.orbit.period - 2.0 * h).abs() < 1e-9 * h,
            "theta {theta}: period {} vs Tsypkin {}",
            d.orbit.period,
            2.0 * h
        );
        assert_eq!(d.orbit.events, 2);
    }
}

/// A saturation loop `2 e^{-0.8 s} / (s (s + 1))`, linearly unstable, has a stable limit
/// cycle: its multipliers converge under refinement, and a run from the orbit's section
/// state perturbed (with the history held) approaches the orbit at the rate of the leading
/// multiplier.
#[test]
fn saturation_orbit_multipliers_converge_and_give_the_decay_rate() {
    let tl = lp(
        vec![0.0, 1.0, 0.0, -1.0],
        vec![0.0, 2.0],
        vec![1.0, 0.0],
        StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 1.0,
        },
        0.8,
    );
    let d = settled(&tl, &[0.5, 0.0], 200.0);
    let o = &d.orbit;
    assert_eq!(o.stability, OrbitStability::Stable, "{d:?}");
    assert!(d.multiplier_change < 1e-4, "refinement: {d:?}");
    assert!(d.period_change < 1e-7, "refinement: {d:?}");
    let mu = o.multipliers[0];
    assert!(mu.im == 0.0 && mu.abs > 0.05, "{mu:?}");
    // The perturbed run's section states approach the orbit's by `|mu|` a period.
    let mut start = o.state.clone();
    start[1] += 0.1 * o.peak;
    let run = simulate(&tl, &start, 40.0 * o.period, &tight()).unwrap();
    let dist: Vec<f64> = run
        .crossings
        .iter()
        .map(|c| {
            c.state
                .iter()
                .zip(&o.state)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    // Above the integration's noise (the other multipliers are below 1e-3).
    let ratios: Vec<f64> = dist
        .windows(2)
        .filter(|w| w[1] > 1e-9)
        .map(|w| w[1] / w[0])
        .collect();
    assert!(ratios.len() >= 3, "{dist:?} {d:?}");
    for r in &ratios {
        assert!(
            (r - mu.abs).abs() < 1e-2 * mu.abs,
            "decay {r} vs |mu| {} ({ratios:?})",
            mu.abs
        );
    }
}

/// The undelayed entry point takes a delayed loop (`orbit_from_run`) and gives the same
/// orbit; a loop without a delay is refused by the delayed search, naming `delay`.
#[test]
fn orbit_from_run_takes_a_delayed_loop() {
    let tl = lp(
        vec![-1.0],
        vec![1.0],
        vec![1.0],
        StaticNonlinearity::Relay { level: 1.0 },
        0.5,
    );
    let run = simulate(&tl, &[0.1], 40.0, &tight()).unwrap();
    let o = orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap();
    let half = (2.0 * 0.5f64.exp() - 1.0).ln();
    assert!((o.period - 2.0 * half).abs() < 1e-9);
    let undelayed = TimeLoop::new(
        StateSpace::new(
            DMatrix::from_element(1, 1, -1.0),
            DVector::from_element(1, 1.0),
            DVector::from_element(1, 1.0),
            0.0,
        )
        .unwrap(),
        Element::Static {
            element: StaticNonlinearity::Relay { level: 1.0 },
        },
    )
    .unwrap();
    let e = find_delayed_orbit(&undelayed, &[0.1], 2.0, &OrbitSettings::default()).unwrap_err();
    assert!(matches!(e, Error::InvalidParameter { .. }), "{e}");
    assert!(e.to_string().contains("delay"), "{e}");
}

/// The worked example's engine loop with `beta_l = 45` deg (a stable orbit touching the
/// stops): with a delay of 4, 2 and 1 ms between the autopilot and the engine, the exact
/// orbit's period and leading multiplier tend to the undelayed orbit's at first order in the
/// delay (differences halving with the delay).
#[test]
fn delayed_engine_orbit_tends_to_the_undelayed_one() {
    let v = dfstab::vehicle::Vehicle::max_q();
    let lp = dfstab::feedback::Loop::lester(&v, 20.0, 35.0, 0.4, 2.0, 45.0).unwrap();
    let orbit = |l: &dfstab::feedback::Loop| {
        let tl = l.simulation_loop().unwrap();
        let x0 = l.cycle_start(1.0, 2.1).unwrap();
        let run = simulate(&tl, &x0, 200.0, &TimeSimSettings::default()).unwrap();
        orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap()
    };
    let base = orbit(&lp);
    assert_eq!(base.multiplier_accuracy, None);
    let diffs: Vec<(f64, f64)> = [4e-3, 2e-3, 1e-3]
        .iter()
        .map(|&tau| {
            let o = orbit(&lp.with_delay(tau).unwrap());
            assert_eq!(o.stability, OrbitStability::Stable, "{o:?}");
            assert!(o.multiplier_accuracy.unwrap() < 1e-3, "{o:?}");
            (
                o.period - base.period,
                o.spectral_radius - base.spectral_radius,
            )
        })
        .collect();
    for w in diffs.windows(2) {
        for (a, b) in [(w[0].0, w[1].0), (w[0].1, w[1].1)] {
            let r = a / b;
            assert!((1.7..2.3).contains(&r), "not first order: {diffs:?}");
        }
    }
    assert!(diffs[2].0.abs() < 1e-2 * base.period, "{diffs:?}");
}
