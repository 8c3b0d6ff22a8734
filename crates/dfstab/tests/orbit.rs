//! Exact periodic orbits (`dfstab::orbit`) against independent references: long settled runs,
//! the growth or decay of deviations along simulated runs (the leading Floquet multiplier measured
//! without finite differences), and the basin boundary a saddle must be.

use dfstab::orbit::{find_orbit, orbit_from_run, OrbitSettings, OrbitStability, PeriodicOrbit};
use dfstab::simulate::{simulate, InitialState, Outcome, SimConfig, Simulation};
use dfstab::verify::{verify_balance, VerifySettings};
use dfstab::Error;

/// The worked example (a0 = 20, wn = 2, xi = 0.4) with rate gain `a1` and stop `bl` degrees.
fn worked(a1: f64, bl: f64, theta0: f64, t_end: f64) -> SimConfig {
    let mut c = SimConfig::new(0.4, 2.0, 20.0, a1);
    c.beta_limit_deg = bl;
    c.initial = InitialState {
        theta_deg: theta0,
        ..Default::default()
    };
    c.t_end = t_end;
    c
}

/// A start on the section state `y` (theta' = 0) with `theta` scaled by `1 + eps`.
fn start_at(cfg: &SimConfig, y: [f64; 5], eps: f64, t_end: f64) -> SimConfig {
    let mut c = cfg.clone();
    c.initial = InitialState {
        y_dot: y[0],
        theta_deg: (y[1] * (1.0 + eps)).to_degrees(),
        theta_dot_deg_s: 0.0,
        beta_deg: y[3].to_degrees(),
        beta_dot_deg_s: y[4].to_degrees(),
    };
    c.t_end = t_end;
    c
}

/// Per-cycle ratios of the attitude deviation from the orbit at the section, over the crossings
/// where it lies in `[lo, hi]` rad (above the integration noise, below the nonlinear range).
fn deviation_ratios(run: &Simulation, orbit: &PeriodicOrbit, lo: f64, hi: f64) -> Vec<f64> {
    let d: Vec<f64> = run
        .crossings
        .iter()
        .map(|c| c.y[1] - orbit.state[1])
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
    let cfg = worked(35.0, 45.0, 5.0, 300.0);
    let run = simulate(&cfg).unwrap();
    assert_eq!(run.result.outcome, Outcome::LimitCycle);
    let o = orbit_from_run(&cfg, &run, &OrbitSettings::default()).unwrap();
    println!("{o:#?}");
    assert_eq!(o.stability, OrbitStability::Stable);
    assert!(o.residual <= 1e-9);
    assert_eq!(o.multipliers.len(), 4);
    assert!(o.multipliers.iter().all(|m| m.abs < 1.0));
    let (s, w) = (run.result.sigma.unwrap(), run.result.w.unwrap());
    assert!((o.sigma / s - 1.0).abs() < 1e-7, "{} {}", o.sigma, s);
    assert!((o.w / w - 1.0).abs() < 1e-7, "{} {}", o.w, w);
    assert!((o.period - run.result.period.unwrap()).abs() < 1e-6);
    assert!(o.mean_deg.abs() < 1e-6, "a symmetric cycle has no bias");
    assert_eq!((o.impacts, o.touches, o.releases), (0, 2, 0));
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
    let cfg = worked(35.0, 90.0, 5.0, 300.0);
    let run = simulate(&cfg).unwrap();
    assert_eq!(run.result.outcome, Outcome::Oscillation);
    let o = orbit_from_run(&cfg, &run, &OrbitSettings::default()).unwrap();
    println!("{o:#?}");
    assert_eq!(o.stability, OrbitStability::Unstable);
    assert!((o.sigma / 0.8918 - 1.0).abs() < 0.01 && (o.w / 2.0164 - 1.0).abs() < 0.01);
    assert!(o.mean_deg.abs() < 1e-6);
    let outside = o.multipliers.iter().filter(|m| m.abs > 1.0).count();
    assert_eq!(outside, 2, "{:?}", o.multipliers);
    let perturbed = simulate(&start_at(&cfg, o.state, 1e-10, 120.0)).unwrap();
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
    let cfg = worked(12.0, 90.0, 1.0, 300.0);
    let run = simulate(&cfg).unwrap();
    assert_ne!(run.result.outcome, Outcome::Diverged);
    assert!(run.result.bias_switches > 0);
    let o = orbit_from_run(&cfg, &run, &OrbitSettings::default()).unwrap();
    println!("{o:#?}");
    assert!((o.sigma / 0.8045 - 1.0).abs() < 0.01 && (o.w / 1.1842 - 1.0).abs() < 0.01);
    assert!(o.mean_deg.abs() > 0.1, "one-sided: biased");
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
    let base = worked(12.0, 90.0, 0.0, 300.0);
    let rows = verify_balance(&base, &[12.0], &VerifySettings::default()).unwrap();
    let row = rows
        .iter()
        .find(|r| !r.predicted.stable)
        .expect("an unstable prediction");
    println!("{row:#?}");
    let o = row.orbit.as_ref().expect("the saddle");
    assert_eq!(o.stability, OrbitStability::Unstable);
    assert_eq!(row.stability_agrees, Some(true));
    assert_eq!(o.multipliers.iter().filter(|m| m.abs > 1.0).count(), 1);
    assert!(o.stop_fraction > 0.05, "a dwell cycle");
    // The row's simulated-vs-predicted differences are the saddle's.
    assert_eq!(row.sigma_error, row.orbit_sigma_error);
    assert!((row.sigma_error.unwrap() - (o.sigma / row.predicted.sigma - 1.0)).abs() < 1e-15);
    let mut fates = Vec::new();
    for sign in [-1.0, 1.0] {
        let r = simulate(&start_at(&base, o.state, sign * 1e-6, 300.0)).unwrap();
        fates.push(r.result.outcome);
    }
    println!("fates {fates:?}");
    assert_eq!(
        fates.iter().filter(|f| **f == Outcome::Diverged).count(),
        1,
        "{fates:?}"
    );
    // On the orbit: the first five returns repeat the section state.
    let on = simulate(&start_at(&base, o.state, 0.0, 6.0 * o.period)).unwrap();
    assert!(on.crossings.len() >= 5);
    for c in &on.crossings[..5] {
        assert!(
            (c.y[1] - o.state[1]).abs() < 1e-7 * o.state[1].abs(),
            "{c:?}"
        );
    }
    for (k, c) in on.crossings[..5].iter().enumerate() {
        assert!((c.t - (k + 1) as f64 * o.period).abs() < 1e-6, "{c:?}");
    }
}

#[test]
fn bad_inputs_are_named_and_failures_are_reported() {
    let cfg = worked(35.0, 45.0, 5.0, 60.0);
    let run = simulate(&cfg).unwrap();
    let g = run.crossings.last().unwrap().y;
    let s = OrbitSettings::default();
    let name = |e: Error| match e {
        Error::InvalidParameter { name, .. } => name,
        other => panic!("not an InvalidParameter: {other}"),
    };
    assert_eq!(name(find_orbit(&cfg, g, -1.0, &s).unwrap_err()), "period");
    let mut nan = g;
    nan[1] = f64::NAN;
    assert_eq!(
        name(find_orbit(&cfg, nan, 2.9, &s).unwrap_err()),
        "guess[1]"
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
        assert_eq!(name(find_orbit(&cfg, g, 2.9, &bad).unwrap_err()), field);
    }
    // A diverged run has no orbit near its end; too few iterations is a non-convergence.
    let diverged = simulate(&worked(12.0, 45.0, 5.0, 100.0)).unwrap();
    assert_eq!(diverged.result.outcome, Outcome::Diverged);
    assert!(matches!(
        orbit_from_run(&cfg, &diverged, &s),
        Err(Error::NoConvergence { .. })
    ));
    let far = simulate(&worked(35.0, 90.0, 5.0, 300.0)).unwrap();
    let one = OrbitSettings {
        max_iter: 1,
        ..Default::default()
    };
    let cfg90 = worked(35.0, 90.0, 5.0, 300.0);
    match orbit_from_run(&cfg90, &far, &one) {
        Err(Error::NoConvergence { detail, .. }) => assert!(detail.contains("Newton"), "{detail}"),
        other => panic!("expected a non-convergence, got {other:?}"),
    }
}

#[test]
fn verify_rows_with_orbits_are_identical_on_one_and_two_threads() {
    let base = worked(35.0, 90.0, 0.0, 200.0);
    let run = |threads: usize| -> String {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let rows = pool
            .install(|| verify_balance(&base, &[12.0, 35.0], &VerifySettings::default()))
            .unwrap();
        assert!(rows.iter().filter(|r| r.orbit.is_some()).count() >= 2);
        serde_json::to_string(&rows).unwrap()
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(1));
}
