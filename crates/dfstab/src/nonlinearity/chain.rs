//! A chain of elements at one place of the loop (issue 24 item 1): stages in series, each an
//! [`Element`] or a proper linear block `num/den`, the output of each the input of the next.
//!
//! ```text
//!   e --> [stage 0] --> [stage 1] --> ... --> [stage n-1] --> u
//! ```
//!
//! A loop's nonlinearity is always a [`Chain`]; a single element is a chain of one, and every
//! analysis of a chain of one runs that element's own code (its closed forms, its time model),
//! so that its results are bit-identical to the element's ([`Chain::single`]). The analyses
//! that do not take a longer chain yet refuse it by name ([`Chain::element`]).
//!
//! # Serialisation
//!
//! A chain of one serialises as its element (the JSON of single-element loops is unchanged); a
//! longer chain as an array of stages, each an element's object or
//! `{"kind": "linear", "num": [...], "den": [...]}` (ascending coefficients, as [`Poly`]).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::nonlinearity::Element;
use crate::poly::Poly;
use crate::tf::Tf;

/// Largest number of stages of a chain.
pub const MAX_STAGES: usize = 16;

/// Largest denominator degree of a chain's linear block.
pub const MAX_BLOCK_ORDER: usize = 8;

/// A proper linear block `num(s)/den(s)` between two elements of a chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearBlock {
    /// Its transfer function (proper, finite coefficients, denominator of degree at most
    /// [`MAX_BLOCK_ORDER`] with a nonzero leading coefficient).
    pub tf: Tf,
}

impl LinearBlock {
    /// The block `num/den` (ascending coefficients), checked.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `num` or `den`: non-finite coefficients, a zero
    /// denominator, a denominator above [`MAX_BLOCK_ORDER`], or an improper block.
    pub fn new(num: Poly, den: Poly) -> Result<Self> {
        let b = LinearBlock {
            tf: Tf { num, den },
        };
        b.validate()?;
        Ok(b)
    }

    /// Checks the block (see [`LinearBlock::new`]).
    pub fn validate(&self) -> Result<()> {
        check_linear(&self.tf, Some(MAX_BLOCK_ORDER))
    }
}

/// A linear block's checks, for a chain's and a ring's alike: finite coefficients, a nonzero
/// denominator, a denominator degree of at most `max_order` (when given), proper.
///
/// # Errors
///
/// [`Error::InvalidParameter`] naming `num` or `den`.
pub fn check_linear(tf: &Tf, max_order: Option<usize>) -> Result<()> {
    for (name, p) in [("num", &tf.num), ("den", &tf.den)] {
        if let Some(c) = p.coeffs().iter().find(|c| !c.is_finite()) {
            return Err(Error::invalid(
                name,
                *c,
                "the coefficients of a linear block must be finite",
            ));
        }
    }
    let Some(dd) = tf.den.degree().filter(|_| !tf.den.is_zero()) else {
        return Err(Error::invalid(
            "den",
            0.0,
            "a linear block's denominator must not be the zero polynomial",
        ));
    };
    if let Some(max) = max_order.filter(|&m| dd > m) {
        return Err(Error::invalid(
            "den",
            dd as f64,
            format!("a linear block's denominator degree must be at most {max}"),
        ));
    }
    if let Some(dn) = tf.num.degree().filter(|_| !tf.num.is_zero()) {
        if dn > dd {
            return Err(Error::invalid(
                "num",
                dn as f64,
                format!(
                    "a linear block must be proper: numerator degree at most the denominator degree {dd}"
                ),
            ));
        }
    }
    Ok(())
}

/// One stage of a chain. The element variant is the large one (an [`Element`] holds a table
/// inline, to stay `Copy`); chains are short, so stages are kept unboxed.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Stage {
    /// A nonlinear element.
    Element(Element),
    /// A linear block.
    Linear(LinearBlock),
}

impl Stage {
    /// The stage's kind name: the element's (`saturation`, ..., `engine`) or `linear`.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Stage::Element(e) => e.kind().name(),
            Stage::Linear(_) => "linear",
        }
    }

    /// The stage's small-signal transfer function: the element's
    /// ([`Element::linearisation`]) or the block's own.
    pub fn linearisation(&self) -> Result<Tf> {
        match self {
            Stage::Element(e) => e.linearisation(),
            Stage::Linear(b) => Ok(b.tf.clone()),
        }
    }
}

/// The serialised form of a stage (see the module docs).
#[allow(clippy::large_enum_variant)]
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum StageRepr {
    Linear {
        kind: LinearTag,
        num: Poly,
        den: Poly,
    },
    Element(Element),
}

#[derive(Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum LinearTag {
    Linear,
}

impl Serialize for Stage {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            Stage::Element(e) => e.serialize(s),
            Stage::Linear(b) => StageRepr::Linear {
                kind: LinearTag::Linear,
                num: b.tf.num.clone(),
                den: b.tf.den.clone(),
            }
            .serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Stage {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        Ok(match StageRepr::deserialize(d)? {
            StageRepr::Linear { num, den, .. } => Stage::Linear(LinearBlock {
                tf: Tf { num, den },
            }),
            StageRepr::Element(e) => Stage::Element(e),
        })
    }
}

/// The nonlinearity of a loop: stages in series from `e` to `u` (see the module docs). Never
/// empty, at most [`MAX_STAGES`] stages, with at least one element.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    stages: Vec<Stage>,
    /// Whether the chain is a ring's, read from its first place ([`crate::nonlinearity::ring`]).
    ring: bool,
}

impl From<Element> for Chain {
    fn from(e: Element) -> Self {
        Chain {
            stages: vec![Stage::Element(e)],
            ring: false,
        }
    }
}

impl Chain {
    /// A chain of the given stages, checked ([`Chain::validate`]).
    pub fn new(stages: Vec<Stage>) -> Result<Self> {
        let c = Chain {
            stages,
            ring: false,
        };
        c.validate()?;
        Ok(c)
    }

    /// The chain marked as a ring's (its refusals name `block`).
    pub fn into_ring(self) -> Self {
        Chain { ring: true, ..self }
    }

    /// Whether the chain is a ring's of several places ([`crate::nonlinearity::ring`]).
    pub fn is_ring(&self) -> bool {
        self.ring
    }

    /// The stages, from the loop's `e` to its `u`.
    pub fn stages(&self) -> &[Stage] {
        &self.stages
    }

    /// The number of stages.
    pub fn len(&self) -> usize {
        self.stages.len()
    }

    /// Whether the chain has no stage (never true of a checked chain).
    pub fn is_empty(&self) -> bool {
        self.stages.is_empty()
    }

    /// The element when the chain is a single element (every analysis then runs that element's
    /// own code), `None` for a longer chain.
    pub fn single(&self) -> Option<Element> {
        match self.stages.as_slice() {
            [Stage::Element(e)] => Some(*e),
            _ => None,
        }
    }

    /// The element of a chain of one, for `what` (an analysis that takes one element so far).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `nonlinearity` for a longer chain.
    pub fn element(&self, what: &str) -> Result<Element> {
        if self.ring {
            return Err(Error::invalid(
                "block",
                self.stages.len() as f64,
                format!(
                    "a ring of several nonlinear blocks ({}): {what} takes a loop with one nonlinear block so far (rings: limit-cycles, boundaries, simulate, orbit, verify, attractor and the linear analyses)",
                    self.kind_name()
                ),
            ));
        }
        self.single().ok_or_else(|| {
            Error::invalid(
                "nonlinearity",
                self.stages.len() as f64,
                format!(
                    "a chain of {} stages ({}): {what} takes a single element so far (a chain runs in simulate, limit-cycles, boundaries, orbit, verify, attractor and the linear analyses)",
                    self.stages.len(),
                    self.kind_name()
                ),
            )
        })
    }

    /// The engine of the chain when it has one (its last engine): vehicle loops' chains end in
    /// the engine.
    pub fn engine(&self) -> Option<Element> {
        self.stages.iter().rev().find_map(|s| match s {
            Stage::Element(e @ Element::Engine { .. }) => Some(*e),
            _ => None,
        })
    }

    /// Whether the chain is a single engine (the paper's element).
    pub fn is_engine(&self) -> bool {
        matches!(self.single(), Some(Element::Engine { .. }))
    }

    /// The stages' kind names joined by ` > ` (`rate-limit > saturation`); the element's name for
    /// a chain of one.
    pub fn kind_name(&self) -> String {
        self.stages
            .iter()
            .map(Stage::kind_name)
            .collect::<Vec<_>>()
            .join(" > ")
    }

    /// Checks the chain: not empty, at most [`MAX_STAGES`] stages, at least one element, every
    /// stage valid. The error of a chain of one is its element's own; in a longer chain it names
    /// the stage, `nonlinearity[i].name` (0-based).
    pub fn validate(&self) -> Result<()> {
        if self.stages.is_empty() {
            return Err(Error::invalid(
                "nonlinearity",
                0.0,
                "a chain must have at least one stage",
            ));
        }
        if self.stages.len() > MAX_STAGES {
            return Err(Error::invalid(
                "nonlinearity",
                self.stages.len() as f64,
                format!("a chain has at most {MAX_STAGES} stages"),
            ));
        }
        if !self.stages.iter().any(|s| matches!(s, Stage::Element(_))) {
            return Err(Error::invalid(
                "nonlinearity",
                self.stages.len() as f64,
                "a chain needs at least one nonlinear element (only linear blocks given)",
            ));
        }
        if let Some(e) = self.single() {
            return e.validate();
        }
        for (i, s) in self.stages.iter().enumerate() {
            let r = match s {
                Stage::Element(e) => e.validate(),
                Stage::Linear(b) => b.validate(),
            };
            r.map_err(|err| at_stage(i, err))?;
        }
        Ok(())
    }

    /// The chain's small-signal transfer function, the product of its stages'
    /// ([`Stage::linearisation`]); a chain of one gives its element's exactly.
    ///
    /// # Errors
    ///
    /// A stage without a small-signal gain (a relay), named by its index in a longer chain.
    pub fn linearisation(&self) -> Result<Tf> {
        let mut it = self.stages.iter().enumerate();
        let Some((_, first)) = it.next() else {
            return Err(Error::invalid(
                "nonlinearity",
                0.0,
                "a chain must have at least one stage",
            ));
        };
        let single = self.stages.len() == 1;
        let wrap = |i: usize, e: Error| if single { e } else { at_stage(i, e) };
        let mut tf = first.linearisation().map_err(|e| wrap(0, e))?;
        for (i, s) in it {
            tf = tf.mul(&s.linearisation().map_err(|e| wrap(i, e))?);
        }
        Ok(tf)
    }

    /// Whether small motions leave the loop open: some element of the chain has a dead band
    /// ([`Element::has_dead_band`]).
    pub fn has_dead_band(&self) -> bool {
        self.stages
            .iter()
            .any(|s| matches!(s, Stage::Element(e) if e.has_dead_band()))
    }

    /// The domain edge of a chain of one ([`Element::domain_edge`]); `None` for a longer chain.
    pub fn domain_edge(&self) -> Option<f64> {
        self.single().and_then(|e| e.domain_edge())
    }
}

/// The limits a vehicle loop may put before its engine (loop files: `[autopilot]
/// command_limit_deg`, `[engine] rate_limit_deg_s`), in the order the signal meets them:
///
/// ```text
///   beta_c (autopilot output, rad) --> saturation at +-command_limit --> rate limit
///       --> eqs. (3)-(4): beta'' + 2 xi wn beta' + wn^2 beta = wn^2 beta_c,limited --> stops --> sin
/// ```
///
/// The rate limit acts on the engine's command: the second-order engine of eq. (3) is driven
/// by the rate-limited command (a servo valve's flow saturation), before the stops of eq. (4).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ActuatorLimits {
    /// A saturation of the autopilot's command `beta_c` at `+-command_limit_deg`, degrees (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command_limit_deg: Option<f64>,
    /// A rate limit on the engine's command, degrees per second (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_limit_deg_s: Option<f64>,
}

impl ActuatorLimits {
    /// Whether no limit is set (the loop's nonlinearity is then the engine alone).
    pub fn is_none(&self) -> bool {
        self.command_limit_deg.is_none() && self.rate_limit_deg_s.is_none()
    }

    /// Checks the limits; the error names `command_limit_deg` or `rate_limit_deg_s`.
    pub fn validate(&self) -> Result<()> {
        if let Some(c) = self.command_limit_deg {
            crate::error::require_positive("command_limit_deg", c)?;
        }
        if let Some(r) = self.rate_limit_deg_s {
            crate::error::require_positive("rate_limit_deg_s", r)?;
        }
        Ok(())
    }

    /// The chain from `beta_c` to `u`: the command saturation, the rate limit, then `engine`
    /// (see the type's docs); `engine` alone when no limit is set.
    pub fn chain(&self, engine: Element) -> Result<Chain> {
        self.validate()?;
        let mut stages = Vec::new();
        if let Some(c) = self.command_limit_deg {
            stages.push(Stage::Element(Element::Static {
                element: crate::statics::StaticNonlinearity::Saturation {
                    slope: 1.0,
                    breakpoint: c.to_radians(),
                },
            }));
        }
        if let Some(r) = self.rate_limit_deg_s {
            stages.push(Stage::Element(Element::RateLimit {
                rate: r.to_radians(),
            }));
        }
        stages.push(Stage::Element(engine));
        Chain::new(stages)
    }
}

/// A stage's error under its place in the chain: `nonlinearity[i].name`.
pub fn at_stage(i: usize, err: Error) -> Error {
    match err {
        Error::InvalidParameter {
            name,
            value,
            allowed,
        } => Error::InvalidParameter {
            name: format!("nonlinearity[{i}].{name}"),
            value,
            allowed,
        },
        other => other,
    }
}

impl Serialize for Chain {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self.stages.as_slice() {
            [Stage::Element(e)] => e.serialize(s),
            stages => stages.serialize(s),
        }
    }
}

#[allow(clippy::large_enum_variant)]
#[derive(Deserialize)]
#[serde(untagged)]
enum ChainRepr {
    Many(Vec<Stage>),
    One(Element),
}

impl<'de> Deserialize<'de> for Chain {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let stages = match ChainRepr::deserialize(d)? {
            ChainRepr::Many(v) => v,
            ChainRepr::One(e) => vec![Stage::Element(e)],
        };
        Chain::new(stages).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::statics::StaticNonlinearity;

    fn sat(d: f64) -> Element {
        Element::Static {
            element: StaticNonlinearity::Saturation {
                slope: 1.0,
                breakpoint: d,
            },
        }
    }

    #[test]
    fn a_chain_of_one_serialises_as_its_element() {
        let e = sat(1.0);
        let c = Chain::from(e);
        assert_eq!(
            serde_json::to_string(&c).unwrap(),
            serde_json::to_string(&e).unwrap()
        );
        let back: Chain = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn a_longer_chain_round_trips_as_an_array() {
        let c = Chain::new(vec![
            Stage::Element(Element::RateLimit { rate: 1.0 }),
            Stage::Linear(
                LinearBlock::new(Poly::new(vec![1.0]), Poly::new(vec![1.0, 1.0])).unwrap(),
            ),
            Stage::Element(sat(1.0)),
        ])
        .unwrap();
        let j = serde_json::to_string(&c).unwrap();
        assert!(
            j.starts_with('[') && j.contains("\"kind\":\"linear\""),
            "{j}"
        );
        let back: Chain = serde_json::from_str(&j).unwrap();
        assert_eq!(back, c);
        assert_eq!(c.kind_name(), "rate-limit > linear > saturation");
    }

    #[test]
    fn bad_chains_are_refused_by_name() {
        let msg = |r: Result<Chain>| r.unwrap_err().to_string();
        assert!(msg(Chain::new(vec![])).contains("at least one stage"));
        let m = msg(Chain::new(vec![
            Stage::Element(Element::RateLimit { rate: 1.0 }),
            Stage::Element(sat(-1.0)),
        ]));
        assert!(m.contains("nonlinearity[1].breakpoint"), "{m}");
        let m = LinearBlock::new(Poly::new(vec![0.0, 0.0, 1.0]), Poly::new(vec![1.0, 1.0]))
            .unwrap_err()
            .to_string();
        assert!(m.contains("proper") && m.contains("num"), "{m}");
        let block = LinearBlock {
            tf: Tf {
                num: Poly::new(vec![1.0]),
                den: Poly::new(vec![1.0]),
            },
        };
        assert!(msg(Chain::new(vec![Stage::Linear(block)])).contains("nonlinear element"));
        // A chain of one keeps its element's own error, unprefixed.
        let m = msg(Chain::new(vec![Stage::Element(sat(-1.0))]));
        assert!(
            m.contains("breakpoint") && !m.contains("nonlinearity["),
            "{m}"
        );
    }

    #[test]
    fn the_linearisation_is_the_product_of_the_stages() {
        let c = Chain::new(vec![
            Stage::Element(Element::RateLimit { rate: 1.0 }),
            Stage::Linear(
                LinearBlock::new(Poly::new(vec![2.0]), Poly::new(vec![1.0, 1.0])).unwrap(),
            ),
            Stage::Element(Element::Static {
                element: StaticNonlinearity::Saturation {
                    slope: 3.0,
                    breakpoint: 1.0,
                },
            }),
        ])
        .unwrap();
        let tf = c.linearisation().unwrap();
        // 1 * 2/(1 + s) * 3 at s = j: 6/(1 + j).
        let v = tf.eval_jw(1.0);
        assert!(
            (v.re - 3.0).abs() < 1e-15 && (v.im + 3.0).abs() < 1e-15,
            "{v}"
        );
        let e = Element::RateLimit { rate: 2.0 };
        assert_eq!(
            Chain::from(e).linearisation().unwrap(),
            e.linearisation().unwrap()
        );
    }
}
