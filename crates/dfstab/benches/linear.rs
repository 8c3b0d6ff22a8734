//! Benchmark: the stable sets of 4 wn x 41 a0 values and the largest stable `a0` of each wn
//! (xi = 0.7), all boundaries exact, on one thread. Target: median under 20 ms.
#![allow(missing_docs)] // criterion_group! generates an undocumented function

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::linear::{max_stable_a0, stable_set, LoopParams};
use dfstab::vehicle::Vehicle;

fn bench(c: &mut Criterion) {
    let plant = Vehicle::max_q().plant().unwrap();
    let wns = [2.0, 3.0, 4.0, 5.0];
    let a0s: Vec<f64> = (0..41).map(|i| 10.0 + i as f64).collect();
    c.bench_function("linear_4wn_x_41a0", |b| {
        b.iter(|| {
            for &wn in &wns {
                for &a0 in &a0s {
                    stable_set(&plant, &LoopParams::new(0.7, wn, a0).unwrap());
                }
                max_stable_a0(&plant, 0.7, wn).unwrap();
            }
        })
    });
    let p = LoopParams::new(0.7, 2.0, 10.0).unwrap();
    c.bench_function("stable_set_one_case", |b| b.iter(|| stable_set(&plant, &p)));
}

criterion_group!(benches, bench);
criterion_main!(benches);
