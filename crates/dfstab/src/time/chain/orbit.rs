//! Exact periodic orbits of a chain loop (issue 24 item 3): the chain's side of
//! [`crate::time::orbit`].
//!
//! The orbit search is the single element's, unchanged: Newton on the Poincaré return map
//! (`e' = 0` falling), whose runs go through the chain's driver (`driver.rs`), with the
//! exact derivative of [`crate::time::monodromy`] taking the chain's fields, Jacobians and
//! events from `monodromy.rs`. What belongs to the chain is here: the Newton variables
//! (every continuous state of every stage, not a relay's level), the modes a section point
//! starts in, and every element's input amplitude over the orbit ([`element_amplitudes`]), the
//! `amplitudes` that `limit-cycles` reports for a chain's harmonic-balance cycles.
//!
//! A ring ([`crate::nonlinearity::ring`]) runs as its chain `P_0 > G_0 > ... > P_{m-1}` closed by
//! `k G_{m-1}`, so its orbits are found the same way; its state holds every link's states but
//! the closing one's.

use super::{ChainModes, Kind};
use crate::error::Result;
use crate::feedback::Loop;
use crate::hybrid::Control;
use crate::ode::DenseStep;
use crate::time::continuation::{BranchPoint, Continuation, ContinuationParameter};
use crate::time::element::{ElementMode, Model, Runner};
use crate::time::orbit::{return_map_for, JacobianMethod, LoopOrbit, OrbitSettings};
use crate::time::{dispatch, TimeLoop};

/// The Newton variables of a chain loop: every active state but a relay's level (a discrete
/// state, held as it is at the guess); `None` for a single element.
pub(crate) fn variables<const N: usize>(model: &Model<N>) -> Option<Vec<usize>> {
    let Some(Ok(c)) = &model.chain else {
        return None;
    };
    let levels: Vec<usize> = c
        .stages
        .iter()
        .filter_map(|k| match k {
            Kind::Hysteresis { slot, .. } => Some(*slot),
            _ => None,
        })
        .collect();
    Some(model.active().filter(|i| !levels.contains(i)).collect())
}

/// The modes a chain loop starts in at `y` (the chain's rules, [`super::stages`]); `None` for a
/// single element.
pub(crate) fn start_mode<const N: usize>(
    model: &Model<N>,
    y: &mut [f64; N],
) -> Option<Result<ElementMode>> {
    start_mode_fed(model, y, super::stages::Feed::Own)
}

/// [`start_mode`] with the chain's first stage fed by `feed` (the loop's own `e`, or the
/// delayed input: [`super::delayed::start_mode`]).
pub(crate) fn start_mode_fed<const N: usize>(
    model: &Model<N>,
    y: &mut [f64; N],
    feed: super::stages::Feed,
) -> Option<Result<ElementMode>> {
    match model.chain_model() {
        Ok(Some(c)) => Some(c.initial(model, y, feed).map(ElementMode::Chain)),
        Ok(None) => None,
        Err(e) => Some(Err(e)),
    }
}

/// Gauss–Legendre nodes per recorded piece of the amplitudes' quadrature: the pieces are single
/// steps of the seventh-order dense output (or their parts between events), over which every
/// stage input is a polynomial of that degree in `t` times an affine map, and the fundamental's
/// weights `cos`, `sin` vary by at most `w h <= 0.25 w`; 8 nodes integrate them to rounding.
const NODES: usize = 8;

/// The fundamental amplitude of every element's input over the orbit `orbit` of `lp`, from the
/// first (the chain's input `e`), in each element's input units: the quantity `limit-cycles`
/// reports as `amplitudes` for a chain. One period is integrated from the orbit's section point
/// through the chain's driver, and each element's input `v_i` is projected onto `cos w t` and
/// `sin w t` by Gauss–Legendre quadrature on every piece (`NODES`). A loop of one element gives
/// `[orbit.amplitude]`.
///
/// # Errors
///
/// A state of the wrong length ([`crate::Error::InvalidParameter`]); a failed run.
pub fn element_amplitudes(
    lp: &TimeLoop,
    orbit: &LoopOrbit,
    settings: &OrbitSettings,
) -> Result<Vec<f64>> {
    if lp.chain.is_none() {
        return Ok(vec![orbit.amplitude]);
    }
    dispatch!(
        lp.integration_order(),
        amplitudes_n(lp, &orbit.state, orbit.period, settings)
    )
}

/// Fills [`BranchPoint::amplitudes`] of every point of `c` (and of its bifurcations), a
/// continuation of `l` in `parameter`: [`element_amplitudes`] of each orbit on the loop at that
/// point's value of the parameter (its gain, or its delay).
///
/// # Errors
///
/// Those of [`Loop::with_delay`], [`Loop::simulation_loop`] and [`element_amplitudes`].
pub fn fill_amplitudes(
    l: &Loop,
    parameter: ContinuationParameter,
    c: &mut Continuation,
    settings: &OrbitSettings,
) -> Result<()> {
    use rayon::prelude::*;
    let fill = |p: &mut BranchPoint| -> Result<()> {
        let lp = match parameter {
            ContinuationParameter::Gain => l.with_gain(p.gain),
            ContinuationParameter::Delay => l.with_delay(p.gain)?,
        };
        p.amplitudes = element_amplitudes(&lp.simulation_loop()?, &p.orbit, settings)?;
        Ok(())
    };
    c.branches
        .par_iter_mut()
        .flat_map(|b| b.points.par_iter_mut())
        .try_for_each(fill)?;
    c.bifurcations
        .par_iter_mut()
        .try_for_each(|b| fill(&mut b.point))
}

pub(crate) fn amplitudes_n<const N: usize>(
    lp: &TimeLoop,
    state: &[f64],
    period: f64,
    settings: &OrbitSettings,
) -> Result<Vec<f64>> {
    let model = Model::<N>::new(lp);
    let y0 = crate::time::sim::start_state(&model, lp, state)?;
    let Some(Ok(c)) = &model.chain else {
        return Ok(Vec::new());
    };
    // The return map's own integration settings.
    let hs = return_map_for(&model, period, settings, JacobianMethod::FiniteDifferences).hs;
    let (x, wq) = crate::quadrature::gauss_legendre(NODES)?;
    let w = std::f64::consts::TAU / period;
    let len = c.stages.len();
    let mut sums = vec![(0.0f64, 0.0f64); len];
    // With a delay, the orbit's history is found again with it (the delayed orbit from its
    // section point), and the period run from both.
    let delayed = match lp.delay {
        Some(_) => Some(crate::time::delayed::orbit::find_delayed_orbit(
            lp, state, period, settings,
        )?),
        None => None,
    };
    let period = delayed.as_ref().map_or(period, |d| d.orbit.period);
    let mut add = |t0: f64, t1: f64, m: &ChainModes, step: &DenseStep<N>| {
        let (mid, half) = (0.5 * (t0 + t1), 0.5 * (t1 - t0));
        for (xi, wi) in x.iter().zip(&wq) {
            let t = mid + half * xi;
            let y = step.eval(t);
            let v = c.values(m, &y, c.input(&model, &y));
            let (s, co) = (w * t).sin_cos();
            for (acc, vi) in sums.iter_mut().zip(&v[..len]) {
                acc.0 += wi * half * vi * co;
                acc.1 += wi * half * vi * s;
            }
        }
    };
    let observe = |seg: &crate::time::element::Seg<N>| {
        if let ElementMode::Chain(m) = seg.mode {
            let t1 = seg.t1.min(period);
            if t1 > seg.t0 {
                add(seg.t0, t1, &m, seg.step);
            }
        }
        Control::Continue
    };
    match &delayed {
        Some(d) => crate::time::delayed::orbit::run_period(&model, d, settings, observe)?,
        None => {
            Runner::new(&model, 0.0, y0, hs)?.run(period, observe)?;
        }
    }
    Ok(c.stages
        .iter()
        .zip(&sums)
        .filter(|(k, _)| !matches!(k, Kind::Linear { .. }))
        .map(|(_, (a, b))| 2.0 / period * a.hypot(*b))
        .collect())
}
