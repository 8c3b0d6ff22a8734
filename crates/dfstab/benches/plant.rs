//! Benchmark: the 12th-order vehicle loop of `plant::example_12th_order` (3 bending modes, 2
//! filters), engine `xi = 0.4, wn = 3`, `a0 = 20`. Target: stable `a1` intervals (linear part,
//! `char_poly_parts`, `stable_gain_intervals`) under 1 ms.
//!
//! Medians on the 2-core development machine (shared, `--warm-up-time 1 --measurement-time 3`):
//! `plant12_stable_a1_intervals` 39 us, `plant12_linear_part` 7.9 us, `plant12_state_space`
//! 4.2 us, `plant12_transfer_function` 16 us (criterion medians, 4 other builds running).
#![allow(missing_docs)] // criterion_group! generates an undocumented function

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::linear::{engine_tf, stable_gain_intervals};
use dfstab::plant::example_12th_order;

fn bench(c: &mut Criterion) {
    let l = example_12th_order();
    let lin = engine_tf(0.4, 3.0);
    c.bench_function("plant12_stable_a1_intervals", |b| {
        b.iter(|| {
            let lp = l.linear_part(20.0).unwrap();
            let (p0, p1) = lp.char_poly_parts(&lin);
            stable_gain_intervals(&p0, &p1)
        })
    });
    c.bench_function("plant12_linear_part", |b| {
        b.iter(|| l.linear_part(20.0).unwrap())
    });
    c.bench_function("plant12_state_space", |b| {
        b.iter(|| l.state_space(20.0, 12.0).unwrap())
    });
    let ss = l.state_space(20.0, 12.0).unwrap();
    c.bench_function("plant12_transfer_function", |b| {
        b.iter(|| ss.transfer_function())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
