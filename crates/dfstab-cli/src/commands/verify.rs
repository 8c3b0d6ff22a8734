//! `dfstab verify`: predicted limit cycles checked by simulation (the paper's analog-computer
//! checkpoints): stable ones simulated from their linearised cycle, unstable ones bracketed by
//! bisection on the start amplitude, with the saddle cycle measured there; every row with the
//! exact periodic orbit of the simulated motion and its Floquet stability. By default along every
//! branch of `dfstab boundaries` (same parameters); with `--a1` or `--cycle`, at the given gains or
//! predictions.

use std::str::FromStr;

use dfstab::simulate::SimConfig;
use dfstab::verify::{
    verify, verify_balance, verify_boundaries, BoundaryVerifyRow, BoundaryVerifySettings,
    PredictedCycle, VerifyRow, VerifySettings,
};

use crate::common::{self, Format, NumList, VehicleArg};
use crate::{limits, progress};
use dfstab::orbit::PeriodicOrbit;

/// The `--cycle A1:SIGMA:W:stable|unstable` value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleSpec(pub PredictedCycle);

impl FromStr for CycleSpec {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let parts: Vec<&str> = s.split(':').map(str::trim).collect();
        let [a1, sigma, w, kind] = parts.as_slice() else {
            return Err(format!("`{s}`: expected A1:SIGMA:W:stable|unstable"));
        };
        let num = |t: &str, what: &str| -> Result<f64, String> {
            match t.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(format!("{what} `{t}` is not a finite number")),
            }
        };
        let stable = match *kind {
            "stable" => true,
            "unstable" => false,
            other => return Err(format!("`{other}`: expected stable or unstable")),
        };
        Ok(CycleSpec(PredictedCycle {
            a1: num(a1, "A1")?,
            sigma: num(sigma, "SIGMA")?,
            w: num(w, "W")?,
            stable,
        }))
    }
}

/// Predicted limit cycles checked by simulation.
///
/// Without --a1 and --cycle: traces the stability boundaries exactly as `dfstab boundaries` (same
/// --xi, --a0, --wn, --a1-max, --beta-limit, --vehicle), picks up to --points-per-branch points
/// along every branch (evenly in arclength, skipping sigma < 0.05 and points of indeterminate
/// stability), runs each stable one from its linearised cycle (--stable-t-end s) and bisects each
/// unstable one on the start amplitude (--threshold-t-end s per run, to a relative width of 1e-9
/// in at most 52 runs) and finds the saddle cycle between the runs either side. Every row also
/// gets the exact periodic orbit of its motion and its Floquet multipliers (Newton on the
/// Poincaré return map; `dfstab orbit`). With --a1 LIST: every limit cycle harmonic balance finds
/// at those gains, for each (a0, wn), runs of --t-end s. With --cycle: the given predictions.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Attitude gain(s) a0 (dimensionless).
    #[arg(long, default_value = "10,20,30,40,50", allow_hyphen_values = true)]
    a0: NumList,
    /// Engine natural frequency(ies) wn, rad/s.
    #[arg(long, default_value = "2,3,4,5", allow_hyphen_values = true)]
    wn: NumList,
    /// Engine damping ratio xi, in (0, 1).
    #[arg(long, default_value_t = 0.4, allow_hyphen_values = true)]
    xi: f64,
    /// Engine stop angle beta_l, degrees, in (0, 90].
    #[arg(long, default_value_t = 90.0, allow_hyphen_values = true)]
    beta_limit: f64,
    /// Largest rate gain a1 of the traced boundaries, s.
    #[arg(long = "a1-max", default_value_t = 80.0, allow_hyphen_values = true)]
    a1_max: f64,
    /// Boundary points checked per branch at most.
    #[arg(long, default_value_t = 3)]
    points_per_branch: usize,
    /// Boundary mode: simulated time of a stable-point run, s.
    #[arg(long, default_value_t = 300.0, allow_hyphen_values = true)]
    stable_t_end: f64,
    /// Boundary mode: simulated time of each bisection run, s.
    #[arg(long, default_value_t = 200.0, allow_hyphen_values = true)]
    threshold_t_end: f64,
    /// Rate gain(s) a1, s: verify every limit cycle that harmonic balance (`dfstab limit-cycles`)
    /// predicts for them, for each (a0, wn). Lists: `a,b,c` or `start:stop:step`.
    #[arg(long, allow_hyphen_values = true)]
    a1: Option<NumList>,
    /// Instead of (or besides) --a1, a given prediction A1:SIGMA:W:stable|unstable (rate gain a1 in
    /// s, amplitude ratio beta0/beta_l, frequency in rad/s, stability); repeatable; checked for
    /// each (a0, wn).
    #[arg(long, value_name = "A1:SIGMA:W:KIND")]
    cycle: Vec<CycleSpec>,
    /// With --a1 or --cycle: simulated time per run, s.
    #[arg(long, default_value_t = 300.0, allow_hyphen_values = true)]
    t_end: f64,
    /// Relative tolerance on sigma and w for a confirmed stable cycle.
    #[arg(long, default_value_t = 0.1, allow_hyphen_values = true)]
    rel_tol: f64,
    #[command(flatten)]
    vehicle: VehicleArg,
    #[command(flatten)]
    looparg: crate::general::LoopFileArg,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "-".into(), |v| common::sig(v, 5))
}

fn name<T: serde::Serialize>(v: T) -> String {
    common::enum_name(v)
}

/// The rows of `--a1` / `--cycle` mode, with their (a0, wn) context.
fn explicit_rows(
    args: &Args,
    base: &SimConfig,
    settings: &VerifySettings,
) -> anyhow::Result<Vec<BoundaryVerifyRow>> {
    let cycles: Vec<PredictedCycle> = args.cycle.iter().map(|c| c.0).collect();
    let mut out = Vec::new();
    for &wn in &args.wn.0 {
        for &a0 in &args.a0.0 {
            let mut b = base.clone();
            b.a0 = a0;
            b.wn = wn;
            let mut rows: Vec<VerifyRow> = match &args.a1 {
                Some(a1s) => verify_balance(&b, &a1s.0, settings)?,
                None => Vec::new(),
            };
            rows.extend(verify(&b, &cycles, settings)?);
            out.extend(
                rows.into_iter()
                    .enumerate()
                    .map(|(k, row)| BoundaryVerifyRow {
                        a0,
                        wn,
                        branch_index: 0,
                        point_index: k,
                        df_branch: row.branch,
                        threshold_error: row.threshold_sigma.map(|t| t / row.predicted.sigma - 1.0),
                        row,
                    }),
            );
        }
    }
    Ok(out)
}

/// Stage 1: what the user typed, before any work. Regression: `--a1 0`, a negative `--a1` and
/// `--points-per-branch 0` were accepted and gave an empty table.
fn check_args(args: &Args) -> anyhow::Result<()> {
    use dfstab::error::require_positive;
    if let Some(a1s) = &args.a1 {
        for &a1 in &a1s.0 {
            require_positive("a1", a1)?;
        }
    }
    for c in &args.cycle {
        require_positive("cycle a1", c.0.a1)?;
        require_positive("cycle sigma", c.0.sigma)?;
        require_positive("cycle w", c.0.w)?;
    }
    if args.points_per_branch == 0 {
        anyhow::bail!("invalid parameter `points-per-branch` = 0: must be >= 1");
    }
    require_positive("rel-tol", args.rel_tol)?;
    let (n_a0, n_wn) = (args.a0.0.len(), args.wn.0.len());
    let wn_max = args.wn.0.iter().copied().fold(0.0, f64::max);
    if args.a1.is_none() && args.cycle.is_empty() {
        limits::check_engine_wn("wn", &args.wn.0)?;
        // At least one branch per (a0, wn), each with up to points-per-branch verified points.
        let ppb = args.points_per_branch;
        limits::check(
            &format!("verify boundaries a0 x wn x points-per-branch = {n_a0} x {n_wn} x {ppb}"),
            limits::product(&[n_a0, n_wn, ppb]),
            limits::CURVES,
        )?;
        require_positive("stable-t-end", args.stable_t_end)?;
        require_positive("threshold-t-end", args.threshold_t_end)?;
        limits::check_run("stable-t-end", args.stable_t_end, wn_max)?;
        limits::check_run("threshold-t-end", args.threshold_t_end, wn_max)?;
    } else {
        if args.a1.is_some() {
            limits::check_engine_wn("wn", &args.wn.0)?;
        }
        let per_pair = args.a1.as_ref().map_or(0, |l| l.0.len()) + args.cycle.len();
        limits::check(
            &format!("verify runs a0 x wn x (a1 + cycles) = {n_a0} x {n_wn} x {per_pair}"),
            limits::product(&[n_a0, n_wn, per_pair]),
            limits::CURVES,
        )?;
        require_positive("t-end", args.t_end)?;
        limits::check_run("t-end", args.t_end, wn_max)?;
    }
    Ok(())
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    if let Some(spec) = args
        .looparg
        .spec(|| crate::general::sweep_overrides(&args.a0, args.xi, &args.wn, args.beta_limit))?
    {
        return crate::general::verify_loop(
            &spec,
            &args.looparg,
            args.a1.as_ref(),
            args.t_end,
            args.rel_tol,
            args.format,
        );
    }
    check_args(args)?;
    let mut base = SimConfig::new(args.xi, args.wn.0[0], args.a0.0[0], 0.0);
    base.vehicle = args.vehicle.load()?;
    base.beta_limit_deg = args.beta_limit;
    base.t_end = args.t_end;
    let settings = VerifySettings {
        rel_tol: args.rel_tol,
        ..VerifySettings::default()
    };
    let boundary_mode = args.a1.is_none() && args.cycle.is_empty();
    let rows = if boundary_mode {
        let bs = BoundaryVerifySettings {
            a1_max: args.a1_max,
            points_per_branch: args.points_per_branch,
            stable_t_end: args.stable_t_end,
            threshold_t_end: args.threshold_t_end,
            verify: VerifySettings {
                rel_tol: args.rel_tol,
                ..BoundaryVerifySettings::default().verify
            },
            ..BoundaryVerifySettings::default()
        };
        let bar = progress::bar(0, "points", false);
        let tick = |done: usize, total: usize| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        };
        let rows = verify_boundaries(&base, &args.a0.0, &args.wn.0, &bs, &tick)?;
        bar.finish_and_clear();
        rows
    } else {
        explicit_rows(args, &base, &settings)?
    };
    if args.format == Format::Json {
        return common::print(&common::to_json(&rows)?);
    }
    let header = [
        "a0",
        "wn",
        "branch",
        "a1",
        "df_branch",
        "predicted",
        "sigma_pred",
        "w_pred",
        "verdict",
        "outcome",
        "sigma_sim",
        "w_sim",
        "sigma_err",
        "w_err",
        "threshold_sigma",
        "threshold_err",
        "orbit_sigma",
        "orbit_w",
        "orbit_stability",
        "orbit_rho",
    ];
    let table: Vec<Vec<String>> = rows
        .iter()
        .map(|br| {
            let r = &br.row;
            let p = &r.predicted;
            let sim = r.simulated.as_ref();
            let orbit_if =
                |cond: bool, f: fn(&PeriodicOrbit) -> f64| r.orbit.as_ref().filter(|_| cond).map(f);
            vec![
                common::num(br.a0),
                common::num(br.wn),
                if boundary_mode {
                    br.branch_index.to_string()
                } else {
                    "-".into()
                },
                common::sig(p.a1, 5),
                r.branch.map_or_else(|| "-".into(), |b| b.to_string()),
                if p.stable { "stable" } else { "unstable" }.into(),
                common::sig(p.sigma, 5),
                common::sig(p.w, 5),
                name(r.verdict),
                sim.map_or_else(
                    || {
                        r.threshold_outcomes
                            .map_or("-".into(), |(a, b)| format!("{}/{}", name(a), name(b)))
                    },
                    |s| name(s.outcome),
                ),
                // Unstable rows: the saddle cycle measured at the threshold.
                opt(sim
                    .and_then(|s| s.sigma)
                    .or(orbit_if(!p.stable, |o| o.sigma))),
                opt(sim.and_then(|s| s.w).or(orbit_if(!p.stable, |o| o.w))),
                opt(r.sigma_error),
                opt(r.w_error),
                opt(r.threshold_sigma),
                opt(br.threshold_error),
                opt(r.orbit.as_ref().map(|o| o.sigma)),
                opt(r.orbit.as_ref().map(|o| o.w)),
                r.orbit
                    .as_ref()
                    .map_or_else(|| "-".into(), |o| name(o.stability)),
                opt(r.orbit.as_ref().map(|o| o.spectral_radius)),
            ]
        })
        .collect();
    if args.format == Format::Csv {
        return common::print(&common::to_csv(&header, &table)?);
    }
    let runs = if boundary_mode {
        format!(
            "boundary points, {} s stable runs, {} s bisection runs",
            args.stable_t_end, args.threshold_t_end
        )
    } else {
        format!("{} s per run", args.t_end)
    };
    let mut s = format!(
        "Predicted limit cycles against simulation: xi = {}, beta_l = {} deg, {runs}\n\n",
        args.xi, args.beta_limit
    );
    s.push_str(&common::to_table(&header, &table));
    s.push_str(
        "\nsigma_sim, w_sim: the settled run (stable predictions) or the saddle cycle measured at the \
         threshold (unstable ones); *_err = simulated / predicted - 1. orbit_*: the exact periodic \
         orbit of the simulated motion (Newton on the return map), its Floquet stability and \
         spectral radius rho (stable when rho < 1).\n",
    );
    common::print(&s)
}
