//! `ChainCase::unsettled`: the nodes of a chain's harmonic-balance table without a periodic
//! steady state of the input's period. A chain with an undamped block `1/(s^2 + 1)` (its free
//! oscillation, excited from rest, never dies: no steady state of the input's period wherever the
//! block's input is not zero) behind a dead zone (zero input, so a steady state at rest, below
//! its half-width): the count against the nodes counted one by one here, the same at two gains;
//! a chain that settles everywhere counts 0.

#[path = "common/rate_limited.rs"]
mod rate_limited;

use dfstab::balance::{DfTable, SearchBox};
use dfstab::feedback::Loop;
use dfstab::nonlinearity::{Chain, Element, LinearBlock, Stage};
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::time::chain::balance::ChainDf;
use dfstab::time::chain::df::chain_describing_function;
use rate_limited::rate_limit_then_saturation;

fn plant() -> Tf {
    Tf::new(Poly::new(vec![1.0]), Poly::new(vec![0.0, 1.0, 1.0])).unwrap()
}

fn small_box() -> SearchBox {
    SearchBox {
        sigma_min: 0.1,
        sigma_max: 4.0,
        n_sigma: 4,
        w_min: 0.3,
        w_max: 3.0,
        n_w: 3,
        ..SearchBox::default()
    }
}

fn logs(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| (lo.ln() + (hi / lo).ln() * k as f64 / (n - 1) as f64).exp())
        .collect()
}

/// A dead zone (half-width 1), the undamped block `1/(s^2 + 1)`, a saturation 1.
fn undamped_chain() -> Chain {
    let undamped = LinearBlock::new(Poly::new(vec![1.0]), Poly::new(vec![1.0, 0.0, 1.0])).unwrap();
    let dz = Element::Static {
        element: StaticNonlinearity::DeadZone {
            slope: 1.0,
            half_width: 1.0,
        },
    };
    Chain::new(vec![
        Stage::Element(dz),
        Stage::Linear(undamped),
        Stage::Element(Element::Static {
            element: StaticNonlinearity::Saturation {
                slope: 1.0,
                breakpoint: 1.0,
            },
        }),
    ])
    .unwrap()
}

#[test]
fn a_chain_with_an_undamped_block_counts_its_unsettled_nodes() {
    let chain = undamped_chain();
    let bx = small_box();
    // Counted here: every node whose steady state is not found in the harmonic-balance periods.
    let s = ChainDf::hb_settings();
    let mut expected = 0;
    for &a in &logs(bx.sigma_min, bx.sigma_max, bx.n_sigma) {
        for &w in &logs(bx.w_min, bx.w_max, bx.n_w) {
            match chain_describing_function(&chain, a, w, &s) {
                Ok(_) => assert!(a < 1.0, "A {a} w {w} settled past the dead zone"),
                Err(dfstab::Error::NoConvergence { .. }) => expected += 1,
                Err(e) => panic!("A {a} w {w}: {e}"),
            }
        }
    }
    // The two amplitudes past the dead zone's half-width, at every frequency.
    assert_eq!(expected, 2 * bx.n_w);
    let l = Loop::siso(&plant(), chain, "k", 2.0).unwrap();
    let df = ChainDf::new(&l.element, s).unwrap();
    let table = DfTable::new(&df, bx).unwrap();
    for k in [2.0, 5.0] {
        let c = l.with_gain(k).chain_case_in(&table).unwrap();
        assert_eq!(c.unsettled, expected, "gain {k}");
    }
    assert_eq!(df.table_unsettled(), expected);
}

#[test]
fn a_chain_that_settles_everywhere_counts_none() {
    let chain = rate_limit_then_saturation(0.5, 1.0);
    let l = Loop::siso(&plant(), chain, "k", 2.0).unwrap();
    let df = ChainDf::new(&l.element, ChainDf::hb_settings()).unwrap();
    let table = DfTable::new(&df, small_box()).unwrap();
    let c = l.chain_case_in(&table).unwrap();
    assert_eq!(c.unsettled, 0);
}

/// `boundaries` of a chain says how many nodes of its search table had no steady state
/// (`CyclesBoundaries::unsettled`, issue 24: a branch seeded only there was silently missing),
/// the count `limit-cycles` gives on the same table, against the nodes counted one by one in
/// the first test. No branch is traced (the dead zone's zero slope leaves no linear crossing,
/// and below its half-width `N = 0`): without the count the output would be an empty boundary
/// and nothing more. (On the loop's own 49 x 49 box the count is 1150 of 2401 nodes and takes
/// about 85 s of CPU, 400 periods at every unsettled node: too slow for a test. The README
/// chain, which settles everywhere, counts 0 in tests/chain_balance.rs.)
#[test]
fn a_chains_boundaries_count_the_unsettled_nodes_of_their_table() {
    let l = Loop::siso(&plant(), undamped_chain(), "k", 2.0).unwrap();
    let opts = dfstab::balance::ContinuationOptions {
        a1_max: 4.0,
        ..Default::default()
    };
    let df = ChainDf::new(&l.element, ChainDf::hb_settings()).unwrap();
    let table = DfTable::new(&df, small_box()).unwrap();
    let b = l.chain_boundaries_in(&table, &opts).unwrap();
    // The two amplitudes of the box past the half-width, at its three frequencies.
    assert_eq!(b.unsettled, 2 * 3);
    assert_eq!(b.unsettled, l.chain_case_in(&table).unwrap().unsettled);
    assert!(b.branches.is_empty(), "{:?}", b.branches);
    assert!(b.linear_crossings.is_empty());
}

/// The process's memo of chain tables (`dfstab::time::chain::balance`'s module docs): a table
/// asked for again on a fresh `ChainDf` is the one built before (the cases on it equal, bit for
/// bit, and its unsettled count restored), and after `clear_table_memo` it is built node by node
/// again, the same. For the undamped chain (6 unsettled nodes) and the README chain (its
/// unstable cycle at A = 1.6099, w = 0.7881 lies in the box).
#[test]
fn a_chain_table_asked_for_again_is_the_same() {
    use dfstab::time::chain::balance::clear_table_memo;
    for (chain, unsettled) in [
        (undamped_chain(), 6),
        (rate_limit_then_saturation(0.5, 1.0), 0),
    ] {
        let l = Loop::siso(&plant(), chain, "k", 2.0).unwrap();
        let case = |clear: bool| {
            if clear {
                clear_table_memo();
            }
            let df = ChainDf::new(&l.element, ChainDf::hb_settings()).unwrap();
            let table = DfTable::new(&df, small_box()).unwrap();
            (l.chain_case_in(&table).unwrap(), df.table_unsettled())
        };
        let (built, again, rebuilt) = (case(true), case(false), case(true));
        assert_eq!(built.1, unsettled);
        assert_eq!(built, again);
        assert_eq!(built, rebuilt);
        if unsettled == 0 {
            assert!(!built.0.cycles.is_empty(), "{:?}", built.0);
        }
    }
}
