//! Exact margins of a loop with a delay bounded by folds ([`dfstab::margins::exact`], issue 23):
//! the rising-then-falling element of `tests/exact_margins_fold.rs` with a delay of 0.1 s, whose
//! exact orbits are born in a fold of the gain and, at the nominal gain, in a fold of the extra
//! delay. Both branches are followed by pseudo-arclength on the delayed return map (natural
//! continuation stops short of a fold), and each fold is checked against runs either side (the
//! time-domain margins from a disturbance beyond the fold's orbit) and the describing
//! function's fold near it.

use dfstab::margins::{
    EndOrbit, ExactEvent, ExactMarginSettings, MarginSet, MarginSettings, TimeMarginSettings,
    TimeSearch,
};

#[path = "common/rising.rs"]
mod rising;
use rising::{event, rising};

/// The loop's own delay, s.
const TAU: f64 = 0.1;

/// The extra delays searched (the linear delay margin, near 2.9 s, lies beyond: the delay
/// axis's trace ends at this bound, not at the crossing).
const DELAY_MAX: f64 = 1.0;

fn distance_to_one(o: &EndOrbit) -> f64 {
    o.multipliers
        .iter()
        .map(|m| (m.re - 1.0).hypot(m.im))
        .fold(f64::INFINITY, f64::min)
}

fn margins() -> MarginSet {
    let runs = TimeMarginSettings {
        amplitude: 7.0,
        delay_max: DELAY_MAX,
        ..TimeMarginSettings::default()
    };
    rising(1.0)
        .with_delay(TAU)
        .unwrap()
        .margins(&MarginSettings::new(7.0).with_exact(ExactMarginSettings {
            runs,
            ..ExactMarginSettings::default()
        }))
        .unwrap()
}

/// The runs' bracket `[settles, unsettled]` of one time-domain margin.
fn runs(s: &TimeSearch) -> (f64, f64) {
    match s {
        TimeSearch::Bracket {
            settles, unsettled, ..
        } => (*settles, *unsettled),
        other => panic!("{other:?}"),
    }
}

/// Upward and in the delay the margin is a located fold (a multiplier at +1), within 5 % of
/// the describing function's fold, and inside the bracket of runs from 1.2 times the fold
/// orbit's amplitude (runs just below the fold settle, just above they stay on the stable
/// orbit), to the bisection's resolution.
#[test]
fn folds_bound_the_upward_and_the_delay_margins_of_a_delayed_loop() {
    let m = margins();
    let x = m.exact.as_ref().unwrap();
    let (g, ev, up_orbit, up_bracket) = event(&x.gain_up);
    assert_eq!(ev, ExactEvent::Fold, "{:?}", x.gain_up);
    let (d, ev, d_orbit, d_bracket) = event(&x.delay);
    assert_eq!(ev, ExactEvent::Fold, "{:?}", x.delay);
    let df_g = m.describing_function.gain_up.unwrap().factor;
    let df_d = m.describing_function.delay.unwrap().extra_delay;
    println!(
        "gain fold {g:.10} (bracket {up_bracket:.1e}, amplitude {:.6}, |mu - 1| {:.2e}), df \
         {df_g:.6} ({:.2e}); delay fold {d:.10} s (bracket {d_bracket:.1e}, amplitude {:.6}, \
         |mu - 1| {:.2e}), df {df_d:.6} s ({:.2e})",
        up_orbit.amplitude,
        distance_to_one(&up_orbit),
        df_g / g - 1.0,
        d_orbit.amplitude,
        distance_to_one(&d_orbit),
        df_d / d - 1.0,
    );
    for (o, b) in [(&up_orbit, up_bracket), (&d_orbit, d_bracket)] {
        assert!(distance_to_one(o) < 1e-3, "{o:?}");
        assert!(b < 1e-8, "{b}");
    }
    assert!(1.0 < g && g < 1.0 / 0.55, "the delay lowers the fold: {g}");
    assert!((df_g / g - 1.0).abs() < 0.05, "df {df_g} vs exact {g}");
    assert!((df_d / d - 1.0).abs() < 0.05, "df {df_d} vs exact {d}");
    // Runs either side, from 1.2 times the larger fold orbit's amplitude.
    let r = 1e-3;
    let t = TimeMarginSettings {
        amplitude: 1.2 * up_orbit.amplitude.max(d_orbit.amplitude),
        t_end: 1500.0,
        resolution: r,
        delay_max: DELAY_MAX,
        ..TimeMarginSettings::default()
    };
    let tm = rising(1.0)
        .with_delay(TAU)
        .unwrap()
        .time_margins(&t)
        .unwrap();
    let (lo, hi) = runs(&tm.gain_up);
    println!("runs in the factor: settle at {lo:.6}, not at {hi:.6}");
    assert!(
        lo <= g * (1.0 + r) && g <= hi * (1.0 + r),
        "fold {g} outside the runs' bracket [{lo}, {hi}]"
    );
    let (lo, hi) = runs(&tm.delay);
    println!("runs in the delay: settle at {lo:.6} s, not at {hi:.6} s");
    assert!(
        lo <= d + r * hi && d <= hi + r * hi,
        "fold {d} outside the runs' bracket [{lo}, {hi}]"
    );
}
