//! Criterion benchmark of the paper's reproduction driver [`dfstab::paper::compute`]: every
//! analysis of `dfstab report` (figures 4-13, the worked case, the simulation checkpoints with
//! their exact orbits and the comparison with the paper), without drawing or writing files.
//! Target (issue 10): `dfstab report` under 3 s wall on the 2-core machine, aim 1.5 s.
//!
//! Recorded median (quiet machine, load average 1.8 from the bench itself): 2.971 s (10 samples,
//! estimate 2.887-3.048 s): the driver alone is at the 3 s target, so `dfstab report` (3.46 s
//! wall, 6.3 s CPU, with the figures and files) is not under it. Where the time goes (`dfstab
//! report --timings`, the analyses run in parallel on the 2 cores): figure 8, 4, 9, 10, the
//! Nichols chart and the root locus finish within 0.1 s; figures 12-13 (the describing-function
//! boundaries, 40 curves) at 0.75 s; figure 5 at 0.90 s; figure 11 at 1.05 s; the simulation
//! checkpoints (249 runs from predicted cycles, basin bisections, saddles and the
//! finite-difference Floquet multipliers of [`dfstab::orbit`]) end at 3.30 s and are the critical
//! path; the 40 figures are drawn in 0.06 s and the files written in 0.09 s after that.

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
