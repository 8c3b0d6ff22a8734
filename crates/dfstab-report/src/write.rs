//! A whole report, from its inputs to its folder: compute every analysis once (in [`dfstab`]),
//! draw the figures ([`crate::plots`]), put the documents and the page together
//! ([`crate::document`], [`crate::pages`]) and write them into a staging folder that is swapped in
//! whole ([`crate::output::StagedDir`]).
//!
//! [`paper_report`] writes the paper's report (`dfstab report`, `dfstab.report()` in Python),
//! [`loop_report`] a loop's (`dfstab report --loop FILE`, `Loop.report()`). Both create the staging
//! folder before any computing, so that an unwritable place fails at once; an error or an
//! interrupt (the process's, or the caller's stop flag) leaves the target as it was and nothing
//! beside it. [`write_paper`] and [`write_loop`] write the files of results already computed.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use dfstab::feedback::Loop;
use dfstab::loop_report::{LoopReport, LoopReportParameters, LOOP_ANALYSES};
use dfstab::paper::{Extras, Parameters, Results};
use dfstab::vehicle::Vehicle;

use crate::document::{
    checkpoint_table, figure_files, is_report_file, verdict_table, FigureFiles, LoopResultsDoc,
    ResultsDoc, CHECKPOINT_HEADER, VERDICT_HEADER,
};
use crate::error::Result;
use crate::format::{to_csv, to_json};
use crate::output::StagedDir;
use crate::plots::{self, Rendered};

/// Progress of a report: told when each step (an analysis, a figure, the files) and each phase
/// finishes. `()` ignores it.
pub trait Progress: Sync {
    /// A step finished (`what`: the analysis or the figure id); the report has
    /// [`PaperInputs::steps`] or [`loop_steps`] of them.
    fn step(&self, what: &str);
    /// A phase finished (`analyses done`, `figures done`); not a step.
    fn phase(&self, what: &str) {
        let _ = what;
    }
    /// A step that was not needed (a figure whose data are not in the results): counted like a
    /// step, but nothing was done.
    fn skipped(&self, what: &str) {
        self.step(what);
    }
}

impl Progress for () {
    fn step(&self, _what: &str) {}
}

/// What the paper's report is made of: the vehicle, the analyses' parameters and the extras
/// (`--exact`).
#[derive(Debug, Clone)]
pub struct PaperInputs {
    /// The vehicle (the paper's Appendix B maximum-dynamic-pressure vehicle by default).
    pub vehicle: Vehicle,
    /// The analyses and their ranges.
    pub params: Parameters,
    /// What is computed beyond the paper's analyses.
    pub extras: Extras,
}

impl PaperInputs {
    /// The paper's report: its vehicle, the engine without stops (`beta_l = 90 deg`), no extras.
    pub fn paper() -> Self {
        PaperInputs {
            vehicle: Vehicle::max_q(),
            params: Parameters::paper(90.0),
            extras: Extras::default(),
        }
    }

    /// The number of progress steps: every analysis, every figure of the registry, the files.
    pub fn steps(&self) -> u64 {
        dfstab::paper::analyses(&self.params, &self.extras)
            + plots::paper::registry().len() as u64
            + 1
    }
}

/// The number of progress steps of a loop's report.
pub fn loop_steps() -> u64 {
    LOOP_ANALYSES + plots::loops::registry().len() as u64 + 1
}

/// A report written: where its page is, its figures, and the results it shows.
#[derive(Debug, Clone)]
pub struct Written<R> {
    /// The path `index.html` has in the target folder.
    pub index: PathBuf,
    /// The figures written, in page order.
    pub figures: Vec<FigureFiles>,
    /// The results of the report (also in `results.json`).
    pub results: R,
}

/// The staging folder of a report beside `out`, stopping on `stop` too when given.
fn stage(out: &Path, stop: Option<Arc<AtomicBool>>) -> Result<StagedDir> {
    let dir = StagedDir::create(out, is_report_file)?;
    Ok(match stop {
        Some(flag) => dir.stop_on(flag),
        None => dir,
    })
}

/// Writes the paper's report into the folder `out` (created if missing; a folder holding anything
/// but report files is refused): every figure as SVG, PNG and CSV, `results.json`,
/// `checkpoints.csv`, with `--exact` `verdict_errors.csv`, and `index.html`.
///
/// # Errors
///
/// A refused or unwritable `out` (before any computing), an analysis that fails, a figure that
/// cannot be drawn, a failed write, or an interrupt; the target is then as it was.
pub fn paper_report(
    out: &Path,
    inputs: &PaperInputs,
    progress: &dyn Progress,
    stop: Option<Arc<AtomicBool>>,
) -> Result<Written<Results>> {
    let dir = stage(out, stop)?;
    let tick = |msg: &str| progress.step(msg);
    let results =
        dfstab::paper::compute_with(&inputs.vehicle, &inputs.params, &inputs.extras, &tick)?;
    progress.phase("analyses done");
    let figs = plots::paper::registry();
    let rendered = plots::render_all(&figs, &results, &tick)?;
    plots::left_out(&figs, &rendered)
        .into_iter()
        .for_each(|id| progress.skipped(id));
    progress.phase("figures done");
    let index = write_paper(&dir, &results, &rendered)?;
    dir.commit()?;
    progress.step("files written");
    Ok(Written {
        index,
        figures: figure_files(&rendered),
        results,
    })
}

/// Writes the report of the loop `l` into the folder `out` (as [`paper_report`]): its linear
/// stability and root locus in the gain, `L(jw)` with the `-1/N` loci, the element's describing
/// function, the limit cycles and boundaries against the gain, and a predicted cycle simulated
/// with its exact orbit.
///
/// # Errors
///
/// As [`paper_report`].
pub fn loop_report(
    out: &Path,
    l: &Loop,
    params: &LoopReportParameters,
    progress: &dyn Progress,
    stop: Option<Arc<AtomicBool>>,
) -> Result<Written<LoopReport>> {
    let dir = stage(out, stop)?;
    let tick = |msg: &str| progress.step(msg);
    let rep = dfstab::loop_report::compute(l, params, &tick)?;
    progress.phase("analyses done");
    let figs = plots::loops::registry();
    let rendered = plots::render_all(&figs, &rep, &tick)?;
    plots::left_out(&figs, &rendered)
        .into_iter()
        .for_each(|id| progress.skipped(id));
    progress.phase("figures done");
    let index = write_loop(&dir, &rep, &rendered)?;
    dir.commit()?;
    progress.step("files written");
    Ok(Written {
        index,
        figures: figure_files(&rendered),
        results: rep,
    })
}

/// Writes the SVG, PNG and CSV file of every figure into the staging folder, all at once
/// ([`StagedDir::write_all`]).
fn write_figures(dir: &StagedDir, rendered: &[Rendered], files: &[FigureFiles]) -> Result<()> {
    let list: Vec<(&str, &[u8])> = rendered
        .iter()
        .zip(files)
        .flat_map(|(r, f)| {
            [
                (f.svg.as_str(), r.svg.as_bytes()),
                (f.png.as_str(), r.png.as_slice()),
                (f.csv.as_str(), r.csv.as_bytes()),
            ]
        })
        .collect();
    dir.write_all(&list)
}

/// Writes every file of the paper's report into the staging folder `dir`, `index.html` last; the
/// caller swaps it in ([`StagedDir::commit`]). Returns the path `index.html` will have.
///
/// `results.json`, the tables and `index.html` are put together while the figures' files are
/// written; the files are written many at once ([`StagedDir::write_all`]: their syncs overlap),
/// the figures' first, then the tables and `results.json`, then `index.html` (each file is synced
/// before the folder is swapped in).
///
/// # Errors
///
/// A failed write or an interrupt, naming the file.
pub fn write_paper(dir: &StagedDir, results: &Results, rendered: &[Rendered]) -> Result<PathBuf> {
    let doc = ResultsDoc {
        results,
        figures: figure_files(rendered),
    };
    let tables = || -> Result<_> {
        let csv =
            |rows: Option<Vec<_>>, header: &[&str]| rows.map(|r| to_csv(header, &r)).transpose();
        Ok((
            csv(checkpoint_table(results), &CHECKPOINT_HEADER)?,
            csv(verdict_table(results), &VERDICT_HEADER)?,
        ))
    };
    let (written, ((json, tables), html)) = rayon::join(
        || write_figures(dir, rendered, &doc.figures),
        || {
            rayon::join(
                || (to_json(&doc), tables()),
                || crate::pages::paper::page(results, rendered),
            )
        },
    );
    written?;
    let (json, (checkpoints, verdicts)) = (json?, tables?);
    let mut rest: Vec<(&str, &[u8])> = Vec::new();
    if let Some(c) = &checkpoints {
        rest.push(("checkpoints.csv", c.as_bytes()));
    }
    if let Some(v) = &verdicts {
        rest.push(("verdict_errors.csv", v.as_bytes()));
    }
    rest.push(("results.json", json.as_bytes()));
    dir.write_all(&rest)?;
    dir.write("index.html", html.as_bytes())?;
    Ok(dir.target_path().join("index.html"))
}

/// Writes the files of a loop's report into the staging folder (figures, `results.json`,
/// `index.html` last); returns the path `index.html` will have.
///
/// # Errors
///
/// A failed write or an interrupt, naming the file.
pub fn write_loop(dir: &StagedDir, rep: &LoopReport, rendered: &[Rendered]) -> Result<PathBuf> {
    let doc = LoopResultsDoc {
        results: rep,
        figures: figure_files(rendered),
    };
    write_figures(dir, rendered, &doc.figures)?;
    dir.write("results.json", to_json(&doc)?.as_bytes())?;
    let html = crate::pages::loop_page::page(rep, rendered);
    dir.write("index.html", html.as_bytes())?;
    Ok(dir.target_path().join("index.html"))
}
