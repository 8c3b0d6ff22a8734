//! Closed-loop simulation: validation of the integration path against the open-loop steady
//! state, invariants, grazing, exact resets, determinism, and the paper's worked example
//! (`a0 = 20`, `wn = 2`, `xi = 0.4`) through the general time domain (`Loop::lester` on
//! `time::sim`).

// Exact comparisons are what some of these tests check: resets put the engine exactly on the stop,
// and repeated runs must be bit-identical.
#![allow(clippy::float_cmp)]

mod common;

use common::paper_sim::LoopSystem;
use dfstab::actuator::{all_steady_states, EngineParams};
use dfstab::feedback::Loop;
use dfstab::hybrid::{
    engine_steady_state, Control, EngineSystem, HybridDriver, HybridSettings, Mode,
    SinusoidalEngine, SteadyStateSettings,
};
use dfstab::labels::EventKind;
use dfstab::ode::OdeSettings;
use dfstab::ode::Tolerances;
use dfstab::time::input::{Disturbance, InitialState};
use dfstab::time::measure::Outcome;
use dfstab::time::sim::{
    simulate, simulate_disturbed, TimeSimResult, TimeSimSettings, TimeSimulation,
};
use dfstab::time::threshold::{bisect_threshold, Excitation};
use dfstab::time::TimeLoop;
use dfstab::vehicle::Vehicle;
use dfstab::verify::{Agreement as Verdict, LoopVerifySettings, Prediction};
use dfstab::Error;
use std::f64::consts::PI;

/// The driver settings `simulate` uses by default (rtol 1e-10).
fn sim_settings() -> HybridSettings {
    HybridSettings {
        ode: OdeSettings {
            tolerances: Tolerances::new(1e-10, 1e-12),
            h_max: 0.25,
            ..OdeSettings::default()
        },
        ..HybridSettings::default()
    }
}

/// Integrates the open-loop engine (nondimensional form of `engine_steady_state`) for `periods`
/// periods from rest and returns `delta` at `n` phases of the last period.
fn open_loop_last_period(xi: f64, om: f64, sigma: f64, periods: usize, n: usize) -> Vec<f64> {
    let sys = SinusoidalEngine {
        wn: 2.0 * PI / om,
        xi,
        beta_limit: 1.0 / sigma,
        beta0: 1.0,
        omega: 2.0 * PI,
    };
    let mut settings = sim_settings();
    settings.ode.h_max = 1.0 / 16.0;
    let mut d = HybridDriver::new(&sys, 0.0, [0.0, 0.0], settings).unwrap();
    let t_last = (periods - 1) as f64;
    let mut out = vec![f64::NAN; n];
    d.run(periods as f64, |p| {
        if p.t1 >= t_last {
            for (k, o) in out.iter_mut().enumerate() {
                let t = t_last + k as f64 / n as f64;
                if t >= p.t0 && t <= p.t1 {
                    *o = p.step.eval_component(t, 0);
                }
            }
        }
        Control::Continue
    })
    .unwrap();
    out
}

/// Worst difference of the driver's settled response (from rest) from the closed form of
/// Appendix A, over 32 phases of the last period: against the nearest of the attracting steady
/// states of `actuator::all_steady_states` (several attract in the jump band), and which it was.
fn closed_form_error(xi: f64, om: f64, sigma: f64) -> (f64, String) {
    let states = all_steady_states(&EngineParams::new(xi, om, sigma).unwrap()).unwrap();
    let periods = (30.0 / (2.0 * PI * xi / om)).ceil() as usize + 5;
    let n = 32;
    let sim = open_loop_last_period(xi, om, sigma, periods, n);
    states
        .iter()
        .filter(|st| st.attracting())
        .map(|st| {
            let e = sim
                .iter()
                .enumerate()
                .map(|(k, d)| (d - st.delta(k as f64 / n as f64)).abs())
                .fold(0.0, f64::max);
            (e, st.branch.to_string())
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((f64::INFINITY, String::new()))
}

#[test]
fn open_loop_engine_reproduces_the_closed_form_of_appendix_a() {
    // Measured: worst |delta| difference 2.5e-10 on figure 4 and on the grid. At xi = 0.4,
    // Omega = 1.5, sigma = 1.5 (sigma A = 0.87, the jump band of the reading notes) the start from
    // rest overshoots onto the impacting response, not the linear one of the paper's rule: the
    // driver is compared with whichever attracting closed-form state it settles on.
    let mut worst: f64 = 0.0;
    for (xi, om, sigma) in [(0.4, 1.2, 2.0), (0.2, 0.6, 1.0), (0.2, 1.0, 0.5)] {
        let (e, branch) = closed_form_error(xi, om, sigma);
        println!("closed form, figure 4 xi {xi} Om {om} sigma {sigma}: {e:.2e} ({branch})");
        worst = worst.max(e);
    }
    for xi in [0.2, 0.4, 0.7] {
        for om in [0.5, 0.8, 1.5] {
            for sigma in [0.3, 1.5, 3.0] {
                let (e, branch) = closed_form_error(xi, om, sigma);
                if (xi, om, sigma) == (0.4, 1.5, 1.5) {
                    assert!(branch != "linear", "{branch}");
                }
                worst = worst.max(e);
            }
        }
    }
    println!("closed form: max |d delta| = {worst:.2e}");
    assert!(worst < 1e-8, "{worst:e}");
}

fn open_loop_error(xi: f64, om: f64, sigma: f64) -> f64 {
    let orbit = engine_steady_state(
        xi,
        om,
        sigma,
        PI / 4.0,
        [0.0, 0.0],
        &SteadyStateSettings::default(),
    )
    .unwrap();
    // Enough periods for the transient to decay far below 1e-12 (rate exp(-2 pi xi / Omega)).
    let periods = (30.0 / (2.0 * PI * xi / om)).ceil() as usize + 5;
    let n = 32;
    let sim = open_loop_last_period(xi, om, sigma, periods, n);
    let mut worst: f64 = 0.0;
    for (k, d) in sim.iter().enumerate() {
        let e = (d - orbit.delta_at(k as f64 / n as f64)).abs();
        assert!(
            e.is_finite(),
            "xi {xi} Om {om} sigma {sigma}: sample {k} missing"
        );
        worst = worst.max(e);
    }
    worst
}

#[test]
fn open_loop_engine_reproduces_the_integrated_steady_state_on_figure_4() {
    // The paper's figure 4 cases: (a) dwell, (b) touch at sigma = 1, (c) cusped at resonance.
    // Measured: worst |delta| difference about 1e-10 (rtol 1e-10 against the 1e-12 oracle).
    for (xi, om, sigma) in [(0.4, 1.2, 2.0), (0.2, 0.6, 1.0), (0.2, 1.0, 0.5)] {
        let e = open_loop_error(xi, om, sigma);
        println!("figure 4 xi {xi} Om {om} sigma {sigma}: max |d delta| = {e:.2e}");
        assert!(e < 1e-8, "xi {xi} Om {om} sigma {sigma}: {e:e}");
    }
}

#[test]
fn open_loop_engine_reproduces_the_integrated_steady_state_on_a_grid() {
    // Away from the jump band of the reading notes (above resonance, sigma just below 1/A), where
    // two responses attract and the two integrations could legitimately pick different ones.
    let mut worst: f64 = 0.0;
    for xi in [0.2, 0.4, 0.7] {
        for om in [0.5, 0.8, 1.5] {
            for sigma in [0.3, 1.5, 3.0] {
                worst = worst.max(open_loop_error(xi, om, sigma));
            }
        }
    }
    println!("grid: max |d delta| = {worst:.2e}");
    assert!(worst < 1e-8, "{worst:e}");
}

#[test]
fn free_undamped_engine_conserves_its_energy() {
    // xi = 0, a0 = a1 = 0: beta_c = 0, so beta'^2 + wn^2 beta^2 is an invariant of eq. (3); the stops
    // (90 deg) are not reached from beta = 30 deg. Through the full closed-loop path of the time
    // domain (the vehicle's state space at a0 = a1 = 0), with the vehicle made statically stable
    // so that the open loop stays bounded.
    let mut v = Vehicle::max_q();
    v.pitch_stiffness = 0.1992;
    let plant = dfstab::plant::VehicleLoop::rigid(v);
    let tl = TimeLoop::new(
        plant.state_space(0.0, 0.0).unwrap(),
        dfstab::nonlinearity::Element::engine(0.0, 2.0, 90.0).unwrap(),
    )
    .unwrap()
    .with_vehicle(
        plant.state_names(),
        plant.disturbance_inputs(0.0, 0.0).unwrap(),
    )
    .unwrap();
    let x0 = InitialState {
        beta_deg: 30.0,
        ..Default::default()
    }
    .to_state(&tl)
    .unwrap();
    let settings = TimeSimSettings {
        sample_dt: Some(0.1),
        theta_limit_deg: 1e9,
        e_limit: Some(1e9),
        ..TimeSimSettings::default()
    };
    let sim = simulate(&tl, &x0, 100.0, &settings).unwrap();
    let wn = 2.0;
    let e0 = (wn * 30f64.to_radians()).powi(2);
    let worst = sim
        .history
        .iter()
        .map(|s| ((s.state[4].powi(2) + (wn * s.state[3]).powi(2)) / e0 - 1.0).abs())
        .fold(0.0, f64::max);
    println!("undamped engine: relative energy drift {worst:.2e} over 100 s");
    assert_eq!(sim.result.t_final, 100.0);
    assert!(sim.history.len() >= 1000, "{}", sim.history.len());
    assert_eq!(sim.result.events, 0);
    assert!(worst < 1e-8, "{worst:e}");
}

/// The engine alone, unforced and undamped, started at `beta = 0` with speed `v0`.
fn grazing_run(amplitude_ratio: f64) -> (f64, f64, usize) {
    let wn = 3.0;
    let bl = 0.5;
    let sys = SinusoidalEngine {
        wn,
        xi: 0.0,
        beta_limit: bl,
        beta0: 0.0,
        omega: 1.0,
    };
    let v0 = amplitude_ratio * bl * wn;
    let mut d = HybridDriver::new(&sys, 0.0, [0.0, v0], sim_settings()).unwrap();
    let mut peak: f64 = 0.0;
    d.run(20.0, |p| {
        for k in 0..=16 {
            let t = p.t0 + (p.t1 - p.t0) * k as f64 / 16.0;
            peak = peak.max(p.step.eval_component(t, 0).abs());
        }
        Control::Continue
    })
    .unwrap();
    let y = d.state();
    let energy = (y[1].powi(2) + (wn * y[0]).powi(2)).sqrt() / (wn * bl);
    (peak / bl, energy, d.events().len())
}

#[test]
fn grazing_touch_with_almost_zero_speed() {
    // Amplitude 1 + 1e-10 of the stop: the engine reaches the stop with speed ~ wn bl sqrt(2e-10)
    // and is stopped there (a touch, beta_c = 0 pushes inward); afterwards it oscillates with
    // amplitude exactly the stop. Just inside (1 - 1e-10) nothing happens. Either way the stop is
    // never exceeded and the motion is continuous in the amplitude.
    let (peak_in, energy_in, ev_in) = grazing_run(1.0 - 1e-10);
    let (peak_out, energy_out, ev_out) = grazing_run(1.0 + 1e-10);
    println!("grazing: inside peak {peak_in} energy {energy_in} events {ev_in}; outside peak {peak_out} energy {energy_out} events {ev_out}");
    assert!(peak_in <= 1.0 && peak_out <= 1.0 + 1e-15);
    assert!((energy_in - (1.0 - 1e-10)).abs() < 1e-9);
    assert!((energy_out - 1.0).abs() < 1e-9, "{energy_out}");
    assert!(ev_out >= 1, "the grazing touch was missed");
    assert!(ev_in <= ev_out);
}

#[test]
fn resets_leave_the_event_function_exactly_zero() {
    // A dwelling closed loop (a1 = 12, beta_l = 45 deg diverges through repeated dwells): after
    // every impact, touch and release the engine sits exactly on the stop with zero speed, and at
    // every release the drive beta_c - beta_l is zero to rounding.
    let v = Vehicle::max_q();
    let bl = 45f64.to_radians();
    let sys = LoopSystem {
        coef: v.values(),
        xi: 0.4,
        wn: 2.0,
        beta_limit: bl,
        a0: 20.0,
        a1: 12.0,
        theta_p: 0.0,
        moment: 0.0,
    };
    let mut d = HybridDriver::new(
        &sys,
        0.0,
        [0.0, 2f64.to_radians(), 0.0, 0.0, 0.0],
        sim_settings(),
    )
    .unwrap();
    let mut dwell_pieces = 0;
    d.run(40.0, |p| {
        if p.mode != Mode::Free {
            dwell_pieces += 1;
            assert_eq!(p.step.y0[3].abs(), bl);
        }
        Control::Continue
    })
    .unwrap();
    let ev = d.events();
    assert!(ev.len() >= 4 && dwell_pieces >= 2, "{ev:?}");
    let mut worst_release: f64 = 0.0;
    for e in ev {
        assert_eq!(e.state[3].abs(), bl, "{e:?}");
        assert_eq!(e.state[4], 0.0, "{e:?}");
        if e.kind == EventKind::Release {
            let g = sys.beta_command(e.t, &e.state).abs() - bl;
            worst_release = worst_release.max(g.abs());
        }
    }
    println!(
        "{} events, worst |beta_c - beta_l| at release {worst_release:.1e}",
        ev.len()
    );
    assert!(worst_release < 1e-12);
}

/// The worked example's loop at `a1`, `beta_l` in the time domain, and its state at
/// `theta0` degrees.
fn worked_loop(a1: f64, bl: f64, theta0: f64) -> (Loop, TimeLoop, Vec<f64>) {
    let l = Loop::lester(&Vehicle::max_q(), 20.0, a1, 0.4, 2.0, bl).unwrap();
    let tl = l.time_loop().unwrap();
    let x0 = InitialState {
        theta_deg: theta0,
        ..Default::default()
    }
    .to_state(&tl)
    .unwrap();
    (l, tl, x0)
}

/// A run of the worked example from `theta0` degrees.
fn worked(a1: f64, bl: f64, theta0: f64, t_end: f64) -> TimeSimulation {
    let (_, tl, x0) = worked_loop(a1, bl, theta0);
    simulate(&tl, &x0, t_end, &TimeSimSettings::default()).unwrap()
}

fn sigma(r: &TimeSimResult) -> Option<f64> {
    r.engine.unwrap().sigma
}

fn bits(r: &TimeSimResult, y: &[f64]) -> Vec<u64> {
    let e = r.engine.unwrap();
    let mut v: Vec<u64> = [
        e.sigma,
        e.sigma_peak,
        r.w,
        e.mean_deg,
        r.steadiness,
        r.cycle_change,
    ]
    .iter()
    .map(|x| x.unwrap_or(f64::NAN).to_bits())
    .collect();
    v.extend(y.iter().map(|x| x.to_bits()));
    v.push(r.steps as u64);
    v.push(r.events as u64);
    v
}

#[test]
fn runs_are_bit_identical_on_one_and_two_threads() {
    use rayon::prelude::*;
    let cases = [(35.0, 45.0), (35.0, 90.0), (12.0, 90.0), (12.0, 45.0)];
    let one = |&(a1, bl): &(f64, f64)| {
        let s = worked(a1, bl, 2.0, 100.0);
        bits(&s.result, &s.final_state)
    };
    let serial: Vec<Vec<u64>> = cases.iter().map(one).collect();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let par: Vec<Vec<u64>> = pool.install(|| cases.par_iter().map(one).collect());
        assert_eq!(par, serial, "{threads} threads");
    }
    // And again serially.
    assert_eq!(one(&cases[1]), serial[1]);
}

#[test]
fn worked_example_a1_35_with_a_45_degree_stop_is_a_clean_limit_cycle() {
    // Measured (600 s, theta0 = 5 deg): sigma 1.0674, w 2.1585 rad/s, period 2.911 s, touching
    // only (stop fraction 0), cycle change ~1e-12. Harmonic balance predicts sigma ~ 0.9, w ~ 2
    // (paper, figure 10(a)).
    let r = worked(35.0, 45.0, 5.0, 600.0).result;
    println!("a1 35, 45 deg: {r:?}");
    assert_eq!(r.outcome, Outcome::LimitCycle);
    let e = r.engine.unwrap();
    let (sg, w) = (e.sigma.unwrap(), r.w.unwrap());
    assert!(
        (sg - 0.9).abs() < 0.25 && (w - 2.0).abs() < 0.25,
        "{sg} {w}"
    );
    assert!(e.mean_deg.unwrap().abs() < 1e-6);
    assert!(r.steadiness.unwrap() < 1e-6);
    assert!((e.beta0_deg.unwrap() - 45.0 * sg).abs() < 1e-9);
    assert!((r.period.unwrap() * w - 2.0 * PI).abs() < 1e-12);
    // Started on the linearised cycle of that prediction, the loop settles to the same cycle.
    let (l, tl, _) = worked_loop(35.0, 45.0, 0.0);
    let x0 = l.cycle_start(sg, w).unwrap();
    let r2 = simulate(&tl, &x0, 600.0, &TimeSimSettings::default())
        .unwrap()
        .result;
    assert_eq!(r2.outcome, Outcome::LimitCycle);
    assert!((sigma(&r2).unwrap() - sg).abs() < 1e-7 * sg, "{r2:?}");
    assert!((r2.w.unwrap() - w).abs() < 1e-7 * w);
}

#[test]
fn worked_example_a1_35_with_a_90_degree_stop_does_not_settle() {
    // Measured (600 s, theta0 = 5 deg): a bounded oscillation with sigma 0.92, w 1.93 rad/s, but
    // per-cycle amplitudes spread by about 10% and a cycle-to-cycle change of 1e-2 to 1e-1: it
    // switches between mirror-image one-sided oscillations (per-cycle mean of beta_c up to
    // +-20 deg, about 25 switches per 1000 s), so the window mean is only a fraction of a degree.
    // With 45 degrees the same gains give the clean cycle above.
    let r = worked(35.0, 90.0, 5.0, 600.0).result;
    println!("a1 35, 90 deg: {r:?}");
    assert_eq!(r.outcome, Outcome::Oscillation);
    let e = r.engine.unwrap();
    let (sg, w) = (e.sigma.unwrap(), r.w.unwrap());
    assert!((sg - 0.9).abs() < 0.2 && (w - 2.0).abs() < 0.25, "{sg} {w}");
    assert!(r.steadiness.unwrap() > 0.01 && r.cycle_change.unwrap() > 1e-3);
    assert!(e.cycle_bias_deg.unwrap() > 10.0, "{r:?}");
    assert!(e.bias_switches >= 3, "{r:?}");
    assert!(e.mean_deg.unwrap().abs() < 0.5 * e.cycle_bias_deg.unwrap());
    // The clean cycle has neither.
    let clean = worked(35.0, 45.0, 5.0, 600.0).result.engine.unwrap();
    assert!(clean.cycle_bias_deg.unwrap() < 1e-6 && clean.bias_switches == 0);
}

#[test]
fn worked_example_a1_12_threshold_between_a_small_cycle_and_divergence() {
    // a1 = 12 is linearly unstable at a0 = 20, wn = 2 (no stable a1 exists). With beta_l = 90 deg
    // small initial attitudes grow into a bounded oscillation (sigma ~0.80, w ~1.18 rad/s, not
    // quite periodic: steadiness ~0.02) and large ones diverge; measured threshold (300 s runs):
    // theta0 = 3.119 deg. With beta_l = 45 deg every start diverges (checked down to 0.001 deg).
    let (_, tl, _) = worked_loop(12.0, 90.0, 0.0);
    let make = |k: f64| {
        Ok(Excitation::state(
            InitialState {
                theta_deg: k,
                ..Default::default()
            }
            .to_state(&tl)?,
        ))
    };
    let th = bisect_threshold(
        &tl,
        make,
        0.01,
        5.0,
        1e-3,
        40,
        300.0,
        &TimeSimSettings::default(),
    )
    .unwrap();
    println!(
        "a1 12, 90 deg: threshold theta0 in [{}, {}] deg, {:?} -> {:?}, {} runs",
        th.lower, th.upper, th.below, th.above, th.runs
    );
    assert_eq!(th.above, Outcome::Diverged);
    assert!(matches!(
        th.below,
        Outcome::Oscillation | Outcome::LimitCycle
    ));
    assert!(th.lower > 2.5 && th.upper < 4.0, "{th:?}");
    assert!(th.upper - th.lower <= 1e-3 * th.upper);
    let small = worked(12.0, 90.0, 0.1, 300.0).result;
    assert!((sigma(&small).unwrap() - 0.8).abs() < 0.1 && (small.w.unwrap() - 1.18).abs() < 0.1);
    for theta0 in [0.001, 1.0] {
        let r = worked(12.0, 45.0, theta0, 300.0).result;
        assert_eq!(r.outcome, Outcome::Diverged, "theta0 {theta0}");
        assert!(r.t_final < 300.0 && sigma(&r).is_none());
    }
}

#[test]
fn a_linearly_stable_loop_returns_to_equilibrium_after_disturbances() {
    // a0 = 10, wn = 2, xi = 0.7 is linearly stable for 0.35 <= mu <= 1.2 (paper, figure 8(a));
    // mu = 0.7 gives a1 = 14.29. Small disturbances of every kind die out.
    let tl = Loop::lester(&Vehicle::max_q(), 10.0, 10.0 / 0.7, 0.7, 2.0, 90.0)
        .unwrap()
        .time_loop()
        .unwrap();
    let rest = InitialState::default().to_state(&tl).unwrap();
    let run = |x0: &[f64], d: Disturbance| {
        simulate_disturbed(&tl, x0, &d, 300.0, &TimeSimSettings::default())
            .unwrap()
            .result
    };
    for dist in [
        Disturbance::AttitudePulse {
            deg: 1.0,
            seconds: 2.0,
        },
        Disturbance::MomentPulse {
            rad_s2: 0.01,
            seconds: 1.0,
        },
    ] {
        let r = run(&rest, dist);
        assert_eq!(r.outcome, Outcome::Equilibrium, "{dist:?}: {r:?}");
    }
    let x0 = InitialState {
        theta_deg: 1.0,
        ..Default::default()
    }
    .to_state(&tl)
    .unwrap();
    let r = run(&x0, Disturbance::None);
    assert_eq!(r.outcome, Outcome::Equilibrium, "{r:?}");
    // A programmed attitude step settles too (to a biased equilibrium).
    let r = run(&rest, Disturbance::AttitudeStep { deg: 1.0 });
    assert_eq!(r.outcome, Outcome::Equilibrium, "{r:?}");
    assert!(r.engine.unwrap().mean_deg.unwrap().abs() > 1e-3);
}

#[test]
fn outcome_names_and_result_fields_in_json() {
    let r = worked(35.0, 45.0, 5.0, 60.0).result;
    let v = serde_json::to_value(&r).unwrap();
    for key in [
        "outcome",
        "amplitude",
        "sigma",
        "sigma_peak",
        "beta0_deg",
        "w",
        "period",
        "mean_deg",
        "stop_fraction",
        "theta_amp_deg",
        "events",
        "steps",
    ] {
        assert!(v.get(key).is_some(), "{key} missing: {v}");
    }
    for (o, name) in [
        (Outcome::Equilibrium, "equilibrium"),
        (Outcome::LimitCycle, "limit_cycle"),
        (Outcome::Oscillation, "oscillation"),
        (Outcome::Diverged, "diverged"),
    ] {
        assert_eq!(serde_json::to_value(o).unwrap(), name);
    }
}

fn invalid_name<T: std::fmt::Debug>(r: dfstab::Result<T>) -> String {
    match r {
        Err(Error::InvalidParameter { name, .. }) => name,
        other => panic!("expected an invalid parameter, got {other:?}"),
    }
}

#[test]
fn bad_input_is_a_typed_error_naming_the_parameter() {
    let v = Vehicle::max_q();
    assert_eq!(
        invalid_name(Loop::lester(&v, 20.0, 35.0, 0.4, 2.0, 91.0)),
        "beta_limit_deg"
    );
    assert_eq!(
        invalid_name(Loop::lester(&v, 20.0, 35.0, 0.4, 2.0, 0.0)),
        "beta_limit_deg"
    );
    assert_eq!(
        invalid_name(Loop::lester(&v, 20.0, 35.0, 0.4, -1.0, 90.0)),
        "wn"
    );
    assert_eq!(
        invalid_name(Loop::lester(&v, 20.0, 35.0, f64::NAN, 2.0, 90.0)),
        "xi"
    );
    assert_eq!(
        invalid_name(Loop::lester(&v, 20.0, f64::INFINITY, 0.4, 2.0, 90.0)),
        "a1"
    );
    let (l, tl, x0) = worked_loop(35.0, 90.0, 5.0);
    let s = TimeSimSettings::default();
    assert_eq!(invalid_name(simulate(&tl, &x0, 0.0, &s)), "t_end");
    assert_eq!(
        invalid_name(
            InitialState {
                beta_deg: 95.0,
                ..Default::default()
            }
            .to_state(&tl)
        ),
        "beta_init_deg"
    );
    assert_eq!(
        invalid_name(simulate_disturbed(
            &tl,
            &x0,
            &Disturbance::MomentPulse {
                rad_s2: 1.0,
                seconds: -1.0,
            },
            10.0,
            &s
        )),
        "moment-pulse seconds"
    );
    let bad = |f: fn(&mut TimeSimSettings)| {
        let mut b = s;
        f(&mut b);
        invalid_name(simulate(&tl, &x0, 10.0, &b))
    };
    assert_eq!(bad(|b| b.tolerances.rtol = 0.0), "rtol");
    assert_eq!(bad(|b| b.sample_dt = Some(0.0)), "sample_dt");
    assert_eq!(invalid_name(l.cycle_start(-1.0, 2.0)), "amplitude");
    // The same outcome at both ends of a bisection is reported, not guessed.
    let (_, tl45, _) = worked_loop(12.0, 45.0, 0.0);
    let make = |k: f64| {
        Ok(Excitation::state(
            InitialState {
                theta_deg: k,
                ..Default::default()
            }
            .to_state(&tl45)?,
        ))
    };
    let same = bisect_threshold(&tl45, make, 0.5, 1.0, 1e-2, 10, 100.0, &s);
    assert!(matches!(same, Err(Error::NoConvergence { .. })), "{same:?}");
}

/// Harmonic balance `G(jw) N(sigma, w/wn) = -1` (eq. 28) solved by Newton's method with
/// finite differences from `(sigma, w)`, with the describing function of `describing` (a small
/// test-local oracle of `balance`).
fn balance_near(a1: f64, bl: f64, sigma: f64, w: f64) -> Option<(f64, f64)> {
    use dfstab::describing::describing_function;
    use dfstab::linear::open_loop_g;
    let g = open_loop_g(&Vehicle::max_q().plant().ok()?, 20.0, a1);
    let f = |s: f64, w: f64| -> Option<num_complex::Complex64> {
        let n = describing_function(0.4, w / 2.0, s, bl).ok()?;
        Some(g.eval_jw(w) * n.n() + 1.0)
    };
    let (mut s, mut w) = (sigma, w);
    for _ in 0..40 {
        let r = f(s, w)?;
        if r.norm() < 1e-10 {
            return Some((s, w));
        }
        let (hs, hw) = (1e-6 * s, 1e-6 * w);
        let ds = (f(s + hs, w)? - r) / hs;
        let dw = (f(s, w + hw)? - r) / hw;
        // Solve [ds dw] [x y]^T = -r (2x2 real).
        let det = ds.re * dw.im - ds.im * dw.re;
        if det == 0.0 {
            return None;
        }
        let x = (-r.re * dw.im + r.im * dw.re) / det;
        let y = (-ds.re * r.im + ds.im * r.re) / det;
        s += x.clamp(-0.2 * s, 0.2 * s);
        w += y.clamp(-0.2 * w, 0.2 * w);
    }
    None
}

#[test]
fn worked_example_cycles_against_harmonic_balance() {
    // Measured: beta_l = 45 deg, simulated sigma 1.0674, w 2.1585; harmonic balance 1.0713, 2.1566
    // (0.4 % and 0.1 %). beta_l = 90 deg: harmonic balance 0.8918, 2.0164, the paper's "sigma ~0.9,
    // w ~2" (so the paper's figure 10 is drawn for 90 degrees); the simulated (switching) motion's
    // fundamental over the window is 0.92, 1.93 (3 % and 4 % off).
    let mut found = Vec::new();
    for bl in [45.0, 90.0] {
        let r = worked(35.0, bl, 5.0, 600.0).result;
        let (s, w) = (sigma(&r).unwrap(), r.w.unwrap());
        let (hs, hw) = balance_near(35.0, bl, s, w).expect("harmonic balance");
        println!("beta_l {bl}: simulated sigma {s:.4} w {w:.4}; harmonic balance {hs:.4} {hw:.4}");
        found.push((s, w, hs, hw));
    }
    let (s, w, hs, hw) = found[0];
    assert!((s / hs - 1.0).abs() < 0.01 && (w / hw - 1.0).abs() < 0.01);
    let (s, w, hs, hw) = found[1];
    assert!(
        (hs - 0.9).abs() < 0.05 && (hw - 2.0).abs() < 0.05,
        "{hs} {hw}"
    );
    assert!((s / hs - 1.0).abs() < 0.1 && (w / hw - 1.0).abs() < 0.1);
}

#[test]
fn verify_confirms_a_stable_cycle_and_brackets_an_unstable_one() {
    use dfstab::verify::verify_predictions;
    // Stable: the 45-degree cycle of a1 = 35 as harmonic balance predicts it (sigma 1.0713,
    // w 2.1566). Unstable: the paper's a1 = 12 intersection (sigma ~1.5, w ~0.8, figure 10(b)),
    // here with beta_l = 90 deg, where small motions stay bounded and large ones diverge.
    let l45 = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 45.0).unwrap();
    let p = |gain, sigma, w, stable| Prediction {
        gain,
        sigma,
        w,
        stable,
        branch: None,
    };
    let s = LoopVerifySettings::default();
    let rows = verify_predictions(&l45, &[p(35.0, 1.0713, 2.1566, true)], &s).unwrap();
    println!("{:?}", rows[0]);
    assert_eq!(rows[0].verdict, Verdict::Confirmed);
    assert!(rows[0].amplitude_error.unwrap().abs() < 0.01);
    let l90 = Loop::lester(&Vehicle::max_q(), 20.0, 12.0, 0.4, 2.0, 90.0).unwrap();
    let rows = verify_predictions(&l90, &[p(12.0, 1.5, 0.8, false)], &s).unwrap();
    println!("{:?}", rows[0]);
    assert_eq!(rows[0].verdict, Verdict::ThresholdFound);
    let (below, above) = rows[0].threshold_outcomes.unwrap();
    assert_ne!(below, above);
    assert_eq!(above, Outcome::Diverged);
}

#[test]
fn verify_along_the_harmonic_balance_predictions_of_the_worked_example() {
    use dfstab::verify::verify_loop;
    // Measured (300 s runs): 45 deg, a1 = 35: predicted 1.0713 / 2.1566 (touch), simulated
    // 1.0674 / 2.1585, confirmed (-0.4 %, +0.1 %). 90 deg, a1 = 35: predicted 0.8918 / 2.0164,
    // the simulation only on average (switching oscillation, +3 % / -4 %); a1 = 12: stable
    // one-sided 0.8045 / 1.1842 confirmed as a non-periodic oscillation, unstable dwell cycle
    // 2.052 / 0.637 bracketed by bisection on the start amplitude: bounded below sigma = 1.852,
    // divergence above (10 % below the prediction; the start is only the linearised cycle).
    let s = LoopVerifySettings::default();
    let l45 = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 45.0).unwrap();
    let rows = verify_loop(&l45, &[35.0], &s).unwrap();
    for r in &rows {
        println!(
            "45 deg: {} {:?} {:?} {:?} {:?}",
            r.predicted_ratio(),
            r.branch,
            r.verdict,
            r.amplitude_error,
            r.w_error
        );
    }
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0].verdict, Verdict::Confirmed);
    assert!(rows[0].amplitude_error.unwrap().abs() < 0.01 && rows[0].w_error.unwrap().abs() < 0.01);
    let l90 = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 90.0).unwrap();
    let rows = verify_loop(&l90, &[35.0, 12.0], &s).unwrap();
    for r in &rows {
        println!(
            "90 deg: gain {} sigma {} {:?} {:?} sim {:?} err {:?} {:?} threshold {:?} {:?}",
            r.gain,
            r.predicted_ratio(),
            r.branch,
            r.verdict,
            r.simulated.as_ref().map(|s| (s.outcome, s.sigma(), s.w)),
            r.amplitude_error,
            r.w_error,
            r.threshold_sigma(),
            r.threshold_outcomes
        );
    }
    assert!(rows.len() >= 3);
    for r in &rows {
        if r.predicted_stable {
            assert!(
                matches!(
                    r.verdict,
                    Verdict::Confirmed | Verdict::ConfirmedNotPeriodic
                ),
                "{r:?}"
            );
        } else {
            assert_eq!(r.verdict, Verdict::ThresholdFound, "{r:?}");
        }
    }
}

#[test]
fn boundary_driven_verify_checks_every_branch_of_the_worked_example() {
    use dfstab::balance::Stability;
    use dfstab::verify::{verify_boundaries, BoundaryVerifySettings};
    let l = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 45.0).unwrap();
    let settings = BoundaryVerifySettings::default();
    let rows = verify_boundaries(&l, &settings, &|_, _| {}).unwrap();
    let (branches, _) = l
        .boundaries(&dfstab::balance::ContinuationOptions::default(), false)
        .unwrap();
    for (bi, b) in branches.iter().enumerate() {
        if b.points
            .iter()
            .any(|p| p.sigma >= settings.sigma_min && p.stability != Stability::Indeterminate)
        {
            assert!(
                rows.iter().any(|r| r.branch_index == bi),
                "no row for branch {bi}"
            );
        }
    }
    // Ordered by branch, then point.
    for w in rows.windows(2) {
        assert!((w[0].branch_index, w[0].point_index) < (w[1].branch_index, w[1].point_index));
    }
    // Stable points near a1 = 35 agree with the prediction.
    let near: Vec<_> = rows
        .iter()
        .filter(|r| r.row.predicted_stable && (r.row.gain - 35.0).abs() < 15.0)
        .collect();
    assert!(!near.is_empty(), "{rows:#?}");
    for r in near {
        assert!(
            matches!(
                r.row.verdict,
                Verdict::Confirmed | Verdict::ConfirmedNotPeriodic
            ),
            "{r:#?}"
        );
        assert!(r.row.amplitude_error.unwrap().abs() < 0.1, "{r:#?}");
        assert!(r.row.w_error.unwrap().abs() < 0.1, "{r:#?}");
    }
    // Unstable rows: a threshold (or an honest NoThreshold), with the relative difference.
    for r in rows.iter().filter(|r| !r.row.predicted_stable) {
        assert_eq!(
            r.row.threshold_error.is_some(),
            r.row.threshold_sigma().is_some()
        );
    }
}
