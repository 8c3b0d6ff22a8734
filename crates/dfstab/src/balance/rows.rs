//! A limit cycle and the figure-11 verdict as reported: the one form the CLI's `limit-cycles`
//! JSON and Python's `Loop.limit_cycles` both serialise (docs/output.md).
//!
//! The amplitude is in the element input's units (`sigma beta_l` for the engine, in rad); engine
//! loops also carry the paper's `sigma = beta0/beta_l` and `beta0_deg`, which other loops omit.

use serde::{Deserialize, Serialize};

use super::{LimitCycle, Stability, Verdict};
use crate::labels::BranchLabel;

/// One limit cycle as reported (the serde name is `LimitCycle`: Python's record class; the
/// field order is its `repr`'s, the CLI's JSON sorts the keys).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "LimitCycle")]
pub struct LimitCycleRow {
    /// The engine's amplitude ratio `sigma = beta0/beta_l` (engine loops only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<f64>,
    /// Frequency, rad/s.
    pub w: f64,
    /// The engine's command amplitude `beta0`, deg (engine loops only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta0_deg: Option<f64>,
    /// Classification by the Jacobian sign.
    pub stability: Stability,
    /// Describing-function branch.
    pub branch: BranchLabel,
    /// `|1 + N G(jw)|`.
    pub residual: f64,
    /// The filter hypothesis' ratio ([`LimitCycle::harmonic_ratio`]).
    pub harmonic_ratio: Option<f64>,
    /// The mean of the element's input over the cycle.
    pub bias: f64,
    /// Amplitude of the element's input (`sigma` times the scale).
    pub amplitude: f64,
    /// The input amplitude of every nonlinear element around the loop, from the first
    /// ([`crate::ring`]); `[amplitude]` for a loop of one element.
    #[serde(default)]
    pub amplitudes: Vec<f64>,
}

impl LimitCycleRow {
    /// The row of `c` with the amplitude `c.sigma * scale` (`scale` is `beta_l` in rad for the
    /// engine, else 1); `engine` keeps the engine's `sigma` and `beta0_deg`.
    pub fn of(c: &LimitCycle, scale: f64, engine: bool) -> Self {
        LimitCycleRow {
            sigma: engine.then_some(c.sigma),
            w: c.w,
            beta0_deg: engine.then_some(c.beta0_deg),
            stability: c.stability,
            branch: c.branch,
            residual: c.residual,
            harmonic_ratio: c.harmonic_ratio,
            bias: c.bias,
            amplitude: c.sigma * scale,
            amplitudes: vec![c.sigma * scale],
        }
    }
}

/// The name of a [`Verdict`] (its `kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VerdictKind {
    /// [`Verdict::Stable`].
    Stable,
    /// [`Verdict::StableBelow`].
    StableBelow,
    /// [`Verdict::StableLimitCycle`].
    StableLimitCycle,
    /// [`Verdict::Divergent`].
    Divergent,
}

/// The figure-11 verdict as reported (the serde name is `Verdict`: Python's record class): its
/// kind and, where it names a threshold or a cycle, the amplitude (and the engine's `sigma`)
/// and the frequency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Verdict")]
pub struct VerdictRow {
    /// Which verdict.
    pub kind: VerdictKind,
    /// The cycle's frequency, rad/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub w: Option<f64>,
    /// The threshold's or the cycle's amplitude in the element input's units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<f64>,
    /// Its `sigma` (engine loops only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<f64>,
}

impl VerdictRow {
    /// The row of `v` with amplitudes scaled as in [`LimitCycleRow::of`].
    pub fn of(v: &Verdict, scale: f64, engine: bool) -> Self {
        let (kind, sigma, w) = match *v {
            Verdict::Stable => (VerdictKind::Stable, None, None),
            Verdict::StableBelow { sigma } => (VerdictKind::StableBelow, Some(sigma), None),
            Verdict::StableLimitCycle { sigma, w } => {
                (VerdictKind::StableLimitCycle, Some(sigma), Some(w))
            }
            Verdict::Divergent => (VerdictKind::Divergent, None, None),
        };
        VerdictRow {
            kind,
            w,
            amplitude: sigma.map(|s| s * scale),
            sigma: sigma.filter(|_| engine),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn engine_fields_only_for_engine_loops() {
        let v = Verdict::StableLimitCycle { sigma: 1.5, w: 2.0 };
        let e = serde_json::to_string(&VerdictRow::of(&v, 0.5, true)).unwrap();
        assert_eq!(
            e,
            r#"{"kind":"stable_limit_cycle","w":2.0,"amplitude":0.75,"sigma":1.5}"#
        );
        let o = serde_json::to_string(&VerdictRow::of(&v, 1.0, false)).unwrap();
        assert_eq!(
            o,
            r#"{"kind":"stable_limit_cycle","w":2.0,"amplitude":1.5}"#
        );
        let d = serde_json::to_string(&VerdictRow::of(&Verdict::Divergent, 0.5, true)).unwrap();
        assert_eq!(d, r#"{"kind":"divergent"}"#);
        let b = VerdictRow::of(&Verdict::StableBelow { sigma: 0.25 }, 2.0, true);
        assert_eq!(b.kind, VerdictKind::StableBelow);
        assert_eq!((b.amplitude, b.sigma, b.w), (Some(0.5), Some(0.25), None));
    }
}
