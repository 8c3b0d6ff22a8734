//! [`super::verify_loop`] for a chain of several stages and for a ring (issue 24 item 3): the
//! predictions are the chain's harmonic-balance cycles ([`Loop::chain_case_in`], the chain's
//! describing function from its exact steady state) or the ring's ([`Loop::ring_case_in`]), and
//! each is checked as one element's is: a stable one run from its cycle's start (every stage's
//! state from its steady state under the cycle's sine, [`Loop::cycle_start`]), an unstable one
//! bisected for the basin threshold, both with the exact periodic orbit of the motion (the
//! chain's driver and its exact monodromy, [`crate::time::chain::orbit`]).

use super::Prediction;
use crate::balance::{DfTable, LimitCycle, Stability};
use crate::error::{Error, Result};
use crate::feedback::Loop;
use crate::nonlinearity::Nonlinearity;

/// Whether the loop's nonlinearity is a chain of several stages or a ring (not one element).
pub(super) fn is_chain(l: &Loop) -> bool {
    l.element.single().is_none()
}

/// The amplitude scale of the loop's predictions: `beta_l` in rad for an engine's `sigma`, else
/// 1 (a chain's or a ring's, [`Loop::chain_scale`]; one element's describing function's).
pub(super) fn scale(l: &Loop) -> Result<f64> {
    if is_chain(l) {
        Ok(l.chain_scale())
    } else {
        Ok(l.describing(false)?.beta_limit_rad())
    }
}

/// The predictions of a chain or ring loop at every gain of `gains` (cycles of indeterminate
/// stability skipped), in the order of the gains, then of ascending amplitude; `None` for a loop
/// of one element.
///
/// # Errors
///
/// A gain that is not finite ([`Error::InvalidParameter`]); the errors of the harmonic balance.
pub(super) fn predictions(l: &Loop, gains: &[f64]) -> Result<Option<Vec<Prediction>>> {
    if !is_chain(l) {
        return Ok(None);
    }
    let mut out = Vec::new();
    let mut push = |k: f64, c: &LimitCycle| {
        let stable = match c.stability {
            Stability::Stable => true,
            Stability::Unstable => false,
            Stability::Indeterminate => return,
        };
        out.push(Prediction {
            gain: k,
            sigma: c.sigma,
            w: c.w,
            stable,
            branch: Some(c.branch),
        });
    };
    for &k in gains {
        if !k.is_finite() {
            return Err(Error::invalid(&l.gain.name, k, "must be a finite number"));
        }
    }
    if l.ring.is_some() {
        let (df, bx) = l.ring_describing()?;
        let table = DfTable::new(&df, bx)?;
        for &k in gains {
            for c in l.with_gain(k).ring_case_in(&table)?.cycles {
                push(k, &c.cycle);
            }
        }
    } else {
        let (df, bx) = l.chain_describing()?;
        let table = DfTable::new(&df, bx)?;
        for &k in gains {
            for c in l.with_gain(k).chain_case_in(&table)?.cycles {
                push(k, &c.cycle);
            }
        }
    }
    Ok(Some(out))
}

/// The loop's boundary branches in its gain: the ring's ([`Loop::ring_boundaries`]), the
/// chain's ([`Loop::chain_boundaries`]) or the element's ([`Loop::boundaries`]).
///
/// # Errors
///
/// Those of the continuation.
pub(super) fn boundaries(
    l: &Loop,
    opts: &crate::balance::ContinuationOptions,
) -> Result<Vec<crate::balance::Branch>> {
    if l.ring.is_some() {
        return Ok(l.ring_boundaries(opts)?.branches);
    }
    if is_chain(l) {
        return Ok(l.chain_boundaries(opts)?.branches);
    }
    Ok(l.boundaries(opts, false)?.0)
}
