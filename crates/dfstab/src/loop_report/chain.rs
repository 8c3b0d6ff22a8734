//! The loop report's general sections for a loop whose nonlinearity is a chain of several
//! stages (issue 24): the same analyses as for one element, through the chain's describing
//! function from its exact steady state ([`crate::time::chain::balance::ChainDf`]) and its own
//! harmonic balance ([`Loop::chain_case_in`], [`Loop::chain_boundaries`]), so that the report's
//! sections, figures and JSON keep one shape for every loop. A loop of one element never comes
//! here: it keeps its element's code, bit for bit.

use rayon::prelude::*;

use crate::balance::{Branch, ContinuationOptions, DfTable, LimitCycles};
use crate::error::Result;
use crate::feedback::{Loop, LoopCase};
use crate::time::chain::balance::ChainCase;

/// A chain's case as the report's [`LoopCase`]: the same cycles, candidates and verdict (each
/// element's amplitude is in the chain's own `limit-cycles` output).
pub(super) fn as_loop_case(c: ChainCase) -> LoopCase {
    LoopCase {
        gain: c.gain,
        linearly_stable: c.linearly_stable,
        limit_cycles: LimitCycles {
            cycles: c.cycles.into_iter().map(|c| c.cycle).collect(),
            candidates: c.candidates,
            unconverged: c.unconverged,
        },
        verdict: c.verdict,
    }
}

/// The chain loop's limit cycles at its gain and at every gain of `gains`, on one table of the
/// chain's describing function (it does not depend on the gain).
///
/// # Errors
///
/// Those of [`Loop::chain_describing`] and of the steady states.
pub(super) fn cases(l: &Loop, gains: &[f64]) -> Result<(LoopCase, Vec<LoopCase>)> {
    let (df, bx) = l.chain_describing()?;
    let table = DfTable::new(&df, bx)?;
    let case = as_loop_case(l.chain_case_in(&table)?);
    let sweep = gains
        .par_iter()
        .map(|&k| Ok(as_loop_case(l.with_gain(k).chain_case_in(&table)?)))
        .collect::<Result<Vec<_>>>()?;
    Ok((case, sweep))
}

/// The limit cycles of any loop at its gain: [`Loop::case`] on the loop's search box for one
/// element (the first branch of the engine, as `limit-cycles --loop`), the chain's case
/// ([`Loop::chain_case`]) for a chain.
///
/// # Errors
///
/// Those of harmonic balance.
pub(super) fn any_case(l: &Loop) -> Result<LoopCase> {
    if l.element.single().is_some() {
        l.case(l.search_box(), false)
    } else {
        Ok(as_loop_case(l.chain_case()?))
    }
}

/// The boundary branches of any loop: [`Loop::boundaries`] for one element (the first
/// branch of the engine), [`Loop::chain_boundaries`] for a chain.
///
/// # Errors
///
/// Those of the continuation.
pub(super) fn boundaries(l: &Loop, opts: &ContinuationOptions) -> Result<(Vec<Branch>, Vec<f64>)> {
    if l.element.single().is_some() {
        l.boundaries(opts, false)
    } else {
        let b = l.chain_boundaries(opts)?;
        Ok((b.branches, b.linear_crossings))
    }
}

/// The amplitude of `e` per unit of a cycle's `sigma` ([`crate::nonlinearity::Nonlinearity::beta_limit_rad`]).
///
/// # Errors
///
/// Those of [`Loop::describing`] and [`Loop::chain_describing`].
pub(super) fn scale(l: &Loop) -> Result<f64> {
    use crate::nonlinearity::Nonlinearity;
    if l.element.single().is_some() {
        Ok(l.describing(false)?.beta_limit_rad())
    } else {
        Ok(l.chain_describing()?.0.beta_limit_rad())
    }
}

/// Builds a chain loop's describing-function table once, before the report's analyses run in
/// parallel, so that its limit cycles, boundaries, margins, time-domain checks and rate-limit
/// section take it from the process's memo ([`crate::time::chain::balance`]) instead of each
/// building it at once. Nothing for one element or a ring; a table that fails is left to the
/// analyses, which report it as they would.
pub(super) fn warm_table(l: &Loop) {
    if l.ring.is_none() && l.element.single().is_none() {
        if let Ok((df, bx)) = l.chain_describing() {
            let _ = DfTable::new(&df, bx);
        }
    }
}
