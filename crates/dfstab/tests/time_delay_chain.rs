//! A chain loop with a delay in the time domain (issues 23 and 24: [`dfstab::time::chain`]'s
//! *The delay*), against the single element with the delay and against closed forms:
//!
//! - a chain of one element with a delay is that element with the delay, bit for bit (it never
//!   reaches the chain's code);
//! - a rate limit far above any rate the loop reaches, before a saturation, with a delay: the
//!   delayed saturation's simulation and exact orbit;
//! - a saturation whose limit is never reached, then a relay, around `e^{-theta s}/(T s + 1)`:
//!   the closed-form half period `T ln(2 e^{theta/T} - 1)` (Tsypkin), by runs and by the
//!   delayed exact orbit;
//! - a delayed rate limit then a saturation with an active rate limit: the orbit's multipliers
//!   converge under refinement of the history, and a perturbed run decays at their rate.

use nalgebra::{DMatrix, DVector};

use dfstab::lti::StateSpace;
use dfstab::nonlinearity::{Chain, Element};
use dfstab::ode::Tolerances;
use dfstab::statics::StaticNonlinearity;
use dfstab::time::chain::orbit::element_amplitudes;
use dfstab::time::delayed::orbit::{find_delayed_orbit, DelayedOrbit};
use dfstab::time::history::InitialHistory;
use dfstab::time::measure::Outcome;
use dfstab::time::orbit::{OrbitSettings, OrbitStability};
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::time::TimeLoop;

fn ss(a: &[f64], b: &[f64], c: &[f64]) -> StateSpace {
    let n = b.len();
    StateSpace::new(
        DMatrix::from_row_slice(n, n, a),
        DVector::from_column_slice(b),
        DVector::from_column_slice(c),
        0.0,
    )
    .unwrap()
}

/// `2 / (s (s + 1))` in companion form, `e = -x0`.
fn double_integrator_lag() -> StateSpace {
    ss(&[0.0, 1.0, 0.0, -1.0], &[0.0, 2.0], &[1.0, 0.0])
}

#[path = "common/stages.rs"]
mod stages;
use stages::{chain, sat};

fn tight() -> TimeSimSettings {
    TimeSimSettings {
        tolerances: Tolerances::new(1e-12, 1e-14),
        ..TimeSimSettings::default()
    }
}

fn orbit_settings() -> OrbitSettings {
    OrbitSettings {
        tolerances: Tolerances::new(1e-12, 1e-14),
        ..OrbitSettings::default()
    }
}

/// The exact orbit near the end of a settled run.
fn settled(tl: &TimeLoop, x0: &[f64], t_end: f64) -> DelayedOrbit {
    let run = simulate(tl, x0, t_end, &tight()).unwrap();
    let c = &run.crossings;
    let (a, b) = (&c[c.len() - 2], &c[c.len() - 1]);
    find_delayed_orbit(tl, &b.state, b.t - a.t, &orbit_settings()).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn a_delayed_chain_of_one_is_its_element_bit_for_bit() {
    let one = TimeLoop::with_chain(double_integrator_lag(), chain(&[sat(1.0)]))
        .unwrap()
        .with_delay(0.8, InitialHistory::Hold)
        .unwrap();
    assert!(
        one.chain.is_none(),
        "a chain of one never reaches the chain's code"
    );
    let el = TimeLoop::new(double_integrator_lag(), sat(1.0))
        .unwrap()
        .with_delay(0.8, InitialHistory::Hold)
        .unwrap();
    assert_eq!(one, el);
    let a = simulate(&one, &[0.5, 0.0], 40.0, &tight()).unwrap();
    let b = simulate(&el, &[0.5, 0.0], 40.0, &tight()).unwrap();
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
}

/// `2 e^{-0.8 s} / (s (s + 1))` with a saturation 1 (linearly unstable: a stable limit cycle),
/// alone and behind a rate limit of 1e6 the loop never reaches (its largest `|e'|` is about 2).
#[test]
fn a_rate_limit_never_reached_gives_the_delayed_saturation() {
    let tau = 0.8;
    let single = TimeLoop::new(double_integrator_lag(), sat(1.0))
        .unwrap()
        .with_delay(tau, InitialHistory::Hold)
        .unwrap();
    let ch = TimeLoop::with_chain(
        double_integrator_lag(),
        chain(&[Element::RateLimit { rate: 1e6 }, sat(1.0)]),
    )
    .unwrap()
    .with_delay(tau, InitialHistory::Hold)
    .unwrap();
    assert_eq!(ch.state_len(), 3);
    // The rate limiter starts tracking its input `w(0) = e(0) = -x0`.
    let t_end = 60.0;
    let a = simulate(&single, &[0.5, 0.0], t_end, &tight()).unwrap();
    let b = simulate(&ch, &[0.5, 0.0, -0.5], t_end, &tight()).unwrap();
    let (ra, rb) = (&a.result, &b.result);
    assert_eq!(ra.outcome, Outcome::LimitCycle, "{ra:?}");
    assert_eq!(rb.outcome, Outcome::LimitCycle, "{rb:?}");
    for (x, y, what) in [
        (ra.period.unwrap(), rb.period.unwrap(), "period"),
        (ra.amplitude.unwrap(), rb.amplitude.unwrap(), "amplitude"),
        (ra.peak.unwrap(), rb.peak.unwrap(), "peak"),
    ] {
        assert!(rel(y, x) < 1e-9, "{what}: chain {y} vs single {x}");
    }
    assert_eq!(ra.events_per_period, rb.events_per_period);
    // The section states agree crossing by crossing.
    assert_eq!(a.crossings.len(), b.crossings.len());
    for (p, q) in a.crossings.iter().zip(&b.crossings) {
        assert!((p.t - q.t).abs() < 1e-9, "{} vs {}", p.t, q.t);
        for (u, v) in p.state.iter().zip(&q.state) {
            assert!((u - v).abs() < 1e-9, "{:?} vs {:?}", p.state, q.state);
        }
    }
    // The exact orbits: period, amplitude and the leading multiplier.
    let oa = settled(&single, &[0.5, 0.0], t_end);
    let ob = settled(&ch, &[0.5, 0.0, -0.5], t_end);
    assert!(
        rel(ob.orbit.period, oa.orbit.period) < 1e-9,
        "{} vs {}",
        ob.orbit.period,
        oa.orbit.period
    );
    assert!(rel(ob.orbit.amplitude, oa.orbit.amplitude) < 1e-9);
    // Every element's input amplitude over the orbit (the delayed chain's run of one period
    // from the orbit's history): both the delayed `e`'s, the single orbit's amplitude.
    let amps = element_amplitudes(&ch, &ob.orbit, &orbit_settings()).unwrap();
    assert_eq!(amps.len(), 2);
    for a in &amps {
        assert!(
            rel(*a, oa.orbit.amplitude) < 1e-8,
            "{amps:?} vs {}",
            oa.orbit.amplitude
        );
    }
    let (ma, mb) = (oa.orbit.multipliers[0], ob.orbit.multipliers[0]);
    assert!((ma.abs - mb.abs).abs() < 1e-4, "{ma:?} vs {mb:?}");
    eprintln!(
        "rate 1e6 > sat 1, delay 0.8: period {} vs {} ({:.1e}), |mu| {} vs {}",
        ob.orbit.period,
        oa.orbit.period,
        rel(ob.orbit.period, oa.orbit.period),
        mb.abs,
        ma.abs
    );
}

/// A saturation at 1e3 (never reached: `|e| < M`) then the relay `M sign`, around
/// `e^{-theta s}/(T s + 1)`: the half period `T ln(2 e^{theta/T} - 1)` (the derivation is in
/// tests/time_delay.rs) by runs and by the exact delayed orbit.
#[test]
fn a_delayed_relay_in_a_chain_has_the_closed_form_half_period() {
    for (t_c, theta, m) in [(1.0, 0.5, 1.0), (0.5, 0.2, 2.0), (2.0, 1.5, 0.3)] {
        let relay = Element::Static {
            element: StaticNonlinearity::Relay { level: m },
        };
        let tl = TimeLoop::with_chain(
            ss(&[-1.0 / t_c], &[1.0 / t_c], &[1.0]),
            chain(&[sat(1e3), relay]),
        )
        .unwrap()
        .with_delay(theta, InitialHistory::Hold)
        .unwrap();
        let half = t_c * (2.0 * (theta / t_c).exp() - 1.0).ln();
        let p = 2.0 * half;
        let run = simulate(&tl, &[0.1 * m], 30.0 * p, &tight()).unwrap();
        let r = &run.result;
        assert_eq!(r.outcome, Outcome::LimitCycle, "{r:?}");
        assert!(
            rel(r.period.unwrap(), p) < 1e-9,
            "{} vs {p}",
            r.period.unwrap()
        );
        let peak = m * (1.0 - (-theta / t_c).exp());
        assert!(
            rel(r.peak.unwrap(), peak) < 1e-9,
            "{} vs {peak}",
            r.peak.unwrap()
        );
        let d = settled(&tl, &[0.1 * m], 30.0 * p);
        assert!(rel(d.orbit.period, p) < 1e-9, "{} vs {p}", d.orbit.period);
        assert_eq!(d.orbit.events, 2);
    }
}

/// A rate limit 0.5 then a saturation 1 before `2 e^{-0.8 s} / (s (s + 1))`: the delayed
/// chain's stable orbit (the rate limit active), whose multipliers converge when the history's
/// discretisation is refined, and a run from the orbit's section state perturbed approaches it
/// at the rate of the leading multiplier.
#[test]
fn a_delayed_chain_orbit_decays_at_its_multipliers_rate() {
    let tl = TimeLoop::with_chain(
        double_integrator_lag(),
        chain(&[Element::RateLimit { rate: 0.5 }, sat(1.0)]),
    )
    .unwrap()
    .with_delay(0.8, InitialHistory::Hold)
    .unwrap();
    let d = settled(&tl, &[0.5, 0.0, -0.5], 300.0);
    let o = &d.orbit;
    eprintln!(
        "rate 0.5 > sat 1, delay 0.8: period {} amplitude {} multipliers {:?} (change {:.1e}, \
         period change {:.1e}), events {}",
        o.period, o.amplitude, o.multipliers, d.multiplier_change, d.period_change, o.events
    );
    assert_eq!(o.stability, OrbitStability::Stable, "{d:?}");
    assert!(d.multiplier_change < 1e-3, "refinement: {d:?}");
    assert!(d.period_change < 1e-6, "refinement: {d:?}");
    let mu = o.multipliers[0];
    assert!(mu.im == 0.0 && mu.abs > 0.05, "{mu:?}");
    let mut start = o.state.clone();
    start[1] += 0.05 * o.peak;
    let run = simulate(&tl, &start, 40.0 * o.period, &tight()).unwrap();
    let dist: Vec<f64> = run
        .crossings
        .iter()
        .map(|c| {
            c.state
                .iter()
                .zip(&o.state)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    let ratios: Vec<f64> = dist
        .windows(2)
        .filter(|w| w[1] > 1e-8)
        .map(|w| w[1] / w[0])
        .collect();
    eprintln!("decay ratios {ratios:?} vs |mu| {}", mu.abs);
    assert!(ratios.len() >= 3, "{dist:?} {d:?}");
    for r in &ratios[1..] {
        assert!(
            (r - mu.abs).abs() < 2e-2 * mu.abs,
            "decay {r} vs |mu| {} ({ratios:?})",
            mu.abs
        );
    }
}

/// A ring `sat 1 > 1/(s + 1) > sat 100 > 8/(s (s + 2))` with a delay 0.2 (the second saturation
/// never reached) runs as its chain: its orbit is the single saturation's around
/// `8 e^{-0.2 s} / (s (s + 1) (s + 2))`.
#[test]
fn a_delayed_ring_has_the_single_elements_orbit() {
    use dfstab::feedback::Loop;
    use dfstab::nonlinearity::{Block, Ring};
    use dfstab::poly::Poly;
    use dfstab::tf::Tf;
    let tf = |num: &[f64], den: &[f64]| {
        Tf::new(Poly::new(num.to_vec()), Poly::new(den.to_vec())).unwrap()
    };
    let nl = |e: Element| Block::Nonlinear(Chain::from(e));
    let ring = Ring::new(vec![
        nl(sat(1.0)),
        Block::Linear(tf(&[1.0], &[1.0, 1.0])),
        nl(sat(100.0)),
        Block::Linear(tf(&[1.0], &[0.0, 2.0, 1.0])),
    ])
    .unwrap();
    let delayed = |l: Loop| l.with_delay(0.2).unwrap().simulation_loop().unwrap();
    let r = delayed(Loop::from_ring(&ring, "k", 8.0).unwrap());
    assert!(r.chain.is_some() && r.delay.is_some());
    let single =
        delayed(Loop::siso(&tf(&[8.0], &[0.0, 2.0, 3.0, 1.0]), sat(1.0), "k", 1.0).unwrap());
    let orbit = |tl: &TimeLoop| {
        let mut x0 = vec![0.0; tl.state_len()];
        x0[0] = 0.3;
        let run = simulate(tl, &x0, 200.0, &tight()).unwrap();
        assert_eq!(run.result.outcome, Outcome::LimitCycle, "{:?}", run.result);
        dfstab::time::orbit::orbit_from_run(tl, &run, &orbit_settings()).unwrap()
    };
    let (a, b) = (orbit(&r), orbit(&single));
    eprintln!(
        "delayed ring: period {} vs {}, amplitude {} vs {}, |mu| {} vs {}",
        a.period, b.period, a.amplitude, b.amplitude, a.multipliers[0].abs, b.multipliers[0].abs
    );
    assert!(rel(a.period, b.period) < 1e-9);
    assert!(rel(a.amplitude, b.amplitude) < 1e-9);
    assert!((a.multipliers[0].abs - b.multipliers[0].abs).abs() < 1e-4);
}
