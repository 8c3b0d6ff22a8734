//! `dfstab root-locus`: closed-loop roots of the linear loop as the rate gain varies.

use dfstab::linear::{root_locus, LoopParams};

use crate::common::{self, Format, VehicleArg};
use crate::limits;

/// Arguments of `dfstab root-locus`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Attitude gain a0 (dimensionless).
    #[arg(long, default_value_t = 20.0, allow_hyphen_values = true)]
    a0: f64,
    /// Engine natural frequency wn, rad/s.
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    wn: f64,
    /// Engine damping ratio xi.
    #[arg(long, default_value_t = 0.4, allow_hyphen_values = true)]
    xi: f64,
    /// Largest rate gain a1, s.
    #[arg(long, default_value_t = 100.0, allow_hyphen_values = true)]
    a1_max: f64,
    /// Number of a1 values from 0 to a1-max.
    #[arg(long, default_value_t = 201)]
    points: usize,
    #[command(flatten)]
    vehicle: VehicleArg,
    #[command(flatten)]
    looparg: crate::general::LoopFileArg,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    if let Some(spec) = args
        .looparg
        .spec(|| Ok(crate::general::linear_overrides(args.a0, args.xi, args.wn)))?
    {
        return crate::general::root_locus(&spec, args.a1_max, args.points, args.format);
    }
    let plant = args.vehicle.load()?.plant()?;
    let p = LoopParams::new(args.xi, args.wn, args.a0)?;
    let what = format!("root-locus --points {}", args.points);
    limits::check(&what, args.points as u128, limits::POINTS)?;
    limits::check_memory(&what, args.points as u128, 1_000)?;
    let rl = root_locus(&plant, &p, args.a1_max, args.points)?;
    let rows: Vec<Vec<String>> = rl
        .a1
        .iter()
        .enumerate()
        .flat_map(|(i, a1)| {
            rl.branches.iter().enumerate().map(move |(k, b)| {
                vec![
                    common::num(*a1),
                    k.to_string(),
                    common::num(b[i].re),
                    common::num(b[i].im),
                ]
            })
        })
        .collect();
    match args.format {
        Format::Json => {
            let cplx =
                |v: &[num_complex::Complex64]| v.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>();
            let doc = serde_json::json!({
                "xi": p.xi, "wn": p.wn, "a0": p.a0, "a1": rl.a1,
                "branches": rl.branches.iter().map(|b| cplx(b)).collect::<Vec<_>>(),
                "start": cplx(&rl.start), "end": cplx(&rl.end),
            });
            common::print(&common::to_json(&doc)?)
        }
        Format::Csv => common::print(&common::to_csv(&["a1", "branch", "re", "im"], &rows)?),
        Format::Table => {
            let mut s = format!(
                "Closed-loop roots [1/s] for a0 = {}, wn = {} rad/s, xi = {}, a1 from 0 to {} s\n\n",
                p.a0, p.wn, p.xi, args.a1_max
            );
            s.push_str(&common::to_table(&["a1 [s]", "branch", "re", "im"], &rows));
            common::print(&s)
        }
    }
}
