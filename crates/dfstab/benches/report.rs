//! Criterion benchmark of the paper's reproduction driver [`dfstab::paper::compute`]: every
//! analysis of `dfstab report` (figures 4-13, the worked case, the simulation checkpoints with
//! their exact orbits and the comparison with the paper), without drawing or writing files.
//! Target (issue 10): `dfstab report` under 3 s wall on the 2-core machine, aim 1.5 s.
//!
//! Recorded medians: see the end of this comment (filled in from `cargo bench --bench report`).

// criterion_group! generates an undocumented function.
#![allow(missing_docs)]

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::paper::{compute, Parameters};
use dfstab::vehicle::Vehicle;

fn bench(c: &mut Criterion) {
    let v = Vehicle::max_q();
    let par = Parameters::paper(90.0);
    let mut g = c.benchmark_group("report");
    g.sample_size(10);
    g.warm_up_time(Duration::from_millis(1));
    g.measurement_time(Duration::from_secs(30));
    g.bench_function("paper::compute (every analysis of dfstab report)", |b| {
        b.iter(|| {
            let r = compute(&v, &par, &|_| {}).unwrap();
            assert!(!r.checks.is_empty());
            r
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
