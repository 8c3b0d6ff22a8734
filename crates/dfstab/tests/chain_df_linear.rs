//! A chain's describing function decided in its linear range
//! (`dfstab::time::chain::linear_range`): over the paper's grid (72 x 110) and a grid of a chain
//! with a resonant linear block, every decided node against the exact steady state found by
//! shooting from rest (to 1e-9), the shooting's own stage amplitudes inside every threshold at
//! those nodes, the decision never taken just above a threshold (where the shooting's `N` has left
//! the linear gain), nor for stages that are never decided; and the table built with the decision
//! against the shooting at every node.

use dfstab::nonlinearity::{Chain, Element, LinearBlock, Stage};
use dfstab::poly::Poly;
use dfstab::time::chain::df::{chain_describing_function, ChainDfSettings};
use dfstab::time::chain::linear_range::{linear_range_point, LINEAR_MARGIN};
use dfstab::time::chain::table::ChainDfTable;
use num_complex::Complex64;

#[path = "common/chain_fine.rs"]
mod chain_fine;
use chain_fine::{chain, sat};

fn logs(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| (lo.ln() + (hi / lo).ln() * k as f64 / (n - 1) as f64).exp())
        .collect()
}

/// The paper's grid: the default search box (72 amplitudes over [0.01, 5], 110 frequencies over
/// [0.05, 20], log-spaced).
fn paper_grid() -> (Vec<f64>, Vec<f64>) {
    let bx = dfstab::balance::SearchBox::default();
    (
        logs(bx.sigma_min, bx.sigma_max, bx.n_sigma),
        logs(bx.w_min, bx.w_max, bx.n_w),
    )
}

/// A rate limit (1), then the resonant block `2 / (s^2 + 0.6 s + 1)`, then a saturation (0.8):
/// the rate limiter's input is a sinusoid through zero, the saturation's is shifted in phase and
/// amplified near `w = 1`.
fn resonant_chain() -> Chain {
    let lin = LinearBlock::new(Poly::new(vec![2.0]), Poly::new(vec![1.0, 0.6, 1.0])).unwrap();
    Chain::new(vec![
        Stage::Element(Element::RateLimit { rate: 1.0 }),
        Stage::Linear(lin),
        Stage::Element(sat(0.8)),
    ])
    .unwrap()
}

/// Every decided node of `chain` on `amps x ws` against the shooting from rest; returns the
/// number decided and the worst difference in `N`. `inside` checks the shooting's stage
/// amplitudes at a decided node against the thresholds.
fn decided_against_shooting(
    chain: &Chain,
    amps: &[f64],
    ws: &[f64],
    inside: impl Fn(&[f64], f64) -> bool,
) -> (usize, f64) {
    let s = ChainDfSettings::default();
    let (mut n, mut worst) = (0, 0.0f64);
    for &a in amps {
        for &w in ws {
            let Some(p) = linear_range_point(chain, a, w) else {
                continue;
            };
            n += 1;
            assert_eq!(p.periods, 0);
            let q = chain_describing_function(chain, a, w, &s).unwrap();
            worst = worst.max((p.n() - q.n()).norm());
            assert!(
                (p.n() - q.n()).norm() < 1e-9,
                "A {a} w {w}: {} vs {}",
                p.n(),
                q.n()
            );
            assert_eq!(p.stage_amplitudes.len(), q.stage_amplitudes.len());
            for (x, y) in p.stage_amplitudes.iter().zip(&q.stage_amplitudes) {
                assert!((x - y).abs() < 1e-9 * a, "A {a} w {w}: {x} vs {y}");
            }
            assert!(
                inside(&q.stage_amplitudes, w),
                "A {a} w {w}: the shooting leaves the linear range: {:?}",
                q.stage_amplitudes
            );
        }
    }
    (n, worst)
}

#[test]
fn decided_nodes_of_the_paper_grid_are_the_shootings_steady_states() {
    let c = chain(&[Element::RateLimit { rate: 1.0 }, sat(0.8)]);
    let (amps, ws) = paper_grid();
    // The limiter inside its rate; the saturation (the last stage) on either side of its
    // breakpoint (its closed form past it).
    let (n, worst) = decided_against_shooting(&c, &amps, &ws, |v, w| v[0] * w <= 1.0);
    eprintln!(
        "rate-limit > saturation, paper grid: {n} nodes decided, |N - shooting| <= {worst:.2e}"
    );
    // The nodes below the limiter's rate (A w < 1), counted independently.
    let expected = amps
        .iter()
        .flat_map(|&a| ws.iter().map(move |&w| (a, w)))
        .filter(|&(a, w)| a * w < 1.0)
        .count();
    assert_eq!(n, expected);
    assert!(n > 5000, "{n}");
    // Past the breakpoint N is the saturation's closed form, real and below 1.
    let p = linear_range_point(&c, 2.0, 0.1).unwrap();
    assert!(p.im == 0.0 && p.re < 0.6, "{}", p.n());
}

#[test]
fn decided_nodes_with_a_resonant_block_are_the_shootings_steady_states() {
    let c = resonant_chain();
    let (n, worst) = decided_against_shooting(&c, &logs(0.01, 5.0, 14), &logs(0.05, 20.0, 16), {
        |v, w| v[0] * w <= 1.0
    });
    eprintln!("rate-limit > linear > saturation: {n} nodes decided, |N - shooting| <= {worst:.2e}");
    assert!(n > 50, "{n}");
    // N there is the block's response, independently: 2 / (1 - w^2 + 0.6 j w).
    let (a, w) = (0.1, 0.7);
    let p = linear_range_point(&c, a, w).unwrap();
    let g = Complex64::new(2.0, 0.0) / Complex64::new(1.0 - w * w, 0.6 * w);
    assert!((p.n() - g).norm() < 1e-14, "{} vs {g}", p.n());
}

#[test]
fn the_decision_is_not_taken_above_a_threshold() {
    let s = ChainDfSettings::default();
    let c = chain(&[Element::RateLimit { rate: 1.0 }, sat(0.8)]);
    // Just inside both thresholds: decided.
    let inner = 1.0 - 2.0 * LINEAR_MARGIN;
    assert!(linear_range_point(&c, 0.8 * inner, 0.05).is_some());
    assert!(linear_range_point(&c, 0.5, 2.0 * inner).is_some());
    // Just above the limiter's rate: not decided, and a saturation before the limiter just
    // above its breakpoint (not the last stage): not decided.
    let sc = chain(&[sat(0.8), Element::RateLimit { rate: 1.0 }]);
    assert!(linear_range_point(&sc, 0.8 * inner, 0.05).is_some());
    for (c, a, w) in [
        (&c, 0.5, 2.0 * (1.0 + 1e-7)),
        (&sc, 0.8 * (1.0 + 1e-7), 0.05),
    ] {
        assert!(linear_range_point(c, a, w).is_none(), "A {a} w {w}");
    }
    // A little further (1e-3), the shooting's N has visibly left the linear gain 1: deciding
    // there would be wrong.
    for (c, a, w) in [(&c, 0.5, 2.0 * 1.001), (&sc, 0.8 * 1.001, 0.05)] {
        assert!(linear_range_point(c, a, w).is_none(), "A {a} w {w}");
        let q = chain_describing_function(c, a, w, &s).unwrap();
        let off = (q.n() - 1.0).norm();
        eprintln!("{} A {a} w {w}: |N - 1| = {off:.2e}", c.kind_name());
        assert!(off > 1e-7, "A {a} w {w}: {}", q.n());
    }
    // The resonant block lifts a rate limiter's input above its rate near w = 1 (|G(j)| =
    // 3.33): behind the block, A = 0.2 is decided far from resonance, not at it.
    let lin = LinearBlock::new(Poly::new(vec![2.0]), Poly::new(vec![1.0, 0.6, 1.0])).unwrap();
    let r = Chain::new(vec![
        Stage::Linear(lin),
        Stage::Element(Element::RateLimit { rate: 0.5 }),
        Stage::Element(sat(0.8)),
    ])
    .unwrap();
    assert!(linear_range_point(&r, 0.2, 0.1).is_some());
    assert!(linear_range_point(&r, 0.2, 1.0).is_none());
    let q = chain_describing_function(&r, 0.2, 1.0, &s).unwrap();
    assert!(q.stage_amplitudes[1] > 0.5, "{:?}", q.stage_amplitudes);
}

#[test]
fn stages_without_a_decidable_linear_range_are_never_decided() {
    let unstable = LinearBlock::new(Poly::new(vec![1.0]), Poly::new(vec![-1.0, 1.0])).unwrap();
    let integrator = LinearBlock::new(Poly::new(vec![1.0]), Poly::new(vec![0.0, 1.0])).unwrap();
    let relay = Element::Static {
        element: dfstab::statics::StaticNonlinearity::Relay { level: 1.0 },
    };
    let backlash = Element::Static {
        element: dfstab::statics::StaticNonlinearity::Backlash {
            slope: 1.0,
            half_gap: 1e-3,
        },
    };
    let engine = Element::engine(0.5, 20.0, 90.0).unwrap();
    let chains = [
        Chain::new(vec![Stage::Linear(unstable), Stage::Element(sat(1.0))]).unwrap(),
        Chain::new(vec![Stage::Linear(integrator), Stage::Element(sat(1.0))]).unwrap(),
        chain(&[sat(1.0), relay]),
        chain(&[sat(1.0), backlash]),
        chain(&[Element::RateLimit { rate: 10.0 }, engine]),
    ];
    for c in &chains {
        assert!(
            linear_range_point(c, 1e-3, 0.1).is_none(),
            "{}",
            c.kind_name()
        );
    }
    // A dead zone wider than the amplitude: N = 0 (its output is 0), as the shooting finds.
    let dz = Element::Static {
        element: dfstab::statics::StaticNonlinearity::DeadZone {
            slope: 1.0,
            half_width: 0.5,
        },
    };
    let c = chain(&[Element::RateLimit { rate: 1.0 }, dz, sat(0.8)]);
    let p = linear_range_point(&c, 0.3, 1.0).unwrap();
    let q = chain_describing_function(&c, 0.3, 1.0, &ChainDfSettings::default()).unwrap();
    assert_eq!(p.n(), Complex64::new(0.0, 0.0));
    assert!(q.n().norm() < 1e-12, "{}", q.n());
}

/// The table with the decision against the shooting from rest at every node of a grid that
/// crosses both thresholds (decided nodes and shot nodes alike).
#[test]
fn the_table_is_the_shootings_at_every_node() {
    let s = ChainDfSettings::default();
    for c in [
        chain(&[Element::RateLimit { rate: 1.0 }, sat(0.8)]),
        resonant_chain(),
    ] {
        let (amps, ws) = (logs(0.05, 5.0, 9), logs(0.05, 20.0, 13));
        let t = ChainDfTable::new(&c, &amps, &ws, &s).unwrap();
        let mut worst = 0.0f64;
        for (i, &a) in amps.iter().enumerate() {
            for (j, &w) in ws.iter().enumerate() {
                let (re, im) = t.values[i * ws.len() + j];
                let q = chain_describing_function(&c, a, w, &s).unwrap();
                worst = worst.max((Complex64::new(re, im) - q.n()).norm());
            }
        }
        eprintln!("{}: table vs shooting <= {worst:.2e}", c.kind_name());
        assert!(worst < 1e-9, "{worst:e}");
    }
}
