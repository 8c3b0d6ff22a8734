//! Errors of the library.
//!
//! One [`enum@Error`] type for the whole crate. Every variant carries the context a user needs to act on it:
//! the parameter's name, the value it was given and what is allowed. Solvers that fail say which solver
//! and why; they never return a quiet wrong answer.

use thiserror::Error;

/// Result alias used throughout the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Every error the library can return.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum Error {
    /// A numeric parameter is outside its allowed range (or not finite).
    #[error("invalid parameter `{name}` = {}: {allowed}", show(*.value))]
    InvalidParameter {
        /// Parameter name as the user knows it (CLI flag or file key without dashes).
        name: String,
        /// The value that was given.
        value: f64,
        /// What is allowed, in words (e.g. "must be in (0, 1)").
        allowed: String,
    },
    /// A label (text naming one of a fixed set of things, e.g. a branch) that is not one.
    #[error("invalid {name} `{label}`: {allowed}")]
    InvalidLabel {
        /// What the label names.
        name: &'static str,
        /// The label that was given.
        label: String,
        /// What is allowed, in words.
        allowed: String,
    },
    /// A vehicle description (TOML) could not be used.
    #[error("vehicle: {0}")]
    Vehicle(#[from] VehicleError),
    /// A loop file could not be used: what is wrong, and the line where the file shows it.
    #[error("loop file{}: {detail}", line.map(|l| format!(" line {l}")).unwrap_or_default())]
    LoopFile {
        /// 1-based line of the offending key or table, when known.
        line: Option<usize>,
        /// What is wrong, naming the key.
        detail: String,
    },
    /// An input file (physical data, a study file, a table of flight conditions) could not be
    /// used: what it is, the line where the file shows the problem, and what is wrong (naming the
    /// key).
    #[error("{what}{}: {detail}", line.map(|l| format!(" line {l}")).unwrap_or_default())]
    InputFile {
        /// Which kind of file (`study file`, `physical data`, `flight conditions`).
        what: &'static str,
        /// 1-based line of the offending key or table, when known.
        line: Option<usize>,
        /// What is wrong, naming the key.
        detail: String,
    },
    /// An error with what was being computed when it happened.
    #[error("{what}: {source}")]
    Context {
        /// What was being computed.
        what: String,
        /// The error.
        source: Box<Error>,
    },
    /// An iterative solver stopped without meeting its tolerance.
    #[error("{solver} did not converge: {detail}")]
    NoConvergence {
        /// Which solver.
        solver: &'static str,
        /// What went wrong (iterations, residual reached, bracket lost, ...).
        detail: String,
    },
    /// Work counted before it starts is above its limit ([`crate::limits`]); the caller may force
    /// it.
    #[error("{what}: {} {unit} is over the limit of {} {unit}", show_count(*.count), show_count(*.max))]
    OverLimit {
        /// The work (`linear grid xi x wn x a0 = 1 x 1000 x 1000`).
        what: String,
        /// Its count.
        count: u128,
        /// The limit.
        max: u128,
        /// What is counted, plural.
        unit: &'static str,
    },
    /// The estimated memory of an output is above what may be used ([`crate::limits`]).
    #[error("{what}: needs about {} GiB, more than {of} ({} GiB)", gib(*.need), gib(*.cap))]
    OverMemory {
        /// The work.
        what: String,
        /// Bytes needed, about.
        need: u128,
        /// Bytes allowed.
        cap: u128,
        /// What the allowance is (`a quarter of the machine's memory`).
        of: &'static str,
    },
    /// A computation met a case it cannot handle (e.g. a singular matrix); says which.
    #[error("{what}: {detail}")]
    Numerical {
        /// The computation.
        what: &'static str,
        /// Why it failed.
        detail: String,
    },
    /// The computation was stopped by its [`crate::cancel::Token`] (`Ctrl-C`).
    #[error("cancelled")]
    Cancelled,
}

/// A value as a user reads it: plain for everyday magnitudes, in exponent form for very large or
/// very small ones (so `1e300` is not printed with 300 digits).
pub(crate) fn show(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e6).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A count as a user reads it (`1.000e12` style from a million up).
fn show_count(n: u128) -> String {
    if n < 1_000_000 {
        n.to_string()
    } else {
        format!("{:.3e}", n as f64)
    }
}

/// Bytes in GiB, one decimal (exponent form from 10^4 GiB up).
fn gib(b: u128) -> String {
    let g = b as f64 / (1u128 << 30) as f64;
    if g < 1e4 {
        format!("{g:.1}")
    } else {
        format!("{g:.1e}")
    }
}

/// Problems with a vehicle file.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum VehicleError {
    /// The file is not valid TOML, or a key has the wrong type.
    #[error("cannot parse vehicle TOML: {0}")]
    Parse(String),
    /// A required coefficient is missing.
    #[error("missing key `{0}`")]
    MissingKey(String),
    /// An unknown key is present (probably a typo).
    #[error("unknown key `{key}` (allowed keys: {allowed})")]
    UnknownKey {
        /// The offending key.
        key: String,
        /// The keys that are allowed.
        allowed: String,
    },
    /// A coefficient is NaN or infinite.
    #[error("key `{key}` = {value} is not finite")]
    NotFinite {
        /// The key.
        key: String,
        /// Its value.
        value: f64,
    },
    /// The coefficients describe a degenerate vehicle (no control authority in pitch, say).
    #[error("degenerate vehicle: {0}")]
    Degenerate(String),
}

impl Error {
    /// Shorthand for [`Error::InvalidParameter`].
    pub fn invalid(name: impl Into<String>, value: f64, allowed: impl Into<String>) -> Self {
        Error::InvalidParameter {
            name: name.into(),
            value,
            allowed: allowed.into(),
        }
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn require_positive(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(name, value, "must be a finite number > 0"))
    }
}

/// Checks that `value` is finite and non-negative.
pub(crate) fn require_non_negative(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(name, value, "must be a finite number >= 0"))
    }
}

/// Checks that `value` is finite and lies in the open interval `(lo, hi)`.
pub(crate) fn require_open(name: &str, value: f64, lo: f64, hi: f64) -> Result<f64> {
    if value.is_finite() && value > lo && value < hi {
        Ok(value)
    } else {
        Err(Error::invalid(
            name,
            value,
            format!("must be in ({lo}, {hi})"),
        ))
    }
}

/// Checks that `value` is finite and lies in the half-open interval `(lo, hi]`.
pub fn require_open_closed(name: &str, value: f64, lo: f64, hi: f64) -> Result<f64> {
    if value.is_finite() && value > lo && value <= hi {
        Ok(value)
    } else {
        Err(Error::invalid(
            name,
            value,
            format!("must be in ({lo}, {hi}]"),
        ))
    }
}

/// Checks that `value` is finite.
pub fn require_finite(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::invalid(name, value, "must be a finite number"))
    }
}

#[cfg(test)]
mod tests {
    use super::Error;

    #[test]
    fn values_are_shown_readably() {
        let msg = |v: f64| Error::invalid("x", v, "must be small").to_string();
        assert_eq!(msg(-1.0), "invalid parameter `x` = -1: must be small");
        assert_eq!(msg(0.25), "invalid parameter `x` = 0.25: must be small");
        assert_eq!(msg(0.0), "invalid parameter `x` = 0: must be small");
        assert_eq!(msg(1e300), "invalid parameter `x` = 1e300: must be small");
        assert_eq!(
            msg(-2.5e-30),
            "invalid parameter `x` = -2.5e-30: must be small"
        );
        assert_eq!(msg(f64::NAN), "invalid parameter `x` = NaN: must be small");
        assert_eq!(
            msg(f64::INFINITY),
            "invalid parameter `x` = inf: must be small"
        );
    }
}
