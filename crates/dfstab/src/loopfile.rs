//! Loop files (TOML): a general SISO loop or a launch vehicle, read into a [`LoopSpec`] that builds
//! the [`Loop`] every analysis takes.
//!
//! Two forms (see [`TEMPLATE_GENERAL`] and [`TEMPLATE_VEHICLE`], printed by `dfstab loop --template`):
//!
//! ```toml
//! # a general SISO loop: L(s) from the nonlinearity's output to its input, e = -k L(s) u
//! [linear]
//! num = [10.0]                 # highest power first, as python-control and MATLAB
//! den = [1.0, 3.0, 2.0, 0.0]   # or: a = [[..], ..], b = [..], c = [..], d = 0.0
//! gain = 1.0                   # the loop gain k (default 1), the parameter sweeps run along
//! delay = 0.05                 # optional: a pure delay e^{-s delay} in the loop, s (default 0)
//! [nonlinearity]
//! kind = "saturation"          # saturation | dead-zone | relay | relay-hysteresis | backlash | sine | table | polynomial | three-level-relay | rate-limit | engine
//! limit = 1.0                  # parameters named as in `dfstab df --nonlinearity`
//! ```
//!
//! `[[nonlinearity]]` entries instead make a chain of elements (and linear blocks) at one place
//! ([`crate::nonlinearity::chain`]; the file's form in `loopfile/chain.rs`).
//!
//! ```toml
//! # a launch vehicle: rigid body, bending and slosh modes, autopilot filters, engine with stops
//! [vehicle]
//! preset = "max-q"             # or the eight coefficients of `dfstab vehicle --template`
//! [[vehicle.bending]]
//! frequency = 8.0
//! damping = 0.01
//! gain = 0.5
//! slope = 0.1
//! [autopilot]
//! a0 = 20.0
//! a1 = 12.0
//! delay = 0.02                 # optional: s, between the autopilot's output and the engine command
//! [engine]
//! xi = 0.4
//! wn = 3.0
//! beta_limit_deg = 90.0
//! rate_limit_deg_s = 30.0      # optional: a rate limit on the engine's command (before eq. (3))
//! ```
//!
//! `[autopilot] command_limit_deg` (optional) saturates the command `beta_c`; with either limit
//! the vehicle's nonlinearity is the chain `command saturation > rate limit > engine`
//! ([`crate::nonlinearity::chain::ActuatorLimits`]).
//!
//! Every error names the key, and the line where the file shows it: unknown keys, missing keys,
//! wrong types, improper transfer functions, non-finite numbers.
//!
//! **Delays.** `delay` (s, `0 <= delay <=` [`crate::delay::MAX_DELAY`], default 0) is a pure delay
//! in the loop: in `[linear]` anywhere in the SISO loop (all places are the same loop), in
//! `[autopilot]` between the autopilot's output and the engine command (a flight computer's
//! computation and sampling delay; kept in [`VehicleLoop::delay`]). The frequency-domain analyses
//! take it exactly ([`Loop::with_delay`]), the time domain by the method of steps, from the start
//! held or from `history` (`loopfile/history.rs`: samples, degrees in `[autopilot]`). A delay
//! needs a strictly proper loop through the element's linearisation (a direct feedthrough makes the
//! delayed loop of neutral type): refused at the `delay` line.

use crate::balance::LinearPart;
use crate::error::{Error, Result, VehicleError};
use crate::feedback::Loop;
use crate::lti::AffineTf;
use crate::nonlinearity::{Chain, Coupling, Element};
use crate::plant::VehicleLoop;
use crate::poly::Poly;
use crate::statics::StaticNonlinearity;
use crate::tf::Tf;

mod chain;
mod history;
mod ring;
mod shapes;
mod state_space;

use state_space::state_space_tf;

/// Largest order of a loop file's `L(s)` (degree of `den`, size of `a`, or a vehicle loop's
/// states): [`crate::limits::MAX_LOOP_ORDER`].
pub const MAX_ORDER: usize = crate::limits::MAX_LOOP_ORDER;

/// Largest loop file read, bytes ([`crate::limits::MAX_INPUT_BYTES`]).
pub const MAX_FILE_BYTES: usize = crate::limits::MAX_INPUT_BYTES as usize;

/// A commented general-loop file.
pub const TEMPLATE_GENERAL: &str = r#"# dfstab loop file: a general SISO loop.
# The linear part L(s) runs from the nonlinearity's output u to its input e, with negative
# feedback e = -k L(s) u; k is the loop gain that `linear` and `boundaries` sweep.
[linear]
num = [10.0]                 # numerator, highest power first (as python-control and MATLAB)
den = [1.0, 3.0, 2.0, 0.0]   # denominator, highest power first; L must be proper
# Or a state-space form instead of num/den (one input, one output):
# a = [[0.0, 1.0], [-2.0, -3.0]]
# b = [0.0, 1.0]
# c = [10.0, 0.0]
# d = 0.0
gain = 1.0                   # loop gain k (default 1)
# gain_name = "k"            # how tables and files call it
# delay = 0.05               # a pure delay in the loop, s (default 0)
# history = { t = [-0.05, 0.0], value = [0.0, 0.2] }   # e(t) before the start, t from -delay to 0 (default: e(0) held)

[nonlinearity]
kind = "saturation"          # saturation | dead-zone | relay | relay-hysteresis | backlash | sine | table | polynomial | three-level-relay | rate-limit | engine
limit = 1.0                  # saturation breakpoint, dead-zone half-width, hysteresis half-width, backlash half-gap, three-level-relay dead band
# lower = -0.5, upper = 1.0  # saturation: asymmetric output limits instead of limit
# points = [[-1.0, -1.0], [1.0, 1.0]]   # table: [input, output], 2 to 16, inputs increasing; end slopes extend it
# coefficients = [0.0, 1.0]  # polynomial: c0, c1, ... (lowest power first, degree <= 15)
# input_offset = 0.0         # saturation, dead-zone, table, polynomial, three-level-relay: added to the input
# output_offset = 0.0        # ... added to the output
# slope = 1.0                # saturation, dead-zone, backlash (default 1)
# level = 1.0                # relay, relay-hysteresis output level (default 1)
# rate = 1.0                 # rate-limit: largest output rate, input units per second
# engine (kind = "engine"): xi, wn (rad/s), beta_limit_deg (default 90) and
# coupling = "sine"          # u = sin(beta) (default), or "identity": u = beta
# A chain of elements instead (each output the next one's input): [[nonlinearity]] entries in
# place of the one [nonlinearity] table, with kind = "linear", num = [..], den = [..] for a
# proper linear block between two elements.
"#;

/// A commented launch-vehicle loop file.
pub const TEMPLATE_VEHICLE: &str = r#"# dfstab loop file: a launch vehicle in the pitch plane.
# Loop: gamma = sin(beta) drives the vehicle (eqs. 1-2) and its bending and slosh modes; the gyros
# sense theta + slope_attitude q and theta' + slope_rate q'; the autopilot commands
# beta_c = -F(s) (a0 theta_sensed + a1 theta'_sensed) through the filters F; the engine follows
# beta_c with stops (eqs. 3-4). The gain path is a1 (s).
[vehicle]
preset = "max-q"             # the Appendix B vehicle; or the eight coefficients of `dfstab vehicle --template`

# Any number of bending modes: q'' + 2 damping frequency q' + frequency^2 q = gain * gamma.
[[vehicle.bending]]
frequency = 8.0              # rad/s
damping = 0.01
gain = 0.5                   # generalised force per unit gamma (q units per s^2)
slope = 0.1                  # mode slope at the gyros, rad per unit q (or slope_attitude, slope_rate)

# Slosh modes (spring-mass) need the mass properties:
# [vehicle.mass]
# gyration_radius = 300.0    # sqrt(I/m), inches
# axial_acceleration = 500.0 # in/s^2
# [[vehicle.slosh]]
# mass_ratio = 0.05          # slosh mass / vehicle mass
# station = 200.0            # inches forward of the c.g.
# frequency = 3.0            # rad/s
# damping = 0.02

[autopilot]
a0 = 20.0                    # attitude gain
a1 = 12.0                    # rate gain, s
# delay = 0.02               # s, autopilot output to engine command (default 0)
# history = { t = [-0.02, 0.0], value_deg = [0.0, 1.0] }   # beta_c before the start, deg (default: held)
# command_limit_deg = 10.0   # a saturation of the command beta_c, degrees (default none)
# Any number of cascaded filters, coefficients highest power first:
# [[autopilot.filter]]
# num = [400.0]
# den = [1.0, 28.0, 400.0]

[engine]
xi = 0.4                     # damping ratio, (0, 1)
wn = 3.0                     # natural frequency, rad/s
beta_limit_deg = 90.0        # stop angle, degrees in (0, 90]
# rate_limit_deg_s = 30.0    # a rate limit on the engine's command, deg/s, before eq. (3) (default none)
"#;

/// A loop file read and checked, before the loop is built.
#[derive(Debug, Clone, PartialEq)]
pub enum LoopSpec {
    /// A general SISO loop.
    General {
        /// `L(s)` (without the gain).
        tf: Tf,
        /// The element, or a chain of elements (`[[nonlinearity]]` entries).
        element: Chain,
        /// The gain's name.
        gain_name: String,
        /// The gain.
        gain: f64,
        /// A pure delay in the loop, s (`[linear] delay`; 0: none).
        delay: f64,
        /// The delayed signal before the start (`[linear] history`, `loopfile/history.rs`).
        history: crate::initial_history::InitialHistory,
        /// For a ring of several nonlinear blocks (`[[block]]` entries, `loopfile/ring.rs`), the
        /// ring (`tf` is then its closing link, `element` its chain from the first place on).
        ring: Option<crate::nonlinearity::Ring>,
    },
    /// A launch vehicle with its engine.
    Vehicle {
        /// Rigid body, modes and filters.
        plant: VehicleLoop,
        /// Attitude gain.
        a0: f64,
        /// Rate gain, s.
        a1: f64,
        /// Engine damping ratio.
        xi: f64,
        /// Engine natural frequency, rad/s.
        wn: f64,
        /// Stop angle, degrees.
        beta_limit_deg: f64,
    },
}

/// Overrides of a vehicle loop's values from the command line.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Overrides {
    /// `a0`.
    pub a0: Option<f64>,
    /// `a1`, s.
    pub a1: Option<f64>,
    /// Engine `xi`.
    pub xi: Option<f64>,
    /// Engine `wn`, rad/s.
    pub wn: Option<f64>,
    /// Stop angle, degrees.
    pub beta_limit_deg: Option<f64>,
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// The first line where `key` is assigned (`key =`), or the header `[key]` / `[[...key]]`.
fn key_line(text: &str, key: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            let t = l.trim_start();
            let assign = t
                .strip_prefix(key)
                .is_some_and(|r| r.trim_start().starts_with('='));
            let header = t.starts_with('[') && t.trim_end_matches(']').ends_with(key);
            assign || header
        })
        .map(|i| i + 1)
}

fn parse_err(text: &str, key: Option<&str>, msg: impl Into<String>) -> Error {
    Error::LoopFile {
        line: key.and_then(|k| key_line(text, k)),
        detail: msg.into(),
    }
}

fn located(text: &str, key: &str, e: Error) -> Error {
    match e {
        Error::InvalidParameter {
            name,
            value,
            allowed,
        } => {
            let line = key_line(text, &name).or_else(|| key_line(text, key));
            Error::InvalidParameter {
                name: match line {
                    Some(l) => format!("{name} (loop file line {l})"),
                    None => name,
                },
                value,
                allowed,
            }
        }
        other => other,
    }
}

type Table = toml::Table;

fn take_table(text: &str, t: &mut Table, key: &str) -> Result<Option<Table>> {
    match t.remove(key) {
        None => Ok(None),
        Some(toml::Value::Table(x)) => Ok(Some(x)),
        Some(_) => Err(parse_err(
            text,
            Some(key),
            format!("`{key}` must be a table"),
        )),
    }
}

fn number(text: &str, t: &mut Table, key: &str) -> Result<Option<f64>> {
    let v = match t.remove(key) {
        None => return Ok(None),
        Some(toml::Value::Float(f)) => f,
        Some(toml::Value::Integer(i)) => i as f64,
        Some(_) => {
            return Err(parse_err(
                text,
                Some(key),
                format!("`{key}` must be a number"),
            ))
        }
    };
    if !v.is_finite() {
        return Err(parse_err(
            text,
            Some(key),
            format!("`{key}` = {v} must be a finite number"),
        ));
    }
    Ok(Some(v))
}

fn required(text: &str, t: &mut Table, section: &str, key: &str) -> Result<f64> {
    number(text, t, key)?.ok_or_else(|| {
        parse_err(
            text,
            Some(section),
            format!("missing key `{key}` in [{section}]"),
        )
    })
}

/// The finite numbers of one TOML array; `what` says what `key` must be when an entry is not a
/// number.
fn finite_entries(text: &str, key: &str, a: Vec<toml::Value>, what: &str) -> Result<Vec<f64>> {
    a.into_iter()
        .map(|x| {
            let f = match x {
                toml::Value::Float(f) => f,
                toml::Value::Integer(i) => i as f64,
                _ => {
                    return Err(parse_err(
                        text,
                        Some(key),
                        format!("`{key}` must be {what}"),
                    ))
                }
            };
            if f.is_finite() {
                Ok(f)
            } else {
                Err(parse_err(
                    text,
                    Some(key),
                    format!("`{key}` has the non-finite entry {f}"),
                ))
            }
        })
        .collect()
}

fn numbers(text: &str, t: &mut Table, key: &str) -> Result<Option<Vec<f64>>> {
    const WHAT: &str = "an array of numbers";
    match t.remove(key) {
        None => Ok(None),
        Some(toml::Value::Array(a)) => finite_entries(text, key, a, WHAT).map(Some),
        Some(_) => Err(parse_err(
            text,
            Some(key),
            format!("`{key}` must be {WHAT}"),
        )),
    }
}

fn no_more(text: &str, t: &Table, section: &str, allowed: &str) -> Result<()> {
    match t.keys().next() {
        Some(k) => Err(parse_err(
            text,
            Some(k),
            format!("unknown key `{k}` in [{section}] (allowed: {allowed})"),
        )),
        None => Ok(()),
    }
}

/// The optional `delay` key (s): a finite number in `[0, MAX_DELAY]`
/// ([`crate::delay::check_delay`]), 0 when absent; the error names the key and its line.
fn delay_key(text: &str, t: &mut Table) -> Result<f64> {
    let Some(tau) = number(text, t, "delay")? else {
        return Ok(0.0);
    };
    crate::delay::check_delay(tau).map_err(|e| located(text, "delay", e))
}

/// Highest power first (the file's order) to the ascending [`Poly`].
fn poly_desc(text: &str, key: &str, c: &[f64]) -> Result<Poly> {
    if c.is_empty() {
        return Err(parse_err(text, Some(key), format!("`{key}` is empty")));
    }
    Ok(Poly::new(c.iter().rev().copied().collect()))
}

fn matrix(text: &str, t: &mut Table, key: &str) -> Result<Option<Vec<Vec<f64>>>> {
    const WHAT: &str = "an array of rows of numbers";
    let bad = || parse_err(text, Some(key), format!("`{key}` must be {WHAT}"));
    let Some(v) = t.remove(key) else {
        return Ok(None);
    };
    let toml::Value::Array(rows) = v else {
        return Err(bad());
    };
    rows.into_iter()
        .map(|r| match r {
            toml::Value::Array(r) => finite_entries(text, key, r, WHAT),
            _ => Err(bad()),
        })
        .collect::<Result<Vec<_>>>()
        .map(Some)
}

fn linear_section(text: &str, mut t: Table) -> Result<(Tf, String, f64, f64)> {
    let gain = number(text, &mut t, "gain")?.unwrap_or(1.0);
    let delay = delay_key(text, &mut t)?;
    let gain_name = match t.remove("gain_name") {
        None => "k".to_string(),
        Some(toml::Value::String(s)) if !s.is_empty() => s,
        Some(_) => {
            return Err(parse_err(
                text,
                Some("gain_name"),
                "`gain_name` must be a non-empty string",
            ))
        }
    };
    let num = numbers(text, &mut t, "num")?;
    let den = numbers(text, &mut t, "den")?;
    let a = matrix(text, &mut t, "a")?;
    let b = numbers(text, &mut t, "b")?;
    let c = numbers(text, &mut t, "c")?;
    let d = number(text, &mut t, "d")?;
    no_more(
        text,
        &t,
        "linear",
        "num, den, a, b, c, d, gain, gain_name, delay, history",
    )?;
    let tf = match (num, den, a) {
        (Some(num), Some(den), None) => {
            if b.is_some() || c.is_some() || d.is_some() {
                return Err(parse_err(
                    text,
                    Some("b"),
                    "give either num/den or a/b/c/d in [linear], not both",
                ));
            }
            let n = poly_desc(text, "num", &num)?;
            let dd = poly_desc(text, "den", &den)?;
            if dd.is_zero() {
                return Err(parse_err(text, Some("den"), "`den` is the zero polynomial"));
            }
            if dd.degree().unwrap_or(0) > MAX_ORDER {
                return Err(parse_err(
                    text,
                    Some("den"),
                    format!(
                        "`den` has degree {}, above the largest order of L(s), {MAX_ORDER}",
                        dd.degree().unwrap_or(0)
                    ),
                ));
            }
            if n.degree().unwrap_or(0) > dd.degree().unwrap_or(0) {
                return Err(parse_err(
                    text,
                    Some("num"),
                    format!(
                        "improper transfer function: numerator degree {} exceeds denominator degree {}",
                        n.degree().unwrap_or(0),
                        dd.degree().unwrap_or(0)
                    ),
                ));
            }
            Tf::new(n, dd)?
        }
        (None, None, Some(a)) => state_space_tf(text, a, b, c, d)?,
        (None, None, None) => {
            return Err(parse_err(
                text,
                Some("linear"),
                "[linear] needs `num` and `den`, or `a`, `b` and `c`",
            ))
        }
        _ => {
            return Err(parse_err(
                text,
                Some("linear"),
                "[linear] needs both `num` and `den` (or `a`, `b`, `c`), and not both forms",
            ))
        }
    };
    Ok((tf, gain_name, gain, delay))
}

fn nonlinearity_section(text: &str, mut t: Table) -> Result<Element> {
    let kind = match t.remove("kind") {
        Some(toml::Value::String(s)) => s,
        Some(_) => return Err(parse_err(text, Some("kind"), "`kind` must be a string")),
        None => {
            return Err(parse_err(
                text,
                Some("nonlinearity"),
                "missing key `kind` in [nonlinearity]",
            ))
        }
    };
    let sec = "nonlinearity";
    if let Some(e) = shapes::element(text, &kind, &mut t)? {
        return Ok(e);
    }
    let allowed: &[&str] = match kind.as_str() {
        "saturation" | "dead-zone" | "backlash" => &["limit", "slope"],
        "relay" => &["level"],
        "relay-hysteresis" => &["level", "limit"],
        "sine" => &[],
        "rate-limit" => &["rate"],
        "engine" => &["xi", "wn", "beta_limit_deg", "coupling"],
        _ => &[],
    };
    if let Some(k) = t.keys().find(|k| !allowed.contains(&k.as_str())) {
        if !allowed.is_empty() || kind == "sine" {
            let list = std::iter::once("kind")
                .chain(allowed.iter().copied())
                .collect::<Vec<_>>()
                .join(", ");
            return Err(parse_err(
                text,
                Some(k),
                format!("unknown key `{k}` in [nonlinearity] for kind `{kind}` (allowed: {list})"),
            ));
        }
    }
    let e = match kind.as_str() {
        "saturation" => {
            let slope = number(text, &mut t, "slope")?.unwrap_or(1.0);
            let breakpoint = required(text, &mut t, sec, "limit")?;
            no_more(text, &t, sec, "kind, limit, slope")?;
            Element::Static {
                element: StaticNonlinearity::Saturation { slope, breakpoint },
            }
        }
        "dead-zone" => {
            let slope = number(text, &mut t, "slope")?.unwrap_or(1.0);
            let half_width = required(text, &mut t, sec, "limit")?;
            no_more(text, &t, sec, "kind, limit, slope")?;
            Element::Static {
                element: StaticNonlinearity::DeadZone { slope, half_width },
            }
        }
        "relay" => {
            let level = number(text, &mut t, "level")?.unwrap_or(1.0);
            no_more(text, &t, sec, "kind, level")?;
            Element::Static {
                element: StaticNonlinearity::Relay { level },
            }
        }
        "relay-hysteresis" => {
            let level = number(text, &mut t, "level")?.unwrap_or(1.0);
            let half_width = required(text, &mut t, sec, "limit")?;
            no_more(text, &t, sec, "kind, level, limit")?;
            Element::Static {
                element: StaticNonlinearity::RelayHysteresis { level, half_width },
            }
        }
        "backlash" => {
            let slope = number(text, &mut t, "slope")?.unwrap_or(1.0);
            let half_gap = required(text, &mut t, sec, "limit")?;
            no_more(text, &t, sec, "kind, limit, slope")?;
            Element::Static {
                element: StaticNonlinearity::Backlash { slope, half_gap },
            }
        }
        "sine" => {
            no_more(text, &t, sec, "kind")?;
            Element::Static {
                element: StaticNonlinearity::Sine,
            }
        }
        "rate-limit" => {
            let rate = required(text, &mut t, sec, "rate")?;
            no_more(text, &t, sec, "kind, rate")?;
            Element::RateLimit { rate }
        }
        "engine" => {
            let xi = required(text, &mut t, sec, "xi")?;
            let wn = required(text, &mut t, sec, "wn")?;
            let beta_limit_deg = number(text, &mut t, "beta_limit_deg")?.unwrap_or(90.0);
            let coupling = match t.remove("coupling") {
                None => Coupling::Sine,
                Some(toml::Value::String(c)) if c == "sine" => Coupling::Sine,
                Some(toml::Value::String(c)) if c == "identity" => Coupling::Identity,
                Some(_) => {
                    return Err(parse_err(
                        text,
                        Some("coupling"),
                        "`coupling` must be \"sine\" (u = sin(beta), the default) or \"identity\" (u = beta)",
                    ))
                }
            };
            no_more(text, &t, sec, "kind, xi, wn, beta_limit_deg, coupling")?;
            Element::Engine {
                xi,
                wn,
                beta_limit_deg,
                coupling,
            }
        }
        other => {
            return Err(parse_err(
                text,
                Some("kind"),
                format!("unknown nonlinearity kind `{other}` (allowed: saturation, dead-zone, relay, relay-hysteresis, backlash, sine, {}, rate-limit, engine; and linear, with num and den, between the elements of a [[nonlinearity]] chain)", shapes::KINDS.join(", ")),
            ))
        }
    };
    e.validate()
        .map_err(|err| located(text, "kind", file_key(err, &kind)))?;
    Ok(e)
}

/// An element's error under the loop file's key: the library's `breakpoint`, `half_width` and
/// `half_gap` are the file's `limit` (regression, issue 22 item 16: a negative saturation `limit`
/// was reported as `breakpoint` on the line of `kind`).
fn file_key(err: Error, kind: &str) -> Error {
    match err {
        Error::InvalidParameter {
            name,
            value,
            allowed,
        } if matches!(name.as_str(), "breakpoint" | "half_width" | "half_gap") => {
            let what = match name.as_str() {
                "breakpoint" => "breakpoint",
                "half_width" if kind == "dead-zone" => "half-width",
                "half_width" => "hysteresis half-width",
                _ => "half-gap",
            };
            Error::InvalidParameter {
                name: "limit".into(),
                value,
                allowed: format!("{allowed} (the {kind}'s {what})"),
            }
        }
        other => other,
    }
}

/// Every leaf of a vehicle table is a finite number (or a list of them), except `preset` and `name`:
/// checked here so that the message names the key and its line.
fn check_numbers(text: &str, path: &str, v: &toml::Value) -> Result<()> {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                if k == "preset" || k == "name" {
                    continue;
                }
                check_numbers(text, &format!("{path}.{k}"), x)?;
            }
            Ok(())
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                check_numbers(text, &format!("{path}[{i}]"), x)?;
            }
            Ok(())
        }
        toml::Value::Float(f) if !f.is_finite() => {
            let key = path.rsplit('.').next().unwrap_or(path);
            let key = key.split('[').next().unwrap_or(key);
            Err(parse_err(
                text,
                Some(key),
                format!("`{path}` = {f} must be a finite number"),
            ))
        }
        toml::Value::Float(_) | toml::Value::Integer(_) => Ok(()),
        _ => {
            let key = path.rsplit('.').next().unwrap_or(path);
            let key = key.split('[').next().unwrap_or(key);
            Err(parse_err(
                text,
                Some(key),
                format!("`{path}` must be a number"),
            ))
        }
    }
}

/// Reads a loop file from its text (see the module docs).
pub fn parse(text: &str) -> Result<LoopSpec> {
    if text.len() > MAX_FILE_BYTES {
        return Err(parse_err(
            text,
            None,
            format!(
                "the file has {} bytes, more than the limit {MAX_FILE_BYTES}",
                text.len()
            ),
        ));
    }
    let mut top: Table = toml::from_str(text).map_err(|e| Error::LoopFile {
        line: e.span().map(|s| line_of(text, s.start)),
        detail: e.message().trim().replace('\n', " "),
    })?;
    let linear = take_table(text, &mut top, "linear")?;
    let nonlinearity = chain::take(text, &mut top)?;
    let vehicle = take_table(text, &mut top, "vehicle")?;
    let autopilot = take_table(text, &mut top, "autopilot")?;
    let engine = take_table(text, &mut top, "engine")?;
    let others = [&linear, &vehicle, &autopilot, &engine]
        .iter()
        .any(|t| t.is_some());
    if let Some(spec) = ring::spec(text, &mut top, others || nonlinearity.is_some())? {
        return Ok(spec);
    }
    no_more(
        text,
        &top,
        "top level",
        "[linear] and [nonlinearity], or [vehicle], [autopilot] and [engine]",
    )?;
    match (linear, nonlinearity, vehicle) {
        (Some(l), Some(n), None) => {
            if autopilot.is_some() || engine.is_some() {
                return Err(parse_err(
                    text,
                    Some(if autopilot.is_some() { "autopilot" } else { "engine" }),
                    "[autopilot] and [engine] belong to a vehicle loop, not to a [linear] one",
                ));
            }
            let mut l = l;
            let history = history::history_key(text, &mut l, history::Units::Input)?;
            let (tf, gain_name, gain, delay) = linear_section(text, l)?;
            let element = n;
            let spec = LoopSpec::General {
                tf,
                element,
                gain_name,
                gain,
                delay,
                history,
                ring: None,
            };
            if let LoopSpec::General { history, .. } = &spec {
                history.check(delay).map_err(|e| located(text, "history", e))?;
            }
            if delay > 0.0 {
                // A delay needs a strictly proper delayed loop: refused here, at its line.
                spec.build().map_err(|err| located(text, "delay", err))?;
            }
            Ok(spec)
        }
        (None, None, Some(mut v)) => {
            let mut a = autopilot.ok_or_else(|| {
                parse_err(text, Some("vehicle"), "a vehicle loop needs an [autopilot] table (a0, a1)")
            })?;
            let mut e = engine.ok_or_else(|| {
                parse_err(
                    text,
                    Some("vehicle"),
                    "a vehicle loop needs an [engine] table (xi, wn, beta_limit_deg)",
                )
            })?;
            let a0 = required(text, &mut a, "autopilot", "a0")?;
            let a1 = required(text, &mut a, "autopilot", "a1")?;
            let filters = a.remove("filter");
            let delay = delay_key(text, &mut a)?;
            let history = history::history_key(text, &mut a, history::Units::Degrees)?;
            history.check(delay).map_err(|e| located(text, "history", e))?;
            let command_limit_deg = number(text, &mut a, "command_limit_deg")?;
            no_more(text, &a, "autopilot", "a0, a1, filter, delay, history, command_limit_deg")?;
            let xi = required(text, &mut e, "engine", "xi")?;
            let wn = required(text, &mut e, "engine", "wn")?;
            let beta_limit_deg = number(text, &mut e, "beta_limit_deg")?.unwrap_or(90.0);
            let rate_limit_deg_s = number(text, &mut e, "rate_limit_deg_s")?;
            no_more(text, &e, "engine", "xi, wn, beta_limit_deg, rate_limit_deg_s")?;
            let actuator = crate::nonlinearity::chain::ActuatorLimits {
                command_limit_deg,
                rate_limit_deg_s,
            };
            actuator.validate().map_err(|err| located(text, "engine", err))?;
            check_numbers(text, "vehicle", &toml::Value::Table(v.clone()))?;
            if let Some(f) = &filters {
                check_numbers(text, "autopilot.filter", f)?;
            }
            // The builder's own shape: the rigid body apart from modes, slosh and mass.
            let mut shaped = Table::new();
            for key in ["bending", "slosh", "mass"] {
                if let Some(x) = v.remove(key) {
                    shaped.insert(key.into(), x);
                }
            }
            shaped.insert("vehicle".into(), toml::Value::Table(v));
            if let Some(f) = filters {
                shaped.insert("filters".into(), f);
            }
            let shaped_text = toml::to_string(&shaped).map_err(|e| {
                parse_err(text, Some("vehicle"), format!("vehicle: {e}"))
            })?;
            let plant = VehicleLoop::from_toml_str(&shaped_text).map_err(|err| match err {
                Error::Vehicle(VehicleError::Parse(m)) => {
                    // The builder's message names the key; point at the user's line.
                    let key = m.split('`').nth(1).unwrap_or("vehicle").to_string();
                    let last = m.lines().last().unwrap_or(&m).trim().to_string();
                    parse_err(text, Some(&key), format!("[vehicle]: {last}"))
                }
                other => located(text, "vehicle", other),
            })?;
            let plant = VehicleLoop {
                delay,
                history,
                actuator,
                ..plant
            };
            let spec = LoopSpec::Vehicle {
                plant,
                a0,
                a1,
                xi,
                wn,
                beta_limit_deg,
            };
            spec.build().map_err(|err| located(text, "engine", err))?;
            Ok(spec)
        }
        (Some(_), None, _) => Err(parse_err(
            text,
            Some("linear"),
            "a [linear] loop needs a [nonlinearity] table",
        )),
        (None, Some(_), _) => Err(parse_err(
            text,
            Some("nonlinearity"),
            "a [nonlinearity] table needs a [linear] table (or use [vehicle] with [engine])",
        )),
        (Some(_), Some(_), Some(_)) => Err(parse_err(
            text,
            Some("vehicle"),
            "a loop file is either [linear] + [nonlinearity] or [vehicle] + [autopilot] + [engine], not both",
        )),
        (None, None, None) => Err(parse_err(
            text,
            None,
            "no loop: give [linear] and [nonlinearity], or [vehicle], [autopilot] and [engine]",
        )),
    }
}

impl LoopSpec {
    /// Applies command-line overrides (vehicle loops only: `a0`, `a1`, `xi`, `wn`, `beta_limit`).
    ///
    /// # Errors
    ///
    /// An override given for a general loop, which has none of these parameters.
    pub fn with_overrides(mut self, o: &Overrides) -> Result<Self> {
        match &mut self {
            LoopSpec::Vehicle {
                a0,
                a1,
                xi,
                wn,
                beta_limit_deg,
                ..
            } => {
                *a0 = o.a0.unwrap_or(*a0);
                *a1 = o.a1.unwrap_or(*a1);
                *xi = o.xi.unwrap_or(*xi);
                *wn = o.wn.unwrap_or(*wn);
                *beta_limit_deg = o.beta_limit_deg.unwrap_or(*beta_limit_deg);
            }
            LoopSpec::General { .. } => {
                for (name, v) in [
                    ("a0", o.a0),
                    ("a1", o.a1),
                    ("xi", o.xi),
                    ("wn", o.wn),
                    ("beta-limit", o.beta_limit_deg),
                ] {
                    if let Some(v) = v {
                        return Err(Error::invalid(
                            name,
                            v,
                            "applies to vehicle loop files only; a [linear] loop has its own gain",
                        ));
                    }
                }
            }
        }
        Ok(self)
    }

    /// Checks one value `k` of the loop's gain path before a loop is built at it: the rate gain
    /// `a1` of a vehicle loop must be > 0, the gain of a general loop finite.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming the gain (`a1`, or the file's `gain_name`).
    pub fn check_gain(&self, k: f64) -> Result<f64> {
        match self {
            LoopSpec::Vehicle { .. } => crate::error::require_positive("a1", k),
            LoopSpec::General { gain_name, .. } => crate::error::require_finite(gain_name, k),
        }
    }

    /// Builds the loop. A vehicle without modes, slosh or filters is exactly the paper's loop
    /// ([`Loop::lester`]).
    pub fn build(&self) -> Result<Loop> {
        match self {
            LoopSpec::General {
                ring: Some(r),
                gain_name,
                gain,
                ..
            } => Loop::from_ring(r, gain_name, *gain),
            LoopSpec::General {
                tf,
                element,
                gain_name,
                gain,
                delay,
                history,
                ring: None,
            } => Loop::siso(tf, element.clone(), gain_name, *gain)?
                .with_delay(*delay)?
                .with_history(history.clone()),
            LoopSpec::Vehicle {
                plant,
                a0,
                a1,
                xi,
                wn,
                beta_limit_deg,
            } => {
                if plant.is_rigid() {
                    let mut l = Loop::lester(&plant.vehicle, *a0, *a1, *xi, *wn, *beta_limit_deg)?;
                    if !plant.actuator.is_none() {
                        l.element =
                            plant
                                .actuator
                                .chain(Element::engine(*xi, *wn, *beta_limit_deg)?)?;
                    }
                    l.plant = Some(plant.clone());
                    return l
                        .with_delay(plant.delay)?
                        .with_history(plant.history.clone());
                }
                crate::plant::check_gains(*a0, *a1)?;
                let lin: AffineTf = plant.linear_part(*a0)?;
                let mut l = Loop::new(
                    LinearPart::affine(&lin, *a1),
                    plant
                        .actuator
                        .chain(Element::engine(*xi, *wn, *beta_limit_deg)?)?,
                    "a1",
                )?;
                l.a0 = Some(*a0);
                l.plant = Some(plant.clone());
                l.with_delay(plant.delay)?
                    .with_history(plant.history.clone())
            }
        }
    }
}

/// Reads and builds a loop file from disk: at most [`MAX_FILE_BYTES`] are read; the error names
/// the file.
pub fn read(path: &std::path::Path) -> Result<LoopSpec> {
    use std::io::Read;
    let io = |e: std::io::Error| Error::LoopFile {
        line: None,
        detail: format!("cannot read {}: {e}", path.display()),
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if meta.is_dir() {
        return Err(Error::LoopFile {
            line: None,
            detail: format!("{} is a directory", path.display()),
        });
    }
    let f = std::fs::File::open(path).map_err(io)?;
    let mut buf = Vec::new();
    f.take(MAX_FILE_BYTES as u64 + 1)
        .read_to_end(&mut buf)
        .map_err(io)?;
    if buf.len() > MAX_FILE_BYTES {
        return Err(Error::LoopFile {
            line: None,
            detail: format!(
                "{} is larger than the limit of {MAX_FILE_BYTES} bytes",
                path.display()
            ),
        });
    }
    let text = String::from_utf8(buf).map_err(|_| Error::LoopFile {
        line: None,
        detail: format!("{} is not UTF-8 text", path.display()),
    })?;
    parse(&text)
}
