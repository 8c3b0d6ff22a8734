//! Benchmark: the exact linear numerics of a delay (issue 23) on the paper's loop
//! (`Loop::lester`, max-q vehicle, `a0 = 20`, `wn = 2`, `xi = 0.4`), delay `tau = 0.02 s`, gain
//! `a1`. Target: the linear stability sweep with the delay (every crossing with
//! `0 < a1 < 80` by the certified scan, the right-half-plane count of every interval by the
//! argument principle) under 10 ms.
//!
//! For `a0 = 20` the linear loop has two right-half-plane roots for every `a1` in `(0, 80]`, with
//! and without the delay (the paper's worked example is linearly unstable), so the sweep is one
//! scan without crossings and one count; `a0 = 10` has the stable interval
//! `5.0016 < a1 < 17.839` between two crossings (4.7595 to 18.367 without delay).
//!
//! Medians recorded in the session of issue 23 on the shared 2-core machine at load average
//! 10.7-11.5 (`--warm-up-time 1 --measurement-time 4`, two runs):
//! `delay_paper_sweep_a1_0_80_tau_0.02` **89.4 / 97.8 us** (target 10 ms: met by about 100x),
//! `delay_paper_undelayed_stable_set` 4.38 / 3.98 us (the exact polynomial path at `tau = 0`, for
//! scale), `delay_paper_rhp_count_a1_35` 48.1 / 40.7 us, `delay_paper_rightmost_roots_a1_35_sigma_-3`
//! 1.56 / 1.32 ms (5 roots), `delay_paper_a0_10_sweep_a1_0_80_tau_0.02` 212 / 259 us (2
//! crossings, 3 counts), `delay_paper_a0_10_delay_margin_a1_8` 67.4 / 67.5 us.
#![allow(missing_docs)] // criterion_group! generates an undocumented function

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::delay::DelayLoop;
use dfstab::feedback::Loop;
use dfstab::linear::{stable_set, LoopParams};
use dfstab::vehicle::Vehicle;

fn bench(c: &mut Criterion) {
    let v = Vehicle::max_q();
    let l = Loop::lester(&v, 20.0, 35.0, 0.4, 2.0, 90.0).unwrap();
    let p = LoopParams::new(0.4, 2.0, 20.0).unwrap();
    c.bench_function("delay_paper_sweep_a1_0_80_tau_0.02", |b| {
        b.iter(|| {
            DelayLoop::lester(&l.linear.tf, &p, 0.02)
                .unwrap()
                .gain_sweep(0.0, 80.0)
                .unwrap()
        })
    });
    // The same loop without delay: the exact polynomial path, for scale.
    c.bench_function("delay_paper_undelayed_stable_set", |b| {
        b.iter(|| stable_set(&l.linear.tf, &p))
    });
    let d = DelayLoop::lester(&l.linear.tf, &p, 0.02).unwrap();
    c.bench_function("delay_paper_rhp_count_a1_35", |b| {
        b.iter(|| d.rhp_roots(35.0).unwrap())
    });
    c.bench_function("delay_paper_rightmost_roots_a1_35_sigma_-3", |b| {
        b.iter(|| d.rightmost_roots(35.0, -3.0).unwrap())
    });
    // a0 = 10: a stable interval of a1 between two crossings.
    let p10 = LoopParams::new(0.4, 2.0, 10.0).unwrap();
    c.bench_function("delay_paper_a0_10_sweep_a1_0_80_tau_0.02", |b| {
        b.iter(|| {
            DelayLoop::lester(&l.linear.tf, &p10, 0.02)
                .unwrap()
                .gain_sweep(0.0, 80.0)
                .unwrap()
        })
    });
    let d10 = DelayLoop::lester(&l.linear.tf, &p10, 0.02).unwrap();
    c.bench_function("delay_paper_a0_10_delay_margin_a1_8", |b| {
        b.iter(|| d10.delay_margin(8.0).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
