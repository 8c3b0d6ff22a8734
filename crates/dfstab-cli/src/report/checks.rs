//! The comparison with the paper: one row per number the paper states.
//!
//! The rows are data ([`SPECS`]): what the paper says, how far off dfstab may be, where the paper says
//! it, and a function that takes dfstab's value from the [`Results`] (never a typed-in number). A row
//! whose analysis is not on main yet returns `None` and shows as pending.
//!
//! To add a row when an analysis lands: add its result to `Results`, then one [`CheckSpec`] here whose
//! `value` reads it.

use serde::Serialize;

use super::results::Results;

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
    },
    CheckSpec {
        id: "fig8a_wn2_a0_10_mu_hi",
        quantity: "ξ = 0.7, ωₙ = 2 rad/s, a₀ = 10: highest stable μ",
        unit: "1/s",
        paper: 1.2,
        tolerance: GRAPH,
        source: "fig. 8(a), text: 0.35 ≤ μ ≤ 1.2",
        value: |r| mu_interval(r, 0.7, 2.0, 10.0).and_then(|m| m.1),
    },
    CheckSpec {
        id: "fig8a_wn4_a0_10_mu_lo",
        quantity: "ξ = 0.7, ωₙ = 4 rad/s, a₀ = 10: lowest stable μ",
        unit: "1/s",
        paper: 0.13,
        tolerance: GRAPH,
        source: "fig. 8(a), text: about 0.13 ≤ μ ≤ 2.7",
        value: |r| mu_interval(r, 0.7, 4.0, 10.0).map(|m| m.0),
    },
    CheckSpec {
        id: "fig8a_wn4_a0_10_mu_hi",
        quantity: "ξ = 0.7, ωₙ = 4 rad/s, a₀ = 10: highest stable μ",
        unit: "1/s",
        paper: 2.7,
        tolerance: GRAPH,
        source: "fig. 8(a), text: about 0.13 ≤ μ ≤ 2.7",
        value: |r| mu_interval(r, 0.7, 4.0, 10.0).and_then(|m| m.1),
    },
    CheckSpec {
        id: "fig8a_wn3_max_a0",
        quantity: "ξ = 0.7, ωₙ = 3 rad/s: largest stable a₀",
        unit: "",
        paper: 34.0,
        tolerance: GRAPH,
        source: "fig. 8(a), text: a₀ may only be increased to about 34",
        value: |r| max_a0(r, 0.7, 3.0),
    },
    CheckSpec {
        id: "fig10a_a1_35_sigma",
        quantity:
            "a₀ = 20, ωₙ = 2 rad/s, ξ = 0.4, a₁ = 35 s: stable limit cycle, amplitude ratio σ",
        unit: "",
        paper: 0.9,
        tolerance: GRAPH,
        source: "fig. 10(a), text: σ about 0.9",
        value: |_| None,
    },
    CheckSpec {
        id: "fig10a_a1_35_w",
        quantity: "a₀ = 20, ωₙ = 2 rad/s, ξ = 0.4, a₁ = 35 s: stable limit cycle, frequency ω",
        unit: "rad/s",
        paper: 2.0,
        tolerance: GRAPH,
        source: "fig. 10(a), text: ω = 2 rad/s",
        value: |_| None,
    },
    CheckSpec {
        id: "fig10a_beta_l_45_beta0",
        quantity: "the same limit cycle with β_l = 45°: input amplitude β₀",
        unit: "deg",
        paper: 40.5,
        tolerance: GRAPH,
        source: "text after fig. 10(a): β₀ about 40.5°",
        value: |_| None,
    },
    CheckSpec {
        id: "fig10b_a1_12_sigma",
        quantity:
            "a₀ = 20, ωₙ = 2 rad/s, ξ = 0.4, a₁ = 12 s: unstable limit cycle, amplitude ratio σ",
        unit: "",
        paper: 1.5,
        tolerance: GRAPH,
        source: "fig. 10(b), text: σ = 1.5",
        value: |_| None,
    },
    CheckSpec {
        id: "fig10b_a1_12_w",
        quantity: "a₀ = 20, ωₙ = 2 rad/s, ξ = 0.4, a₁ = 12 s: unstable limit cycle, frequency ω",
        unit: "rad/s",
        paper: 0.8,
        tolerance: GRAPH,
        source: "fig. 10(b), text: ω = 0.8 rad/s",
        value: |_| None,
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
