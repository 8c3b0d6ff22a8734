//! The exact figure-12 curves (issue 11): exact orbits continued in `a1` from every
//! describing-function branch, against the `orbit` values of the worked example and across
//! thread counts.

use dfstab::balance::{boundaries, ContinuationOptions, SearchBox};
use dfstab::describing::EngineDf;
use dfstab::feedback::Loop;
use dfstab::paper::exact::{exact_curve, exact_curves, ExactSettings};
use dfstab::time::continuation::ContinuationSettings;
use dfstab::time::orbit::orbit_from_run;
use dfstab::time::orbit::OrbitSettings;
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::vehicle::Vehicle;

fn df_curves(a0s: &[f64], wns: &[f64], bl: f64) -> Vec<dfstab::balance::BoundaryCurves> {
    let plant = Vehicle::max_q().plant().unwrap();
    boundaries(
        |wn| EngineDf::new(0.4, wn, bl),
        &plant,
        0.4,
        a0s,
        wns,
        SearchBox::default(),
        &ContinuationOptions::default(),
        &|| {},
    )
    .unwrap()
}

/// At the worked example (a0 20, wn 2, xi 0.4, beta_l 90) the exact branch seeded at a1 = 35
/// starts at the orbit `dfstab orbit` finds from a simulated motion (to 1e-6 in sigma and w),
/// which is the README's 0.8931, 2.0134 (to its 4 digits); every exact point the
/// describing-function branch covers has its error recorded.
#[test]
fn worked_example_matches_the_orbit_command() {
    let bl = 90.0;
    let df = df_curves(&[20.0], &[2.0], bl);
    let v = Vehicle::max_q();
    let c = exact_curve(&v, &df[0], bl, &ExactSettings::default()).unwrap();
    eprintln!(
        "{} describing-function branches -> {} exact branches, {} bifurcations, failed seeds {:?}",
        df[0].branches.len(),
        c.branches.len(),
        c.bifurcations.len(),
        c.failed_seeds
    );
    for (i, b) in c.branches.iter().enumerate() {
        let p0 = &b.branch.points[0];
        let pl = b.branch.points.last().unwrap();
        let worst = b.df_error.iter().fold((0.0f64, 0.0f64), |m, e| {
            (m.0.max(e.sigma.abs()), m.1.max(e.w.abs()))
        });
        eprintln!(
            "  {i}: seed a1 {} (df {:.4}, {:.4}) -> {} points, a1 {:.3}..{:.3}, end {:?}; sigma {:.6} w {:.6} {:?}; worst df error sigma {:.1}% w {:.1}%",
            b.seed.a1,
            b.seed.df_sigma,
            b.seed.df_w,
            b.branch.points.len(),
            p0.gain,
            pl.gain,
            b.branch.end,
            p0.sigma.unwrap(),
            p0.orbit.w,
            p0.orbit.stability,
            100.0 * worst.0,
            100.0 * worst.1
        );
    }
    for bf in &c.bifurcations {
        eprintln!(
            "  {:?} at a1 {:.8} sigma {:.5} (branch {})",
            bf.kind,
            bf.point.gain,
            bf.point.sigma.unwrap(),
            bf.branch
        );
    }
    // `dfstab orbit --a0 20 --wn 2 --xi 0.4 --a1 35`: Newton from a simulated motion.
    let l = Loop::lester(&v, 20.0, 35.0, 0.4, 2.0, bl).unwrap();
    let tl = l.time_loop().unwrap();
    let mut init = vec![0.0; tl.state_len()];
    init[0] = 0.2;
    let run = simulate(&tl, &init, 300.0, &TimeSimSettings::default()).unwrap();
    let o = orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap();
    let (so, wo) = (o.amplitude / bl.to_radians(), o.w);
    eprintln!("orbit command: sigma {so:.8} w {wo:.8}");
    assert!((so - 0.8931).abs() < 5e-5 && (wo - 2.0134).abs() < 5e-5);
    let at35: Vec<_> = c
        .branches
        .iter()
        .filter(|b| (b.seed.a1 - 35.0).abs() < 1e-12)
        .map(|b| &b.branch.points[0])
        .collect();
    assert!(!at35.is_empty());
    let best = at35
        .iter()
        .map(|p| (p.sigma.unwrap() - so).abs().max((p.orbit.w - wo).abs()))
        .fold(f64::INFINITY, f64::min);
    eprintln!("exact curve at a1 = 35 vs the orbit command: {best:.2e}");
    assert!(best < 1e-6);
    assert!(c.branches.iter().all(|b| !b.df_error.is_empty()));
}

/// The exact curves of two (a0, wn) pairs are the same, bit for bit, on 1 and on 2 threads.
#[test]
fn exact_curves_do_not_depend_on_the_thread_count() {
    let bl = 90.0;
    let df = df_curves(&[20.0, 40.0], &[3.0], bl);
    let v = Vehicle::max_q();
    let settings = ExactSettings::default();
    let on = |n: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap();
        pool.install(|| exact_curves(&v, &df, bl, &settings).unwrap())
    };
    let one = serde_json::to_string(&on(1)).unwrap();
    let two = serde_json::to_string(&on(2)).unwrap();
    eprintln!("{} bytes of exact curves", one.len());
    assert_eq!(one, two);
}

/// The verdict comparison on the worked example's curve (a0 20, wn 2, xi 0.4, beta_l 90):
/// the pieces tile the compared range in order, each edge shared by its neighbours, `agrees`
/// is the kind comparison, and at a1 = 35 the describing function's verdict is its stable
/// cycle (sigma 0.8918, w 2.0164 in the README's harmonic-balance column, to 2e-3) while the
/// exact verdict finds no stable periodic orbit: the exact orbit there is unstable (largest
/// multiplier 1.650 in the README), so the describing function is wrong at the worked example.
#[test]
fn verdict_comparison_at_the_worked_example() {
    use dfstab::balance::Verdict;
    use dfstab::linear::{stable_set, LoopParams};
    use dfstab::paper::exact::verdict_comparison;
    let bl = 90.0;
    let df = df_curves(&[20.0], &[2.0], bl);
    let v = Vehicle::max_q();
    let c = exact_curve(&v, &df[0], bl, &ExactSettings::default()).unwrap();
    let lin = stable_set(
        &v.plant().unwrap(),
        &LoopParams::new(0.4, 2.0, 20.0).unwrap(),
    );
    let range = (0.08, 80.0);
    let p = verdict_comparison(&df[0], &c, &lin.stable_a1, range);
    assert!(!p.is_empty());
    assert_eq!(p[0].lo.a1.to_bits(), range.0.to_bits());
    assert_eq!(p.last().unwrap().hi.a1.to_bits(), range.1.to_bits());
    for w in p.windows(2) {
        assert_eq!(w[0].hi, w[1].lo);
        assert!(w[0].lo.a1 < w[0].hi.a1);
    }
    for q in &p {
        assert_eq!(
            q.agrees,
            std::mem::discriminant(&q.df) == std::mem::discriminant(&q.exact)
        );
        assert!(q.lo.a1 <= q.a1_sample && q.a1_sample <= q.hi.a1);
        eprintln!(
            "[{:.4} ({:?}, ±{:.1e}), {:.4} ({:?}, ±{:.1e})]: df {:?}, exact {:?}, agrees {}, established {}",
            q.lo.a1, q.lo.source, q.lo.resolution, q.hi.a1, q.hi.source, q.hi.resolution,
            q.df, q.exact, q.agrees, q.established()
        );
    }
    let at = p.iter().find(|q| q.lo.a1 < 35.0 && 35.0 < q.hi.a1).unwrap();
    assert!(!at.agrees);
    assert_eq!(at.exact, Verdict::Divergent);
    // The describing function's cycle at 35 itself (the sample is elsewhere in the interval).
    assert!(matches!(at.df, Verdict::StableLimitCycle { .. }));
    let one = verdict_comparison(&df[0], &c, &lin.stable_a1, (34.999, 35.001));
    let Verdict::StableLimitCycle { sigma, w } = one[0].df else {
        panic!("{:?}", one[0].df)
    };
    assert!(
        (sigma - 0.8918).abs() < 2e-3 && (w - 2.0164).abs() < 2e-3,
        "{sigma} {w}"
    );
    let o = c
        .branches
        .iter()
        .filter(|b| (b.seed.a1 - 35.0).abs() < 1e-12)
        .map(|b| &b.branch.points[0].orbit)
        .next()
        .unwrap();
    assert_eq!(o.stability, dfstab::time::orbit::OrbitStability::Unstable);
    assert!(
        (o.spectral_radius - 1.650).abs() < 1e-3,
        "{}",
        o.spectral_radius
    );
}

/// Where [`fold_of_a0_40`] seeds (the default seed gain).
const SEED: f64 = 35.0;

/// The exact curve of figure 12's `(a0 40, wn 4)` (xi 0.4, beta_l 90) with the delay `tau`,
/// seeded at `a1 = 35` on the describing-function branch through it (the stable cycles grown
/// from the upper linear crossing; the delayed loop's own, as `boundaries --exact --delay` takes
/// them) and continued over `(0, 56]` (200 points at most: at 0.005 s the branch takes 145 to
/// its fold), with its one located fold of a finite amplitude. (The delayed branch shrinking to
/// the equilibrium at the crossing may also report a fold there, at `sigma` about 1e-3 where the
/// delayed map's finite differences reach their noise floor: at 0.005 s, a1 33.786.)
fn fold_of_a0_40(tau: f64) -> (Loop, dfstab::paper::exact::ExactCurve, usize) {
    use dfstab::balance::BoundaryCurves;
    use dfstab::paper::exact::exact_curve_of;
    use dfstab::time::continuation::BifurcationKind;
    let settings = ExactSettings {
        seed_gains: vec![SEED],
        a1_max: 56.0,
        continuation: ContinuationSettings {
            max_points: 200,
            ..ExactSettings::default().continuation
        },
    };
    let base = Loop::lester(&Vehicle::max_q(), 40.0, SEED, 0.4, 4.0, 90.0)
        .unwrap()
        .with_delay(tau)
        .unwrap();
    let opts = ContinuationOptions {
        a1_max: settings.a1_max,
        ..ContinuationOptions::default()
    };
    let (branches, linear_a1) = base.boundaries(&opts, false).unwrap();
    let through = |b: &dfstab::balance::Branch| {
        b.points
            .windows(2)
            .any(|w| (w[0].a1 - SEED) * (w[1].a1 - SEED) <= 0.0)
    };
    let df = BoundaryCurves {
        xi: 0.4,
        a0: 40.0,
        wn: 4.0,
        branches: branches.into_iter().filter(through).collect(),
        linear_a1,
    };
    assert!(!df.branches.is_empty());
    let t = std::time::Instant::now();
    let c = exact_curve_of(&base, &df, &settings).unwrap();
    eprintln!(
        "tau {tau}: {:?} points, ends {:?}, bifurcations {:?}, failed {:?}, {:.2} s",
        c.branches
            .iter()
            .map(|b| b.branch.points.len())
            .collect::<Vec<_>>(),
        c.branches.iter().map(|b| b.branch.end).collect::<Vec<_>>(),
        c.bifurcations
            .iter()
            .map(|b| (b.kind, b.point.gain, b.point.sigma, b.gain_bracket))
            .collect::<Vec<_>>(),
        c.failed_seeds,
        t.elapsed().as_secs_f64()
    );
    let folds: Vec<usize> = (0..c.bifurcations.len())
        .filter(|&i| {
            let b = &c.bifurcations[i];
            b.kind == BifurcationKind::Fold && b.point.sigma.is_some_and(|s| s > 0.1)
        })
        .collect();
    assert_eq!(folds.len(), 1, "{:?}", c.bifurcations);
    let f = folds[0];
    (base, c, f)
}

/// `boundaries --exact --delay` (issue 23): figure 12's curve `a0 = 40, wn = 4` has a stable
/// exact branch born at the upper linear crossing, which ends at a fold (52.459 without a delay,
/// as `boundaries --exact` finds it from a1 = 35). With a delay of 0.02 s the fold (the delayed
/// return map's orbits, continued by the delayed continuation, with their multipliers'
/// accuracy) is checked by runs of the delayed loop from the fold orbit's section state 1 %
/// either side in a1: below it the run settles on a stable orbit of the branch (its sigma
/// between the branch's neighbouring points), above it the motion leaves the branch (it reaches the
/// stops, which no orbit of the branch does, and does not settle). The fold
/// moves continuously with the delay: at 0.005 s it lies between the undelayed and the 0.02 s
/// one.
#[test]
fn delayed_fold_of_figure_12_is_checked_by_runs() {
    use dfstab::time::measure::Outcome;
    use dfstab::time::orbit::OrbitStability;
    let (_, c0, f0) = fold_of_a0_40(0.0);
    let (_, c1, f1) = fold_of_a0_40(0.005);
    let (base, c2, f2) = fold_of_a0_40(0.02);
    let (g0, g1, g2) = (
        c0.bifurcations[f0].point.gain,
        c1.bifurcations[f1].point.gain,
        c2.bifurcations[f2].point.gain,
    );
    eprintln!("fold a1: {g0} (no delay), {g1} (0.005 s), {g2} (0.02 s)");
    assert!((g0 - 52.458993).abs() < 1e-5, "{g0}");
    assert!(g2 < g1 && g1 < g0, "{g0} {g1} {g2}");
    assert!(g0 - g2 < 0.1 * g0, "{g0} {g2}");
    assert!(c0.bifurcations[f0]
        .point
        .orbit
        .multiplier_accuracy
        .is_none());
    let fold = &c2.bifurcations[f2];
    let acc = fold.point.orbit.multiplier_accuracy.unwrap();
    let sf = fold.point.sigma.unwrap();
    eprintln!(
        "0.02 s fold: sigma {sf}, w {}, multiplier accuracy {acc:.1e}",
        fold.point.orbit.w
    );
    assert!(acc < 1e-3, "{acc}");
    assert_eq!(fold.point.orbit.events, 0);
    let bl = 90f64.to_radians();
    let branch = &c2.branches[fold.branch].branch.points;
    for (k, inside) in [(0.99, true), (1.01, false)] {
        let a1 = k * g2;
        let tl = base.with_gain(a1).simulation_loop().unwrap();
        let t = std::time::Instant::now();
        let run = simulate(
            &tl,
            &fold.point.orbit.state,
            600.0,
            &TimeSimSettings::default(),
        )
        .unwrap();
        eprintln!(
            "a1 {a1}: {:?}, sigma {:?}, w {:?}, events/period {:?}, change {:?}, until {} s ({:.2} s)",
            run.result.outcome,
            run.result.amplitude.map(|a| a / bl),
            run.result.w,
            run.result.events_per_period,
            run.result.cycle_change,
            run.result.t_final,
            t.elapsed().as_secs_f64()
        );
        if !inside {
            // The branch's orbits never reach the stops; this motion does, and does not
            // settle on any periodic orbit.
            assert_eq!(run.result.outcome, Outcome::Oscillation);
            assert!(run.result.events_per_period.is_some_and(|e| e > 0.0));
            continue;
        }
        assert!(matches!(
            run.result.outcome,
            Outcome::LimitCycle | Outcome::Oscillation
        ));
        let o = orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap();
        let so = o.amplitude / bl;
        assert_eq!(o.stability, OrbitStability::Stable);
        // The stable points of the branch either side of a1 bracket the settled orbit's sigma.
        let stable: Vec<_> = branch
            .iter()
            .filter(|p| p.orbit.stability == OrbitStability::Stable)
            .collect();
        let bracket = stable
            .windows(2)
            .find(|w| (w[0].gain - a1) * (w[1].gain - a1) <= 0.0)
            .expect("stable points either side");
        let (lo, hi) = (
            bracket[0].sigma.unwrap().min(bracket[1].sigma.unwrap()),
            bracket[0].sigma.unwrap().max(bracket[1].sigma.unwrap()),
        );
        eprintln!("settled sigma {so} in the branch's [{lo}, {hi}] (fold {sf})");
        assert!(lo <= so && so <= hi && so < sf, "{so} [{lo}, {hi}]");
    }
}
