//! Exact monodromy (variational equations with saltation matrices) against finite differences,
//! continuation of exact orbits in the gain, and bifurcation detection (issue 11).

#[path = "common/central.rs"]
mod central;
use central::central_differences;
use dfstab::feedback::Loop;
use dfstab::lti::StateSpace;
use dfstab::nonlinearity::Element;
use dfstab::ode::Tolerances;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::time::orbit::OrbitSettings;
use dfstab::time::orbit::{find_orbit, orbit_from_run, return_map, JacobianMethod, LoopOrbit};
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
        tolerances: Tolerances::relative(1e-12),
        fd_step: 1e-4,
        ..OrbitSettings::default()
    };
    let ex = return_map(lp, &orbit.state, orbit.period, &s, JacobianMethod::Exact).unwrap();
    let fd = central_differences(lp, orbit, &s, 1e-4);
    let d = rel_diff(&ex.jacobian, &fd);
    eprintln!(
        "{name}: events/period {}, rho {:.6}, |DP_exact - DP_fd| / |DP| = {d:.2e}",
        orbit.events, orbit.spectral_radius
    );
    eprintln!("  exact {:.6}", ex.jacobian);
    eprintln!("  fd    {fd:.6}");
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
            assert!(bf.gain_bracket < 1e-8 * bf.point.gain.abs().max(1.0));
        }
    }
}

/// Regression (the period along a branch): the continuation's return map looked for the section
/// crossing after half the period of the *start* orbit. From `a1 = 35` upward (`beta_l = 45`,
/// period 2.91 s) the period halves by `a1 = 403`, where the crossing met that bound: the branch
/// ended there with `CorrectorFailed` after 118 points. Now the bound follows the last point's
/// period and the branch runs to 200 points, past half the start period. The last point is
/// checked against an independent Newton solve at its fixed gain from a perturbed start
/// (`find_orbit`, state and period off by 1e-3): `sigma` and `w` to 1e-8.
#[test]
fn paper_loop_branch_through_half_the_start_period() {
    let l = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 45.0).unwrap();
    let lp = l.time_loop().unwrap();
    let o = settled(&lp, 200.0);
    let s = ContinuationSettings {
        max_points: 200,
        detect: false,
        ..ContinuationSettings::default()
    };
    let c = continue_orbit(&l, &o, 1.0, &s).unwrap();
    let b = &c.branches[0];
    assert_eq!(b.points.len(), 200, "{:?}: {:?}", b.end, b.detail);
    let last = b.points.last().unwrap();
    assert!(last.orbit.period < 0.5 * o.period, "{}", last.orbit.period);
    let lq = Loop::lester(&Vehicle::max_q(), 20.0, last.gain, 0.4, 2.0, 45.0).unwrap();
    let tq = lq.time_loop().unwrap();
    let guess: Vec<f64> = last.orbit.state.iter().map(|x| x * (1.0 + 1e-3)).collect();
    let q = find_orbit(
        &tq,
        &guess,
        last.orbit.period * (1.0 + 1e-3),
        &OrbitSettings::default(),
    )
    .unwrap();
    let ds = (q.amplitude / 45f64.to_radians() / last.sigma.unwrap() - 1.0).abs();
    let dw = (q.w / last.orbit.w - 1.0).abs();
    eprintln!(
        "last point a1 {:.4}: period {:.6} (start {:.6}); independent Newton: sigma {ds:.1e}, w {dw:.1e}",
        last.gain, last.orbit.period, o.period
    );
    assert!(ds < 1e-8 && dw < 1e-8, "{ds:e} {dw:e}");
}

/// Tsypkin's exact oscillation of the relay with hysteresis (level 1, half-width `h`) in the loop
/// `L = K / (s + 1)^3` at gain `K`. Over the half period after the switch to `u = +1` (when
/// `e = -C x` rises through `+h`) the state goes from `x0` to `-x0`, so
/// `x0 = -(I + Phi)^-1 (Phi - I) A^-1 B`, `Phi = exp(A T/2)`, and the switching condition is
/// `-C x0 = h` with `e' = -C (A x0 + B) > 0`. Returns the period `T`. With `h = 0` the period
/// does not depend on `K` at all (the relay is scale-free), which is why the test uses `h > 0`.
fn tsypkin_period(k: f64, h: f64) -> f64 {
    let ss = StateSpace::from_tf(&tf(&[k], &[1.0, 3.0, 3.0, 1.0])).unwrap();
    let (a, b, c) = (ss.a.clone(), ss.b.clone(), ss.c.clone());
    let n = a.nrows();
    let ainv_b = a.clone().try_inverse().unwrap() * &b;
    let x0_of = |half: f64| -> DVector<f64> {
        let phi = (&a * half).exp();
        let lhs = DMatrix::identity(n, n) + &phi;
        -(lhs.try_inverse().unwrap() * (&phi - DMatrix::identity(n, n)) * &ainv_b)
    };
    let g = |half: f64| -c.dot(&x0_of(half)) - h;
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

/// The loop of a relay with hysteresis (level 1, half-width 0.1) and `K / (s + 1)^3`, continued
/// in `K` from 2 to 6: every point agrees with Tsypkin's exact period to 1e-7, and continuing back
/// from K = 6 to K = 2 retraces the branch: the end state equals the start state to 1e-8 (scaled).
///
/// Regression: the test once used the ideal relay, whose orbit in the state does not depend on
/// `K` at all (the switching condition `C x = 0` is scale-free and `K` only scales the output
/// map). Every point was then the same orbit, Tsypkin's period was the same number at every `K`,
/// and the retrace difference was exactly 0.0 (the predictor moved the gain only). With
/// hysteresis the period and the state change along the branch; the test checks that they do.
#[test]
fn relay_branch_matches_tsypkin_and_retraces() {
    let h = 0.1;
    let plant = tf(&[1.0], &[1.0, 3.0, 3.0, 1.0]);
    let l = Loop::siso(
        &plant,
        stat(StaticNonlinearity::RelayHysteresis {
            level: 1.0,
            half_width: h,
        }),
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
        let d = p.orbit.period / tsypkin_period(p.gain, h) - 1.0;
        worst = worst.max(d.abs());
    }
    let first = &b.points[0];
    let last = b.points.last().unwrap();
    let period_change = last.orbit.period / first.orbit.period - 1.0;
    eprintln!(
        "relay with hysteresis: {} points to K = {}, period {:.9} -> {:.9} ({period_change:+.3e}), \
         worst relative period error vs Tsypkin {worst:.2e}",
        b.points.len(),
        last.gain,
        first.orbit.period,
        last.orbit.period
    );
    assert!(worst < 1e-7);
    assert!(period_change.abs() > 1e-3, "the period must depend on K");
    assert!((last.gain - 6.0).abs() < 1e-12);
    let scale = o.state.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let dist = |x: &[f64], y: &[f64]| {
        x.iter()
            .zip(y)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
            / scale
    };
    let moved = dist(&last.orbit.state, &first.orbit.state);
    assert!(
        moved > 1e-3,
        "the state must change along the branch ({moved:.2e})"
    );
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
    let d = dist(&end.orbit.state, &first.orbit.state);
    eprintln!(
        "relay retrace: {} points back, the state moved {moved:.3e} along the branch, \
         end-state difference {d:.2e} (scaled)",
        bb.points.len()
    );
    assert!(d < 1e-8);
}

use dfstab::actuator::{all_steady_states, EngineParams};
use dfstab::time::continuation::continue_forced_engine;
use dfstab::time::orbit::OrbitStability;

/// The two folds of the jump band of the forced engine in closed form (Appendix A).
///
/// Upper fold: the linear response `x = sigma A sin(2 pi tau - phi_2)` (eq. (A9)) grazes the
/// stops at `sigma = 1/A` (eq. (A10)); the unstable touching orbit is born there.
///
/// Lower fold: a symmetric orbit touching once per half period leaves the upper stop at rest at
/// phase `u` and reaches the lower one at `u + pi`. With the free flight of eq. (A14), in
/// `x = sigma delta`, `v = u - phi_2`, `E = exp(-a pi)`, `C = cos(w_d pi)`, `S = sin(w_d pi)`,
/// `a = xi / Omega`, `w_d = sqrt(1 - xi^2) / Omega`:
/// `x(u + pi) + 1 = alpha - sigma A (alpha sin v + Q cos v)`, `alpha = 1 + E (C + a S / w_d)`,
/// `Q = E S / w_d`: affine in `sigma`, so the orbits are `sigma(v) = alpha / (A (alpha sin v +
/// Q cos v))` and the saddle-node (two roots in `v` merging) is the least `sigma`:
/// `sigma = alpha / (A sqrt(alpha^2 + Q^2))`.
fn jump_band_folds(xi: f64, om: f64) -> (f64, f64) {
    use std::f64::consts::PI;
    let amp = EngineParams::new(xi, om, 1.0).unwrap().linear_amplitude();
    let a = xi / om;
    let wd = (1.0 - xi * xi).sqrt() / om;
    let e = (-a * PI).exp();
    let (c, s) = ((wd * PI).cos(), (wd * PI).sin());
    let alpha = 1.0 + e * (c + a * s / wd);
    let q = e * s / wd;
    (alpha / (amp * alpha.hypot(q)), 1.0 / amp)
}

/// Prints a forced-engine branch and checks that every bifurcation is bracketed by a change of
/// the multiplier configuration (or of the tangent's gain component for a fold, of the event
/// count for a grazing) at the points either side; checks every point against the closed-form
/// steady states of `actuator` at its sigma (state to `tol`, stability). Returns the worst state
/// difference.
fn check_forced_branch(
    name: &str,
    xi: f64,
    om: f64,
    c: &dfstab::time::continuation::Continuation<dfstab::time::continuation::ForcedPoint>,
) -> f64 {
    let b = &c.branches[0];
    eprintln!(
        "{name}: {} points, end {:?} ({:?})",
        b.points.len(),
        b.end,
        b.detail
    );
    for p in &b.points {
        eprintln!(
            "  sigma {:.10} x0 {:+.10} x0' {:+.10} events {} rho {:.6} sym {} tau_p {:+.3}",
            p.sigma,
            p.state[0],
            p.state[1],
            p.events,
            p.spectral_radius,
            p.symmetric,
            p.tangent_gain
        );
    }
    for bf in &c.bifurcations {
        let (a, z) = (&b.points[bf.after], &b.points[bf.after + 1]);
        eprintln!(
            "  {:?} at sigma {:.12} (bracket {:.1e}), between {:.8} and {:.8}",
            bf.kind, bf.point.sigma, bf.gain_bracket, a.sigma, z.sigma
        );
        let outside = |p: &dfstab::time::continuation::ForcedPoint| {
            p.multipliers.iter().filter(|m| m.abs > 1.0).count()
        };
        let changed = match bf.kind {
            BifurcationKind::Grazing => a.events != z.events,
            BifurcationKind::Fold => a.tangent_gain.signum() != z.tangent_gain.signum(),
            _ => outside(a) != outside(z),
        };
        assert!(changed, "{:?} not bracketed", bf.kind);
        assert!(bf.gain_bracket < 1e-8);
    }
    let mut worst: f64 = 0.0;
    for p in &b.points {
        let all = all_steady_states(&EngineParams::new(xi, om, p.sigma).unwrap()).unwrap();
        let best = all
            .iter()
            .map(|st| {
                let (d, dd) = st.delta_and_rate(p.phase);
                let dist = (p.sigma * d - p.state[0])
                    .abs()
                    .max((p.sigma * dd - p.state[1]).abs() / std::f64::consts::TAU);
                (dist, st)
            })
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let Some((dist, st)) = best else {
            panic!("no closed-form steady state at sigma {}", p.sigma);
        };
        let stable = p.stability == OrbitStability::Stable;
        assert_eq!(stable, st.attracting(), "stability at sigma {}", p.sigma);
        worst = worst.max(dist);
    }
    eprintln!("{name}: worst state difference vs the closed form {worst:.2e}");
    worst
}

/// The forced engine alone (xi = 0.4, Omega = 1.2), continued in sigma (the period is the
/// forcing's): both edges of the jump band at the closed form's sigma to 1e-8.
///
/// - From the attracting touching orbit at sigma = 0.999 downwards: the branch turns at the
///   lower fold (a multiplier through +1, located to 1e-8 of the closed form) and comes back as
///   the unstable touching orbit up to the bound sigma = 1.
/// - From the linear response at sigma = 0.95 upwards: it ends where the linear response grazes
///   the stops, `sigma = 1/A`, within 1e-8 (there the unstable touching orbit is born with an
///   infinite multiplier; the corrector cannot cross the square-root singularity of the map,
///   and the branch ends there: a non-smooth fold, the upper edge of the band).
///
/// Every point agrees with the closed-form steady states of `actuator` (Appendix A) to 1e-8 in
/// the state, and in stability.
#[test]
fn forced_engine_folds_of_the_jump_band() {
    let (xi, om) = (0.4, 1.2);
    let (lo, hi) = jump_band_folds(xi, om);
    eprintln!("closed form: folds at sigma {lo:.12} and {hi:.12}");
    let settings = |gain_min: f64, gain_max: f64| ContinuationSettings {
        orbit: OrbitSettings {
            tol: 1e-11,
            tolerances: Tolerances::relative(1e-12),
            max_iter: 12,
            ..OrbitSettings::default()
        },
        gain_min,
        gain_max,
        ds_min: 1e-10,
        max_points: 500,
        ..ContinuationSettings::default()
    };
    // The touching branch through the lower fold.
    let s0 = 0.999;
    let touch = all_steady_states(&EngineParams::new(xi, om, s0).unwrap())
        .unwrap()
        .into_iter()
        .find(|st| st.attracting() && st.contacts_per_period > 0)
        .expect("an attracting touching orbit at sigma 0.999");
    let (d, dd) = touch.delta_and_rate(0.0);
    let c =
        continue_forced_engine(xi, om, s0, [s0 * d, s0 * dd], -1.0, &settings(0.9, 1.0)).unwrap();
    let worst_touch = check_forced_branch("touching", xi, om, &c);
    let b = &c.branches[0];
    assert_eq!(b.end, BranchEnd::GainBound);
    let folds: Vec<f64> = c
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::Fold)
        .map(|b| b.point.sigma)
        .collect();
    assert_eq!(folds.len(), 1, "folds {folds:?}");
    let err_lo = (folds[0] - lo).abs();
    // The branch comes back unstable.
    assert_eq!(b.points.last().unwrap().stability, OrbitStability::Unstable);
    // The linear branch up to grazing.
    let p = EngineParams::new(xi, om, 1.0).unwrap();
    let (amp, phi) = (p.linear_amplitude(), p.linear_phase());
    let s1 = 0.95;
    let start = [
        -s1 * amp * phi.sin(),
        std::f64::consts::TAU * s1 * amp * phi.cos(),
    ];
    let c = continue_forced_engine(xi, om, s1, start, 1.0, &settings(0.9, 1.2)).unwrap();
    let worst_linear = check_forced_branch("linear", xi, om, &c);
    let b = &c.branches[0];
    assert_eq!(b.end, BranchEnd::CorrectorFailed);
    assert!(b.points.iter().all(|p| p.events == 0));
    let err_hi = (b.points.last().unwrap().sigma - hi).abs();
    eprintln!("fold errors vs closed form: lower {err_lo:.2e}, upper (grazing end) {err_hi:.2e}");
    assert!(err_lo < 1e-8 && err_hi < 1e-8);
    assert!(worst_touch < 1e-8 && worst_linear < 1e-8);
}

/// `--from df`: the exact orbit nearest each harmonic-balance cycle of the worked example
/// (a0 20, a1 35, wn 2, xi 0.4, beta_l 45). The stable prediction leads to the same orbit as
/// the settled simulation: the README's `orbit` values (sigma 1.067400, w 2.158456) to 1e-6,
/// and the continuation from it starts there too.
#[test]
fn df_start_reaches_the_worked_example_orbit() {
    use dfstab::time::orbit::orbit_near_cycle;
    let l = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 45.0).unwrap();
    let case = l.case(l.search_box(), false).unwrap();
    let bl = 45f64.to_radians();
    let mut found = false;
    for c in &case.limit_cycles.cycles {
        let o = orbit_near_cycle(&l, c.sigma, c.w, &OrbitSettings::default());
        match &o {
            Ok(o) => eprintln!(
                "df cycle sigma {:.6} w {:.6} {:?} -> exact orbit sigma {:.6} w {:.6} {:?} rho {:.4}",
                c.sigma,
                c.w,
                c.stability,
                o.amplitude / bl,
                o.w,
                o.stability,
                o.spectral_radius
            ),
            Err(e) => eprintln!("df cycle sigma {:.6} w {:.6}: {e}", c.sigma, c.w),
        }
        if let Ok(o) = o {
            if (o.amplitude / bl - 1.067400).abs() < 1e-6 && (o.w - 2.158456).abs() < 1e-6 {
                found = true;
                let cont = continue_orbit(
                    &l,
                    &o,
                    1.0,
                    &ContinuationSettings {
                        gain_min: 30.0,
                        gain_max: 40.0,
                        ..ContinuationSettings::default()
                    },
                )
                .unwrap();
                let p0 = &cont.branches[0].points[0];
                assert!((p0.sigma.unwrap() - 1.067400).abs() < 1e-6);
                assert_eq!(cont.branches[0].end, BranchEnd::GainBound);
            }
        }
    }
    assert!(
        found,
        "no describing-function start reached the worked-example orbit"
    );
}

/// The forced engine in the units of `continue_forced_engine` (stops at +-1, command
/// `sigma sin(2 pi tau)`) integrated by plain event-driven simulation from `y` at forcing phase
/// `phase` over `periods` forcing periods: the independent oracle of the period-doubled branch.
fn forced_run(xi: f64, om: f64, sigma: f64, phase: f64, y: [f64; 2], periods: f64) -> [f64; 2] {
    use dfstab::hybrid::{Control, HybridDriver, HybridSettings, SinusoidalEngine};
    let sys = SinusoidalEngine {
        wn: std::f64::consts::TAU / om,
        xi,
        beta_limit: 1.0,
        beta0: sigma,
        omega: std::f64::consts::TAU,
    };
    let mut hs = HybridSettings::default();
    hs.ode.h_max = 1.0 / 16.0;
    let mut d = HybridDriver::new(&sys, phase, y, hs).unwrap();
    d.run(phase + periods, |_| Control::Continue).unwrap();
    d.state()
}

/// The flip of the one-sided orbit of the forced engine (xi = 0.4, Omega = 0.8, just above
/// grazing, where the actuator's closed form shows its multiplier passing through -1), the
/// switch onto the period-doubled branch and its continuation.
///
/// - The flip is located at the closed form's sigma (bisection of the Appendix A multiplier of
///   the one-sided orbit, `actuator::all_steady_states`, to 1e-13) to 1e-8, bracketed by the
///   real negative multiplier crossing -1.
/// - Every point of the period-doubled branch is a fixed point of the two-period map and not of
///   the one-period map in a plain simulation (to 1e-8, and by more than 1e-4 away from the
///   flip), and its stability from the multipliers is what a plain simulation from a point
///   1e-6 off shows over 60 forcing periods.
#[test]
fn forced_engine_flip_and_period_doubled_branch() {
    use dfstab::time::continuation::continue_period_doubled;
    let (xi, om) = (0.4, 0.8);
    let one_sided = |sigma: f64| {
        all_steady_states(&EngineParams::new(xi, om, sigma).unwrap())
            .unwrap()
            .into_iter()
            .find(|s| {
                s.branch.kind == dfstab::labels::BranchKind::OneSided
                    && s.branch.side == Some(dfstab::labels::Stop::Upper)
            })
            .expect("a one-sided orbit")
    };
    // The closed-form flip: the one-sided orbit's multiplier through -1.
    let (mut lo, mut hi) = (0.735037, 0.736505);
    assert!(one_sided(lo).floquet_multiplier < -1.0 && one_sided(hi).floquet_multiplier > -1.0);
    while hi - lo > 1e-13 {
        let m = 0.5 * (lo + hi);
        if one_sided(m).floquet_multiplier < -1.0 {
            lo = m;
        } else {
            hi = m;
        }
    }
    let sigma_flip = 0.5 * (lo + hi);
    eprintln!("closed form: flip of the one-sided orbit at sigma {sigma_flip:.12}");
    let settings = ContinuationSettings {
        orbit: OrbitSettings {
            tol: 1e-11,
            tolerances: Tolerances::relative(1e-12),
            max_iter: 12,
            ..OrbitSettings::default()
        },
        gain_min: 0.7346,
        gain_max: 0.7400,
        ds_min: 1e-9,
        max_points: 300,
        ..ContinuationSettings::default()
    };
    let s0 = 0.7365;
    let st = one_sided(s0);
    assert!(st.attracting());
    let (d, dd) = st.delta_and_rate(0.0);
    let c = continue_forced_engine(xi, om, s0, [s0 * d, s0 * dd], -1.0, &settings).unwrap();
    check_forced_branch("one-sided", xi, om, &c);
    let flips: Vec<_> = c
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::Flip)
        .collect();
    assert_eq!(flips.len(), 1);
    let flip = flips[0];
    let err = (flip.point.sigma - sigma_flip).abs();
    eprintln!(
        "flip at sigma {:.12}, error vs closed form {err:.2e}",
        flip.point.sigma
    );
    assert!(err < 1e-8);
    let b = &c.branches[0];
    let (pa, pz) = (&b.points[flip.after], &b.points[flip.after + 1]);
    let neg = |p: &dfstab::time::continuation::ForcedPoint| {
        p.multipliers
            .iter()
            .filter(|m| m.im == 0.0 && m.re < -1.0)
            .count()
    };
    assert_ne!(neg(pa), neg(pz));
    // The period-doubled branch.
    let pd = continue_period_doubled(xi, om, &flip.point, &settings).unwrap();
    let b2 = &pd.branches[0];
    eprintln!(
        "period-doubled: {} points, end {:?} ({:?}), returns {}",
        b2.points.len(),
        b2.end,
        b2.detail,
        b2.returns
    );
    assert_eq!(b2.returns, 2);
    assert!(b2.points.len() >= 5);
    let mut far: f64 = 0.0;
    for p in &b2.points {
        assert_eq!(p.periods, 2);
        let two = forced_run(xi, om, p.sigma, p.phase, p.state, 2.0);
        let one = forced_run(xi, om, p.sigma, p.phase, p.state, 1.0);
        let d2 = (two[0] - p.state[0])
            .abs()
            .max((two[1] - p.state[1]).abs() / std::f64::consts::TAU);
        let d1 = (one[0] - p.state[0])
            .abs()
            .max((one[1] - p.state[1]).abs() / std::f64::consts::TAU);
        far = far.max(d1);
        // Stability by plain simulation: 60 forcing periods from 1e-6 off.
        let off = [p.state[0] - 1e-6 * p.state[0].signum(), p.state[1]];
        let after = forced_run(xi, om, p.sigma, p.phase, off, 60.0);
        let dev = (after[0] - p.state[0])
            .abs()
            .max((after[1] - p.state[1]).abs() / std::f64::consts::TAU);
        eprintln!(
            "  sigma {:.10} |P2 y - y| {d2:.1e} |P y - y| {d1:.2e} rho {:.4} {:?}, \
             deviation 1e-6 -> {dev:.1e} after 60 periods",
            p.sigma, p.spectral_radius, p.stability
        );
        assert!(d2 < 1e-8);
        if (p.spectral_radius - 1.0).abs() > 0.05 {
            let settles = dev < 1e-7;
            assert_eq!(settles, p.stability == OrbitStability::Stable);
        }
    }
    assert!(
        far > 1e-4,
        "the period-doubled branch must leave the period-one orbit"
    );
}

/// Symmetry breaking on the paper's loop at beta_l = 90 (a0 20, wn 2, xi 0.4): the symmetric
/// orbit of the worked example (a1 = 35, two real multipliers outside the unit circle) continued
/// down in a1 has a multiplier through +1 (located to 1e-8 in a1, bracketed by the count of
/// multipliers outside the unit circle); `switch_branch` moves onto the crossing branch, whose
/// orbits are one-sided: their bias is non-zero, and the mirror image of each (the state
/// negated) is a periodic orbit too, with the opposite bias (Newton from the mirror orbit's
/// section point, to 1e-8 of the amplitude), as the symmetry of the loop requires.
#[test]
fn symmetry_breaking_switches_to_one_sided_orbits() {
    use dfstab::time::continuation::switch_branch;
    use dfstab::time::orbit::find_orbit;
    let l = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 90.0).unwrap();
    let lp = l.time_loop().unwrap();
    let o = settled(&lp, 300.0);
    assert!(o.bias.abs() <= 1e-7 * o.amplitude);
    let s = ContinuationSettings {
        gain_min: 20.0,
        gain_max: 35.0,
        ..ContinuationSettings::default()
    };
    let c = continue_orbit(&l, &o, -1.0, &s).unwrap();
    let sb: Vec<_> = c
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::SymmetryBreaking)
        .collect();
    assert!(!sb.is_empty());
    let bf = sb[0];
    let b = &c.branches[0];
    let outside = |p: &dfstab::time::continuation::BranchPoint| {
        p.orbit.multipliers.iter().filter(|m| m.abs > 1.0).count()
    };
    assert_ne!(
        outside(&b.points[bf.after]),
        outside(&b.points[bf.after + 1])
    );
    assert!(bf.gain_bracket < 1e-8 * bf.point.gain);
    eprintln!(
        "symmetry breaking at a1 = {:.10} (bracket {:.1e}), sigma {:.6}",
        bf.point.gain,
        bf.gain_bracket,
        bf.point.sigma.unwrap()
    );
    let sw = switch_branch(&l, bf, &s).unwrap();
    let br = &sw.branches[0];
    eprintln!(
        "one-sided branch: {} points, a1 {:.5}..{:.5}, end {:?}",
        br.points.len(),
        br.points[0].gain,
        br.points.last().unwrap().gain,
        br.end
    );
    assert!(br.points.len() >= 10);
    let mut checked = 0;
    for p in br.points.iter().step_by(10) {
        let po = &p.orbit;
        assert!(!p.symmetric && po.bias.abs() > 1e-6 * po.amplitude);
        let tl = l.with_gain(p.gain).time_loop().unwrap();
        // The negated section point is a minimum of e on the mirror orbit: a short run takes it
        // to the mirror orbit's next maximum, the section.
        let mirror: Vec<f64> = po.state.iter().map(|x| -x).collect();
        let run = simulate(&tl, &mirror, 0.9 * po.period, &TimeSimSettings::default()).unwrap();
        let guess = &run.crossings.first().unwrap().state;
        let m = find_orbit(&tl, guess, po.period, &OrbitSettings::default()).unwrap();
        let d = (m.bias + po.bias)
            .abs()
            .max((m.amplitude - po.amplitude).abs())
            / po.amplitude;
        eprintln!(
            "  a1 {:.5}: sigma {:.6} bias/beta_l {:+.6} w {:.6} rho {:.4}; mirror bias/beta_l {:+.6} (difference {d:.1e})",
            p.gain,
            p.sigma.unwrap(),
            po.bias / 90f64.to_radians(),
            po.w,
            po.spectral_radius,
            m.bias / 90f64.to_radians()
        );
        assert!(d < 1e-8);
        checked += 1;
    }
    assert!(checked >= 2);
}
