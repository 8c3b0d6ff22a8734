//! The loop report's section on a rate limit (issue 24 item 6): for a loop whose chain has a
//! rate limiter (the paper's vehicle with `[engine] rate_limit_deg_s`: the chain
//! `rate limit > engine`), how the limit moves the limit cycles, by describing function and
//! exactly.
//!
//! - The boundary branches `amplitude(k)` of the same loop without the rate limit (for the
//!   paper's vehicle, figure 12's curve of its `a0`, `wn`, `beta_l`), beside those of the loop
//!   with it (the report's own boundaries).
//! - At each gain of [`super::LoopReportParameters::rate_limit_gains`]: every harmonic-balance
//!   cycle without and with the limit, and the exact periodic orbit the loop with the limit
//!   settles on from its first stable predicted cycle (a run of
//!   [`crate::verify::LoopVerifySettings::t_end`] s from the linearised cycle, then Newton on
//!   the return map, [`crate::time::orbit::orbit_after_run`]), with harmonic balance's error
//!   against it (`predicted / exact - 1`).
//!
//! Amplitudes are of the chain's input `e` (for a vehicle, the command `beta_c`, rad).

use serde::Serialize;

use crate::balance::{Branch, ContinuationOptions, Stability};
use crate::error::{Error, Result};
use crate::feedback::{Loop, LoopCase};
use crate::nonlinearity::{Chain, Element, Stage};
use crate::time::orbit::{orbit_after_run, LoopOrbit, OrbitSettings};

use super::LoopReportParameters;

/// One harmonic-balance cycle of the section.
#[derive(Debug, Clone, Serialize)]
pub struct RateCycle {
    /// Amplitude of `e`, the chain's input units (rad for a vehicle's command).
    pub amplitude: f64,
    /// Frequency, rad/s.
    pub w: f64,
    /// Stability by harmonic balance.
    pub stability: Stability,
}

/// The comparison at one gain.
#[derive(Debug, Clone, Serialize)]
pub struct RateLimitPoint {
    /// The gain.
    pub gain: f64,
    /// Every harmonic-balance cycle of the loop without the rate limit, ascending in amplitude.
    pub without_limit: Vec<RateCycle>,
    /// Every harmonic-balance cycle of the loop with it.
    pub with_limit: Vec<RateCycle>,
    /// The exact periodic orbit of the loop with the limit, settled on from its first stable
    /// predicted cycle (`None` with the reason in [`Self::orbit_note`]).
    pub orbit: Option<LoopOrbit>,
    /// Why [`Self::orbit`] is absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orbit_note: Option<String>,
    /// The stable predicted cycle's amplitude over the exact orbit's, minus 1.
    pub amplitude_error: Option<f64>,
    /// The stable predicted cycle's frequency over the exact orbit's, minus 1.
    pub w_error: Option<f64>,
}

/// The section (see the module docs).
#[derive(Debug, Clone, Serialize)]
pub struct RateLimitSection {
    /// The rate limit, in the chain input's units per second (rad/s for a vehicle's command).
    pub rate: f64,
    /// The chain without the rate limit (`engine` for the paper's vehicle).
    pub without_kind: String,
    /// Boundary branches `amplitude(gain)` of the loop without the rate limit, by describing
    /// function (`sigma` in the same scale as the report's boundaries).
    pub without_limit: Vec<Branch>,
    /// Why [`Self::without_limit`] is empty, when its continuation failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub without_limit_note: Option<String>,
    /// The comparison at each gain of [`LoopReportParameters::rate_limit_gains`].
    pub points: Vec<RateLimitPoint>,
}

/// The rate limit of `chain` (its first rate limiter, input units per second) and the chain
/// without it; `None` for a ring, a chain without a rate limiter or a rate limiter alone.
pub fn without_rate_limit(chain: &Chain) -> Option<(f64, Chain)> {
    if chain.is_ring() {
        return None;
    }
    let i = chain
        .stages()
        .iter()
        .position(|s| matches!(s, Stage::Element(Element::RateLimit { .. })))?;
    let Stage::Element(Element::RateLimit { rate }) = chain.stages()[i] else {
        return None;
    };
    let mut rest = chain.stages().to_vec();
    rest.remove(i);
    Chain::new(rest).ok().map(|c| (rate, c))
}

/// The loop `l` without its rate limit (the vehicle's `rate_limit_deg_s` cleared too).
fn loop_without(l: &Loop, chain: Chain) -> Loop {
    let mut l0 = l.clone();
    l0.element = chain;
    if let Some(p) = &mut l0.plant {
        p.actuator.rate_limit_deg_s = None;
    }
    l0
}

fn cycles_of(case: &LoopCase, scale: f64) -> Vec<RateCycle> {
    case.limit_cycles
        .cycles
        .iter()
        .map(|c| RateCycle {
            amplitude: c.sigma * scale,
            w: c.w,
            stability: c.stability,
        })
        .collect()
}

fn point(l: &Loop, l0: &Loop, k: f64, par: &LoopReportParameters) -> Result<RateLimitPoint> {
    let (lk, l0k) = (l.with_gain(k), l0.with_gain(k));
    let without = super::chain::any_case(&l0k)?;
    let with = super::chain::any_case(&lk)?;
    let (s0, s1) = (super::chain::scale(&l0k)?, super::chain::scale(&lk)?);
    let with_limit = cycles_of(&with, s1);
    let stable = with
        .limit_cycles
        .cycles
        .iter()
        .find(|c| c.stability == Stability::Stable)
        .cloned();
    let (orbit, orbit_note) = match &stable {
        None => (
            None,
            Some("no stable predicted cycle with the limit".to_string()),
        ),
        Some(c) => {
            let r = lk.cycle_start(c.sigma, c.w).and_then(|x0| {
                let tl = lk.exact_loop()?;
                orbit_after_run(&tl, &x0, par.verify.t_end, &OrbitSettings::default())
            });
            match r {
                Ok(o) => (Some(o), None),
                Err(e @ (Error::NoConvergence { .. } | Error::Numerical { .. })) => {
                    (None, Some(e.to_string()))
                }
                Err(e) => return Err(e),
            }
        }
    };
    let (amplitude_error, w_error) = match (&stable, &orbit) {
        (Some(c), Some(o)) => (
            Some(c.sigma * s1 / o.amplitude - 1.0),
            Some(c.w / o.w - 1.0),
        ),
        _ => (None, None),
    };
    Ok(RateLimitPoint {
        gain: k,
        without_limit: cycles_of(&without, s0),
        with_limit,
        orbit,
        orbit_note,
        amplitude_error,
        w_error,
    })
}

/// The section of `l` (`None` when its nonlinearity has no rate limiter to take away, see
/// [`without_rate_limit`], or no gain is asked for).
///
/// # Errors
///
/// Those of harmonic balance with and without the limit, and of the runs other than a run
/// that settles on no orbit (noted in [`RateLimitPoint::orbit_note`]).
pub fn compute(l: &Loop, par: &LoopReportParameters) -> Result<Option<RateLimitSection>> {
    let Some((rate, chain)) = without_rate_limit(&l.element) else {
        return Ok(None);
    };
    if par.rate_limit_gains.is_empty() {
        return Ok(None);
    }
    for &k in &par.rate_limit_gains {
        crate::error::require_positive("rate_limit_gains", k)?;
    }
    let l0 = loop_without(l, chain);
    let opts = ContinuationOptions {
        a1_max: par.gain_max,
        ..Default::default()
    };
    let (without_limit, without_limit_note) = match super::chain::boundaries(&l0, &opts) {
        Ok((b, _)) => (b, None),
        Err(e) => (Vec::new(), Some(e.to_string())),
    };
    use rayon::prelude::*;
    let points = par
        .rate_limit_gains
        .par_iter()
        .map(|&k| point(l, &l0, k, par))
        .collect::<Result<Vec<_>>>()?;
    Ok(Some(RateLimitSection {
        rate,
        without_kind: l0.element.kind_name(),
        without_limit,
        without_limit_note,
        points,
    }))
}

/// The gains the section compares by default: the loop's gain and 1.4 times it (for the
/// README's rate-limited vehicle at `a1 = 25`, the README's `a1` = 25 and 35) when its
/// nonlinearity has a rate limiter to take away, else none.
pub fn default_gains(l: &Loop) -> Vec<f64> {
    let k = l.gain.value;
    if without_rate_limit(&l.element).is_some() && k > 0.0 {
        vec![k, 1.4 * k]
    } else {
        Vec::new()
    }
}
