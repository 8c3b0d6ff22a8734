//! Trade studies: flight conditions along a trajectory, dispersions, a gain grid, and the analyses
//! of every case, enumerated so that each case is reproducible from its index alone.
//!
//! # Tour
//!
//! 1. A study file (TOML, [`Study::parse`]) lists the flight conditions (`[[condition]]` tables with
//!    the eight coefficients of eqs. (1)-(2) or [`crate::physical`] data, optionally bending modes;
//!    or a CSV table, [`parse_conditions_csv`]), the dispersions (`[[dispersion]]`), the gain grid
//!    (`[gains]`: `a0` x `a1`, or `mu` x `a1` with `a0 = mu a1`), the engine (`[engine]`) and the
//!    analyses (`[analyses]`). Unknown keys, empty ranges and dispersions without bounds are errors
//!    naming the key and the line.
//! 2. [`dispersion`]: uniform or (truncated) normal deviations by Monte Carlo with a fixed seed, or
//!    the corners of the box of bounds; sample 0 is always the nominal vehicle. A sample's values
//!    come from a counter-based hash of `(seed, sample, parameter)`: no state is carried from one
//!    case to the next.
//! 3. [`run`]: case `c` is `(condition, sample, gain)` in that nesting ([`Study::case_key`]); each
//!    case builds its loop ([`crate::feedback::Loop`]), takes the linear intervals of `a1`
//!    ([`crate::feedback::Loop::stable_gains`]), the limit cycles and the figure-11 verdict
//!    ([`crate::feedback::Loop::case_in`], on one [`crate::balance::DfTable`] shared by every case
//!    where the engine is not dispersed) and, optionally, a check by simulation
//!    ([`crate::verify`]). [`Study::shard`] splits the cases into `N` contiguous, deterministic
//!    shares.
//! 4. [`run::Summary`]: per flight condition and gain, how many dispersed cases are linearly stable
//!    and free of limit cycles up to the study's amplitude, and the worst dispersed case; with
//!    `margins = true` each case's margins ([`margins`]: linear, describing function and, with
//!    `time_margins = true`, time domain; `exact_margins = true`, exact) and the worst dispersed value of each.
//!
//! # Hazards
//!
//! * The region rests on harmonic balance: a case counts as free of limit cycles when no cycle on
//!   an attracting describing-function branch lies at or below the study's `amplitude`. Where the
//!   filter hypothesis is weak (see [`crate::balance`]: low frequencies, `sigma >> 1`) or the
//!   engine has coexisting steady states, the verdict is a prediction to check; `verify = true`
//!   runs the simulation for every predicted stable limit cycle, on the case's vehicle (rigid or
//!   with bending modes, in the general time domain). Unstable cycles (thresholds) are not
//!   simulated.
//! * Dispersed values are not clipped to physical ranges beyond the bounds given: a relative
//!   deviation keeps the sign of the nominal value (`low > -1`), an absolute one can cross zero.
//!   A dispersed vehicle or engine that is degenerate gives a row with its error, counted as the
//!   worst outcome of its gain set.
//! * With a dispersed engine, each sample builds its own describing-function table (about 20 ms
//!   per sample on top of about 0.6 ms per case).
//!
//! The library reads no files: [`Study::parse`] takes a function that returns the text of a file
//! the study names (a CSV table, physical data).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::physical::{line_of, PhysicalData};
use crate::plant::BendingMode;
use crate::vehicle::{Vehicle, KEYS};

pub mod dispersion;
pub mod margins;
pub mod run;

pub use dispersion::{Dispersion, Distribution, Method, Mode, Target};
pub use run::{CaseRow, Summary};

/// Largest number of cases a study may enumerate (the case index is a `u64`; the CLI's limits are
/// far lower without `--force`).
pub const MAX_CASES: u128 = 1 << 40;

// ---------------------------------------------------------------------------------------------
// File form (serde, deny_unknown_fields: unknown keys are errors that name the key and line)

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    name: Option<String>,
    seed: Option<u64>,
    engine: EngineFile,
    gains: GainsFile,
    #[serde(default)]
    analyses: AnalysesFile,
    #[serde(default)]
    dispersions: Option<DispersionsFile>,
    #[serde(default)]
    dispersion: Vec<DispersionFile>,
    #[serde(default)]
    condition: Vec<ConditionFile>,
    conditions: Option<String>,
    body: Option<BodyFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EngineFile {
    xi: f64,
    wn: f64,
    beta_limit_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RangeFile {
    List(Vec<f64>),
    Range { from: f64, to: f64, count: usize },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GainsFile {
    a0: Option<RangeFile>,
    mu: Option<RangeFile>,
    a1: RangeFile,
}

/// A missing key takes its value from [`AnalysesFile::default`].
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct AnalysesFile {
    linear: bool,
    limit_cycles: bool,
    verify: bool,
    amplitude: f64,
    every_branch: bool,
    margins: bool,
    time_margins: bool,
    exact_margins: bool,
}

impl Default for AnalysesFile {
    fn default() -> Self {
        AnalysesFile {
            linear: true,
            limit_cycles: true,
            verify: false,
            amplitude: 1.0,
            every_branch: false,
            margins: false,
            time_margins: false,
            exact_margins: false,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DispersionsFile {
    method: String,
    cases: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DispersionFile {
    parameter: String,
    distribution: String,
    #[serde(default)]
    mode: Option<String>,
    low: Option<f64>,
    high: Option<f64>,
    sd: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConditionFile {
    time: f64,
    name: Option<String>,
    vehicle: Option<CoefficientsFile>,
    physical: Option<toml::Table>,
    physical_file: Option<String>,
    #[serde(default)]
    bending: Vec<BendingMode>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CoefficientsFile {
    normal_damping: f64,
    normal_attitude: f64,
    normal_attitude_rate: f64,
    control_force: f64,
    pitch_normal_rate: f64,
    pitch_stiffness: f64,
    pitch_damping: f64,
    control_moment: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct BodyFile {
    stations: Vec<f64>,
    radii: Vec<f64>,
}

// ---------------------------------------------------------------------------------------------
// The study as checked

/// What a flight condition gives: the coefficients, or physical data to compute them from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Base {
    /// The eight coefficients of eqs. (1)-(2).
    Coefficients(Vehicle),
    /// Physical data ([`crate::physical`]).
    Physical(PhysicalData),
}

/// One frozen-time design point along the trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Condition {
    /// Flight time, s.
    pub time: f64,
    /// Name for reports.
    pub name: String,
    /// The vehicle data.
    pub base: Base,
    /// Bending modes (none for a rigid vehicle).
    pub bending: Vec<BendingMode>,
}

/// The engine of every case (unless dispersed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Engine {
    /// Damping ratio.
    pub xi: f64,
    /// Natural frequency, rad/s.
    pub wn: f64,
    /// Stop angle, degrees in (0, 90].
    pub beta_limit_deg: f64,
}

/// The second axis of the gain grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GainAxis {
    /// `a0` values.
    A0,
    /// `mu = a0/a1` values, 1/s.
    Mu,
}

/// The gain grid: `a1` values times values of `a0` or `mu`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gains {
    /// What [`Gains::second`] holds.
    pub axis: GainAxis,
    /// `a0` or `mu` values (the outer loop of the grid).
    pub second: Vec<f64>,
    /// `a1` values, s (the inner loop).
    pub a1: Vec<f64>,
}

impl Gains {
    /// Number of gain sets.
    pub fn len(&self) -> usize {
        self.second.len() * self.a1.len()
    }
    /// Whether the grid is empty (never, for a parsed study).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Gain set `g`: `(a0, a1)`.
    pub fn get(&self, g: usize) -> (f64, f64) {
        let (i, j) = (g / self.a1.len(), g % self.a1.len());
        let a1 = self.a1[j];
        match self.axis {
            GainAxis::A0 => (self.second[i], a1),
            GainAxis::Mu => (self.second[i] * a1, a1),
        }
    }
}

/// Which analyses every case runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Analyses {
    /// Linear stability: the interval of `a1` that holds the case's `a1`.
    pub linear: bool,
    /// Limit cycles and the figure-11 verdict.
    pub limit_cycles: bool,
    /// A check of a predicted stable limit cycle by simulation (rigid vehicles only).
    pub verify: bool,
    /// Amplitude ratio `sigma` up to which a case must be free of limit cycles to count as good.
    pub amplitude: f64,
    /// Every coexisting branch of the engine's describing function.
    pub every_branch: bool,
    /// The linear and describing-function margins of every case ([`margins`]).
    #[serde(default)]
    pub margins: bool,
    /// Also the time-domain margins (runs from `e(0) = amplitude`, the defaults of
    /// [`crate::margins::TimeMarginSettings`]); needs `margins`.
    #[serde(default)]
    pub time_margins: bool,
    /// Also the exact margins ([`crate::margins::ExactMarginSettings`]'s defaults); needs `margins`.
    #[serde(default)]
    pub exact_margins: bool,
}

/// A checked study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Study {
    /// Name.
    pub name: String,
    /// Seed of the Monte Carlo dispersions.
    pub seed: u64,
    /// The flight conditions, in file order.
    pub conditions: Vec<Condition>,
    /// The engine.
    pub engine: Engine,
    /// The gain grid.
    pub gains: Gains,
    /// The analyses.
    pub analyses: Analyses,
    /// The dispersed parameters.
    pub dispersions: Vec<Dispersion>,
    /// How samples are drawn.
    pub method: Method,
}

/// Where case `c` sits in the study: `(condition, sample, gain set)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CaseKey {
    /// Flight condition index.
    pub condition: usize,
    /// Dispersion sample (0 = nominal).
    pub sample: u64,
    /// Gain set index ([`Gains::get`]).
    pub gain: usize,
}

/// The 1-based line of the first assignment `key =` or table header naming `key`.
fn key_line(text: &str, key: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            let t = l.trim_start();
            (t.starts_with(key) && t[key.len()..].trim_start().starts_with('='))
                || t == format!("[{key}]")
                || t == format!("[[{key}]]")
        })
        .map(|i| i + 1)
}

/// The 1-based line of the `n`-th (0-based) `[[table]]` header.
fn nth_table_line(text: &str, table: &str, n: usize) -> Option<usize> {
    let h = format!("[[{table}]]");
    text.lines()
        .enumerate()
        .filter(|(_, l)| l.trim() == h)
        .nth(n)
        .map(|(i, _)| i + 1)
}

fn file_err(line: Option<usize>, detail: impl Into<String>) -> Error {
    Error::InputFile {
        what: "study file",
        line,
        detail: detail.into(),
    }
}

impl RangeFile {
    /// How many values the range gives, counted without building it.
    fn len(&self) -> usize {
        match self {
            RangeFile::List(v) => v.len(),
            RangeFile::Range { count, .. } => *count,
        }
    }
}

/// Bytes the summary holds per gain set and flight condition (with the grid's own values), for
/// the memory estimate of a forced study.
const BYTES_PER_GAIN_SET: u128 = std::mem::size_of::<run::GainSummary>() as u128 + 16;

/// Refuses a gain grid of `n_second x n_a1` sets, counted before any value is built (issue 22
/// item 7: `count = 1e9` built 7.8 GB of gains before the case limit refused it, and the largest
/// integer panicked with "capacity overflow"). The grid is refused above
/// [`crate::limits::SLOW_POINTS`] unless forced (every unsharded study of that many gain sets is
/// over the case limit anyway), and when its summary would not fit the memory
/// ([`crate::limits::check_memory`]). The message names the larger axis's key and line.
fn check_grid(text: &str, second: (&str, &RangeFile), a1: &RangeFile, force: bool) -> Result<()> {
    let (n2, n1) = (second.1.len(), a1.len());
    let (key, n) = if n1 >= n2 { ("a1", n1) } else { (second.0, n2) };
    let at = key_line(text, key)
        .map(|l| format!("study file line {l}"))
        .unwrap_or_else(|| "study file".into());
    let what = format!(
        "{at}: `{key}` gives {n} values: gain grid {} x a1 = {n2} x {n1}",
        second.0
    );
    let grid = crate::limits::product(&[n2, n1]);
    crate::limits::check(&what, grid, crate::limits::SLOW_POINTS, force)?;
    crate::limits::check_memory(&what, grid, BYTES_PER_GAIN_SET, force)
}

fn range(text: &str, key: &str, r: RangeFile) -> Result<Vec<f64>> {
    let line = key_line(text, key);
    let v = match r {
        RangeFile::List(v) => v,
        RangeFile::Range { from, to, count } => {
            if count == 0 || !(from.is_finite() && to.is_finite()) || to < from {
                return Err(file_err(
                    line,
                    format!("`{key}`: empty range (from = {from}, to = {to}, count = {count}); needs finite from <= to and count >= 1"),
                ));
            }
            if count == 1 {
                vec![from]
            } else {
                (0..count)
                    .map(|i| from + (to - from) * i as f64 / (count - 1) as f64)
                    .collect()
            }
        }
    };
    if v.is_empty() {
        return Err(file_err(line, format!("`{key}`: empty list of values")));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(file_err(line, format!("`{key}`: value {x} is not finite")));
    }
    Ok(v)
}

impl Study {
    /// Parses and checks a study file. `read(path)` returns the text of a file the study names
    /// (`conditions = "table.csv"`, `physical_file = "..."`), relative paths as written.
    ///
    /// # Errors
    ///
    /// [`Error::InputFile`] naming the key and the line: unknown keys (and every other TOML or type
    /// error), empty ranges, dispersions without bounds, unknown parameters, conditions that are
    /// missing or given twice; errors of the files named, with their names.
    pub fn parse(text: &str, read: &dyn Fn(&str) -> Result<String>) -> Result<Study> {
        Study::parse_with(text, read, false)
    }

    /// [`Study::parse`], with the work limits lifted when `force` (the command line's
    /// `--force`): a gain grid of more than [`crate::limits::SLOW_POINTS`] sets is then
    /// accepted, up to what the machine's memory holds; a study of more than [`MAX_CASES`] cases
    /// is refused in any case. Every count is taken before anything is built.
    ///
    /// # Errors
    ///
    /// As [`Study::parse`]; [`Error::OverLimit`] or [`Error::OverMemory`] for a gain grid too
    /// large, naming the key and the line.
    pub fn parse_with(
        text: &str,
        read: &dyn Fn(&str) -> Result<String>,
        force: bool,
    ) -> Result<Study> {
        let f: StudyFile = toml::from_str(text).map_err(|e| {
            file_err(
                e.span().map(|s| line_of(text, s.start)),
                e.message().to_string(),
            )
        })?;
        let engine = Engine {
            xi: f.engine.xi,
            wn: f.engine.wn,
            beta_limit_deg: f.engine.beta_limit_deg,
        };
        // The engine's limits (the element's, and the describing function's wn <= 50 rad/s and
        // 0 < xi < 1 that every study's cycle-free test needs), as for flags and loop files, at
        // the line of the offending key (issue 22 item 9: a study with wn = 1000 called every
        // gain set cycle-free).
        crate::nonlinearity::Element::engine(engine.xi, engine.wn, engine.beta_limit_deg)
            .and_then(|_| crate::describing::check_domain(engine.xi, engine.wn))
            .map_err(|e| {
                let line = match &e {
                    Error::InvalidParameter { name, .. } => key_line(text, name),
                    _ => None,
                };
                file_err(
                    line.or_else(|| key_line(text, "engine")),
                    format!("[engine]: {e}"),
                )
            })?;

        // Counted before anything is built (item 7), the axes checked first.
        let (axis, key, second) = match (f.gains.a0, f.gains.mu) {
            (Some(r), None) => (GainAxis::A0, "a0", r),
            (None, Some(r)) => (GainAxis::Mu, "mu", r),
            _ => {
                return Err(file_err(
                    key_line(text, "gains"),
                    "[gains] needs `a1` and exactly one of `a0` or `mu`",
                ))
            }
        };
        check_grid(text, (key, &second), &f.gains.a1, force)?;
        let a1 = range(text, "a1", f.gains.a1)?;
        if let Some(x) = a1.iter().find(|x| **x <= 0.0) {
            return Err(file_err(
                key_line(text, "a1"),
                format!("`a1`: value {x} must be > 0"),
            ));
        }
        let second = range(text, key, second)?;
        // The vehicle loop's gains as every entry point checks them: a0 in (0, 1e12] (mu > 0
        // likewise), a1 > 0 (issue 22 item 9).
        let (key, limit, allowed) = match axis {
            GainAxis::A0 => ("a0", crate::linear::MAX_A0, "must be in (0, 1e12]"),
            GainAxis::Mu => ("mu", f64::MAX, "must be > 0"),
        };
        // Finite already (`range`).
        if let Some(x) = second.iter().find(|x| **x <= 0.0 || **x > limit) {
            return Err(file_err(
                key_line(text, key),
                format!("`{key}`: value {x} {allowed}"),
            ));
        }
        let gains = Gains { axis, second, a1 };

        let a = f.analyses;
        if !(a.amplitude.is_finite() && a.amplitude > 0.0) {
            return Err(file_err(
                key_line(text, "amplitude"),
                format!("`amplitude` = {}: must be a finite number > 0", a.amplitude),
            ));
        }
        if !a.linear && !a.limit_cycles {
            return Err(file_err(
                key_line(text, "analyses"),
                "[analyses]: at least one of `linear` and `limit_cycles` must be true",
            ));
        }
        if a.verify && !a.limit_cycles {
            return Err(file_err(
                key_line(text, "verify"),
                "`verify` checks predicted limit cycles: it needs `limit_cycles = true`",
            ));
        }
        for (on, key, kind) in [
            (a.time_margins, "time_margins", "time-domain"),
            (a.exact_margins, "exact_margins", "exact"),
        ] {
            if on && !a.margins {
                return Err(file_err(
                    key_line(text, key),
                    format!(
                        "`{key}` adds the {kind} margins to the others: it needs `margins = true`"
                    ),
                ));
            }
        }
        let analyses = Analyses {
            linear: a.linear,
            limit_cycles: a.limit_cycles,
            verify: a.verify,
            amplitude: a.amplitude,
            every_branch: a.every_branch,
            margins: a.margins,
            time_margins: a.time_margins,
            exact_margins: a.exact_margins,
        };

        // Conditions.
        let body = f.body.clone();
        let mut conditions = Vec::new();
        for (i, c) in f.condition.into_iter().enumerate() {
            let line = nth_table_line(text, "condition", i);
            let at = |d: String| file_err(line, format!("condition[{i}]: {d}"));
            if !c.time.is_finite() {
                return Err(at(format!("`time` = {} is not finite", c.time)));
            }
            let name = c.name.unwrap_or_else(|| format!("t = {} s", c.time));
            let base = match (c.vehicle, c.physical, c.physical_file) {
                (Some(v), None, None) => {
                    let veh = Vehicle {
                        name: name.clone(),
                        normal_damping: v.normal_damping,
                        normal_attitude: v.normal_attitude,
                        normal_attitude_rate: v.normal_attitude_rate,
                        control_force: v.control_force,
                        pitch_normal_rate: v.pitch_normal_rate,
                        pitch_stiffness: v.pitch_stiffness,
                        pitch_damping: v.pitch_damping,
                        control_moment: v.control_moment,
                    };
                    veh.validate().map_err(|e| at(format!("vehicle: {e}")))?;
                    Base::Coefficients(veh)
                }
                (None, Some(mut t), None) => {
                    if let Some(b) = &body {
                        if !t.contains_key("stations") && !t.contains_key("radii") {
                            t.insert("stations".into(), b.stations.clone().into());
                            t.insert("radii".into(), b.radii.clone().into());
                        }
                    }
                    if !t.contains_key("name") {
                        t.insert("name".into(), name.clone().into());
                    }
                    let p: PhysicalData = t
                        .try_into()
                        .map_err(|e: toml::de::Error| at(format!("physical: {}", e.message())))?;
                    p.vehicle().map_err(|e| at(format!("physical: {e}")))?;
                    Base::Physical(p)
                }
                (None, None, Some(path)) => {
                    let t = read(&path).map_err(|e| at(format!("physical_file {path}: {e}")))?;
                    let mut p = PhysicalData::from_toml_str(&t)
                        .map_err(|e| at(format!("physical_file {path}: {e}")))?;
                    if p.name == "physical data" {
                        p.name = name.clone();
                    }
                    p.vehicle()
                        .map_err(|e| at(format!("physical_file {path}: {e}")))?;
                    Base::Physical(p)
                }
                _ => {
                    return Err(at(
                        "needs exactly one of `vehicle` (the eight coefficients), `physical` or `physical_file`".into(),
                    ))
                }
            };
            let mut bending = c.bending;
            if let Base::Physical(p) = &base {
                if !p.bending.is_empty() {
                    if !bending.is_empty() {
                        return Err(at(
                            "bending modes given both in the condition and in its physical data"
                                .into(),
                        ));
                    }
                    bending = p.bending.clone();
                }
            }
            conditions.push(Condition {
                time: c.time,
                name,
                base,
                bending,
            });
        }
        if let Some(path) = f.conditions {
            let line = key_line(text, "conditions");
            if !conditions.is_empty() {
                return Err(file_err(
                    line,
                    "give the flight conditions either as [[condition]] tables or as `conditions = \"FILE.csv\"`, not both",
                ));
            }
            let t = read(&path).map_err(|e| file_err(line, format!("conditions {path}: {e}")))?;
            conditions =
                parse_conditions_csv(&t, body.as_ref().map(|b| (&b.stations[..], &b.radii[..])))
                    .map_err(|e| file_err(line, format!("conditions {path}: {e}")))?;
        }
        if conditions.is_empty() {
            return Err(file_err(
                None,
                "no flight conditions: add [[condition]] tables or `conditions = \"FILE.csv\"`",
            ));
        }
        for c in &conditions {
            let plant = crate::plant::VehicleLoop {
                vehicle: match &c.base {
                    Base::Coefficients(v) => v.clone(),
                    Base::Physical(p) => p.vehicle()?,
                },
                bending: c.bending.clone(),
                slosh: vec![],
                filters: vec![],
                mass: None,
                delay: 0.0,
                history: Default::default(),
                actuator: Default::default(),
            };
            plant
                .validate()
                .map_err(|e| file_err(key_line(text, "bending"), format!("{}: {e}", c.name)))?;
        }

        // Dispersions.
        let mut dispersions = Vec::new();
        for (i, d) in f.dispersion.into_iter().enumerate() {
            let line = nth_table_line(text, "dispersion", i);
            let disp = Dispersion::from_file(
                i,
                &d.parameter,
                &d.distribution,
                d.mode.as_deref(),
                d.low,
                d.high,
                d.sd,
            )
            .map_err(|msg| file_err(line, msg))?;
            if matches!(disp.target, Target::Physical(_)) {
                if let Some(c) = conditions
                    .iter()
                    .find(|c| !matches!(c.base, Base::Physical(_)))
                {
                    return Err(file_err(
                        line,
                        format!(
                            "dispersion[{i}]: `parameter` = \"{}\" is physical data, but condition `{}` gives the eight coefficients (disperse those instead: {})",
                            d.parameter,
                            c.name,
                            KEYS.map(|k| k.0).join(", ")
                        ),
                    ));
                }
            }
            if dispersions
                .iter()
                .any(|o: &Dispersion| o.parameter == disp.parameter)
            {
                return Err(file_err(
                    line,
                    format!(
                        "dispersion[{i}]: `parameter` = \"{}\" is dispersed twice",
                        d.parameter
                    ),
                ));
            }
            dispersions.push(disp);
        }
        let dline = key_line(text, "dispersions");
        let method = match f.dispersions {
            None if dispersions.is_empty() => Method::None,
            None => {
                return Err(file_err(
                    nth_table_line(text, "dispersion", 0),
                    "[[dispersion]] needs a [dispersions] table with `method` (\"monte-carlo\" with `cases`, or \"corners\")",
                ))
            }
            Some(ds) => {
                if dispersions.is_empty() {
                    return Err(file_err(
                        dline,
                        "[dispersions] without any [[dispersion]] parameter",
                    ));
                }
                match (ds.method.as_str(), ds.cases) {
                    ("monte-carlo", Some(n)) if n >= 1 => Method::MonteCarlo { cases: n },
                    ("monte-carlo", Some(n)) => {
                        return Err(file_err(
                            key_line(text, "cases"),
                            format!("`cases` = {n}: empty range, needs at least 1 Monte Carlo case"),
                        ))
                    }
                    ("monte-carlo", None) => {
                        return Err(file_err(
                            dline,
                            "[dispersions] method \"monte-carlo\" needs `cases`",
                        ))
                    }
                    ("corners", None) => {
                        if dispersions.len() > 30 {
                            return Err(file_err(
                                dline,
                                format!("method \"corners\" with {} parameters: 2^{} corners is too many (at most 30 parameters)", dispersions.len(), dispersions.len()),
                            ));
                        }
                        Method::Corners
                    }
                    ("corners", Some(_)) => {
                        return Err(file_err(
                            key_line(text, "cases"),
                            "`cases` belongs to method \"monte-carlo\"; \"corners\" takes every corner",
                        ))
                    }
                    (m, _) => {
                        return Err(file_err(
                            key_line(text, "method"),
                            format!("unknown `method` = \"{m}\" (allowed: \"monte-carlo\", \"corners\")"),
                        ))
                    }
                }
            }
        };
        let study = Study {
            name: f.name.unwrap_or_else(|| "study".into()),
            seed: f.seed.unwrap_or(0),
            conditions,
            engine,
            gains,
            analyses,
            dispersions,
            method,
        };
        // The summary holds every gain set of every condition.
        crate::limits::check_memory(
            &format!(
                "study summary of {} conditions x {} gain sets",
                study.conditions.len(),
                study.gains.len()
            ),
            study.conditions.len() as u128 * study.gains.len() as u128,
            BYTES_PER_GAIN_SET,
            force,
        )?;
        if study.total_cases_u128() > MAX_CASES {
            return Err(file_err(
                None,
                format!(
                    "{} cases: more than the {} a study can enumerate",
                    study.total_cases_u128(),
                    MAX_CASES
                ),
            ));
        }
        Ok(study)
    }

    /// Number of dispersion samples, the nominal one (sample 0) included.
    pub fn samples(&self) -> u64 {
        match self.method {
            Method::None => 1,
            Method::MonteCarlo { cases } => cases.saturating_add(1),
            Method::Corners => (1u64 << self.dispersions.len()) + 1,
        }
    }

    fn total_cases_u128(&self) -> u128 {
        self.conditions.len() as u128 * self.samples() as u128 * self.gains.len() as u128
    }

    /// Number of cases: conditions x samples x gain sets.
    pub fn total_cases(&self) -> u64 {
        self.total_cases_u128().min(u64::MAX as u128) as u64
    }

    /// Where case `c` sits (condition-major, then sample, then gain set).
    pub fn case_key(&self, c: u64) -> CaseKey {
        let g = self.gains.len() as u64;
        let per_condition = self.samples() * g;
        let condition = (c / per_condition) as usize;
        let r = c % per_condition;
        CaseKey {
            condition,
            sample: r / g,
            gain: (r % g) as usize,
        }
    }

    /// The cases of shard `k` of `n` (1-based `k`): the contiguous range
    /// `[floor((k-1) T/n), floor(k T/n))` of the `T` cases; the shards of one `n` partition the
    /// cases in order, so concatenating their rows gives the unsharded run's rows.
    ///
    /// # Errors
    ///
    /// `k` outside `1..=n`, or `n = 0`.
    pub fn shard(&self, k: u64, n: u64) -> Result<std::ops::Range<u64>> {
        if n == 0 || k == 0 || k > n {
            return Err(Error::invalid(
                "shard",
                k as f64,
                format!("must be K/N with 1 <= K <= N (got {k}/{n})"),
            ));
        }
        let t = self.total_cases() as u128;
        let lo = ((k as u128 - 1) * t / n as u128) as u64;
        let hi = (k as u128 * t / n as u128) as u64;
        Ok(lo..hi)
    }

    /// Whether any engine parameter is dispersed (then each sample has its own describing
    /// function table).
    pub fn engine_dispersed(&self) -> bool {
        self.dispersions
            .iter()
            .any(|d| matches!(d.target, Target::Engine(_)))
    }
}

/// Reads a table of flight conditions (CSV): a header row, then one row per condition. Columns:
/// `time`, optionally `name`, and either the eight coefficient keys of [`crate::vehicle::KEYS`] or
/// the nine physical keys of [`crate::physical::PARAMS`] (then `body` gives the stations and
/// radii: the study file's `[body]`). Lines starting with `#` and blank lines are skipped; every
/// error names the line and the column.
pub fn parse_conditions_csv(text: &str, body: Option<(&[f64], &[f64])>) -> Result<Vec<Condition>> {
    let err = |line: usize, d: String| Error::InputFile {
        what: "flight conditions",
        line: Some(line),
        detail: d,
    };
    let mut rows = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((hline, header)) = rows.next() else {
        return Err(Error::InputFile {
            what: "flight conditions",
            line: None,
            detail: "empty table (needs a header row and at least one condition)".into(),
        });
    };
    let cols: Vec<&str> = header.split(',').map(|s| s.trim()).collect();
    let coef: Vec<&str> = KEYS.iter().map(|k| k.0).collect();
    let phys: Vec<&str> = crate::physical::PARAMS.iter().map(|k| k.0).collect();
    for (j, c) in cols.iter().enumerate() {
        if *c != "time" && *c != "name" && !coef.contains(c) && !phys.contains(c) {
            return Err(err(
                hline,
                format!(
                    "unknown column `{c}` (column {}; allowed: time, name, and either {} or {})",
                    j + 1,
                    coef.join(", "),
                    phys.join(", ")
                ),
            ));
        }
        if cols[..j].contains(c) {
            return Err(err(hline, format!("column `{c}` appears twice")));
        }
    }
    if !cols.contains(&"time") {
        return Err(err(hline, "missing column `time`".into()));
    }
    let has_coef = cols.iter().any(|c| coef.contains(c));
    let has_phys = cols.iter().any(|c| phys.contains(c));
    let wanted: &[&str] = match (has_coef, has_phys) {
        (true, false) => &coef,
        (false, true) => &phys,
        _ => {
            return Err(err(
                hline,
                "give either the eight coefficient columns or the nine physical-data columns"
                    .into(),
            ))
        }
    };
    if let Some(m) = wanted.iter().find(|w| !cols.contains(w)) {
        return Err(err(hline, format!("missing column `{m}`")));
    }
    if has_phys && body.is_none() {
        return Err(err(
            hline,
            "physical-data columns need the body: a [body] table with `stations` and `radii` in the study file".into(),
        ));
    }
    let mut out = Vec::new();
    for (line, row) in rows {
        let cells: Vec<&str> = row.split(',').map(|s| s.trim()).collect();
        if cells.len() != cols.len() {
            return Err(err(
                line,
                format!("{} cells, the header has {}", cells.len(), cols.len()),
            ));
        }
        let mut name = None;
        let mut vals = std::collections::HashMap::new();
        for (c, v) in cols.iter().zip(&cells) {
            if *c == "name" {
                name = Some(v.to_string());
                continue;
            }
            let x: f64 = v
                .parse()
                .map_err(|_| err(line, format!("column `{c}`: `{v}` is not a number")))?;
            if !x.is_finite() {
                return Err(err(line, format!("column `{c}`: {x} is not finite")));
            }
            vals.insert(*c, x);
        }
        let time = vals["time"];
        let name = name.unwrap_or_else(|| format!("t = {time} s"));
        let base = if has_coef {
            let v = Vehicle {
                name: name.clone(),
                normal_damping: vals["normal_damping"],
                normal_attitude: vals["normal_attitude"],
                normal_attitude_rate: vals["normal_attitude_rate"],
                control_force: vals["control_force"],
                pitch_normal_rate: vals["pitch_normal_rate"],
                pitch_stiffness: vals["pitch_stiffness"],
                pitch_damping: vals["pitch_damping"],
                control_moment: vals["control_moment"],
            };
            v.validate().map_err(|e| err(line, e.to_string()))?;
            Base::Coefficients(v)
        } else {
            let (st, ra) = body.unwrap_or((&[], &[]));
            let p = PhysicalData {
                name: name.clone(),
                mass: vals["mass"],
                pitch_inertia: vals["pitch_inertia"],
                velocity: vals["velocity"],
                density: vals["density"],
                thrust: vals["thrust"],
                drag: vals["drag"],
                control_thrust: vals["control_thrust"],
                cg_station: vals["cg_station"],
                gimbal_station: vals["gimbal_station"],
                stations: st.to_vec(),
                radii: ra.to_vec(),
                bending: vec![],
            };
            p.vehicle().map_err(|e| err(line, e.to_string()))?;
            Base::Physical(p)
        };
        out.push(Condition {
            time,
            name,
            base,
            bending: vec![],
        });
    }
    if out.is_empty() {
        return Err(err(hline, "no condition rows under the header".into()));
    }
    Ok(out)
}
