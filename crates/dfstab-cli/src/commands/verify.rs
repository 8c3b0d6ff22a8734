//! `dfstab verify`: predicted limit cycles checked in the time domain (the paper's analog-computer
//! checkpoints): stable ones simulated from their linearised cycle, unstable ones bracketed by
//! bisection on the start amplitude, with the saddle cycle measured there; every row with the
//! exact periodic orbit of the simulated motion and its Floquet stability. By default along every
//! branch of the loop's stability boundaries in its gain; with `--a1`/`--gain` or `--cycle`, at
//! the given gains or predictions. Any loop: the paper's (its flags) or a loop file's.

use std::str::FromStr;

use anyhow::{bail, Result};
use dfstab::feedback::Loop;
use dfstab::verify::{
    verify_boundaries, verify_loop, verify_predictions, BoundaryVerifySettings, LoopVerifySettings,
    Prediction, VerifyRow, VerifySettings,
};

use super::time_domain::{self, Cell, LoopOutput};
use crate::common::{Format, NumList, VehicleArg};
use crate::general::{given, LoopFileArg};
use crate::{limits, progress};

/// The `--cycle GAIN:SIGMA:W:stable|unstable` value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleSpec(pub Prediction);

impl FromStr for CycleSpec {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let parts: Vec<&str> = s.split(':').map(str::trim).collect();
        let [gain, sigma, w, kind] = parts.as_slice() else {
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
        Ok(CycleSpec(Prediction {
            gain: num(gain, "A1")?,
            sigma: num(sigma, "SIGMA")?,
            w: num(w, "W")?,
            stable,
            branch: None,
        }))
    }
}

/// Predicted limit cycles checked in the time domain.
///
/// Without --a1 (--gain) and --cycle: traces the loop's stability boundaries in its gain (as
/// `dfstab boundaries`, up to --a1-max), picks up to --points-per-branch points along every
/// branch (evenly in arclength, skipping sigma < 0.05 and points of indeterminate stability),
/// runs each stable one from its linearised cycle (--stable-t-end s) and bisects each unstable
/// one on the start amplitude (--threshold-t-end s per run) and finds the saddle cycle between the
/// runs either side. Every row also gets the exact periodic orbit of its motion and its Floquet
/// multipliers (Newton on the Poincaré return map; `dfstab orbit`). With --a1 LIST (--gain with
/// --loop): every limit cycle harmonic balance finds at those gains, runs of --t-end s. With
/// --cycle: the given predictions. The paper's flags verify the loops of every (a0, wn).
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
    /// Largest gain (a1, s, for vehicle loops) of the traced boundaries.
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
    /// Instead of (or besides) --a1, a given prediction A1:SIGMA:W:stable|unstable (the gain, a1 in
    /// s for vehicle loops; the amplitude ratio, beta0/beta_l for the engine, the amplitude of e
    /// otherwise; frequency in rad/s; stability); repeatable; checked on every loop.
    #[arg(long, value_name = "A1:SIGMA:W:KIND")]
    cycle: Vec<CycleSpec>,
    /// With --a1 or --cycle: simulated time per run, s.
    #[arg(long, default_value_t = 300.0, allow_hyphen_values = true)]
    t_end: f64,
    /// Relative tolerance on the amplitude and w for a confirmed stable cycle.
    #[arg(long, default_value_t = 0.1, allow_hyphen_values = true)]
    rel_tol: f64,
    #[command(flatten)]
    vehicle: VehicleArg,
    #[command(flatten)]
    looparg: LoopFileArg,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// Stage 1: what the user typed, before any work. Regression: `--a1 0`, a negative `--a1` and
/// `--points-per-branch 0` were accepted and gave an empty table.
fn check_args(args: &Args, boundary_mode: bool, n_loops: usize) -> Result<()> {
    use dfstab::error::require_positive;
    if let Some(a1s) = &args.a1 {
        for &a1 in &a1s.0 {
            require_positive("a1", a1)?;
        }
    }
    for c in &args.cycle {
        require_positive("cycle a1", c.0.gain)?;
        require_positive("cycle sigma", c.0.sigma)?;
        require_positive("cycle w", c.0.w)?;
    }
    if args.points_per_branch == 0 {
        bail!("invalid parameter `points-per-branch` = 0: must be >= 1");
    }
    require_positive("rel-tol", args.rel_tol)?;
    let wn_max = args.wn.0.iter().copied().fold(0.0, f64::max);
    if boundary_mode {
        args.wn
            .0
            .iter()
            .try_for_each(|&w| dfstab::describing::check_wn(w))?;
        let ppb = args.points_per_branch;
        limits::check(
            &format!("verify boundaries loops x points-per-branch = {n_loops} x {ppb}"),
            limits::product(&[n_loops, ppb]),
            limits::CURVES,
        )?;
        require_positive("a1-max", args.a1_max)?;
        require_positive("stable-t-end", args.stable_t_end)?;
        require_positive("threshold-t-end", args.threshold_t_end)?;
        limits::check_run("stable-t-end", args.stable_t_end, wn_max)?;
        limits::check_run("threshold-t-end", args.threshold_t_end, wn_max)?;
    } else {
        if args.a1.is_some() {
            args.wn
                .0
                .iter()
                .try_for_each(|&w| dfstab::describing::check_wn(w))?;
        }
        let per_loop = args.a1.as_ref().map_or(0, |l| l.0.len())
            + args.looparg.gain.as_ref().map_or(0, |l| l.0.len())
            + args.cycle.len();
        limits::check(
            &format!("verify runs loops x (gains + cycles) = {n_loops} x {per_loop}"),
            limits::product(&[n_loops, per_loop]),
            limits::CURVES,
        )?;
        require_positive("t-end", args.t_end)?;
        limits::check_run("t-end", args.t_end, wn_max)?;
    }
    Ok(())
}

/// The loops of the arguments: one per (wn, a0) of the paper's flags (`wn` outer), or the loop
/// file's (with single values typed beside it as overrides).
fn loops(args: &Args) -> Result<Vec<Loop>> {
    let single =
        |flag: &str, list: &NumList| -> Result<Option<f64>> { crate::general::single(flag, list) };
    if args.looparg.loop_file.is_some() {
        if let (Some(_), Some(_)) = (&args.vehicle.vehicle, &args.looparg.loop_file) {
            bail!("--vehicle cannot be used with --loop: a loop file names its own vehicle");
        }
        if args.a1.is_some() && args.looparg.gain.is_some() {
            bail!("--a1 and --gain both set the gain: give one");
        }
        let o = dfstab::loopfile::Overrides {
            a0: single("--a0", &args.a0)?,
            a1: None,
            xi: crate::general::typed("--xi", args.xi),
            wn: single("--wn", &args.wn)?,
            beta_limit_deg: crate::general::typed("--beta-limit", args.beta_limit),
        };
        let spec = args.looparg.spec(|| Ok(o))?.expect("a loop file");
        if matches!(spec, dfstab::loopfile::LoopSpec::General { .. }) {
            for flag in ["--a0", "--a1", "--xi", "--wn", "--beta-limit"] {
                if given(flag) {
                    bail!(
                        "{flag} applies to vehicle loops only; a [linear] loop file has its own \
                         parameters (--gain sets its gain)"
                    );
                }
            }
        }
        return Ok(vec![spec.build()?]);
    }
    let vehicle = dfstab::plant::VehicleLoop::rigid(args.vehicle.load()?);
    let mut out = Vec::new();
    for &wn in &args.wn.0 {
        for &a0 in &args.a0.0 {
            let a1 = args
                .a1
                .as_ref()
                .and_then(|l| l.0.first().copied())
                .unwrap_or(time_domain::PAPER_A1);
            let spec = dfstab::loopfile::LoopSpec::Vehicle {
                plant: vehicle.clone(),
                a0,
                a1,
                xi: args.xi,
                wn,
                beta_limit_deg: args.beta_limit,
            };
            out.push(spec.build().map_err(|e| match e {
                dfstab::Error::InvalidParameter {
                    name,
                    value,
                    allowed,
                } if name == "beta_limit_deg" => {
                    dfstab::Error::invalid("beta_limit", value, allowed)
                }
                other => other,
            })?);
        }
    }
    Ok(out)
}

/// The columns of a row (after `loop`).
fn header(engine: bool) -> Vec<&'static str> {
    let mut h = vec![
        "branch",
        "point",
        "gain",
        "df_branch",
        "predicted",
        "predicted_amplitude",
    ];
    if engine {
        h.push("predicted_sigma");
    }
    h.extend(["predicted_w", "verdict", "outcome", "simulated_amplitude"]);
    if engine {
        h.push("simulated_sigma");
    }
    h.extend([
        "simulated_w",
        "amplitude_error",
        "w_error",
        "threshold_amplitude",
    ]);
    if engine {
        h.push("threshold_sigma");
    }
    h.extend(["threshold_error", "orbit_amplitude"]);
    if engine {
        h.push("orbit_sigma");
    }
    h.extend([
        "orbit_w",
        "orbit_stability",
        "orbit_rho",
        "stability_agrees",
    ]);
    h
}

/// One row's cells: the settled run (stable predictions) or the saddle measured at the
/// threshold (unstable ones) as the simulated motion.
fn cells(place: Option<(usize, usize)>, r: &VerifyRow, engine: bool) -> Vec<Cell> {
    let sim = r.simulated.as_ref();
    let saddle = r.orbit.as_ref().filter(|_| !r.predicted_stable);
    let outcome = match (sim, r.threshold_outcomes) {
        (Some(s), _) => crate::common::enum_name(s.outcome),
        (None, Some((a, b))) => format!(
            "{}/{}",
            crate::common::enum_name(a),
            crate::common::enum_name(b)
        ),
        _ => String::new(),
    };
    let opt_int = |x: Option<usize>| x.map_or(Cell::Text(String::new()), Cell::Int);
    let mut v = vec![
        opt_int(place.map(|p| p.0)),
        opt_int(place.map(|p| p.1)),
        Cell::Num(r.gain),
        Cell::Text(r.branch.map(|b| b.to_string()).unwrap_or_default()),
        Cell::Text(
            if r.predicted_stable {
                "stable"
            } else {
                "unstable"
            }
            .into(),
        ),
        Cell::Num(r.predicted_amplitude),
    ];
    if engine {
        v.push(Cell::Num(r.predicted_ratio()));
    }
    v.extend([
        Cell::Num(r.predicted_w),
        Cell::name(r.verdict),
        Cell::Text(outcome),
        Cell::Opt(
            sim.and_then(|s| s.amplitude)
                .or(saddle.map(|o| o.amplitude)),
        ),
    ]);
    if engine {
        v.push(Cell::Opt(
            sim.and_then(|s| s.sigma())
                .or(saddle.and_then(|o| o.sigma())),
        ));
    }
    v.extend([
        Cell::Opt(sim.and_then(|s| s.w).or(saddle.map(|o| o.w))),
        Cell::Opt(r.amplitude_error),
        Cell::Opt(r.w_error),
        Cell::Opt(r.threshold_amplitude),
    ]);
    if engine {
        v.push(Cell::Opt(r.threshold_sigma()));
    }
    v.extend([
        Cell::Opt(r.threshold_error),
        Cell::Opt(r.orbit.as_ref().map(|o| o.amplitude)),
    ]);
    if engine {
        v.push(Cell::Opt(r.orbit.as_ref().and_then(|o| o.sigma())));
    }
    v.extend([
        Cell::Opt(r.orbit.as_ref().map(|o| o.w)),
        Cell::Text(
            r.orbit
                .as_ref()
                .map_or(String::new(), |o| crate::common::enum_name(o.stability)),
        ),
        Cell::Opt(r.orbit.as_ref().map(|o| o.spectral_radius)),
        Cell::Text(r.stability_agrees.map_or(String::new(), |a| a.to_string())),
    ]);
    v
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    let gains = args.looparg.gain.as_ref().or(args.a1.as_ref());
    let boundary_mode = gains.is_none() && args.cycle.is_empty();
    let n_loops = if args.looparg.loop_file.is_some() {
        1
    } else {
        args.a0.0.len() * args.wn.0.len()
    };
    check_args(args, boundary_mode, n_loops)?;
    let loops = loops(args)?;
    let engine = loops.first().is_some_and(|l| l.element.is_engine());
    let bar = progress::bar(0, "points", false);
    let mut outs = Vec::new();
    for l in &loops {
        let mut out = LoopOutput::default();
        if boundary_mode {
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
            let tick = |done: usize, total: usize| {
                bar.set_length(total as u64);
                bar.set_position(done as u64);
            };
            let rows = verify_boundaries(l, &bs, &tick)?;
            out.rows = rows
                .iter()
                .map(|b| cells(Some((b.branch_index, b.point_index)), &b.row, engine))
                .collect();
            out.key("rows", &rows)?;
        } else {
            let mut settings = LoopVerifySettings {
                t_end: args.t_end,
                threshold_t_end: args.t_end,
                ..LoopVerifySettings::default()
            };
            settings.verify.rel_tol = args.rel_tol;
            let mut rows = match gains {
                Some(g) => verify_loop(l, &g.0, &settings)?,
                None => Vec::new(),
            };
            let cycles: Vec<Prediction> = args.cycle.iter().map(|c| c.0).collect();
            rows.extend(verify_predictions(l, &cycles, &settings)?);
            out.rows = rows.iter().map(|r| cells(None, r, engine)).collect();
            out.key("rows", &rows)?;
        }
        outs.push(out);
    }
    bar.finish_and_clear();
    let refs: Vec<&Loop> = loops.iter().collect();
    let mut varying = Vec::new();
    if args.looparg.loop_file.is_none() {
        let per = |f: fn(&Loop) -> f64| loops.iter().map(f).collect::<Vec<f64>>();
        if args.wn.0.len() > 1 {
            varying.push(("wn", per(time_domain::wn_of)));
        }
        if args.a0.0.len() > 1 {
            varying.push(("a0", per(|l| l.a0.unwrap_or(f64::NAN))));
        }
    }
    let runs = if boundary_mode {
        format!(
            "boundary points, {} s stable runs, {} s bisection runs",
            args.stable_t_end, args.threshold_t_end
        )
    } else {
        format!("{} s per run", args.t_end)
    };
    time_domain::print_varying(
        args.format,
        &refs,
        &varying,
        &header(engine),
        outs,
        &format!("Predicted limit cycles against the time domain ({runs})"),
        "simulated_*: the settled run (stable predictions) or the saddle cycle measured at the \
         threshold (unstable ones); *_error = simulated / predicted - 1. orbit_*: the exact \
         periodic orbit of the simulated motion (Newton on the return map), its Floquet stability \
         and spectral radius rho (stable when rho < 1). Loops: see the JSON output.",
    )
}
