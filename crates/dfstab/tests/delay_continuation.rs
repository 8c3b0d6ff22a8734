//! Continuation of the exact periodic orbits of loops with a delay
//! ([`dfstab::time::continuation::continue_orbit_by`], issue 23), in the gain and in the delay
//! itself: the relay around a delayed first-order plant along its closed-form family in the
//! delay, and a saturation loop's family in the gain against exact orbits found afresh at
//! sampled points, with the multipliers' stated accuracy.

use dfstab::feedback::Loop;
use dfstab::labels::BranchEnd;
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::time::continuation::{
    continue_orbit, continue_orbit_by, ContinuationParameter, ContinuationSettings,
};
use dfstab::time::delayed::orbit::find_delayed_orbit;
use dfstab::time::orbit::{orbit_from_run, LoopOrbit, OrbitSettings};
use dfstab::time::sim::{simulate, TimeSimSettings};

fn siso(tf: Tf, element: StaticNonlinearity, tau: f64) -> Loop {
    Loop::siso(&tf, Element::Static { element }, "k", 1.0)
        .unwrap()
        .with_delay(tau)
        .unwrap()
}

/// The orbit a run settles on.
fn settled(l: &Loop, x0: &[f64], t_end: f64) -> LoopOrbit {
    let tl = l.simulation_loop().unwrap();
    let run = simulate(&tl, x0, t_end, &TimeSimSettings::default()).unwrap();
    orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap()
}

/// The relay `u = sign e(t - theta)` around `1/(T s + 1)` has the half period
/// `T ln(2 exp(theta/T) - 1)` at every delay (derived in `tests/delay_orbit.rs`): the branch
/// continued in the delay from `theta = 0.5` up to 1.5 is that family, point by point.
#[test]
fn relay_family_in_the_delay_is_the_closed_form() {
    let t_c = 1.0;
    let l = siso(
        Tf::new(Poly::constant(1.0), Poly::new(vec![1.0, t_c])).unwrap(),
        StaticNonlinearity::Relay { level: 1.0 },
        0.5,
    );
    let start = settled(&l, &[0.1], 40.0);
    let s = ContinuationSettings {
        gain_min: 0.0,
        gain_max: 1.5,
        max_points: 60,
        ..ContinuationSettings::default()
    };
    let c = continue_orbit_by(&l, ContinuationParameter::Delay, &start, 1.0, &s).unwrap();
    let b = &c.branches[0];
    assert_eq!(b.end, BranchEnd::GainBound, "{:?}", b.detail);
    assert!(b.points.len() >= 5, "{}", b.points.len());
    let mut worst = 0.0f64;
    for p in &b.points {
        let theta = p.gain;
        let half = t_c * (2.0 * (theta / t_c).exp() - 1.0).ln();
        let err = (p.orbit.period - 2.0 * half).abs() / (2.0 * half);
        worst = worst.max(err);
        assert!(
            err < 1e-8,
            "theta {theta}: period {} vs {}",
            p.orbit.period,
            2.0 * half
        );
        let acc = p.orbit.multiplier_accuracy.unwrap();
        assert!(acc < 1e-4, "theta {theta}: accuracy {acc}");
    }
    let last = b.points.last().unwrap().gain;
    assert!((last - 1.5).abs() < 1e-12, "{last}");
    println!(
        "relay in the delay: {} points to theta {last}, worst period error {worst:.1e}",
        b.points.len()
    );
}

/// The saturation loop `4 k/(s (s + 1)(s + 3)) e^{-0.1 s}`: its stable orbit at `k = 5`
/// continued in the gain; at every third point an exact orbit found afresh (Newton on the
/// discretised history from the point's section state) has the same period and amplitude to
/// the orbit tolerance, and the same leading multiplier within the stated accuracies. The same
/// in the delay from 0.1 to 0.3.
#[test]
fn saturation_family_agrees_with_fresh_orbits() {
    let den =
        &(&Poly::new(vec![0.0, 1.0]) * &Poly::new(vec![1.0, 1.0])) * &Poly::new(vec![3.0, 1.0]);
    let l = siso(
        Tf::new(Poly::constant(4.0), den).unwrap(),
        StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 1.0,
        },
        0.1,
    )
    .with_gain(5.0);
    let start = settled(&l, &[0.5, 0.0, 0.0], 300.0);
    for (param, hi, at) in [
        (ContinuationParameter::Gain, 8.0, 0),
        (ContinuationParameter::Delay, 0.3, 1),
    ] {
        let s = ContinuationSettings {
            gain_min: 0.0,
            gain_max: hi,
            max_points: 60,
            ..ContinuationSettings::default()
        };
        let c = if at == 0 {
            continue_orbit(&l, &start, 1.0, &s).unwrap()
        } else {
            continue_orbit_by(&l, param, &start, 1.0, &s).unwrap()
        };
        let b = &c.branches[0];
        assert_eq!(b.end, BranchEnd::GainBound, "{:?}: {:?}", param, b.detail);
        let mut worst = [0.0f64; 3];
        for p in b.points.iter().step_by(3) {
            let lp = match param {
                ContinuationParameter::Gain => l.with_gain(p.gain),
                ContinuationParameter::Delay => l.with_delay(p.gain).unwrap(),
            };
            let tl = lp.simulation_loop().unwrap();
            let fresh = find_delayed_orbit(
                &tl,
                &p.orbit.state,
                p.orbit.period,
                &OrbitSettings::default(),
            )
            .unwrap();
            let f = &fresh.orbit;
            let dt = (f.period - p.orbit.period).abs() / f.period;
            let da = (f.amplitude - p.orbit.amplitude).abs() / f.amplitude;
            let (m, n) = (&f.multipliers[0], &p.orbit.multipliers[0]);
            let dm = (m.re - n.re).hypot(m.im - n.im);
            let acc = p.orbit.multiplier_accuracy.unwrap();
            worst = [worst[0].max(dt), worst[1].max(da), worst[2].max(dm)];
            assert!(
                dt < 1e-8 && da < 1e-7,
                "{param:?} {}: {dt:e} {da:e}",
                p.gain
            );
            assert!(
                dm <= 2.0 * (acc + fresh.multiplier_change) + 1e-6,
                "{param:?} {}: multiplier {n:?} vs {m:?} (accuracy {acc:e})",
                p.gain
            );
        }
        println!(
            "{param:?}: {} points, worst period {:.1e}, amplitude {:.1e}, multiplier {:.1e}",
            b.points.len(),
            worst[0],
            worst[1],
            worst[2]
        );
    }
}

/// The delay as the parameter of a loop without one is refused, naming `delay`.
#[test]
fn the_delay_parameter_needs_a_delay() {
    let l = siso(
        Tf::new(Poly::constant(1.0), Poly::new(vec![1.0, 1.0])).unwrap(),
        StaticNonlinearity::Relay { level: 1.0 },
        0.5,
    );
    let start = settled(&l, &[0.1], 40.0);
    let e = continue_orbit_by(
        &l.with_delay(0.0).unwrap(),
        ContinuationParameter::Delay,
        &start,
        1.0,
        &ContinuationSettings::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("`delay`"), "{e}");
    let e = continue_orbit_by(
        &l,
        ContinuationParameter::Delay,
        &start,
        1.0,
        &ContinuationSettings {
            gain_min: -1.0,
            ..ContinuationSettings::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("`delay`"), "{e}");
}
