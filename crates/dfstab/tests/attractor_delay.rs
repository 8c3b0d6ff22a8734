//! The attractor study of loops with a delay (issue 23): the long run on the delayed driver,
//! the orbits by the delayed orbits' Newton, and the Lyapunov exponent of the discretised
//! return map, against the relay's closed-form oscillation and the orbit's multipliers; a zero
//! delay is the undelayed study bit for bit; bad delays and histories are refused by name.

use dfstab::feedback::Loop;
use dfstab::initial_history::InitialHistory;
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::time::attractor::{long_run, study, study_loop, AttractorKind, AttractorSettings};
use dfstab::time::orbit::{orbit_after_run, OrbitSettings, OrbitStability};
use dfstab::time::sim::{simulate, TimeSimSettings};

/// `k num / den` (ascending coefficients) around `element`, with the delay `tau`.
fn delayed(num: &[f64], den: &[f64], element: StaticNonlinearity, tau: f64) -> Loop {
    let tf = Tf::new(Poly::new(num.to_vec()), Poly::new(den.to_vec())).unwrap();
    Loop::siso(&tf, Element::Static { element }, "k", 1.0)
        .unwrap()
        .with_delay(tau)
        .unwrap()
}

fn short(time: f64, transient: f64) -> AttractorSettings {
    AttractorSettings {
        time,
        transient,
        ..AttractorSettings::default()
    }
}

/// The relay `u = sign e(t - theta)` around `1/(T s + 1)` oscillates with the half period
/// `T ln(2 exp(theta/T) - 1)` (derived in tests/delay_orbit.rs). Its orbit is superstable
/// (`x` crosses 0 at a time the history fixes, and from there the motion is the same): every
/// multiplier is below the reporting floor and the exponents are those of the finite
/// differences' noise, far below zero. The study classifies it periodic, and its settled orbit
/// and its symmetric orbit have the closed-form period to 1e-9.
#[test]
fn relay_with_a_delayed_first_order_plant_is_periodic_with_the_closed_form_period() {
    for (t_c, theta) in [(1.0, 0.5), (2.0, 1.5)] {
        let l = delayed(
            &[1.0],
            &[1.0, t_c],
            StaticNonlinearity::Relay { level: 1.0 },
            theta,
        );
        let half = t_c * (2.0 * (theta / t_c).exp() - 1.0).ln();
        let st = study(&l, &[0.1], &short(40.0 * half, 20.0 * half)).unwrap();
        eprintln!("{:?}\n{:?}", st.classification, st.lyapunov);
        assert_eq!(st.classification.kind, AttractorKind::Periodic, "{st:?}");
        let o = st.settled.as_ref().unwrap();
        assert_eq!(o.returns, 1);
        assert_eq!(o.stability, OrbitStability::Stable);
        assert!(
            (o.period - 2.0 * half).abs() < 1e-9 * half,
            "T {t_c} theta {theta}: period {} vs {}",
            o.period,
            2.0 * half
        );
        assert!(o.multiplier_accuracy.is_some());
        let sym = &st.symmetric;
        assert_eq!(sym.len(), 1, "{sym:?}");
        assert!((sym[0].period - 2.0 * half).abs() < 1e-9 * half);
        let ly = st.lyapunov;
        assert!(ly.tangent < 0.0 && ly.benettin < 0.0, "{ly:?}");
        assert_eq!(ly.history_nodes, Some(24));
        assert!(ly.node_change.is_some());
    }
}

/// The saturation loop `2 e^{-0.8 s} / (s (s + 1))` settles on a stable orbit with a real
/// leading multiplier `mu` (tests/delay_orbit.rs). The study's settled orbit is `orbit`'s (the
/// same delayed Newton from another section point: the same fixed point to 1e-10), and both
/// exponents equal `ln |mu| / T` (the chain's rate of approach to the orbit) within their
/// stated uncertainty plus the bound of a chain that is not a whole number of periods (3 / time,
/// as in tests/attractor.rs).
#[test]
fn delayed_saturation_orbit_exponent_matches_its_multiplier() {
    let sat = StaticNonlinearity::Saturation {
        slope: 1.0,
        breakpoint: 1.0,
    };
    let l = delayed(&[2.0], &[0.0, 1.0, 1.0], sat, 0.8);
    let s = short(300.0, 100.0);
    let st = study(&l, &[0.5, 0.0], &s).unwrap();
    eprintln!("{:?}\n{:?}", st.classification, st.lyapunov);
    assert_eq!(st.classification.kind, AttractorKind::Periodic, "{st:?}");
    let o = st.settled.as_ref().unwrap();
    let tl = study_loop(&l).unwrap();
    let os = OrbitSettings {
        tolerances: s.tolerances,
        ..OrbitSettings::default()
    };
    let r = orbit_after_run(&tl, &[0.5, 0.0], 200.0, &os).unwrap();
    eprintln!("settled {o:?}\norbit {r:?}");
    assert!(
        (o.period - r.period).abs() < 1e-10 * r.period,
        "{} vs {}",
        o.period,
        r.period
    );
    let scale = r.state.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (a, b) in o.state.iter().zip(&r.state) {
        assert!(
            (a - b).abs() < 1e-10 * scale,
            "{:?} vs {:?}",
            o.state,
            r.state
        );
    }
    let mu = r.multipliers[0];
    assert!(mu.abs > 0.05 && mu.abs < 1.0, "{mu:?}");
    let known = mu.abs.ln() / r.period;
    let ly = st.lyapunov;
    let bound = ly.uncertainty + 3.0 / ly.time;
    eprintln!("ln|mu|/T = {known:.8}; {ly:?}; bound {bound:.2e}");
    for (what, lam) in [("tangent", ly.tangent), ("benettin", ly.benettin)] {
        assert!(
            (lam - known).abs() <= bound,
            "{what} {lam} vs ln|mu|/T {known} (bound {bound})"
        );
    }
}

/// A zero delay is no delay: the study of the loop with `delay = 0` is the undelayed one bit
/// for bit (every field; the CLI's JSON against the undelayed binary's is in
/// dfstab-cli/tests/delay_cli.rs).
#[test]
fn zero_delay_is_the_undelayed_study_bit_for_bit() {
    let sat = StaticNonlinearity::Saturation {
        slope: 1.0,
        breakpoint: 1.0,
    };
    let tf = Tf::new(Poly::new(vec![2.0]), Poly::new(vec![0.0, 1.0, 1.0])).unwrap();
    let l = Loop::siso(&tf, Element::Static { element: sat }, "k", 3.0).unwrap();
    let s = short(100.0, 50.0);
    let a = study(&l, &[0.5, 0.0], &s).unwrap();
    let b = study(&l.with_delay(0.0).unwrap(), &[0.5, 0.0], &s).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.lyapunov.history_nodes, None);
}

/// Bad input: a negative delay is refused naming `delay`; a history without a delay naming
/// `history` (in the library, once: [`study_loop`]); a user's history is used, the long run
/// starting from it (its section crossings are the simulation's from the same history, and not
/// those from the start held).
#[test]
fn bad_delays_are_refused_and_a_history_is_used() {
    let relay = StaticNonlinearity::Relay { level: 1.0 };
    let l = delayed(&[1.0], &[1.0, 1.0], relay, 0.5);
    let e = l.with_delay(-0.1).unwrap_err();
    assert!(e.to_string().contains("delay"), "{e}");
    let undelayed = l.with_delay(0.0).unwrap();
    let e = undelayed
        .with_history(InitialHistory::Constant(0.3))
        .unwrap_err();
    assert!(e.to_string().contains("history"), "{e}");
    let bad = Loop {
        history: InitialHistory::Constant(0.3),
        ..undelayed
    };
    let e = study_loop(&bad).unwrap_err();
    assert!(e.to_string().contains("history"), "{e}");
    let e = study(&bad, &[0.1], &short(20.0, 0.0)).unwrap_err();
    assert!(e.to_string().contains("history"), "{e}");
    // The history is used: the long run's returns are the simulation's from it.
    // (`e = 0.4` before the start: the relay is high for the first `theta`, where the start
    // held, `e(0) = -0.1`, has it low.)
    let h = l.with_history(InitialHistory::Constant(0.4)).unwrap();
    let s = short(10.0, 0.0);
    let run = long_run(&h, &[0.1], &s).unwrap();
    let sim = simulate(
        &study_loop(&h).unwrap(),
        &[0.1],
        10.0,
        &TimeSimSettings {
            tolerances: s.tolerances,
            ..TimeSimSettings::default()
        },
    )
    .unwrap();
    let held = long_run(&l, &[0.1], &s).unwrap();
    assert!(run.returns.len() >= 3);
    for (r, c) in run.returns.iter().zip(sim.crossings.iter().skip(1)) {
        assert!((r.t - c.t).abs() < 1e-9, "{} vs {}", r.t, c.t);
    }
    assert!((run.returns[0].t - held.returns[0].t).abs() > 1e-3);
}
