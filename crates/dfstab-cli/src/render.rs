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
use dfstab::feedback::Loop;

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
    let items: Vec<(&Loop, &[f64])> = loops
        .items
        .iter()
        .map(|i| (&i.lp, i.params.as_slice()))
        .collect();
    layout(fmt, &items, &loops.varying, header, outs, None)
}

/// How the time-domain commands frame a table: a title above, a single row shown one field per
/// line, and notes after (in place of the loops' own notes).
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// The line above the table.
    pub title: &'a str,
    /// The text after it (none when empty).
    pub notes: &'a str,
}

/// The output of a command on `items` (each loop with the values of the `varying` parameters) in
/// `fmt`: the JSON of the module docs, or CSV or a table, framed by `frame` when given.
///
/// # Errors
///
/// Serialization errors.
pub fn layout(
    fmt: Format,
    items: &[(&Loop, &[f64])],
    varying: &[&str],
    header: &[&str],
    outs: Vec<LoopOutput>,
    frame: Option<Frame<'_>>,
) -> Result<String> {
    if fmt == Format::Json {
        let list: Vec<Value> = items
            .iter()
            .zip(outs)
            .map(|((lp, _), out)| {
                let mut m = out.keys;
                m.insert("loop".into(), summary(lp));
                Value::Object(m)
            })
            .collect();
        return common::to_json(&serde_json::json!({ "loops": list }));
    }
    let csv = fmt == Format::Csv;
    let mut head: Vec<&str> = vec!["loop"];
    head.extend(varying.iter().copied());
    head.extend(header.iter().copied());
    let mut rows = Vec::new();
    let mut notes = Vec::new();
    for (i, ((_, params), out)) in items.iter().zip(outs).enumerate() {
        for r in out.rows {
            let mut row = vec![i.to_string()];
            // The parameters as typed (shortest round-trip form) in tables too.
            row.extend(params.iter().map(|p| common::num(*p)));
            row.extend(r.iter().map(|c| c.show(csv)));
            rows.push(row);
        }
        notes.extend(out.notes.into_iter().map(|n| {
            if items.len() > 1 {
                format!("loop {i}: {n}")
            } else {
                n
            }
        }));
    }
    if csv {
        return common::to_csv(&head, &rows);
    }
    let Some(frame) = frame else {
        let mut s = common::to_table(&head, &rows);
        if !notes.is_empty() {
            s.push('\n');
            for n in notes {
                s.push_str(&n);
                s.push('\n');
            }
        }
        return Ok(s);
    };
    let mut s = format!("{}\n\n", frame.title);
    if let [row] = rows.as_slice() {
        // One row (one loop, one gain): the same columns, one per line.
        let vertical: Vec<Vec<String>> = head
            .iter()
            .zip(row)
            .map(|(h, v)| vec![h.to_string(), v.clone()])
            .collect();
        s.push_str(&common::to_table(&["field", "value"], &vertical));
    } else {
        s.push_str(&common::to_table(&head, &rows));
    }
    if !frame.notes.is_empty() {
        s.push('\n');
        s.push_str(frame.notes);
        s.push('\n');
    }
    Ok(s)
}

/// `{"re": .., "im": ..}`.
pub fn complex(z: num_complex::Complex64) -> Value {
    serde_json::json!({"re": z.re, "im": z.im})
}
