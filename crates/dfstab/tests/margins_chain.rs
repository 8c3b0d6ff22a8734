//! Margins of chain and ring loops (issue 24 with issue 23's margins): the linear margins, the
//! describing-function margins through the chain's own harmonic balance (its describing
//! function from its exact steady state), the time-domain gain margins by runs of the chain's
//! time domain and the exact gain margins by the chain's exact orbits continued in the factor;
//! the delay margins by runs and by exact orbits of the delayed chain's time domain (the delay
//! before the chain's first stage).
//!
//! - A rate limit (100) and a saturation (10) the disturbance never reaches, before
//!   `4/(s (s + 1)(s + 3))`: every margin is the single saturation's (which is the linear one).
//! - A rate limit 0.5 then a saturation 1 before `2/(s (s + 1))` (linearly stable at every
//!   factor; harmonic balance has an unstable cycle, the basin's edge, at `A = 1.61`): the exact
//!   upward margin is where the saddle orbit's amplitude reaches the bound, checked by runs
//!   either side of that orbit; the describing function's error and the time-domain margin (runs
//!   from `e(0) = 1`, a different threshold: the start's, not the orbit's) are printed.
//! - The README's ring of two saturations at a gain where it is linearly stable: the margins
//!   of every kind are the linear crossing's (the saturations only lower the loop's gain).

use dfstab::feedback::Loop;
use dfstab::margins::{
    ExactEvent, ExactMarginSettings, ExactSearch, MarginSet, MarginSettings, TimeMarginSettings,
    TimeSearch,
};
use dfstab::nonlinearity::{Chain, Element, Ring};
use dfstab::poly::Poly;
use dfstab::tf::Tf;
use dfstab::time::measure::Outcome;
use dfstab::time::orbit::{find_orbit, OrbitSettings};
use dfstab::time::sim::{simulate, TimeSimSettings};

#[path = "common/inactive.rs"]
mod inactive;
use inactive::{bracket, inactive};

#[path = "common/stages.rs"]
mod stages;
use stages::{chain, sat};

fn all_kinds(amplitude: f64, t_end: f64) -> MarginSettings {
    all_kinds_to(amplitude, t_end, TimeMarginSettings::default().delay_max)
}

/// [`all_kinds`] with the exact delay margin searched up to `exact_delay_max` s.
fn all_kinds_to(amplitude: f64, t_end: f64, exact_delay_max: f64) -> MarginSettings {
    let t = TimeMarginSettings {
        t_end,
        resolution: 1e-3,
        // Down to 1/50: below about 1/300 the integrator's closed-loop pole decays too slowly
        // for a run to show it (the hazard of `margins::time`).
        factor_max: 50.0,
        ..TimeMarginSettings::default()
    };
    MarginSettings::new(amplitude)
        .with_time(t)
        .with_exact(ExactMarginSettings {
            runs: TimeMarginSettings {
                delay_max: exact_delay_max,
                ..t
            },
            ..ExactMarginSettings::default()
        })
}

fn event(s: &ExactSearch) -> (f64, ExactEvent) {
    match s {
        ExactSearch::Event { value, event, .. } => (*value, *event),
        other => panic!("{other:?}"),
    }
}

/// The delay margins by runs (value, settles, unsettled) and by exact orbits (value, event),
/// with the delay before the chain's first stage (the delayed chain's time domain), printed.
fn delay_margins(m: &MarginSet, what: &str) -> ((f64, f64, f64), (f64, ExactEvent)) {
    let t = bracket(&m.time.as_ref().unwrap().delay);
    let x = event(&m.exact.as_ref().unwrap().delay);
    println!(
        "{what}: delay margin by runs {:.6} s [{:.6}, {:.6}], exact {:.6} s ({:?})",
        t.0, t.1, t.2, x.0, x.1
    );
    (t, x)
}

#[test]
fn a_chain_never_reaching_its_limits_has_the_single_elements_margins() {
    // 4/(s (s + 1)(s + 3)) with the saturation 10 alone, and behind a rate limit 100.
    let single = inactive(0.0);
    let ch = Loop::new(
        single.linear.clone(),
        chain(&[Element::RateLimit { rate: 100.0 }, sat(10.0)]),
        "k",
    )
    .unwrap();
    let s = all_kinds(1.0, 300.0);
    let t0 = std::time::Instant::now();
    let one = single.margins(&s).unwrap();
    let t1 = t0.elapsed();
    let m = ch.margins(&s).unwrap();
    eprintln!(
        "margins: single element {t1:?}, chain {:?}",
        t0.elapsed() - t1
    );
    let close = |a: f64, b: f64, what: &str| {
        assert!(
            (a - b).abs() <= 1e-9 * b.abs(),
            "{what}: chain {a} vs single {b}"
        );
    };
    // Linear: the loop closed through the product of the stages' linearisations (1 x 1).
    let (la, lb) = (m.linear.as_ref().unwrap(), one.linear.as_ref().unwrap());
    let up = lb.gain_up.unwrap().factor;
    close(la.gain_up.unwrap().factor, up, "linear gain_up");
    close(
        la.phase_margins[0].extra_delay,
        lb.phase_margins[0].extra_delay,
        "linear delay",
    );
    // Harmonic balance: the chain's N is 1 at every amplitude up to 1 (its steady state's), so
    // its margins are the linear ones, as the single saturation's.
    let (da, db) = (&m.describing_function, &one.describing_function);
    assert!(da.nominal.is_none() && da.gain_down.is_none());
    close(
        da.gain_up.unwrap().factor,
        db.gain_up.unwrap().factor,
        "df gain_up",
    );
    close(da.gain_up.unwrap().factor, up, "df gain_up vs linear");
    close(
        da.delay.unwrap().extra_delay,
        db.delay.unwrap().extra_delay,
        "df delay",
    );
    // Runs: the same outcomes at every factor, so the same bracket.
    let (ta, tb) = (m.time.as_ref().unwrap(), one.time.as_ref().unwrap());
    let ((va, sa, ua), (vb, sb, ub)) = (bracket(&ta.gain_up), bracket(&tb.gain_up));
    close(va, vb, "time gain_up");
    close(sa, sb, "time gain_up settles");
    close(ua, ub, "time gain_up unsettled");
    assert!(
        matches!(ta.gain_down, TimeSearch::SettlesToBound { .. }),
        "{:?}",
        ta.gain_down
    );
    // Exact: the equilibrium's crossing, the linear margin.
    let (xa, ev) = event(&m.exact.as_ref().unwrap().gain_up);
    assert_eq!(ev, ExactEvent::Crossing);
    close(
        xa,
        event(&one.exact.as_ref().unwrap().gain_up).0,
        "exact gain_up",
    );
    close(xa, up, "exact gain_up vs linear");
    // The delay margins: the single saturation's, by runs (the same outcomes, so the same
    // bracket) and exactly (the crossing, the linear delay margin).
    let ((tv, ts, tu), (xv, xe)) = delay_margins(&m, "rate 100 > sat 10");
    let ((sv, ss, su), (yv, ye)) = delay_margins(&one, "sat 10");
    close(tv, sv, "time delay");
    close(ts, ss, "time delay settles");
    close(tu, su, "time delay unsettled");
    assert_eq!((xe, ye), (ExactEvent::Crossing, ExactEvent::Crossing));
    close(xv, yv, "exact delay");
    close(xv, lb.phase_margins[0].extra_delay, "exact delay vs linear");
}

#[test]
fn a_rate_limit_then_a_saturation_has_its_exact_gain_margin_at_the_saddle_orbit() {
    let plant = Tf::new(Poly::new(vec![2.0]), Poly::new(vec![0.0, 1.0, 1.0])).unwrap();
    let l = Loop::siso(
        &plant,
        chain(&[Element::RateLimit { rate: 0.5 }, sat(1.0)]),
        "k",
        1.0,
    )
    .unwrap();
    // The exact delay margin only up to 0.2 s: its continuation in the delay of this loop
    // (whose own delay is 0) starts from a delay of 1e-9 of the far end, where the method of
    // steps takes steps of at most that delay (the continuation's hazard; minutes here).
    let m = l.margins(&all_kinds_to(1.0, 300.0, 0.2)).unwrap();
    let lin = m.linear.as_ref().unwrap();
    assert!(lin.gain_up.is_none() && lin.gain_down.is_none());
    let x = m.exact.as_ref().unwrap();
    let ExactSearch::Event {
        value: g,
        event: ExactEvent::AmplitudeBound,
        orbit: Some(end),
        bracket: res,
        ..
    } = &x.gain_up
    else {
        panic!("{:?}", x.gain_up)
    };
    assert!((end.amplitude - 1.0).abs() < 1e-6, "{end:?}");
    // The orbit there is the basin's edge: an unstable orbit, runs from just inside it rest and
    // from just outside it leave for the large stable cycle.
    assert!(end.multipliers[0].abs > 1.0, "{end:?}");
    let at = l.with_gain(*g);
    let tl = at.simulation_loop().unwrap();
    let s = OrbitSettings::default();
    let seed = l.with_gain(*g).cycle_start(1.0, end.w).unwrap();
    let o = find_orbit(&tl, &seed, std::f64::consts::TAU / end.w, &s).unwrap();
    assert!(
        (o.amplitude - end.amplitude).abs() < 1e-6,
        "{} vs {end:?}",
        o.amplitude
    );
    for scale in [0.97, 1.03] {
        let y: Vec<f64> = o.state.iter().map(|v| v * scale).collect();
        let r = simulate(&tl, &y, 300.0, &TimeSimSettings::default()).unwrap();
        let rests = r.result.outcome == Outcome::Equilibrium;
        assert_eq!(rests, scale < 1.0, "start x {scale}: {:?}", r.result);
        if !rests {
            // Towards the large stable cycle (harmonic balance: A = 5.3 at the nominal gain).
            assert!(r.result.amplitude.unwrap() > 4.0, "{:?}", r.result);
        }
    }
    let df = m.describing_function.gain_up.unwrap();
    let (tv, _, _) = bracket(&m.time.as_ref().unwrap().gain_up);
    let db = |v: f64| 20.0 * v.log10();
    println!(
        "rate 0.5 > saturation 1 before 2/(s(s+1)): exact gain_up {:.5} dB (amplitude bound, \
         to {res:.1e}), describing function {:.5} dB (error {:+.5} dB; its cycle sigma {:.4} w \
         {:.4}, the exact orbit's w {:.4}), time-domain {:.5} dB (runs from e(0) = 1)",
        db(*g),
        df.db,
        df.db - db(*g),
        df.sigma,
        df.w,
        end.w,
        db(tv),
    );
    // The describing function's margin is within 0.5 dB of the exact one; the runs from
    // e(0) = 1 at rest leave the basin at a larger factor than the one where the saddle's
    // fundamental amplitude is 1 (the start is not on the orbit).
    assert!((df.db - db(*g)).abs() < 0.5);
    assert!(tv > *g);
    // The delay margins: by runs of the delayed chain at most the linear one (the crossing); no
    // exact orbit within the amplitude up to 0.2 s.
    let lin_delay = lin.phase_margins[0].extra_delay;
    let (tv, ts, tu) = bracket(&m.time.as_ref().unwrap().delay);
    println!(
        "rate 0.5 > sat 1: delay margin by runs {tv:.6} s [{ts:.6}, {tu:.6}], linear \
         {lin_delay:.6} s, exact {:?}",
        m.exact.as_ref().unwrap().delay
    );
    assert!(
        tu <= lin_delay * (1.0 + 1e-3),
        "[{ts}, {tu}] vs {lin_delay}"
    );
    assert!(
        matches!(
            m.exact.as_ref().unwrap().delay,
            ExactSearch::NoneToBound { .. }
        ),
        "{:?}",
        m.exact.as_ref().unwrap().delay
    );
}

#[test]
fn a_linearly_stable_ring_has_the_crossings_margins() {
    let lin = |num: &[f64], den: &[f64]| {
        dfstab::nonlinearity::Block::Linear(
            Tf::new(Poly::new(num.to_vec()), Poly::new(den.to_vec())).unwrap(),
        )
    };
    let nl = |e: Element| dfstab::nonlinearity::Block::Nonlinear(Chain::from(e));
    // sat 1, 1/(s+1), sat 0.5, k/(s (s + 2)): linearly s^3 + 3 s^2 + 2 s + k, stable for k < 6.
    let ring = Ring::new(vec![
        nl(sat(1.0)),
        lin(&[1.0], &[1.0, 1.0]),
        nl(sat(0.5)),
        lin(&[1.0], &[0.0, 2.0, 1.0]),
    ])
    .unwrap();
    let l = Loop::from_ring(&ring, "k", 4.0).unwrap();
    let m = l.margins(&all_kinds(0.2, 300.0)).unwrap();
    let lin = m.linear.as_ref().unwrap();
    let up = lin.gain_up.unwrap();
    assert!((up.factor - 1.5).abs() < 1e-12 && (up.w - 2f64.sqrt()).abs() < 1e-12);
    let d = m.describing_function.gain_up.unwrap();
    assert!((d.factor - 1.5).abs() < 1e-9, "{d:?}");
    let (x, ev) = event(&m.exact.as_ref().unwrap().gain_up);
    assert_eq!(ev, ExactEvent::Crossing);
    assert!((x - 1.5).abs() < 1e-12);
    // The runs lie on the safe side, within 2 % (the slow decay next to the crossing).
    let (v, _, hi) = bracket(&m.time.as_ref().unwrap().gain_up);
    assert!(hi <= 1.5 * (1.0 + 1e-3) && v > 1.5 * 0.98, "{v}");
    // The delay margins: the linear crossing's, exactly and by runs on the safe side (5.6 %
    // below it: the slow decay next to the crossing, which 300 s runs do not show).
    let d = lin.phase_margins[0].extra_delay;
    let ((tv, _, tu), (xv, xe)) = delay_margins(&m, "ring");
    assert_eq!(xe, ExactEvent::Crossing);
    assert!((xv - d).abs() <= 1e-9 * d, "{xv} vs {d}");
    assert!(tu <= d * (1.0 + 1e-3) && tv > d * 0.9, "{tv} vs {d}");
}
