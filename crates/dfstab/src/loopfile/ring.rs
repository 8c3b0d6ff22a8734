//! The loop file's rings (issue 24 item 2): `[[block]]` entries in signal order, closed with
//! negative feedback, and an optional `[ring]` table with the loop gain:
//!
//! ```toml
//! [ring]
//! gain = 10.0                  # the loop gain k (default 1), on the link that closes the ring
//! gain_name = "k"              # its name (default k)
//! [[block]]
//! kind = "saturation"          # any element, as in [nonlinearity]
//! limit = 1.0
//! [[block]]
//! kind = "linear"              # num/den, highest power first, or a, b, c, d
//! num = [1.0]
//! den = [1.0, 1.0]
//! [[block]]
//! kind = "chain"               # elements at one place: [[block.stage]] entries, as [[nonlinearity]]
//! [[block.stage]]
//! kind = "rate-limit"
//! rate = 1.0
//! [[block]]
//! kind = "linear"
//! num = [1.0]
//! den = [1.0, 2.0, 0.0]
//! ```
//!
//! The ring is read from its first nonlinear block ([`crate::nonlinearity::ring`]); the gain
//! multiplies the linear blocks that close the ring into that block's input. Every entry is
//! checked once by the library ([`Ring::new`]); an error names the entry, `block[i]` (0-based),
//! and the line where that entry shows the key.

use super::{
    matrix, no_more, nonlinearity_section, number, numbers, parse_err, poly_desc, LoopSpec, Table,
};
use crate::error::{Error, Result};
use crate::nonlinearity::chain::{LinearBlock, MAX_STAGES};
use crate::nonlinearity::ring::{at_block, check_block, MAX_BLOCKS};
use crate::nonlinearity::{Block, Chain, Ring, Stage};
use crate::tf::Tf;

/// A ring file's parts: the ring, the gain's name and the gain.
type RingParts = (Ring, String, f64);

/// The loop of a ring file (`[[block]]` entries, `[ring]`), `None` when the file has no
/// `block`; `others` says whether the file has another loop's tables as well (refused).
pub(super) fn spec(text: &str, top: &mut Table, others: bool) -> Result<Option<LoopSpec>> {
    let Some((r, gain_name, gain)) = take(text, top)? else {
        return Ok(None);
    };
    if others {
        return Err(parse_err(
            text,
            Some("block"),
            "a ring is [[block]] entries (and [ring]) only, without [linear], [nonlinearity], [vehicle], [autopilot] or [engine]",
        ));
    }
    no_more(text, top, "top level", "[ring] and [[block]] entries")?;
    let (tf, element) = r.parts()?;
    let several = element.is_ring();
    let spec = LoopSpec::General {
        tf,
        element,
        gain_name,
        gain,
        delay: 0.0,
        history: Default::default(),
        ring: several.then_some(r),
    };
    spec.build()?;
    Ok(Some(spec))
}

/// The ring of a loop file: its `[[block]]` entries and `[ring]` table; `None` when the file
/// has no `block`.
fn take(text: &str, top: &mut Table) -> Result<Option<RingParts>> {
    let settings = match top.remove("ring") {
        None => None,
        Some(toml::Value::Table(t)) => Some(t),
        Some(_) => {
            return Err(parse_err(
                text,
                Some("ring"),
                "`ring` must be a table ([ring])",
            ))
        }
    };
    let entries = match top.remove("block") {
        None => {
            if settings.is_some() {
                return Err(parse_err(
                    text,
                    Some("ring"),
                    "a [ring] table needs [[block]] entries",
                ));
            }
            return Ok(None);
        }
        Some(toml::Value::Array(a)) => a,
        Some(_) => {
            return Err(parse_err(
                text,
                Some("block"),
                "`block` must be an array of tables ([[block]])",
            ))
        }
    };
    let (gain_name, gain) = match settings {
        None => ("k".to_string(), 1.0),
        Some(mut t) => {
            let gain = number(text, &mut t, "gain")?.unwrap_or(1.0);
            let name = match t.remove("gain_name") {
                None => "k".to_string(),
                Some(toml::Value::String(s)) if !s.is_empty() => s,
                Some(_) => {
                    return Err(parse_err(
                        text,
                        Some("gain_name"),
                        "`gain_name` must be a non-empty string",
                    ))
                }
            };
            no_more(text, &t, "ring", "gain, gain_name")?;
            (name, gain)
        }
    };
    if entries.is_empty() {
        return Err(parse_err(
            text,
            Some("block"),
            "an empty ring: `block` needs at least one nonlinear block",
        ));
    }
    if entries.len() > MAX_BLOCKS {
        return Err(parse_err(
            text,
            Some("block"),
            format!("a ring of {} blocks: at most {MAX_BLOCKS}", entries.len()),
        ));
    }
    let mut blocks = Vec::with_capacity(entries.len());
    for (i, v) in entries.into_iter().enumerate() {
        let masked = from_entry(text, i);
        let toml::Value::Table(mut t) = v else {
            return Err(parse_err(
                text,
                Some("block"),
                format!("block[{i}] must be a table"),
            ));
        };
        let kind = match t.get("kind") {
            Some(toml::Value::String(k)) => Some(k.clone()),
            _ => None,
        };
        let block = match kind.as_deref() {
            Some("linear") => {
                t.remove("kind");
                linear(&masked, t).map(Block::Linear)
            }
            Some("chain") => {
                t.remove("kind");
                chain(&masked, t).map(Block::Nonlinear)
            }
            _ => nonlinearity_section(&masked, t)
                .map(|e| Block::Nonlinear(Chain::from(e)))
                .map_err(|e| match e {
                    Error::LoopFile { line, detail } if detail.contains("unknown nonlinearity kind") => {
                        Error::LoopFile {
                            line,
                            detail: format!("{detail}; in a [[block]] also linear (num and den, or a, b, c and d) and chain ([[block.stage]] entries)"),
                        }
                    }
                    other => other,
                }),
        };
        let block = block.and_then(|b| {
            check_block(&b).map_err(|e| super::located(&masked, "kind", e))?;
            Ok(b)
        });
        blocks.push(block.map_err(|e| in_entry(i, e))?);
    }
    let ring = Ring::new(blocks)?;
    Ok(Some((ring, gain_name, gain)))
}

/// A linear block: `num`/`den` (highest power first) or `a`, `b`, `c` (and `d`).
fn linear(text: &str, mut t: Table) -> Result<Tf> {
    let num = numbers(text, &mut t, "num")?;
    let den = numbers(text, &mut t, "den")?;
    let a = matrix(text, &mut t, "a")?;
    let b = numbers(text, &mut t, "b")?;
    let c = numbers(text, &mut t, "c")?;
    let d = number(text, &mut t, "d")?;
    if let Some(k) = t.keys().next() {
        return Err(parse_err(
            text,
            Some(k),
            format!("unknown key `{k}` in a linear block (allowed: kind, num, den, a, b, c, d)"),
        ));
    }
    match (num, den, a, b, c) {
        (Some(num), Some(den), None, None, None) if d.is_none() => {
            let tf = Tf {
                num: poly_desc(text, "num", &num)?,
                den: poly_desc(text, "den", &den)?,
            };
            Ok(tf)
        }
        (None, None, Some(a), b @ Some(_), c @ Some(_)) => super::state_space_tf(text, a, b, c, d),
        _ => Err(parse_err(
            text,
            Some("kind"),
            "a linear block needs `num` and `den`, or `a`, `b` and `c` (and optionally `d`), not both forms",
        )),
    }
}

/// A chain at one place: `[[block.stage]]` entries, each an element or a linear stage.
fn chain(text: &str, mut t: Table) -> Result<Chain> {
    let stages = match t.remove("stage") {
        Some(toml::Value::Array(a)) if !a.is_empty() => a,
        _ => {
            return Err(parse_err(
                text,
                Some("kind"),
                "a chain block needs [[block.stage]] entries (at least one)",
            ))
        }
    };
    if let Some(k) = t.keys().next() {
        return Err(parse_err(
            text,
            Some(k),
            format!("unknown key `{k}` in a chain block (allowed: kind, stage)"),
        ));
    }
    if stages.len() > MAX_STAGES {
        return Err(parse_err(
            text,
            Some("stage"),
            format!("a chain of {} stages: at most {MAX_STAGES}", stages.len()),
        ));
    }
    let mut out = Vec::with_capacity(stages.len());
    for (j, v) in stages.into_iter().enumerate() {
        let toml::Value::Table(mut s) = v else {
            return Err(parse_err(
                text,
                Some("stage"),
                format!("stage[{j}] must be a table"),
            ));
        };
        let stage = if matches!(s.get("kind"), Some(toml::Value::String(k)) if k == "linear") {
            s.remove("kind");
            linear(text, s).and_then(|tf| LinearBlock::new(tf.num, tf.den).map(Stage::Linear))
        } else {
            nonlinearity_section(text, s).map(Stage::Element)
        };
        out.push(stage.map_err(|e| match e {
            Error::LoopFile { line, detail } => Error::LoopFile {
                line,
                detail: format!("stage[{j}]: {detail}"),
            },
            Error::InvalidParameter {
                name,
                value,
                allowed,
            } => Error::InvalidParameter {
                name: format!("stage[{j}].{name}"),
                value,
                allowed,
            },
            other => other,
        })?);
    }
    Chain::new(out)
}

/// An entry's error under its index: `block[i].key` for a parameter, the message prefixed for a
/// file error.
fn in_entry(i: usize, e: Error) -> Error {
    match e {
        Error::LoopFile { line, detail } => Error::LoopFile {
            line,
            detail: format!("block[{i}]: {detail}"),
        },
        other => at_block(i, other),
    }
}

/// `text` with every line before the `i`-th `[[block]]` header emptied (keys are then looked up,
/// for their line numbers, from this entry on).
fn from_entry(text: &str, i: usize) -> String {
    let is_header = |l: &str| l.trim_start().starts_with("[[block]]");
    if text.lines().filter(|l| is_header(l)).count() <= i {
        return text.to_string();
    }
    let mut seen = 0usize;
    let mut on = false;
    text.split('\n')
        .map(|l| {
            if !on && is_header(l) {
                on = seen == i;
                seen += 1;
            }
            if on {
                l
            } else {
                ""
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}
