//! `dfstab root-locus`: the closed-loop roots of each loop's linearisation as the gain varies.

use anyhow::Result;
use dfstab::linear::root_locus_affine;
use rayon::prelude::*;

use crate::common::Format;
use crate::limits;
use crate::render::{self, complex, Cell, LoopOutput};
use crate::resolve::{self, Defaults, Gains, LoopInputs, Work};

/// Closed-loop roots of the loop closed through the element's small-signal linearisation, on
/// `--points` gains from 0 to `--a1-max` (a1 for vehicle loops), matched into continuous branches.
/// Defaults of the paper's flags: --a0 20 --xi 0.4 --wn 2 --beta-limit 90.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    inputs: LoopInputs,
    /// Largest gain (a1 in s for vehicle loops).
    #[arg(long, default_value_t = 100.0, allow_hyphen_values = true)]
    a1_max: f64,
    /// Number of gains from 0 to a1-max.
    #[arg(long, default_value_t = 201)]
    points: usize,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

const DEFAULTS: Defaults = Defaults::worked(&[resolve::PAPER_A1]);

const HEADER: [&str; 4] = ["gain", "branch", "re", "im"];

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    dfstab::error::require_positive("a1-max", args.a1_max)?;
    let points = args.points as u128;
    let loops = args.inputs.resolve(
        Gains::Swept,
        &DEFAULTS,
        &Work::new("root-locus", limits::POINTS, 1_000).each(points),
    )?;
    let loci = loops
        .items
        .par_iter()
        .map(|item| {
            let (p0, p1) = item.lp.char_poly_parts()?;
            root_locus_affine(&p0, &p1, args.a1_max, args.points)
        })
        .collect::<dfstab::Result<Vec<_>>>()?;
    let mut outs = Vec::new();
    for rl in &loci {
        let mut out = LoopOutput::default();
        let branches: Vec<Vec<serde_json::Value>> = rl
            .branches
            .iter()
            .map(|b| {
                b.iter()
                    .zip(&rl.gains)
                    .map(|(z, k)| serde_json::json!({"gain": k, "re": z.re, "im": z.im}))
                    .collect()
            })
            .collect();
        out.key("branches", branches)?;
        out.key(
            "start",
            rl.start.iter().map(|z| complex(*z)).collect::<Vec<_>>(),
        )?;
        out.key(
            "end",
            rl.end.iter().map(|z| complex(*z)).collect::<Vec<_>>(),
        )?;
        for (i, k) in rl.gains.iter().enumerate() {
            for (r, b) in rl.branches.iter().enumerate() {
                out.rows.push(vec![
                    Cell::Num(*k),
                    Cell::Int(r),
                    Cell::Num(b[i].re),
                    Cell::Num(b[i].im),
                ]);
            }
        }
        outs.push(out);
    }
    render::print(args.format, &loops, &HEADER, outs)
}
