//! Harmonic balance against exact answers: the relay textbook case, the saturated linear engine whose
//! limit cycles are the phase crossovers of the linear loop, a brute-force search that must find
//! nothing more than the fast one, and stability against the exact closed-loop roots.

use dfstab::balance::{
    brute_force_limit_cycles, growth_rate, limit_cycles, saturation_gain, DfTable, LinearPart,
    SaturatedEngine, SearchBox, Stability,
};
use dfstab::linear::{self, LoopParams};
use dfstab::poly::Poly;
use dfstab::tf::Tf;
use dfstab::vehicle::Vehicle;
use num_complex::Complex64;

fn split_jw(p: &Poly) -> (Poly, Poly) {
    let n = p.coeffs().len();
    let (mut re, mut im) = (vec![0.0; n], vec![0.0; n]);
    for (k, &c) in p.coeffs().iter().enumerate() {
        match k % 4 {
            0 => re[k] = c,
            1 => im[k] = c,
            2 => re[k] = -c,
            _ => im[k] = -c,
        }
    }
    (Poly::new(re), Poly::new(im))
}

/// Exact limit cycles of saturation + linear engine: phase crossovers of `L = E G` with `|L| > 1`,
/// `sigma` from `saturation_gain(sigma) = 1/|L|` by bisection.
fn exact_saturated(plant: &Tf, p: &LoopParams, a1: f64, bx: &SearchBox) -> Vec<(f64, f64)> {
    let l = linear::linear_open_loop(plant, p, a1);
    let (nr, ni) = split_jw(&l.num);
    let (dr, di) = split_jw(&l.den);
    // Im(num conj den) = ni dr - nr di
    let f = &(&ni * &dr) - &(&nr * &di);
    let mut out = Vec::new();
    for w in f.real_roots_in(bx.w_min, bx.w_max) {
        let v = l.eval_jw(w);
        if v.re < -1.0 {
            let target = 1.0 / v.norm();
            let (mut lo, mut hi) = (1.0, 1e6);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if saturation_gain(mid) > target {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            let s = 0.5 * (lo + hi);
            if s <= bx.sigma_max {
                out.push((s, w));
            }
        }
    }
    out
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A random loop with the saturated engine: `xi` in [0.2, 0.8], `wn` in [1.5, 5.5] rad/s, `a0` in
/// [5, 55], `a1` in [1, 71] s (drawn in that order).
fn random_saturated_loop(rng: &mut Lcg, plant: &Tf) -> (SaturatedEngine, LinearPart) {
    let xi = 0.2 + 0.6 * rng.next();
    let wn = 1.5 + 4.0 * rng.next();
    let a0 = 5.0 + 50.0 * rng.next();
    let a1 = 1.0 + 70.0 * rng.next();
    let nl = SaturatedEngine {
        xi,
        wn,
        beta_limit_rad: 1.0,
    };
    let lp = LinearPart::paper(plant, a0, a1);
    (nl, lp)
}

#[test]
fn saturated_engine_matches_phase_crossovers() {
    let plant = Vehicle::max_q().plant().unwrap();
    let bx = SearchBox::default();
    let mut rng = Lcg(7);
    let mut total = 0;
    for _ in 0..40 {
        let (nl, lp) = random_saturated_loop(&mut rng, &plant);
        let (xi, wn, a0, a1) = (nl.xi, nl.wn, lp.p0.coeff(0), lp.k);
        let table = DfTable::new(&nl, bx).unwrap();
        let found = limit_cycles(&table, &lp).unwrap();
        let exact = exact_saturated(&plant, &LoopParams::new(xi, wn, a0).unwrap(), a1, &bx);
        assert_eq!(
            found.cycles.len(),
            exact.len(),
            "xi {xi} wn {wn} a0 {a0} a1 {a1}: {found:?} vs {exact:?}"
        );
        for (s, w) in &exact {
            let c = found
                .cycles
                .iter()
                .find(|c| (c.w - w).abs() < 1e-8 * w)
                .expect("exact limit cycle found");
            assert!((c.sigma - s).abs() < 1e-8 * s, "{} vs {s}", c.sigma);
            assert!(c.residual < 1e-9);
            total += 1;
        }
    }
    assert!(
        total > 10,
        "the random sample should contain limit cycles ({total})"
    );
}

#[test]
fn stability_matches_closed_loop_roots_and_growth_rate() {
    // Saturation scales the loop gain by k = saturation_gain(sigma): the perturbed limit cycle is the
    // closed loop C D_E + k wn^2 (a0 + a1 s) A, whose root near j w0 must move into the left half-plane
    // for a slightly larger sigma exactly when the Jacobian says "stable".
    let plant = Vehicle::max_q().plant().unwrap();
    let bx = SearchBox::default();
    let mut rng = Lcg(11);
    let mut checked = 0;
    for _ in 0..40 {
        let (nl, lp) = random_saturated_loop(&mut rng, &plant);
        let (xi, wn, a0, a1) = (nl.xi, nl.wn, lp.p0.coeff(0), lp.k);
        let table = DfTable::new(&nl, bx).unwrap();
        for c in limit_cycles(&table, &lp).unwrap().cycles {
            let d = 1e-4 * c.sigma;
            let k = saturation_gain(c.sigma + d);
            let ds = Poly::new(vec![wn * wn, 2.0 * xi * wn, 1.0]);
            let p =
                &(&plant.den * &ds) + &(&plant.num * &Poly::new(vec![a0, a1])).scale(k * wn * wn);
            let root = p
                .roots()
                .into_iter()
                .min_by(|x, y| {
                    (x - Complex64::new(0.0, c.w))
                        .norm()
                        .total_cmp(&(y - Complex64::new(0.0, c.w)).norm())
                })
                .unwrap();
            let exact = if root.re < 0.0 {
                Stability::Stable
            } else {
                Stability::Unstable
            };
            assert_eq!(c.stability, exact, "{c:?} root {root}");
            let eps = growth_rate(&nl, &lp, &c, d).unwrap();
            assert_eq!(eps < 0.0, exact == Stability::Stable);
            // frequency-independent-in-sigma N: the paper's tangent rule agrees too
            checked += 1;
        }
    }
    assert!(checked > 10);
}

#[test]
fn brute_force_finds_nothing_more() {
    // The fast search must not miss a root that Newton from every node of a 3x denser grid finds.
    let plant = Vehicle::max_q().plant().unwrap();
    let bx = SearchBox::default();
    let mut rng = Lcg(3);
    let mut roots = 0;
    for _ in 0..6 {
        let (nl, lp) = random_saturated_loop(&mut rng, &plant);
        let (xi, wn, a0, a1) = (nl.xi, nl.wn, lp.p0.coeff(0), lp.k);
        let table = DfTable::new(&nl, bx).unwrap();
        let fast = limit_cycles(&table, &lp).unwrap();
        for (s, w, _) in brute_force_limit_cycles(&nl, &bx, &lp, 3).unwrap() {
            assert!(
                fast.cycles
                    .iter()
                    .any(|c| (c.sigma - s).abs() < 1e-7 * s && (c.w - w).abs() < 1e-7 * w),
                "missed sigma {s} w {w} for xi {xi} wn {wn} a0 {a0} a1 {a1}"
            );
            roots += 1;
        }
    }
    assert!(roots > 0);
}

fn check_curves(
    cv: &dfstab::balance::BoundaryCurves,
    opts: &dfstab::balance::ContinuationOptions,
) -> usize {
    use dfstab::balance::BranchEnd;
    let mut linear_ends = 0;
    for b in &cv.branches {
        for p in &b.points {
            assert!(p.residual < 1e-9, "residual {} at {p:?}", p.residual);
        }
        for w in b.points.windows(2) {
            let d = ((w[0].sigma.ln() - w[1].sigma.ln()).powi(2)
                + (w[0].w.ln() - w[1].w.ln()).powi(2)
                + ((w[0].a1 - w[1].a1) / 10.0).powi(2))
            .sqrt();
            // the last step onto sigma -> 0 is a jump in ln sigma by design
            if w[1].sigma > 1e-6 && w[0].sigma > 1e-6 {
                assert!(
                    d <= 2.0 * opts.h_max + 1e-12,
                    "jump {d} between {:?} and {:?}",
                    w[0],
                    w[1]
                );
            }
        }
        for e in [b.start, b.end] {
            if let BranchEnd::Linear { a1 } = e {
                assert!(
                    cv.linear_a1.iter().any(|l| (l - a1).abs() <= 1e-4 * l),
                    "linear end {a1} vs {:?}",
                    cv.linear_a1
                );
                linear_ends += 1;
            }
        }
    }
    linear_ends
}

#[test]
fn saturated_engine_boundaries_reach_the_linear_crossings() {
    use dfstab::balance::{boundaries, ContinuationOptions};
    let plant = Vehicle::max_q().plant().unwrap();
    let opts = ContinuationOptions::default();
    let mk = |wn: f64| {
        Ok(SaturatedEngine {
            xi: 0.4,
            wn,
            beta_limit_rad: 1.0,
        })
    };
    let run = || {
        boundaries(
            mk,
            &plant,
            0.4,
            &[10.0, 20.0, 40.0],
            &[2.0, 4.0],
            SearchBox::default(),
            &opts,
            &|| {},
        )
        .unwrap()
    };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(run);
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(run);
    assert_eq!(one, two, "results independent of the thread count");
    let mut ends = 0;
    for cv in &one {
        eprintln!("a0 {} wn {} linear {:?}", cv.a0, cv.wn, cv.linear_a1);
        for b in &cv.branches {
            eprintln!("  {} pts {:?} -> {:?}", b.points.len(), b.start, b.end);
        }
        ends += check_curves(cv, &opts);
        // every linear crossing is the end of a traced branch
        for l in &cv.linear_a1 {
            assert!(cv.branches.iter().any(|b| [b.start, b.end].iter().any(|e| matches!(e, dfstab::balance::BranchEnd::Linear{a1} if (a1 - l).abs() <= 1e-4 * l))), "crossing {l} not reached");
        }
    }
    assert!(ends > 0);
}

#[test]
fn verdicts_with_the_saturated_engine() {
    use dfstab::balance::{case, Verdict};
    // a0 = 10, wn = 2: linearly stable for 4.76 < a1 < 18.37; saturation adds an unstable limit cycle
    // above which motions diverge (a conditionally stable loop).
    let plant = Vehicle::max_q().plant().unwrap();
    let nl = SaturatedEngine {
        xi: 0.4,
        wn: 2.0,
        beta_limit_rad: 1.0,
    };
    let table = DfTable::new(&nl, SearchBox::default()).unwrap();
    let c = case(&table, &plant, 0.4, 2.0, 10.0, 10.0).unwrap();
    assert!(c.linearly_stable);
    match c.verdict {
        Verdict::StableBelow { sigma } => assert!(sigma > 1.0),
        v => panic!("{v:?}"),
    }
    let c = case(&table, &plant, 0.4, 2.0, 10.0, 3.0).unwrap();
    assert!(!c.linearly_stable);
    assert!(matches!(
        c.verdict,
        Verdict::Divergent | Verdict::StableLimitCycle { .. }
    ));
}

#[test]
fn relay_paper_rule_equals_jacobian() {
    // For a frequency-independent N the paper's tangent rule is exactly the Jacobian sign.
    use dfstab::balance::Relay;
    let mut rng = Lcg(5);
    for _ in 0..20 {
        let (p1, p2) = (0.2 + 3.0 * rng.next(), 0.2 + 3.0 * rng.next());
        let amp = 0.01 * 1000f64.powf(rng.next());
        let k = amp * std::f64::consts::PI * p1 * p2 * (p1 + p2) / 4.0;
        let den =
            &(&Poly::new(vec![0.0, 1.0]) * &Poly::new(vec![p1, 1.0])) * &Poly::new(vec![p2, 1.0]);
        let plant = Tf::new(Poly::constant(k), den).unwrap();
        let table = DfTable::new(
            &Relay,
            SearchBox {
                sigma_min: 1e-3,
                sigma_max: 50.0,
                ..SearchBox::default()
            },
        )
        .unwrap();
        let lc = limit_cycles(&table, &LinearPart::paper(&plant, 1.0, 0.0))
            .unwrap()
            .cycles;
        assert_eq!(lc.len(), 1);
        let w0 = (p1 * p2).sqrt();
        assert!((lc[0].w - w0).abs() < 1e-9 * w0 && (lc[0].sigma - amp).abs() < 1e-9 * amp);
        assert_eq!(lc[0].stability, Stability::Stable);
        assert_eq!(lc[0].paper_rule, lc[0].stability);
    }
}

#[test]
fn the_default_engine_df_has_both_branches_inside_the_jump_band() {
    use dfstab::describing::EngineDf;
    use dfstab::nonlinearity::Nonlinearity;
    // xi = 0.4, Omega = 1.2 (wn = 3, w = 3.6): the jump band is 0.9913 < sigma < 1.0560
    // (grazing). Inside it the linear response (the default, first) and the touching orbit both
    // attract; below it only the linear one exists; above grazing only the touching one.
    let nl = EngineDf::new(0.4, 3.0, 90.0).unwrap();
    let labels = |sigma: f64| -> Vec<String> {
        nl.branches(sigma, 3.6)
            .unwrap()
            .into_iter()
            .map(|d| {
                assert!(d.attracting);
                d.branch.to_string()
            })
            .collect()
    };
    assert_eq!(labels(1.02), ["linear", "touch"]);
    assert_eq!(labels(0.95), ["linear"]);
    assert_eq!(labels(1.1), ["touch"]);
    // The touching branch agrees with the every-branch describing function there.
    let every = nl.with_every_branch().branches(1.02, 3.6).unwrap();
    let touch = &nl.branches(1.02, 3.6).unwrap()[1];
    assert!(every
        .iter()
        .any(|d| d.branch == touch.branch && (d.n - touch.n).norm() < 1e-12 * touch.n.norm()));
}
