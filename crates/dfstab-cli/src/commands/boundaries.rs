//! `dfstab boundaries`: the nonlinear stability boundaries of figures 12-13, traced by
//! pseudo-arclength continuation of the limit cycles in (sigma, w, a1).

use anyhow::Result;
use dfstab::balance::{boundaries, ContinuationOptions, EngineDf, SearchBox, Stability};
use dfstab::describing::DEFAULT_BETA_LIMIT_DEG;

use crate::common::{self, Format, NumList, VehicleArg};
use crate::{limits, progress};

/// Nonlinear stability boundaries (figures 12-13): limit-cycle amplitude ratio sigma against a1.
///
/// For each (a0, wn), every branch of limit cycles with a1 in (0, a1-max], each point with its
/// frequency and stability. Branches end at the search box (sigma <= 5, 0.05 <= w <= 20 rad/s), at
/// sigma -> 0 on the linear boundary (`linear_a1`), at a jump of the describing function, or close.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Engine damping ratio xi, in (0, 1).
    #[arg(long, default_value_t = 0.4)]
    xi: f64,
    /// Attitude gain(s) a0.
    #[arg(long, default_value = "10,20,30,40,50")]
    a0: NumList,
    /// Engine natural frequency(ies) wn, rad/s.
    #[arg(long, default_value = "2,3,4,5")]
    wn: NumList,
    /// Largest rate gain a1, s.
    #[arg(long = "a1-max", default_value_t = 80.0)]
    a1_max: f64,
    /// Stop angle beta_l, degrees in (0, 90].
    #[arg(long = "beta-limit", value_name = "DEG", default_value_t = DEFAULT_BETA_LIMIT_DEG)]
    beta_limit: f64,
    #[command(flatten)]
    vehicle: VehicleArg,
    #[command(flatten)]
    looparg: crate::general::LoopFileArg,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

#[derive(serde::Serialize)]
struct PointOut {
    a1: f64,
    sigma: f64,
    w: f64,
    stability: Stability,
}

#[derive(serde::Serialize)]
struct CurveOut {
    xi: f64,
    a0: f64,
    wn: f64,
    branches: Vec<Vec<PointOut>>,
    linear_a1: Vec<f64>,
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    if let Some(spec) = args
        .looparg
        .spec(|| crate::general::sweep_overrides(&args.a0, args.xi, &args.wn, args.beta_limit))?
    {
        return crate::general::boundaries(&spec, args.a1_max, args.format);
    }
    let plant = args.vehicle.load()?.plant()?;
    limits::check_engine_wn("wn", &args.wn.0)?;
    let count = limits::product(&[args.a0.0.len(), args.wn.0.len()]);
    limits::check(
        &format!(
            "boundaries a0 x wn = {} x {}",
            args.a0.0.len(),
            args.wn.0.len()
        ),
        count,
        limits::CURVES,
    )?;
    let opts = ContinuationOptions {
        a1_max: args.a1_max,
        ..ContinuationOptions::default()
    };
    let bar = progress::bar(count as u64, "(a0, wn) pairs", false);
    let tick = || bar.inc(1);
    let xi = args.xi;
    let bl = args.beta_limit;
    let curves = boundaries(
        |wn| EngineDf::new(xi, wn, bl),
        &plant,
        xi,
        &args.a0.0,
        &args.wn.0,
        SearchBox::default(),
        &opts,
        &tick,
    )?;
    bar.finish_and_clear();
    let out: Vec<CurveOut> = curves
        .iter()
        .map(|c| CurveOut {
            xi: c.xi,
            a0: c.a0,
            wn: c.wn,
            branches: c
                .branches
                .iter()
                .map(|b| {
                    b.points
                        .iter()
                        .map(|p| PointOut {
                            a1: p.a1,
                            sigma: p.sigma,
                            w: p.w,
                            stability: p.stability,
                        })
                        .collect()
                })
                .collect(),
            linear_a1: c.linear_a1.clone(),
        })
        .collect();
    match args.format {
        Format::Json => common::print(&common::to_json(&serde_json::json!({ "curves": out }))?),
        Format::Csv | Format::Table => {
            let header = ["xi", "a0", "wn", "branch", "a1", "sigma", "w", "stability"];
            let csv = args.format == Format::Csv;
            let f = |x: f64| {
                if csv {
                    common::num(x)
                } else {
                    common::sig(x, 5)
                }
            };
            let mut rows = Vec::new();
            for c in &out {
                for (k, b) in c.branches.iter().enumerate() {
                    for p in b {
                        rows.push(vec![
                            f(c.xi),
                            f(c.a0),
                            f(c.wn),
                            k.to_string(),
                            f(p.a1),
                            f(p.sigma),
                            f(p.w),
                            format!("{:?}", p.stability).to_lowercase(),
                        ]);
                    }
                }
            }
            if csv {
                common::print(&common::to_csv(&header, &rows)?)
            } else {
                common::print(&common::to_table(&header, &rows))
            }
        }
    }
}
