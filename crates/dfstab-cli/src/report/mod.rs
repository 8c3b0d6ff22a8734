//! `dfstab report`: compute every analysis once ([`results`]), compare with the paper ([`checks`]),
//! draw the figures ([`crate::plots`]), and write the files ([`write`]): one SVG, PNG and CSV per
//! figure, `results.json`, and `index.html` ([`crate::report_html`]).

pub mod checks;
pub mod results;

use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::Serialize;

use crate::common::write_atomic;
use crate::plots::Rendered;
use results::Results;

/// The files of one figure, relative to the report directory.
#[derive(Debug, Clone, Serialize)]
pub struct FigureFiles {
    /// File stem.
    pub id: String,
    /// Title shown in the page.
    pub title: String,
    /// SVG file name.
    pub svg: String,
    /// PNG file name.
    pub png: String,
    /// CSV file name (the data behind the figure).
    pub csv: String,
}

/// The document written as `results.json`: the results plus the list of figure files.
#[derive(Debug, Serialize)]
pub struct ResultsDoc<'a> {
    /// Every analysis result, parameter and comparison row.
    #[serde(flatten)]
    pub results: &'a Results,
    /// The figures in page order, with their files.
    pub figures: Vec<FigureFiles>,
}

/// The files of each rendered figure.
pub fn figure_files(rendered: &[Rendered]) -> Vec<FigureFiles> {
    rendered
        .iter()
        .map(|r| FigureFiles {
            id: r.id.into(),
            title: r.title.into(),
            svg: format!("{}.svg", r.id),
            png: format!("{}.png", r.id),
            csv: format!("{}.csv", r.id),
        })
        .collect()
}

/// Writes every file of the report into `dir` (created if missing), each atomically, `index.html`
/// last. Returns the path of `index.html`.
pub fn write(dir: &Path, results: &Results, rendered: &[Rendered]) -> anyhow::Result<PathBuf> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output directory {}", dir.display()))?;
    let files = figure_files(rendered);
    for (r, f) in rendered.iter().zip(&files) {
        write_atomic(&dir.join(&f.svg), r.svg.as_bytes())?;
        write_atomic(&dir.join(&f.png), &r.png)?;
        write_atomic(&dir.join(&f.csv), r.csv.as_bytes())?;
    }
    let doc = ResultsDoc {
        results,
        figures: files,
    };
    write_atomic(
        &dir.join("results.json"),
        crate::common::to_json(&doc)?.as_bytes(),
    )?;
    let html = crate::report_html::page(results, rendered);
    let index = dir.join("index.html");
    write_atomic(&index, html.as_bytes())?;
    Ok(index)
}
