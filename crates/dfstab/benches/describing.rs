//! Benchmarks of the closed-form describing function: one point (default, attracting branch) and a
//! 100 x 100 (Omega, sigma) grid in parallel (rayon). Quoted as criterion medians.
//!
//! Target: one point under 5 us. Medians on the shared 2-core machine (load about 5; wall time, so
//! only comparisons taken back to back mean much), before and after the single-touch closed form,
//! the cheaper validation order and the factored quadrature:
//!
//! | case                     | before   | after    |
//! |--------------------------|----------|----------|
//! | dwell xi 0.4 Om 1.2 s 2  | 2.60 us  | 2.07 us  |
//! | touch xi 0.4 Om 1.2 s 1.1| 8.76 us  | 3.31 us  |
//! | touch xi 0.4 Om 1.0 s 0.9| 6.14 us  | 1.68 us  |
//! | linear xi 0.4 Om 1.2 s 0.5| 0.32 us | 0.24 us  |
//! | all_branches s 1.02      | 1.19 ms  | 0.93 ms  |

// criterion_group! generates an undocumented public function
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use dfstab::describing::{all_branches, describing_function};
use rayon::prelude::*;

fn one_point(c: &mut Criterion) {
    let mut g = c.benchmark_group("describing_point");
    for (name, om, sg) in [
        ("dwell_xi0.4_om1.2_s2", 1.2, 2.0),
        ("touch_xi0.4_om1.2_s1.1", 1.2, 1.1),
        ("touch_xi0.4_om1.0_s0.9", 1.0, 0.9),
        ("linear_xi0.4_om1.2_s0.5", 1.2, 0.5),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                describing_function(black_box(0.4), black_box(om), black_box(sg), 90.0).unwrap()
            })
        });
    }
    g.bench_function("all_branches_xi0.4_om1.2_s1.02", |b| {
        b.iter(|| all_branches(black_box(0.4), black_box(1.2), black_box(1.02), 90.0).unwrap())
    });
    g.finish();
}

fn grid(c: &mut Criterion) {
    let oms: Vec<f64> = (0..100).map(|i| 0.2 + 1.8 * i as f64 / 99.0).collect();
    let sgs: Vec<f64> = (0..100).map(|j| 0.25 + 2.75 * j as f64 / 99.0).collect();
    let pts: Vec<(f64, f64)> = oms
        .iter()
        .flat_map(|&o| sgs.iter().map(move |&s| (o, s)))
        .collect();
    let mut g = c.benchmark_group("describing_grid");
    g.sample_size(10);
    g.bench_function("grid_100x100_xi0.4_parallel", |b| {
        b.iter(|| {
            pts.par_iter()
                .map(|&(o, s)| describing_function(0.4, o, s, 90.0).unwrap().value.n_mag())
                .sum::<f64>()
        })
    });
    g.finish();
}

criterion_group!(benches, one_point, grid);
criterion_main!(benches);
