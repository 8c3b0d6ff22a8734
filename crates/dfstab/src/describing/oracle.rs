//! The slow oracle: the describing function by event-driven numerical integration of the engine
//! ([`crate::hybrid`]), to test the closed form against.

use super::*;

/// The describing function by event-driven numerical integration ([`crate::hybrid::engine_steady_state`],
/// the slow oracle), branch by branch: for each attracting closed-form steady state (only the default
/// one unless `every_branch`), the integration is started on that orbit's state at `tau = 0`, so it
/// settles on the same branch; the fundamental of `gamma` comes from the integrated orbit. Unstable
/// orbits cannot be reached by integration and are not reported. The mode and branch label are the
/// closed form's, after checking that the integrated orbit meets the stops the same way (rest, touch
/// or none) and has the same symmetry (mean of `gamma` zero or not).
pub fn by_integration(
    xi: f64,
    omega_ratio: f64,
    sigma: f64,
    beta_limit_deg: f64,
    every_branch: bool,
) -> Result<Vec<DescribingFunction>> {
    use crate::hybrid::{engine_steady_state, ResponseKind, SteadyStateSettings};
    let bl = validate_beta_limit(beta_limit_deg)?;
    let p = EngineParams::new(xi, omega_ratio, sigma)?;
    let states = if every_branch {
        actuator::all_steady_states(&p)?
            .into_iter()
            .filter(SteadyState::attracting)
            .collect()
    } else {
        vec![actuator::steady_state(&p)?]
    };
    let settings = SteadyStateSettings::default();
    let mut out = Vec::with_capacity(states.len());
    for st in &states {
        let (x0, v0) = st.delta_and_rate(0.0);
        let orbit =
            engine_steady_state(xi, omega_ratio, sigma, bl.to_radians(), [x0, v0], &settings)?;
        let rests = st
            .events
            .iter()
            .any(|e| e.kind == crate::labels::EventKind::Arrive);
        let expect = match st.mode {
            SteadyKind::Linear => ResponseKind::NonImpacting,
            _ if rests => ResponseKind::Dwelling,
            _ => ResponseKind::Touching,
        };
        let same_symmetry = (orbit.gamma_mean.abs() < 1e-9) == st.symmetric;
        if orbit.kind != expect || !same_symmetry {
            return Err(crate::Error::Numerical {
                what: "describing function by integration",
                detail: format!(
                    "started on branch `{}` at xi = {xi}, omega-ratio = {omega_ratio}, sigma = {sigma}, \
                     the integration settled on a {:?} orbit (gamma mean {:e})",
                    st.branch, orbit.kind, orbit.gamma_mean
                ),
            });
        }
        let g = orbit.gamma_fundamental;
        let f = Complex64::from_polar(g.amplitude, g.phase);
        out.push(from_fundamental(st, bl, f));
    }
    Ok(out)
}
