//! `verify::verify_loop` on unstable predictions (issue 10): the basin threshold of a general loop
//! bisected by simulation and the saddle cycle found exactly, checked against independent
//! references: the paper's own verification path (`verify::verify_balance`, the hybrid engine
//! simulation of `simulate` and the orbits of `orbit`) on the rigid vehicle loop, and on a
//! conditionally stable saturation loop the closed-form harmonic balance, runs from just inside and
//! just outside the saddle, and the saddle's periodicity by a plain simulation.

use dfstab::balance::Stability;
use dfstab::feedback::Loop;
use dfstab::nonlinearity::Element;
use dfstab::orbit::OrbitStability;
use dfstab::poly::Poly;
use dfstab::simulate::{Outcome, SimConfig};
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::verify::{verify_balance, verify_loop, Agreement, LoopVerifySettings, VerifySettings};

/// `L = K (s + 1)^2 / s^3` with a unit saturation: the linearised loop is stable for `K > 0.5`,
/// and harmonic balance has one unstable cycle at `w = 1` (where `L(j) = -2K` exactly) with
/// `N(A) = 1/(2K)`: the boundary between the basin of the equilibrium and divergence.
fn conditionally_stable(k: f64) -> Loop {
    let tf = Tf::new(
        Poly::new(vec![1.0, 2.0, 1.0]),
        Poly::new(vec![0.0, 0.0, 0.0, 1.0]),
    )
    .unwrap();
    let sat = Element::Static {
        element: StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 1.0,
        },
    };
    Loop::siso(&tf, sat, "k", k).unwrap()
}

/// The saturation describing function in closed form (Gelb & Vander Velde), written out here.
fn sat_df(a: f64) -> f64 {
    if a <= 1.0 {
        return 1.0;
    }
    let r = 1.0 / a;
    (2.0 / std::f64::consts::PI) * (r.asin() + r * (1.0 - r * r).sqrt())
}

#[test]
fn saturation_threshold_and_saddle() {
    let k = 2.0;
    let l = conditionally_stable(k);
    let rows = verify_loop(&l, &[k], &LoopVerifySettings::default()).unwrap();
    assert_eq!(rows.len(), 1, "{rows:#?}");
    let r = &rows[0];
    assert!(!r.predicted_stable);
    // Harmonic balance against the closed form: w = 1 and N(A) = 1/(2K).
    assert!((r.predicted_w - 1.0).abs() < 1e-9, "{}", r.predicted_w);
    assert!(
        (sat_df(r.predicted_amplitude) - 1.0 / (2.0 * k)).abs() < 1e-9,
        "{}",
        r.predicted_amplitude
    );
    assert_eq!(r.verdict, Agreement::ThresholdFound, "{r:#?}");
    // Below the threshold the loop settles; above it the oscillation grows (a type-3 plant behind
    // a saturation: it diverges, slowly, so a 300 s run may still call it an oscillation).
    let (below, above) = r.threshold_outcomes.unwrap();
    assert_eq!(below, Outcome::Equilibrium);
    assert!(
        matches!(above, Outcome::Diverged | Outcome::Oscillation),
        "{above:?}"
    );
    let o = r.orbit.as_ref().expect("saddle found");
    assert_eq!(o.stability, OrbitStability::Unstable);
    assert_eq!(r.stability_agrees, Some(true));
    // The describing function is a fair guess of the saddle (the filter hypothesis is weak
    // here: |L(3j)| / |L(j)| = 0.19).
    let (ea, ew) = (r.amplitude_error.unwrap(), r.w_error.unwrap());
    eprintln!(
        "saturation saddle: predicted A = {:.6} w = {:.6}; saddle A = {:.6} w = {:.6} \
         ({:+.2} %, {:+.2} %), rho = {:.4}; threshold A = {:.6} ({:+.2} %) in {} runs",
        r.predicted_amplitude,
        r.predicted_w,
        o.amplitude,
        o.w,
        100.0 * ea,
        100.0 * ew,
        o.spectral_radius,
        r.threshold_amplitude.unwrap(),
        100.0 * r.threshold_error.unwrap(),
        r.threshold_runs.unwrap()
    );
    assert!(ea.abs() < 0.2 && ew.abs() < 0.2, "{ea} {ew}");
    // The saddle is the basin boundary: just inside it the loop settles, just outside it diverges.
    let tl = l.time_loop().unwrap();
    let run = |f: f64| {
        let x: Vec<f64> = o.state.iter().map(|v| v * f).collect();
        simulate(&tl, &x, 300.0, &TimeSimSettings::default())
            .unwrap()
            .result
            .outcome
    };
    assert_eq!(run(1.0 - 1e-3), Outcome::Equilibrium);
    assert_ne!(run(1.0 + 1e-3), Outcome::Equilibrium);
    // Periodic: a plain simulation from the section point returns to it after one period.
    let s = TimeSimSettings {
        sample_dt: Some(o.period / 1000.0),
        ..TimeSimSettings::default()
    };
    let one = simulate(&tl, &o.state, o.period, &s).unwrap();
    let scale = o.state.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let back = one
        .final_state
        .iter()
        .zip(&o.state)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / scale;
    eprintln!("saturation saddle: return after one period, scaled {back:.2e}");
    assert!(back < 1e-6, "{back}");
}

#[test]
fn vehicle_threshold_and_saddle_agree_with_the_paper_path() {
    // The worked example's unstable dwell cycle (a0 = 20, a1 = 12, wn = 2, xi = 0.4, 90 deg),
    // checked through the general loop (time::sim, time::orbit) and through the paper's hybrid
    // simulation (simulate, orbit): two implementations.
    let v = dfstab::vehicle::Vehicle::default();
    let l = Loop::lester(&v, 20.0, 12.0, 0.4, 2.0, 90.0).unwrap();
    let rows = verify_loop(&l, &[12.0], &LoopVerifySettings::default()).unwrap();
    let mut base = SimConfig::new(0.4, 2.0, 20.0, 12.0);
    base.beta_limit_deg = 90.0;
    let paper = verify_balance(&base, &[12.0], &VerifySettings::default()).unwrap();
    let gen = rows
        .iter()
        .find(|r| !r.predicted_stable)
        .expect("unstable row");
    let old = paper
        .iter()
        .find(|r| !r.predicted.stable)
        .expect("unstable row");
    assert!((gen.predicted_sigma / old.predicted.sigma - 1.0).abs() < 1e-9);
    assert!((gen.predicted_w / old.predicted.w - 1.0).abs() < 1e-9);
    assert_eq!(gen.verdict, Agreement::ThresholdFound, "{gen:#?}");
    assert_eq!(old.verdict, Agreement::ThresholdFound);
    let bl = 90f64.to_radians();
    let t_gen = gen.threshold_amplitude.unwrap() / bl;
    let t_old = old.threshold_sigma.unwrap();
    assert_eq!(gen.threshold_outcomes, old.threshold_outcomes);
    let (og, oo) = (gen.orbit.as_ref().unwrap(), old.orbit.as_ref().unwrap());
    eprintln!(
        "vehicle saddle: threshold sigma {t_gen:.6} (general) vs {t_old:.6} (paper path); saddle \
         sigma {:.7} vs {:.7}, w {:.7} vs {:.7}, rho {:.5} vs {:.5}",
        og.amplitude / bl,
        oo.sigma,
        og.w,
        oo.w,
        og.spectral_radius,
        oo.spectral_radius
    );
    // The same start family (the linearised cycle scaled), so the same threshold.
    assert!((t_gen / t_old - 1.0).abs() < 1e-6, "{t_gen} {t_old}");
    assert_eq!(og.stability, OrbitStability::Unstable);
    assert!((og.amplitude / bl / oo.sigma - 1.0).abs() < 1e-5);
    assert!((og.w / oo.w - 1.0).abs() < 1e-5);
    assert!((og.spectral_radius / oo.spectral_radius - 1.0).abs() < 1e-3);
    // The stable prediction of the same gain is checked by a run, as before.
    let st = rows
        .iter()
        .find(|r| r.predicted_stable)
        .expect("stable row");
    assert!(st.simulated.is_some());
    assert!(matches!(
        st.verdict,
        Agreement::Confirmed | Agreement::ConfirmedNotPeriodic | Agreement::Mismatch
    ));
    let _ = Stability::Stable;
}
