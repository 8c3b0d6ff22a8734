//! `dfstab linear`: exact linear stability boundaries (paper figure 8).

use dfstab::linear::{analyze, Interval, LinearAnalysis};

use crate::common::{self, Format, NumList, VehicleArg};
use crate::{limits, progress};

/// Arguments of `dfstab linear`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Engine damping ratio(s) xi (dimensionless, > 0). Lists: `a,b,c` or `start:stop:step`.
    #[arg(long, default_value = "0.7,0.4", allow_hyphen_values = true)]
    xi: NumList,
    /// Engine natural frequency wn, rad/s.
    #[arg(long, default_value = "2,3,4,5", allow_hyphen_values = true)]
    wn: NumList,
    /// Attitude gain a0 (dimensionless).
    #[arg(long, default_value = "10,20,30,40,50", allow_hyphen_values = true)]
    a0: NumList,
    #[command(flatten)]
    vehicle: VehicleArg,
    #[command(flatten)]
    looparg: crate::general::LoopFileArg,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

fn fmt_intervals(ivs: &[Interval], digits: usize) -> String {
    if ivs.is_empty() {
        return "none".into();
    }
    ivs.iter()
        .map(|iv| {
            let hi = iv.hi.map_or("inf".to_string(), |h| common::sig(h, digits));
            format!("({}, {})", common::sig(iv.lo, digits), hi)
        })
        .collect::<Vec<_>>()
        .join(" u ")
}

fn csv_intervals(ivs: &[Interval]) -> String {
    ivs.iter()
        .map(|iv| {
            format!(
                "{}:{}",
                iv.lo,
                iv.hi.map_or("inf".to_string(), |h| h.to_string())
            )
        })
        .collect::<Vec<_>>()
        .join(";")
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    if let Some(spec) = args.looparg.spec(|| {
        Ok(dfstab::loopfile::Overrides {
            a0: crate::general::single("--a0", &args.a0)?,
            a1: None,
            xi: crate::general::single("--xi", &args.xi)?,
            wn: crate::general::single("--wn", &args.wn)?,
            beta_limit_deg: None,
        })
    })? {
        return crate::general::linear(&spec, args.format);
    }
    let vehicle = args.vehicle.load()?;
    let plant = vehicle.plant()?;
    let (xis, wns, a0s) = (&args.xi.0, &args.wn.0, &args.a0.0);
    let count = limits::product(&[xis.len(), wns.len(), a0s.len()]);
    let what = format!(
        "linear grid xi x wn x a0 = {} x {} x {}",
        xis.len(),
        wns.len(),
        a0s.len()
    );
    limits::check(&what, count, limits::POINTS)?;
    limits::check_memory(&what, count, 500)?;
    // One (xi, wn) pair at a time, in the library's order, for the progress bar.
    let bar = progress::bar((xis.len() * wns.len()) as u64, "(xi, wn) pairs", false);
    let mut res = LinearAnalysis {
        cases: Vec::new(),
        max_a0: Vec::new(),
    };
    for &xi in xis {
        for &wn in wns {
            let part = analyze(&plant, &[xi], &[wn], a0s)?;
            res.cases.extend(part.cases);
            res.max_a0.extend(part.max_a0);
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    match args.format {
        Format::Json => {
            let doc = serde_json::json!({
                "vehicle": vehicle,
                "cases": res.cases.iter().map(|c| serde_json::json!({
                    "xi": c.params.xi, "wn": c.params.wn, "a0": c.params.a0,
                    "stable_a1": c.stable_a1, "stable_mu": c.stable_mu,
                    "crossings": c.crossings,
                })).collect::<Vec<_>>(),
                "max_a0": res.max_a0,
            });
            common::print(&common::to_json(&doc)?)
        }
        Format::Csv => {
            let rows: Vec<Vec<String>> = res
                .cases
                .iter()
                .map(|c| {
                    vec![
                        common::num(c.params.xi),
                        common::num(c.params.wn),
                        common::num(c.params.a0),
                        csv_intervals(&c.stable_a1),
                        csv_intervals(&c.stable_mu),
                    ]
                })
                .collect();
            common::print(&common::to_csv(
                &["xi", "wn", "a0", "stable_a1", "stable_mu"],
                &rows,
            )?)
        }
        Format::Table => {
            let rows: Vec<Vec<String>> = res
                .cases
                .iter()
                .map(|c| {
                    vec![
                        common::num(c.params.xi),
                        common::num(c.params.wn),
                        common::num(c.params.a0),
                        fmt_intervals(&c.stable_a1, 5),
                        fmt_intervals(&c.stable_mu, 5),
                    ]
                })
                .collect();
            let mut s = format!(
                "Linear stability boundaries (figure 8), vehicle `{}`: stable rate gains a1 [s] and mu = a0/a1 [1/s]\n\n",
                vehicle.name
            );
            s.push_str(&common::to_table(
                &["xi", "wn [rad/s]", "a0", "stable a1 [s]", "stable mu [1/s]"],
                &rows,
            ));
            s.push_str("\nLargest attitude gain a0 with any stable a1:\n\n");
            let rows: Vec<Vec<String>> = res
                .max_a0
                .iter()
                .map(|m| {
                    vec![
                        common::num(m.xi),
                        common::num(m.wn),
                        m.a0.map_or("none".into(), |a| common::sig(a, 6)),
                    ]
                })
                .collect();
            s.push_str(&common::to_table(&["xi", "wn [rad/s]", "max a0"], &rows));
            common::print(&s)
        }
    }
}
