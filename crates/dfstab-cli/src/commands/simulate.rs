//! `dfstab simulate`: time simulation of the nonlinear closed loop (the paper's analog computer),
//! with the outcome and the measured oscillation; optionally the time history as CSV.

use std::path::PathBuf;
use std::str::FromStr;

use anyhow::Context;
use std::ops::ControlFlow;

use dfstab::simulate::{
    near_cycle_initial, simulate, simulate_observed, Disturbance, InitialState, SimResult,
    SimSettings, Simulation,
};

use crate::common::{self, Format, LoopArgs, VehicleArg};
use crate::limits;
use crate::output::OutFile;

/// The `--disturbance` value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisturbanceArg(pub Disturbance);

impl FromStr for DisturbanceArg {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let parts: Vec<&str> = s.split(':').map(str::trim).collect();
        let num = |t: &str, what: &str| -> Result<f64, String> {
            let v: f64 = t
                .parse()
                .map_err(|_| format!("{what} `{t}` is not a number"))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("{what} `{t}` is not finite"))
            }
        };
        let pos = |t: &str, what: &str| -> Result<f64, String> {
            let v = num(t, what)?;
            if v > 0.0 {
                Ok(v)
            } else {
                Err(format!("{what} `{t}` must be > 0"))
            }
        };
        let d = match parts.as_slice() {
            ["none"] => Disturbance::None,
            ["attitude-step", deg] => Disturbance::AttitudeStep {
                deg: num(deg, "attitude-step DEG")?,
            },
            ["attitude-pulse", deg, sec] => Disturbance::AttitudePulse {
                deg: num(deg, "attitude-pulse DEG")?,
                seconds: pos(sec, "attitude-pulse SECONDS")?,
            },
            ["moment-pulse", acc, sec] => Disturbance::MomentPulse {
                rad_s2: num(acc, "moment-pulse RAD_S2")?,
                seconds: pos(sec, "moment-pulse SECONDS")?,
            },
            _ => {
                return Err(format!(
                    "`{s}`: expected none, attitude-step:DEG, attitude-pulse:DEG:SECONDS or \
                     moment-pulse:RAD_S2:SECONDS"
                ))
            }
        };
        Ok(DisturbanceArg(d))
    }
}

/// The `--near-cycle SIGMA:W` value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleArg {
    /// Amplitude ratio `beta0 / beta_l`.
    pub sigma: f64,
    /// Frequency, rad/s.
    pub w: f64,
}

impl FromStr for CycleArg {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (a, b) = s
            .split_once(':')
            .ok_or_else(|| format!("`{s}`: expected SIGMA:W"))?;
        let parse = |t: &str, what: &str| -> Result<f64, String> {
            match t.trim().parse::<f64>() {
                Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
                _ => Err(format!("{what} `{t}` must be a finite number > 0")),
            }
        };
        Ok(CycleArg {
            sigma: parse(a, "SIGMA")?,
            w: parse(b, "W")?,
        })
    }
}

/// Arguments of `dfstab simulate`.
///
/// Integrates eqs. (1)-(6) with gamma = sin(beta) and the engine stops of eq. (4) (impact, dwell,
/// release) at relative tolerance 1e-10, then classifies the end of the run as equilibrium, limit
/// cycle, (non-periodic) oscillation or divergence and measures the oscillation over the last
/// half of the run: sigma = fundamental of beta_c / beta_l, its frequency w, the bias of beta_c,
/// the time on the stops and the attitude amplitude.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    lp: LoopArgs,
    /// Initial attitude theta, degrees.
    #[arg(long, default_value_t = 5.0, allow_hyphen_values = true)]
    theta0_deg: f64,
    /// Initial pitch rate theta', deg/s.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    theta_dot0_deg_s: f64,
    /// Initial engine angle beta, degrees (|beta| <= beta_l).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    beta_init_deg: f64,
    /// Initial engine rate beta', deg/s.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    beta_dot0_deg_s: f64,
    /// Initial normal velocity y', in/s.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    y_dot0: f64,
    /// Start on the linearised limit cycle of a harmonic-balance prediction instead of the initial
    /// state above: SIGMA:W (amplitude ratio beta0/beta_l, frequency in rad/s).
    #[arg(long, value_name = "SIGMA:W")]
    near_cycle: Option<CycleArg>,
    /// External disturbance from t = 0: `none`; `attitude-step:DEG` (programmed attitude theta_p,
    /// degrees); `attitude-pulse:DEG:SECONDS` (theta_p = DEG for SECONDS, then 0);
    /// `moment-pulse:RAD_S2:SECONDS` (external pitching moment, as an added pitch acceleration in
    /// rad/s^2, for SECONDS; a gust stand-in).
    #[arg(long, default_value = "none", allow_hyphen_values = true)]
    disturbance: DisturbanceArg,
    /// Simulated time, s.
    #[arg(long, default_value_t = 300.0, allow_hyphen_values = true)]
    t_end: f64,
    /// Relative tolerance of the integration.
    #[arg(long, default_value_t = 1e-10, allow_hyphen_values = true)]
    rtol: f64,
    /// Limit cycle when the relative cycle-to-cycle change is at most this.
    #[arg(long, default_value_t = 1e-6, allow_hyphen_values = true)]
    cycle_tol: f64,
    /// Fraction of the run, at its end, used for the analysis, in (0, 1].
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    window_fraction: f64,
    /// Write the time history to FILE as CSV: t [s], y_dot [in/s], theta [rad], theta_dot [rad/s],
    /// beta [rad], beta_dot [rad/s], beta_c [rad], on_stop (0/1); samples every --sample-dt plus
    /// the states just before and after every event.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Sample interval of the --csv time history, s.
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true)]
    sample_dt: f64,
    #[command(flatten)]
    vehicle: VehicleArg,
    /// With --loop: the initial state of the loop's linear part, one value per state (default:
    /// 0.01 in the first state, 0 elsewhere; the element starts at rest).
    #[arg(
        long,
        value_name = "LIST",
        requires = "loop_file",
        allow_hyphen_values = true
    )]
    x0: Option<crate::common::NumList>,
    #[command(flatten)]
    looparg: crate::general::LoopFileArg,
    /// Output format of the summary.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

const HISTORY_HEADER: [&str; 8] = [
    "t",
    "y_dot",
    "theta",
    "theta_dot",
    "beta",
    "beta_dot",
    "beta_c",
    "on_stop",
];

fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "-".into(), |v| common::sig(v, 6))
}

fn summary_rows(r: &SimResult) -> Vec<(&'static str, String, &'static str)> {
    vec![
        (
            "outcome",
            serde_json::to_value(r.outcome)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default(),
            "",
        ),
        ("sigma", opt(r.sigma), "fundamental of beta_c / beta_l"),
        (
            "sigma_peak",
            opt(r.sigma_peak),
            "half peak-to-peak / beta_l",
        ),
        ("beta0_deg", opt(r.beta0_deg), "deg, fundamental of beta_c"),
        ("w", opt(r.w), "rad/s"),
        ("period", opt(r.period), "s"),
        ("mean_deg", opt(r.mean_deg), "deg, mean of beta_c"),
        ("stop_fraction", opt(r.stop_fraction), "time on the stops"),
        ("theta_amp_deg", opt(r.theta_amp_deg), "deg"),
        (
            "steadiness",
            opt(r.steadiness),
            "spread of cycle amplitudes",
        ),
        ("cycle_change", opt(r.cycle_change), "relative, last cycles"),
        ("cycles", r.cycles.to_string(), "measured"),
        (
            "events",
            r.events.to_string(),
            "impacts + touches + releases",
        ),
        ("steps", r.steps.to_string(), "accepted"),
        ("t_final", common::sig(r.t_final, 6), "s"),
    ]
}

/// Runs the simulation with its time history streamed into `file` as CSV (one row per sample,
/// never the whole history in memory). A write error ends the run; [`OutFile::finish`] reports
/// it.
fn stream_history(
    cfg: &dfstab::simulate::SimConfig,
    file: &mut OutFile,
) -> anyhow::Result<Simulation> {
    let mut w = csv::Writer::from_writer(Vec::with_capacity(256));
    w.write_record(HISTORY_HEADER)?;
    let mut row = String::with_capacity(256);
    let header = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
    file.write(&header);
    let sim = simulate_observed(cfg, &mut |s| {
        use std::fmt::Write as _;
        row.clear();
        let _ = write!(row, "{}", s.t);
        for x in s.state.iter().chain(std::iter::once(&s.beta_c)) {
            let _ = write!(row, ",{x}");
        }
        row.push_str(if s.on_stop { ",1\n" } else { ",0\n" });
        if file.write(row.as_bytes()) {
            ControlFlow::Continue(())
        } else {
            ControlFlow::Break(())
        }
    })?;
    Ok(sim)
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    if let Some(spec) = args
        .looparg
        .spec(|| Ok(crate::general::loop_overrides(&args.lp)))?
    {
        return crate::general::simulate_loop(
            &spec,
            &args.looparg,
            args.t_end,
            args.x0.as_ref(),
            args.format,
        );
    }
    let vehicle = args.vehicle.load()?;
    let mut cfg = args.lp.config();
    cfg.vehicle = vehicle;
    cfg.t_end = args.t_end;
    cfg.disturbance = args.disturbance.0;
    cfg.settings = SimSettings {
        rtol: args.rtol,
        cycle_tol: args.cycle_tol,
        window_fraction: args.window_fraction,
        sample_dt: args.csv.as_ref().map(|_| args.sample_dt),
        ..SimSettings::default()
    };
    cfg.initial = match args.near_cycle {
        Some(c) => near_cycle_initial(&cfg, c.sigma, c.w)?,
        None => InitialState {
            y_dot: args.y_dot0,
            theta_deg: args.theta0_deg,
            theta_dot_deg_s: args.theta_dot0_deg_s,
            beta_deg: args.beta_init_deg,
            beta_dot_deg_s: args.beta_dot0_deg_s,
        },
    };
    if args.csv.is_some() {
        dfstab::error::require_positive("sample_dt", args.sample_dt)?;
    }
    // Stage 1: every check before any work; the output file is opened (so an unwritable path
    // fails at once) only once the configuration is known to be valid.
    cfg.validate()?;
    limits::check_run("t-end", args.t_end, args.lp.wn)?;
    let sim = match &args.csv {
        None => simulate(&cfg)?,
        Some(path) => {
            let samples = args.t_end / args.sample_dt;
            let count = if samples >= 1e30 {
                u128::MAX
            } else {
                samples.ceil() as u128
            };
            limits::check(
                &format!(
                    "--csv history of --t-end {} s every --sample-dt {} s",
                    limits::fnum(args.t_end),
                    limits::fnum(args.sample_dt)
                ),
                count,
                limits::SAMPLES,
            )?;
            let context = || "--csv";
            let mut file = OutFile::create(path).with_context(context)?;
            let sim = stream_history(&cfg, &mut file)?;
            file.finish().with_context(context)?;
            sim
        }
    };
    let r = &sim.result;
    match args.format {
        Format::Json => common::print(&common::to_json(r)?),
        Format::Csv => {
            let rows = summary_rows(r);
            let header: Vec<&str> = rows.iter().map(|x| x.0).collect();
            let values: Vec<String> = rows.into_iter().map(|x| x.1).collect();
            common::print(&common::to_csv(&header, &[values])?)
        }
        Format::Table => {
            let mut s = format!(
                "Closed loop a0 = {}, a1 = {} s, wn = {} rad/s, xi = {}, beta_l = {} deg, {} s \
                 (analysis from t = {} s)\n\n",
                args.lp.a0,
                args.lp.a1,
                args.lp.wn,
                args.lp.xi,
                args.lp.beta_limit,
                args.t_end,
                common::sig(r.window_start, 6)
            );
            let rows: Vec<Vec<String>> = summary_rows(r)
                .into_iter()
                .map(|(k, v, u)| vec![k.to_string(), v, u.to_string()])
                .collect();
            s.push_str(&common::to_table(&["quantity", "value", "meaning"], &rows));
            common::print(&s)
        }
    }
}
