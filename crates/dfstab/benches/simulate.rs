//! 300 s of the closed loop for the paper's worked example (`a0 = 20`, `a1 = 35`, `wn = 2`,
//! `xi = 0.4`) at relative tolerance 1e-10, with outcome detection and measurement.
//!
//! Recorded medians (2 shared cores, load average 4-5): `beta_l` 90 deg 3.48 ms, 45 deg 3.34 ms
//! (about 2700 and 2450 accepted steps). Target: under 5 ms. CPU time per run measured without
//! contention (user time over 800 runs): 2.35 ms.
//!
//! Session 7, with the Runge-Kutta stages written out one by one (bit-identical): 2.977 ms
//! (`beta_l` 90, estimate 2.926-3.039 ms; 3.100 ms just before the change, back to back) and
//! 2.654 ms (45 deg).
// criterion_group! generates an undocumented function.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use dfstab::feedback::Loop;
use dfstab::time::input::InitialState;
use dfstab::time::sim::{simulate as simulate_loop, TimeSimSettings};
use dfstab::vehicle::Vehicle;

fn worked_example(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulate 300 s a0 20 a1 35");
    for bl in [90.0, 45.0] {
        let tl = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, bl)
            .unwrap()
            .time_loop()
            .unwrap();
        let x0 = InitialState {
            theta_deg: 5.0,
            ..Default::default()
        }
        .to_state(&tl)
        .unwrap();
        let s = TimeSimSettings::default();
        group.bench_function(format!("beta_l {bl} deg"), |b| {
            b.iter(|| simulate_loop(black_box(&tl), &x0, 300.0, &s).expect("simulation"))
        });
    }
    group.finish();
}

criterion_group!(benches, worked_example);
criterion_main!(benches);
