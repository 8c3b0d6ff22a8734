//! `dfstab linear`: the exact stable gains of each loop closed through its element's small-signal
//! linearisation, with every crossing of the imaginary axis (paper figure 8 for the paper's loop).

use std::collections::HashMap;

use anyhow::Result;
use dfstab::linear::{max_stable_a0, mu_intervals};
use rayon::prelude::*;

use crate::common::Format;
use crate::limits;
use crate::render::{self, Cell, LoopOutput};
use crate::resolve::{self, Defaults, Gains, LoopInputs, Work};

/// Linear stability (figure 8): the stable intervals of the gain path (a1 for vehicle loops) and
/// every gain where a closed-loop root crosses the imaginary axis.
///
/// Vehicle loops add the same intervals in mu = a0/a1 (1/s); the paper's (rigid) vehicle loop also
/// the largest a0 with any stable a1 for its (xi, wn). Defaults of the paper's flags: --xi 0.7,0.4
/// --wn 2,3,4,5 --a0 10,20,30,40,50 --beta-limit 90 (the loop is shown at a1 = 35 s).
///
/// With --delay there are infinitely many crossings: those with gain <= --gain-max are listed,
/// all below the frequency bound w_max printed with them (no crossing of a gain up to the bound
/// lies above it), and each interval's stability is a certified count of right-half-plane roots.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    inputs: LoopInputs,
    /// With --delay: the largest gain whose crossings are searched (default: 100 times the
    /// loop's gain, at least 100). The last stable interval may go on beyond it.
    #[arg(long, value_name = "GAIN", allow_hyphen_values = true)]
    gain_max: Option<f64>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

const DEFAULTS: Defaults = Defaults {
    a0: &[10.0, 20.0, 30.0, 40.0, 50.0],
    xi: &[0.7, 0.4],
    wn: &[2.0, 3.0, 4.0, 5.0],
    beta_limit_deg: &[90.0],
    a1: &[resolve::PAPER_A1],
};

/// The row fields of `linear` (docs/output.md).
fn header(vehicle: bool, paper: bool) -> Vec<&'static str> {
    let mut h = vec!["row", "gain_lo", "gain_hi", "w"];
    if vehicle {
        h.extend(["mu_lo", "mu_hi"]);
    }
    if paper {
        h.push("max_a0");
    }
    h
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    let loops = args.inputs.resolve(
        Gains::Swept,
        &DEFAULTS,
        &Work::new("linear", limits::POINTS, 500),
    )?;
    let first = &loops.items[0].lp;
    if args.gain_max.is_some() && first.delay() == 0.0 {
        anyhow::bail!(
            "--gain-max applies to a loop with a delay; without one every crossing is found exactly"
        );
    }
    let vehicle = first.a0.is_some();
    // max_a0 is the undelayed loop's.
    let paper = resolve::is_paper_loop(first) && first.delay() == 0.0;
    // The largest stable a0 depends on (vehicle, xi, wn) only: once per pair.
    let mut max_a0: HashMap<(u64, u64), Option<f64>> = HashMap::new();
    if paper {
        let plant = first
            .plant
            .as_ref()
            .map(|p| p.vehicle.plant())
            .transpose()?;
        let pairs: Vec<(f64, f64)> = loops
            .items
            .iter()
            .filter_map(|i| match i.lp.element.single() {
                Some(dfstab::nonlinearity::Element::Engine { xi, wn, .. }) => Some((xi, wn)),
                _ => None,
            })
            .collect();
        let mut distinct: Vec<(f64, f64)> = Vec::new();
        for p in pairs {
            if !distinct.contains(&p) {
                distinct.push(p);
            }
        }
        if let Some(plant) = plant {
            let found = distinct
                .par_iter()
                .map(|&(xi, wn)| max_stable_a0(&plant, xi, wn).map(|a| ((xi, wn), a)))
                .collect::<dfstab::Result<Vec<_>>>()?;
            for ((xi, wn), a) in found {
                max_a0.insert((xi.to_bits(), wn.to_bits()), a);
            }
        }
    }
    let outs = loops
        .items
        .par_iter()
        .map(|item| {
            let l = &item.lp;
            let k_max = args.gain_max.unwrap_or_else(|| l.default_gain_bound());
            let (g, w_max) = l.stable_gains_within(k_max)?;
            let mut out = LoopOutput::default();
            if let Some(w_max) = w_max {
                out.key(
                    "bound",
                    serde_json::json!({"gain_max": k_max, "w_max": w_max}),
                )?;
                out.notes.push(format!(
                    "delay {} s: every crossing with gain <= {k_max} (all below w_max = {w_max:.6} rad/s); the last interval may go on above it",
                    l.delay()
                ));
            }
            out.key("stable", &g.stable)?;
            out.key(
                "crossings",
                g.crossings
                    .iter()
                    .map(|c| serde_json::json!({"gain": c.a1, "w": c.w}))
                    .collect::<Vec<_>>(),
            )?;
            let mu = l.a0.map(|a0| mu_intervals(a0, &g.stable));
            if let Some(mu) = &mu {
                out.key("stable_mu", mu)?;
            }
            let top = match l.element.single() {
                Some(dfstab::nonlinearity::Element::Engine { xi, wn, .. }) if paper => {
                    max_a0.get(&(xi.to_bits(), wn.to_bits())).copied()
                }
                _ => None,
            };
            if let Some(a) = top {
                out.key("max_a0", a)?;
            }
            let tail = |row: &mut Vec<Cell>, mu_iv: Option<&dfstab::linear::Interval>| {
                if vehicle {
                    row.push(mu_iv.map_or(Cell::Empty, |m| Cell::Num(m.lo)));
                    row.push(
                        mu_iv.map_or(Cell::Empty, |m| Cell::Num(m.hi.unwrap_or(f64::INFINITY))),
                    );
                }
                if let Some(a) = top {
                    row.push(a.map_or(Cell::text("none"), Cell::Num));
                }
            };
            let n = g.stable.len();
            for (k, iv) in g.stable.iter().enumerate() {
                let mut row = vec![
                    Cell::text("stable"),
                    Cell::Num(iv.lo),
                    Cell::Num(iv.hi.unwrap_or(f64::INFINITY)),
                    Cell::Empty,
                ];
                // mu_intervals lists the intervals in the reverse order.
                tail(&mut row, mu.as_ref().map(|m| &m[n - 1 - k]));
                out.rows.push(row);
            }
            if g.stable.is_empty() {
                let mut row = vec![Cell::text("none"), Cell::Empty, Cell::Empty, Cell::Empty];
                tail(&mut row, None);
                out.rows.push(row);
            }
            for c in &g.crossings {
                let mut row = vec![
                    Cell::text("crossing"),
                    Cell::Num(c.a1),
                    Cell::Num(c.a1),
                    Cell::Num(c.w),
                ];
                tail(&mut row, None);
                out.rows.push(row);
            }
            Ok(out)
        })
        .collect::<Result<Vec<_>>>()?;
    render::print(args.format, &loops, &header(vehicle, paper), outs)
}
