//! The paper's engine in biased harmonic balance at `beta_l = 90`, near the symmetry breaking of
//! the exact orbits (a1 = 28.190636, README): the dual-input describing function from the engine's
//! exact steady state (`dfstab::time::chain::biased`) against the engine's own describing function
//! at zero bias, and the mean equation along the fundamental balance against the exact one-sided
//! orbits there.

use dfstab::feedback::Loop;
use dfstab::nonlinearity::Nonlinearity;
use dfstab::time::chain::biased::{biased_chain_df, mean_balance, MeanBalancePoint};
use dfstab::time::chain::df::ChainDfSettings;
use dfstab::vehicle::Vehicle;

fn paper(a1: f64) -> Loop {
    Loop::lester(&Vehicle::max_q(), 20.0, a1, 0.4, 2.0, 90.0).unwrap()
}

fn settings() -> ChainDfSettings {
    ChainDfSettings {
        tol: 1e-11,
        max_periods: 4000,
        ..ChainDfSettings::default()
    }
}

#[test]
fn the_dual_input_df_at_zero_bias_is_the_engines() {
    let l = paper(35.0);
    let bl = 90f64.to_radians();
    let df = l.describing(false).unwrap();
    for (sigma, w) in [(0.9, 2.0), (0.5, 1.2), (1.5, 0.8)] {
        let p = biased_chain_df(&l.element, 0.0, sigma * bl, w, &settings()).unwrap();
        let n = df.branches(sigma, w).unwrap()[0].n;
        eprintln!(
            "sigma {sigma} w {w}: N_A {} vs {n}, F0 {:.2e}, {} periods",
            p.n(),
            p.mean,
            p.periods
        );
        assert!((p.n() - n).norm() < 1e-7 * n.norm(), "{} vs {n}", p.n());
        assert!(p.mean.abs() < 1e-9, "{}", p.mean);
        // The engine is odd: the mirrored bias mirrors the mean and keeps N_A.
        let q = biased_chain_df(&l.element, 0.1 * bl, sigma * bl, w, &settings()).unwrap();
        let r = biased_chain_df(&l.element, -0.1 * bl, sigma * bl, w, &settings()).unwrap();
        assert!((q.mean + r.mean).abs() < 1e-8, "{} {}", q.mean, r.mean);
        assert!((q.n() - r.n()).norm() < 1e-8, "{} {}", q.n(), r.n());
    }
}

/// The fundamental balance's stable symmetric cycle of the paper's loop at `a1` (the small one).
fn symmetric_cycle(l: &Loop) -> (f64, f64) {
    let case = l.case(l.search_box(), false).unwrap();
    let c = case
        .limit_cycles
        .cycles
        .iter()
        .find(|c| c.sigma < 2.0)
        .expect("the small symmetric cycle");
    (c.sigma * 90f64.to_radians(), c.w)
}

/// The fundamental balance from the symmetric cycle `(a, w)` at `B = 0` out to the bias `to`, in
/// steps of `0.001 beta_l`, each solved from the last one solved (the engine's describing
/// function has kinks where the stops are first touched, and Newton does not converge at a few
/// biases on them: those are skipped and counted).
fn walk(l: &Loop, to: f64, a: f64, w: f64) -> (Vec<MeanBalancePoint>, usize) {
    let bl = 90f64.to_radians();
    let n = ((to.abs() / (0.001 * bl)).ceil() as usize).max(1);
    let (mut out, mut skipped) = (Vec::new(), 0);
    let (mut a, mut w) = (a, w);
    for k in 0..=n {
        let b = to * k as f64 / n as f64;
        match mean_balance(l, &[b], a, w, &settings()) {
            Ok(p) => {
                a = p[0].amplitude;
                w = p[0].w;
                out.push(p[0].clone());
            }
            Err(dfstab::Error::NoConvergence { .. }) => skipped += 1,
            Err(e) => panic!("B {b}: {e}"),
        }
    }
    (out, skipped)
}

/// Biased harmonic balance finds no biased solution near the symmetry breaking: along the
/// fundamental balance `1 + N_A(B, A, w) L(jw) = 0` (solved for `(A, w)` at every bias from the
/// symmetric cycle at `B = 0`) the mean equation's residual `M(B)` keeps the sign of `B` over
/// `0 < |B| <= 0.5 beta_l`, at the gain where the exact one-sided branch is born, inside it and
/// at its end, so `M` has no root but `B = 0`. The reason: `L(0)` is finite and the engine's
/// incremental mean gain `dF_0/dB` is not negative enough to cancel `den(0) B` (the least
/// `M / B` over the range is 0.084 at the birth, 0.12 inside, 0.16 at the end); the exact
/// orbits break symmetry by a Floquet multiplier through +1 of the symmetric orbit, which the
/// fundamental-plus-mean approximation does not see. Each exact one-sided orbit is compared with
/// the fundamental balance at its own bias (amplitude and frequency errors, and the mean
/// residual the balance leaves there), reported in the output.
#[test]
fn no_biased_solution_near_the_symmetry_breaking_unlike_the_exact_orbits() {
    use dfstab::time::attractor::one_sided_branch;
    use dfstab::time::orbit::{orbit_near_cycle, OrbitSettings};
    let bl = 90f64.to_radians();
    // The exact one-sided branch, from the symmetric orbit at a1 = 35 (README).
    let l35 = paper(35.0);
    let (a, w) = symmetric_cycle(&l35);
    let sym = orbit_near_cycle(&l35, a, w, &OrbitSettings::default()).unwrap();
    assert!(sym.bias.abs() <= 1e-7 * sym.amplitude);
    let c = one_sided_branch(&l35, &sym, 20.0).unwrap();
    let born = c.bifurcations[0].point.gain;
    assert!((born - 28.1906364).abs() < 1e-6, "{born}");
    let br = &c.branches[0];
    let one: Vec<_> = br.points.iter().filter(|p| !p.symmetric).collect();
    assert!(one.len() >= 3, "{} one-sided points", one.len());
    let end = one.iter().map(|p| p.gain).fold(f64::MIN, f64::max);
    eprintln!(
        "exact one-sided branch: born at a1 = {born:.7}, {} points up to {end:.4}",
        one.len()
    );
    for p in [
        one[one.len() / 4],
        one[one.len() / 2],
        one[3 * one.len() / 4],
        one[one.len() - 1],
    ] {
        let o = &p.orbit;
        let l = paper(p.gain);
        let (a, w) = symmetric_cycle(&l);
        let (pts, skipped) = walk(&l, o.bias, a, w);
        let q = pts.last().unwrap();
        assert!(
            (q.bias - o.bias).abs() <= 0.005 * bl,
            "{} vs {}",
            q.bias,
            o.bias
        );
        eprintln!(
            "a1 {:.5}: exact B/bl {:+.5} sigma {:.5} w {:.5}; balance at B/bl {:+.5} ({skipped} skipped): sigma {:.5} ({:+.2} %) w {:.5} ({:+.2} %), M {:+.3e}",
            p.gain,
            o.bias / bl,
            o.amplitude / bl,
            o.w,
            q.bias / bl,
            q.amplitude / bl,
            100.0 * (q.amplitude / o.amplitude - 1.0),
            q.w,
            100.0 * (q.w / o.w - 1.0),
            q.mean_residual
        );
        assert!(q.residual < 1e-9);
        // The mean equation is not met at the exact orbit's bias: no biased cycle there.
        assert!(
            q.mean_residual * o.bias.signum() > 1e-3,
            "{}",
            q.mean_residual
        );
    }
    // No root of M at B != 0 over half the stop angle, at the birth, inside and at the end.
    for a1 in [born, 0.5 * (born + end), end] {
        let l = paper(a1);
        let (a, w) = symmetric_cycle(&l);
        let (pts, skipped) = walk(&l, 0.5 * bl, a, w);
        let worst = pts[1..]
            .iter()
            .map(|p| p.mean_residual / p.bias)
            .fold(f64::INFINITY, f64::min);
        eprintln!(
            "a1 {a1:.5}: min M/B over 0 < B <= 0.5 beta_l = {worst:.4} ({} biases solved, {skipped} skipped)",
            pts.len()
        );
        assert!(worst > 0.05, "a1 {a1}: {worst}");
        // Skipped biases are isolated: the walk covers the range.
        assert!(skipped * 20 <= pts.len(), "{skipped} of {}", pts.len());
    }
}
