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
///
/// With --delay the closed loop has infinitely many roots: at each gain, every root with
/// Re s >= --sigma-min, counted by the argument principle and found by Newton's method (each
/// with its last Newton step as its error, typically 1e-16 |s|), rightmost first; `branch` is
/// the root's rank at that gain, not a continuous branch.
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
    /// With --delay: the left edge of the region whose roots are listed, 1/s.
    #[arg(long, default_value_t = -2.0, allow_hyphen_values = true)]
    sigma_min: f64,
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
    if loops.items.iter().any(|i| i.lp.delay() > 0.0) {
        return delayed(args, &loops);
    }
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

/// The rightmost roots of each delayed loop's quasi-polynomial at each gain.
fn delayed(args: &Args, loops: &resolve::Loops) -> Result<()> {
    dfstab::error::require_finite("sigma-min", args.sigma_min)?;
    let n = args.points.max(1);
    let gains: Vec<f64> = (0..n)
        .map(|i| {
            if n == 1 {
                args.a1_max
            } else {
                args.a1_max * i as f64 / (n - 1) as f64
            }
        })
        .collect();
    let found = loops
        .items
        .par_iter()
        .map(|item| {
            let q = item.lp.delay_loop()?;
            gains
                .iter()
                .map(|&k| q.rightmost_roots(k, args.sigma_min))
                .collect::<dfstab::Result<Vec<_>>>()
        })
        .collect::<dfstab::Result<Vec<_>>>()?;
    let mut outs = Vec::new();
    for per in &found {
        let mut out = LoopOutput::default();
        let json: Vec<serde_json::Value> = per
            .iter()
            .map(|r| {
                serde_json::json!({
                    "gain": r.k,
                    "sigma_min": r.sigma_min,
                    "count": r.count,
                    "roots": r.roots.iter().map(|z| serde_json::json!({"re": z.s.re, "im": z.s.im, "error": z.error})).collect::<Vec<_>>(),
                })
            })
            .collect();
        out.key("rightmost", json)?;
        for r in per {
            for (i, z) in r.roots.iter().enumerate() {
                out.rows.push(vec![
                    Cell::Num(r.k),
                    Cell::Int(i),
                    Cell::Num(z.s.re),
                    Cell::Num(z.s.im),
                ]);
            }
        }
        outs.push(out);
    }
    render::print(args.format, loops, &HEADER, outs)
}
