//! Exact margins ([`dfstab::margins::exact`], issue 23): equal to the linear ones where the
//! element is inactive at the amplitude; on the paper's loop (the report's designs) against the
//! time-domain margins (bisection on runs) and the describing-function ones.

use dfstab::delay::DelayMargin;
use dfstab::feedback::Loop;
use dfstab::margins::{
    ExactEvent, ExactMarginSettings, ExactSearch, MarginSettings, TimeMarginSettings, TimeSearch,
};
use dfstab::vehicle::Vehicle;

#[path = "common/inactive.rs"]
mod inactive;
use inactive::{bracket, inactive};

fn event(s: &ExactSearch) -> (f64, ExactEvent) {
    match s {
        ExactSearch::Event { value, event, .. } => (*value, *event),
        other => panic!("{other:?}"),
    }
}

/// With the saturation inactive at the amplitude, every exact margin is the linear one (the
/// equilibrium's crossing, bit for bit), and the four kinds agree.
#[test]
#[allow(clippy::float_cmp)] // the crossing is the linear margin itself
fn exact_margins_equal_linear_ones_when_the_element_is_inactive() {
    for tau in [0.0, 0.1] {
        let l = inactive(tau);
        let t = TimeMarginSettings {
            t_end: 600.0,
            resolution: 1e-3,
            ..TimeMarginSettings::default()
        };
        let m = l
            .margins(
                &MarginSettings::new(1.0)
                    .with_time(t)
                    .with_exact(ExactMarginSettings {
                        runs: t,
                        ..ExactMarginSettings::default()
                    }),
            )
            .unwrap();
        let lin = m.linear.as_ref().unwrap();
        let x = m.exact.as_ref().unwrap();
        let (up, ev) = event(&x.gain_up);
        assert_eq!(ev, ExactEvent::Crossing, "tau {tau}");
        assert_eq!(up, lin.gain_up.unwrap().factor, "tau {tau}");
        let DelayMargin::Extra { delay, .. } = lin.delay_margin else {
            panic!("{lin:?}")
        };
        let (d, ev) = event(&x.delay);
        assert_eq!((d, ev), (delay, ExactEvent::Crossing), "tau {tau}");
        // Type 1: stable down to a zero factor, no crossing downward and no orbit.
        assert!(lin.gain_down.is_none());
        assert!(
            matches!(x.gain_down, ExactSearch::NoneToBound { .. }),
            "{:?}",
            x.gain_down
        );
        // The four kinds side by side: the describing function's and the exact rows agree with
        // the linear ones to the searches' resolutions; the time-domain rows lie on the safe side
        // by the decay 600 s runs cannot show next to the boundary (module docs of
        // `margins::time`; its own tests sharpen it with longer runs).
        let s = m.summary();
        let kinds: Vec<&str> = s.iter().map(|k| k.kind).collect();
        assert_eq!(kinds, ["linear", "describing_function", "time", "exact"]);
        let (l_up, l_d) = (s[0].gain_up_db.unwrap(), s[0].delay_s.unwrap());
        for (k, db_tol, rel_tol) in [
            (&s[1], 0.02, 3e-3),
            (&s[3], 1e-12, 1e-12),
            (&s[2], 0.1, 3e-2),
        ] {
            let (up, d) = (k.gain_up_db.unwrap(), k.delay_s.unwrap());
            assert!((up - l_up).abs() <= db_tol, "{} up {up} vs {l_up}", k.kind);
            assert!(
                (d - l_d).abs() <= rel_tol * l_d,
                "{} delay {d} vs {l_d}",
                k.kind
            );
            if k.kind == "time" {
                assert!(
                    up <= l_up && d <= l_d,
                    "the runs' margins are the safe side's"
                );
            }
        }
    }
}

/// The report's linearly stable designs of the paper's loop (`beta_l = 45`, amplitude 1): the
/// exact upward and delay margins are the equilibrium's crossing, and the time-domain search
/// finds them to its resolution once its runs are long enough to show the slow decay next to
/// the boundary (3000 s: the upward bracket holds the exact factor; the delay lies within
/// 2e-3 relative, the decay the runs cannot show, which falls as the runs lengthen). The
/// describing-function margins' error against the exact ones is printed (`--nocapture`).
#[test]
fn time_and_exact_margins_agree_on_the_reports_designs() {
    let t = TimeMarginSettings {
        t_end: 3000.0,
        resolution: 1e-3,
        ..TimeMarginSettings::default()
    };
    let settings = MarginSettings::new(1.0)
        .with_time(t)
        .with_exact(ExactMarginSettings {
            runs: t,
            ..ExactMarginSettings::default()
        });
    for (xi, a0, wn, a1) in [(0.4, 10.0, 2.0, 9.35), (0.4, 20.0, 5.0, 30.0)] {
        let l = Loop::lester(&Vehicle::max_q(), a0, a1, xi, wn, 45.0).unwrap();
        let m = l.margins(&settings).unwrap();
        let x = m.exact.as_ref().unwrap();
        let tm = m.time.as_ref().unwrap();
        let name = format!("xi {xi} a0 {a0} wn {wn} a1 {a1}");
        let (up, ev) = event(&x.gain_up);
        assert_eq!(ev, ExactEvent::Crossing, "{name}");
        let (_, lo, hi) = bracket(&tm.gain_up);
        let r = t.resolution;
        assert!(
            lo / (1.0 + r) <= up && up <= hi * (1.0 + r),
            "{name}: exact {up} outside the runs' bracket [{lo}, {hi}]"
        );
        let (d, ev) = event(&x.delay);
        assert_eq!(ev, ExactEvent::Crossing, "{name}");
        let (td, _, _) = bracket(&tm.delay);
        assert!((td - d).abs() <= 2e-3 * d, "{name}: time {td} vs exact {d}");
        // Downward the runs from e(0) = beta_l diverge before any exact event: the disturbance
        // leaves the equilibrium's basin (the vehicle is unstable with the engine on a stop),
        // which is not a bifurcation; the time-domain margin is the smaller one.
        let (down, _) = event(&x.gain_down);
        let (tdown, _, _) = bracket(&tm.gain_down);
        assert!(tdown > down, "{name}: time {tdown} vs exact {down}");
        let df = &m.describing_function;
        let db = |g: f64| 20.0 * g.log10();
        println!(
            "{name}: exact up {:.5} dB, down {:.5} dB, delay {d:.6} s; time up {:.5} dB, \
             down {:.5} dB, delay {td:.6} s; df error up {:.2e} dB, down {:?} dB, delay {:.2e} s",
            db(up),
            db(down),
            db(bracket(&tm.gain_up).0),
            db(tdown),
            df.gain_up.map_or(f64::NAN, |g| g.db - db(up)),
            df.gain_down.map(|g| g.db - db(down)),
            df.delay.map_or(f64::NAN, |g| g.extra_delay - d),
        );
    }
}

/// The worked example (a0 = 20, a1 = 35, wn = 2) is linearly unstable: no exact margin (the
/// equilibrium is unstable), as the runs do not settle and harmonic balance has a cycle there.
#[test]
fn the_worked_example_has_no_exact_margin() {
    let l = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 90.0).unwrap();
    let t = TimeMarginSettings::default();
    let m = l
        .margins(
            &MarginSettings::new(1.0)
                .with_time(t)
                .with_exact(ExactMarginSettings::default()),
        )
        .unwrap();
    let x = m.exact.unwrap();
    for s in [&x.gain_up, &x.gain_down, &x.delay] {
        assert!(
            matches!(s, ExactSearch::NominalUnstable { rhp_roots: 2 }),
            "{s:?}"
        );
    }
    let tm = m.time.unwrap();
    assert!(matches!(tm.gain_up, TimeSearch::NominalUnsettled { .. }));
    assert!(m.describing_function.nominal.is_some());
}

/// Bad settings are refused naming the field.
#[test]
fn bad_exact_settings_are_refused() {
    let l = inactive(0.0);
    for (s, key) in [
        (
            ExactMarginSettings {
                max_orbits: 2,
                ..ExactMarginSettings::default()
            },
            "`max_orbits` = 2",
        ),
        (
            ExactMarginSettings {
                runs: TimeMarginSettings {
                    resolution: 0.9,
                    ..TimeMarginSettings::default()
                },
                ..ExactMarginSettings::default()
            },
            "`resolution` = 0.9",
        ),
    ] {
        let e = l
            .margins(&MarginSettings::new(1.0).with_exact(s))
            .unwrap_err();
        assert!(e.to_string().contains(key), "{e}");
    }
}
