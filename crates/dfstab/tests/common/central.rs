//! The derivative of a loop's Poincaré return map by central differences of the public return
//! map: the test oracle of the exact monodromy (tests/continuation.rs, tests/chain_orbit*.rs).

use dfstab::time::orbit::{return_map, JacobianMethod, LoopOrbit, OrbitSettings};
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::time::TimeLoop;

/// The derivative of the return map of `lp` at the section point `y` by central differences
/// of the public return map (the test oracle of the exact one): column `j` from the map at
/// `y +- h_j e_j`, `h_j = step` times the largest `|y_j|` over one period of the orbit (at least
/// 1e-9 of the largest), one-sided into the admissible set for the engine's two states when it
/// rests on a stop. Every state entry is a Newton variable of the loops checked here (no
/// hysteresis level).
pub fn central_differences(
    lp: &TimeLoop,
    orbit: &LoopOrbit,
    s: &OrbitSettings,
    step: f64,
) -> nalgebra::DMatrix<f64> {
    let y = &orbit.state;
    let k = y.len();
    let run = simulate(
        lp,
        y,
        orbit.period,
        &TimeSimSettings {
            sample_dt: Some(orbit.period / 200.0),
            ..TimeSimSettings::default()
        },
    )
    .unwrap();
    let range: Vec<f64> = (0..k)
        .map(|j| {
            run.history
                .iter()
                .fold(0.0f64, |m, h| m.max(h.state[j].abs()))
        })
        .collect();
    let big = range.iter().fold(0.0f64, |m, &r| m.max(r));
    let map = |v: &[f64]| {
        return_map(lp, v, orbit.period, s, JacobianMethod::FiniteDifferences)
            .unwrap()
            .end
    };
    let beta = lp.order();
    // On a stop the engine's angle is the stop angle exactly (the drivers clamp it there).
    #[allow(clippy::float_cmp)]
    let on_stop = lp.beta_limit().is_some_and(|bl| y[beta].abs() == bl);
    nalgebra::DMatrix::from_columns(
        &(0..k)
            .map(|j| {
                let mut h = step * range[j].max(1e-9 * big);
                let one_sided = on_stop && (j == beta || j == beta + 1);
                if one_sided {
                    h = -h.copysign(y[beta]);
                }
                let mut up = y.clone();
                up[j] += h;
                let pu = map(&up);
                let mut down = y.clone();
                if !one_sided {
                    down[j] -= h;
                }
                let pd = map(&down);
                let width = if one_sided { h } else { 2.0 * h };
                nalgebra::DVector::from_iterator(k, (0..k).map(|i| (pu[i] - pd[i]) / width))
            })
            .collect::<Vec<_>>(),
    )
}
