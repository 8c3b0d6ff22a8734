//! `dfstab boundaries`: the nonlinear stability boundaries of figures 12-13, traced by
//! pseudo-arclength continuation of the limit cycles in (sigma, w, a1).

use anyhow::Result;
use dfstab::balance::{boundaries, ContinuationOptions, SearchBox, Stability};
use dfstab::describing::EngineDf;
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
    /// Add the exact branches beside the describing-function ones (the paper's loop only): exact
    /// periodic orbits of the nonlinear loop seeded on every describing-function branch (at
    /// a1 = 35 where it passes, else mid-branch) and continued in a1, with their stability from
    /// the Floquet multipliers, their bifurcations (fold, flip, Neimark-Sacker, grazing, symmetry
    /// breaking) and the describing function's relative error in sigma and w along them.
    #[arg(long)]
    exact: bool,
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
        if args.exact {
            anyhow::bail!("--exact works on the paper's loop only, not with --loop");
        }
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
    let exact = if args.exact {
        let settings = dfstab::paper::exact::ExactSettings {
            a1_max: args.a1_max,
            ..Default::default()
        };
        Some(dfstab::paper::exact::exact_curves(
            &args.vehicle.load()?,
            &curves,
            bl,
            &settings,
        )?)
    } else {
        None
    };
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
        Format::Json => {
            let mut v = serde_json::json!({ "curves": out });
            if let Some(ex) = &exact {
                v["exact"] = ex.iter().map(exact_json).collect();
            }
            common::print(&common::to_json(&v)?)
        }
        Format::Csv | Format::Table => {
            let mut header = vec!["xi", "a0", "wn", "branch", "a1", "sigma", "w", "stability"];
            if exact.is_some() {
                header.push("source");
            }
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
                        if let (Some(_), Some(r)) = (&exact, rows.last_mut()) {
                            r.push("df".into());
                        }
                    }
                }
            }
            for c in exact.iter().flatten() {
                for (k, b) in c.branches.iter().enumerate() {
                    for p in &b.branch.points {
                        rows.push(vec![
                            f(c.xi),
                            f(c.a0),
                            f(c.wn),
                            k.to_string(),
                            f(p.gain),
                            p.sigma.map_or(String::new(), f),
                            f(p.orbit.w),
                            common::enum_name(p.orbit.stability),
                            "exact".into(),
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

/// The JSON of one exact curve: branches (points with `a1`, `sigma`, `w`, period, stability,
/// spectral radius, events; the seed; the end; the describing function's error), bifurcations
/// and failed seeds.
fn exact_json(c: &dfstab::paper::exact::ExactCurve) -> serde_json::Value {
    serde_json::json!({
        "xi": c.xi, "a0": c.a0, "wn": c.wn, "beta_limit_deg": c.beta_limit_deg,
        "branches": c.branches.iter().map(|b| serde_json::json!({
            "seed": b.seed,
            "end": b.branch.end,
            "detail": b.branch.detail,
            "points": b.branch.points.iter().map(|p| serde_json::json!({
                "a1": p.gain, "sigma": p.sigma, "w": p.orbit.w, "period": p.orbit.period,
                "stability": p.orbit.stability, "spectral_radius": p.orbit.spectral_radius,
                "events": p.orbit.events,
            })).collect::<Vec<_>>(),
            "df_error": b.df_error,
        })).collect::<Vec<_>>(),
        "bifurcations": c.bifurcations.iter().map(|b| serde_json::json!({
            "kind": b.kind, "a1": b.point.gain, "sigma": b.point.sigma, "w": b.point.orbit.w,
            "branch": b.branch, "gain_bracket": b.gain_bracket,
        })).collect::<Vec<_>>(),
        "failed_seeds": c.failed_seeds,
    })
}
