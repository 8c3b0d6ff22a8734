//! `dfstab limit-cycles` and `dfstab boundaries` for loops whose nonlinearity is a chain of
//! several stages (issue 24 item 1): harmonic balance on the chain's describing function from its
//! exact steady state ([`dfstab::time::chain::balance`]), in the commands' one schema, with every
//! element's input amplitude in `amplitudes`.

use anyhow::Result;
use dfstab::balance::LimitCycleRow;
use dfstab::feedback::Loop;
use dfstab::nonlinearity::Nonlinearity;
use dfstab::ring::CyclesBoundaries;

use crate::render::LoopOutput;
use crate::resolve::Loops;

/// Whether the loop's nonlinearity is a chain of several stages (not a ring's): its harmonic
/// balance runs here. A single element keeps its closed forms.
pub(super) fn is_chain(l: &Loop) -> bool {
    l.ring.is_none() && l.element.single().is_none()
}

/// Every loop's `limit-cycles` output: the chain's describing function tabulated once per loop
/// (it does not depend on the gain), the cases at every gain in parallel. In a list that mixes
/// chains and single elements, a single element runs as a chain of one (its time domain's
/// steady state, not its closed form).
pub(super) fn outputs(loops: &Loops, engine: bool) -> Result<Vec<LoopOutput>> {
    super::ring_cycles::tabulated_outputs(
        loops,
        engine,
        Loop::chain_describing,
        |l, t| l.chain_case_in(t),
        |c, scale| {
            let rows = c.cycles.iter().map(|r| LimitCycleRow {
                amplitudes: r.amplitudes.clone(),
                ..LimitCycleRow::of(&r.cycle, scale, engine)
            });
            (
                c.gain,
                c.linearly_stable,
                &c.verdict,
                c.unsettled,
                rows.collect(),
            )
        },
    )
}

/// A loop's boundary branches, linear crossings and unsettled nodes, and its amplitude scale:
/// the ring's continuation and rule for a ring of several nonlinear blocks
/// ([`Loop::ring_boundaries`]), the chain's for a chain ([`Loop::chain_boundaries`]), else the
/// element's ([`Loop::boundaries`], no unsettled node: its describing function is a closed form).
pub(super) fn boundaries(
    l: &Loop,
    opts: &dfstab::balance::ContinuationOptions,
) -> dfstab::Result<(CyclesBoundaries, f64)> {
    if l.ring.is_some() {
        return Ok((
            l.ring_boundaries(opts)?,
            l.ring_describing()?.0.beta_limit_rad(),
        ));
    }
    if is_chain(l) {
        return Ok((
            l.chain_boundaries(opts)?,
            l.chain_describing()?.0.beta_limit_rad(),
        ));
    }
    let (branches, linear_crossings) = l.boundaries(opts, false)?;
    let b = CyclesBoundaries {
        branches,
        linear_crossings,
        unsettled: 0,
    };
    Ok((b, l.describing(false)?.beta_limit_rad()))
}
