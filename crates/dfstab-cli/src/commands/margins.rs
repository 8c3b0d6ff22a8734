//! `dfstab margins`: the linear and describing-function stability margins of each loop at each
//! gain, in one table ([`dfstab::margins`]).

use anyhow::Result;
use dfstab::delay::DelayMargin;
use dfstab::margins::{DfMargins, LinearMargins};
use rayon::prelude::*;

use crate::common::{Format, NumList};
use crate::limits;
use crate::render::{self, Cell, LoopOutput};
use crate::resolve::{Defaults, Gains, LoopInputs, Work};

/// Stability margins: linear (gain margins up and down in dB with their frequencies, the phase
/// margin at every gain crossover, the delay margin = the smallest extra delay that destabilises)
/// and describing-function (the gain factor and the extra delay at which harmonic balance first
/// has a limit cycle with amplitude ratio sigma <= --amplitude). The factor multiplies the whole
/// linear part, as MATLAB's margin does. Defaults of the paper's flags: --a0 20 --a1 35 --xi 0.4
/// --wn 2 --beta-limit 90 (the worked example).
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    inputs: LoopInputs,
    /// Rate gain(s) a1, s (the gains analysed; vehicle loops). Lists: `a,b,c` or
    /// `start:stop:step`.
    #[arg(long, value_name = "LIST")]
    a1: Option<NumList>,
    /// Largest amplitude ratio sigma of the describing-function margins' limit cycles (as in
    /// studies: beta0/beta_l for the engine, the element's input amplitude otherwise).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    amplitude: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

const DEFAULTS: Defaults = Defaults::worked(&[35.0]);

const HEADER: [&str; 8] = [
    "gain", "kind", "margin", "value", "unit", "w", "sigma", "note",
];

#[allow(clippy::too_many_arguments)] // one table row: every column
fn row(
    k: f64,
    kind: &str,
    margin: &str,
    value: Cell,
    unit: &str,
    w: Cell,
    sigma: Cell,
    note: &str,
) -> Vec<Cell> {
    vec![
        Cell::Num(k),
        Cell::text(kind),
        Cell::text(margin),
        value,
        Cell::text(unit),
        w,
        sigma,
        Cell::text(note),
    ]
}

fn linear_rows(k: f64, m: &LinearMargins, rows: &mut Vec<Vec<Cell>>) {
    const L: &str = "linear";
    let unstable = m.rhp_roots > 0;
    let none = |up: bool| {
        if unstable {
            format!("unstable: {} roots in the right half-plane", m.rhp_roots)
        } else if up {
            match m.factor_max {
                Some(f) => format!("stable up to the factor {f} searched"),
                None => "stable for every larger factor".into(),
            }
        } else {
            "stable down to a zero factor".into()
        }
    };
    for (name, g, up) in [
        ("gain_up", m.gain_up, true),
        ("gain_down", m.gain_down, false),
    ] {
        rows.push(match g {
            Some(g) => row(
                k,
                L,
                name,
                Cell::Num(g.db),
                "dB",
                Cell::Num(g.w),
                Cell::Empty,
                "",
            ),
            None => row(
                k,
                L,
                name,
                Cell::Empty,
                "dB",
                Cell::Empty,
                Cell::Empty,
                &none(up),
            ),
        });
    }
    for p in &m.phase_margins {
        rows.push(row(
            k,
            L,
            "phase",
            Cell::Num(p.margin_deg),
            "deg",
            Cell::Num(p.w),
            Cell::Empty,
            "",
        ));
    }
    if m.phase_margins.is_empty() {
        rows.push(row(
            k,
            L,
            "phase",
            Cell::Empty,
            "deg",
            Cell::Empty,
            Cell::Empty,
            "no gain crossover",
        ));
    }
    rows.push(match m.delay_margin {
        DelayMargin::Extra { delay, w } => row(
            k,
            L,
            "delay",
            Cell::Num(delay),
            "s",
            Cell::Num(w),
            Cell::Empty,
            "",
        ),
        DelayMargin::Unlimited => row(
            k,
            L,
            "delay",
            Cell::Empty,
            "s",
            Cell::Empty,
            Cell::Empty,
            "no delay destabilises",
        ),
        DelayMargin::Unstable { rhp_roots } => row(
            k,
            L,
            "delay",
            Cell::Empty,
            "s",
            Cell::Empty,
            Cell::Empty,
            &format!("unstable: {rhp_roots} roots in the right half-plane"),
        ),
    });
}

fn df_rows(k: f64, m: &DfMargins, rows: &mut Vec<Vec<Cell>>) {
    const D: &str = "describing_function";
    if let Some(c) = m.nominal {
        rows.push(row(
            k,
            D,
            "none",
            Cell::Empty,
            "",
            Cell::Num(c.w),
            Cell::Num(c.sigma),
            "the loop has a limit cycle at its own gain and delay",
        ));
        return;
    }
    let absent = format!("no limit cycle with sigma <= {}", m.amplitude);
    for (name, g) in [("gain_up", m.gain_up), ("gain_down", m.gain_down)] {
        rows.push(match g {
            Some(g) => row(
                k,
                D,
                name,
                Cell::Num(g.db),
                "dB",
                Cell::Num(g.w),
                Cell::Num(g.sigma),
                "",
            ),
            None => row(
                k,
                D,
                name,
                Cell::Empty,
                "dB",
                Cell::Empty,
                Cell::Empty,
                &absent,
            ),
        });
    }
    rows.push(match m.delay {
        Some(d) => row(
            k,
            D,
            "delay",
            Cell::Num(d.extra_delay),
            "s",
            Cell::Num(d.w),
            Cell::Num(d.sigma),
            "",
        ),
        None => row(
            k,
            D,
            "delay",
            Cell::Empty,
            "s",
            Cell::Empty,
            Cell::Empty,
            &absent,
        ),
    });
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    dfstab::error::require_positive("amplitude", args.amplitude)?;
    let loops = args.inputs.resolve(
        Gains::Listed {
            a1: args.a1.as_ref(),
        },
        &DEFAULTS,
        &Work::new("margins", limits::CURVES, 10_000),
    )?;
    let jobs: Vec<(usize, f64)> = (0..loops.items.len())
        .flat_map(|i| loops.gains.iter().map(move |&k| (i, k)))
        .collect();
    let found = jobs
        .par_iter()
        .map(|&(i, k)| {
            let l = loops.items[i].lp.with_gain(k);
            // Relays have no linearisation: their linear margins are undefined (null).
            let lin = match l.linearisation() {
                Ok(_) => Some(l.linear_margins()?),
                Err(_) => None,
            };
            Ok((k, lin, l.df_margins(args.amplitude)?))
        })
        .collect::<dfstab::Result<Vec<_>>>()?;
    let per = loops.gains.len().max(1);
    let mut outs = Vec::new();
    for cs in found.chunks(per) {
        let mut out = LoopOutput::default();
        let mut json = Vec::new();
        for (k, lin, df) in cs {
            json.push(serde_json::json!({"gain": k, "linear": lin, "describing_function": df}));
            match lin {
                Some(m) => linear_rows(*k, m, &mut out.rows),
                None => out.rows.push(row(
                    *k,
                    "linear",
                    "none",
                    Cell::Empty,
                    "",
                    Cell::Empty,
                    Cell::Empty,
                    "the element has no small-signal gain",
                )),
            }
            df_rows(*k, df, &mut out.rows);
        }
        out.key("margins", json)?;
        outs.push(out);
    }
    render::print(args.format, &loops, &HEADER, outs)
}
