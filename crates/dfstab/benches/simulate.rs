//! 300 s of the closed loop for the paper's worked example (`a0 = 20`, `a1 = 35`, `wn = 2`,
//! `xi = 0.4`) at relative tolerance 1e-10, with outcome detection and measurement.
// criterion_group! generates an undocumented function.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use dfstab::simulate::{simulate, SimConfig};

fn worked_example(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulate 300 s a0 20 a1 35");
    for bl in [90.0, 45.0] {
        let mut cfg = SimConfig::new(0.4, 2.0, 20.0, 35.0);
        cfg.beta_limit_deg = bl;
        cfg.initial.theta_deg = 5.0;
        cfg.t_end = 300.0;
        group.bench_function(format!("beta_l {bl} deg"), |b| {
            b.iter(|| simulate(black_box(&cfg)).expect("simulation"))
        });
    }
    group.finish();
}

criterion_group!(benches, worked_example);
criterion_main!(benches);
