//! A ring of blocks (issue 24 item 2): linear and nonlinear blocks in any order, closed with
//! negative feedback. The data type only; the analyses are in [`crate::ring`].
//!
//! ```text
//!   e0 --> [block 0] --> [block 1] --> ... --> [block n-1] --(-k)--> e0
//! ```
//!
//! # Rotation: one path
//!
//! The ring is read from its first nonlinear block (its input is `e0`, the loop's `e`). Nonlinear
//! blocks with no linear block between them sit at one place (a chain of their stages); the
//! linear blocks between two places multiply into one link. So the ring is `m` places
//! `P_0, ..., P_{m-1}` and links `G_0, ..., G_{m-1}`, `G_i` from `P_i` to `P_{i+1}` and
//! `G_{m-1}` (the linear blocks after the last place and before the first, wrapping round)
//! closing the ring into `e0`; the loop gain `k` multiplies that closing link.
//!
//! The loop is then the ordinary [`crate::feedback::Loop`] with the linear part `L = k G_{m-1}`
//! and the nonlinearity the chain `P_0 > G_0 > P_1 > ... > P_{m-1}` ([`Ring::parts`]): a ring
//! with one place IS the ordinary loop (`L` the product of every linear block), and a longer
//! ring is a loop whose chain remembers that it came from a ring ([`Chain::is_ring`]), so that
//! an analysis that takes one element refuses it naming `block`.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::limits::MAX_LOOP_ORDER;
use crate::nonlinearity::chain::{check_linear, LinearBlock, Stage, MAX_STAGES};
use crate::nonlinearity::Chain;
use crate::poly::Poly;
use crate::tf::Tf;

/// Largest number of blocks of a ring.
pub const MAX_BLOCKS: usize = 16;

/// One block of a ring.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Block {
    /// A proper linear block `num/den` (ascending coefficients).
    Linear(Tf),
    /// A nonlinear block: an element or a chain of elements at one place.
    Nonlinear(Chain),
}

/// A ring of blocks, checked ([`Ring::new`]): at least one nonlinear block, at most
/// [`MAX_BLOCKS`] blocks, every linear block proper.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ring {
    blocks: Vec<Block>,
}

/// The ring read from its first place (module docs): places and links.
#[derive(Debug, Clone, PartialEq)]
pub struct Places {
    /// The places `P_0, ..., P_{m-1}`, each a chain at one place.
    pub places: Vec<Chain>,
    /// The links `G_0, ..., G_{m-1}`: `links[i]` from place `i` to place `i + 1`, the last one
    /// closing the ring into `P_0`'s input (without the loop gain).
    pub links: Vec<Tf>,
    /// For each place, the index of its first block in the ring as given.
    pub block_index: Vec<usize>,
}

impl Ring {
    /// A ring of `blocks` in signal order, checked.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `block` (no nonlinear block, too many blocks) or
    /// `block[i].name` (0-based): a linear block that is improper, has a zero denominator or
    /// non-finite coefficients, an element's own bad parameter.
    pub fn new(blocks: Vec<Block>) -> Result<Self> {
        let r = Ring { blocks };
        r.validate()?;
        Ok(r)
    }

    /// The blocks as given.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// Checks the ring (see [`Ring::new`]).
    pub fn validate(&self) -> Result<()> {
        if self.blocks.len() > MAX_BLOCKS {
            return Err(Error::invalid(
                "block",
                self.blocks.len() as f64,
                format!("a ring has at most {MAX_BLOCKS} blocks"),
            ));
        }
        if !self.blocks.iter().any(|b| matches!(b, Block::Nonlinear(_))) {
            return Err(Error::invalid(
                "block",
                self.blocks.len() as f64,
                "a ring needs at least one nonlinear block (only linear blocks given)",
            ));
        }
        for (i, b) in self.blocks.iter().enumerate() {
            check_block(b).map_err(|e| at_block(i, e))?;
        }
        let order: usize = self
            .blocks
            .iter()
            .filter_map(|b| match b {
                Block::Linear(tf) => tf.den.degree(),
                Block::Nonlinear(_) => None,
            })
            .sum();
        if order > MAX_LOOP_ORDER {
            return Err(Error::invalid(
                "block",
                order as f64,
                format!("the linear blocks' orders add up to more than {MAX_LOOP_ORDER}"),
            ));
        }
        Ok(())
    }

    /// The number of places (runs of nonlinear blocks without a linear block between them).
    pub fn n_places(&self) -> usize {
        let mut n = 0;
        let len = self.blocks.len();
        for i in 0..len {
            let here = matches!(self.blocks[i], Block::Nonlinear(_));
            let before = matches!(self.blocks[(i + len - 1) % len], Block::Nonlinear(_));
            if here && !before {
                n += 1;
            }
        }
        n.max(1)
    }

    /// The ring read from its first nonlinear block (module docs).
    ///
    /// # Errors
    ///
    /// A place of more than [`MAX_STAGES`] stages.
    pub fn places(&self) -> Result<Places> {
        let n = self.blocks.len();
        let start = self
            .blocks
            .iter()
            .position(|b| matches!(b, Block::Nonlinear(_)))
            .unwrap_or(0);
        let mut places: Vec<Chain> = Vec::new();
        let mut links: Vec<Tf> = Vec::new();
        let mut block_index = Vec::new();
        let mut stages: Vec<Stage> = Vec::new();
        let mut link: Option<Tf> = None;
        for j in 0..n {
            let i = (start + j) % n;
            match &self.blocks[i] {
                Block::Nonlinear(c) => {
                    if let Some(l) = link.take() {
                        places.push(chain_of(std::mem::take(&mut stages))?);
                        links.push(l);
                    }
                    if stages.is_empty() {
                        block_index.push(i);
                    }
                    stages.extend(c.stages().iter().cloned());
                }
                Block::Linear(tf) => {
                    link = Some(match link {
                        Some(l) => l.mul(tf),
                        None => tf.clone(),
                    });
                }
            }
        }
        places.push(chain_of(stages)?);
        links.push(link.unwrap_or_else(unit));
        Ok(Places {
            places,
            links,
            block_index,
        })
    }

    /// The loop's parts: the closing link `G_{m-1}` (the linear part without its gain) and the
    /// chain `P_0 > G_0 > ... > P_{m-1}` (module docs); the chain of a ring of several places is
    /// marked as a ring's ([`Chain::is_ring`]).
    ///
    /// # Errors
    ///
    /// A chain of more than [`MAX_STAGES`] stages, or an inner link of order above
    /// [`crate::nonlinearity::chain::MAX_BLOCK_ORDER`], named `block`.
    pub fn parts(&self) -> Result<(Tf, Chain)> {
        let p = self.places()?;
        let m = p.places.len();
        let closing = p.links[m - 1].clone();
        if m == 1 {
            return Ok((closing, p.places[0].clone()));
        }
        let mut stages = Vec::new();
        for i in 0..m {
            stages.extend(p.places[i].stages().iter().cloned());
            if i + 1 < m {
                let tf = &p.links[i];
                let b = LinearBlock::new(tf.num.clone(), tf.den.clone())
                    .map_err(|e| at_block(p.block_index[i + 1], e))?;
                stages.push(Stage::Linear(b));
            }
        }
        if stages.len() > MAX_STAGES {
            return Err(Error::invalid(
                "block",
                stages.len() as f64,
                format!("a ring of several places has at most {MAX_STAGES} stages between its first place's input and its last place's output"),
            ));
        }
        Ok((closing, Chain::new(stages)?.into_ring()))
    }
}

impl Ring {
    /// The block each stage of the ring's chain ([`Ring::parts`]) comes from, as errors name it:
    /// `block[i]` for an element's block, `block[i].stage[j]` for stage `j` of a chain block of
    /// several stages, and for a link (the linear blocks between two places multiplied into one
    /// stage) its first block. Empty for a ring of one place (its chain is not a ring's).
    ///
    /// # Errors
    ///
    /// Those of [`Ring::places`].
    pub fn stage_names(&self) -> Result<Vec<String>> {
        let p = self.places()?;
        let m = p.places.len();
        if m == 1 {
            return Ok(Vec::new());
        }
        let n = self.blocks.len();
        let mut names = Vec::new();
        for (k, &first) in p.block_index.iter().enumerate() {
            // The place's nonlinear blocks, in order from its first, until a linear one.
            let mut i = first;
            while let Block::Nonlinear(c) = &self.blocks[i] {
                if c.len() == 1 {
                    names.push(format!("block[{i}]"));
                } else {
                    names.extend((0..c.len()).map(|j| format!("block[{i}].stage[{j}]")));
                }
                i = (i + 1) % n;
                if i == p.block_index[0] {
                    // Read round to the first place: the ring's reading ends here.
                    break;
                }
            }
            if k + 1 < m {
                // The link to the next place starts at the linear block where the place ends.
                names.push(format!("block[{i}]"));
            }
        }
        Ok(names)
    }

    /// `err` from an analysis of the ring's chain ([`Ring::parts`]), with a stage's name
    /// (`nonlinearity[i]...`, as [`crate::nonlinearity::chain::at_stage`] and the time domain's
    /// checks name a stage of a chain) turned into its block's ([`Ring::stage_names`]) and
    /// `nonlinearity` itself into `block`: every error from a ring's block names the block.
    pub fn name_error(&self, err: Error) -> Error {
        let Error::InvalidParameter {
            name,
            value,
            allowed,
        } = err
        else {
            return err;
        };
        let renamed = match name.strip_prefix("nonlinearity") {
            Some("") => "block".to_string(),
            Some(rest) => match rest
                .strip_prefix('[')
                .and_then(|r| r.split_once(']'))
                .and_then(|(i, tail)| Some((i.parse::<usize>().ok()?, tail)))
            {
                Some((i, tail)) => match self.stage_names().ok().and_then(|v| v.get(i).cloned()) {
                    Some(block) => format!("{block}{tail}"),
                    None => name,
                },
                None => name,
            },
            None => name,
        };
        Error::InvalidParameter {
            name: renamed,
            value,
            allowed,
        }
    }
}

fn unit() -> Tf {
    Tf {
        num: Poly::constant(1.0),
        den: Poly::constant(1.0),
    }
}

fn chain_of(stages: Vec<Stage>) -> Result<Chain> {
    Chain::new(stages).map_err(|e| match e {
        Error::InvalidParameter { value, allowed, .. } => Error::invalid("block", value, allowed),
        other => other,
    })
}

/// One block's checks: a linear block's ([`check_linear`], without the chain's order bound:
/// the closing link may be of any order up to the loop's) or the chain's own
/// ([`Chain::validate`]); the error names the parameter, [`at_block`] puts it under its
/// block.
pub fn check_block(b: &Block) -> Result<()> {
    match b {
        Block::Linear(tf) => check_linear(tf, None),
        Block::Nonlinear(c) => c.validate(),
    }
}

/// A block's error under its place in the ring: `block[i].name`.
pub fn at_block(i: usize, err: Error) -> Error {
    match err {
        Error::InvalidParameter {
            name,
            value,
            allowed,
        } => Error::InvalidParameter {
            name: format!("block[{i}].{name}"),
            value,
            allowed,
        },
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nonlinearity::Element;
    use crate::statics::StaticNonlinearity;

    fn sat(d: f64) -> Block {
        Block::Nonlinear(Chain::from(Element::Static {
            element: StaticNonlinearity::Saturation {
                slope: 1.0,
                breakpoint: d,
            },
        }))
    }
    fn lin(num: &[f64], den: &[f64]) -> Block {
        Block::Linear(Tf {
            num: Poly::new(num.to_vec()),
            den: Poly::new(den.to_vec()),
        })
    }

    #[test]
    fn a_ring_is_read_from_its_first_nonlinear_block() {
        // G_a, N1, G_b, G_c, N2: places N1, N2; links G_b G_c, then G_a (wrapping round).
        let r = Ring::new(vec![
            lin(&[2.0], &[1.0, 1.0]),
            sat(1.0),
            lin(&[1.0], &[0.0, 1.0]),
            lin(&[3.0], &[1.0]),
            sat(2.0),
        ])
        .unwrap();
        let p = r.places().unwrap();
        assert_eq!(p.places.len(), 2);
        assert_eq!(p.block_index, vec![1, 4]);
        assert_eq!(p.links[0].num, Poly::new(vec![3.0]));
        assert_eq!(p.links[0].den, Poly::new(vec![0.0, 1.0]));
        assert_eq!(p.links[1].num, Poly::new(vec![2.0]));
        let (closing, chain) = r.parts().unwrap();
        assert_eq!(closing.den, Poly::new(vec![1.0, 1.0]));
        assert!(chain.is_ring());
        assert_eq!(chain.kind_name(), "saturation > linear > saturation");
        // One place: the ordinary loop, the product of every linear block.
        let one = Ring::new(vec![
            sat(1.0),
            lin(&[1.0], &[0.0, 1.0]),
            lin(&[2.0], &[1.0, 1.0]),
        ])
        .unwrap();
        let (tf, c) = one.parts().unwrap();
        assert!(!c.is_ring());
        assert_eq!(tf.num, Poly::new(vec![2.0]));
        assert_eq!(tf.den, Poly::new(vec![0.0, 1.0, 1.0]));
    }

    #[test]
    fn bad_rings_are_refused_naming_the_block() {
        let msg = |r: Result<Ring>| r.unwrap_err().to_string();
        let m = msg(Ring::new(vec![lin(&[1.0], &[1.0, 1.0])]));
        assert!(m.contains("block") && m.contains("nonlinear block"), "{m}");
        let m = msg(Ring::new(vec![
            sat(1.0),
            lin(&[0.0, 0.0, 1.0], &[1.0, 1.0]),
        ]));
        assert!(m.contains("block[1].num") && m.contains("proper"), "{m}");
        let m = msg(Ring::new(vec![sat(-1.0), lin(&[1.0], &[1.0, 1.0])]));
        assert!(m.contains("block[0].breakpoint"), "{m}");
        let m = msg(Ring::new(vec![sat(1.0), lin(&[1.0], &[0.0])]));
        assert!(m.contains("block[1].den"), "{m}");
    }
}
