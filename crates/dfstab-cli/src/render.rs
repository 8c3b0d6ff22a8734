//! One layout per command, whatever built its loops (docs/output.md): JSON
//! `{"loops": [{"loop": summary, <command keys>}]}`, and CSV or tables with one row per innermost
//! item, a `loop` index column, the loop parameters that vary, then the row's fields.
//!
//! Commands compute first and hand every loop's result here as a [`LoopOutput`]: its JSON keys and
//! its rows of [`Cell`]s under the command's header (which depends only on whether the loops have
//! the engine, never on a value).

use anyhow::Result;
use serde_json::{Map, Value};

use crate::common::{self, Format};
use crate::resolve::{summary, Loops};

/// One field of a table or CSV row.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A number: shortest round-trip form in CSV, 6 significant digits in tables (`inf` and
    /// `-inf` as such).
    Num(f64),
    /// An optional number: empty when absent.
    Opt(Option<f64>),
    /// A count or index.
    Int(usize),
    /// Text (an enum name, a label).
    Text(String),
    /// A yes/no field.
    Bool(bool),
    /// Nothing (the field does not apply to this row).
    Empty,
}

impl Cell {
    /// A text cell.
    pub fn text(s: impl Into<String>) -> Self {
        Cell::Text(s.into())
    }

    /// The serde name of an enum value (`stable`, `limit_cycle`).
    pub fn name<T: serde::Serialize>(v: T) -> Self {
        Cell::Text(common::enum_name(v))
    }

    /// The cell as CSV (`csv`) or table text.
    pub(crate) fn show(&self, csv: bool) -> String {
        let num = |x: f64| {
            if csv {
                common::num(x)
            } else {
                common::sig(x, 6)
            }
        };
        match self {
            Cell::Num(x) => num(*x),
            Cell::Opt(x) => x.map_or(String::new(), num),
            Cell::Int(n) => n.to_string(),
            Cell::Text(s) => s.clone(),
            Cell::Bool(b) => b.to_string(),
            Cell::Empty => String::new(),
        }
    }
}

/// The result of a command for one loop.
#[derive(Debug, Clone, Default)]
pub struct LoopOutput {
    /// The command's keys beside `"loop"` in the JSON.
    pub keys: Map<String, Value>,
    /// Rows under the command's header (without the `loop` and parameter columns).
    pub rows: Vec<Vec<Cell>>,
    /// Lines a table prints after the rows (e.g. the margins of `gain-phase`); not in CSV or JSON.
    pub notes: Vec<String>,
}

impl LoopOutput {
    /// Adds a JSON key.
    pub fn key(&mut self, name: &str, v: impl serde::Serialize) -> Result<()> {
        self.keys.insert(name.to_string(), serde_json::to_value(v)?);
        Ok(())
    }
}

/// Prints the command's output in `fmt`: `header` names the row fields of every loop.
///
/// # Errors
///
/// Serialization or writing errors.
pub fn print(fmt: Format, loops: &Loops, header: &[&str], outs: Vec<LoopOutput>) -> Result<()> {
    common::print(&text(fmt, loops, header, outs)?)
}

/// The text [`print`] writes.
///
/// # Errors
///
/// Serialization errors.
pub fn text(fmt: Format, loops: &Loops, header: &[&str], outs: Vec<LoopOutput>) -> Result<String> {
    if fmt == Format::Json {
        let list: Vec<Value> = loops
            .items
            .iter()
            .zip(outs)
            .map(|(item, out)| {
                let mut m = out.keys;
                m.insert("loop".into(), summary(&item.lp));
                Value::Object(m)
            })
            .collect();
        return common::to_json(&serde_json::json!({ "loops": list }));
    }
    let csv = fmt == Format::Csv;
    let mut head: Vec<&str> = vec!["loop"];
    head.extend(loops.varying.iter().copied());
    head.extend(header.iter().copied());
    let mut rows = Vec::new();
    let mut notes = Vec::new();
    for (i, (item, out)) in loops.items.iter().zip(outs).enumerate() {
        for r in out.rows {
            let mut row = vec![i.to_string()];
            // The parameters as typed (shortest round-trip form) in tables too.
            row.extend(item.params.iter().map(|p| common::num(*p)));
            row.extend(r.iter().map(|c| c.show(csv)));
            rows.push(row);
        }
        notes.extend(out.notes.into_iter().map(|n| {
            if loops.items.len() > 1 {
                format!("loop {i}: {n}")
            } else {
                n
            }
        }));
    }
    if csv {
        return common::to_csv(&head, &rows);
    }
    let mut s = common::to_table(&head, &rows);
    if !notes.is_empty() {
        s.push('\n');
        for n in notes {
            s.push_str(&n);
            s.push('\n');
        }
    }
    Ok(s)
}

/// `{"re": .., "im": ..}`.
pub fn complex(z: num_complex::Complex64) -> Value {
    serde_json::json!({"re": z.re, "im": z.im})
}
