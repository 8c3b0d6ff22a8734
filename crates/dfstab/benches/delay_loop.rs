//! Benchmark: a delay wired through the loop (issue 23) on the paper's worked example
//! (`Loop::lester`, max-q vehicle, `a0 = 20`, `a1 = 35 s`, `xi = 0.4`, `wn = 2 rad/s`,
//! `beta_l = 90 deg`) and on the stable `a0 = 10`, `a1 = 5 s`, `xi = 0.7`, `wn = 5 rad/s`.
//!
//! Targets: harmonic balance (`Loop::case`, the global limit-cycle search with its table of the
//! engine's describing function) with a delay `tau = 0.02 s` within 1.5x of the same loop without
//! one; the linear stability sweep of the loop with the delay (`Loop::stable_gains_within`, every
//! crossing with `a1 <= 80`) under 10 ms; `margins` (linear + describing function) for the worked
//! example.
//!
//! Medians recorded in the session of issue 23 on the shared 2-core machine (load average about
//! 9, `--warm-up-time 1 --measurement-time 3`, one run):
//! `delay_loop_hb_worked_a1_35_undelayed` 16.8 ms, `delay_loop_hb_worked_a1_35_tau_0.02`
//! **17.6 ms** (1.05x the undelayed loop; target 1.5x), `delay_loop_linear_sweep_worked_a1_80_tau_0.02`
//! **56.5 us** (target 10 ms), `delay_loop_margins_worked_tau_0.02` **20.4 ms** (the worked
//! example already has its limit cycle, so the describing-function margins stop at the search),
//! `delay_loop_margins_a0_10_a1_5_tau_0.02` 227 ms (the full margin search: 48 amplitudes and
//! three golden-section refinements).
#![allow(missing_docs)] // criterion_group! generates an undocumented function

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::feedback::Loop;
use dfstab::vehicle::Vehicle;

fn bench(c: &mut Criterion) {
    let v = Vehicle::max_q();
    let worked = Loop::lester(&v, 20.0, 35.0, 0.4, 2.0, 90.0).unwrap();
    let delayed = worked.with_delay(0.02).unwrap();
    c.bench_function("delay_loop_hb_worked_a1_35_undelayed", |b| {
        b.iter(|| worked.case(worked.search_box(), false).unwrap())
    });
    c.bench_function("delay_loop_hb_worked_a1_35_tau_0.02", |b| {
        b.iter(|| delayed.case(delayed.search_box(), false).unwrap())
    });
    c.bench_function("delay_loop_linear_sweep_worked_a1_80_tau_0.02", |b| {
        b.iter(|| delayed.stable_gains_within(80.0).unwrap())
    });
    c.bench_function("delay_loop_margins_worked_tau_0.02", |b| {
        b.iter(|| {
            (
                delayed.linear_margins().unwrap(),
                delayed.df_margins(1.0).unwrap(),
            )
        })
    });
    let stable = Loop::lester(&v, 10.0, 5.0, 0.7, 5.0, 90.0)
        .unwrap()
        .with_delay(0.02)
        .unwrap();
    c.bench_function("delay_loop_margins_a0_10_a1_5_tau_0.02", |b| {
        b.iter(|| {
            (
                stable.linear_margins().unwrap(),
                stable.df_margins(1.0).unwrap(),
            )
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
