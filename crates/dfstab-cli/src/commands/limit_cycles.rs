//! `dfstab limit-cycles`: every limit cycle of `1 + N L = 0` of each loop at each gain (eqs.
//! (27)-(28), figure 10 for the paper's loop), its stability and the figure-11 verdict.

use anyhow::Result;
use dfstab::balance::{DfTable, LimitCycleRow, Verdict, VerdictRow};
use dfstab::feedback::ElementDf;
use dfstab::nonlinearity::Nonlinearity;
use rayon::prelude::*;

use crate::common::{Format, NumList};
use crate::render::{self, Cell, LoopOutput};
use crate::resolve::{Defaults, Gains, LoopInputs, Work};
use crate::{limits, progress};

/// Limit cycles of 1 + N L = 0 (eqs. 27-28): amplitude, frequency, stability, verdict.
///
/// The paper's loop searches sigma in [0.01, 5] and w in [0.05, 20] rad/s on the default
/// (attracting) branch of the engine's describing function, plus coexisting branches met at the
/// roots; other loops search a box fitted to the element and L(s). `stability` is the sign of the
/// harmonic-balance Jacobian (stable: larger amplitudes decay); `harmonic_ratio` is the largest
/// higher harmonic of the element's output passed through L relative to the fundamental (filter
/// hypothesis). Defaults of the paper's flags: --a0 20 --a1 12,35 --xi 0.4 --wn 2 --beta-limit 90.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    inputs: LoopInputs,
    /// Rate gain(s) a1, s (the gains analysed; vehicle loops); a list `a,b,c` or
    /// `start:stop:step`.
    #[arg(long, value_name = "LIST")]
    a1: Option<NumList>,
    /// Search every coexisting describing-function branch (every periodic steady state of the
    /// engine, attracting or not: multi-impact, asymmetric, unstable ones too). Without it the
    /// default attracting branch is searched, plus the dwell and touching branches that coexist
    /// with the linear response just below grazing (the jump band). Slower (about 0.3 ms per value
    /// of N instead of a few microseconds).
    #[arg(long)]
    all_branches: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

const DEFAULTS: Defaults = Defaults::worked(&[12.0, 35.0]);

/// The columns after `gain linearly_stable verdict`, one per field of [`LimitCycleRow`] shown
/// (docs/output.md): its name, whether only engine loops have it, and its cell. A case without
/// cycles has an empty cell in each: the header and every row follow from this one list.
type CycleColumn = (&'static str, bool, fn(&LimitCycleRow) -> Cell);
const CYCLE_COLUMNS: [CycleColumn; 10] = [
    ("amplitude", false, |l| Cell::Num(l.amplitude)),
    ("sigma", true, |l| Cell::Opt(l.sigma)),
    ("w", false, |l| Cell::Num(l.w)),
    ("beta0_deg", true, |l| Cell::Opt(l.beta0_deg)),
    ("stability", false, |l| Cell::name(l.stability)),
    ("branch", false, |l| Cell::text(l.branch.to_string())),
    ("residual", false, |l| Cell::Num(l.residual)),
    ("harmonic_ratio", false, |l| Cell::Opt(l.harmonic_ratio)),
    ("bias", false, |l| Cell::Num(l.bias)),
    ("amplitudes", false, |l| {
        super::ring_cycles::amplitudes_cell(&l.amplitudes)
    }),
];

/// The cycle columns of a loop with (`engine`) or without the engine.
fn cycle_columns(engine: bool) -> impl Iterator<Item = &'static CycleColumn> {
    CYCLE_COLUMNS.iter().filter(move |c| engine || !c.1)
}

/// The row fields of `limit-cycles` (docs/output.md).
fn header(engine: bool) -> Vec<&'static str> {
    let mut h = vec!["gain", "linearly_stable", "verdict", "unsettled"];
    h.extend(cycle_columns(engine).map(|c| c.0));
    h
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    let loops = args.inputs.resolve(
        Gains::Listed {
            a1: args.a1.as_ref(),
        },
        &DEFAULTS,
        &Work::new("limit-cycles", limits::SLOW_POINTS, 1_000),
    )?;
    let engine = loops.engine();
    if loops.items.iter().any(|i| i.lp.ring.is_some()) {
        let outs = super::ring_cycles::outputs(&loops, engine)?;
        return render::print(args.format, &loops, &header(engine), outs);
    }
    if loops
        .items
        .iter()
        .any(|i| super::chain_cycles::is_chain(&i.lp))
    {
        let outs = super::chain_cycles::outputs(&loops, engine)?;
        return render::print(args.format, &loops, &header(engine), outs);
    }
    // One describing-function table per distinct (element, search box): it does not depend on
    // the gain or on a0.
    let mut keys: Vec<(dfstab::nonlinearity::Chain, dfstab::balance::SearchBox)> = Vec::new();
    let mut which = Vec::with_capacity(loops.items.len());
    for item in &loops.items {
        let k = (item.lp.element.clone(), item.lp.search_box());
        let i = keys.iter().position(|x| *x == k).unwrap_or_else(|| {
            keys.push(k);
            keys.len() - 1
        });
        which.push(i);
    }
    if args.all_branches {
        for (e, bx) in &keys {
            if let Some(dfstab::nonlinearity::Element::Engine { wn, .. }) = e.single() {
                dfstab::limits::check_every_branch(
                    wn,
                    bx.n_sigma,
                    bx.n_w,
                    bx.w_min,
                    bx.w_max,
                    limits::forced(),
                )
                .map_err(|e| anyhow::anyhow!("{e} (--force runs it anyway)"))?;
            }
        }
    }
    let dfs = keys
        .iter()
        .map(|(e, _)| ElementDf::new(e.element("harmonic balance")?, args.all_branches))
        .collect::<dfstab::Result<Vec<_>>>()?;
    let tables = dfs
        .par_iter()
        .zip(&keys)
        .map(|(df, (_, bx))| DfTable::new(df, *bx))
        .collect::<dfstab::Result<Vec<_>>>()?;
    let jobs: Vec<(usize, f64)> = (0..loops.items.len())
        .flat_map(|i| loops.gains.iter().map(move |&k| (i, k)))
        .collect();
    let bar = progress::bar(jobs.len() as u64, "cases", false);
    let cases = jobs
        .par_iter()
        .map(|&(i, k)| {
            let c = loops.items[i].lp.with_gain(k).case_in(&tables[which[i]]);
            bar.inc(1);
            c
        })
        .collect::<dfstab::Result<Vec<_>>>()?;
    bar.finish_and_clear();
    let per_loop = loops.gains.len();
    let outs = loops
        .items
        .iter()
        .zip(cases.chunks(per_loop.max(1)))
        .zip(&which)
        .map(|((_, cs), &t)| {
            let scale = dfs[t].beta_limit_rad();
            let cases = cs.iter().map(|c| {
                let rows = c.limit_cycles.cycles.iter();
                let rows = rows.map(|l| LimitCycleRow::of(l, scale, engine));
                // A single element's describing function is a closed form: every node has one.
                (c.gain, c.linearly_stable, &c.verdict, 0, rows.collect())
            });
            loop_output(cases, scale, engine)
        })
        .collect::<Result<Vec<_>>>()?;
    render::print(args.format, &loops, &header(engine), outs)
}

/// One case as reported: the gain, the linear verdict, the figure-11 verdict, the table's nodes
/// without a periodic steady state (`unsettled`: a chain's, 0 for closed forms) and the rows.
pub(super) type CaseRows<'a> = (f64, Option<bool>, &'a Verdict, usize, Vec<LimitCycleRow>);

/// The output of one loop's cases (`scale` and `engine` as in [`VerdictRow::of`]).
pub(super) fn loop_output<'a>(
    cases: impl Iterator<Item = CaseRows<'a>>,
    scale: f64,
    engine: bool,
) -> Result<LoopOutput> {
    let mut out = LoopOutput::default();
    let mut json = Vec::new();
    for (gain, linearly_stable, verdict, unsettled, cycles) in cases {
        let verdict = VerdictRow::of(verdict, scale, engine);
        json.push(serde_json::json!({
            "gain": gain, "linearly_stable": linearly_stable,
            "verdict": verdict, "unsettled": unsettled, "limit_cycles": &cycles,
        }));
        let lin = linearly_stable.map_or(Cell::text("undefined"), Cell::Bool);
        let verdict = Cell::name(verdict.kind);
        let head = || {
            vec![
                Cell::Num(gain),
                lin.clone(),
                verdict.clone(),
                Cell::Int(unsettled),
            ]
        };
        if cycles.is_empty() {
            let mut row = head();
            row.extend(cycle_columns(engine).map(|_| Cell::Empty));
            out.rows.push(row);
        }
        for l in &cycles {
            let mut row = head();
            row.extend(cycle_columns(engine).map(|col| (col.2)(l)));
            out.rows.push(row);
        }
    }
    out.key("cases", json)?;
    Ok(out)
}
