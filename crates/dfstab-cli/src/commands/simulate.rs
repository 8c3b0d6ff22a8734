//! `dfstab simulate`: time simulation of the nonlinear closed loop (the paper's analog computer),
//! with the outcome and the measured oscillation; optionally the time history as CSV.

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::str::FromStr;

use anyhow::{bail, Context};
use dfstab::ode::Tolerances;
use dfstab::time::input::Disturbance;
use dfstab::time::sim::{simulate_observed, TimeSimResult, TimeSimSettings, TimeSimulation};
use dfstab::time::TimeLoop;

use super::time_domain::{self, Cell, LoopOutput, StartArgs};
use crate::common::{Format, LoopArgs, VehicleArg};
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
            ["reference-step", v] => Disturbance::ReferenceStep {
                value: num(v, "reference-step VALUE")?,
            },
            ["reference-pulse", v, sec] => Disturbance::ReferencePulse {
                value: num(v, "reference-pulse VALUE")?,
                seconds: pos(sec, "reference-pulse SECONDS")?,
            },
            ["input-step", v] => Disturbance::InputStep {
                value: num(v, "input-step VALUE")?,
            },
            ["input-pulse", v, sec] => Disturbance::InputPulse {
                value: num(v, "input-pulse VALUE")?,
                seconds: pos(sec, "input-pulse SECONDS")?,
            },
            _ => {
                return Err(format!(
                    "`{s}`: expected none, attitude-step:DEG, attitude-pulse:DEG:SECONDS, \
                     moment-pulse:RAD_S2:SECONDS, reference-step:VALUE, \
                     reference-pulse:VALUE:SECONDS, input-step:VALUE or input-pulse:VALUE:SECONDS"
                ))
            }
        };
        Ok(DisturbanceArg(d))
    }
}

/// Arguments of `dfstab simulate`.
///
/// Integrates the closed loop event-exactly (the paper's loop: eqs. (1)-(6) with gamma =
/// sin(beta) and the engine stops of eq. (4): impact, dwell, release; any loop of --loop FILE
/// likewise) at relative tolerance 1e-10, then classifies the end of the run as equilibrium,
/// limit cycle, (non-periodic) oscillation or divergence and measures the oscillation over the
/// last half of the run: the fundamental of the element's input e (beta_c for the engine, with
/// sigma = fundamental / beta_l), its frequency w, the bias, and for the engine the time on the
/// stops and the events, for vehicles the attitude amplitude.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    lp: LoopArgs,
    #[command(flatten)]
    start: StartArgs,
    /// External disturbance from t = 0. Vehicle loops: `attitude-step:DEG` (programmed attitude
    /// theta_p, degrees, eq. (5)); `attitude-pulse:DEG:SECONDS` (theta_p = DEG for SECONDS, then
    /// 0); `moment-pulse:RAD_S2:SECONDS` (external pitching moment, as an added pitch
    /// acceleration in rad/s^2, for SECONDS; a gust stand-in). Any loop: `reference-step:VALUE`,
    /// `reference-pulse:VALUE:SECONDS` (added to the element's input e),
    /// `input-step:VALUE`, `input-pulse:VALUE:SECONDS` (added to the element's output u where it
    /// enters the linear part); `none`.
    #[arg(long, default_value = "none", allow_hyphen_values = true)]
    disturbance: DisturbanceArg,
    /// Simulated time, s.
    #[arg(long, default_value_t = 300.0, allow_hyphen_values = true)]
    t_end: f64,
    /// Relative tolerance of the integration.
    #[arg(long, default_value = "1e-10", allow_hyphen_values = true)]
    rtol: f64,
    /// Limit cycle when the relative cycle-to-cycle change is at most this.
    #[arg(long, default_value = "1e-6", allow_hyphen_values = true)]
    cycle_tol: f64,
    /// Fraction of the run, at its end, used for the analysis, in (0, 1].
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    window_fraction: f64,
    /// Write the time history of the run to FILE as CSV: t [s], the state (its names: for the
    /// paper's loop y_dot [in/s], theta [rad], theta_dot [rad/s], beta [rad], beta_dot [rad/s]),
    /// then for engine loops beta_c [rad] and on_stop (0/1), for other loops e, u and the
    /// element's mode; samples every --sample-dt plus the states just before and after every
    /// event. One run (one gain) only.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Sample interval of the --csv time history, s.
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true)]
    sample_dt: f64,
    #[command(flatten)]
    vehicle: VehicleArg,
    #[command(flatten)]
    looparg: crate::general::LoopFileArg,
    /// A pure delay between the element's input and output, seconds: the element is driven by
    /// e(t - delay), with e held at its start value before t = 0 (simulated exactly by the
    /// method of steps; saturation, dead zone, relay and sine). Overrides a loop file's `delay`.
    /// 0 <= delay <= 1000.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    delay: Option<f64>,
    #[command(flatten)]
    history: crate::history_arg::HistoryArg,
    /// Output format of the summary.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// The fields of every run, in the order of the CSV and table columns (after `gain`).
const FIELDS: [&str; 16] = [
    "outcome",
    "amplitude",
    "peak",
    "w",
    "period",
    "bias",
    "output_amplitude",
    "output_phase",
    "events_per_period",
    "events",
    "steps",
    "cycles",
    "cycle_change",
    "steadiness",
    "t_final",
    "window_start",
];

/// The engine's fields of a run after [`time_domain::ENGINE_FIELDS`] (those an orbit has too).
pub const ENGINE_FIELDS: [&str; 2] = ["cycle_bias_deg", "bias_switches"];

/// The vehicle's fields of a run.
pub const VEHICLE_FIELDS: [&str; 1] = ["theta_amp_deg"];

/// The cells of one run's row after `gain`, in the order of [`header`].
fn cells(r: &TimeSimResult) -> Vec<Cell> {
    let mut v = vec![
        Cell::name(r.outcome),
        Cell::Opt(r.amplitude),
        Cell::Opt(r.peak),
        Cell::Opt(r.w),
        Cell::Opt(r.period),
        Cell::Opt(r.bias),
        Cell::Opt(r.output_amplitude),
        Cell::Opt(r.output_phase),
        Cell::Opt(r.events_per_period),
        Cell::Int(r.events),
        Cell::Int(r.steps),
        Cell::Int(r.cycles),
        Cell::Opt(r.cycle_change),
        Cell::Opt(r.steadiness),
        Cell::Num(r.t_final),
        Cell::Num(r.window_start),
    ];
    if let Some(e) = &r.engine {
        v.extend(time_domain::engine_cells(e));
        v.extend([Cell::Opt(e.cycle_bias_deg), Cell::Int(e.bias_switches)]);
    }
    if let Some(vm) = &r.vehicle {
        v.push(Cell::Opt(vm.theta_amp_deg));
    }
    v
}

/// The CSV and table header of a loop's runs: `gain`, [`FIELDS`], the engine's and the
/// vehicle's.
fn header(tl: &TimeLoop) -> Vec<&'static str> {
    let mut h = vec!["gain"];
    h.extend(FIELDS);
    if tl.beta_limit().is_some() {
        h.extend(time_domain::ENGINE_FIELDS);
        h.extend(ENGINE_FIELDS);
    }
    if tl.vehicle.is_some() {
        h.extend(VEHICLE_FIELDS);
    }
    h
}

/// Runs the simulation with its time history streamed into `file` as CSV (one row per sample,
/// never the whole history in memory). A write error ends the run; [`OutFile::finish`] reports
/// it.
fn stream_history(
    tl: &TimeLoop,
    init: &[f64],
    args: &Args,
    settings: &TimeSimSettings,
    file: &mut OutFile,
) -> anyhow::Result<TimeSimulation> {
    let engine = tl.beta_limit().is_some();
    let mut head = vec!["t".to_string()];
    head.extend(tl.state_names());
    if engine {
        head.extend(["beta_c".to_string(), "on_stop".to_string()]);
    } else {
        head.extend(["e".to_string(), "u".to_string(), "mode".to_string()]);
    }
    let mut w = csv::Writer::from_writer(Vec::with_capacity(256));
    w.write_record(&head)?;
    let header = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
    file.write(&header);
    let mut row = String::with_capacity(256);
    let sim = simulate_observed(
        tl,
        init,
        &args.disturbance.0,
        args.t_end,
        settings,
        &mut |s| {
            use std::fmt::Write as _;
            row.clear();
            let _ = write!(row, "{}", s.t);
            for x in &s.state {
                let _ = write!(row, ",{x}");
            }
            if engine {
                let _ = write!(row, ",{},{}", s.e, if s.on_stop() { 1 } else { 0 });
            } else {
                let _ = write!(row, ",{},{},{}", s.e, s.u, crate::common::enum_name(s.mode));
            }
            row.push('\n');
            if file.write(row.as_bytes()) {
                ControlFlow::Continue(())
            } else {
                ControlFlow::Break(())
            }
        },
    )?;
    Ok(sim)
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let mut r = time_domain::resolve(&args.lp, &args.vehicle, &args.looparg)?;
    if let Some(tau) = args.delay {
        dfstab::delay::check_delay(tau)?;
        r.base = r.base.with_delay(tau)?;
    }
    r.base = args.history.apply(r.base)?;
    let settings = TimeSimSettings {
        tolerances: Tolerances {
            rtol: args.rtol,
            ..TimeSimSettings::default().tolerances
        },
        cycle_tol: args.cycle_tol,
        window_fraction: args.window_fraction,
        ..TimeSimSettings::default()
    };
    // Stage 1: every check before any work; the output file is opened (so an unwritable path
    // fails at once) only once the configuration is known to be valid.
    settings.validate()?;
    let jobs = time_domain::runs("simulate", &r, args.t_end, &args.start, |tl| {
        Ok(args.disturbance.0.validate(tl)?)
    })?;
    let mut runs = Vec::new();
    match &args.csv {
        None => {
            for (k, tl, init) in &jobs {
                let sim = dfstab::time::sim::simulate_disturbed(
                    tl,
                    init,
                    &args.disturbance.0,
                    args.t_end,
                    &settings,
                )?;
                runs.push((*k, sim.result));
            }
        }
        Some(path) => {
            dfstab::error::require_positive("sample_dt", args.sample_dt)?;
            let [(k, tl, init)] = jobs.as_slice() else {
                bail!("--csv writes the history of one run: give one gain");
            };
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
            let s = TimeSimSettings {
                sample_dt: Some(args.sample_dt),
                ..settings
            };
            let sim = stream_history(tl, init, args, &s, &mut file)?;
            file.finish().with_context(context)?;
            runs.push((*k, sim.result));
        }
    }
    let tl0 = &jobs[0].1;
    let mut out = LoopOutput::default();
    out.key(
        "runs",
        runs.iter()
            .map(|(k, res)| serde_json::json!({"gain": k, "result": res}))
            .collect::<Vec<_>>(),
    )?;
    out.rows = runs
        .iter()
        .map(|(k, res)| {
            let mut row = vec![Cell::Num(*k)];
            row.extend(cells(res));
            row
        })
        .collect();
    let title = format!(
        "Closed loop, {} = {}, {} s (analysis from t = {} s)",
        r.base.gain.name,
        r.gains
            .iter()
            .map(|g| crate::common::sig(*g, 6))
            .collect::<Vec<_>>()
            .join(", "),
        args.t_end,
        crate::common::sig(args.t_end * (1.0 - args.window_fraction), 6)
    );
    time_domain::print(
        args.format,
        &[&r.base],
        &header(tl0),
        vec![out],
        &title,
        "amplitude, peak, bias: of the element's input e (beta_c for the engine, rad); sigma = \
         amplitude / beta_l; cycle_change: relative, last cycles.",
    )
}
