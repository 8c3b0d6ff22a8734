//! Benchmark: harmonic balance of a ring of two elements at one gain (issue 24: under 5 ms,
//! criterion median). The ring is tests/ring.rs's: saturation 1, `1/(s+1)`, saturation 0.5,
//! `10/(s(s+2))`. `ring_case_one_gain` is the whole call, the ring's describing-function table
//! included ([`dfstab::feedback::Loop::ring_case`]); `ring_case_in_one_gain` reuses a table built
//! once (as `limit-cycles` does for a list of gains).
//!
//! `ring_df_table` is the table alone. The table depends on the ring, not on the gain: the
//! ring's tabulation ([`dfstab::ring::RingDf`], `tabulate`) takes the links once per frequency
//! and a static first place once per amplitude, and `limit-cycles` and `boundaries` build it once
//! for every gain.
//!
//! Medians (2026-12-24, the shared 2-core machine, load average about 6 with other helpers
//! building): before the ring's own tabulation `ring_case_one_gain` 12.98 ms and
//! `ring_case_in_one_gain` 1.70 ms; with it `ring_case_one_gain` 5.73 ms, `ring_df_table`
//! 3.69 ms, `ring_case_in_one_gain` 1.47 ms; again on the final branch (load 4-6):
//! `ring_case_one_gain` 5.90 ms, `ring_df_table` 3.21 ms, `ring_case_in_one_gain` 0.94 ms. The
//! issue's 5 ms for the whole call at one gain is not met on this loaded machine (the table's
//! 12 319 nodes are most of it); the balance at each further gain, on the table built once, is.
//!
//! Profiled (perf, 2026-12-25): a third of the call was `malloc`/`free` of one `Vec` per node
//! (the table's branches and their label ids) and the table's drop; `hypot` twice per node in
//! the residual. With the table stored flat ([`dfstab::nonlinearity::DfGrid`]) and `|N G|`
//! taken once, main's and this binary alternated in the same minutes (load 5-6):
//! `ring_case_one_gain` 5.83 / 7.44 ms (main) against **4.44 / 2.45 ms**, `ring_df_table`
//! 5.10 / 3.97 ms against 1.69 / 1.81 ms, `ring_case_in_one_gain` 1.27 / 1.15 ms against
//! 1.54 / 1.17 ms (unchanged: the search itself). Under 5 ms at one cold gain in both runs.
//! Idle (load 1-5, the lead, session 12, main b9b165a5): `ring_case_one_gain` 1.09 ms,
//! `ring_df_table` 0.74 ms, `ring_case_in_one_gain` 0.76 ms.
#![allow(missing_docs)] // criterion_group! generates an undocumented function

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::balance::DfTable;
use dfstab::feedback::Loop;
use dfstab::nonlinearity::{Block, Chain, Element, Ring};
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;

fn sat(d: f64) -> Block {
    Block::Nonlinear(Chain::from(Element::Static {
        element: StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: d,
        },
    }))
}

fn lin(num: &[f64], den: &[f64]) -> Block {
    Block::Linear(Tf {
        num: Poly::new(num.to_vec()),
        den: Poly::new(den.to_vec()),
    })
}

fn bench(c: &mut Criterion) {
    let ring = Ring::new(vec![
        sat(1.0),
        lin(&[1.0], &[1.0, 1.0]),
        sat(0.5),
        lin(&[1.0], &[0.0, 2.0, 1.0]),
    ])
    .unwrap();
    let l = Loop::from_ring(&ring, "k", 10.0).unwrap();
    assert_eq!(l.ring_case().unwrap().cycles.len(), 1);
    c.bench_function("ring_case_one_gain", |b| b.iter(|| l.ring_case().unwrap()));
    let (df, bx) = l.ring_describing().unwrap();
    c.bench_function("ring_df_table", |b| {
        b.iter(|| DfTable::new(&df, bx).unwrap())
    });
    let table = DfTable::new(&df, bx).unwrap();
    c.bench_function("ring_case_in_one_gain", |b| {
        b.iter(|| l.ring_case_in(&table).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
