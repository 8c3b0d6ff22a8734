//! Time-domain margins ([`dfstab::margins::time`], issue 23) against the linear ones on a loop
//! whose saturation the disturbance never reaches, and the delayed simulation against the
//! linear delay margin `PM / w_c`.

use dfstab::delay::DelayMargin;
use dfstab::margins::{TimeMarginSettings, TimeSearch};
use dfstab::time::history::InitialHistory;
use dfstab::time::measure::Outcome;
use dfstab::time::sim::{simulate, TimeSimSettings};

#[path = "common/inactive.rs"]
mod inactive;
use inactive::{bracket, inactive};

/// A run just below the linear delay margin `PM / w_c` settles and just above it does not
/// (the delayed simulation against the frequency domain's exact margin).
#[test]
fn runs_either_side_of_the_linear_delay_margin() {
    for tau in [0.0, 0.1] {
        let l = inactive(tau);
        let lin = l.linear_margins().unwrap();
        let DelayMargin::Extra { delay: dm, .. } = lin.delay_margin else {
            panic!("{lin:?}")
        };
        let s = TimeSimSettings::default();
        let base = l.simulation_loop().unwrap();
        for (f, settles) in [(0.97, true), (1.03, false)] {
            let tl = base
                .clone()
                .with_delay(tau + f * dm, InitialHistory::Hold)
                .unwrap();
            let run = simulate(&tl, &[0.0, 0.0, 0.05], 600.0, &s).unwrap();
            assert_eq!(
                run.result.outcome == Outcome::Equilibrium,
                settles,
                "tau {tau}, {f} x {dm}: {:?}",
                run.result.outcome
            );
        }
    }
}

/// With the saturation inactive at the disturbance, the time-domain margins are the linear
/// ones: each linear margin lies in (or within the resolution of) the bracket of runs.
#[test]
fn time_margins_equal_linear_ones_when_the_element_is_inactive() {
    for tau in [0.0, 0.1] {
        let l = inactive(tau);
        let lin = l.linear_margins().unwrap();
        let s = TimeMarginSettings {
            amplitude: 0.05,
            // Near the margin the decay is slow: at 600 s the runs put both margins about 1 %
            // low (2.974 for 3, 0.5505 s for 0.5578 s); 3000 s shows the decay to within the
            // resolution.
            t_end: 3000.0,
            resolution: 5e-3,
            // Down to 1/50: below about 1/300 the integrator's closed-loop pole (near -4 g/3)
            // decays too slowly for a run to show it, and the search stops there (the
            // module's hazard; found at 0.00344 with the default bound).
            factor_max: 50.0,
            ..TimeMarginSettings::default()
        };
        let tm = l.time_margins(&s).unwrap();
        assert_eq!(tm.nominal, Outcome::Equilibrium);
        let near = |v: f64, lo: f64, hi: f64, exact: f64, tol: f64| {
            assert!(
                lo <= exact * (1.0 + tol) && exact <= hi * (1.0 + tol),
                "tau {tau}: [{lo}, {hi}] vs {exact}"
            );
            assert!((v / exact - 1.0).abs() <= tol, "tau {tau}: {v} vs {exact}");
        };
        let (v, lo, hi) = bracket(&tm.gain_up);
        near(v, lo, hi, lin.gain_up.unwrap().factor, 2.0 * s.resolution);
        // Stable down to a zero factor: every run settles to the bound.
        assert!(lin.gain_down.is_none());
        assert!(
            matches!(tm.gain_down, TimeSearch::SettlesToBound { .. }),
            "{:?}",
            tm.gain_down
        );
        let DelayMargin::Extra { delay: dm, .. } = lin.delay_margin else {
            panic!("{lin:?}")
        };
        let (v, lo, hi) = bracket(&tm.delay);
        near(v, lo, hi, dm, 2.0 * s.resolution);
    }
}

/// Bad bounds are refused naming the key.
#[test]
fn bad_bounds_are_refused() {
    let l = inactive(0.0);
    for (s, key) in [
        (
            TimeMarginSettings {
                factor_max: 1.0,
                ..Default::default()
            },
            "factor_max",
        ),
        (
            TimeMarginSettings {
                factor_max: f64::INFINITY,
                ..Default::default()
            },
            "factor_max",
        ),
        (
            TimeMarginSettings {
                delay_max: 0.0,
                ..Default::default()
            },
            "delay_max",
        ),
        (
            TimeMarginSettings {
                delay_max: f64::NAN,
                ..Default::default()
            },
            "delay_max",
        ),
        (
            TimeMarginSettings {
                resolution: 0.0,
                ..Default::default()
            },
            "resolution",
        ),
        (
            TimeMarginSettings {
                max_runs: 2,
                ..Default::default()
            },
            "max_runs",
        ),
        (
            TimeMarginSettings {
                t_end: -1.0,
                ..Default::default()
            },
            "t_end",
        ),
        (
            TimeMarginSettings {
                amplitude: f64::NAN,
                ..Default::default()
            },
            "amplitude",
        ),
    ] {
        let e = l.time_margins(&s).unwrap_err();
        assert!(e.to_string().contains(key), "{key}: {e}");
    }
    // Too few runs for the resolution: said, not a wrong margin.
    let s = TimeMarginSettings {
        max_runs: 4,
        resolution: 1e-6,
        amplitude: 0.05,
        ..Default::default()
    };
    let e = l.time_margins(&s).unwrap_err();
    assert!(e.to_string().contains("max_runs"), "{e}");
}
