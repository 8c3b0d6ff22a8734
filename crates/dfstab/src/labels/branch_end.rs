//! Why a branch ended: one vocabulary for the traced describing-function curves
//! ([`crate::balance`]) and the continued exact orbits ([`crate::time::continuation`]).
//!
//! # Wire form
//!
//! One form for both: internally tagged with snake_case names, `{"kind": "linear", "a1": 3.2}`,
//! `{"kind": "search_box"}`, `{"kind": "gain_bound"}` (`docs/output.md`, `boundaries` and
//! `orbit --continue`). [`BranchEnd::name`] is the tag alone, for table and CSV cells.

use serde::{Deserialize, Serialize};

/// Why a traced or continued branch ended.
///
/// The harmonic-balance tracer of the boundary curves ends a branch with [`BranchEnd::Linear`],
/// [`BranchEnd::SearchBox`], [`BranchEnd::Closed`], [`BranchEnd::BranchLost`],
/// [`BranchEnd::Jump`], [`BranchEnd::Stalled`] or [`BranchEnd::MaxPoints`]; the pseudo-arclength
/// continuation of exact orbits with [`BranchEnd::GainBound`], [`BranchEnd::MaxPoints`],
/// [`BranchEnd::CorrectorFailed`] or [`BranchEnd::Equilibrium`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum BranchEnd {
    /// At `sigma -> 0`, on the linear boundary at rate gain `a1`.
    Linear {
        /// The rate gain reached.
        a1: f64,
    },
    /// At the edge of the search box (`sigma_max`, `w` range, `a1` in `(0, a1_max]`).
    SearchBox,
    /// The branch closes on itself.
    Closed,
    /// The describing-function branch ends (its steady state disappears).
    BranchLost,
    /// `N` jumps here (the default engine branch switches between coexisting steady states, see
    /// [`crate::balance`]); the tracer does not jump between solutions.
    Jump,
    /// The step size fell below `h_min` (reported, not hidden).
    Stalled,
    /// `max_points` reached.
    MaxPoints,
    /// The continued branch left the gain interval.
    GainBound,
    /// The continuation's corrector failed with the step at `ds_min`.
    CorrectorFailed,
    /// The continued orbit shrank to the equilibrium.
    Equilibrium,
}

impl BranchEnd {
    /// The variant's name, as in the `kind` tag of its serde form (`"gain_bound"`): the label
    /// of a table or CSV cell.
    pub fn name(self) -> &'static str {
        match self {
            Self::Linear { .. } => "linear",
            Self::SearchBox => "search_box",
            Self::Closed => "closed",
            Self::BranchLost => "branch_lost",
            Self::Jump => "jump",
            Self::Stalled => "stalled",
            Self::MaxPoints => "max_points",
            Self::GainBound => "gain_bound",
            Self::CorrectorFailed => "corrector_failed",
            Self::Equilibrium => "equilibrium",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [BranchEnd; 10] = [
        BranchEnd::Linear { a1: 2.5 },
        BranchEnd::SearchBox,
        BranchEnd::Closed,
        BranchEnd::BranchLost,
        BranchEnd::Jump,
        BranchEnd::Stalled,
        BranchEnd::MaxPoints,
        BranchEnd::GainBound,
        BranchEnd::CorrectorFailed,
        BranchEnd::Equilibrium,
    ];

    /// One wire form for the traced describing-function curves and the continued exact orbits
    /// (issue 21: the continuation wrote a bare kebab-case string beside the curves' tagged
    /// form). The curves' form is the one the report's digest holds, so it must not move.
    #[test]
    fn one_tagged_wire_form_reads_back_and_names_every_variant() {
        assert_eq!(
            serde_json::to_string(&BranchEnd::Linear { a1: 2.5 }).unwrap(),
            r#"{"kind":"linear","a1":2.5}"#
        );
        assert_eq!(
            serde_json::to_string(&BranchEnd::GainBound).unwrap(),
            r#"{"kind":"gain_bound"}"#
        );
        for e in ALL {
            let v = serde_json::to_value(e).unwrap();
            assert_eq!(v["kind"], e.name(), "{v}");
            assert_eq!(serde_json::from_value::<BranchEnd>(v).unwrap(), e);
        }
        assert!(serde_json::from_str::<BranchEnd>(r#""gain-bound""#).is_err());
    }
}
