//! The exact monodromy of a chain whose relay's jump resets a later stage
//! (`dfstab::time::chain::monodromy`, issue 24 item 3): a relay with hysteresis, then the proper
//! block `(s + 2)/(s + 1)` (its output jumps with the relay's level), then a backlash, before
//! `K/(s (s + 1))`. At every switch of the relay the block's output jumps by `2 M`, more than the
//! backlash's gap, so the jump clamps the backlash at its other edge: its state is reset to
//! `k (v -+ b)` with `v` the block's new output. The exact derivative of the return map (a
//! saltation matrix with that reset's rows) against central differences of the return map on the
//! Newton variables (every state but the relay's level), and the orbit's multipliers against
//! theirs. (Before the reset's rows the exact method refused this loop by name.)

use dfstab::feedback::Loop;
use dfstab::nonlinearity::chain::LinearBlock;
use dfstab::nonlinearity::{Chain, Element, Stage};
use dfstab::ode::Tolerances;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::time::measure::Outcome;
use dfstab::time::orbit::{orbit_from_run, return_map, JacobianMethod, OrbitSettings};
use dfstab::time::sim::{simulate, TimeSimSettings};
use nalgebra::DMatrix;

fn settings() -> OrbitSettings {
    OrbitSettings {
        tol: 1e-11,
        tolerances: Tolerances::relative(1e-12),
        ..OrbitSettings::default()
    }
}

/// The relay with hysteresis (level 1, half-width 0.1), `(s + 2)/(s + 1)`, the backlash (gap
/// +-0.2) before `2/(s (s + 1))`.
fn relay_block_backlash() -> Loop {
    let chain = Chain::new(vec![
        Stage::Element(Element::Static {
            element: StaticNonlinearity::RelayHysteresis {
                level: 1.0,
                half_width: 0.1,
            },
        }),
        Stage::Linear(
            LinearBlock::new(Poly::new(vec![2.0, 1.0]), Poly::new(vec![1.0, 1.0])).unwrap(),
        ),
        Stage::Element(Element::Static {
            element: StaticNonlinearity::Backlash {
                slope: 1.0,
                half_gap: 0.2,
            },
        }),
    ])
    .unwrap();
    let plant = Tf::new(Poly::new(vec![1.0]), Poly::new(vec![0.0, 1.0, 1.0])).unwrap();
    Loop::siso(&plant, chain, "k", 2.0).unwrap()
}

#[test]
fn a_relay_jump_clamping_a_backlash_has_its_saltation_matrix() {
    let l = relay_block_backlash();
    let tl = l.simulation_loop().unwrap();
    let names = tl.state_names();
    let level = names.iter().position(|n| n.starts_with("level")).unwrap();
    let mut x = vec![0.0; tl.state_len()];
    let j = (0..tl.order()).find(|&j| tl.linear.c[j] != 0.0).unwrap();
    x[j] = 1.0;
    x[j] = 0.5 / tl.error_signal(&x);
    let run = simulate(
        &tl,
        &x,
        200.0,
        &TimeSimSettings {
            tolerances: Tolerances::new(1e-12, 1e-14),
            ..TimeSimSettings::default()
        },
    )
    .unwrap();
    assert_eq!(run.result.outcome, Outcome::LimitCycle, "{:?}", run.result);
    let s = settings();
    let o = orbit_from_run(&tl, &run, &s).unwrap();
    eprintln!(
        "relay > block > backlash: A {} w {} multipliers {:?} events {} states {names:?}",
        o.amplitude, o.w, o.multipliers, o.events
    );
    let ex = return_map(&tl, &o.state, o.period, &s, JacobianMethod::Exact).unwrap();
    // Central differences of the return map over the Newton variables (the level held).
    let vars: Vec<usize> = (0..o.state.len()).filter(|&j| j != level).collect();
    assert_eq!(ex.jacobian.nrows(), vars.len());
    let map = |v: &[f64]| {
        return_map(&tl, v, o.period, &s, JacobianMethod::FiniteDifferences)
            .unwrap()
            .end
    };
    let big = o.state.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let cd = DMatrix::from_fn(vars.len(), vars.len(), |r, c| {
        let h = 1e-6 * big;
        let (mut up, mut down) = (o.state.clone(), o.state.clone());
        up[vars[c]] += h;
        down[vars[c]] -= h;
        (map(&up)[vars[r]] - map(&down)[vars[r]]) / (2.0 * h)
    });
    // The jump clamps the backlash at every switch: the return map forgets its state.
    let u = vars
        .iter()
        .position(|&j| names[j].starts_with('u'))
        .unwrap();
    assert!(cd.column(u).amax() < 1e-6, "{cd}");
    let scale = ex.jacobian.amax();
    let diff = (&ex.jacobian - &cd).amax();
    eprintln!(
        "exact DP vs central differences: {diff:.2e} of {scale:.2e}\n{}\n{cd}",
        ex.jacobian
    );
    assert!(diff < 1e-5 * scale.max(1.0), "{}\n{cd}", ex.jacobian);
    let eig = |m: &DMatrix<f64>| {
        let mut v: Vec<_> = m.complex_eigenvalues().iter().map(|z| z.norm()).collect();
        v.sort_by(|a, b| b.total_cmp(a));
        v
    };
    let (a, b) = (eig(&ex.jacobian), eig(&cd));
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 1e-5, "{a:?} vs {b:?}");
    }
    for (m, x) in o.multipliers.iter().zip(&a) {
        assert!((m.abs - x).abs() < 1e-8, "{m:?} vs {x}");
    }
}
