//! Benchmarks of a chain's describing function from its exact steady state
//! (`dfstab::time::chain::df`): one point, and the table on a 41 x 41 grid of `(A, w)` in
//! parallel (rayon), for a rate limit (1) then a saturation (0.8). Quoted as criterion medians.
//!
//! Target (issue 24): a chain's table for the paper's grid under 1 s on 2 cores. Medians on the
//! shared 2-core machine: before the shooting steady state (load 6-7) one point 0.44 ms
//! (slewing, `A = 1.5`, `w = 1`, 3 periods) and 0.55 ms (triangle, `A = 1`, `w = 2`, 7
//! periods), the 41 x 41 table 3.47 s (nodes near the onset of the limiter's triangle regime
//! settled over thousands of periods). With the periodic state solved by shooting
//! (`dfstab::time::chain::df`, at most 8 periods at every node of this grid; load 6): the
//! 41 x 41 table **688 ms** (646-732 ms), the 49 x 49 table of harmonic balance for the rate
//! limit 0.5 then saturation 1 before `2/(s (s + 1))` 1.07 s. Serially (one thread, load 7) the
//! 41 x 41 grid takes 0.78 s: 1062 nodes in 2 periods, 271 in 6, 341 in 8.
//!
//! The paper's grid (`paper_grid_72x110_parallel`: the default search box of figure 12, 72
//! amplitudes over `[0.01, 5]`, 110 frequencies over `[0.05, 20]`), 2026-12-25 at load 6-7:
//! main's binary **2.78 s**; with a node back at rest after its first period taken as steady
//! (one period, not two) and every row swept in `w` with each node's shooting seeded by the
//! node before (its periodic state and a Broyden-updated Jacobian,
//! `chain_describing_function_seeded`) **1.85 s** (1.73-1.97 s). Serially 4.5 s -> 1.64 s:
//! the nodes took 6213 x 2 + 14 x 4 + 843 x 6 + 850 x 8 = 24 340 periods, now 5647 x 1 +
//! 140 x 2 + 658 x 3 + 1475 x 4 (about 11 800). The 1 s on 2 cores is not met at this
//! load (about 135 us per period at load 7; the 5647 nodes in the chain's linear range are 0.76
//! s of the serial 1.64 s). In the same run: the 41 x 41 table 362 ms (was 688 ms at load 6),
//! the 49 x 49 harmonic-balance table 638 ms, `case_at_one_gain` 915 ms.
//!
//! With every node below the limiter's rate decided from closed forms
//! (`dfstab::time::chain::linear_range`: the 5647 nodes with `A w < 1`, the saturation's closed
//! form past its breakpoint, nothing integrated), 2026-12-25 03:27 UTC at load 8.6-9.8, main's
//! binary and this one alternated: `paper_grid_72x110_parallel` main **2.29 s / 2.37 s**, now
//! **1.33 s / 1.50 s** (0.60x). The 1 s on 2 cores is not shown at this load (the machine
//! has 2 cores for about 9 runnable jobs); what is left is the 2273 nodes past the rate.

//! The lead's idle run before this stop's merge (2026-12-25 09:36 UTC, load 1.2):
//! `paper_grid_72x110_parallel` **356 ms** (294-419 ms): the 1 s on 2 cores is met on an
//! idle machine. Since then the tables of harmonic balance (`table_49x49_parallel`,
//! `case_at_one_gain`) are memoised per process (`dfstab::time::chain::balance`); these benches
//! clear the memo at every iteration, so they still measure the table built node by node.

// criterion_group! generates an undocumented public function
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use dfstab::nonlinearity::{Chain, Element, Stage};
use dfstab::statics::StaticNonlinearity;
use dfstab::time::chain::balance::clear_table_memo;
use dfstab::time::chain::df::{chain_describing_function, ChainDfSettings};
use dfstab::time::chain::table::ChainDfTable;

fn chain() -> Chain {
    Chain::new(vec![
        Stage::Element(Element::RateLimit { rate: 1.0 }),
        Stage::Element(Element::Static {
            element: StaticNonlinearity::Saturation {
                slope: 1.0,
                breakpoint: 0.8,
            },
        }),
    ])
    .unwrap()
}

fn point(c: &mut Criterion) {
    let ch = chain();
    let s = ChainDfSettings::default();
    let mut g = c.benchmark_group("chain_df_point");
    for (name, a, w) in [("slewing_A1.5_w1", 1.5, 1.0), ("triangle_A1_w2", 1.0, 2.0)] {
        g.bench_function(name, |b| {
            b.iter(|| chain_describing_function(&ch, black_box(a), black_box(w), &s).unwrap())
        });
    }
    g.finish();
}

fn table(c: &mut Criterion) {
    let ch = chain();
    let s = ChainDfSettings::default();
    let n = 41;
    let log =
        |lo: f64, hi: f64, k: usize| (lo.ln() + (hi / lo).ln() * k as f64 / (n - 1) as f64).exp();
    let amps: Vec<f64> = (0..n).map(|k| log(0.2, 5.0, k)).collect();
    let ws: Vec<f64> = (0..n).map(|k| log(0.1, 10.0, k)).collect();
    let mut g = c.benchmark_group("chain_df_table");
    g.sample_size(10);
    g.bench_function("grid_41x41_parallel", |b| {
        b.iter(|| ChainDfTable::new(&ch, &amps, &ws, &s).unwrap())
    });
    // The paper's grid (the default search box, the one figure 12 uses): 72 amplitudes over
    // [0.01, 5], 110 frequencies over [0.05, 20], log-spaced.
    let bx = dfstab::balance::SearchBox::default();
    let logn = |lo: f64, hi: f64, n: usize, k: usize| {
        (lo.ln() + (hi / lo).ln() * k as f64 / (n - 1) as f64).exp()
    };
    let pa: Vec<f64> = (0..bx.n_sigma)
        .map(|k| logn(bx.sigma_min, bx.sigma_max, bx.n_sigma, k))
        .collect();
    let pw: Vec<f64> = (0..bx.n_w)
        .map(|k| logn(bx.w_min, bx.w_max, bx.n_w, k))
        .collect();
    g.bench_function("paper_grid_72x110_parallel", |b| {
        b.iter(|| ChainDfTable::new(&ch, &pa, &pw, &s).unwrap())
    });
    g.finish();
}

/// The table harmonic balance builds ([`dfstab::time::chain::balance`]): the chain's steady
/// state at every node of its search box (49 x 49), rate limit 0.5 then saturation 1 before
/// `2/(s (s + 1))`.
fn hb_table(c: &mut Criterion) {
    use dfstab::balance::DfTable;
    let tf = dfstab::tf::Tf::new(
        dfstab::poly::Poly::new(vec![1.0]),
        dfstab::poly::Poly::new(vec![0.0, 1.0, 1.0]),
    )
    .unwrap();
    let ch = Chain::new(vec![
        Stage::Element(Element::RateLimit { rate: 0.5 }),
        Stage::Element(Element::Static {
            element: StaticNonlinearity::Saturation {
                slope: 1.0,
                breakpoint: 1.0,
            },
        }),
    ])
    .unwrap();
    let l = dfstab::feedback::Loop::siso(&tf, ch, "k", 2.0).unwrap();
    let (df, bx) = l.chain_describing().unwrap();
    let mut g = c.benchmark_group("chain_hb");
    g.sample_size(10);
    // Each iteration builds the table node by node (not from the process's memo).
    g.bench_function("table_49x49_parallel", |b| {
        b.iter(|| {
            clear_table_memo();
            DfTable::new(&df, bx).unwrap()
        })
    });
    g.bench_function("case_at_one_gain", |b| {
        b.iter(|| {
            clear_table_memo();
            l.chain_case().unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, point, table, hb_table);
criterion_main!(benches);
