//! `dfstab boundaries`: the nonlinear stability boundaries of each loop (figures 12-13 for the
//! paper's loop), traced by pseudo-arclength continuation of the limit cycles along the gain.

use anyhow::{bail, Result};
use dfstab::balance::{BranchEnd, ContinuationOptions};
use rayon::prelude::*;
use serde_json::Value;

use crate::common::Format;
use crate::render::{self, Cell, LoopOutput};
use crate::resolve::{self, Defaults, Gains, LoopInputs, Work};
use crate::{limits, progress};

/// Nonlinear stability boundaries (figures 12-13): limit-cycle amplitude against the gain.
///
/// For each loop, every branch of limit cycles with the gain in (0, a1-max], each point with its
/// frequency and stability. Branches end at the search box (for the paper's loop sigma <= 5,
/// 0.05 <= w <= 20 rad/s), at amplitude -> 0 on the linear boundary (`linear_crossings`), at a
/// jump of the describing function, or close. Defaults of the paper's flags: --xi 0.4
/// --a0 10,20,30,40,50 --wn 2,3,4,5 --beta-limit 90.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    inputs: LoopInputs,
    /// Largest gain (a1 in s for vehicle loops).
    #[arg(long = "a1-max", default_value_t = 80.0)]
    a1_max: f64,
    /// Add the exact branches beside the describing-function ones (the paper's loop only): exact
    /// periodic orbits of the nonlinear loop seeded on every describing-function branch (at
    /// a1 = 35 where it passes, else mid-branch) and continued in a1, with their stability from
    /// the Floquet multipliers, their bifurcations (fold, flip, Neimark-Sacker, grazing, symmetry
    /// breaking) and the describing function's relative error in sigma and w along them. With a
    /// delay (--delay or the loop file's) the orbits are those of the delayed loop, the history
    /// over [-delay, 0] in their state, each with its multiplier_accuracy.
    #[arg(long)]
    exact: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

const DEFAULTS: Defaults = Defaults {
    a0: &[10.0, 20.0, 30.0, 40.0, 50.0],
    xi: &[0.4],
    wn: &[2.0, 3.0, 4.0, 5.0],
    beta_limit_deg: &[90.0],
    a1: &[resolve::PAPER_A1],
};

/// The row fields of `boundaries` (docs/output.md): `unsettled` is the loop's count on every
/// describing-function row; `delayed`: the exact rows' multipliers' accuracy last.
fn header(engine: bool, exact: bool, delayed: bool) -> Vec<&'static str> {
    let mut h = vec!["branch", "gain", "amplitude"];
    if engine {
        h.push("sigma");
    }
    h.extend(["w", "stability", "df_branch"]);
    if exact {
        h.push("source");
    }
    h.extend(["unsettled", "amplitudes"]);
    if exact && delayed {
        h.push("multiplier_accuracy");
    }
    h
}

/// Every element's input amplitude at a point: the ring's or chain's ([`dfstab::balance::CurvePoint::amplitudes`]),
/// else the one element's `[amplitude]`.
fn amplitudes_of(p: &dfstab::balance::CurvePoint, scale: f64) -> Vec<f64> {
    if p.amplitudes.is_empty() {
        vec![p.sigma * scale]
    } else {
        p.amplitudes.clone()
    }
}

/// A branch end with its gain named `gain` (the library's `a1`).
pub fn end_json(e: &BranchEnd) -> Value {
    match *e {
        BranchEnd::Linear { a1 } => serde_json::json!({"kind": "linear", "gain": a1}),
        other => serde_json::to_value(other).unwrap_or(Value::Null),
    }
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    let loops = args.inputs.resolve(
        Gains::Swept,
        &DEFAULTS,
        &Work::new("boundaries", limits::CURVES, 100_000),
    )?;
    if args.exact && !resolve::is_paper_loop(&loops.items[0].lp) {
        bail!(
            "--exact works on the paper's loop only (the rigid vehicle with the engine, no modes \
             or filters), not on this loop"
        );
    }
    let opts = ContinuationOptions {
        a1_max: args.a1_max,
        ..ContinuationOptions::default()
    };
    let engine = loops.engine();
    let bar = progress::bar(loops.items.len() as u64, "loops", false);
    let traced = loops
        .items
        .par_iter()
        .map(|item| {
            let l = &item.lp;
            let traced = super::chain_cycles::boundaries(l, &opts)?;
            bar.inc(1);
            Ok(traced)
        })
        .collect::<dfstab::Result<Vec<_>>>()?;
    bar.finish_and_clear();
    let delayed = loops.items.iter().any(|item| item.lp.delay() > 0.0);
    let exact = if args.exact {
        let settings = dfstab::paper::exact::ExactSettings {
            a1_max: args.a1_max,
            ..Default::default()
        };
        // One curve a task (each sequential: the result does not depend on the threads).
        let bar = progress::bar(loops.items.len() as u64, "exact curves", false);
        let all = loops
            .items
            .par_iter()
            .zip(&traced)
            .map(|(item, (traced, _))| {
                // The loop itself: its vehicle, stop angle and delay (one source, shared with
                // Python's `Loop.boundaries(exact=True)`).
                let c = dfstab::paper::exact::exact_boundaries(
                    &item.lp,
                    &traced.branches,
                    &traced.linear_crossings,
                    &settings,
                )?;
                bar.inc(1);
                Ok(Some(c))
            })
            .collect::<Result<Vec<_>>>()?;
        bar.finish_and_clear();
        Some(all)
    } else {
        None
    };
    let mut outs = Vec::new();
    for (i, (traced, scale)) in traced.iter().enumerate() {
        let (branches, unsettled) = (&traced.branches, traced.unsettled);
        let mut out = LoopOutput::default();
        out.key("linear_crossings", &traced.linear_crossings)?;
        out.key("unsettled", unsettled)?;
        if unsettled > 0 {
            out.notes.push(format!(
                "unsettled: {unsettled} nodes of the search's table where the chain has no \
                 periodic steady state of the input's period (no describing function: a branch \
                 seeded only there is not traced)"
            ));
        }
        let json: Vec<Value> = branches
            .iter()
            .map(|b| {
                serde_json::json!({
                    "start": end_json(&b.start), "end": end_json(&b.end),
                    "points": b.points.iter().map(|p| {
                        let mut j = serde_json::json!({
                            "gain": p.a1, "amplitude": p.sigma * scale, "w": p.w,
                            "stability": p.stability, "branch": p.branch,
                            "amplitudes": amplitudes_of(p, *scale),
                        });
                        if engine {
                            j["sigma"] = p.sigma.into();
                        }
                        j
                    }).collect::<Vec<_>>(),
                })
            })
            .collect();
        out.key("branches", json)?;
        for (k, b) in branches.iter().enumerate() {
            for p in &b.points {
                let mut row = vec![Cell::Int(k), Cell::Num(p.a1), Cell::Num(p.sigma * scale)];
                if engine {
                    row.push(Cell::Num(p.sigma));
                }
                row.extend([
                    Cell::Num(p.w),
                    Cell::name(p.stability),
                    Cell::text(p.branch.to_string()),
                ]);
                if args.exact {
                    row.push(Cell::text("df"));
                }
                row.push(Cell::Int(unsettled));
                row.push(super::ring_cycles::amplitudes_cell(&amplitudes_of(
                    p, *scale,
                )));
                if args.exact && delayed {
                    row.push(Cell::Empty);
                }
                out.rows.push(row);
            }
        }
        if let Some(ex) = exact.as_ref().and_then(|e| e[i].as_ref()) {
            out.key("exact", exact_json(ex, *scale))?;
            for (k, b) in ex.branches.iter().enumerate() {
                for p in &b.branch.points {
                    let mut row = vec![
                        Cell::Int(k),
                        Cell::Num(p.gain),
                        Cell::Opt(p.sigma.map(|s| s * scale)),
                        Cell::Opt(p.sigma),
                        Cell::Num(p.orbit.w),
                        Cell::name(p.orbit.stability),
                        Cell::Empty,
                        Cell::text("exact"),
                        Cell::Empty,
                        Cell::Empty,
                    ];
                    if delayed {
                        row.push(Cell::Opt(p.orbit.multiplier_accuracy));
                    }
                    out.rows.push(row);
                }
            }
        }
        outs.push(out);
    }
    render::print(
        args.format,
        &loops,
        &header(engine, args.exact, delayed),
        outs,
    )
}

/// The JSON of one loop's exact curve: branches (points with `gain`, `amplitude`, `sigma`, `w`,
/// period, stability, spectral radius, events, and with a delay `multiplier_accuracy`; the
/// seed; the end; the describing function's error), bifurcations and failed seeds.
fn exact_json(c: &dfstab::paper::exact::ExactCurve, scale: f64) -> Value {
    serde_json::json!({
        "branches": c.branches.iter().map(|b| serde_json::json!({
            "seed": {"df_branch": b.seed.df_branch, "gain": b.seed.a1,
                     "df_amplitude": b.seed.df_sigma * scale, "df_sigma": b.seed.df_sigma,
                     "df_w": b.seed.df_w},
            "end": b.branch.end,
            "detail": b.branch.detail,
            "points": b.branch.points.iter().map(|p| {
                let mut j = serde_json::json!({
                    "gain": p.gain, "amplitude": p.sigma.map(|s| s * scale), "sigma": p.sigma,
                    "w": p.orbit.w, "period": p.orbit.period,
                    "stability": p.orbit.stability, "spectral_radius": p.orbit.spectral_radius,
                    "events": p.orbit.events,
                });
                if let Some(a) = p.orbit.multiplier_accuracy {
                    j["multiplier_accuracy"] = a.into();
                }
                j
            }).collect::<Vec<_>>(),
            "df_error": b.df_error,
        })).collect::<Vec<_>>(),
        "bifurcations": c.bifurcations.iter().map(|b| {
            let mut j = serde_json::json!({
                "kind": b.kind, "gain": b.point.gain, "sigma": b.point.sigma,
                "w": b.point.orbit.w, "branch": b.branch, "gain_bracket": b.gain_bracket,
            });
            if let Some(a) = b.point.orbit.multiplier_accuracy {
                j["multiplier_accuracy"] = a.into();
            }
            j
        }).collect::<Vec<_>>(),
        "failed_seeds": c.failed_seeds,
    })
}
