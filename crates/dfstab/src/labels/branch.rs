//! The branch label: which of several coexisting steady states (or describing-function branches)
//! a value belongs to, its printed form and its parser (see [the module tour](super)).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::{Attraction, StaticKind, Stop};
use crate::error::{Error, Result};

/// What kind of steady state (or which nonlinearity's single branch) a [`BranchLabel`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BranchKind {
    /// The engine never reaches a stop (eq. (A9)); also a saturated engine below its limit.
    Linear,
    /// Symmetric, one touch per stop per period (the paper's cusp).
    Touch,
    /// Symmetric, with a rest on each stop.
    Dwell,
    /// Symmetric, `contacts` touches per period and no rest.
    MultiImpact {
        /// Contacts per period.
        contacts: usize,
    },
    /// Reaches one stop only ([`BranchLabel::side`] says which).
    OneSided,
    /// Reaches both stops, not half-wave antisymmetric, `contacts` contacts per period
    /// ([`BranchLabel::mirror`] tells the two mirror images apart).
    Asymmetric {
        /// Contacts per period.
        contacts: usize,
    },
    /// The saturated engine of [`crate::balance::SaturatedEngine`] above its limit.
    Saturated,
    /// The single branch of a static nonlinearity (named after its kind; the test relay of
    /// [`crate::balance::Relay`] is [`StaticKind::Relay`]).
    Static(StaticKind),
    /// The single branch of the rate limiter.
    RateLimit,
    /// A describing function supplied from Python (the `dfstab` Python package).
    Python,
    /// The periodic steady state of a chain of several stages reached from rest
    /// ([`crate::time::chain::balance`]).
    Chain,
}

/// A branch label (see the module docs for its printed form). Not to be confused with
/// [`crate::balance::Branch`], a continued curve of the stability boundary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BranchLabel {
    /// The kind of steady state.
    pub kind: BranchKind,
    /// The stop a one-sided orbit reaches (`None` for every other kind).
    pub side: Option<Stop>,
    /// The mirror image of an asymmetric two-sided orbit.
    pub mirror: bool,
    /// Whether the steady state attracts.
    pub attraction: Attraction,
    /// 1 for the first branch with these fields, 2, 3, ... for further ones (distinct orbits of the
    /// same kind and stability at one point).
    pub index: usize,
}

impl BranchLabel {
    /// The first attracting branch of `kind` (no side, not a mirror image).
    pub const fn of(kind: BranchKind) -> Self {
        BranchLabel {
            kind,
            side: None,
            mirror: false,
            attraction: Attraction::Attracting,
            index: 1,
        }
    }

    /// Whether the steady state attracts.
    pub fn attracting(&self) -> bool {
        self.attraction == Attraction::Attracting
    }
}

impl fmt::Display for BranchKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BranchKind::Linear => f.write_str("linear"),
            BranchKind::Touch => f.write_str("touch"),
            BranchKind::Dwell => f.write_str("dwell"),
            BranchKind::MultiImpact { contacts } => write!(f, "multi-impact-{contacts}"),
            BranchKind::OneSided => f.write_str("one-sided"),
            BranchKind::Asymmetric { contacts } => write!(f, "asymmetric-{contacts}"),
            BranchKind::Saturated => f.write_str("saturated"),
            BranchKind::Static(k) => f.write_str(k.name()),
            BranchKind::RateLimit => f.write_str("rate-limit"),
            BranchKind::Python => f.write_str("python"),
            BranchKind::Chain => f.write_str("chain"),
        }
    }
}

impl fmt::Display for BranchLabel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.kind)?;
        match self.side {
            Some(Stop::Upper) => f.write_str("-upper")?,
            Some(Stop::Lower) => f.write_str("-lower")?,
            None => {}
        }
        if self.mirror {
            f.write_str("-mirror")?;
        }
        match self.attraction {
            Attraction::Attracting => {}
            Attraction::Marginal => f.write_str("-marginal")?,
            Attraction::Unstable => f.write_str("-unstable")?,
        }
        if self.index > 1 {
            write!(f, "-{}", self.index)?;
        }
        Ok(())
    }
}

/// Splits a leading `-N` (N a decimal integer) off `s`.
fn leading_number(s: &str) -> Option<(usize, &str)> {
    let rest = s.strip_prefix('-')?;
    let end = rest
        .find(|c: char| !c.is_ascii_digit())
        .unwrap_or(rest.len());
    let n = rest[..end].parse().ok()?;
    Some((n, &rest[end..]))
}

impl FromStr for BranchLabel {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        let bad = || Error::InvalidLabel {
            name: "branch",
            label: s.to_string(),
            allowed: "a branch label is a kind (e.g. `touch`, `dwell`, `one-sided-upper`, \
                      `asymmetric-4`), then optionally `-mirror`, `-marginal` or `-unstable`, and \
                      an index `-2`, `-3`, ..."
                .to_string(),
        };
        let mut b = BranchLabel::of(BranchKind::Linear);
        // Longest names first, so that `relay-hysteresis` is not read as `relay` + rest.
        let mut fixed: Vec<(String, BranchKind, Option<Stop>)> = vec![
            ("linear".into(), BranchKind::Linear, None),
            ("touch".into(), BranchKind::Touch, None),
            ("dwell".into(), BranchKind::Dwell, None),
            (
                "one-sided-upper".into(),
                BranchKind::OneSided,
                Some(Stop::Upper),
            ),
            (
                "one-sided-lower".into(),
                BranchKind::OneSided,
                Some(Stop::Lower),
            ),
            ("saturated".into(), BranchKind::Saturated, None),
            ("rate-limit".into(), BranchKind::RateLimit, None),
            ("python".into(), BranchKind::Python, None),
            ("chain".into(), BranchKind::Chain, None),
        ];
        fixed.extend(
            StaticKind::ALL
                .iter()
                .map(|k| (k.name().to_string(), BranchKind::Static(*k), None)),
        );
        fixed.sort_by_key(|f| std::cmp::Reverse(f.0.len()));
        let mut rest = if let Some(r) = s.strip_prefix("multi-impact") {
            let (n, r) = leading_number(r).ok_or_else(bad)?;
            b.kind = BranchKind::MultiImpact { contacts: n };
            r
        } else if let Some(r) = s.strip_prefix("asymmetric") {
            let (n, r) = leading_number(r).ok_or_else(bad)?;
            b.kind = BranchKind::Asymmetric { contacts: n };
            r
        } else {
            let (name, kind, side) = fixed
                .iter()
                .find(|f| {
                    s.strip_prefix(f.0.as_str())
                        .is_some_and(|r| r.is_empty() || r.starts_with('-'))
                })
                .ok_or_else(bad)?;
            b.kind = *kind;
            b.side = *side;
            &s[name.len()..]
        };
        if let Some(r) = rest.strip_prefix("-mirror") {
            b.mirror = true;
            rest = r;
        }
        if let Some(r) = rest.strip_prefix("-marginal") {
            b.attraction = Attraction::Marginal;
            rest = r;
        } else if let Some(r) = rest.strip_prefix("-unstable") {
            b.attraction = Attraction::Unstable;
            rest = r;
        }
        if !rest.is_empty() {
            let (k, r) = leading_number(rest).ok_or_else(bad)?;
            if k < 2 || !r.is_empty() {
                return Err(bad());
            }
            b.index = k;
        }
        Ok(b)
    }
}

impl Serialize for BranchLabel {
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for BranchLabel {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        let s = String::deserialize(deserializer)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// Serializes an optional label as the label, or as the empty string when there is none (for
/// rows whose `df_branch` column has always been empty for a prediction given by hand).
pub(crate) fn serialize_or_empty<S: Serializer>(
    b: &Option<BranchLabel>,
    serializer: S,
) -> std::result::Result<S::Ok, S::Error> {
    match b {
        Some(b) => serializer.collect_str(b),
        None => serializer.serialize_str(""),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every label form prints as the strings dfstab has always printed and reads back.
    #[test]
    fn labels_print_and_parse_back() {
        let cases = [
            (BranchLabel::of(BranchKind::Linear), "linear"),
            (BranchLabel::of(BranchKind::Touch), "touch"),
            (BranchLabel::of(BranchKind::Dwell), "dwell"),
            (
                BranchLabel::of(BranchKind::MultiImpact { contacts: 6 }),
                "multi-impact-6",
            ),
            (
                BranchLabel {
                    side: Some(Stop::Upper),
                    ..BranchLabel::of(BranchKind::OneSided)
                },
                "one-sided-upper",
            ),
            (
                BranchLabel {
                    side: Some(Stop::Lower),
                    attraction: Attraction::Unstable,
                    index: 3,
                    ..BranchLabel::of(BranchKind::OneSided)
                },
                "one-sided-lower-unstable-3",
            ),
            (
                BranchLabel {
                    mirror: true,
                    attraction: Attraction::Marginal,
                    ..BranchLabel::of(BranchKind::Asymmetric { contacts: 4 })
                },
                "asymmetric-4-mirror-marginal",
            ),
            (
                BranchLabel {
                    attraction: Attraction::Unstable,
                    index: 2,
                    ..BranchLabel::of(BranchKind::Touch)
                },
                "touch-unstable-2",
            ),
            (
                BranchLabel {
                    index: 12,
                    ..BranchLabel::of(BranchKind::MultiImpact { contacts: 2 })
                },
                "multi-impact-2-12",
            ),
            (BranchLabel::of(BranchKind::Saturated), "saturated"),
            (
                BranchLabel::of(BranchKind::Static(StaticKind::RelayHysteresis)),
                "relay-hysteresis",
            ),
            (
                BranchLabel::of(BranchKind::Static(StaticKind::Relay)),
                "relay",
            ),
            (
                BranchLabel::of(BranchKind::Static(StaticKind::DeadZone)),
                "dead-zone",
            ),
            (BranchLabel::of(BranchKind::RateLimit), "rate-limit"),
            (BranchLabel::of(BranchKind::Python), "python"),
            (BranchLabel::of(BranchKind::Chain), "chain"),
        ];
        for (b, s) in cases {
            assert_eq!(b.to_string(), s);
            assert_eq!(s.parse::<BranchLabel>().unwrap(), b, "{s}");
            let json = serde_json::to_string(&b).unwrap();
            assert_eq!(json, format!("\"{s}\""));
            assert_eq!(serde_json::from_str::<BranchLabel>(&json).unwrap(), b);
        }
        for bad in [
            "",
            "touchy",
            "touch-",
            "touch-1",
            "touch-2-unstable",
            "multi-impact",
            "asymmetric-x",
            "relay-",
            "one-sided",
            "dwell-mirror-3x",
        ] {
            assert!(bad.parse::<BranchLabel>().is_err(), "{bad:?}");
        }
    }
}
