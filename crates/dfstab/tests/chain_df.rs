//! The describing function of a chain from its exact periodic steady state
//! (`dfstab::time::chain::df`): a rate limiter then a saturation against a fine fixed-step run of
//! the chain written independently (tests/common/chain_fine.rs, to 1e-6), and chains that reduce to one element against that element's
//! closed form (the saturation's, the rate limiter's) to 1e-9.

use dfstab::nonlinearity::{Chain, Element, Stage};
use dfstab::ratelimit::RateLimiter;
use dfstab::statics::StaticNonlinearity;
use dfstab::time::chain::df::{chain_describing_function, ChainDfSettings};

#[path = "common/chain_fine.rs"]
mod chain_fine;
use chain_fine::{chain, fine_df, sat};

#[test]
fn a_rate_limit_then_a_saturation_matches_a_fine_fixed_step_run() {
    let c = chain(&[Element::RateLimit { rate: 1.0 }, sat(0.8)]);
    for (a, w) in [(1.5, 1.0), (3.0, 0.5), (1.0, 2.0), (0.9, 0.3)] {
        let p = chain_describing_function(&c, a, w, &ChainDfSettings::default()).unwrap();
        let m = 400_000;
        let fine = fine_df(a, w, 1.0, 0.8, m, 12);
        let coarse = fine_df(a, w, 1.0, 0.8, m / 2, 12);
        let err = (p.n() - fine).norm();
        eprintln!(
            "A {a} w {w}: N = {:.12} {:+.12}j, |N - fine| = {err:.2e}, |fine - coarse| = {:.2e}, periods {}",
            p.re,
            p.im,
            (fine - coarse).norm(),
            p.periods
        );
        assert!(err < 1e-6, "A {a} w {w}: {} vs {fine} ({err:e})", p.n());
        // The stages' input amplitudes: A, the limiter's output's, the saturation's output's.
        assert_eq!(p.stage_amplitudes.len(), 3);
        assert!((p.stage_amplitudes[0] - a).abs() < 1e-9 * a);
        assert!((p.stage_amplitudes[2] - p.n().norm() * a).abs() < 1e-12 * a);
    }
}

#[test]
fn chains_that_reduce_to_one_element_give_its_closed_form() {
    let s = ChainDfSettings::default();
    // A saturation behind a rate limit far above any reachable rate: the saturation's closed
    // form, real.
    for a in [0.5, 1.3, 4.0] {
        let p = chain_describing_function(
            &chain(&[Element::RateLimit { rate: 1e6 }, sat(1.0)]),
            a,
            1.0,
            &s,
        )
        .unwrap();
        let exact = StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 1.0,
        }
        .describing_function(a)
        .unwrap();
        assert!((p.n() - exact).norm() < 1e-9, "A {a}: {} vs {exact}", p.n());
    }
    // A rate limiter behind a saturation far above any reachable amplitude: the rate
    // limiter's closed form (amplitude- and frequency-dependent, complex).
    let rl = RateLimiter::new(1.0).unwrap();
    for (a, w) in [(2.0, 1.0), (5.0, 0.7), (0.8, 3.0)] {
        let p = chain_describing_function(
            &chain(&[sat(1e6), Element::RateLimit { rate: 1.0 }]),
            a,
            w,
            &s,
        )
        .unwrap();
        let exact = rl.describing_function(a, w).unwrap();
        assert!(
            (p.n() - exact).norm() < 1e-9,
            "A {a} w {w}: {} vs {exact}",
            p.n()
        );
        assert!(p.im < 0.0, "a rate limit lags");
    }
    // A chain of one is its element's time domain: the same closed form.
    let p = chain_describing_function(&Chain::from(Element::RateLimit { rate: 1.0 }), 2.0, 1.0, &s)
        .unwrap();
    assert!((p.n() - rl.describing_function(2.0, 1.0).unwrap()).norm() < 1e-9);
}

#[test]
fn a_block_without_a_steady_state_and_bad_input_are_refused() {
    let s = ChainDfSettings::default();
    let c = chain(&[Element::RateLimit { rate: 1.0 }, sat(1.0)]);
    for (a, w, name) in [
        (0.0, 1.0, "amplitude"),
        (1.0, -1.0, "w"),
        (f64::NAN, 1.0, "amplitude"),
    ] {
        let e = chain_describing_function(&c, a, w, &s)
            .unwrap_err()
            .to_string();
        assert!(e.contains(name), "{e}");
    }
    // An unstable block `1/(s - 1)` between the stages: the response grows, no periodic
    // steady state.
    let integ = Chain::new(vec![
        Stage::Element(sat(1.0)),
        Stage::Linear(
            dfstab::nonlinearity::LinearBlock::new(
                dfstab::poly::Poly::new(vec![1.0]),
                dfstab::poly::Poly::new(vec![-1.0, 1.0]),
            )
            .unwrap(),
        ),
        Stage::Element(sat(1.0)),
    ])
    .unwrap();
    let few = ChainDfSettings {
        max_periods: 20,
        ..s
    };
    let e = chain_describing_function(&integ, 2.0, 1.0, &few)
        .unwrap_err()
        .to_string();
    assert!(e.contains("steady state"), "{e}");
}

/// The spacing's error of [`ChainDfTable::interpolate`] as its module docs state it: at the
/// centres of the cells of a 41 x 41 logarithmic grid, against the describing function
/// computed there.
#[test]
fn interpolation_error_is_what_the_docs_say() {
    use dfstab::time::chain::table::ChainDfTable;
    let c = chain(&[Element::RateLimit { rate: 1.0 }, sat(0.8)]);
    let s = ChainDfSettings::default();
    let n = 41;
    let log =
        |lo: f64, hi: f64, k: usize| (lo.ln() + (hi / lo).ln() * k as f64 / (n - 1) as f64).exp();
    let amps: Vec<f64> = (0..n).map(|k| log(0.2, 5.0, k)).collect();
    let ws: Vec<f64> = (0..n).map(|k| log(0.1, 10.0, k)).collect();
    let t = ChainDfTable::new(&c, &amps, &ws, &s).unwrap();
    // Every node is the direct value: this one lies in the chain's linear range (A w < 1,
    // A < 0.8), where the table takes the closed form (N = 1) and the direct value is the
    // shooting's, equal to it within the steady state's settling (chain_df_linear.rs).
    let p = chain_describing_function(&c, amps[7], ws[11], &s).unwrap();
    let node = t.interpolate(amps[7], ws[11]).unwrap();
    assert!((node - p.n()).norm() < 1e-11, "{node} vs {}", p.n());
    assert_eq!(node, num_complex::Complex64::new(1.0, 0.0));
    // Cell centres: every fourth cell each way (100 cells).
    let mut errs = Vec::new();
    for i in (0..n - 1).step_by(4) {
        for j in (0..n - 1).step_by(4) {
            let (a, w) = ((amps[i] * amps[i + 1]).sqrt(), (ws[j] * ws[j + 1]).sqrt());
            let d = chain_describing_function(&c, a, w, &s).unwrap().n();
            errs.push((t.interpolate(a, w).unwrap() - d).norm());
        }
    }
    errs.sort_by(f64::total_cmp);
    let (worst, median) = (errs[errs.len() - 1], errs[errs.len() / 2]);
    eprintln!("interpolation error: worst {worst:.2e}, median {median:.2e}");
    assert!(
        worst < 2e-2 && median < 5e-4,
        "worst {worst:e} median {median:e}"
    );
    // Outside the range: refused by name.
    let e = t.interpolate(0.1, 1.0).unwrap_err().to_string();
    assert!(e.contains("amplitude"), "{e}");
    let e = ChainDfTable::new(&c, &[1.0, 0.5], &ws, &s)
        .unwrap_err()
        .to_string();
    assert!(e.contains("amplitudes[1]"), "{e}");
}

/// The table's sweep seeds every node's shooting with the node before it (its periodic state
/// and a Broyden-updated Jacobian): the steady states must be those found from rest, node by
/// node, to the settling tolerance, in fewer periods. Chains with one continuous state (a rate
/// limiter) and with three (a rate limiter, a second-order linear block).
#[test]
fn a_seeded_sweep_gives_the_steady_states_found_from_rest() {
    use dfstab::nonlinearity::LinearBlock;
    use dfstab::poly::Poly;
    use dfstab::time::chain::df::chain_describing_function_seeded;
    let s = ChainDfSettings::default();
    let lin = LinearBlock::new(Poly::new(vec![4.0]), Poly::new(vec![4.0, 2.0, 1.0])).unwrap();
    let chains = [
        chain(&[Element::RateLimit { rate: 1.0 }, sat(0.8)]),
        Chain::new(vec![
            Stage::Element(Element::RateLimit { rate: 1.0 }),
            Stage::Linear(lin),
            Stage::Element(sat(0.8)),
        ])
        .unwrap(),
    ];
    let logs = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
        (0..n)
            .map(|k| (lo.ln() + (hi / lo).ln() * k as f64 / (n - 1) as f64).exp())
            .collect()
    };
    for c in &chains {
        let (mut seeded, mut rest, mut worst) = (0, 0, 0.0f64);
        for &a in &logs(0.05, 5.0, 8) {
            let mut seed = None;
            for &w in &logs(0.05, 20.0, 30) {
                let (p, next) =
                    chain_describing_function_seeded(c, a, w, &s, seed.as_ref()).unwrap();
                seed = next;
                let q = chain_describing_function(c, a, w, &s).unwrap();
                worst = worst.max((p.n() - q.n()).norm());
                for (x, y) in p.stage_amplitudes.iter().zip(&q.stage_amplitudes) {
                    assert!((x - y).abs() < 1e-9 * a, "A {a} w {w}: {x} vs {y}");
                }
                seeded += p.periods;
                rest += q.periods;
            }
        }
        eprintln!(
            "{}: |N seeded - N from rest| <= {worst:.2e}; periods {seeded} vs {rest}",
            c.kind_name()
        );
        assert!(worst < 1e-9, "{worst:e}");
        assert!(seeded < rest, "{seeded} periods seeded vs {rest} from rest");
    }
}
