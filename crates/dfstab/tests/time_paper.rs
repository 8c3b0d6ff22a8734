//! The paper's loop through the general time domain (`Loop::lester` on `time::sim`), against the
//! 5-state analog computer it replaced (`common::paper_sim`, the test oracle): the same motions
//! under every disturbance, the same outcomes and measured quantities of the worked example, the
//! engine's and the vehicle's fields, initial states in engineering units, and the general
//! loops' reference and input disturbances against closed forms.

// Exact comparisons are intended where a sample time is a multiple of the sample interval.
#![allow(clippy::float_cmp)]

mod common;

use dfstab::ode::Tolerances;
use std::collections::HashMap;

use common::paper_sim::{self, SimConfig};
use dfstab::feedback::Loop;
use dfstab::lti::StateSpace;
use dfstab::nonlinearity::Element;
use dfstab::plant::{BendingMode, Filter, MassProperties, SloshMode, VehicleLoop};
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::time::input::{Disturbance, InitialState};
use dfstab::time::measure::Outcome;
use dfstab::time::orbit::orbit_from_run;
use dfstab::time::orbit::OrbitSettings;
use dfstab::time::sim::{simulate_disturbed, TimeSimResult, TimeSimSettings};
use dfstab::time::TimeLoop;
use dfstab::vehicle::Vehicle;
use dfstab::Error;

/// The oracle's configuration of the paper's loop.
fn oracle(a0: f64, a1: f64, xi: f64, wn: f64, bl: f64, t_end: f64) -> SimConfig {
    let mut cfg = SimConfig::new(xi, wn, a0, a1);
    cfg.beta_limit_deg = bl;
    cfg.t_end = t_end;
    cfg
}

/// The same loop for the general time domain.
fn general(cfg: &SimConfig) -> TimeLoop {
    Loop::lester(
        &cfg.vehicle,
        cfg.a0,
        cfg.a1,
        cfg.xi,
        cfg.wn,
        cfg.beta_limit_deg,
    )
    .unwrap()
    .time_loop()
    .unwrap()
}

/// The oracle's start as the general loop's state vector.
fn start(cfg: &SimConfig, tl: &TimeLoop) -> Vec<f64> {
    let i = cfg.initial;
    InitialState {
        y_dot: i.y_dot,
        theta_deg: i.theta_deg,
        theta_dot_deg_s: i.theta_dot_deg_s,
        beta_deg: i.beta_deg,
        beta_dot_deg_s: i.beta_dot_deg_s,
    }
    .to_state(tl)
    .unwrap()
}

/// The oracle's disturbance for the general loop.
fn disturbance(d: paper_sim::Disturbance) -> Disturbance {
    match d {
        paper_sim::Disturbance::None => Disturbance::None,
        paper_sim::Disturbance::AttitudeStep { deg } => Disturbance::AttitudeStep { deg },
        paper_sim::Disturbance::AttitudePulse { deg, seconds } => {
            Disturbance::AttitudePulse { deg, seconds }
        }
        paper_sim::Disturbance::MomentPulse { rad_s2, seconds } => {
            Disturbance::MomentPulse { rad_s2, seconds }
        }
    }
}

/// The general run of the oracle's configuration with `settings`.
fn run_general(cfg: &SimConfig, settings: &TimeSimSettings) -> dfstab::time::sim::TimeSimulation {
    let tl = general(cfg);
    simulate_disturbed(
        &tl,
        &start(cfg, &tl),
        &disturbance(cfg.disturbance),
        cfg.t_end,
        settings,
    )
    .unwrap()
}

/// The general settings that integrate as the oracle does (atol 1e-12, the integrator's usual
/// step growth), sampled every `dt`.
fn like_oracle(dt: f64) -> TimeSimSettings {
    TimeSimSettings {
        tolerances: Tolerances::new(1e-10, 1e-12),
        max_step_growth: 10.0,
        sample_dt: Some(dt),
        ..TimeSimSettings::default()
    }
}

/// Largest difference of the sampled states at the common regular sample times, each
/// component relative to its largest magnitude over the oracle's run.
fn history_difference(cfg: &SimConfig, dt: f64) -> (f64, usize) {
    let mut c = cfg.clone();
    c.settings.sample_dt = Some(dt);
    let o = paper_sim::simulate(&c).unwrap();
    let g = run_general(cfg, &like_oracle(dt));
    let on_grid = |t: f64| ((t / dt).round() * dt - t).abs() <= 1e-12 * t.max(1.0);
    let gen: HashMap<u64, &Vec<f64>> = g
        .history
        .iter()
        .filter(|s| on_grid(s.t))
        .map(|s| (s.t.to_bits(), &s.state))
        .collect();
    let mut scale = [0.0f64; 5];
    for s in &o.history {
        for (k, v) in s.state.iter().enumerate() {
            scale[k] = scale[k].max(v.abs());
        }
    }
    let (mut worst, mut compared) = (0.0f64, 0);
    for s in o.history.iter().filter(|s| on_grid(s.t)) {
        if let Some(gs) = gen.get(&s.t.to_bits()) {
            compared += 1;
            for k in 0..5 {
                if scale[k] > 0.0 {
                    worst = worst.max((gs[k] - s.state[k]).abs() / scale[k]);
                }
            }
        }
    }
    (worst, compared)
}

/// The end of the oracle's run (earlier when it diverges).
fn o_end(c: &SimConfig) -> f64 {
    paper_sim::simulate(c).unwrap().result.t_final
}

/// The physical states of the rigid loop are the oracle's `(y', theta, theta', beta, beta')`:
/// the same motion sample by sample, for the worked example (touches, a bounded switching
/// oscillation, divergence) and under every disturbance of the paper (programmed-attitude step
/// and pulse, moment pulse), with the integration settings of the oracle.
#[test]
fn paper_loop_motions_match_the_oracle_under_every_disturbance() {
    let mut cases = Vec::new();
    for (a1, bl) in [(35.0, 45.0), (35.0, 90.0), (12.0, 90.0), (12.0, 45.0)] {
        let mut c = oracle(20.0, a1, 0.4, 2.0, bl, 20.0);
        c.initial.theta_deg = 5.0;
        c.initial.beta_deg = 10.0;
        cases.push(c);
    }
    let stable = oracle(10.0, 10.0 / 0.7, 0.7, 2.0, 90.0, 20.0);
    for d in [
        paper_sim::Disturbance::AttitudeStep { deg: 2.0 },
        paper_sim::Disturbance::AttitudePulse {
            deg: 3.0,
            seconds: 2.0,
        },
        paper_sim::Disturbance::MomentPulse {
            rad_s2: 0.05,
            seconds: 1.5,
        },
    ] {
        let mut c = stable.clone();
        c.disturbance = d;
        cases.push(c);
        // And the worked example with a stop that the pulse drives the engine onto.
        let mut c = oracle(20.0, 35.0, 0.4, 2.0, 20.0, 20.0);
        c.disturbance = d;
        cases.push(c);
    }
    for c in &cases {
        let (worst, compared) = history_difference(c, 0.05);
        println!(
            "a0 {} a1 {:.3} bl {}, {:?}: {compared} samples, worst relative difference {worst:.2e}",
            c.a0, c.a1, c.beta_limit_deg, c.disturbance
        );
        let expected = (c.t_end.min(o_end(c)) / 0.05) as usize;
        assert!(compared + 5 >= expected, "{compared} of {expected}");
        assert!(worst < 1e-6, "{c:?}: {worst:e}");
    }
}

/// The worked example's four cases (300 s from `theta0 = 5 deg`, default settings of both): the
/// same outcomes; the clean 45-degree cycle to 1e-7 in `sigma` and `w` with the engine's and the
/// vehicle's fields; the switching oscillation of 90 degrees within the spread of a motion that
/// is not periodic; divergence at about the same time.
#[test]
fn worked_example_outcomes_and_measures_match_the_oracle() {
    for (a1, bl) in [(35.0, 45.0), (35.0, 90.0), (12.0, 90.0), (12.0, 45.0)] {
        let mut c = oracle(20.0, a1, 0.4, 2.0, bl, 300.0);
        c.initial.theta_deg = 5.0;
        let o = paper_sim::simulate(&c).unwrap().result;
        let g = run_general(&c, &TimeSimSettings::default()).result;
        println!("a1 {a1} bl {bl}\n  oracle  {o:?}\n  general {g:?}");
        assert_eq!(g.outcome, o.outcome, "a1 {a1}, bl {bl}");
        let e = g.engine.unwrap();
        let v = g.vehicle.unwrap();
        let rel = |a: Option<f64>, b: Option<f64>| (a.unwrap() / b.unwrap() - 1.0).abs();
        match o.outcome {
            Outcome::LimitCycle => {
                assert!(rel(e.sigma, o.sigma) < 1e-7, "sigma");
                assert!(rel(g.w, o.w) < 1e-7, "w");
                assert!(rel(e.sigma_peak, o.sigma_peak) < 1e-7, "sigma_peak");
                assert!(
                    rel(v.theta_amp_deg, o.theta_amp_deg) < 1e-7,
                    "theta_amp_deg"
                );
                assert!((e.beta0_deg.unwrap() - bl * e.sigma.unwrap()).abs() < 1e-9);
                assert_eq!(e.stop_fraction, Some(0.0));
                assert!(
                    e.mean_deg.unwrap().abs() < 1e-4 && o.mean_deg.unwrap().abs() < 1e-4,
                    "{e:?}"
                );
                assert!(e.cycle_bias_deg.unwrap() < 1e-3 && e.bias_switches == 0);
                // Events over the whole run (a few dwells in the transient, then touches only):
                // the same motion, so the same counts.
                assert_eq!(
                    (e.impacts, e.touches, e.releases),
                    (o.impacts, o.touches, o.releases)
                );
            }
            Outcome::Oscillation => {
                assert!(rel(e.sigma, o.sigma) < 0.05, "sigma");
                assert!(rel(g.w, o.w) < 0.05, "w");
                if a1 == 35.0 {
                    assert!(e.cycle_bias_deg.unwrap() > 10.0 && e.bias_switches >= 3);
                    assert!(e.mean_deg.unwrap().abs() < 0.5 * e.cycle_bias_deg.unwrap());
                }
            }
            Outcome::Diverged => {
                assert!(e.sigma.is_none() && g.amplitude.is_none() && g.peak.is_none());
                assert!(v.theta_amp_deg.is_none());
                assert!(g.t_final < 300.0 && (g.t_final - o.t_final).abs() < 1.0);
            }
            Outcome::Equilibrium => panic!("no equilibrium in the worked example"),
        }
    }
}

/// A linearly stable loop (`a0 = 10`, `wn = 2`, `xi = 0.7`, `mu = 0.7`, figure 8(a)) returns to
/// equilibrium after every disturbance; a programmed-attitude step leaves the same biased
/// equilibrium as in the oracle.
#[test]
fn disturbances_die_out_on_a_stable_loop_and_a_step_leaves_the_oracles_bias() {
    let base = oracle(10.0, 10.0 / 0.7, 0.7, 2.0, 90.0, 300.0);
    for d in [
        paper_sim::Disturbance::AttitudePulse {
            deg: 1.0,
            seconds: 2.0,
        },
        paper_sim::Disturbance::MomentPulse {
            rad_s2: 0.01,
            seconds: 1.0,
        },
        paper_sim::Disturbance::AttitudeStep { deg: 1.0 },
    ] {
        let mut c = base.clone();
        c.disturbance = d;
        let o = paper_sim::simulate(&c).unwrap().result;
        let g = run_general(&c, &TimeSimSettings::default()).result;
        assert_eq!(g.outcome, Outcome::Equilibrium, "{d:?}: {g:?}");
        assert_eq!(o.outcome, Outcome::Equilibrium);
        assert!(g.window_start == o.window_start);
        let (gm, om) = (g.engine.unwrap().mean_deg.unwrap(), o.mean_deg.unwrap());
        println!("{d:?}: mean of beta_c {gm:e} deg (oracle {om:e})");
        assert!((gm - om).abs() < 1e-8 + 1e-6 * om.abs(), "{gm} {om}");
        if matches!(d, paper_sim::Disturbance::AttitudeStep { .. }) {
            assert!(gm.abs() > 1e-3);
        }
    }
}

/// The history: samples every `sample_dt` from 0 to `t_end`, plus the states just before and
/// after every event (as the oracle's), the engine angle never beyond the stops, `beta_c = e` and
/// `on_stop` with it; the state names of the vehicle loop.
#[test]
fn history_has_samples_and_both_sides_of_every_event() {
    let mut c = oracle(20.0, 35.0, 0.4, 2.0, 45.0, 30.0);
    c.initial.theta_deg = 5.0;
    let settings = TimeSimSettings {
        sample_dt: Some(0.05),
        ..TimeSimSettings::default()
    };
    let sim = run_general(&c, &settings);
    let h = &sim.history;
    assert!(h.windows(2).all(|p| p[1].t >= p[0].t));
    assert_eq!(h.first().unwrap().t, 0.0);
    assert_eq!(h.last().unwrap().t, 30.0);
    assert_eq!(
        h.len(),
        601 + 2 * sim.result.events,
        "{}",
        sim.result.events
    );
    let bl = 45f64.to_radians();
    assert!(h.iter().all(|s| s.state[3].abs() <= bl));
    let tl = general(&c);
    assert_eq!(
        tl.state_names(),
        ["y_dot", "theta", "theta_dot", "beta", "beta_dot"]
    );
    // beta_c = a0 (theta_p - theta) - a1 theta'.
    for s in h {
        let bc = -(20.0 * s.state[1] + 35.0 * s.state[2]);
        assert!((s.e - bc).abs() <= 1e-12 * bc.abs().max(1.0));
        assert!(
            (s.u - s.state[3].sin()).abs() <= 4e-16,
            "{s:?} {}",
            s.state[3].sin()
        );
    }
    // The oracle's history has the same length (same events).
    let mut oc = c.clone();
    oc.settings.sample_dt = Some(0.05);
    let o = paper_sim::simulate(&oc).unwrap();
    assert_eq!(o.history.len(), 601 + 2 * o.result.events);
    // An on-stop history: a pulse pushes the engine onto a 20-degree stop where it dwells.
    let mut c = oracle(20.0, 35.0, 0.4, 2.0, 20.0, 10.0);
    c.disturbance = paper_sim::Disturbance::AttitudePulse {
        deg: 5.0,
        seconds: 1.0,
    };
    let sim = run_general(&c, &settings);
    let on = sim.history.iter().filter(|s| s.on_stop()).count();
    assert!(on > 0, "{:?}", sim.result);
    assert!(sim.result.engine.unwrap().impacts > 0);
}

fn rich_vehicle() -> VehicleLoop {
    VehicleLoop {
        vehicle: Vehicle::max_q(),
        bending: vec![BendingMode::new(18.0, 0.01, 2000.0, -0.0002)],
        slosh: vec![SloshMode {
            mass_ratio: 0.05,
            station: 150.0,
            frequency: 4.0,
            damping: 0.002,
        }],
        filters: vec![Filter::low_pass_2(25.0, 0.5)],
        mass: Some(MassProperties {
            gyration_radius: 400.0,
            axial_acceleration: 500.0,
        }),
        delay: 0.0,
        history: Default::default(),
        actuator: Default::default(),
    }
}

fn vehicle_loop(plant: VehicleLoop, a1: f64, bl: f64) -> Loop {
    dfstab::loopfile::LoopSpec::Vehicle {
        plant,
        a0: 20.0,
        a1,
        xi: 0.4,
        wn: 2.0,
        beta_limit_deg: bl,
    }
    .build()
    .unwrap()
}

/// Initial states in engineering units go onto the physical states of any vehicle loop (bending,
/// slosh and filter states at rest); bad ones are refused by name, as the paper's path did.
#[test]
fn initial_states_in_engineering_units_and_their_checks() {
    let tl = vehicle_loop(rich_vehicle(), 35.0, 45.0)
        .time_loop()
        .unwrap();
    let names = tl.state_names();
    assert_eq!(&names[..3], ["y_dot", "theta", "theta_dot"]);
    assert_eq!(names.len(), tl.state_len());
    assert_eq!(&names[names.len() - 2..], ["beta", "beta_dot"]);
    assert!(names.iter().any(|n| n == "bending0_q") && names.iter().any(|n| n == "slosh0_xi"));
    let init = InitialState {
        y_dot: 1.0,
        theta_deg: 2.0,
        theta_dot_deg_s: -3.0,
        beta_deg: 4.0,
        beta_dot_deg_s: 5.0,
    };
    let x = init.to_state(&tl).unwrap();
    let n = tl.order();
    assert_eq!(x[0], 1.0);
    assert_eq!(x[1], 2f64.to_radians());
    assert_eq!(x[2], (-3f64).to_radians());
    assert!(x[3..n].iter().all(|&v| v == 0.0));
    assert_eq!(x[n], 4f64.to_radians());
    assert_eq!(x[n + 1], 5f64.to_radians());
    let named = |i: InitialState| match i.to_state(&tl) {
        Err(Error::InvalidParameter { name, .. }) => name,
        other => panic!("{other:?}"),
    };
    assert_eq!(
        named(InitialState {
            beta_deg: 46.0,
            ..init
        }),
        "beta_init_deg"
    );
    assert_eq!(
        named(InitialState {
            y_dot: f64::NAN,
            ..init
        }),
        "y_dot0"
    );
    // An attitude beyond the divergence bound is refused at the start.
    let x = InitialState {
        theta_deg: 50.0,
        ..init
    }
    .to_state(&tl)
    .unwrap();
    let r = dfstab::time::sim::simulate(&tl, &x, 10.0, &TimeSimSettings::default());
    assert!(
        matches!(&r, Err(Error::InvalidParameter { name, .. }) if name == "theta0_deg"),
        "{r:?}"
    );
    // A loop without a vehicle has no engineering-unit start and no attitude disturbance.
    let siso = TimeLoop::new(
        StateSpace::from_tf(&Tf::new(Poly::new(vec![1.0]), Poly::new(vec![1.0, 1.0])).unwrap())
            .unwrap(),
        Element::engine(0.4, 2.0, 30.0).unwrap(),
    )
    .unwrap();
    assert!(init.to_state(&siso).is_err());
    let r = simulate_disturbed(
        &siso,
        &[0.0; 3],
        &Disturbance::AttitudeStep { deg: 1.0 },
        10.0,
        &TimeSimSettings::default(),
    );
    assert!(matches!(r, Err(Error::InvalidParameter { .. })), "{r:?}");
    let r = simulate_disturbed(
        &tl,
        &vec![0.0; tl.state_len()],
        &Disturbance::MomentPulse {
            rad_s2: 1.0,
            seconds: -1.0,
        },
        10.0,
        &TimeSimSettings::default(),
    );
    assert!(
        matches!(&r, Err(Error::InvalidParameter { name, .. }) if name == "moment-pulse seconds"),
        "{r:?}"
    );
}

/// The inputs of a vehicle with bending, slosh and a filter. The programmed attitude acts through
/// the filter: at the equilibrium of a linearly stable gain after a small step `theta_p`, `e`
/// is the linear loop's steady state `e = -C x + d w`, `x = -(A - B C)^-1 (B d + b) w` (the
/// engine at rest, `gamma = sin(beta) ~ beta`). The moment goes through the slosh mass matrix as
/// the control moment does: with `control_force = 0`, `B = control_moment * moment_b`.
#[test]
fn attitude_and_moment_inputs_of_a_vehicle_with_modes_and_filters() {
    let l = dfstab::loopfile::LoopSpec::Vehicle {
        plant: rich_vehicle(),
        a0: 10.0,
        a1: 10.0 / 0.7,
        xi: 0.7,
        wn: 2.0,
        beta_limit_deg: 90.0,
    }
    .build()
    .unwrap();
    let tl = l.time_loop().unwrap();
    let x0 = vec![0.0; tl.state_len()];
    let s = TimeSimSettings::default();
    let deg = 0.01;
    let run = simulate_disturbed(&tl, &x0, &Disturbance::AttitudeStep { deg }, 1000.0, &s).unwrap();
    let step = &run.result;
    assert_eq!(step.outcome, Outcome::Equilibrium, "{step:?}");
    let ss = &tl.linear;
    let inp = &tl.vehicle.as_ref().unwrap().inputs;
    let w = deg.to_radians();
    let m = &ss.a - &ss.b * ss.c.transpose();
    let rhs = (&ss.b * inp.attitude_d + &inp.attitude_b) * w;
    let x = -m.lu().solve(&rhs).unwrap();
    let e = -ss.c.dot(&x) + inp.attitude_d * w;
    let xf = nalgebra::DVector::from_column_slice(&run.final_state[..tl.order()]);
    let e_end = -ss.c.dot(&xf) + inp.attitude_d * w;
    println!("settled e {e_end:e}, linear steady state {e:e}");
    assert!(
        inp.attitude_b.iter().any(|&b| b != 0.0),
        "the filter takes theta_p"
    );
    assert!((e_end / e - 1.0).abs() < 1e-6, "{step:?} vs {e}");
    let pulse = simulate_disturbed(
        &tl,
        &x0,
        &Disturbance::MomentPulse {
            rad_s2: 0.01,
            seconds: 1.0,
        },
        300.0,
        &s,
    )
    .unwrap()
    .result;
    // The slosh mode (damping 0.002) rings down slowly after the pulse; at rest again, `e = 0`.
    assert_eq!(pulse.outcome, Outcome::Equilibrium, "{pulse:?}");
    assert!(
        pulse.bias.unwrap().abs() < 0.2 * pulse.peak.unwrap(),
        "{pulse:?}"
    );
    // The moment through the mass matrix.
    let mut plant = rich_vehicle();
    plant.vehicle.control_force = 0.0;
    let cm = plant.vehicle.control_moment;
    let ss = plant.state_space(20.0, 35.0).unwrap();
    let inp = plant.disturbance_inputs(20.0, 35.0).unwrap();
    assert!(
        inp.moment_b[0] != 0.0,
        "the slosh mass couples the moment into y'"
    );
    // The rigid body and the slosh mode (the bending mode takes the engine's force directly,
    // not a moment).
    for k in 0..5 {
        assert!(
            (ss.b[k] - cm * inp.moment_b[k]).abs() <= 1e-12 * ss.b.amax(),
            "{k}"
        );
    }
    assert!(inp.moment_b.iter().skip(5).all(|&b| b == 0.0));
}

fn first_order(element: StaticNonlinearity) -> TimeLoop {
    TimeLoop::new(
        StateSpace::from_tf(&Tf::new(Poly::new(vec![1.0]), Poly::new(vec![1.0, 1.0])).unwrap())
            .unwrap(),
        Element::Static { element },
    )
    .unwrap()
}

/// A reference added to `e` and an input added to `u`, on `L = 1/(s + 1)` with a saturation
/// that never saturates (the loop is linear): `e = r - y` settles at `r/2`, and an input `d`
/// leaves `e = -d/2`; after a reference pulse of height `r` for 1 s,
/// `e(t) = -(r/2) (1 - exp(-2)) exp(-2 (t - 1))`.
#[test]
fn reference_and_input_disturbances_on_a_general_loop_match_closed_forms() {
    let tl = first_order(StaticNonlinearity::Saturation {
        slope: 1.0,
        breakpoint: 100.0,
    });
    let s = TimeSimSettings::default();
    let bias = |d: Disturbance| -> TimeSimResult {
        simulate_disturbed(&tl, &[0.0], &d, 60.0, &s)
            .unwrap()
            .result
    };
    let r = bias(Disturbance::ReferenceStep { value: 0.1 });
    assert_eq!(r.outcome, Outcome::Equilibrium);
    assert!((r.bias.unwrap() - 0.05).abs() < 1e-9, "{r:?}");
    assert!(r.engine.is_none() && r.vehicle.is_none());
    let r = bias(Disturbance::InputStep { value: 0.1 });
    assert!((r.bias.unwrap() + 0.05).abs() < 1e-9, "{r:?}");
    let pulse = simulate_disturbed(
        &tl,
        &[0.0],
        &Disturbance::ReferencePulse {
            value: 1.0,
            seconds: 1.0,
        },
        3.0,
        &TimeSimSettings {
            sample_dt: Some(0.5),
            ..s
        },
    )
    .unwrap();
    for smp in &pulse.history {
        let t = smp.t;
        let exact = if t < 1.0 {
            1.0 - 0.5 * (1.0 - (-2.0 * t).exp())
        } else {
            -0.5 * (1.0 - (-2.0f64).exp()) * (-2.0 * (t - 1.0)).exp()
        };
        assert!((smp.e - exact).abs() < 1e-9, "t {t}: {} vs {exact}", smp.e);
    }
    assert!(pulse.history.iter().any(|s| s.t == 2.0));
    // The input pulse: y' = -2 y + d, e = -y.
    let ip = simulate_disturbed(
        &tl,
        &[0.0],
        &Disturbance::InputPulse {
            value: 1.0,
            seconds: 1.0,
        },
        3.0,
        &TimeSimSettings {
            sample_dt: Some(0.5),
            ..s
        },
    )
    .unwrap();
    for smp in &ip.history {
        let t = smp.t;
        let y = if t < 1.0 {
            0.5 * (1.0 - (-2.0 * t).exp())
        } else {
            0.5 * (1.0 - (-2.0f64).exp()) * (-2.0 * (t - 1.0)).exp()
        };
        assert!((smp.e + y).abs() < 1e-9, "t {t}: {} vs {}", smp.e, -y);
    }
}

/// The engine's and the vehicle's fields of an exact orbit of the paper's loop (90 deg,
/// `a1 = 35`) against the paper path's orbit as `dfstab orbit` printed it before the general
/// path took over (section `theta' = 0`, finite-difference Jacobian: `/work/baseline/orbit.json`):
/// every one of them is a property of the orbit, not of the section.
#[test]
fn engine_and_vehicle_fields_of_an_orbit_match_the_paper_path() {
    let l = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 90.0).unwrap();
    let tl = l.time_loop().unwrap();
    let x0 = InitialState {
        theta_deg: 5.0,
        ..Default::default()
    }
    .to_state(&tl)
    .unwrap();
    let run = dfstab::time::sim::simulate(&tl, &x0, 300.0, &TimeSimSettings::default()).unwrap();
    let o = orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap();
    let e = o.engine.unwrap();
    let v = o.vehicle.unwrap();
    println!("{o:?}");
    let close = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol * b.abs().max(1.0);
    assert!(close(o.period, 3.1207218659037217, 1e-9));
    assert!(close(e.sigma, 0.8930823899658772, 1e-8));
    assert!(close(e.beta0_deg, 80.37741509692896, 1e-8));
    assert!(close(e.sigma_peak, 0.9222043724005607, 1e-8));
    assert!(close(v.theta_amp_deg.unwrap(), 1.0838348963563562, 1e-8));
    assert!(e.mean_deg.abs() < 1e-6);
    assert_eq!(e.stop_fraction, 0.0);
    assert_eq!((e.impacts, e.touches, e.releases), (0, 2, 0));
    assert!(close(o.spectral_radius, 1.6502078983299706, 1e-5));
    // In JSON the engine's and the vehicle's fields sit beside the others.
    let j = serde_json::to_value(&o).unwrap();
    for k in [
        "sigma",
        "beta0_deg",
        "sigma_peak",
        "theta_amp_deg",
        "touches",
        "amplitude",
    ] {
        assert!(j.get(k).is_some(), "{k}: {j}");
    }
    let j = serde_json::to_value(&run.result).unwrap();
    for k in [
        "sigma",
        "sigma_peak",
        "beta0_deg",
        "mean_deg",
        "stop_fraction",
        "impacts",
        "touches",
        "releases",
        "cycle_bias_deg",
        "bias_switches",
        "theta_amp_deg",
        "amplitude",
        "outcome",
    ] {
        assert!(j.get(k).is_some(), "{k}: {j}");
    }
    let back: TimeSimResult = serde_json::from_value(j).unwrap();
    assert_eq!(back, run.result);
    // A loop without the engine carries none of them.
    let plain = dfstab::time::sim::simulate(
        &first_order(StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 1.0,
        }),
        &[0.5],
        10.0,
        &TimeSimSettings::default(),
    )
    .unwrap();
    let j = serde_json::to_value(&plain.result).unwrap();
    assert!(
        j.get("sigma").is_none() && j.get("theta_amp_deg").is_none(),
        "{j}"
    );
    let back: TimeSimResult = serde_json::from_value(j).unwrap();
    assert_eq!(back, plain.result);
}

/// The linearised cycle start of the general loop is the oracle's `near_cycle_initial` for the
/// paper's loop at a harmonic-balance cycle (both put `beta_c = beta0 sin(w t)` on the
/// linearised motion at `t = 0`; the general one through `N`, so they agree where `1 + N L = 0`).
#[test]
fn cycle_start_is_the_oracles_near_cycle_initial() {
    for (a1, bl) in [(35.0, 45.0), (12.0, 90.0)] {
        let c = oracle(20.0, a1, 0.4, 2.0, bl, 300.0);
        let l = Loop::lester(&c.vehicle, 20.0, a1, 0.4, 2.0, bl).unwrap();
        let tl = l.time_loop().unwrap();
        let case = l.case(l.search_box(), false).unwrap();
        assert!(!case.limit_cycles.cycles.is_empty());
        for cy in &case.limit_cycles.cycles {
            let i = paper_sim::near_cycle_initial(&c, cy.sigma, cy.w).unwrap();
            let want = InitialState {
                y_dot: i.y_dot,
                theta_deg: i.theta_deg,
                theta_dot_deg_s: i.theta_dot_deg_s,
                beta_deg: i.beta_deg,
                beta_dot_deg_s: i.beta_dot_deg_s,
            }
            .to_state(&tl)
            .unwrap();
            let got = l.cycle_start(cy.sigma, cy.w).unwrap();
            println!("a1 {a1} sigma {}: {got:?}\n        {want:?}", cy.sigma);
            for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                assert!((g - w).abs() <= 1e-8 * w.abs().max(1e-3), "{k}: {g} {w}");
            }
        }
    }
}
