//! `dfstab df --loop FILE` or `df --w LIST`: the describing function of each loop's element at
//! every (amplitude, frequency) pair, every branch, in the loops layout (docs/output.md).

use anyhow::{bail, Result};
use dfstab::nonlinearity::Element;
use dfstab::nonlinearity::Nonlinearity;

use super::df::Args;
use crate::common::{NumList, VehicleArg};
use crate::limits;
use crate::render::{self, complex, Cell, LoopOutput};
use crate::resolve::{self, Defaults, Gains, LoopFileArg, PaperArgs, Work};

const DEFAULTS: Defaults = Defaults::worked(&[resolve::PAPER_A1]);

/// The row fields (docs/output.md).
fn header(engine: bool) -> Vec<&'static str> {
    let mut h = vec!["amplitude"];
    if engine {
        h.push("sigma");
    }
    h.push("w");
    if engine {
        h.push("omega_ratio");
    }
    h.extend([
        "n_re",
        "n_im",
        "n_mag",
        "n_phase_deg",
        "branch",
        "attracting",
    ]);
    h
}

fn positive(name: &str, list: &NumList) -> Result<()> {
    // List values are finite (NumList checks them).
    if let Some(v) = list.0.iter().find(|v| **v <= 0.0) {
        bail!("{name} values must be > 0 (got {v})");
    }
    Ok(())
}

/// Runs `df` on the element of each loop.
pub fn run(args: &Args) -> Result<()> {
    if args.method != super::df::MethodArg::ClosedForm {
        bail!("--method integrate works on the figure-5 grid (--omega-ratio) only");
    }
    let Some(ws) = &args.w else {
        bail!("df --loop needs --w (frequencies in rad/s, a list)");
    };
    let amps = match (&args.amplitude, &args.sigma) {
        (Some(_), Some(_)) => bail!("give --amplitude or --sigma, not both"),
        (Some(a), None) => a,
        (None, Some(s)) => s,
        (None, None) => {
            bail!("df on a loop's element needs --amplitude (or --sigma for the engine), a list")
        }
    };
    positive(
        if args.sigma.is_some() {
            "--sigma"
        } else {
            "--amplitude"
        },
        amps,
    )?;
    positive("--w", ws)?;
    let per_loop = limits::product(&[amps.0.len(), ws.0.len()]);
    let paper = PaperArgs {
        a0: None,
        xi: args.xi.clone(),
        wn: args.wn.clone(),
        beta_limit: args.beta_limit.clone(),
    };
    let file = LoopFileArg {
        loop_file: args.loop_file.clone(),
        gain: None,
    };
    let loops = resolve::resolve(
        &paper,
        &VehicleArg { vehicle: None },
        &file,
        Gains::Swept,
        &DEFAULTS,
        &Work {
            command: "df",
            limit: limits::POINTS,
            per_case: per_loop,
            bytes_each: 1_000,
        },
    )?;
    let engine = loops.engine();
    let first = &loops.items[0].lp;
    if args.sigma.is_some() && !engine {
        bail!(
            "--sigma is the engine's amplitude ratio; the {} of this loop takes --amplitude",
            first.element.kind_name()
        );
    }
    // The engine's and the static elements' branches cost about a millisecond a point.
    if engine || matches!(first.element.single(), Some(Element::Static { .. })) {
        limits::check(
            "df amplitudes x frequencies of every loop",
            per_loop.saturating_mul(loops.items.len() as u128),
            limits::SLOW_POINTS,
        )?;
    }
    let mut outs = Vec::new();
    for item in &loops.items {
        let df = item.lp.describing(true)?;
        let scale = df.beta_limit_rad();
        let wn = match item.lp.element.single() {
            Some(Element::Engine { wn, .. }) => Some(wn),
            _ => None,
        };
        let mut out = LoopOutput::default();
        let mut json = Vec::new();
        for &a in &amps.0 {
            // `--sigma` is the engine's ratio; `--amplitude` is in the element input's units.
            let sigma = if args.sigma.is_some() { a } else { a / scale };
            for &w in &ws.0 {
                for b in df.branches(sigma, w)? {
                    let mut j = serde_json::json!({
                        "amplitude": sigma * scale, "w": w, "n": complex(b.n),
                        "n_mag": b.n_mag(), "n_phase_deg": b.n_phase_deg(),
                        "branch": b.branch, "attracting": b.attracting,
                    });
                    let mut row = vec![Cell::Num(sigma * scale)];
                    if let Some(wn) = wn {
                        j["sigma"] = sigma.into();
                        j["omega_ratio"] = (w / wn).into();
                        row.push(Cell::Num(sigma));
                    }
                    row.push(Cell::Num(w));
                    if let Some(wn) = wn {
                        row.push(Cell::Num(w / wn));
                    }
                    row.extend([
                        Cell::Num(b.n.re),
                        Cell::Num(b.n.im),
                        Cell::Num(b.n_mag()),
                        Cell::Num(b.n_phase_deg()),
                        Cell::text(b.branch.to_string()),
                        Cell::Bool(b.attracting),
                    ]);
                    json.push(j);
                    out.rows.push(row);
                }
            }
        }
        out.key("points", json)?;
        outs.push(out);
    }
    render::print(args.format, &loops, &header(engine), outs)
}
