//! The loop file's `history` key: the delayed signal before the start of a time-domain run
//! ([`crate::initial_history`]).
//!
//! ```toml
//! [linear]
//! delay = 0.05
//! history = { t = [-0.05, -0.02, 0.0], value = [0.0, 0.3, 0.1] }   # e(t), the element's input
//! # history = 0.2                                                  # or a constant
//!
//! [autopilot]
//! delay = 0.02
//! history = { t = [-0.02, 0.0], value_deg = [0.0, 1.5] }          # the engine command, degrees
//! ```
//!
//! `t` in seconds, increasing, from `-delay` or earlier to `0`; the samples are interpolated
//! piecewise linearly. In `[linear]` the values are the element's input in its own units, in
//! `[autopilot]` the engine command `beta_c` in degrees (`value_deg`, as every angle of a vehicle
//! file). The samples are checked by [`HistorySamples::new`], and against the delay when the
//! loop is built ([`crate::feedback::Loop::with_history`]); every error names `history`.

use super::{located, no_more, number, numbers, parse_err, Table};
use crate::error::Result;
use crate::initial_history::{HistorySamples, InitialHistory};

/// The units of a file's history values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Units {
    /// The element's input, as given (`value`).
    Input,
    /// Degrees of the engine command (`value_deg`), stored in radians.
    Degrees,
}

/// The optional `history` key of `t` (the default, the start held, when absent).
pub(super) fn history_key(text: &str, t: &mut Table, units: Units) -> Result<InitialHistory> {
    let (key, scale) = match units {
        Units::Input => ("value", 1.0),
        Units::Degrees => ("value_deg", 1f64.to_radians()),
    };
    let mut h = match t.remove("history") {
        None => return Ok(InitialHistory::Hold),
        Some(toml::Value::Table(h)) => h,
        Some(v) => {
            let mut one = Table::new();
            one.insert("history".into(), v);
            return match number(text, &mut one, "history") {
                Ok(Some(c)) => Ok(InitialHistory::Constant(c * scale)),
                _ => Err(parse_err(
                    text,
                    Some("history"),
                    format!(
                        "`history` must be a number or a table {{ t = [...], {key} = [...] }} \
                         (times in s, from -delay to 0)"
                    ),
                )),
            };
        }
    };
    let array = |h: &mut Table, k: &str| {
        numbers(text, h, k).map_err(|_| {
            parse_err(
                text,
                Some("history"),
                format!("`history.{k}` must be an array of finite numbers"),
            )
        })
    };
    let times = array(&mut h, "t")?;
    let values = array(&mut h, key)?;
    no_more(text, &h, "history", &format!("t, {key}"))?;
    let (Some(times), Some(values)) = (times, values) else {
        return Err(parse_err(
            text,
            Some("history"),
            format!("`history` needs both `t` and `{key}`"),
        ));
    };
    let values = values.into_iter().map(|v| v * scale).collect();
    HistorySamples::new(times, values)
        .map(InitialHistory::Samples)
        .map_err(|e| located(text, "history", e))
}
