//! Arguments checked once, then resolved once into loops (STYLE.md habit 9, issue 21 point 2).
//!
//! Every command that analyses loops takes the same inputs: the paper's flags (`--a0`, `--xi`,
//! `--wn`, `--beta-limit`, each a list, and the gains `--a1`), `--vehicle FILE`, `--loop FILE`
//! with flags typed beside it as overrides, and `--gain`. [`resolve`] turns them into the list of
//! [`Loop`]s the command runs on, and the gains it runs each at, in one place:
//!
//! - the base loop is the file's ([`dfstab::loopfile::read`]) or, without `--loop`, the paper's
//!   vehicle loop ([`LoopSpec::Vehicle`] of the `--vehicle` file or the built-in `max-q` vehicle)
//!   with the command's defaults ([`Defaults`]): both are built by [`LoopSpec::build`], so the
//!   paper's flags and the same loop written as a file are the same [`Loop`];
//! - every typed paper flag overrides the base (vehicle loops only), and the loops are the product
//!   of the lists, `xi` outermost, then `wn`, `a0` and `beta_limit_deg`;
//! - the gains are `--gain`, else `--a1` (vehicle loops), else the command's default `a1` list
//!   (the paper's flags) or the file's gain; each loop is built at the first of them;
//! - the count of (loop, gain) cases is checked against the command's work limit before anything
//!   is built, and every gain is checked by the library ([`LoopSpec::check_gain`]).
//!
//! The result, [`Loops`], also says which parameters vary between the loops: the CSV and table
//! columns that come after the `loop` index ([`crate::render`]).

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use dfstab::feedback::Loop;
use dfstab::loopfile::{LoopSpec, Overrides};
use dfstab::plant::VehicleLoop;

use crate::common::{NumList, VehicleArg};
use crate::limits::{self, Limit};

/// The rate gain the paper's loop is built at by the commands that sweep the gain themselves
/// (`linear`, `boundaries`, `root-locus`, `df`): the worked example's `a1 = 35 s`.
pub const PAPER_A1: f64 = 35.0;

/// The `--loop FILE` and `--gain` options.
#[derive(Debug, Clone, clap::Args)]
pub struct LoopFileArg {
    /// Analyse the loop of a loop file (TOML, see `dfstab loop --template`) instead of the paper's
    /// loop: a transfer function or state space with any nonlinearity, or a vehicle with bending
    /// and slosh modes and autopilot filters. On vehicle loops --a0, --a1, --xi, --wn and
    /// --beta-limit typed on the command line override the file.
    #[arg(long = "loop", value_name = "FILE")]
    pub loop_file: Option<PathBuf>,
    /// With --loop: value(s) of the loop's gain path (`a1` for vehicle loops, where --a1 does the
    /// same; the file's `gain` otherwise); default: the file's value. Lists: `a,b,c` or
    /// `start:stop:step`.
    #[arg(
        long,
        value_name = "LIST",
        requires = "loop_file",
        allow_hyphen_values = true
    )]
    pub gain: Option<NumList>,
}

/// The paper's loop parameters, each a list (flattened into every loop command). Untyped flags
/// take the command's defaults (listed in its help) or, with --loop, the file's values.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct PaperArgs {
    /// Attitude gain(s) a0 (dimensionless, > 0). Lists: `a,b,c` or `start:stop:step`. With
    /// --loop: overrides the vehicle loop file's value.
    #[arg(long, value_name = "LIST")]
    pub a0: Option<NumList>,
    /// Engine damping ratio(s) xi; a list. The describing-function analyses take (0, 1), the
    /// linear analyses and simulations [0, 10).
    #[arg(long, value_name = "LIST")]
    pub xi: Option<NumList>,
    /// Engine natural frequency(ies) wn, rad/s; a list. The describing-function analyses take
    /// (0, 50], the linear analyses and simulations (0, 1e6].
    #[arg(long, value_name = "LIST")]
    pub wn: Option<NumList>,
    /// Engine stop angle(s) beta_l, degrees in (0, 90]; a list.
    #[arg(long = "beta-limit", value_name = "LIST")]
    pub beta_limit: Option<NumList>,
}

/// A command's defaults for the paper's flags (used without `--loop`).
#[derive(Debug, Clone, Copy)]
pub struct Defaults {
    /// Attitude gains.
    pub a0: &'static [f64],
    /// Engine damping ratios.
    pub xi: &'static [f64],
    /// Engine natural frequencies, rad/s.
    pub wn: &'static [f64],
    /// Stop angles, degrees.
    pub beta_limit_deg: &'static [f64],
    /// Rate gains, s (the first builds the loop of a command that sweeps the gain).
    pub a1: &'static [f64],
}

impl Defaults {
    /// The worked example (`a0 = 20`, `xi = 0.4`, `wn = 2 rad/s`, `beta_l = 90 deg`) at `a1`.
    pub const fn worked(a1: &'static [f64]) -> Self {
        Defaults {
            a0: &[20.0],
            xi: &[0.4],
            wn: &[2.0],
            beta_limit_deg: &[90.0],
            a1,
        }
    }
}

/// How a command uses the loop's gain.
#[derive(Debug, Clone, Copy)]
pub enum Gains<'a> {
    /// It analyses each loop at a list of gains: `--gain`, else `--a1` (this list, typed or not),
    /// else the command's default `a1` or the file's gain.
    Listed {
        /// The `--a1` list when typed.
        a1: Option<&'a NumList>,
    },
    /// It sweeps the gain itself (`linear`, `boundaries`, `root-locus`): `--gain` does not apply.
    Swept,
}

/// The work a command does per (loop, gain) case, checked before any loop is built.
#[derive(Debug, Clone, Copy)]
pub struct Work {
    /// The command (`limit-cycles`), for messages.
    pub command: &'static str,
    /// The limit on the number of cases times [`Work::per_case`].
    pub limit: Limit,
    /// Units of work per case counted against the limit (1, or e.g. the frequencies of one
    /// `gain-phase` curve).
    pub per_case: u128,
    /// Bytes of output per unit of work, about (for the memory estimate).
    pub bytes_each: u128,
}

impl Work {
    /// One unit of work per case.
    pub const fn new(command: &'static str, limit: Limit, bytes_each: u128) -> Self {
        Work {
            command,
            limit,
            per_case: 1,
            bytes_each,
        }
    }

    /// `per_case` units of work per case (a curve of `per_case` frequencies, ...).
    pub const fn each(self, per_case: u128) -> Self {
        Work { per_case, ..self }
    }
}

/// Everything a loop command takes to build its loops: the paper's flags, `--vehicle`, `--loop`
/// and `--gain` (flattened into each command; the gains `--a1`, where a command takes them, are
/// its own flag).
#[derive(Debug, Clone, clap::Args)]
pub struct LoopInputs {
    #[command(flatten)]
    /// The paper's flags.
    pub paper: PaperArgs,
    #[command(flatten)]
    /// `--vehicle FILE`.
    pub vehicle: VehicleArg,
    #[command(flatten)]
    /// `--loop FILE` and `--gain`.
    pub file: LoopFileArg,
    /// A pure delay in the loop, seconds (exact `e^{-s tau}`, no Pade approximation), between
    /// the nonlinearity's output and L(s) (the autopilot's output and the engine command for
    /// vehicle loops). Overrides a loop file's `delay`. 0 <= delay <= 1000.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub delay: Option<f64>,
}

impl LoopInputs {
    /// [`resolve`] on these inputs.
    ///
    /// # Errors
    ///
    /// Those of [`resolve`].
    pub fn resolve(&self, gains: Gains<'_>, defaults: &Defaults, work: &Work) -> Result<Loops> {
        if let Some(tau) = self.delay {
            dfstab::delay::check_delay(tau)?;
        }
        let mut loops = resolve(
            &self.paper,
            &self.vehicle,
            &self.file,
            gains,
            defaults,
            work,
        )?;
        if let Some(tau) = self.delay {
            for item in &mut loops.items {
                item.lp = item.lp.with_delay(tau)?;
            }
        }
        Ok(loops)
    }
}

/// One loop a command runs on.
#[derive(Debug, Clone)]
pub struct LoopItem {
    /// The loop, built at the first gain of [`Loops::gains`] (or its own).
    pub lp: Loop,
    /// The values of the parameters that vary ([`Loops::varying`]), in that order.
    pub params: Vec<f64>,
}

/// The loops a command runs on and the gains it runs each at.
#[derive(Debug, Clone)]
pub struct Loops {
    /// Names of the loop parameters that take more than one value, in column order (`xi`, `wn`,
    /// `a0`, `beta_limit_deg`).
    pub varying: Vec<&'static str>,
    /// The loops, `xi` outermost, then `wn`, `a0`, `beta_limit_deg`.
    pub items: Vec<LoopItem>,
    /// The gains of [`Gains::Listed`] (empty for [`Gains::Swept`]), each checked.
    pub gains: Vec<f64>,
}

impl Loops {
    /// Whether the loops have the engine with stops (then rows carry `sigma` and the engine's
    /// fields); the same for every loop, since overrides never change the element.
    pub fn engine(&self) -> bool {
        self.items.first().is_some_and(|i| is_engine(&i.lp))
    }
}

/// Whether the loop's element is the engine with stops.
pub fn is_engine(l: &Loop) -> bool {
    l.element.is_engine()
}

/// Whether the loop is a rigid vehicle with the engine: the paper's loop.
pub fn is_paper_loop(l: &Loop) -> bool {
    is_engine(l) && l.plant.as_ref().is_some_and(VehicleLoop::is_rigid)
}

/// The loop summary every command prints under `"loop"` (docs/output.md): `gain_name`, `gain`,
/// `element` (with its parameters), `order` (of `L(s)`), and for vehicle loops `a0` and `plant`
/// (the rigid vehicle with its modes and filters), `delay` (s) when the loop has one, and
/// `history` when it has an initial history other than the start held.
pub fn summary(l: &Loop) -> serde_json::Value {
    let mut v = serde_json::json!({
        "gain_name": l.gain.name,
        "gain": l.gain.value,
        "element": l.element,
        "order": l.linear.transfer_function().den.degree().unwrap_or(0),
    });
    if let Some(a0) = l.a0 {
        v["a0"] = a0.into();
    }
    if l.delay() > 0.0 {
        v["delay"] = l.delay().into();
    }
    if !l.history.is_hold() {
        v["history"] = serde_json::to_value(&l.history).unwrap_or(serde_json::Value::Null);
    }
    if let Some(p) = &l.plant {
        v["plant"] = serde_json::to_value(p).unwrap_or(serde_json::Value::Null);
    }
    v
}

/// The loop parameters a flag can set, in the product's order (outermost first).
const NAMES: [(&str, &str); 4] = [
    ("xi", "--xi"),
    ("wn", "--wn"),
    ("a0", "--a0"),
    ("beta_limit_deg", "--beta-limit"),
];

/// Resolves a command's arguments into its loops (see the module docs).
///
/// # Errors
///
/// `--vehicle` with `--loop`, a paper flag typed beside a general loop file, `--a1` with
/// `--gain`, `--gain` for a command that sweeps the gain, a count over the work limit, and the
/// library's errors for the file, a parameter or a gain (each naming it).
pub fn resolve(
    paper: &PaperArgs,
    vehicle: &VehicleArg,
    file: &LoopFileArg,
    gains: Gains<'_>,
    defaults: &Defaults,
    work: &Work,
) -> Result<Loops> {
    if let (Some(_), Some(_)) = (&vehicle.vehicle, &file.loop_file) {
        bail!("--vehicle cannot be used with --loop: a loop file names its own vehicle");
    }
    let typed = [&paper.xi, &paper.wn, &paper.a0, &paper.beta_limit];
    let (spec, from_file) = match &file.loop_file {
        Some(path) => (dfstab::loopfile::read(path)?, true),
        None => {
            // Every value is set below from the typed lists or the command's defaults.
            let spec = LoopSpec::Vehicle {
                plant: VehicleLoop::rigid(vehicle.load()?),
                a0: f64::NAN,
                a1: defaults.a1.first().copied().unwrap_or(PAPER_A1),
                xi: f64::NAN,
                wn: f64::NAN,
                beta_limit_deg: f64::NAN,
            };
            (spec, false)
        }
    };
    let general = matches!(spec, LoopSpec::General { .. });
    if general {
        if let Some(((_, flag), _)) = NAMES.iter().zip(typed).find(|(_, t)| t.is_some()) {
            bail!(
                "{flag} applies to vehicle loops only; a [linear] loop file has its own parameters"
            );
        }
    }
    // The lists of the product: typed, else the command's default (paper) or the file's value.
    let own = match &spec {
        LoopSpec::Vehicle {
            a0,
            xi,
            wn,
            beta_limit_deg,
            ..
        } => [*xi, *wn, *a0, *beta_limit_deg],
        LoopSpec::General { .. } => [f64::NAN; 4],
    };
    let default_lists = [
        defaults.xi,
        defaults.wn,
        defaults.a0,
        defaults.beta_limit_deg,
    ];
    let lists: Vec<Vec<f64>> = (0..4)
        .map(|i| match typed[i] {
            Some(l) => l.0.clone(),
            None if from_file => vec![own[i]],
            None => default_lists[i].to_vec(),
        })
        .collect();
    let file_gain = match &spec {
        LoopSpec::Vehicle { a1, .. } => *a1,
        LoopSpec::General { gain, .. } => *gain,
    };
    let gain_list: Vec<f64> = match gains {
        Gains::Listed { a1 } => {
            if let (Some(_), Some(_)) = (a1, &file.gain) {
                bail!("--a1 and --gain both set the rate gain a1 of a vehicle loop: give one");
            }
            if general && a1.is_some() {
                bail!(
                    "--a1 applies to vehicle loops only; --gain sets this loop's gain `{}`",
                    spec_gain_name(&spec)
                );
            }
            match (file.gain.as_ref().or(a1), from_file) {
                (Some(g), _) => g.0.clone(),
                (None, true) => vec![file_gain],
                (None, false) => defaults.a1.to_vec(),
            }
        }
        Gains::Swept => {
            if file.gain.is_some() {
                bail!(
                    "--gain does not apply to {}: it analyses every gain of the loop",
                    work.command
                );
            }
            Vec::new()
        }
    };
    let n_loops = limits::product(&lists.iter().map(Vec::len).collect::<Vec<_>>());
    let n_gains = gain_list.len().max(1) as u128;
    let what = format!(
        "{} cases xi x wn x a0 x beta-limit x gains = {} x {}{}",
        work.command,
        lists
            .iter()
            .map(|l| l.len().to_string())
            .collect::<Vec<_>>()
            .join(" x "),
        n_gains,
        if work.per_case > 1 {
            format!(" (x {} each)", work.per_case)
        } else {
            String::new()
        }
    );
    let count = n_loops
        .saturating_mul(n_gains)
        .saturating_mul(work.per_case);
    limits::check(&what, count, work.limit)?;
    limits::check_memory(&what, count, work.bytes_each)?;
    for &k in &gain_list {
        spec.check_gain(k)?;
    }
    let build_gain = gain_list.first().copied().unwrap_or(file_gain);
    let varying: Vec<&'static str> = (0..4)
        .filter(|&i| lists[i].len() > 1)
        .map(|i| NAMES[i].0)
        .collect();
    let build = |s: LoopSpec| -> Result<Loop> {
        match &file.loop_file {
            Some(p) => s
                .build()
                .with_context(|| format!("loop file {}", p.display())),
            // The flag the user typed for the library's `beta_limit_deg`.
            None => s.build().map_err(|e| {
                match e {
                    dfstab::Error::InvalidParameter {
                        name,
                        value,
                        allowed,
                    } if name == "beta_limit_deg" => {
                        dfstab::Error::invalid("beta-limit", value, allowed)
                    }
                    other => other,
                }
                .into()
            }),
        }
    };
    let mut items = Vec::with_capacity(n_loops as usize);
    if general {
        items.push(LoopItem {
            lp: build(spec)?.with_gain(build_gain),
            params: Vec::new(),
        });
        return Ok(Loops {
            varying,
            items,
            gains: gain_list,
        });
    }
    for &xi in &lists[0] {
        for &wn in &lists[1] {
            for &a0 in &lists[2] {
                for &bl in &lists[3] {
                    let o = Overrides {
                        a0: Some(a0),
                        a1: Some(build_gain),
                        xi: Some(xi),
                        wn: Some(wn),
                        beta_limit_deg: Some(bl),
                    };
                    let lp = build(spec.clone().with_overrides(&o)?)?;
                    let all = [xi, wn, a0, bl];
                    let params = (0..4)
                        .filter(|&i| lists[i].len() > 1)
                        .map(|i| all[i])
                        .collect();
                    items.push(LoopItem { lp, params });
                }
            }
        }
    }
    Ok(Loops {
        varying,
        items,
        gains: gain_list,
    })
}

fn spec_gain_name(spec: &LoopSpec) -> &str {
    match spec {
        LoopSpec::General { gain_name, .. } => gain_name,
        LoopSpec::Vehicle { .. } => "a1",
    }
}
