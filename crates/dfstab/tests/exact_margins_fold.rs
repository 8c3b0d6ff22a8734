//! Exact margins bounded by a fold and by the amplitude bound ([`dfstab::margins::exact`],
//! issue 23): a loop whose element's gain rises with the amplitude before it saturates, so its
//! exact orbits are born in a fold of the gain, below the equilibrium's crossing.

use dfstab::margins::{
    ExactEvent, ExactMarginSettings, MarginSettings, TimeMarginSettings, TimeSearch,
};
use dfstab::time::orbit::{find_orbit, OrbitSettings};
use dfstab::time::sim::{simulate, TimeSimSettings};

#[path = "common/rising.rs"]
mod rising;
use rising::{event, rising};

/// The describing function's fold: `g = 1 / max N`.
const DF_FOLD: f64 = 1.0 / 0.55;

/// With the amplitude bound above the fold's orbit, the upward margin is the fold: located by
/// the arclength search (natural continuation would stop short of it), named by its multiplier
/// at +1, near the describing function's fold, and bracketed by runs: the time-domain margin
/// from a disturbance beyond the fold's orbit (runs just below the fold settle, just above they
/// stay on the stable orbit) agrees with it within the bisection's resolution.
#[test]
fn a_fold_bounds_the_upward_margin() {
    let m = rising(1.0)
        .margins(&MarginSettings::new(7.0).with_exact(ExactMarginSettings::default()))
        .unwrap();
    let x = m.exact.as_ref().unwrap();
    let (g, ev, orbit, bracket) = event(&x.gain_up);
    assert_eq!(ev, ExactEvent::Fold, "{:?}", x.gain_up);
    let near_one = orbit
        .multipliers
        .iter()
        .map(|m| (m.re - 1.0).hypot(m.im))
        .fold(f64::INFINITY, f64::min);
    let df = m.describing_function.gain_up.unwrap().factor;
    println!(
        "fold g {g:.10} (bracket {bracket:.1e}), amplitude {:.6}, |mu - 1| {near_one:.2e}; \
         df fold {df:.6} (closed form {DF_FOLD:.6}), relative error {:.2e}",
        orbit.amplitude,
        df / g - 1.0
    );
    assert!(near_one < 1e-3, "{orbit:?}");
    assert!(bracket < 1e-8, "{bracket}");
    assert!((df - DF_FOLD).abs() < 1e-6 * DF_FOLD, "{df}");
    assert!((df / g - 1.0).abs() < 0.05, "df {df} vs exact {g}");
    // Runs either side: from e(0) = 1.2 times the fold orbit's amplitude, the bisection on runs.
    let t = TimeMarginSettings {
        amplitude: 1.2 * orbit.amplitude,
        t_end: 1500.0,
        resolution: 1e-3,
        ..TimeMarginSettings::default()
    };
    let tm = rising(1.0).time_margins(&t).unwrap();
    let TimeSearch::Bracket {
        settles, unsettled, ..
    } = tm.gain_up
    else {
        panic!("{:?}", tm.gain_up)
    };
    println!("runs: settles at {settles:.6}, not at {unsettled:.6}");
    assert!(
        settles <= g * (1.0 + 1e-3) && g <= unsettled * (1.0 + 1e-3),
        "fold {g} outside the runs' bracket [{settles}, {unsettled}]"
    );
}

/// With the amplitude bound below the fold's orbit, the upward margin is where the unstable
/// orbit below the crossing reaches the bound: an exact orbit found afresh by Newton at that
/// factor (from the describing function's cycle there) has the bound's amplitude.
#[test]
fn the_amplitude_bound_bounds_the_upward_margin() {
    let bound = 3.0;
    let m = rising(1.0)
        .margins(&MarginSettings::new(bound).with_exact(ExactMarginSettings::default()))
        .unwrap();
    let x = m.exact.as_ref().unwrap();
    let (g, ev, orbit, bracket) = event(&x.gain_up);
    assert_eq!(ev, ExactEvent::AmplitudeBound, "{:?}", x.gain_up);
    println!(
        "amplitude bound at g {g:.10} (bracket {bracket:.1e}), orbit amplitude {:.12}, \
         spectral radius {:.4}",
        orbit.amplitude, orbit.multipliers[0].abs
    );
    assert!(DF_FOLD < g && g < 10.0, "{g}");
    assert!(
        orbit.multipliers[0].abs > 1.0,
        "the orbit below the crossing is unstable"
    );
    // Afresh: Newton at the factor from the describing function's cycle of amplitude `bound`.
    let l = rising(g);
    let w = 3f64.sqrt();
    let tl = l.time_loop().unwrap();
    let start = l.cycle_start(bound, w).unwrap();
    let sim = simulate(
        &tl,
        &start,
        1.5 * std::f64::consts::TAU / w,
        &TimeSimSettings::default(),
    )
    .unwrap();
    let c = &sim.crossings[0];
    let fresh = find_orbit(
        &tl,
        &c.state,
        std::f64::consts::TAU / w,
        &OrbitSettings::default(),
    )
    .unwrap();
    println!("fresh orbit amplitude {:.12}", fresh.amplitude);
    assert!(
        (fresh.amplitude - bound).abs() < 1e-8 * bound,
        "{}",
        fresh.amplitude
    );
}
