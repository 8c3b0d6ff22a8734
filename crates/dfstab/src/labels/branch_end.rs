//! Why a branch ended: one vocabulary for the traced describing-function curves
//! ([`crate::balance`]) and the continued exact orbits ([`crate::time::continuation`]).
//!
//! # Wire forms
//!
//! Both forms are those the two branch records have always written, so JSON files and the report's
//! digest do not change:
//!
//! - the type's own serde form, used by the harmonic-balance curves, is internally tagged,
//!   `{"kind": "linear", "a1": 3.2}`, `{"kind": "search_box"}`;
//! - the continuation's records write the end as a bare kebab-case string, `"gain-bound"`,
//!   through the field adapter [`kebab`] (`#[serde(with = "crate::labels::branch_end::kebab")]`).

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
    /// The continuation's kebab-case name of a variant without data (`"gain-bound"`), `None` for
    /// [`BranchEnd::Linear`].
    pub fn kebab_name(self) -> Option<&'static str> {
        Some(match self {
            Self::Linear { .. } => return None,
            Self::SearchBox => "search-box",
            Self::Closed => "closed",
            Self::BranchLost => "branch-lost",
            Self::Jump => "jump",
            Self::Stalled => "stalled",
            Self::MaxPoints => "max-points",
            Self::GainBound => "gain-bound",
            Self::CorrectorFailed => "corrector-failed",
            Self::Equilibrium => "equilibrium",
        })
    }
}

/// The serde field adapter of the continuation's records: a [`BranchEnd`] as its bare kebab-case
/// name ([`BranchEnd::kebab_name`]).
pub mod kebab {
    use super::BranchEnd;
    use serde::de::Error as _;
    use serde::ser::Error as _;
    use serde::{Deserialize, Deserializer, Serializer};

    pub(super) const ALL: [BranchEnd; 9] = [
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

    /// Writes the kebab-case name; a [`BranchEnd::Linear`] (which carries a gain) is an error.
    pub fn serialize<S: Serializer>(end: &BranchEnd, s: S) -> Result<S::Ok, S::Error> {
        match end.kebab_name() {
            Some(name) => s.serialize_str(name),
            None => Err(S::Error::custom(
                "a branch end with a gain (linear) has no kebab-case name",
            )),
        }
    }

    /// Reads a kebab-case name back.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<BranchEnd, D::Error> {
        let name = String::deserialize(d)?;
        ALL.into_iter()
            .find(|e| e.kebab_name() == Some(name.as_str()))
            .ok_or_else(|| {
                D::Error::custom(format!(
                    "unknown branch end '{name}': expected one of search-box, closed, \
                     branch-lost, jump, stalled, max-points, gain-bound, corrector-failed, \
                     equilibrium"
                ))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Continued {
        #[serde(with = "kebab")]
        end: BranchEnd,
    }

    /// The two wire forms are those the balance and continuation records wrote before the two
    /// enums became one (issue 21): the digest of the report's JSON must not move.
    #[test]
    fn both_wire_forms_are_unchanged_and_read_back() {
        let tagged = serde_json::to_string(&BranchEnd::Linear { a1: 2.5 }).unwrap();
        assert_eq!(tagged, r#"{"kind":"linear","a1":2.5}"#);
        assert_eq!(
            serde_json::to_string(&BranchEnd::SearchBox).unwrap(),
            r#"{"kind":"search_box"}"#
        );
        for e in kebab::ALL {
            let json = serde_json::to_string(&Continued { end: e }).unwrap();
            let back: Continued = serde_json::from_str(&json).unwrap();
            assert_eq!(back.end, e, "{json}");
            let tagged: BranchEnd =
                serde_json::from_str(&serde_json::to_string(&e).unwrap()).unwrap();
            assert_eq!(tagged, e);
        }
        assert_eq!(
            serde_json::to_string(&Continued {
                end: BranchEnd::GainBound
            })
            .unwrap(),
            r#"{"end":"gain-bound"}"#
        );
        assert_eq!(
            serde_json::to_string(&Continued {
                end: BranchEnd::CorrectorFailed
            })
            .unwrap(),
            r#"{"end":"corrector-failed"}"#
        );
        assert!(serde_json::to_string(&Continued {
            end: BranchEnd::Linear { a1: 1.0 }
        })
        .is_err());
        assert!(serde_json::from_str::<Continued>(r#"{"end":"gain_bound"}"#).is_err());
    }
}
