//! `--loop FILE` helpers of the time-domain commands (`simulate`, `orbit`, `verify`,
//! `attractor`, `orbit --continue`, see [`crate::commands::time_domain`]): which flags were typed,
//! the overrides they make, and the gains to run.
//!
//! On vehicle loops, `--a0`, `--a1`, `--xi`, `--wn` and `--beta-limit` typed on the command line
//! override the file (a flag's default does not); the gain path is `a1`. On general loops the gain
//! path is the file's `gain` (named by `gain_name`, `k` by default) and `--gain` lists its values.

use anyhow::{bail, Context, Result};
use dfstab::loopfile::{LoopSpec, Overrides};

use crate::common::NumList;
pub use crate::resolve::LoopFileArg;

/// Whether `flag` (e.g. `--a1`) was typed on the command line, as `--a1 V` or `--a1=V`.
pub fn given(flag: &str) -> bool {
    std::env::args_os().skip(1).any(|a| {
        a.to_str().is_some_and(|s| {
            s == flag
                || s.strip_prefix(flag)
                    .is_some_and(|rest| rest.starts_with('='))
        })
    })
}

/// The single value of a list flag typed with `--loop` (`None` when not typed).
pub fn single(flag: &str, list: &NumList) -> Result<Option<f64>> {
    if !given(flag) {
        return Ok(None);
    }
    match list.0.as_slice() {
        [v] => Ok(Some(*v)),
        _ => bail!("with --loop, {flag} takes one value (got {})", list.0.len()),
    }
}

/// The value of a scalar flag when typed.
pub fn typed(flag: &str, v: f64) -> Option<f64> {
    given(flag).then_some(v)
}

impl LoopFileArg {
    /// The loop file read and checked, with the overrides applied; `None` without `--loop`.
    pub fn spec(&self, o: impl FnOnce() -> Result<Overrides>) -> Result<Option<LoopSpec>> {
        let Some(path) = &self.loop_file else {
            return Ok(None);
        };
        let o = o()?;
        let spec = dfstab::loopfile::read(path)?;
        let spec = spec
            .with_overrides(&o)
            .with_context(|| format!("loop file {}", path.display()))?;
        Ok(Some(spec))
    }
}
