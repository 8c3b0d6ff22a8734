//! `--history FILE.csv`: a user's initial history of the delayed signal over `[-delay, 0]` for
//! the time-domain commands that run from one (`simulate`, `orbit`, `attractor`), instead of its
//! start value held; the same history a loop file's `history` key gives
//! ([`dfstab::time::history::history_from_csv`], checked against the delay by
//! [`dfstab::feedback::Loop::with_history`]; every error names `history`).

use std::path::PathBuf;

use anyhow::{Context, Result};
use dfstab::feedback::Loop;
use dfstab::time::history::{history_from_csv, HistoryUnits};

/// The `--history` flag.
#[derive(Debug, Clone, clap::Args)]
pub struct HistoryArg {
    /// The delayed signal over [-delay, 0] before the run, instead of its start value held: a
    /// CSV with a header `t,value` (the element's input; for vehicle loops `t,value_deg`, the
    /// engine command in degrees), t in s increasing from -delay or earlier to 0, interpolated
    /// piecewise linearly. Needs a delay (--delay or the loop file's); overrides a loop file's
    /// `history`.
    #[arg(long, value_name = "FILE.csv")]
    pub history: Option<PathBuf>,
}

impl HistoryArg {
    /// `base` with the file's history, if one was given (after the delay is set: the history
    /// is checked against it).
    ///
    /// # Errors
    ///
    /// An unreadable file; the library's refusals of the history, naming `history`.
    pub fn apply(&self, base: Loop) -> Result<Loop> {
        let Some(path) = &self.history else {
            return Ok(base);
        };
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("--history {}: cannot read it", path.display()))?;
        let h = history_from_csv(&text, HistoryUnits::of(&base))?;
        Ok(base.with_history(h)?)
    }
}
