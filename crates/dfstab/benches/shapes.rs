//! Benchmark: elements of any shape (issue 24 item 5). `table_df_paper_grid`: the describing
//! function of a 16-point table on the paper's amplitude grid (SearchBox::default's 97 `sigma`
//! values, closed form by ramp pieces). `biased_balance_one_gain`: every biased cycle of the
//! asymmetric saturation `lower = -0.5`, `upper = 1` before `7/(s (s + 1) (s + 2))` (the loop of
//! `tests/biased_balance.rs`) in the loop's own search box.
//!
//! Medians recorded 2026-12-24 on the shared 2-core machine under a load average of about 9 (other
//! helpers building): table_df_paper_grid 26.5 us (0.27 us a value), biased_balance_one_gain
//! 2.66 ms.
#![allow(missing_docs)] // criterion_group! generates an undocumented function

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::balance::{biased_limit_cycles, SearchBox};
use dfstab::feedback::Loop;
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::statics::shapes::Table;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;

fn bench(c: &mut Criterion) {
    let pts: Vec<(f64, f64)> = (0..16)
        .map(|i| {
            let x = -3.0 + 6.0 * i as f64 / 15.0;
            (x, x.tanh())
        })
        .collect();
    let table = StaticNonlinearity::Table {
        points: Table::new(&pts).unwrap(),
    };
    let bx = SearchBox::default();
    let grid: Vec<f64> = (0..bx.n_sigma)
        .map(|i| {
            bx.sigma_min * (bx.sigma_max / bx.sigma_min).powf(i as f64 / (bx.n_sigma - 1) as f64)
        })
        .collect();
    c.bench_function("table_df_paper_grid", |b| {
        b.iter(|| {
            grid.iter()
                .map(|&a| table.describing_function(a).unwrap().re)
                .sum::<f64>()
        })
    });
    let asym = StaticNonlinearity::AsymmetricSaturation {
        slope: 1.0,
        lower: -0.5,
        upper: 1.0,
        input_offset: 0.0,
        output_offset: 0.0,
    };
    let tf = Tf::new(Poly::new(vec![7.0]), Poly::new(vec![0.0, 2.0, 3.0, 1.0])).unwrap();
    let lp = Loop::siso(&tf, Element::Static { element: asym }, "k", 1.0).unwrap();
    let sbx = lp.search_box();
    c.bench_function("biased_balance_one_gain", |b| {
        b.iter(|| biased_limit_cycles(&asym, &lp.linear, &sbx).unwrap().len())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
