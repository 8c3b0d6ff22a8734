//! One steady-state point of the open-loop engine by integration (`hybrid::engine_steady_state`).
// criterion_group! generates an undocumented function.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use dfstab::hybrid::{engine_steady_state, SteadyStateSettings};
use std::f64::consts::PI;

fn steady_state(c: &mut Criterion) {
    let settings = SteadyStateSettings::default();
    let cases = [
        ("dwell xi0.4 Om1.2 sigma2", 0.4, 1.2, 2.0),
        ("touch xi0.2 Om0.6 sigma1", 0.2, 0.6, 1.0),
        ("linear xi0.2 Om0.6 sigma0.5", 0.2, 0.6, 0.5),
    ];
    let mut group = c.benchmark_group("engine_steady_state");
    for (name, xi, om, sigma) in cases {
        group.bench_function(name, |b| {
            b.iter(|| {
                engine_steady_state(
                    black_box(xi),
                    black_box(om),
                    black_box(sigma),
                    PI / 4.0,
                    [0.0, 0.0],
                    &settings,
                )
                .expect("steady state")
            })
        });
    }
    group.finish();
}

criterion_group!(benches, steady_state);
criterion_main!(benches);
