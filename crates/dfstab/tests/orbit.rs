//! Exact periodic orbits of the paper's loop (`time::orbit` on `Loop::lester`) against
//! independent references: long settled runs, the growth or decay of deviations along simulated
//! runs (the leading Floquet multiplier measured without any derivative), and the basin boundary a
//! saddle must be.

use dfstab::feedback::Loop;
use dfstab::time::input::InitialState;
use dfstab::time::measure::Outcome;
use dfstab::time::orbit::{find_orbit, orbit_from_run, LoopOrbit, OrbitSettings, OrbitStability};
use dfstab::time::sim::{simulate, TimeSimSettings, TimeSimulation};
use dfstab::time::{TimeLoop, THETA};
use dfstab::vehicle::Vehicle;
use dfstab::verify::{verify_loop, LoopVerifySettings};
use dfstab::Error;

/// The worked example (a0 = 20, wn = 2, xi = 0.4) with rate gain `a1` and stop `bl` degrees.
fn worked(a1: f64, bl: f64) -> (Loop, TimeLoop) {
    let l = Loop::lester(&Vehicle::max_q(), 20.0, a1, 0.4, 2.0, bl).unwrap();
    let tl = l.time_loop().unwrap();
    (l, tl)
}

/// A run of the worked example from `theta0` degrees.
fn run_from(tl: &TimeLoop, theta0: f64, t_end: f64) -> TimeSimulation {
    let x0 = InitialState {
        theta_deg: theta0,
        ..Default::default()
    }
    .to_state(tl)
    .unwrap();
    simulate(tl, &x0, t_end, &TimeSimSettings::default()).unwrap()
}

/// A run from the section point `y` of an orbit with its attitude scaled by `1 + eps`.
fn run_at(tl: &TimeLoop, y: &[f64], eps: f64, t_end: f64) -> TimeSimulation {
    let mut x = y.to_vec();
    x[THETA] *= 1.0 + eps;
    simulate(tl, &x, t_end, &TimeSimSettings::default()).unwrap()
}

/// Per-cycle ratios of the attitude deviation from the orbit at the section, over the crossings
/// where it lies in `[lo, hi]` rad (above the integration noise, below the nonlinear range).
fn deviation_ratios(run: &TimeSimulation, orbit: &LoopOrbit, lo: f64, hi: f64) -> Vec<f64> {
    let d: Vec<f64> = run
        .crossings
        .iter()
        .map(|c| c.state[THETA] - orbit.state[THETA])
        .collect();
    d.windows(2)
        .filter(|p| {
            let (a, b) = (p[0].abs(), p[1].abs());
            a >= lo && a <= hi && b >= lo && b <= hi
        })
        .map(|p| p[1] / p[0])
        .collect()
}

#[test]
fn a_stable_orbit_is_the_settled_run_and_its_multiplier_is_the_decay_rate() {
    // beta_l = 45 deg, a1 = 35: the clean limit cycle (sigma 1.0674, w 2.1585 from a 300 s run,
    // periodic to ~1e-11). Newton from the last crossing lands on it; the leading multiplier
    // (0.7727, real) is the per-cycle decay of the deviation along the run itself.
    let (_, tl) = worked(35.0, 45.0);
    let run = run_from(&tl, 5.0, 300.0);
    assert_eq!(run.result.outcome, Outcome::LimitCycle);
    let o = orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap();
    println!("{o:#?}");
    assert_eq!(o.stability, OrbitStability::Stable);
    assert!(o.residual <= 1e-9);
    assert_eq!(o.multipliers.len(), 4);
    assert!(o.multipliers.iter().all(|m| m.abs < 1.0));
    let e = o.engine.unwrap();
    let (s, w) = (run.result.sigma().unwrap(), run.result.w.unwrap());
    assert!((e.sigma / s - 1.0).abs() < 1e-7, "{} {}", e.sigma, s);
    assert!((o.w / w - 1.0).abs() < 1e-7, "{} {}", o.w, w);
    assert!((o.period - run.result.period.unwrap()).abs() < 1e-6);
    assert!(e.mean_deg.abs() < 1e-6, "a symmetric cycle has no bias");
    assert_eq!((e.impacts, e.touches, e.releases), (0, 2, 0));
    // The decay of the deviation along the run, where it is between 1e-9 and 1e-4 rad.
    let ratios = deviation_ratios(&run, &o, 1e-9, 1e-4);
    println!("decay ratios {ratios:?}");
    assert!(ratios.len() >= 10, "{ratios:?}");
    let mu = o.multipliers[0];
    assert!(mu.im.abs() < 1e-9 && mu.re > 0.0);
    let tail = &ratios[ratios.len() - 6..];
    for r in tail {
        assert!(
            (r / mu.re - 1.0).abs() < 1e-3,
            "ratio {r} vs multiplier {}",
            mu.re
        );
    }
}

#[test]
fn the_symmetric_90_degree_orbit_exists_is_unstable_and_grows_at_its_multiplier() {
    // beta_l = 90 deg, a1 = 35: the run never settles (it switches between mirror-image one-sided
    // oscillations). The symmetric cycle harmonic balance predicts (sigma 0.8918, w 2.0164)
    // exists as an exact orbit within 0.2 % (0.8931, 2.0134) but is unstable, with two
    // multipliers outside the unit circle (1.650, 1.199): the describing function gets the
    // orbit right and its stability wrong. A start 1e-10 off the orbit grows by the leading
    // multiplier per cycle.
    let (_, tl) = worked(35.0, 90.0);
    let run = run_from(&tl, 5.0, 300.0);
    assert_eq!(run.result.outcome, Outcome::Oscillation);
    let o = orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap();
    println!("{o:#?}");
    let e = o.engine.unwrap();
    assert_eq!(o.stability, OrbitStability::Unstable);
    assert!((e.sigma / 0.8918 - 1.0).abs() < 0.01 && (o.w / 2.0164 - 1.0).abs() < 0.01);
    assert!(e.mean_deg.abs() < 1e-6);
    let outside = o.multipliers.iter().filter(|m| m.abs > 1.0).count();
    assert_eq!(outside, 2, "{:?}", o.multipliers);
    let perturbed = run_at(&tl, &o.state, 1e-10, 120.0);
    let ratios = deviation_ratios(&perturbed, &o, 1e-8, 1e-4);
    println!("growth ratios {ratios:?}");
    assert!(ratios.len() >= 6, "{ratios:?}");
    let mu = o.multipliers[0].re;
    for r in &ratios[ratios.len() - 4..] {
        assert!((r / mu - 1.0).abs() < 5e-3, "ratio {r} vs multiplier {mu}");
    }
}

#[test]
fn the_one_sided_12_degree_orbit_loses_stability_by_a_flip() {
    // beta_l = 90 deg, a1 = 12: harmonic balance predicts a stable one-sided cycle (0.8045,
    // 1.1842); the exact orbit is there (0.8031, 1.1830) with a multiplier near -1.195: a flip
    // (period-doubling) instability, which is why the per-cycle bias of the run alternates.
    let (_, tl) = worked(12.0, 90.0);
    let run = run_from(&tl, 1.0, 300.0);
    assert_ne!(run.result.outcome, Outcome::Diverged);
    assert!(run.result.engine.unwrap().bias_switches > 0);
    let o = orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap();
    println!("{o:#?}");
    let e = o.engine.unwrap();
    assert!((e.sigma / 0.8045 - 1.0).abs() < 0.01 && (o.w / 1.1842 - 1.0).abs() < 0.01);
    assert!(e.mean_deg.abs() > 0.1, "one-sided: biased");
    let m = o.multipliers[0];
    assert!(m.re < -1.0 && m.im.abs() < 1e-9, "{m:?}");
    assert_eq!(o.stability, OrbitStability::Unstable);
}

#[test]
fn the_saddle_at_the_threshold_separates_the_basins() {
    // beta_l = 90 deg, a1 = 12: the unstable cycle harmonic balance predicts (dwell, sigma
    // 2.052, w 0.637) is bracketed by bisection; the saddle measured between the runs just
    // below and above the threshold is sigma 1.168, w 0.948 (a dwell cycle, 25 % of the period
    // on the stops, one multiplier 1.584 outside the unit circle). It is the basin boundary:
    // starts a relative 1e-6 to either side of it go to the bounded oscillation and to
    // divergence; a start on it repeats for many periods.
    let (l, tl) = worked(12.0, 90.0);
    let rows = verify_loop(&l, &[12.0], &LoopVerifySettings::default()).unwrap();
    let row = rows
        .iter()
        .find(|r| !r.predicted_stable)
        .expect("an unstable prediction");
    println!("{row:#?}");
    let o = row.orbit.as_ref().expect("the saddle");
    assert_eq!(o.stability, OrbitStability::Unstable);
    assert_eq!(row.stability_agrees, Some(true));
    assert_eq!(o.multipliers.iter().filter(|m| m.abs > 1.0).count(), 1);
    assert!(o.engine.unwrap().stop_fraction > 0.05, "a dwell cycle");
    // The row's simulated-vs-predicted differences are the saddle's.
    assert_eq!(row.amplitude_error, row.orbit_amplitude_error);
    assert!(
        (row.amplitude_error.unwrap() - (o.amplitude / row.predicted_amplitude - 1.0)).abs()
            < 1e-15
    );
    let mut fates = Vec::new();
    for sign in [-1.0, 1.0] {
        let r = run_at(&tl, &o.state, sign * 1e-6, 300.0);
        fates.push(r.result.outcome);
    }
    println!("fates {fates:?}");
    assert_eq!(
        fates.iter().filter(|f| **f == Outcome::Diverged).count(),
        1,
        "{fates:?}"
    );
    // On the orbit: the first five returns repeat the section state.
    let on = run_at(&tl, &o.state, 0.0, 6.0 * o.period);
    assert!(on.crossings.len() >= 5);
    for c in &on.crossings[..5] {
        assert!(
            (c.state[THETA] - o.state[THETA]).abs() < 1e-7 * o.state[THETA].abs(),
            "{c:?}"
        );
    }
    for (k, c) in on.crossings[..5].iter().enumerate() {
        assert!((c.t - (k + 1) as f64 * o.period).abs() < 1e-6, "{c:?}");
    }
}

#[test]
fn bad_inputs_are_named_and_failures_are_reported() {
    let (_, tl) = worked(35.0, 45.0);
    let run = run_from(&tl, 5.0, 60.0);
    let g = run.crossings.last().unwrap().state.clone();
    let s = OrbitSettings::default();
    let name = |e: Error| match e {
        Error::InvalidParameter { name, .. } => name,
        other => panic!("not an InvalidParameter: {other}"),
    };
    assert_eq!(name(find_orbit(&tl, &g, -1.0, &s).unwrap_err()), "period");
    let mut nan = g.clone();
    nan[1] = f64::NAN;
    assert_eq!(
        name(find_orbit(&tl, &nan, 2.9, &s).unwrap_err()),
        "initial[1]"
    );
    for (field, bad) in [
        (
            "tol",
            OrbitSettings {
                tol: 0.0,
                ..Default::default()
            },
        ),
        (
            "fd_step",
            OrbitSettings {
                fd_step: f64::NAN,
                ..Default::default()
            },
        ),
        (
            "max_return",
            OrbitSettings {
                max_return: 0.5,
                ..Default::default()
            },
        ),
    ] {
        assert_eq!(name(find_orbit(&tl, &g, 2.9, &bad).unwrap_err()), field);
    }
    // A diverged run has no orbit near its end; too few iterations is a non-convergence.
    let (_, tl45) = worked(12.0, 45.0);
    let diverged = run_from(&tl45, 5.0, 100.0);
    assert_eq!(diverged.result.outcome, Outcome::Diverged);
    assert!(matches!(
        orbit_from_run(&tl45, &diverged, &s),
        Err(Error::NoConvergence { .. })
    ));
    let (_, tl90) = worked(35.0, 90.0);
    let far = run_from(&tl90, 5.0, 300.0);
    let one = OrbitSettings {
        max_iter: 1,
        ..Default::default()
    };
    match orbit_from_run(&tl90, &far, &one) {
        Err(Error::NoConvergence { detail, .. }) => assert!(detail.contains("Newton"), "{detail}"),
        other => panic!("expected a non-convergence, got {other:?}"),
    }
}

#[test]
fn verify_rows_with_orbits_are_identical_on_one_and_two_threads() {
    let (l, _) = worked(35.0, 90.0);
    let settings = LoopVerifySettings {
        t_end: 200.0,
        threshold_t_end: 200.0,
        ..LoopVerifySettings::default()
    };
    let run = |threads: usize| -> String {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let rows = pool
            .install(|| verify_loop(&l, &[12.0, 35.0], &settings))
            .unwrap();
        assert!(rows.iter().filter(|r| r.orbit.is_some()).count() >= 2);
        serde_json::to_string(&rows).unwrap()
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(1));
}
