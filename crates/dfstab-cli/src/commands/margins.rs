//! `dfstab margins`: the linear, describing-function and (with `--time`) time-domain stability
//! margins of each loop at each gain, in one table ([`dfstab::margins`]).

use anyhow::Result;
use dfstab::delay::DelayMargin;
use dfstab::margins::{
    DfMargins, ExactMarginSettings, ExactMargins, ExactSearch, LinearMargins, MarginSettings,
    TimeMarginSettings, TimeMargins, TimeSearch,
};
use rayon::prelude::*;

use crate::common::{Format, NumList};
use crate::limits;
use crate::render::{self, Cell, LoopOutput};
use crate::resolve::{Defaults, Gains, LoopInputs, Work};

/// Stability margins: linear (gain margins up and down in dB with their frequencies, the phase
/// margin at every gain crossover, the delay margin = the smallest extra delay that destabilises)
/// and describing-function (the gain factor and the extra delay at which harmonic balance first
/// has a limit cycle with amplitude ratio sigma <= --amplitude). The factor multiplies the whole
/// linear part, as MATLAB's margin does. With --time also the time-domain margins (SAVANT's
/// practice): the factor and the extra delay at which a run from the state disturbance
/// e(0) = --amplitude stops settling, by bisection on runs to --resolution, with the bracket of
/// runs either side. Defaults of the paper's flags: --a0 20 --a1 35 --xi 0.4 --wn 2
/// --beta-limit 90 (the worked example).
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
    /// Also the time-domain margins (runs from e(0) = --amplitude, the element's states at 0;
    /// the delay margin for every element but the shaped ones).
    #[arg(long)]
    time: bool,
    /// Also the exact margins: the factor and the extra delay where the exact picture changes
    /// (the equilibrium's crossing, or the fold, period doubling, torus or amplitude bound of the
    /// exact periodic orbit nearest the nominal point, by continuing the exact orbits found from
    /// runs beyond the describing-function margin and the crossing; --t-end, --resolution,
    /// --factor-max and --delay-max apply to it too).
    #[arg(long)]
    exact: bool,
    /// Length of each time-domain run, s.
    #[arg(long, default_value_t = 300.0, allow_hyphen_values = true)]
    t_end: f64,
    /// Relative resolution of the time-domain bisection, in [1e-9, 0.5].
    #[arg(long, default_value = "1e-3", allow_hyphen_values = true)]
    resolution: f64,
    /// Largest factor the time-domain search tries upward (its inverse downward), in (1, 1e6].
    #[arg(long, default_value_t = 1000.0, allow_hyphen_values = true)]
    factor_max: f64,
    /// Largest extra delay the time-domain search tries, s, in (0, 1000].
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true)]
    delay_max: f64,
    /// Most runs per time-domain margin, in [4, 1000].
    #[arg(long, default_value_t = 80)]
    max_runs: usize,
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

fn time_rows(k: f64, m: &TimeMargins, rows: &mut Vec<Vec<Cell>>) {
    for (name, s, unit) in [
        ("gain_up", &m.gain_up, "dB"),
        ("gain_down", &m.gain_down, "dB"),
        ("delay", &m.delay, "s"),
    ] {
        let db = unit == "dB";
        let (value, note) = match s {
            TimeSearch::Bracket {
                value,
                settles,
                unsettled,
                unsettled_outcome,
                runs,
            } => {
                let show = |v: f64| {
                    if db {
                        format!("{:.6} dB", 20.0 * v.log10())
                    } else {
                        format!("{v:.6} s")
                    }
                };
                (
                    Cell::Num(if db { 20.0 * value.log10() } else { *value }),
                    format!(
                        "settles at {}, {} at {} ({runs} runs)",
                        show(*settles),
                        serde_json::to_value(unsettled_outcome)
                            .ok()
                            .and_then(|v| v.as_str().map(str::to_string))
                            .unwrap_or_default(),
                        show(*unsettled)
                    ),
                )
            }
            TimeSearch::SettlesToBound { bound, runs } => (
                Cell::Empty,
                format!(
                    "settles up to the bound {} ({runs} runs)",
                    if db {
                        format!("{:.6} dB", 20.0 * bound.log10())
                    } else {
                        format!("{bound} s")
                    }
                ),
            ),
            TimeSearch::NominalUnsettled { outcome } => (
                Cell::Empty,
                format!(
                    "the nominal run does not settle ({})",
                    serde_json::to_value(outcome)
                        .ok()
                        .and_then(|v| v.as_str().map(str::to_string))
                        .unwrap_or_default()
                ),
            ),
        };
        rows.push(row(
            k,
            "time",
            name,
            value,
            unit,
            Cell::Empty,
            Cell::Empty,
            &note,
        ));
    }
}

fn exact_rows(k: f64, m: &ExactMargins, rows: &mut Vec<Vec<Cell>>) {
    for (name, s, unit) in [
        ("gain_up", &m.gain_up, "dB"),
        ("gain_down", &m.gain_down, "dB"),
        ("delay", &m.delay, "s"),
    ] {
        let db = unit == "dB";
        let shown = |v: f64| if db { 20.0 * v.log10() } else { v };
        let (value, w, sigma, note) = match s {
            ExactSearch::Event {
                value,
                event,
                bracket,
                orbit,
                orbits,
            } => (
                Cell::Num(shown(*value)),
                orbit.as_ref().map_or(Cell::Empty, |o| Cell::Num(o.w)),
                orbit
                    .as_ref()
                    .map_or(Cell::Empty, |o| Cell::Num(o.amplitude)),
                format!(
                    "{} (to {bracket:.1e}{}, {orbits} orbits)",
                    event.name(),
                    if db { " in ln g" } else { " s" }
                ),
            ),
            ExactSearch::NoneToBound { bound, orbits } => (
                Cell::Empty,
                Cell::Empty,
                Cell::Empty,
                format!(
                    "none found up to the bound {} ({orbits} orbits)",
                    if db {
                        format!("{:.6} dB", 20.0 * bound.log10())
                    } else {
                        format!("{bound} s")
                    }
                ),
            ),
            ExactSearch::NominalUnstable { rhp_roots } => (
                Cell::Empty,
                Cell::Empty,
                Cell::Empty,
                format!("the equilibrium is unstable: {rhp_roots} roots in the right half-plane"),
            ),
            ExactSearch::NominalOrbit { orbit } => (
                Cell::Empty,
                Cell::Num(orbit.w),
                Cell::Num(orbit.amplitude),
                "the loop has an exact orbit within the amplitude at its own gain and delay".into(),
            ),
            ExactSearch::Unresolved { at, reason } => (
                Cell::Empty,
                Cell::Empty,
                Cell::Empty,
                format!("unresolved at {}: {reason}", shown(*at)),
            ),
            ExactSearch::Unavailable { reason } => {
                (Cell::Empty, Cell::Empty, Cell::Empty, reason.clone())
            }
        };
        rows.push(row(k, "exact", name, value, unit, w, sigma, &note));
    }
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    dfstab::error::require_positive("amplitude", args.amplitude)?;
    let time = TimeMarginSettings {
        amplitude: args.amplitude,
        t_end: args.t_end,
        resolution: args.resolution,
        factor_max: args.factor_max,
        delay_max: args.delay_max,
        max_runs: args.max_runs,
        ..TimeMarginSettings::default()
    };
    let exact = ExactMarginSettings {
        runs: time,
        ..ExactMarginSettings::default()
    };
    if args.time {
        time.validate()?;
    }
    if args.exact {
        exact.validate()?;
    }
    let loops = args.inputs.resolve(
        Gains::Listed {
            a1: args.a1.as_ref(),
        },
        &DEFAULTS,
        &Work::new("margins", limits::CURVES, 10_000),
    )?;
    if args.time || args.exact {
        for item in &loops.items {
            limits::check_run("t-end", args.t_end, super::time_domain::wn_of(&item.lp))?;
        }
    }
    let jobs: Vec<(usize, f64)> = (0..loops.items.len())
        .flat_map(|i| loops.gains.iter().map(move |&k| (i, k)))
        .collect();
    let mut settings = MarginSettings::new(args.amplitude);
    if args.time {
        settings = settings.with_time(time);
    }
    if args.exact {
        settings = settings.with_exact(exact);
    }
    let found = jobs
        .par_iter()
        .map(|&(i, k)| loops.items[i].lp.with_gain(k).margins(&settings))
        .collect::<dfstab::Result<Vec<_>>>()?;
    let per = loops.gains.len().max(1);
    let mut outs = Vec::new();
    for cs in found.chunks(per) {
        let mut out = LoopOutput::default();
        let mut json = Vec::new();
        for m in cs {
            let k = m.gain;
            json.push(serde_json::to_value(m)?);
            match &m.linear {
                Some(l) => linear_rows(k, l, &mut out.rows),
                None => out.rows.push(row(
                    k,
                    "linear",
                    "none",
                    Cell::Empty,
                    "",
                    Cell::Empty,
                    Cell::Empty,
                    "the element has no small-signal gain",
                )),
            }
            df_rows(k, &m.describing_function, &mut out.rows);
            if let Some(tm) = &m.time {
                time_rows(k, tm, &mut out.rows);
            }
            if let Some(x) = &m.exact {
                exact_rows(k, x, &mut out.rows);
            }
        }
        out.key("margins", json)?;
        outs.push(out);
    }
    render::print(args.format, &loops, &HEADER, outs)
}
