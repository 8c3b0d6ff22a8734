//! Criterion benchmark of the figure-12 checkpoints: [`dfstab::balance::boundaries`] over the full
//! figure-12 set, then [`dfstab::verify::verify_branches`] on the paper's loop of every curve:
//! `xi = 0.4`, `a0 = 10..50` step 10, `wn = 2..5`, `a1` up to 80, `beta_l = 90 deg`, default
//! [`dfstab::verify::BoundaryVerifySettings`] (up to 3 points per branch, 300 s stable runs,
//! bisection with 200 s runs, relative width 1e-2, at most 12 runs; then, per threshold, the
//! bisection continued to 1e-9 and the saddle cycle found, and the exact periodic orbit of every
//! row). Target: under 10 s on two cores.
//!
//! Recorded median (2 cores, load average about 2): 1.10 s (10 samples, estimate 1.09-1.11 s),
//! 150 points (141 before the jump-band branches were searched by default); before the saddle and
//! orbit searches were added it was 0.73 s.
//!
//! Session 7 (the saddle search staged from the 1e-2 bracket in steps of 1e-3 down to 1e-8; the
//! machine's speed varied by a third from one minute to the next): 1.196 s (10 samples, estimate
//! 1.149-1.250 s), against 1.788 s at the head of session 5. The bisection the paragraph above
//! describes went on to 1e-9 for every threshold; it now stops as soon as the saddle is found.

// criterion_group! generates an undocumented function.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::balance::{boundaries, ContinuationOptions, SearchBox};
use dfstab::describing::EngineDf;
use dfstab::feedback::Loop;
use dfstab::vehicle::Vehicle;
use dfstab::verify::{verify_branches, BoundaryVerifySettings};
use rayon::prelude::*;

fn bench(c: &mut Criterion) {
    let settings = BoundaryVerifySettings::default();
    let a0s = [10.0, 20.0, 30.0, 40.0, 50.0];
    let wns = [2.0, 3.0, 4.0, 5.0];
    let v = Vehicle::max_q();
    let plant = v.plant().unwrap();
    let mut g = c.benchmark_group("verify figure 12");
    g.sample_size(10);
    g.bench_function("xi 0.4 a0 10-50 wn 2-5 a1 to 80", |b| {
        b.iter(|| {
            let curves = boundaries(
                |wn| EngineDf::new(0.4, wn, 90.0),
                &plant,
                0.4,
                &a0s,
                &wns,
                SearchBox::default(),
                &ContinuationOptions::default(),
                &|| {},
            )
            .unwrap();
            let rows: Vec<usize> = curves
                .par_iter()
                .map(|cv| {
                    let l = Loop::lester(&v, cv.a0, 35.0, 0.4, cv.wn, 90.0).unwrap();
                    verify_branches(&l, &cv.branches, &settings, &|_, _| {})
                        .unwrap()
                        .len()
                })
                .collect();
            assert!(rows.iter().sum::<usize>() > 0);
            rows
        });
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
