//! `dfstab gain-phase`: `|L(jw)|` and phase of each loop's linear part at each gain (paper figure
//! 9, `G = (a0 + a1 s) A/C`, for the paper's loop), and the margins of the loop closed through the
//! element's small-signal linearisation.

use anyhow::Result;
use dfstab::linear::{gain_phase, is_hurwitz, log_grid, margins_of, Margins};
use rayon::prelude::*;

use crate::common::{Format, NumList};
use crate::limits;
use crate::render::{self, Cell, LoopOutput};
use crate::resolve::{Defaults, Gains, LoopInputs, Work};

/// Gain-phase data of L(jw) (figure 9) and the margins of the linear loop Nlin(s) L(s) (the
/// engine's E(s) G(s) for the paper's loop; none for relays, which have no small-signal gain).
/// Defaults of the paper's flags: --a0 20 --a1 12,35 --xi 0.4 --wn 2 --beta-limit 90.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    inputs: LoopInputs,
    /// Rate gain(s) a1, s (the gains analysed; vehicle loops). Lists: `a,b,c` or
    /// `start:stop:step`.
    #[arg(long, value_name = "LIST")]
    a1: Option<NumList>,
    /// Lowest frequency, rad/s.
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    w_min: f64,
    /// Highest frequency, rad/s.
    #[arg(long, default_value_t = 50.0, allow_hyphen_values = true)]
    w_max: f64,
    /// Number of log-spaced frequencies.
    #[arg(long, default_value_t = 400)]
    points: usize,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

const DEFAULTS: Defaults = Defaults::worked(&[12.0, 35.0]);

const HEADER: [&str; 5] = ["gain", "w", "mag", "mag_db", "phase_deg"];

/// The margins as JSON (docs/output.md).
fn margins_json(m: &Margins) -> serde_json::Value {
    serde_json::json!({
        "phase_margins": m.phase_margins.iter().map(|(w, pm)| serde_json::json!({"w": w, "margin_deg": pm})).collect::<Vec<_>>(),
        "gain_margins": m.gain_margins.iter().map(|(w, gm)| serde_json::json!({"w": w, "margin_db": gm})).collect::<Vec<_>>(),
        "closed_loop_stable": m.closed_loop_stable,
    })
}

/// One line of the table's footer.
fn margins_note(name: &str, k: f64, m: &Margins) -> String {
    let list = |v: Vec<String>| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    format!(
        "{name} = {k}: closed loop {}; phase margins: {}; gain margins: {}",
        if m.closed_loop_stable {
            "stable"
        } else {
            "unstable"
        },
        list(
            m.phase_margins
                .iter()
                .map(|(w, pm)| format!("{pm:.2} deg at {w:.4} rad/s"))
                .collect()
        ),
        list(
            m.gain_margins
                .iter()
                .map(|(w, gm)| format!("{gm:.2} dB at {w:.4} rad/s"))
                .collect()
        ),
    )
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    let points = args.points as u128;
    let loops = args.inputs.resolve(
        Gains::Listed {
            a1: args.a1.as_ref(),
        },
        &DEFAULTS,
        &Work::new("gain-phase", limits::POINTS, 500).each(points),
    )?;
    let ws = log_grid(args.w_min, args.w_max, args.points)?;
    let jobs: Vec<(usize, f64)> = (0..loops.items.len())
        .flat_map(|i| loops.gains.iter().map(move |&k| (i, k)))
        .collect();
    let curves = jobs
        .par_iter()
        .map(|&(i, k)| {
            let l = loops.items[i].lp.with_gain(k);
            let tf = l.linear.transfer_function();
            let pts = gain_phase(&tf, &ws);
            let m = match l.linearisation() {
                Ok(lin) => {
                    let (p0, p1) = l.char_poly_parts()?;
                    let stable = is_hurwitz(&(&p0 + &p1.scale(k)));
                    Some(margins_of(&lin.mul(&tf), stable, args.w_min, args.w_max)?)
                }
                Err(_) => None,
            };
            Ok((k, pts, m))
        })
        .collect::<dfstab::Result<Vec<_>>>()?;
    let per = loops.gains.len().max(1);
    let mut outs = Vec::new();
    for (item, cs) in loops.items.iter().zip(curves.chunks(per)) {
        let mut out = LoopOutput::default();
        let name = &item.lp.gain.name;
        let mut json = Vec::new();
        for (k, pts, m) in cs {
            let mut j = serde_json::json!({"gain": k, "points": pts});
            if let Some(m) = m {
                j["margins"] = margins_json(m);
                out.notes.push(margins_note(name, *k, m));
            }
            json.push(j);
            for p in pts {
                out.rows.push(vec![
                    Cell::Num(*k),
                    Cell::Num(p.w),
                    Cell::Num(p.mag),
                    Cell::Num(p.mag_db),
                    Cell::Num(p.phase_deg),
                ]);
            }
        }
        out.key("curves", json)?;
        outs.push(out);
    }
    render::print(args.format, &loops, &HEADER, outs)
}
