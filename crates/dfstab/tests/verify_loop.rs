//! `verify::verify_loop` on unstable predictions (issue 10): the basin threshold of a general loop
//! bisected by simulation and the saddle cycle found exactly, checked against independent
//! references: on the rigid vehicle loop the 5-state analog computer the paper's path used
//! (`tests/common/paper_sim.rs`, the oracle) and the saddle that path found; on a conditionally
//! stable saturation loop the closed-form harmonic balance, runs from just inside and just
//! outside the saddle, and the saddle's periodicity by a plain simulation.

mod common;

use common::paper_sim::{self, SimConfig};
use dfstab::balance::Stability;
use dfstab::feedback::Loop;
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::time::measure::Outcome;
use dfstab::time::orbit::OrbitStability;
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::verify::{verify_loop, Agreement, LoopVerifySettings};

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
fn vehicle_threshold_and_saddle_agree_with_the_oracle() {
    // The worked example's unstable dwell cycle (a0 = 20, a1 = 12, wn = 2, xi = 0.4, 90 deg)
    // through the general loop, against the oracle: starts on the linearised cycle a relative
    // 1e-3 below and above the threshold (outside its bracket of 1e-3) have the general
    // bisection's outcomes in the 5-state analog computer too; and the saddle is the one the
    // paper's orbit code found with finite differences (sigma 1.1679700, w 0.9482712, rho 1.58411).
    let v = dfstab::vehicle::Vehicle::default();
    let l = Loop::lester(&v, 20.0, 12.0, 0.4, 2.0, 90.0).unwrap();
    let rows = verify_loop(&l, &[12.0], &LoopVerifySettings::default()).unwrap();
    let gen = rows
        .iter()
        .find(|r| !r.predicted_stable)
        .expect("unstable row");
    assert_eq!(gen.verdict, Agreement::ThresholdFound, "{gen:#?}");
    let t = gen.threshold_sigma().unwrap();
    let (below, above) = gen.threshold_outcomes.unwrap();
    let mut base = SimConfig::new(0.4, 2.0, 20.0, 12.0);
    base.beta_limit_deg = 90.0;
    for (f, want) in [(1.0 - 1e-3, below), (1.0 + 1e-3, above)] {
        let mut c = base.clone();
        c.initial = paper_sim::near_cycle_initial(&base, f * t, gen.predicted_w).unwrap();
        let got = paper_sim::simulate(&c).unwrap().result.outcome;
        assert_eq!(got, want, "oracle at {} sigma", f * t);
    }
    let og = gen.orbit.as_ref().unwrap();
    eprintln!(
        "vehicle saddle: threshold sigma {t:.6} ({below:?}/{above:?}); saddle sigma {:.7}, w \
         {:.7}, rho {:.5}",
        og.sigma().unwrap(),
        og.w,
        og.spectral_radius,
    );
    assert_eq!(og.stability, OrbitStability::Unstable);
    assert!((og.sigma().unwrap() / 1.167969978796801 - 1.0).abs() < 1e-7);
    assert!((og.w / 0.9482712010537346 - 1.0).abs() < 1e-7);
    assert!((og.spectral_radius / 1.5841066256682845 - 1.0).abs() < 1e-4);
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

/// A threshold run that the unstable orbit Newton reaches does not pass near is not the saddle
/// between them. Regression: at `a1 = 63.6` (`a0 = 10`, `wn = 2`, 90 deg, a slow dwell cycle
/// predicted at `w = 0.098`), the runs either side of the threshold ripple at about 2.5 rad/s,
/// and Newton from their section crossings converged to the unstable symmetric touch orbit
/// (`sigma` 1.30, `w` 2.48) that neither run comes near (scaled distance 0.98): it was reported
/// as the saddle, 2400 % off the prediction. The saddle of the dwell branch at `a1 = 5.62`, which
/// the runs linger near (distance 7e-4), is still found.
#[test]
fn an_unstable_orbit_the_threshold_runs_do_not_pass_near_is_not_their_saddle() {
    use dfstab::verify::{verify_predictions, Prediction};
    let v = dfstab::vehicle::Vehicle::default();
    let settings = LoopVerifySettings {
        threshold_t_end: 200.0,
        ..LoopVerifySettings::default()
    };
    let row = |a1: f64, sigma: f64, w: f64| {
        let l = Loop::lester(&v, 10.0, a1, 0.4, 2.0, 90.0).unwrap();
        let p = Prediction {
            gain: a1,
            sigma,
            w,
            stable: false,
            branch: None,
        };
        verify_predictions(&l, &[p], &settings).unwrap().remove(0)
    };
    let far = row(63.6229569263909, 3.1170694935377723, 0.09837052482081851);
    assert_eq!(far.verdict, Agreement::ThresholdFound, "{far:#?}");
    assert!(far.orbit.is_none(), "{far:#?}");
    let note = far.orbit_note.as_deref().unwrap_or("");
    assert!(
        // The general path's Newton from those runs lands on the equilibrium instead: no saddle
        // either way.
        note.contains("passes near")
            || note.contains("part before")
            || note.contains("equilibrium"),
        "{note}"
    );
    let near = row(5.6223064255486985, 1.5161445582169604, 0.43452266184093347);
    let o = near.orbit.as_ref().expect("the saddle of the dwell branch");
    assert!(
        (o.sigma().unwrap() / 1.3963962364121936 - 1.0).abs() < 1e-6,
        "{o:?}"
    );
    assert!((o.w / 0.47600861366635744 - 1.0).abs() < 1e-6, "{o:?}");
}

/// Issue 22 item 3. Backlash (half-gap 1, slope 1) around `5/(s(s+1))`: harmonic balance has an
/// unstable cycle at `A = 1.0557`, `w = 0.318` and a stable one at `A = 2.02`. The small one has
/// no periodic orbit: `verify` reported `threshold_found` at 0.99999999764, which is only the gap
/// (below it the start family's backlash output is zero from the start and the loop rests; above
/// it the loop goes to the large cycle). The row must say that no exact counterpart exists, with
/// no threshold. Independently of the verdict's own search, Newton from twenty starts on the
/// linearised cycles between 1.0 and 1.5 finds no unstable orbit either.
#[test]
fn a_threshold_on_the_dead_band_edge_is_not_a_basin_boundary() {
    let tf = Tf::new(Poly::new(vec![5.0]), Poly::new(vec![0.0, 1.0, 1.0])).unwrap();
    let bl = Element::Static {
        element: StaticNonlinearity::Backlash {
            slope: 1.0,
            half_gap: 1.0,
        },
    };
    let l = Loop::siso(&tf, bl, "k", 1.0).unwrap();
    let rows = verify_loop(&l, &[1.0], &LoopVerifySettings::default()).unwrap();
    assert_eq!(rows.len(), 2, "{rows:#?}");
    let small = &rows[0];
    assert!(!small.predicted_stable);
    assert!(
        (small.predicted_amplitude - 1.0557).abs() < 1e-3,
        "{small:#?}"
    );
    assert_eq!(small.verdict, Agreement::NoExactOrbit, "{small:#?}");
    assert_eq!(small.threshold_amplitude, None);
    assert_eq!(small.threshold_error, None);
    assert!(small.orbit.is_none());
    let note = small.orbit_note.as_deref().unwrap_or("");
    assert!(note.contains("dead band"), "{note}");
    // The large cycle is confirmed and stable.
    assert_eq!(rows[1].verdict, Agreement::Confirmed, "{:#?}", rows[1]);
    // No unstable orbit near the small prediction, by Newton from many starts.
    let tl = l.time_loop().unwrap();
    let period = 2.0 * std::f64::consts::PI / small.predicted_w;
    for i in 0..20 {
        let a = 1.0 + 0.5 * f64::from(i) / 19.0 + 1e-6;
        let Ok(x) = l.cycle_start(a, small.predicted_w) else {
            continue;
        };
        if let Ok(o) = dfstab::time::orbit::find_orbit(&tl, &x, period, &Default::default()) {
            assert_eq!(o.stability, OrbitStability::Stable, "start {a}: {o:#?}");
            assert!((o.amplitude - 1.9646).abs() < 1e-3, "start {a}: {o:#?}");
        }
    }
}

/// The rule of item 3 does not fire on a real saddle of a dead-band element: the dead zone
/// (half-width 0.5, slope 2) around `6/(s(s+1)(s+2))` rests below its unstable cycle and diverges
/// above it, and the saddle between the runs either side is found exactly.
#[test]
fn a_dead_zone_saddle_keeps_its_threshold() {
    let tf = Tf::new(Poly::new(vec![6.0]), Poly::new(vec![0.0, 2.0, 3.0, 1.0])).unwrap();
    let dz = Element::Static {
        element: StaticNonlinearity::DeadZone {
            slope: 2.0,
            half_width: 0.5,
        },
    };
    let l = Loop::siso(&tf, dz, "k", 1.0).unwrap();
    let rows = verify_loop(&l, &[1.0], &LoopVerifySettings::default()).unwrap();
    assert_eq!(rows.len(), 1, "{rows:#?}");
    let r = &rows[0];
    assert_eq!(r.verdict, Agreement::ThresholdFound, "{r:#?}");
    assert_eq!(
        r.threshold_outcomes,
        Some((Outcome::Equilibrium, Outcome::Diverged))
    );
    let o = r.orbit.as_ref().expect("the saddle");
    assert_eq!(o.stability, OrbitStability::Unstable);
    // The saddle is the unstable cycle at w = sqrt(2) (where L(j w) is real), within 2 %.
    assert!((o.w / 2f64.sqrt() - 1.0).abs() < 0.02, "{o:#?}");
}
