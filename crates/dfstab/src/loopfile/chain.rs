//! The loop file's chains of elements (issue 24 item 1): `[nonlinearity]` is one element,
//! `[[nonlinearity]]` entries a chain, each entry's output the next one's input:
//!
//! ```toml
//! [[nonlinearity]]
//! kind = "rate-limit"
//! rate = 1.0
//! [[nonlinearity]]
//! kind = "linear"              # a proper linear block between two elements
//! num = [1.0]                  # highest power first, as in [linear]
//! den = [0.1, 1.0]
//! [[nonlinearity]]
//! kind = "saturation"
//! limit = 1.0
//! ```
//!
//! Every entry is read as a single `[nonlinearity]` table is, and checked once by the library
//! ([`Chain::new`]); an error names the entry, `nonlinearity[i]` (0-based), and the line where
//! that entry shows the key.

use super::{nonlinearity_section, numbers, parse_err, poly_desc, Table};
use crate::error::{Error, Result};
use crate::nonlinearity::chain::{at_stage, LinearBlock, MAX_STAGES};
use crate::nonlinearity::{Chain, Stage};

/// The nonlinearity of a `[linear]` loop file: the table or the array of tables under
/// `nonlinearity`; `None` when the file has none.
pub(super) fn take(text: &str, top: &mut Table) -> Result<Option<Chain>> {
    match top.remove("nonlinearity") {
        None => Ok(None),
        Some(toml::Value::Table(t)) => Ok(Some(Chain::from(nonlinearity_section(text, t)?))),
        Some(toml::Value::Array(entries)) => chain(text, entries).map(Some),
        Some(_) => Err(parse_err(
            text,
            Some("nonlinearity"),
            "`nonlinearity` must be a table ([nonlinearity]) or an array of tables ([[nonlinearity]])",
        )),
    }
}

fn chain(text: &str, entries: Vec<toml::Value>) -> Result<Chain> {
    if entries.is_empty() {
        return Err(parse_err(
            text,
            Some("nonlinearity"),
            "an empty chain: `nonlinearity` needs at least one element",
        ));
    }
    if entries.len() > MAX_STAGES {
        return Err(parse_err(
            text,
            Some("nonlinearity"),
            format!("a chain of {} entries: at most {MAX_STAGES}", entries.len()),
        ));
    }
    let mut stages = Vec::with_capacity(entries.len());
    for (i, v) in entries.into_iter().enumerate() {
        // The file with the lines before this entry's header blanked: keys are then looked up
        // (for their line numbers) from this entry on, with the file's own numbering.
        let masked = from_entry(text, i);
        let toml::Value::Table(mut t) = v else {
            return Err(parse_err(
                text,
                Some("nonlinearity"),
                format!("nonlinearity[{i}] must be a table"),
            ));
        };
        let stage = if matches!(t.get("kind"), Some(toml::Value::String(k)) if k == "linear") {
            t.remove("kind");
            linear_block(&masked, t)
        } else {
            nonlinearity_section(&masked, t).map(Stage::Element)
        };
        stages.push(stage.map_err(|e| in_entry(i, e))?);
    }
    Chain::new(stages)
}

fn linear_block(text: &str, mut t: Table) -> Result<Stage> {
    let num = numbers(text, &mut t, "num")?;
    let den = numbers(text, &mut t, "den")?;
    if let Some(k) = t.keys().next() {
        return Err(parse_err(
            text,
            Some(k),
            format!("unknown key `{k}` in a linear block (allowed: kind, num, den)"),
        ));
    }
    let (Some(num), Some(den)) = (num, den) else {
        return Err(parse_err(
            text,
            Some("kind"),
            "a linear block needs `num` and `den`",
        ));
    };
    let block = LinearBlock::new(poly_desc(text, "num", &num)?, poly_desc(text, "den", &den)?)
        .map_err(|e| super::located(text, "den", e))?;
    Ok(Stage::Linear(block))
}

/// An entry's error under its index: `nonlinearity[i].key` for a parameter, the message
/// prefixed for a file error.
fn in_entry(i: usize, e: Error) -> Error {
    match e {
        Error::LoopFile { line, detail } => Error::LoopFile {
            line,
            detail: format!("nonlinearity[{i}]: {detail}"),
        },
        other => at_stage(i, other),
    }
}

/// `text` with every line before the `i`-th `[[nonlinearity]]` header emptied.
fn from_entry(text: &str, i: usize) -> String {
    let headers = text
        .lines()
        .filter(|l| l.trim_start().starts_with("[[nonlinearity]]"))
        .count();
    if headers <= i {
        // An inline array (`nonlinearity = [{ .. }, ..]`): no header to start from.
        return text.to_string();
    }
    let mut seen = 0usize;
    let mut on = false;
    text.split('\n')
        .map(|l| {
            if !on && l.trim_start().starts_with("[[nonlinearity]]") {
                if seen == i {
                    on = true;
                }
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
