//! Benchmark: harmonic balance of a ring of two elements at one gain (issue 24: under 5 ms,
//! criterion median). The ring is tests/ring.rs's: saturation 1, `1/(s+1)`, saturation 0.5,
//! `10/(s(s+2))`. `ring_case_one_gain` is the whole call, the ring's describing-function table
//! included ([`dfstab::feedback::Loop::ring_case`]); `ring_case_in_one_gain` reuses a table built
//! once (as `limit-cycles` does for a list of gains).
//!
//! Medians recorded 2026-12-24 on the shared 2-core machine at a load average of about 6.4 (other
//! helpers building): `ring_case_in_one_gain` 0.92 ms (the 5 ms target met for the balance on a
//! table built once), `ring_case_one_gain` 13.6 ms (the table of 97 x 127 nodes, two describing
//! functions a node, is most of it: above the 5 ms target for the whole call).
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
    let table = DfTable::new(&df, bx).unwrap();
    c.bench_function("ring_case_in_one_gain", |b| {
        b.iter(|| l.ring_case_in(&table).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
