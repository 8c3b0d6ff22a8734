//! The report writer of dfstab: the figures, the pages and the report folders, shared by the
//! `dfstab` CLI and the Python package.
//!
//! Numerics stay in [`dfstab`]: this crate only reads its result structs (the paper's
//! [`dfstab::paper::Results`], a loop's [`dfstab::loop_report::LoopReport`], a study's
//! [`dfstab::study::Summary`]) and presents them.
//!
//! - [`plots`]: every figure, drawn with `plotters` to SVG and PNG with the data behind it as CSV
//!   ([`plots::paper`], [`plots::loops`], [`plots::study`], the look they share in
//!   [`plots::style`]).
//! - [`pages`]: the self-contained HTML pages (the paper's report, a loop's report, a study's
//!   page).
//! - [`document`]: the documents of a report folder (`results.json` and the CSV tables).
//! - [`output`]: files and folders written whole or not at all (a staging folder swapped in when
//!   complete), with nothing left behind when an error or an interrupt stops the work.
//! - [`write`](mod@write): a whole report, from its inputs to its folder ([`write::paper_report`],
//!   [`write::loop_report`]).
//! - [`format`](mod@format): numbers, enum names, JSON, CSV and HTML text.
//!
//! Dependencies flow one way: `error` and `format` import nothing of this crate but each other;
//! `output` imports `error`; `plots` imports `format`; `pages` and `document` import `plots` (the
//! rendered figures, the registries) and `format`; `write` imports them all. Nothing imports
//! `write`.
//!
//! ```no_run
//! # fn main() -> dfstab_report::Result<()> {
//! use dfstab_report::write::{paper_report, PaperInputs};
//!
//! let done = paper_report("report".as_ref(), &PaperInputs::paper(), &(), None)?;
//! println!("{} figures in {}", done.figures.len(), done.index.display());
//! # Ok(())
//! # }
//! ```

pub mod document;
pub mod error;
#[cfg(test)]
pub(crate) mod figure_checks;
pub mod format;
pub mod output;
pub mod pages;
pub mod plots;
pub mod write;

pub use error::{Error, Result};
