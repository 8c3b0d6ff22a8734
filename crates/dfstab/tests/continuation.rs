//! Exact monodromy (variational equations with saltation matrices) against finite differences,
//! continuation of exact orbits in the gain, and bifurcation detection (issue 11).

use dfstab::feedback::Loop;
use dfstab::lti::StateSpace;
use dfstab::nonlinearity::Element;
use dfstab::orbit::OrbitSettings;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::time::orbit::{orbit_from_run, return_map, JacobianMethod, LoopOrbit};
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::time::TimeLoop;
use dfstab::vehicle::Vehicle;

fn tf(num: &[f64], den: &[f64]) -> Tf {
    Tf::new(Poly::new(num.to_vec()), Poly::new(den.to_vec())).unwrap()
}

fn stat(element: StaticNonlinearity) -> Element {
    Element::Static { element }
}

/// The settled orbit of `lp` from a small start.
fn settled(lp: &TimeLoop, t_end: f64) -> LoopOrbit {
    let mut init = vec![0.0; lp.state_len()];
    init[0] = 0.2;
    let run = simulate(lp, &init, t_end, &TimeSimSettings::default()).unwrap();
    orbit_from_run(lp, &run, &OrbitSettings::default()).unwrap()
}

/// Largest entry of `a - b` relative to the largest entry of `b` (at least 1).
fn rel_diff(a: &nalgebra::DMatrix<f64>, b: &nalgebra::DMatrix<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1.0)
}

/// The exact derivative of the return map agrees with central finite differences (step 1e-4,
/// integration at rtol 1e-12) at the section point of the orbit.
fn check_monodromy(name: &str, lp: &TimeLoop, orbit: &LoopOrbit) -> f64 {
    let s = OrbitSettings {
        rtol: 1e-12,
        fd_step: 1e-4,
        ..OrbitSettings::default()
    };
    let ex = return_map(lp, &orbit.state, orbit.period, &s, JacobianMethod::Exact).unwrap();
    let fd = return_map(
        lp,
        &orbit.state,
        orbit.period,
        &s,
        JacobianMethod::CentralDifferences,
    )
    .unwrap();
    let d = rel_diff(&ex.jacobian, &fd.jacobian);
    eprintln!(
        "{name}: events/period {}, rho {:.6}, |DP_exact - DP_fd| / |DP| = {d:.2e}",
        orbit.events, orbit.spectral_radius
    );
    eprintln!("  exact {:.6}", ex.jacobian);
    eprintln!("  fd    {:.6}", fd.jacobian);
    d
}

/// The paper's loop (a0 20, a1 35, xi 0.4, wn 2, beta_l 45): the engine dwells on its stops;
/// the exact monodromy agrees with central differences to 1e-6.
#[test]
fn monodromy_paper_loop_dwelling() {
    let lp = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 45.0)
        .unwrap()
        .time_loop()
        .unwrap();
    let o = settled(&lp, 200.0);
    assert!(check_monodromy("paper loop", &lp, &o) < 1e-6);
}

/// Saturation with `10 / (s (s + 1) (s + 2))`: breakpoint events (no resets).
#[test]
fn monodromy_saturation() {
    let ss = StateSpace::from_tf(&tf(&[10.0], &[0.0, 2.0, 3.0, 1.0])).unwrap();
    let lp = TimeLoop::new(
        ss,
        stat(StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 1.0,
        }),
    )
    .unwrap();
    let o = settled(&lp, 100.0);
    assert!(check_monodromy("saturation", &lp, &o) < 1e-6);
}

/// Relay with `2 / (s + 1)^3` (Tsypkin's loop): switching events.
#[test]
fn monodromy_relay() {
    let ss = StateSpace::from_tf(&tf(&[2.0], &[1.0, 3.0, 3.0, 1.0])).unwrap();
    let lp = TimeLoop::new(ss, stat(StaticNonlinearity::Relay { level: 1.0 })).unwrap();
    let o = settled(&lp, 100.0);
    assert!(check_monodromy("relay", &lp, &o) < 1e-6);
}

use dfstab::time::continuation::{
    continue_orbit, BifurcationKind, BranchEnd, ContinuationSettings,
};
use nalgebra::{DMatrix, DVector};

/// The paper's loop continued in `a1` from 35 up to 80 and down to 10: the branch stays
/// converged, its first point is the README orbit (sigma 1.067400, w 2.158456), and every
/// reported bifurcation is bracketed by a change of the multiplier configuration or of the event
/// count (checked on the points either side).
#[test]
fn paper_loop_branch_in_a1() {
    let l = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 45.0).unwrap();
    let lp = l.time_loop().unwrap();
    let o = settled(&lp, 200.0);
    for (dir, lo, hi) in [(1.0, 10.0, 80.0), (-1.0, 10.0, 80.0)] {
        let s = ContinuationSettings {
            gain_min: lo,
            gain_max: hi,
            ..ContinuationSettings::default()
        };
        let c = continue_orbit(&l, &o, dir, &s).unwrap();
        let b = &c.branches[0];
        let p0 = &b.points[0];
        eprintln!(
            "direction {dir}: {} points, end {:?} ({:?}); first sigma {:.6} w {:.6}",
            b.points.len(),
            b.end,
            b.detail,
            p0.sigma.unwrap(),
            p0.orbit.w
        );
        assert!((p0.sigma.unwrap() - 1.067400).abs() < 1e-6);
        assert!((p0.orbit.w - 2.158456).abs() < 1e-6);
        for p in b.points.iter().step_by(if dir > 0.0 { 1 } else { 5 }) {
            eprintln!(
                "  a1 {:9.5} sigma {:.6} w {:.6} rho {:.5} events {} tau_p {:+.3}",
                p.gain,
                p.sigma.unwrap(),
                p.orbit.w,
                p.orbit.spectral_radius,
                p.orbit.events,
                p.tangent_gain
            );
        }
        for bf in &c.bifurcations {
            let (a, z) = (&b.points[bf.after], &b.points[bf.after + 1]);
            eprintln!(
                "  {:?} at a1 = {:.10} (bracket {:.1e}), sigma {:.6}, between a1 {:.5} and {:.5}",
                bf.kind,
                bf.point.gain,
                bf.gain_bracket,
                bf.point.sigma.unwrap(),
                a.gain,
                z.gain
            );
            let outside = |p: &dfstab::time::continuation::BranchPoint| {
                p.orbit.multipliers.iter().filter(|m| m.abs > 1.0).count()
            };
            let changed = match bf.kind {
                BifurcationKind::Grazing => a.orbit.events != z.orbit.events,
                BifurcationKind::Fold => a.tangent_gain.signum() != z.tangent_gain.signum(),
                _ => outside(a) != outside(z),
            };
            assert!(changed, "{:?} not bracketed", bf.kind);
            if bf.kind != BifurcationKind::Fold {
                assert!(bf.gain_bracket < 1e-8 * bf.point.gain.abs().max(1.0));
            }
        }
    }
}

/// Tsypkin's exact relay oscillation of `L = K / (s + 1)^3` (level 1) at gain `K`: the half
/// period from the switching condition `C x0 = 0`, `x0 = -(I + Phi)^-1 (Phi - I) A^-1 B`,
/// `Phi = exp(A T/2)` (as in tests/loop_time.rs), returned as the period.
fn tsypkin_period(k: f64) -> f64 {
    let ss = StateSpace::from_tf(&tf(&[k], &[1.0, 3.0, 3.0, 1.0])).unwrap();
    let (a, b, c) = (ss.a.clone(), ss.b.clone(), ss.c.clone());
    let n = a.nrows();
    let ainv_b = a.clone().try_inverse().unwrap() * &b;
    let x0_of = |half: f64| -> DVector<f64> {
        let phi = (&a * half).exp();
        let lhs = DMatrix::identity(n, n) + &phi;
        -(lhs.try_inverse().unwrap() * (&phi - DMatrix::identity(n, n)) * &ainv_b)
    };
    let g = |half: f64| c.dot(&x0_of(half));
    let grid: Vec<f64> = (1..600).map(|i| 0.01 * i as f64).collect();
    for w in grid.windows(2) {
        if g(w[0]).signum() != g(w[1]).signum() {
            let (mut lo, mut hi) = (w[0], w[1]);
            for _ in 0..200 {
                let m = 0.5 * (lo + hi);
                if g(m).signum() == g(lo).signum() {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            let x0 = x0_of(lo);
            if -c.dot(&(&a * &x0 + &b)) > 0.0 {
                return 2.0 * lo;
            }
        }
    }
    panic!("no switching solution");
}

/// The relay loop continued in `K` from 2 to 6 agrees with Tsypkin's exact period at every
/// point to 1e-7, and continuing back from K = 6 to K = 2 retraces the branch: the end state
/// equals the start state to 1e-8 (scaled).
#[test]
fn relay_branch_matches_tsypkin_and_retraces() {
    let plant = tf(&[1.0], &[1.0, 3.0, 3.0, 1.0]);
    let l = Loop::siso(
        &plant,
        stat(StaticNonlinearity::Relay { level: 1.0 }),
        "k",
        2.0,
    )
    .unwrap();
    let lp = l.time_loop().unwrap();
    let o = settled(&lp, 100.0);
    let s = ContinuationSettings {
        gain_min: 1.0,
        gain_max: 6.0,
        ..ContinuationSettings::default()
    };
    let c = continue_orbit(&l, &o, 1.0, &s).unwrap();
    let b = &c.branches[0];
    assert_eq!(b.end, BranchEnd::GainBound);
    let mut worst: f64 = 0.0;
    for p in &b.points {
        let d = p.orbit.period / tsypkin_period(p.gain) - 1.0;
        worst = worst.max(d.abs());
    }
    eprintln!(
        "relay: {} points to K = {}, worst relative period error vs Tsypkin {worst:.2e}",
        b.points.len(),
        b.points.last().unwrap().gain
    );
    assert!(worst < 1e-7);
    let last = b.points.last().unwrap();
    assert!((last.gain - 6.0).abs() < 1e-12);
    let back = continue_orbit(
        &l.with_gain(last.gain),
        &last.orbit,
        -1.0,
        &ContinuationSettings {
            gain_min: 2.0,
            gain_max: 6.0,
            ..ContinuationSettings::default()
        },
    )
    .unwrap();
    let bb = &back.branches[0];
    let end = bb.points.last().unwrap();
    assert!((end.gain - 2.0).abs() < 1e-12);
    let scale = o.state.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let d = end
        .orbit
        .state
        .iter()
        .zip(&b.points[0].orbit.state)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / scale;
    eprintln!(
        "relay retrace: {} points back, end-state difference {d:.2e} (scaled)",
        bb.points.len()
    );
    assert!(d < 1e-8);
}
