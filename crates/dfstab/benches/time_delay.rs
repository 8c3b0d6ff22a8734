//! The delayed loop in the time domain and the time-domain margins (issue 23).
//!
//! - `simulate 300 s delayed`: `10/(s (s + 1)(s + 2))` with a unit saturation and a delay of
//!   0.1 s (a limit cycle; steps limited to the delay), beside the same loop without a delay.
//! - `time margins`: the worked example (`a0 = 20`, `a1 = 35`, `wn = 2`, `xi = 0.4`,
//!   `beta_l = 90 deg`; its nominal run does not settle, so one run decides), and the full
//!   search (factor up and down, extra delay; resolution 1e-3, 300 s runs) of
//!   `4/(s (s + 1)(s + 3))` with an inactive saturation.
//!
//! Recorded medians (2 shared cores, under load from other builds): 300 s of the saturation loop
//! 1.67 ms without the delay, 6.00 ms with 0.1 s (steps of at most the delay: 3.6 x); the worked
//! example's time margins 3.93 ms (one run), the full search 137 ms (issue target for all margin
//! kinds: under 2 s).
// criterion_group! generates an undocumented function.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use dfstab::feedback::Loop;
use dfstab::margins::TimeMarginSettings;
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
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
    group.finish();
}

criterion_group!(benches, delayed_simulation, time_margins);
criterion_main!(benches);
