//! The delayed loop in the time domain and the time-domain margins (issue 23).
//!
//! - `simulate 300 s delayed`: `10/(s (s + 1)(s + 2))` with a unit saturation and a delay of
//!   0.1 s (a limit cycle; steps limited to the delay), beside the same loop without a delay.
//! - `time margins`: the worked example (`a0 = 20`, `a1 = 35`, `wn = 2`, `xi = 0.4`,
//!   `beta_l = 90 deg`; its nominal run does not settle, so one run decides), and the full
//!   search (factor up and down, extra delay; resolution 1e-3, 300 s runs) of
//!   `4/(s (s + 1)(s + 3))` with an inactive saturation.
//! - the engine loop `a0 = 10`, `a1 = 5`, `xi = 0.7`, `wn = 5`, `beta_l = 1 deg` (with margins)
//!   from `e(0) = 3 beta_l`, 300 s without and with a 20 ms command delay; and its three kinds of
//!   margin with the delay (linear, describing function at `sigma <= 1`, the time domain's full
//!   search with the delay margin), as `margins --time` computes them.
//! - `orbit delayed`: the exact orbit of the saturation loop above (Newton from a settled run's
//!   last section crossing: the history on 12 then 24 Chebyshev nodes, finite-difference
//!   Jacobians, [`dfstab::time::delayed::orbit`]), beside the same loop without a delay (the
//!   exact monodromy).
//!
//! Recorded medians (2 shared cores, under load from other builds): 300 s of the saturation loop
//! 1.67 ms without the delay, 6.00 ms with 0.1 s (steps of at most the delay: 3.6 x); the worked
//! example's time margins 3.93 ms (one run), the full search 137 ms (issue target for all margin
//! kinds: under 2 s).
//! Delayed engine (dde2, load 10 on 2 cores, same run): 300 s 0.216 ms without the delay (the
//! run settles early), 1.87 ms with 20 ms (steps of at most the delay); the saturation loop
//! 3.99 ms / 8.27 ms, the worked example's time margins 7.09 ms, the full search 269 ms in the
//! same run; the delayed engine loop's three kinds of margin 1.10 s (target for all four kinds:
//! under 2 s; the exact kind is not there yet).
//! Delayed orbits (dde3, 2 shared cores under load): 93.2 us without the delay (exact
//! monodromy, Newton from a settled crossing), 6.61 ms with 0.1 s (two discretisations of the
//! history, 12 and 24 nodes, finite-difference Jacobians of 15 and 27 unknowns: 71 x).
//! All four kinds (margin4, `Loop::margins` with `--time --exact`'s settings, load average about 7
//! on the 2 shared cores): the worked example 22.4 ms (nominally unstable: one run, no
//! continuation), the stable design `a0 = 10, wn = 2, a1 = 9.35, beta_l = 45` 797 ms, the delayed
//! engine loop 1.32 s (issue target: under 2 s). With the exact search's pseudo-arclength in the
//! factor (margin5, load average about 5.5, not side by side with main): 17.3 ms, 507 ms, 491 ms.
//! With every axis by pseudo-arclength (margin6: the delay axis and delayed loops on the delayed
//! palc core), main's bench binary and this one alternated, load average 12-14 on the 2 shared
//! cores (so only side by side): main 58.1 / 44.9 ms, 2.54 / 2.13 s, 3.25 / 3.39 s; margin6
//! 69.6 / 66.0 ms, 1.72 / 2.30 s, 2.48 / 2.10 s (equal within the load's spread).
//! Idle (load 0.5-0.8, the lead, session 12 after the merge): the four kinds 8.13 ms (worked
//! example), 311 ms (the design), 399 ms (the delayed engine loop): under the 2 s.
// criterion_group! generates an undocumented function.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use dfstab::feedback::Loop;
use dfstab::margins::{ExactMarginSettings, MarginSettings, TimeMarginSettings};
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::time::orbit::{find_orbit, OrbitSettings};
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::vehicle::Vehicle;

fn sat(breakpoint: f64) -> Element {
    Element::Static {
        element: StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint,
        },
    }
}

fn delayed_simulation(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulate 300 s delayed");
    let tf = Tf::new(Poly::new(vec![10.0]), Poly::new(vec![0.0, 2.0, 3.0, 1.0])).unwrap();
    for tau in [0.0, 0.1] {
        let tl = Loop::siso(&tf, sat(1.0), "k", 1.0)
            .unwrap()
            .with_delay(tau)
            .unwrap()
            .simulation_loop()
            .unwrap();
        let s = TimeSimSettings::default();
        group.bench_function(format!("saturation, delay {tau} s"), |b| {
            b.iter(|| simulate(black_box(&tl), &[0.1, 0.0, 0.0], 300.0, &s).expect("run"))
        });
    }
    // The engine loop with its command delayed (a0 = 10, a1 = 5, xi = 0.7, wn = 5, beta_l =
    // 1 deg), from e(0) = 3 beta_l (impacts and dwells), without and with 20 ms.
    for tau in [0.0, 0.02] {
        let tl = Loop::lester(&Vehicle::max_q(), 10.0, 5.0, 0.7, 5.0, 1.0)
            .unwrap()
            .with_delay(tau)
            .unwrap()
            .simulation_loop()
            .unwrap();
        let c = &tl.linear.c;
        let amp = 3f64.to_radians();
        let mut x0: Vec<f64> = c.iter().map(|ci| -ci / c.norm_squared() * amp).collect();
        x0.extend([0.0, 0.0]);
        let s = TimeSimSettings::default();
        group.bench_function(format!("engine, delay {tau} s"), |b| {
            b.iter(|| simulate(black_box(&tl), &x0, 300.0, &s).expect("run"))
        });
    }
    group.finish();
}

fn time_margins(c: &mut Criterion) {
    let mut group = c.benchmark_group("time margins");
    group.sample_size(10);
    let worked = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 90.0).unwrap();
    let s = TimeMarginSettings::default();
    group.bench_function("worked example", |b| {
        b.iter(|| worked.time_margins(black_box(&s)).expect("margins"))
    });
    let den =
        &(&Poly::new(vec![0.0, 1.0]) * &Poly::new(vec![1.0, 1.0])) * &Poly::new(vec![3.0, 1.0]);
    let l = Loop::siso(
        &Tf::new(Poly::constant(4.0), den).unwrap(),
        sat(10.0),
        "k",
        1.0,
    )
    .unwrap();
    let s = TimeMarginSettings {
        amplitude: 0.05,
        factor_max: 50.0,
        ..TimeMarginSettings::default()
    };
    group.bench_function("4/(s(s+1)(s+3)) full search", |b| {
        b.iter(|| l.time_margins(black_box(&s)).expect("margins"))
    });
    // The engine loop with margins and a 20 ms delay: the linear, describing-function and
    // time-domain margins (the full search, the delay margin included), as `margins --time`.
    let engine = Loop::lester(&Vehicle::max_q(), 10.0, 5.0, 0.7, 5.0, 1.0)
        .unwrap()
        .with_delay(0.02)
        .unwrap();
    let s = TimeMarginSettings::default();
    group.bench_function("delayed engine loop, three kinds", |b| {
        b.iter(|| {
            let e = black_box(&engine);
            (
                e.linear_margins().expect("linear"),
                e.df_margins(1.0).expect("df"),
                e.time_margins(&s).expect("time"),
            )
        })
    });
    // All four kinds as `margins --time --exact` computes them: the worked example, a stable
    // design of the report (a0 = 10, wn = 2, a1 = 9.35, beta_l = 45) and the delayed engine loop.
    let all = MarginSettings::new(1.0)
        .with_time(TimeMarginSettings::default())
        .with_exact(ExactMarginSettings::default());
    let design = Loop::lester(&Vehicle::max_q(), 10.0, 9.35, 0.4, 2.0, 45.0).unwrap();
    for (name, l) in [
        ("worked example, four kinds", &worked),
        ("design a0 10 wn 2, four kinds", &design),
        ("delayed engine loop, four kinds", &engine),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| black_box(l).margins(&all).expect("margins"))
        });
    }
    group.finish();
}

fn delayed_orbit(c: &mut Criterion) {
    let mut group = c.benchmark_group("orbit delayed");
    group.sample_size(20);
    let tf = Tf::new(Poly::new(vec![10.0]), Poly::new(vec![0.0, 2.0, 3.0, 1.0])).unwrap();
    for tau in [0.0, 0.1] {
        let tl = Loop::siso(&tf, sat(1.0), "k", 1.0)
            .unwrap()
            .with_delay(tau)
            .unwrap()
            .simulation_loop()
            .unwrap();
        let run = simulate(&tl, &[0.1, 0.0, 0.0], 300.0, &TimeSimSettings::default()).unwrap();
        let (a, b) = (
            &run.crossings[run.crossings.len() - 2],
            &run.crossings[run.crossings.len() - 1],
        );
        let s = OrbitSettings::default();
        group.bench_function(format!("saturation, delay {tau} s"), |bch| {
            bch.iter(|| find_orbit(black_box(&tl), &b.state, b.t - a.t, &s).expect("orbit"))
        });
    }
    group.finish();
}

criterion_group!(benches, delayed_simulation, time_margins, delayed_orbit);
criterion_main!(benches);
