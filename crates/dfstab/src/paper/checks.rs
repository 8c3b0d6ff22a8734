//! The comparison with the paper: one row per number the paper states.
//!
//! The rows are data ([`SPECS`]): what the paper says, how far off dfstab may be, where the paper says
//! it, and a function that takes dfstab's value from the [`Results`] (never a typed-in number). A row
//! whose analysis is not on main yet returns `None` and shows as pending.
//!
//! To add a row when an analysis lands: add its result to `Results`, then one [`CheckSpec`] here whose
//! `value` reads it.

use serde::Serialize;

use crate::balance::{LimitCycle, Stability};

use super::Results;

/// Outcome of one comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Within tolerance.
    Pass,
    /// Outside tolerance.
    Fail,
    /// The analysis that computes the value is not available yet.
    Pending,
}

impl Status {
    /// Lower-case name, as shown in the page and in `results.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Pass => "pass",
            Status::Fail => "fail",
            Status::Pending => "pending",
        }
    }
}

/// A number the paper states, and how to read dfstab's counterpart from the results.
pub struct CheckSpec {
    /// Short stable identifier (used in `results.json`).
    pub id: &'static str,
    /// What is compared, in words.
    pub quantity: &'static str,
    /// Unit of the values (empty for dimensionless).
    pub unit: &'static str,
    /// The paper's value.
    pub paper: f64,
    /// Allowed relative difference `|dfstab - paper| / |paper|`.
    pub tolerance: f64,
    /// Where the paper states it.
    pub source: &'static str,
    /// dfstab's value, from the results; `None` while the analysis is not available.
    pub value: fn(&Results) -> Option<f64>,
    /// A known, explained discrepancy: the row is expected to fail its tolerance (the status still
    /// says so), and [`CheckSpec::note`] says why.
    pub known_discrepancy: bool,
    /// Remarks shown with the row (how the value is read, why it differs); may be empty.
    pub note: &'static str,
}

/// One row of the comparison table.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    /// Identifier.
    pub id: String,
    /// What is compared.
    pub quantity: String,
    /// Unit.
    pub unit: String,
    /// The paper's value.
    pub paper: f64,
    /// dfstab's value (`None`: pending).
    pub dfstab: Option<f64>,
    /// Relative difference `(dfstab - paper)/|paper|`.
    pub difference: Option<f64>,
    /// Allowed relative difference.
    pub tolerance: f64,
    /// Pass, fail or pending.
    pub status: Status,
    /// Where the paper states the value.
    pub source: String,
    /// Whether the difference is known and explained in `note` (the row is expected to fail).
    pub known_discrepancy: bool,
    /// Remarks (may be empty).
    pub note: String,
}

/// The stable `mu` interval at `(xi, wn, a0)` from the figure-8 results, if there is exactly one.
fn mu_interval(r: &Results, xi: f64, wn: f64, a0: f64) -> Option<(f64, Option<f64>)> {
    let part = r.fig8.iter().find(|p| (p.xi - xi).abs() < 1e-12)?;
    let set = part
        .sets
        .iter()
        .find(|s| (s.params.wn - wn).abs() < 1e-12 && (s.params.a0 - a0).abs() < 1e-12)?;
    match set.stable_mu.as_slice() {
        [iv] => Some((iv.lo, iv.hi)),
        _ => None,
    }
}

fn max_a0(r: &Results, xi: f64, wn: f64) -> Option<f64> {
    let part = r.fig8.iter().find(|p| (p.xi - xi).abs() < 1e-12)?;
    part.max_a0
        .iter()
        .find(|m| (m.wn - wn).abs() < 1e-12)
        .and_then(|m| m.a0)
}

/// The figure-8 tolerance: values read off a small graph.
const GRAPH: f64 = 0.15;

/// The figure-10 tolerance: values the text reads off the gain-phase construction.
const FIG10: f64 = 0.05;

/// Tolerance of a comparison that must match exactly (a stability encoded as +1/-1).
const EXACT: f64 = 1e-9;

/// The limit cycle of the worked example `(beta_l, a1)` nearest (in `ln sigma`, `ln w`) to the
/// paper's point `(sigma, w)`, among those with stability `only` if given.
fn nearest_cycle(
    r: &Results,
    beta_l: f64,
    a1: f64,
    (sigma, w): (f64, f64),
    only: Option<Stability>,
) -> Option<&LimitCycle> {
    let wc =
        r.worked.as_ref()?.iter().find(|c| {
            (c.beta_limit_deg - beta_l).abs() < 1e-12 && (c.case.a1 - a1).abs() < 1e-12
        })?;
    let d = |c: &LimitCycle| (c.sigma / sigma).ln().powi(2) + (c.w / w).ln().powi(2);
    wc.case
        .limit_cycles
        .cycles
        .iter()
        .filter(|c| only.is_none_or(|s| c.stability == s))
        .min_by(|a, b| d(a).total_cmp(&d(b)))
}

/// `+1` for a stable limit cycle, `-1` for an unstable one, `None` when indeterminate.
fn stability_sign(c: &LimitCycle) -> Option<f64> {
    match c.stability {
        Stability::Stable => Some(1.0),
        Stability::Unstable => Some(-1.0),
        Stability::Indeterminate => None,
    }
}

const NOTE_A1_35: &str =
    "Harmonic balance (balance::case) with the engine's describing function at \
     β_l = 90°, nearest limit cycle to the paper's point.";
const NOTE_BETA45: &str =
    "Known discrepancy. dfstab solves eq. (28) again with 45° stops (γ = sin β \
     changes N): σ = 1.071, β₀ = σ·45°. The paper instead rescales the 90° result, β₀ = 0.9 × 45°, \
     which sin β does not allow; its figures were evidently drawn for 90° stops.";
const NOTE_A1_12: &str = "Known discrepancy (graph reading). At low frequency the G curve and the 1/N \
     curves run almost parallel in the gain-phase plane (Jacobian determinant 0.04 against 1.6 at \
     a₁ = 35): the paper's point (1.5, 0.8) misses eq. (28) by only 0.04 dB and 0.6°, so a sub-degree \
     reading error moves the intersection far. dfstab's root has residual 2e-13; it also finds the \
     stable one-sided limit cycle σ = 0.80, ω = 1.18 that the paper misses (see balance.rs). The \
     true saddle cycle of the nonlinear loop, found exactly at the simulated basin threshold, is \
     in the section on the worked example against the simulation.";

/// Every number the paper states, in the order of the paper.
pub const SPECS: &[CheckSpec] = &[
    CheckSpec {
        id: "fig8a_wn2_a0_10_mu_lo",
        quantity: "ξ = 0.7, ωₙ = 2 rad/s, a₀ = 10: lowest stable μ",
        unit: "1/s",
        paper: 0.35,
        tolerance: GRAPH,
        source: "fig. 8(a), text: 0.35 ≤ μ ≤ 1.2",
        value: |r| mu_interval(r, 0.7, 2.0, 10.0).map(|m| m.0),
        known_discrepancy: false,
        note: "",
    },
    CheckSpec {
        id: "fig8a_wn2_a0_10_mu_hi",
        quantity: "ξ = 0.7, ωₙ = 2 rad/s, a₀ = 10: highest stable μ",
        unit: "1/s",
        paper: 1.2,
        tolerance: GRAPH,
        source: "fig. 8(a), text: 0.35 ≤ μ ≤ 1.2",
        value: |r| mu_interval(r, 0.7, 2.0, 10.0).and_then(|m| m.1),
        known_discrepancy: false,
        note: "",
    },
    CheckSpec {
        id: "fig8a_wn4_a0_10_mu_lo",
        quantity: "ξ = 0.7, ωₙ = 4 rad/s, a₀ = 10: lowest stable μ",
        unit: "1/s",
        paper: 0.13,
        tolerance: GRAPH,
        source: "fig. 8(a), text: about 0.13 ≤ μ ≤ 2.7",
        value: |r| mu_interval(r, 0.7, 4.0, 10.0).map(|m| m.0),
        known_discrepancy: false,
        note: "",
    },
    CheckSpec {
        id: "fig8a_wn4_a0_10_mu_hi",
        quantity: "ξ = 0.7, ωₙ = 4 rad/s, a₀ = 10: highest stable μ",
        unit: "1/s",
        paper: 2.7,
        tolerance: GRAPH,
        source: "fig. 8(a), text: about 0.13 ≤ μ ≤ 2.7",
        value: |r| mu_interval(r, 0.7, 4.0, 10.0).and_then(|m| m.1),
        known_discrepancy: false,
        note: "",
    },
    CheckSpec {
        id: "fig8a_wn3_max_a0",
        quantity: "ξ = 0.7, ωₙ = 3 rad/s: largest stable a₀",
        unit: "",
        paper: 34.0,
        tolerance: GRAPH,
        source: "fig. 8(a), text: a₀ may only be increased to about 34",
        value: |r| max_a0(r, 0.7, 3.0),
        known_discrepancy: false,
        note: "",
    },
    CheckSpec {
        id: "fig10a_a1_35_sigma",
        quantity:
            "a₀ = 20, ωₙ = 2 rad/s, ξ = 0.4, a₁ = 35 s: stable limit cycle, amplitude ratio σ",
        unit: "",
        paper: 0.9,
        tolerance: FIG10,
        source: "fig. 10(a), text: σ about 0.9",
        value: |r| nearest_cycle(r, 90.0, 35.0, (0.9, 2.0), None).map(|c| c.sigma),
        known_discrepancy: false,
        note: NOTE_A1_35,
    },
    CheckSpec {
        id: "fig10a_a1_35_w",
        quantity: "a₀ = 20, ωₙ = 2 rad/s, ξ = 0.4, a₁ = 35 s: stable limit cycle, frequency ω",
        unit: "rad/s",
        paper: 2.0,
        tolerance: FIG10,
        source: "fig. 10(a), text: ω = 2 rad/s",
        value: |r| nearest_cycle(r, 90.0, 35.0, (0.9, 2.0), None).map(|c| c.w),
        known_discrepancy: false,
        note: NOTE_A1_35,
    },
    CheckSpec {
        id: "fig10a_a1_35_stability",
        quantity: "a₀ = 20, ωₙ = 2 rad/s, ξ = 0.4, a₁ = 35 s: stability of that limit cycle \
                   (+1 stable, −1 unstable)",
        unit: "",
        paper: 1.0,
        tolerance: EXACT,
        source: "fig. 10(a), text: a stable limit cycle",
        value: |r| nearest_cycle(r, 90.0, 35.0, (0.9, 2.0), None).and_then(stability_sign),
        known_discrepancy: false,
        note: "Exact: the sign of the harmonic-balance Jacobian (balance.rs, Stability), encoded \
               +1 = stable, −1 = unstable.",
    },
    CheckSpec {
        id: "fig10a_beta_l_45_beta0",
        quantity: "the same limit cycle with β_l = 45°: input amplitude β₀",
        unit: "deg",
        paper: 40.5,
        tolerance: FIG10,
        source: "text after fig. 10(a): β₀ about 40.5°",
        value: |r| nearest_cycle(r, 45.0, 35.0, (0.9, 2.0), None).map(|c| c.beta0_deg),
        known_discrepancy: true,
        note: NOTE_BETA45,
    },
    CheckSpec {
        id: "fig10b_a1_12_sigma",
        quantity:
            "a₀ = 20, ωₙ = 2 rad/s, ξ = 0.4, a₁ = 12 s: unstable limit cycle, amplitude ratio σ",
        unit: "",
        paper: 1.5,
        tolerance: FIG10,
        source: "fig. 10(b), text: σ = 1.5",
        value: |r| {
            nearest_cycle(r, 90.0, 12.0, (1.5, 0.8), Some(Stability::Unstable)).map(|c| c.sigma)
        },
        known_discrepancy: true,
        note: NOTE_A1_12,
    },
    CheckSpec {
        id: "fig10b_a1_12_w",
        quantity: "a₀ = 20, ωₙ = 2 rad/s, ξ = 0.4, a₁ = 12 s: unstable limit cycle, frequency ω",
        unit: "rad/s",
        paper: 0.8,
        tolerance: FIG10,
        source: "fig. 10(b), text: ω = 0.8 rad/s",
        value: |r| nearest_cycle(r, 90.0, 12.0, (1.5, 0.8), Some(Stability::Unstable)).map(|c| c.w),
        known_discrepancy: true,
        note: NOTE_A1_12,
    },
];

/// Evaluates every row of [`SPECS`] against the results.
pub fn evaluate(r: &Results) -> Vec<Check> {
    SPECS.iter().map(|s| row(s, (s.value)(r))).collect()
}

/// One row from its spec and dfstab's value (`None` or non-finite: pending).
pub fn row(s: &CheckSpec, value: Option<f64>) -> Check {
    let v = value.filter(|v| v.is_finite());
    let difference = v.map(|v| (v - s.paper) / s.paper.abs());
    let status = match difference {
        None => Status::Pending,
        Some(d) if d.abs() <= s.tolerance => Status::Pass,
        Some(_) => Status::Fail,
    };
    Check {
        id: s.id.into(),
        quantity: s.quantity.into(),
        unit: s.unit.into(),
        paper: s.paper,
        dfstab: v,
        difference,
        tolerance: s.tolerance,
        status,
        source: s.source.into(),
        known_discrepancy: s.known_discrepancy,
        note: s.note.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pass_fail_pending_at_the_tolerance_edges() {
        let spec = &SPECS[0]; // paper 0.35, tolerance 15 %
        assert_eq!(row(spec, Some(0.35)).status, Status::Pass);
        assert_eq!(row(spec, Some(0.35 * 1.149)).status, Status::Pass);
        assert_eq!(row(spec, Some(0.35 * 0.851)).status, Status::Pass);
        assert_eq!(row(spec, Some(0.35 * 1.151)).status, Status::Fail);
        assert_eq!(row(spec, Some(0.35 * 0.849)).status, Status::Fail);
        assert_eq!(row(spec, None).status, Status::Pending);
        assert_eq!(row(spec, Some(f64::NAN)).status, Status::Pending);
        let r = row(spec, Some(0.28));
        assert!((r.difference.unwrap() + 0.2).abs() < 1e-12);
    }

    #[test]
    fn ids_are_unique_and_paper_values_nonzero() {
        let mut ids: Vec<&str> = SPECS.iter().map(|s| s.id).collect();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), SPECS.len());
        assert!(SPECS.iter().all(|s| s.paper != 0.0 && s.tolerance > 0.0));
    }
}
