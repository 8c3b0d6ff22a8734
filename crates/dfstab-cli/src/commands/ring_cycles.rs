//! `dfstab limit-cycles` for rings of several nonlinear blocks (issue 24 item 2): the ring's
//! harmonic balance ([`dfstab::ring`]) at each gain, in the command's one schema, with every
//! element's amplitude in `amplitudes`.

use anyhow::Result;
use dfstab::balance::{DfTable, LimitCycleRow, SearchBox};
use dfstab::feedback::Loop;
use dfstab::nonlinearity::Nonlinearity;
use rayon::prelude::*;

use crate::render::{Cell, LoopOutput};
use crate::resolve::Loops;

use super::limit_cycles::CaseRows;

/// The `amplitudes` cell: every element's input amplitude, `;`-separated (shortest round-trip
/// form).
pub(super) fn amplitudes_cell(a: &[f64]) -> Cell {
    Cell::text(
        a.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(";"),
    )
}

/// Every loop's output from a describing function that does not depend on the gain (a ring's,
/// a chain's): `describe` tabulates it once per loop, `case` balances every gain on that table
/// in parallel, `rows` gives a case's parts in the command's one schema (every element's input
/// amplitude in `amplitudes`).
pub(super) fn tabulated_outputs<D: Nonlinearity + Sync, C: Send>(
    loops: &Loops,
    engine: bool,
    describe: impl Fn(&Loop) -> dfstab::Result<(D, SearchBox)>,
    case: impl Fn(&Loop, &DfTable<'_, D>) -> dfstab::Result<C> + Sync,
    rows: impl Fn(&C, f64) -> CaseRows<'_>,
) -> Result<Vec<LoopOutput>> {
    let mut outs = Vec::with_capacity(loops.items.len());
    for item in &loops.items {
        let (df, bx) = describe(&item.lp)?;
        let table = DfTable::new(&df, bx)?;
        let cases = loops
            .gains
            .par_iter()
            .map(|&k| case(&item.lp.with_gain(k), &table))
            .collect::<dfstab::Result<Vec<_>>>()?;
        let scale = df.beta_limit_rad();
        outs.push(super::limit_cycles::loop_output(
            cases.iter().map(|c| rows(c, scale)),
            scale,
            engine,
        )?);
    }
    Ok(outs)
}

/// Every loop's output (rings and, should a list mix them, none else: a loop that is not a ring
/// is refused by [`dfstab::feedback::Loop::ring_of`], naming `block`).
pub(super) fn outputs(loops: &Loops, engine: bool) -> Result<Vec<LoopOutput>> {
    tabulated_outputs(
        loops,
        engine,
        Loop::ring_describing,
        |l, t| l.ring_case_in(t),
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
