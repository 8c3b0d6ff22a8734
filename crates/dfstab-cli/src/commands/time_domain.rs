//! What the time-domain commands (`simulate`, `orbit`, `verify`, `attractor`, `orbit
//! --continue`) share: the loop their arguments resolve into, the start of a run, and their
//! output layout (docs/output.md): JSON `{"loops": [{"loop": summary, <command key>: [...]}]}`,
//! CSV and tables with one row per item, a `loop` index column, then the row's fields.
//!
//! The paper's flags build the paper's loop ([`LoopSpec::Vehicle`] of the `--vehicle` file or the
//! built-in vehicle, which [`LoopSpec::build`] makes [`Loop::lester`]); `--loop FILE` reads a loop
//! file, with the paper's flags typed beside it overriding a vehicle loop's values. Both run the
//! same code: the paper's flags and the same loop written as a file give the same output.

use anyhow::{bail, Result};
use dfstab::feedback::Loop;
use dfstab::loopfile::{LoopSpec, Overrides};
use dfstab::nonlinearity::Element;
use dfstab::plant::VehicleLoop;
use dfstab::time::start::RunStart;
use dfstab::time::TimeLoop;

use crate::common::{self, Format, LoopArgs, NumList, VehicleArg};
use crate::general::{given, typed, LoopFileArg};

/// The rate gain the paper's loop is built at when the command sweeps the gain itself
/// (`verify`'s boundary mode): the worked example's `a1 = 35 s`.
pub const PAPER_A1: f64 = 35.0;

/// A command's loop and the gains it runs at.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The loop, at the first gain.
    pub base: Loop,
    /// The gains (`--gain` of a loop file, `--a1` of the paper's flags, else the loop's own).
    pub gains: Vec<f64>,
}

/// The overrides of a vehicle loop file typed on the command line.
fn overrides(lp: &LoopArgs) -> Overrides {
    Overrides {
        a0: typed("--a0", lp.a0),
        a1: typed("--a1", lp.a1),
        xi: typed("--xi", lp.xi),
        wn: typed("--wn", lp.wn),
        beta_limit_deg: typed("--beta-limit", lp.beta_limit),
    }
}

/// The paper's loop of the flags `lp` with the vehicle of `vehicle`.
pub fn paper_spec(lp: &LoopArgs, vehicle: &VehicleArg) -> Result<LoopSpec> {
    Ok(LoopSpec::Vehicle {
        plant: VehicleLoop::rigid(vehicle.load()?),
        a0: lp.a0,
        a1: lp.a1,
        xi: lp.xi,
        wn: lp.wn,
        beta_limit_deg: lp.beta_limit,
    })
}

/// The loop flags of `simulate`, `orbit` and `attractor` beside the paper's: the vehicle file,
/// the loop file with its gains, and the delay (each command's help says what a delay does to
/// its own analysis).
#[derive(Debug, clap::Args)]
pub struct LoopSource {
    #[command(flatten)]
    vehicle: VehicleArg,
    #[command(flatten)]
    looparg: LoopFileArg,
    /// A pure delay between the element's input and output, seconds: the element is driven by
    /// e(t - delay), with e held at its start value before t = 0 (simulated exactly by the
    /// method of steps; saturation, dead zone, relay and sine). Overrides a loop file's `delay`.
    /// 0 <= delay <= 1000.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    delay: Option<f64>,
    #[command(flatten)]
    history: crate::history_arg::HistoryArg,
}

impl LoopSource {
    /// The loop of the paper's flags `lp` and these ([`resolve`]), with the delay given and then
    /// the history file (checked against that delay).
    ///
    /// # Errors
    ///
    /// Those of [`resolve`]; a delay outside `[0, 1000]`; those of
    /// [`crate::history_arg::HistoryArg::apply`].
    pub fn resolve(&self, lp: &LoopArgs) -> Result<Resolved> {
        let mut r = resolve(lp, &self.vehicle, &self.looparg)?;
        if let Some(tau) = self.delay {
            dfstab::delay::check_delay(tau)?;
            r.base = r.base.with_delay(tau)?;
        }
        r.base = self.history.apply(r.base)?;
        Ok(r)
    }
}

/// The loop of a command's arguments (see the module docs) and its gains.
///
/// # Errors
///
/// `--vehicle` with `--loop`, a paper flag beside a general loop file, and the library's errors
/// for the file or a parameter (each naming it).
pub fn resolve(lp: &LoopArgs, vehicle: &VehicleArg, file: &LoopFileArg) -> Result<Resolved> {
    if let (Some(_), Some(_)) = (&vehicle.vehicle, &file.loop_file) {
        bail!("--vehicle cannot be used with --loop: a loop file names its own vehicle");
    }
    let spec = match file.spec(|| Ok(overrides(lp)))? {
        Some(spec) => {
            if matches!(spec, LoopSpec::General { .. }) {
                for flag in ["--a0", "--a1", "--xi", "--wn", "--beta-limit"] {
                    if given(flag) {
                        bail!(
                            "{flag} applies to vehicle loops only; a [linear] loop file has its \
                             own parameters (--gain sets its gain)"
                        );
                    }
                }
            }
            spec
        }
        None => paper_spec(lp, vehicle)?,
    };
    let base = spec.build().map_err(|e| match e {
        // The flag the user typed for the library's `beta_limit_deg`.
        dfstab::Error::InvalidParameter {
            name,
            value,
            allowed,
        } if name == "beta_limit_deg" && file.loop_file.is_none() => {
            anyhow::Error::from(dfstab::Error::invalid("beta_limit", value, allowed))
        }
        other => other.into(),
    })?;
    let gains = match &file.gain {
        Some(g) => g.0.clone(),
        None => vec![base.gain.value],
    };
    for &k in &gains {
        if !k.is_finite() {
            bail!(
                "invalid parameter `{}` = {k}: must be a finite number",
                base.gain.name
            );
        }
    }
    let base = base.with_gain(gains[0]);
    Ok(Resolved { base, gains })
}

/// The largest engine natural frequency of the loop (1 without the engine), for the run-length
/// limits.
pub fn wn_of(l: &Loop) -> f64 {
    match l.element.engine() {
        Some(Element::Engine { wn, .. }) => wn,
        _ => 1.0,
    }
}

/// The `--near-cycle SIGMA:W` value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleArg {
    /// Amplitude ratio: `beta0 / beta_l` for the engine, the amplitude of `e` otherwise.
    pub sigma: f64,
    /// Frequency, rad/s.
    pub w: f64,
}

impl std::str::FromStr for CycleArg {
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

/// Where a run starts: the vehicle's state in engineering units, a state vector, or the
/// linearised cycle of a prediction.
#[derive(Debug, Clone, clap::Args)]
pub struct StartArgs {
    /// Vehicle loops: initial attitude theta, degrees.
    #[arg(long, default_value_t = dfstab::time::start::DEFAULT_THETA0_DEG, allow_hyphen_values = true)]
    pub theta0_deg: f64,
    /// Vehicle loops: initial pitch rate theta', deg/s.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub theta_dot0_deg_s: f64,
    /// Engine loops: initial engine angle beta, degrees (|beta| <= beta_l).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub beta_init_deg: f64,
    /// Engine loops: initial engine rate beta', deg/s.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub beta_dot0_deg_s: f64,
    /// Vehicle loops: initial normal velocity y', in/s.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub y_dot0: f64,
    /// Start on the linearised limit cycle of a harmonic-balance prediction instead: SIGMA:W
    /// (amplitude ratio beta0/beta_l for the engine, the amplitude of e otherwise; frequency in
    /// rad/s).
    #[arg(long, value_name = "SIGMA:W")]
    pub near_cycle: Option<CycleArg>,
    /// The initial state of the loop's linear part, one value per state (vehicle loops: their
    /// physical states, y_dot, theta, theta_dot first; default for loops without a vehicle: 0.01
    /// / max(1, |c_1|) in the first state, 0 elsewhere). The element starts at rest (the engine at
    /// --beta-init-deg, --beta-dot0-deg-s).
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    pub x0: Option<NumList>,
}

/// The start of a run of the loop `l` (at its gain; `tl` its time domain) from `s`: the flags
/// typed on the command line, resolved by the library's [`RunStart`] (the same rules and
/// refusals as Python's).
///
/// # Errors
///
/// The library's errors for the start (each naming the flag's parameter).
pub fn start(l: &Loop, tl: &TimeLoop, s: &StartArgs) -> Result<Vec<f64>> {
    let typed_value = |flag: &str, v: f64| given(flag).then_some(v);
    let run = RunStart {
        theta0_deg: typed_value("--theta0-deg", s.theta0_deg),
        theta_dot0_deg_s: typed_value("--theta-dot0-deg-s", s.theta_dot0_deg_s),
        y_dot0: typed_value("--y-dot0", s.y_dot0),
        beta_init_deg: typed_value("--beta-init-deg", s.beta_init_deg),
        beta_dot0_deg_s: typed_value("--beta-dot0-deg-s", s.beta_dot0_deg_s),
        x0: s.x0.as_ref().map(|v| v.0.clone()),
        near_cycle: s.near_cycle.map(|c| (c.sigma, c.w)),
    };
    Ok(run.state(l, tl)?)
}

/// The runs of a time-domain command at every gain of `r` (`what`: the command, for the limit's
/// message): each gain, its loop in the time domain and its start from `s`, after the checks of
/// `t_end`, of the number of runs and of the run's length, and `check` of each loop.
///
/// # Errors
///
/// The first check that fails; the library's errors for a loop or a start; those of `check`.
pub fn runs(
    what: &str,
    r: &Resolved,
    t_end: f64,
    s: &StartArgs,
    check: impl Fn(&TimeLoop) -> Result<()>,
) -> Result<Vec<(f64, TimeLoop, Vec<f64>)>> {
    dfstab::error::require_positive("t_end", t_end)?;
    crate::limits::check(
        &format!("{what} runs ({} gains)", r.gains.len()),
        r.gains.len() as u128,
        crate::limits::CURVES,
    )?;
    crate::limits::check_run("t-end", t_end, wn_of(&r.base))?;
    let mut jobs = Vec::new();
    for &k in &r.gains {
        let lk = r.base.with_gain(k);
        // With a delay the history is part of the state (dfstab::time::delayed).
        let tl = lk.simulation_loop()?;
        let init = start(&lk, &tl, s)?;
        check(&tl)?;
        jobs.push((k, tl, init));
    }
    Ok(jobs)
}

/// The measured oscillation's fields that a run and an orbit share, in their column order (the
/// CSV and table header's names of [`oscillation_cells`]).
pub const OSCILLATION_FIELDS: [&str; 7] = [
    "amplitude",
    "peak",
    "w",
    "period",
    "bias",
    "output_amplitude",
    "output_phase",
];

/// The cells of [`OSCILLATION_FIELDS`]: `amplitude`, `peak`, `w`, `period`, `bias`,
/// `output_amplitude`, `output_phase` (a run's are empty where not measured; a measured value
/// shows as a number).
pub fn oscillation_cells(v: [Option<f64>; 7]) -> [Cell; 7] {
    v.map(Cell::Opt)
}

/// The engine's fields that a run and an orbit share (the CSV and table header's names of
/// [`engine_cells`]).
pub const ENGINE_FIELDS: [&str; 8] = [
    "sigma",
    "sigma_peak",
    "beta0_deg",
    "mean_deg",
    "stop_fraction",
    "impacts",
    "touches",
    "releases",
];

/// The cells of the engine's fields that a run's row and an orbit's share: `sigma`,
/// `sigma_peak`, `beta0_deg`, `mean_deg`, `stop_fraction`, `impacts`, `touches`, `releases`
/// (an orbit's through `EngineMeasures::from`; a measured value shows as a number).
pub fn engine_cells(e: &dfstab::time::measure::EngineMeasures) -> [Cell; 8] {
    [
        Cell::Opt(e.sigma),
        Cell::Opt(e.sigma_peak),
        Cell::Opt(e.beta0_deg),
        Cell::Opt(e.mean_deg),
        Cell::Opt(e.stop_fraction),
        Cell::Int(e.impacts),
        Cell::Int(e.touches),
        Cell::Int(e.releases),
    ]
}

pub use crate::render::{Cell, LoopOutput};

/// Prints the output of a command on `loops` in `fmt` (see the module docs); a table starts with
/// `title` and ends with `notes`, and shows a single row one field per line.
///
/// # Errors
///
/// Serialization or writing errors.
pub fn print(
    fmt: Format,
    loops: &[&Loop],
    header: &[&str],
    outs: Vec<LoopOutput>,
    title: &str,
    notes: &str,
) -> Result<()> {
    print_varying(fmt, loops, &[], header, outs, title, notes)
}

/// [`print`] with the loop parameters that vary between the loops as columns after `loop`:
/// `varying` names each and gives its value for every loop.
///
/// # Errors
///
/// Serialization or writing errors.
pub fn print_varying(
    fmt: Format,
    loops: &[&Loop],
    varying: &[(&str, Vec<f64>)],
    header: &[&str],
    outs: Vec<LoopOutput>,
    title: &str,
    notes: &str,
) -> Result<()> {
    let names: Vec<&str> = varying.iter().map(|v| v.0).collect();
    let params: Vec<Vec<f64>> = (0..loops.len())
        .map(|i| varying.iter().map(|v| v.1[i]).collect())
        .collect();
    let items: Vec<(&Loop, &[f64])> = loops
        .iter()
        .zip(&params)
        .map(|(l, p)| (*l, p.as_slice()))
        .collect();
    let frame = crate::render::Frame { title, notes };
    common::print(&crate::render::layout(
        fmt,
        &items,
        &names,
        header,
        outs,
        Some(frame),
    )?)
}

/// Multipliers as `re+imj` text, largest first (CSV and tables).
pub fn multipliers_text(m: &[dfstab::time::orbit::Multiplier]) -> String {
    m.iter()
        .map(|m| format!("{}{:+}j", common::num(m.re), m.im))
        .collect::<Vec<_>>()
        .join(" ")
}
