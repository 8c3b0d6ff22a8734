//! `dfstab limit-cycles`: every limit cycle of the loop with the engine with stops (eqs. (27)-(28),
//! figure 10), its stability and the figure-11 verdict, for each rate gain.

use anyhow::Result;
use dfstab::balance::{case, DfTable, SearchBox, Stability, Verdict};
use dfstab::describing::EngineDf;
use dfstab::describing::DEFAULT_BETA_LIMIT_DEG;
use rayon::prelude::*;

use crate::common::{self, Format, NumList, VehicleArg};
use crate::{limits, progress};

/// Limit cycles of 1 + N G = 0 (eqs. 27-28): amplitude ratio sigma, frequency, stability, verdict.
///
/// Searches sigma in [0.01, 5] and w in [0.05, 20] rad/s on the default (attracting) branch of the
/// engine's describing function, plus coexisting branches met at the roots. `stability` is the sign
/// of the harmonic-balance Jacobian (stable: larger amplitudes decay); `harmonic_ratio` is the largest
/// higher harmonic of gamma passed through G relative to the fundamental (filter hypothesis).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Attitude gain a0 (dimensionless).
    #[arg(long, default_value = "20")]
    a0: NumList,
    /// Rate gain(s) a1, s; a list `a,b,c` or `start:stop:step`.
    #[arg(long, default_value = "12,35")]
    a1: NumList,
    /// Engine natural frequency wn, rad/s.
    #[arg(long, default_value = "2")]
    wn: NumList,
    /// Engine damping ratio xi, in (0, 1).
    #[arg(long, default_value_t = 0.4)]
    xi: f64,
    /// Stop angle beta_l, degrees in (0, 90].
    #[arg(long = "beta-limit", value_name = "DEG", default_value_t = DEFAULT_BETA_LIMIT_DEG)]
    beta_limit: f64,
    /// Search every coexisting describing-function branch (every periodic steady state of the
    /// engine, attracting or not: multi-impact, asymmetric, unstable ones too). Without it the
    /// default attracting branch is searched, plus the dwell and touching branches that coexist
    /// with the linear response just below grazing (the jump band). Slower (about 0.3 ms per value
    /// of N instead of a few microseconds).
    #[arg(long)]
    all_branches: bool,
    #[command(flatten)]
    vehicle: VehicleArg,
    #[command(flatten)]
    looparg: crate::general::LoopFileArg,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

#[derive(serde::Serialize)]
struct CycleOut {
    sigma: f64,
    w: f64,
    beta0_deg: f64,
    stability: Stability,
    branch: dfstab::labels::BranchLabel,
    residual: f64,
    harmonic_ratio: Option<f64>,
}

#[derive(serde::Serialize)]
struct CaseOut {
    a0: f64,
    a1: f64,
    wn: f64,
    xi: f64,
    beta_limit_deg: f64,
    linearly_stable: bool,
    limit_cycles: Vec<CycleOut>,
    verdict: Verdict,
}

fn verdict_text(v: &Verdict) -> String {
    match v {
        Verdict::Stable => "stable".into(),
        Verdict::StableBelow { sigma } => {
            format!("stable below sigma = {}", common::sig(*sigma, 4))
        }
        Verdict::StableLimitCycle { sigma, w } => format!(
            "stable limit cycle sigma = {}, w = {}",
            common::sig(*sigma, 4),
            common::sig(*w, 4)
        ),
        Verdict::Divergent => "divergent".into(),
    }
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    if let Some(spec) = args
        .looparg
        .spec(|| crate::general::sweep_overrides(&args.a0, args.xi, &args.wn, args.beta_limit))?
    {
        return crate::general::limit_cycles(
            &spec,
            &args.looparg,
            Some(&args.a1),
            args.all_branches,
            args.format,
        );
    }
    let plant = args.vehicle.load()?.plant()?;
    limits::check_engine_wn("wn", &args.wn.0)?;
    let count = limits::product(&[args.a0.0.len(), args.a1.0.len(), args.wn.0.len()]);
    let what = format!(
        "limit-cycles cases a0 x a1 x wn = {} x {} x {}",
        args.a0.0.len(),
        args.a1.0.len(),
        args.wn.0.len()
    );
    limits::check(&what, count, limits::SLOW_POINTS)?;
    limits::check_memory(&what, count, 1_000)?;
    let nls = args
        .wn
        .0
        .iter()
        .map(|&wn| {
            EngineDf::new(args.xi, wn, args.beta_limit).map(|nl| {
                if args.all_branches {
                    nl.with_every_branch()
                } else {
                    nl
                }
            })
        })
        .collect::<dfstab::Result<Vec<_>>>()?;
    let tables = nls
        .iter()
        .map(|nl| DfTable::new(nl, SearchBox::default()))
        .collect::<dfstab::Result<Vec<_>>>()?;
    let jobs: Vec<(usize, f64, f64)> = (0..nls.len())
        .flat_map(|i| {
            args.a0
                .0
                .iter()
                .flat_map(move |&a0| args.a1.0.iter().map(move |&a1| (i, a0, a1)))
        })
        .collect();
    let bar = progress::bar(jobs.len() as u64, "cases", false);
    let cases = jobs
        .par_iter()
        .map(|&(i, a0, a1)| {
            bar.inc(1);
            let wn = nls[i].wn;
            let c = case(&tables[i], &plant, args.xi, wn, a0, a1)?;
            Ok(CaseOut {
                a0,
                a1,
                wn,
                xi: args.xi,
                beta_limit_deg: args.beta_limit,
                linearly_stable: c.linearly_stable,
                limit_cycles: c
                    .limit_cycles
                    .cycles
                    .into_iter()
                    .map(|l| CycleOut {
                        sigma: l.sigma,
                        w: l.w,
                        beta0_deg: l.beta0_deg,
                        stability: l.stability,
                        branch: l.branch,
                        residual: l.residual,
                        harmonic_ratio: l.harmonic_ratio,
                    })
                    .collect(),
                verdict: c.verdict,
            })
        })
        .collect::<dfstab::Result<Vec<_>>>()?;
    bar.finish_and_clear();
    match args.format {
        Format::Json => common::print(&common::to_json(&serde_json::json!({ "cases": cases }))?),
        Format::Csv | Format::Table => {
            let header = [
                "a0",
                "a1",
                "wn",
                "xi",
                "beta_limit_deg",
                "sigma",
                "w",
                "beta0_deg",
                "stability",
                "branch",
                "residual",
                "harmonic_ratio",
                "verdict",
            ];
            let csv = args.format == Format::Csv;
            let f = |x: f64| {
                if csv {
                    common::num(x)
                } else {
                    common::sig(x, 5)
                }
            };
            let mut rows = Vec::new();
            for c in &cases {
                let head = vec![f(c.a0), f(c.a1), f(c.wn), f(c.xi), f(c.beta_limit_deg)];
                let v = verdict_text(&c.verdict);
                if c.limit_cycles.is_empty() {
                    let mut r = head.clone();
                    r.extend([
                        "".into(),
                        "".into(),
                        "".into(),
                        "none".into(),
                        "".into(),
                        "".into(),
                        "".into(),
                        v.clone(),
                    ]);
                    rows.push(r);
                }
                for l in &c.limit_cycles {
                    let mut r = head.clone();
                    r.extend([
                        f(l.sigma),
                        f(l.w),
                        f(l.beta0_deg),
                        format!("{:?}", l.stability).to_lowercase(),
                        l.branch.to_string(),
                        format!("{:.1e}", l.residual),
                        l.harmonic_ratio.map_or(String::new(), f),
                        v.clone(),
                    ]);
                    rows.push(r);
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
