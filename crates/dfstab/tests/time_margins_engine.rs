//! The time-domain delay margin of an engine loop ([`dfstab::margins::time`] on the delayed
//! engine of [`dfstab::time::delayed`], issue 23): with a disturbance that keeps the engine off
//! its stops it is the linear delay margin `PM / w_c`, and runs either side of that margin
//! settle and do not.

use dfstab::delay::DelayMargin;
use dfstab::feedback::Loop;
use dfstab::margins::{TimeMarginSettings, TimeSearch};
use dfstab::time::history::InitialHistory;
use dfstab::time::measure::Outcome;
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::vehicle::Vehicle;

/// The paper's vehicle with a0 = 10, a1 = 5, xi = 0.7, wn = 5 (a loop with margins) and a
/// delay of 20 ms between the autopilot and the engine.
fn engine_loop() -> Loop {
    Loop::lester(&Vehicle::max_q(), 10.0, 5.0, 0.7, 5.0, 1.0)
        .unwrap()
        .with_delay(0.02)
        .unwrap()
}

fn linear_delay_margin(l: &Loop) -> f64 {
    let lin = l.linear_margins().unwrap();
    match lin.delay_margin {
        DelayMargin::Extra { delay, .. } => delay,
        other => panic!("{other:?}"),
    }
}

/// A run from `e(0) = 0.01 beta_l` with 0.97 of the linear delay margin added settles, with
/// 1.03 of it does not (the engine stays off its stops: the loop is linear).
#[test]
fn engine_runs_either_side_of_the_linear_delay_margin() {
    let l = engine_loop();
    let dm = linear_delay_margin(&l);
    let base = l.simulation_loop().unwrap();
    let c = &base.linear.c;
    let amp = 0.01 * 1f64.to_radians();
    let mut x0: Vec<f64> = c.iter().map(|ci| -ci / c.norm_squared() * amp).collect();
    x0.extend([0.0, 0.0]);
    for (f, settles) in [(0.97, true), (1.03, false)] {
        let tl = base
            .clone()
            .with_delay(0.02 + f * dm, InitialHistory::Hold)
            .unwrap();
        let run = simulate(&tl, &x0, 3000.0, &TimeSimSettings::default()).unwrap();
        assert_eq!(
            run.result.outcome == Outcome::Equilibrium,
            settles,
            "{f} x {dm}: {:?}",
            run.result
        );
        if settles {
            assert_eq!(run.result.events, 0, "the engine must stay off its stops");
        }
    }
}

/// The time-domain delay margin of the engine loop at `sigma = 0.01` is the linear one within
/// twice the bisection's resolution (on the safe side: 0.5 % low at 3000 s, as the module's
/// hazard says; 6 % low at 300 s); at `sigma = 1` the stops take some of it away (0.166 s
/// against 0.177 s at 300 s).
#[test]
fn engine_time_delay_margin_is_the_linear_one_when_off_the_stops() {
    let l = engine_loop();
    let dm = linear_delay_margin(&l);
    let s = TimeMarginSettings {
        amplitude: 0.01,
        t_end: 3000.0,
        resolution: 5e-3,
        ..TimeMarginSettings::default()
    };
    let tm = l.time_margins(&s).unwrap();
    let TimeSearch::Bracket {
        value,
        settles,
        unsettled,
        ..
    } = tm.delay
    else {
        panic!("{:?}", tm.delay)
    };
    assert!(settles <= dm * (1.0 + 1e-3), "{settles} vs {dm}");
    assert!(unsettled >= settles);
    assert!(
        (value / dm - 1.0).abs() <= 2.0 * s.resolution,
        "{value} vs {dm}"
    );
    let big = l
        .time_margins(&TimeMarginSettings {
            amplitude: 1.0,
            ..TimeMarginSettings::default()
        })
        .unwrap();
    let TimeSearch::Bracket { value: v1, .. } = big.delay else {
        panic!("{:?}", big.delay)
    };
    assert!(v1 < 0.97 * dm, "{v1} vs {dm}");
}
