//! Regression tests of issue 14 in the library: extreme but finite parameters give a typed error
//! or a correct answer, never a panic, a hang or a quiet wrong answer; the streamed time history
//! is the collected one.

use std::ops::ControlFlow;

use dfstab::actuator::{all_steady_states, steady_state, EngineParams, MIN_ENUMERATION_OMEGA};
use dfstab::error::Error;
use dfstab::feedback::Loop;
use dfstab::linear::{log_grid, LoopParams, MAX_A0, MAX_GRID_POINTS};
use dfstab::time::input::{Disturbance, InitialState};
use dfstab::time::sim::{simulate, simulate_observed, TimeSimSettings};
use dfstab::vehicle::Vehicle;

fn invalid_name(e: Error) -> String {
    match e {
        Error::InvalidParameter { name, .. } => name,
        other => panic!("not an invalid parameter: {other}"),
    }
}

/// `--omega-ratio 1e-300` once panicked in `f64::clamp` (a reversed range), and 1e-12 ran for
/// minutes: the enumeration refuses the range it cannot finish, the default branch answers.
#[test]
fn tiny_frequency_ratios_are_refused_or_answered() {
    for om in [1e-300, 1e-12, 0.5 * MIN_ENUMERATION_OMEGA] {
        let p = EngineParams::new(0.4, om, 1.0).unwrap();
        assert_eq!(
            invalid_name(all_steady_states(&p).unwrap_err()),
            "omega-ratio"
        );
        let _ = steady_state(&p); // an answer or an error, not a panic
    }
    let p = EngineParams::new(0.4, MIN_ENUMERATION_OMEGA, 1.0).unwrap();
    assert!(!all_steady_states(&p).unwrap().is_empty());
}

/// `linear --a0 1e308` reported the stable a1 set (0, inf) beside a largest stable a0 of 15.27.
#[test]
fn gains_beyond_the_supported_range_are_refused() {
    assert_eq!(
        invalid_name(LoopParams::new(0.4, 2.0, 1e308).unwrap_err()),
        "a0"
    );
    assert!(LoopParams::new(0.4, 2.0, MAX_A0).is_ok());
    assert_eq!(
        invalid_name(LoopParams::new(0.4, 1e12, 20.0).unwrap_err()),
        "wn"
    );
    // Counts are checked before anything is allocated (usize::MAX once aborted).
    assert_eq!(
        invalid_name(log_grid(0.1, 10.0, usize::MAX).unwrap_err()),
        "points"
    );
    assert_eq!(
        invalid_name(log_grid(0.1, 10.0, MAX_GRID_POINTS + 1).unwrap_err()),
        "points"
    );
}

/// `--near-cycle 1e308:1e308` complained about `y_dot0 = NaN`, a value the user never set.
#[test]
fn an_overflowing_cycle_start_names_the_cycle() {
    let l = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 90.0).unwrap();
    assert_eq!(
        invalid_name(l.cycle_start(1e308, 1e308).unwrap_err()),
        "amplitude"
    );
}

/// The oracle of the streamed history is the collected one: same samples, bit for bit; a
/// `Break` ends the run early.
#[test]
fn streamed_history_is_the_collected_one() {
    let tl = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 45.0)
        .unwrap()
        .time_loop()
        .unwrap();
    let x0 = InitialState::default().to_state(&tl).unwrap();
    let s = TimeSimSettings {
        sample_dt: Some(0.05),
        ..TimeSimSettings::default()
    };
    let mut x = x0.clone();
    x[1] = 0.01;
    let collected = simulate(&tl, &x, 60.0, &s).unwrap();
    let mut streamed = Vec::new();
    let sim = simulate_observed(&tl, &x, &Disturbance::None, 60.0, &s, &mut |smp| {
        streamed.push(smp.clone());
        ControlFlow::Continue(())
    })
    .unwrap();
    assert!(sim.history.is_empty());
    assert_eq!(streamed, collected.history);
    assert_eq!(sim.result, collected.result);
    let mut n = 0;
    let stopped = simulate_observed(&tl, &x, &Disturbance::None, 60.0, &s, &mut |_| {
        n += 1;
        if n == 100 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })
    .unwrap();
    assert_eq!(n, 100);
    assert!(stopped.result.t_final < 60.0);
}

/// A vehicle with `control_moment = 0` was accepted and its report read "0 pass, 0 fail, 11
/// pending".
#[test]
fn a_vehicle_without_control_moment_is_refused() {
    let mut v = dfstab::vehicle::Vehicle::max_q();
    v.control_moment = 0.0;
    assert!(matches!(v.validate(), Err(Error::Vehicle(_))));
}
