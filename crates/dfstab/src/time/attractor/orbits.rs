//! The period-one orbits an attractor study finds: by Newton from the long run's section
//! points, and the one-sided branch by continuation from the symmetric orbit.

// Exact comparisons with the stop angle are intended.
#![allow(clippy::float_cmp)]

use super::{AttractorSettings, LongRun};
use crate::error::{require_positive, Error, Result};
use crate::feedback::Loop;
use crate::time::orbit::{find_orbit, LoopOrbit};

/// Whether two orbits are the same (amplitude, bias and period to 1e-6).
fn same(a: &LoopOrbit, b: &LoopOrbit) -> bool {
    let s = a.amplitude.max(b.amplitude);
    (a.amplitude - b.amplitude).abs() <= 1e-6 * s
        && (a.bias - b.bias).abs() <= 1e-6 * s
        && (a.period - b.period).abs() <= 1e-6 * a.period
}

/// Whether the section point `y` is within 1e-4 of the orbit's section state `x` (relative to
/// its largest entry).
fn near(x: &[f64], y: &[f64]) -> bool {
    let s = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    x.len() == y.len() && x.iter().zip(y).all(|(a, b)| (a - b).abs() <= 1e-4 * s)
}

/// The period-one orbits of `lp` that Newton reaches from up to 40 section points of `run`
/// (evenly spaced), split into symmetric ones and one-sided ones (each with its mirror image,
/// from the mirrored section point: a minimum of `e` of the mirror orbit, run on to its next
/// maximum). A loop with a delay: the delayed orbits ([`crate::time::delayed::orbit`], each
/// from the section point with its history held, as [`find_orbit`] takes one), a section point
/// already on a found orbit skipped.
///
/// # Errors
///
/// Integration failures of the mirror runs.
pub fn orbits_at(
    lp: &Loop,
    run: &LongRun,
    settings: &AttractorSettings,
) -> Result<(Vec<LoopOrbit>, Vec<LoopOrbit>)> {
    let tl = super::study_loop(lp)?;
    let os = settings.orbit();
    let n = run.returns.len();
    let mut sym: Vec<LoopOrbit> = Vec::new();
    let mut one: Vec<LoopOrbit> = Vec::new();
    let step = (n / 40).max(1);
    let delayed = tl.delay.is_some();
    for i in (0..n).step_by(step) {
        let y = &run.section_points[i];
        // A delayed orbit's search costs a Newton on the discretised history twice over: a
        // section point already on a found orbit (to 1e-4 of its largest state) is not tried.
        if delayed && sym.iter().chain(&one).any(|p| near(&p.state, y)) {
            continue;
        }
        let Ok(o) = find_orbit(&tl, y, run.returns[i].duration, &os) else {
            continue;
        };
        if sym.iter().chain(&one).any(|p| same(p, &o)) {
            continue;
        }
        if o.bias.abs() <= 1e-7 * o.amplitude {
            sym.push(o);
            continue;
        }
        let mirror: Vec<f64> = o.state.iter().map(|x| -x).collect();
        let m = crate::time::sim::simulate(
            &tl,
            &mirror,
            0.9 * o.period,
            &crate::time::sim::TimeSimSettings {
                tolerances: settings.tolerances,
                ..crate::time::sim::TimeSimSettings::default()
            },
        )?;
        let mo = m
            .crossings
            .first()
            .and_then(|c| find_orbit(&tl, &c.state, o.period, &os).ok());
        one.push(o);
        if let Some(mo) = mo {
            one.push(mo);
        }
    }
    Ok((sym, one))
}

/// The one-sided orbits of a symmetric loop, by continuation: the symmetric orbit `symmetric`
/// of `lp` continued in the gain towards `toward` ([`crate::time::continuation::continue_orbit`])
/// to its first symmetry breaking, the switch onto the one-sided branch born there
/// ([`crate::time::continuation::switch_branch`]) and that branch continued as far as it goes
/// (within the gain interval between `toward` and the loop's gain). The mirror image of every
/// orbit on it is an orbit too (the loop is symmetric): [`orbits_at`] finds both from a run.
///
/// # Errors
///
/// Those of the continuation; no symmetry breaking on the way ([`Error::NoConvergence`]).
pub fn one_sided_branch(
    lp: &Loop,
    symmetric: &LoopOrbit,
    toward: f64,
) -> Result<crate::time::continuation::Continuation> {
    use crate::time::continuation::{
        continue_orbit, switch_branch, BifurcationKind, ContinuationSettings,
    };
    require_positive("toward", toward.abs())?;
    let g = lp.gain.value;
    let s = ContinuationSettings {
        gain_min: g.min(toward),
        gain_max: g.max(toward),
        ..ContinuationSettings::default()
    };
    let c = continue_orbit(lp, symmetric, toward - g, &s)?;
    let Some(bf) = c
        .bifurcations
        .iter()
        .find(|b| b.kind == BifurcationKind::SymmetryBreaking)
    else {
        return Err(Error::NoConvergence {
            solver: "one-sided orbits",
            detail: format!(
                "no symmetry breaking on the symmetric branch between the gains {g} and {toward}"
            ),
        });
    };
    let mut out = switch_branch(lp, bf, &s)?;
    out.bifurcations.insert(0, bf.clone());
    Ok(out)
}
