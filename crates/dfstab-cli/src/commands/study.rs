//! `dfstab study FILE --out DIR [--shard K/N]`: a trade study over flight conditions, dispersions
//! and a gain grid ([`dfstab::study`]), in parallel, with tidy output streamed to `DIR`.
//!
//! Unsharded, it writes `DIR/cases.csv`, `DIR/cases.parquet` (one row per case), `DIR/summary.json`,
//! `DIR/region-I.svg` and `.png` per flight condition and `DIR/index.html` into a staging folder
//! beside `DIR`, swapped in whole once complete ([`dfstab_report::output::StagedDir`]): an
//! interrupted run leaves `DIR` as it was, and a `DIR` holding anything but a study's files (and
//! its `shards/`, which is kept) is refused before any work (issue 22 items 12, 13).
//! With `--shard K/N` (or a Slurm array task: `K = SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN + 1`,
//! `N = SLURM_ARRAY_TASK_COUNT`) it writes its share of the rows to `DIR/shards/shard-K-of-N.csv`
//! and then a manifest `shard-K-of-N.json` ([`super::merge`]: range, row count, size and SHA-256
//! of the rows, the study's sources and their SHA-256); a shard whose manifest and rows are
//! complete is skipped. `dfstab merge DIR` checks the manifests and the rows' digests and writes
//! the same files an unsharded run writes, byte for byte: both stream the same rows through
//! [`Final`].

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use arrow_array::{
    ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use dfstab::study::run::{run_cases, CaseRow, Summary};
use dfstab::study::Study;
use dfstab_report::output::{Carried, StagedDir};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::output::OutFile;

/// What `study --help` says about the study file and the output.
const FILE_HELP: &str = "\
The study file (TOML; the README's section \"Trade studies: physical data, flight conditions,
dispersions\" describes it in full; examples/studies/ has examples):
  name = \"...\", seed = 7   optional
  [engine]        xi, wn (rad/s), beta_limit_deg
  [gains]         a1 and one of a0 or mu (a0 = mu a1), each a list [5.0, 20.0] or
                  { from = 4.0, to = 40.0, count = 10 } (at most 10^5 gain sets without --force)
  [analyses]      linear = true, limit_cycles = true, verify = false, amplitude = 1.0 (the sigma
                  up to which a case must be free of limit cycles), every_branch = false
  [[condition]]   time, name, and one of vehicle = { the eight coefficients }, physical = {...}
                  or physical_file = \"FILE\"; optional bending modes
                  (or conditions = \"table.csv\", with a [body] of stations and radii)
  [dispersions]   method = \"monte-carlo\" with cases = N, or \"corners\"
  [[dispersion]]  parameter (a coefficient, a physical key, xi, wn or beta_limit_deg),
                  distribution = \"uniform\" or \"normal\" (with sd), low, high,
                  mode = \"relative\" (default) or \"absolute\"
Unknown keys, empty ranges and dispersions without bounds are errors naming the key and line.

Output: DIR is created, or replaced whole once the study is complete (its shards/ kept); a DIR
holding anything else is refused. cases.csv and cases.parquet (one row per case), summary.json,
region-I.svg and .png per flight condition, index.html. With --shard: shards/shard-K-of-N.csv
and its manifest shard-K-of-N.json; `dfstab merge DIR` combines them.";

/// Arguments of `dfstab study`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = FILE_HELP)]
pub struct Args {
    /// The study file (TOML). Top level: `name`, `seed`. `[engine]`: `xi`, `wn` (rad/s),
    /// `beta_limit_deg`. `[gains]`: `a0` (or `mu`, 1/s) and `a1` (s), each a list or
    /// `{ from, to, count }`. `[analyses]`: `linear`, `limit_cycles`, `verify` (true or false)
    /// and `amplitude`, the sigma up to which a case must be free of limit cycles.
    /// `[dispersions]`: `method = "monte-carlo"` with `cases`, or `"corners"`. Each
    /// `[[dispersion]]`: `parameter` (one of the eight coefficients, a physical parameter, or
    /// `xi`/`wn`/`beta_limit_deg`), `distribution = "uniform"` or `"normal"` (with `sd`), bounds
    /// `low` and `high`, `mode = "relative"` (the default) or `"absolute"`. Each `[[condition]]`:
    /// `time` (s), `name`, and `vehicle = { the eight coefficients }`, `physical = { ... }` or
    /// `physical_file`, optional `bending`; or, instead of the conditions, `conditions =
    /// "table.csv"`. Unknown keys are errors naming the key and the line. Examples:
    /// examples/studies/ (ascent.toml, small.toml); the whole format: the README, section
    /// "Trade studies: physical data, flight conditions, dispersions".
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// Output folder: created if missing, else replaced whole when the study is complete (its
    /// shards/ kept); a folder holding anything but a study's files is refused.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Run shard K of N (1 <= K <= N) into DIR/shards/; default: from SLURM_ARRAY_TASK_ID,
    /// SLURM_ARRAY_TASK_COUNT and SLURM_ARRAY_TASK_MIN when set, else the whole study.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// What to print on stdout: `text` (the summary), or `json`: one document with the files
    /// written, the case counts and the region of every flight condition (for a shard: its range
    /// and files).
    #[arg(long, value_enum, default_value_t = SummaryFormat::Text)]
    pub(super) format: SummaryFormat,
}

/// How `study`, `merge` and `report` print what they wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SummaryFormat {
    /// Lines of text.
    Text,
    /// One JSON document.
    Json,
}

/// Cases evaluated per parallel chunk (rows are streamed out chunk by chunk).
pub(super) const CHUNK: u64 = 256;
/// Rows per Parquet write (fixed, so that the file does not depend on how rows arrive).
const PARQUET_BATCH: usize = 4096;
/// Rows per Parquet row group.
const ROW_GROUP: usize = 16384;

/// The texts a study was read from (the study file and every file it names), so that `merge`
/// can rebuild it and check that every shard ran the same study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct Sources {
    study: String,
    files: BTreeMap<String, String>,
}

/// Bytes as lower-case hex.
pub(super) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

impl Sources {
    /// SHA-256 of the study text and of each named file (name, then text), each followed by a
    /// 0xff byte (which no UTF-8 text holds), in hex.
    pub(super) fn digest(&self) -> String {
        let mut h = Sha256::new();
        h.update(self.study.as_bytes());
        h.update([0xff]);
        for (k, v) in &self.files {
            h.update(k.as_bytes());
            h.update([0xff]);
            h.update(v.as_bytes());
            h.update([0xff]);
        }
        hex(&h.finalize())
    }

    /// The study, parsed again from the recorded texts.
    pub(super) fn study(&self) -> Result<Study> {
        let files = self.files.clone();
        let read = |p: &str| {
            files
                .get(p)
                .cloned()
                .ok_or_else(|| dfstab::Error::InputFile {
                    what: "study file",
                    line: None,
                    detail: format!("file `{p}` is not among the shard's recorded sources"),
                })
        };
        Ok(Study::parse_with(
            &self.study,
            &read,
            crate::limits::forced(),
        )?)
    }
}

/// The names of a study's files in its output folder.
pub(super) fn is_study_file(name: &str) -> bool {
    let region = name
        .strip_prefix("region-")
        .and_then(|r| r.strip_suffix(".svg").or_else(|| r.strip_suffix(".png")));
    matches!(
        name,
        "cases.csv" | "cases.parquet" | "summary.json" | "index.html"
    ) || region.is_some_and(|i| !i.is_empty() && i.bytes().all(|b| b.is_ascii_digit()))
}

/// The names of the files of `DIR/shards/`: `shard-K-of-N.csv` and `.json`.
pub(super) fn is_shard_file(name: &str) -> bool {
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    name.strip_prefix("shard-")
        .and_then(|r| r.strip_suffix(".csv").or_else(|| r.strip_suffix(".json")))
        .and_then(|r| r.split_once("-of-"))
        .is_some_and(|(k, n)| digits(k) && digits(n))
}

/// A study's output folder, kept for `shards/`.
pub(super) fn shards_subfolder() -> Carried<'static> {
    Carried {
        name: "shards",
        is_own: &is_shard_file,
    }
}

/// Reads the study file and the files it names (relative to the study file's folder).
fn read_study(path: &Path) -> Result<(Study, Sources)> {
    let text = crate::limits::read_input(path, "study file")?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let files = std::cell::RefCell::new(BTreeMap::new());
    let io_error = std::cell::RefCell::new(None);
    let read = |p: &str| {
        let full = dir.join(p);
        match crate::limits::read_input(&full, "file") {
            Ok(t) => {
                files.borrow_mut().insert(p.to_string(), t.clone());
                Ok(t)
            }
            Err(e) => {
                let msg = format!("{e:#}");
                *io_error.borrow_mut() = Some(msg.clone());
                Err(dfstab::Error::InputFile {
                    what: "study file",
                    line: None,
                    detail: msg,
                })
            }
        }
    };
    let study = Study::parse_with(&text, &read, crate::limits::forced())
        .with_context(|| format!("study file {}", path.display()))?;
    Ok((
        study,
        Sources {
            study: text,
            files: files.into_inner(),
        },
    ))
}

/// `K/N` from `--shard` or the Slurm array variables.
pub(super) fn shard_of(arg: Option<&str>) -> Result<Option<(u64, u64)>> {
    let parse = |s: &str, what: &str| -> Result<u64> {
        s.trim()
            .parse::<u64>()
            .map_err(|_| anyhow::anyhow!("{what} `{s}` is not a non-negative integer"))
    };
    if let Some(s) = arg {
        let Some((k, n)) = s.split_once('/') else {
            bail!("--shard `{s}`: expected K/N with 1 <= K <= N (e.g. 2/8)");
        };
        let (k, n) = (parse(k, "--shard K")?, parse(n, "--shard N")?);
        if !(1 <= k && k <= n) {
            bail!("--shard {k}/{n}: expected K/N with 1 <= K <= N");
        }
        return Ok(Some((k, n)));
    }
    let var = |n: &str| std::env::var(n).ok().filter(|v| !v.trim().is_empty());
    let Some(id) = var("SLURM_ARRAY_TASK_ID") else {
        return Ok(None);
    };
    let id = parse(&id, "SLURM_ARRAY_TASK_ID")?;
    let Some(count) = var("SLURM_ARRAY_TASK_COUNT") else {
        bail!("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not");
    };
    let count = parse(&count, "SLURM_ARRAY_TASK_COUNT")?;
    let min = match var("SLURM_ARRAY_TASK_MIN") {
        Some(m) => parse(&m, "SLURM_ARRAY_TASK_MIN")?,
        None => bail!("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_MIN is not"),
    };
    if id < min || id - min + 1 > count {
        bail!(
            "Slurm array task {id} with SLURM_ARRAY_TASK_MIN = {min} and SLURM_ARRAY_TASK_COUNT = {count}: K = ID - MIN + 1 must be in 1..=COUNT (use --array=MIN-MAX without a step)"
        );
    }
    Ok(Some((id - min + 1, count)))
}

// ---------------------------------------------------------------------------------------------
// Rows as CSV

/// A float as written: shortest round-trip digits, exponent form outside [1e-5, 1e16).
use dfstab_report::format::num_sci as fnum;

use dfstab::study::margins::{CaseMargins, COLUMNS as MARGIN_COLUMNS};

fn header(study: &Study) -> Vec<String> {
    let mut h: Vec<String> = ["case", "condition", "time", "sample", "a0", "a1"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    h.extend(study.dispersions.iter().map(|d| d.parameter.clone()));
    h.extend(
        [
            "linear_stable",
            "a1_low",
            "a1_high",
            "cycles",
            "verdict",
            "verdict_sigma",
            "verdict_w",
            "cycle_free",
            "verify",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    h.extend(MARGIN_COLUMNS.iter().map(|s| s.to_string()));
    h.push("error".into());
    h
}

fn record(r: &CaseRow) -> Vec<String> {
    let of = |x: Option<f64>| x.map(fnum).unwrap_or_default();
    let mut v = vec![
        r.case.to_string(),
        r.condition.to_string(),
        fnum(r.time),
        r.sample.to_string(),
        fnum(r.a0),
        fnum(r.a1),
    ];
    v.extend(r.values.iter().map(|x| fnum(*x)));
    v.extend([
        r.linear_stable.map(|b| b.to_string()).unwrap_or_default(),
        of(r.a1_low),
        of(r.a1_high),
        r.cycles.map(|c| c.to_string()).unwrap_or_default(),
        r.verdict.clone().unwrap_or_default(),
        of(r.verdict_sigma),
        of(r.verdict_w),
        r.cycle_free.to_string(),
        r.verify.clone().unwrap_or_default(),
    ]);
    v.extend(r.margins.values().map(of));
    v.push(r.error.clone().unwrap_or_default());
    v
}

pub(super) fn parse_record(rec: &csv::StringRecord, n_values: usize) -> Result<CaseRow> {
    let want = 16 + MARGIN_COLUMNS.len() + n_values;
    if rec.len() != want {
        bail!("{} fields, expected {want}", rec.len());
    }
    let f = |i: usize| -> Result<f64> {
        rec[i]
            .parse::<f64>()
            .with_context(|| format!("field {} `{}` is not a number", i + 1, &rec[i]))
    };
    let of = |i: usize| -> Result<Option<f64>> {
        if rec[i].is_empty() {
            Ok(None)
        } else {
            f(i).map(Some)
        }
    };
    let os = |i: usize| (!rec[i].is_empty()).then(|| rec[i].to_string());
    let ob = |i: usize| -> Result<Option<bool>> {
        match &rec[i] {
            "" => Ok(None),
            "true" => Ok(Some(true)),
            "false" => Ok(Some(false)),
            s => bail!("field {} `{s}` is not true/false", i + 1),
        }
    };
    let u = |i: usize| -> Result<u64> {
        rec[i]
            .parse::<u64>()
            .with_context(|| format!("field {} `{}` is not an integer", i + 1, &rec[i]))
    };
    let k = 6 + n_values;
    Ok(CaseRow {
        case: u(0)?,
        condition: u(1)? as u32,
        time: f(2)?,
        sample: u(3)?,
        a0: f(4)?,
        a1: f(5)?,
        values: (6..k).map(f).collect::<Result<_>>()?,
        linear_stable: ob(k)?,
        a1_low: of(k + 1)?,
        a1_high: of(k + 2)?,
        cycles: if rec[k + 3].is_empty() {
            None
        } else {
            Some(u(k + 3)? as u32)
        },
        verdict: os(k + 4),
        verdict_sigma: of(k + 5)?,
        verdict_w: of(k + 6)?,
        cycle_free: ob(k + 7)?.unwrap_or(false),
        verify: os(k + 8),
        margins: CaseMargins::from_values({
            let mut m = [None; MARGIN_COLUMNS.len()];
            for (j, slot) in m.iter_mut().enumerate() {
                *slot = of(k + 9 + j)?;
            }
            m
        }),
        error: os(k + 9 + MARGIN_COLUMNS.len()),
    })
}

pub(super) fn csv_bytes(rows: &[CaseRow], header: Option<&[String]>) -> Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    if let Some(h) = header {
        w.write_record(h)?;
    }
    for r in rows {
        w.write_record(record(r))?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

// ---------------------------------------------------------------------------------------------
// The final files

/// `io::Write` over an [`OutFile`] for the Parquet writer.
struct Sink(OutFile);

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.0.write(buf) {
            Ok(buf.len())
        } else {
            Err(std::io::Error::other("write failed or interrupted"))
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn schema(study: &Study) -> Arc<Schema> {
    let mut f = vec![
        Field::new("case", DataType::UInt64, false),
        Field::new("condition", DataType::UInt32, false),
        Field::new("time", DataType::Float64, false),
        Field::new("sample", DataType::UInt64, false),
        Field::new("a0", DataType::Float64, false),
        Field::new("a1", DataType::Float64, false),
    ];
    f.extend(
        study
            .dispersions
            .iter()
            .map(|d| Field::new(d.parameter.clone(), DataType::Float64, false)),
    );
    f.extend([
        Field::new("linear_stable", DataType::Boolean, true),
        Field::new("a1_low", DataType::Float64, true),
        Field::new("a1_high", DataType::Float64, true),
        Field::new("cycles", DataType::UInt32, true),
        Field::new("verdict", DataType::Utf8, true),
        Field::new("verdict_sigma", DataType::Float64, true),
        Field::new("verdict_w", DataType::Float64, true),
        Field::new("cycle_free", DataType::Boolean, false),
        Field::new("verify", DataType::Utf8, true),
    ]);
    f.extend(
        MARGIN_COLUMNS
            .iter()
            .map(|c| Field::new(*c, DataType::Float64, true)),
    );
    f.push(Field::new("error", DataType::Utf8, true));
    Arc::new(Schema::new(f))
}

fn batch(schema: &Arc<Schema>, rows: &[CaseRow], n_values: usize) -> Result<RecordBatch> {
    let f64s = |g: &dyn Fn(&CaseRow) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from_iter_values(rows.iter().map(g)))
    };
    let of64 = |g: &dyn Fn(&CaseRow) -> Option<f64>| -> ArrayRef {
        Arc::new(rows.iter().map(g).collect::<Float64Array>())
    };
    let strs = |g: &dyn Fn(&CaseRow) -> Option<String>| -> ArrayRef {
        Arc::new(rows.iter().map(g).collect::<StringArray>())
    };
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(UInt64Array::from_iter_values(rows.iter().map(|r| r.case))),
        Arc::new(UInt32Array::from_iter_values(
            rows.iter().map(|r| r.condition),
        )),
        f64s(&|r| r.time),
        Arc::new(UInt64Array::from_iter_values(rows.iter().map(|r| r.sample))),
        f64s(&|r| r.a0),
        f64s(&|r| r.a1),
    ];
    for k in 0..n_values {
        cols.push(f64s(&|r| r.values[k]));
    }
    cols.extend([
        Arc::new(
            rows.iter()
                .map(|r| r.linear_stable)
                .collect::<BooleanArray>(),
        ) as ArrayRef,
        of64(&|r| r.a1_low),
        of64(&|r| r.a1_high),
        Arc::new(rows.iter().map(|r| r.cycles).collect::<UInt32Array>()) as ArrayRef,
        strs(&|r| r.verdict.clone()),
        of64(&|r| r.verdict_sigma),
        of64(&|r| r.verdict_w),
        Arc::new(
            rows.iter()
                .map(|r| Some(r.cycle_free))
                .collect::<BooleanArray>(),
        ) as ArrayRef,
        strs(&|r| r.verify.clone()),
    ]);
    for j in 0..MARGIN_COLUMNS.len() {
        cols.push(of64(&|r| r.margins.values()[j]));
    }
    cols.push(strs(&|r| r.error.clone()));
    Ok(RecordBatch::try_new(schema.clone(), cols)?)
}

/// The files of a finished study, written from rows streamed in case order (by the unsharded run
/// and by `merge` alike, so that both give the same bytes) into the staging folder `stage`.
pub(super) struct Final<'a> {
    stage: &'a StagedDir,
    study: &'a Study,
    csv: OutFile,
    parquet: parquet::arrow::ArrowWriter<Sink>,
    schema: Arc<Schema>,
    pending: Vec<CaseRow>,
    summary: Summary,
    next_case: u64,
}

impl<'a> Final<'a> {
    pub(super) fn create(stage: &'a StagedDir, study: &'a Study) -> Result<Self> {
        let mut csv = stage.create_file("cases.csv")?;
        csv.write(&csv_bytes(&[], Some(&header(study)))?);
        let schema = schema(study);
        let props = parquet::file::properties::WriterProperties::builder()
            .set_max_row_group_row_count(Some(ROW_GROUP))
            .build();
        let sink = Sink(stage.create_file("cases.parquet")?);
        let parquet = parquet::arrow::ArrowWriter::try_new(sink, schema.clone(), Some(props))
            .context("cannot start cases.parquet")?;
        Ok(Final {
            stage,
            study,
            csv,
            parquet,
            schema,
            pending: Vec::with_capacity(PARQUET_BATCH),
            summary: Summary::new(study),
            next_case: 0,
        })
    }

    /// Adds rows (the next ones in case order); `false` once interrupted or a write failed.
    pub(super) fn push(&mut self, rows: Vec<CaseRow>) -> Result<bool> {
        for r in &rows {
            if r.case != self.next_case {
                bail!(
                    "case {} arrived where case {} was expected (rows out of order or missing)",
                    r.case,
                    self.next_case
                );
            }
            self.next_case += 1;
            self.summary.add(self.study, r);
        }
        if !self.csv.write(&csv_bytes(&rows, None)?) {
            return Ok(false);
        }
        let n = self.study.dispersions.len();
        for r in rows {
            self.pending.push(r);
            if self.pending.len() == PARQUET_BATCH {
                let b = batch(&self.schema, &self.pending, n)?;
                self.parquet
                    .write(&b)
                    .context("cannot write cases.parquet")?;
                self.pending.clear();
            }
        }
        Ok(!self.stage.stopped())
    }

    /// Closes the row files and writes the summary, the figures and the page into the staging
    /// folder; returns the summary and the names of the files written (the caller commits).
    pub(super) fn finish(mut self) -> Result<(Summary, Vec<String>)> {
        if self.next_case != self.study.total_cases() {
            bail!(
                "only {} of {} cases were written",
                self.next_case,
                self.study.total_cases()
            );
        }
        if !self.pending.is_empty() {
            let b = batch(&self.schema, &self.pending, self.study.dispersions.len())?;
            self.parquet
                .write(&b)
                .context("cannot write cases.parquet")?;
        }
        let sink = self
            .parquet
            .into_inner()
            .context("cannot finish cases.parquet")?;
        self.csv.finish()?;
        sink.0.finish()?;
        let mut summary = self.summary;
        summary.finish();
        let mut files = vec!["cases.csv".to_string(), "cases.parquet".to_string()];
        let json = serde_json::to_string_pretty(&summary)? + "\n";
        self.stage.write("summary.json", json.as_bytes())?;
        files.push("summary.json".into());
        let mut figures = Vec::new();
        for c in &summary.conditions {
            let (svg, png) = dfstab_report::plots::study::render(&summary, c)?;
            for (ext, bytes) in [("svg", svg.as_bytes()), ("png", &png[..])] {
                let name = format!("region-{}.{ext}", c.index);
                self.stage.write(&name, bytes)?;
                files.push(name);
            }
            figures.push(format!("region-{}", c.index));
        }
        self.stage.write(
            "index.html",
            dfstab_report::pages::study::page(self.study, &summary, &figures).as_bytes(),
        )?;
        files.push("index.html".into());
        Ok((summary, files))
    }
}

/// The staging folder of a study's output folder `out` (checked, before any work: a folder
/// holding anything but a study's files and its shards is refused).
pub(super) fn stage(out: &Path) -> Result<StagedDir> {
    Ok(StagedDir::create_for(
        out,
        "study",
        &is_study_file,
        Some(&shards_subfolder()),
    )?)
}

/// Writes `bytes` to `path` whole ([`OutFile`]).
pub(super) fn write_whole(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = OutFile::create(path)?;
    f.write(bytes);
    Ok(f.finish()?)
}

/// The runs of consecutive `a1` indices of a row of gain sets that are in the region.
fn region_runs(row: &[dfstab::study::run::GainSummary]) -> Vec<(usize, usize)> {
    let mut runs = Vec::new();
    let mut j = 0;
    while j < row.len() {
        if row[j].in_region {
            let k0 = j;
            while j + 1 < row.len() && row[j + 1].in_region {
                j += 1;
            }
            runs.push((k0, j));
        }
        j += 1;
    }
    runs
}

fn axis_name(s: &Summary) -> &'static str {
    match s.axis {
        dfstab::study::GainAxis::A0 => "a0",
        dfstab::study::GainAxis::Mu => "mu",
    }
}

/// The lines `study` and `merge` print.
fn summary_text(s: &Summary, files: &[PathBuf]) -> String {
    let mut t = format!(
        "study {}: {} cases ({} conditions x {} samples x {} gain sets)\n",
        s.study,
        s.total_cases,
        s.conditions.len(),
        s.samples,
        s.conditions.first().map_or(0, |c| c.gains.len())
    );
    let axis = axis_name(s);
    let nx = s.a1_values.len();
    for c in &s.conditions {
        t.push_str(&format!(
            "  {} (t = {} s): {} of {} gain sets cycle-free up to sigma = {} in every sample{}\n",
            c.name,
            c.time,
            c.gains_in_region,
            c.gains.len(),
            s.amplitude,
            if c.errors > 0 {
                format!(" ({} cases failed)", c.errors)
            } else {
                String::new()
            }
        ));
        for (i, v) in s.axis_values.iter().enumerate() {
            let runs: Vec<String> = region_runs(&c.gains[i * nx..(i + 1) * nx])
                .into_iter()
                .map(|(a, b)| {
                    if a == b {
                        fnum(s.a1_values[a])
                    } else {
                        format!("{}-{}", fnum(s.a1_values[a]), fnum(s.a1_values[b]))
                    }
                })
                .collect();
            t.push_str(&format!(
                "    {axis} = {}: a1 {}\n",
                fnum(*v),
                if runs.is_empty() {
                    "none".to_string()
                } else {
                    runs.join(", ")
                }
            ));
        }
    }
    t.push_str("wrote");
    for f in files {
        t.push_str(&format!(" {}", f.display()));
    }
    t.push('\n');
    t
}

/// `--format json` of `study` and `merge`: the files written, the counts and the region.
#[derive(Debug, Serialize)]
struct StudyJson<'a> {
    command: &'a str,
    study: &'a str,
    out: String,
    files: Vec<String>,
    total_cases: u64,
    conditions: usize,
    samples: u64,
    gain_sets: usize,
    amplitude: f64,
    axis: &'static str,
    axis_values: &'a [f64],
    a1_values: &'a [f64],
    region: Vec<ConditionJson<'a>>,
}

/// The region of one flight condition.
#[derive(Debug, Serialize)]
struct ConditionJson<'a> {
    index: usize,
    name: &'a str,
    time: f64,
    cases: u64,
    errors: u64,
    gain_sets: usize,
    gain_sets_in_region: usize,
    /// Per value of the second axis, the `a1` intervals `[first, last]` in the region.
    a1_in_region: Vec<Vec<[f64; 2]>>,
}

fn summary_json(command: &str, s: &Summary, out: &Path, files: &[PathBuf]) -> Result<String> {
    let nx = s.a1_values.len();
    let region = s
        .conditions
        .iter()
        .map(|c| ConditionJson {
            index: c.index,
            name: &c.name,
            time: c.time,
            cases: c.cases,
            errors: c.errors,
            gain_sets: c.gains.len(),
            gain_sets_in_region: c.gains_in_region,
            a1_in_region: (0..s.axis_values.len())
                .map(|i| {
                    region_runs(&c.gains[i * nx..(i + 1) * nx])
                        .into_iter()
                        .map(|(a, b)| [s.a1_values[a], s.a1_values[b]])
                        .collect()
                })
                .collect(),
        })
        .collect();
    crate::common::to_json(&StudyJson {
        command,
        study: &s.study,
        out: out.display().to_string(),
        files: files.iter().map(|f| f.display().to_string()).collect(),
        total_cases: s.total_cases,
        conditions: s.conditions.len(),
        samples: s.samples,
        gain_sets: s.conditions.first().map_or(0, |c| c.gains.len()),
        amplitude: s.amplitude,
        axis: axis_name(s),
        axis_values: &s.axis_values,
        a1_values: &s.a1_values,
        region,
    })
}

/// Prints what a finished study (or merge) wrote into `out`, in `format`.
pub(super) fn print_summary(
    command: &str,
    format: SummaryFormat,
    s: &Summary,
    out: &Path,
    names: &[String],
) -> Result<()> {
    let files: Vec<PathBuf> = names.iter().map(|n| out.join(n)).collect();
    let text = match format {
        SummaryFormat::Text => summary_text(s, &files),
        SummaryFormat::Json => summary_json(command, s, out, &files)?,
    };
    crate::common::print(&text)
}

pub(super) fn progress(total: u64, quiet: bool) -> indicatif::ProgressBar {
    let b = crate::progress::bar(total, "cases", quiet);
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{bar:30}] {pos}/{len} cases  {rate}  ETA {eta}  {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .with_key(
            "rate",
            |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = write!(w, "{:.0} cases/s", s.per_sec());
            },
        )
        .progress_chars("=> "),
    );
    b
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    // Stage 1: what was typed, the study file and the limits, before any work.
    let shard = shard_of(args.shard.as_deref())?;
    let (study, sources) = read_study(&args.file)?;
    let total = study.total_cases();
    let range = match shard {
        Some((k, n)) => study.shard(k, n)?,
        None => 0..total,
    };
    crate::limits::check(
        &format!(
            "study cases {} conditions x {} samples x {} gain sets{}",
            study.conditions.len(),
            study.samples(),
            study.gains.len(),
            shard
                .map(|(k, n)| format!(" (shard {k}/{n})"))
                .unwrap_or_default()
        ),
        (range.end - range.start) as u128,
        crate::limits::SLOW_POINTS,
    )?;
    if let Some((k, n)) = shard {
        let job = super::merge::ShardJob {
            out: &args.out,
            study: &study,
            sources,
            k,
            n,
            range,
        };
        return super::merge::run_shard(&job, args.quiet, args.format);
    }
    // Stage 2: the staging folder beside the target (an unwritable or refused place fails
    // here, before any work), the rows streamed into it, the summary and figures, the swap.
    let stage = stage(&args.out)?;
    let bar = progress(range.end - range.start, args.quiet);
    let mut fin = Final::create(&stage, &study)?;
    let mut err = None;
    run_cases(&study, range, CHUNK, &mut |rows| {
        let n = rows.len() as u64;
        match fin.push(rows) {
            Ok(go) => {
                bar.inc(n);
                Ok(go)
            }
            Err(e) => {
                err = Some(e);
                Ok(false)
            }
        }
    })?;
    bar.finish_and_clear();
    if let Some(e) = err {
        return Err(e);
    }
    if stage.stopped() {
        bail!("interrupted");
    }
    let (summary, files) = fin.finish()?;
    stage.commit()?;
    print_summary("study", args.format, &summary, &args.out, &files)
}
