//! `dfstab study FILE --out DIR [--shard K/N]`: a trade study over flight conditions, dispersions
//! and a gain grid ([`dfstab::study`]), in parallel, with tidy output streamed to `DIR`.
//!
//! Unsharded, it writes `DIR/cases.csv`, `DIR/cases.parquet` (one row per case), `DIR/summary.json`,
//! `DIR/region-I.svg` and `.png` per flight condition and `DIR/index.html`, each file atomically.
//! With `--shard K/N` (or a Slurm array task: `K = SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN + 1`,
//! `N = SLURM_ARRAY_TASK_COUNT`) it writes its share of the rows to `DIR/shards/shard-K-of-N.csv`
//! and then a manifest `shard-K-of-N.json` (range, row count, size and the study's sources with
//! their digest); a shard whose manifest and rows are complete is skipped. `dfstab merge DIR`
//! ([`merge`]) checks the manifests and writes the same files an unsharded run writes, byte for
//! byte: both stream the same rows through [`Final`].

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
use serde::{Deserialize, Serialize};

use crate::output::OutFile;

/// Arguments of `dfstab study`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The study file (TOML; see examples/studies/).
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Run shard K of N (1 <= K <= N) into DIR/shards/; default: from SLURM_ARRAY_TASK_ID,
    /// SLURM_ARRAY_TASK_COUNT and SLURM_ARRAY_TASK_MIN when set, else the whole study.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Arguments of `dfstab merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The study's output folder, with the shards in DIR/shards/.
    #[arg(value_name = "DIR")]
    dir: PathBuf,
}

/// Cases evaluated per parallel chunk (rows are streamed out chunk by chunk).
const CHUNK: u64 = 256;
/// Rows per Parquet write (fixed, so that the file does not depend on how rows arrive).
const PARQUET_BATCH: usize = 4096;
/// Rows per Parquet row group.
const ROW_GROUP: usize = 16384;

/// The texts a study was read from (the study file and every file it names), so that `merge`
/// can rebuild it and check that every shard ran the same study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Sources {
    study: String,
    files: BTreeMap<String, String>,
}

impl Sources {
    fn digest(&self) -> String {
        // FNV-1a, 64 bits, over the study text and each named file (name, then text).
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |b: &[u8]| {
            for x in b.iter().chain(&[0xffu8]) {
                h ^= *x as u64;
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        eat(self.study.as_bytes());
        for (k, v) in &self.files {
            eat(k.as_bytes());
            eat(v.as_bytes());
        }
        format!("{h:016x}")
    }

    fn study(&self) -> Result<Study> {
        let files = self.files.clone();
        Ok(Study::parse(&self.study, &|p: &str| {
            files
                .get(p)
                .cloned()
                .ok_or_else(|| dfstab::Error::InputFile {
                    what: "study file",
                    line: None,
                    detail: format!("file `{p}` is not among the shard's recorded sources"),
                })
        })?)
    }
}

/// Reads the study file and the files it names (relative to the study file's folder).
fn read_study(path: &Path) -> Result<(Study, Sources)> {
    let text = crate::limits::read_input(path, "study file")?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let files = std::cell::RefCell::new(BTreeMap::new());
    let io_error = std::cell::RefCell::new(None);
    let study = Study::parse(&text, &|p: &str| {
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
    })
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
fn shard_of(arg: Option<&str>) -> Result<Option<(u64, u64)>> {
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
            "error",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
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
        r.error.clone().unwrap_or_default(),
    ]);
    v
}

fn parse_record(rec: &csv::StringRecord, n_values: usize) -> Result<CaseRow> {
    let want = 16 + n_values;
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
        error: os(k + 9),
    })
}

fn csv_bytes(rows: &[CaseRow], header: Option<&[String]>) -> Result<Vec<u8>> {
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
        Field::new("error", DataType::Utf8, true),
    ]);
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
        strs(&|r| r.error.clone()),
    ]);
    Ok(RecordBatch::try_new(schema.clone(), cols)?)
}

/// The files of a finished study, written from rows streamed in case order (by the unsharded run
/// and by `merge` alike, so that both give the same bytes).
struct Final<'a> {
    dir: PathBuf,
    study: &'a Study,
    csv: OutFile,
    parquet: parquet::arrow::ArrowWriter<Sink>,
    schema: Arc<Schema>,
    pending: Vec<CaseRow>,
    summary: Summary,
    next_case: u64,
}

impl<'a> Final<'a> {
    fn create(dir: &Path, study: &'a Study) -> Result<Self> {
        let mut csv = OutFile::create(&dir.join("cases.csv"))?;
        csv.write(&csv_bytes(&[], Some(&header(study)))?);
        let schema = schema(study);
        let props = parquet::file::properties::WriterProperties::builder()
            .set_max_row_group_row_count(Some(ROW_GROUP))
            .build();
        let sink = Sink(OutFile::create(&dir.join("cases.parquet"))?);
        let parquet = parquet::arrow::ArrowWriter::try_new(sink, schema.clone(), Some(props))
            .context("cannot start cases.parquet")?;
        Ok(Final {
            dir: dir.to_path_buf(),
            study,
            csv,
            parquet,
            schema,
            pending: Vec::with_capacity(PARQUET_BATCH),
            summary: Summary::new(study),
            next_case: 0,
        })
    }

    fn push(&mut self, rows: Vec<CaseRow>) -> Result<bool> {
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
        Ok(!crate::output::interrupted())
    }

    /// Closes the row files and writes the summary, the figures and the page; returns the summary
    /// and the files written.
    fn finish(mut self) -> Result<(Summary, Vec<PathBuf>)> {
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
        let mut files = vec![self.dir.join("cases.csv"), self.dir.join("cases.parquet")];
        let json = serde_json::to_string_pretty(&summary)? + "\n";
        let p = self.dir.join("summary.json");
        write_whole(&p, json.as_bytes())?;
        files.push(p);
        let mut figures = Vec::new();
        for c in &summary.conditions {
            let (svg, png) = dfstab_report::plots::study::render(&summary, c)?;
            for (ext, bytes) in [("svg", svg.as_bytes()), ("png", &png[..])] {
                let p = self.dir.join(format!("region-{}.{ext}", c.index));
                write_whole(&p, bytes)?;
                files.push(p);
            }
            figures.push(format!("region-{}", c.index));
        }
        let p = self.dir.join("index.html");
        write_whole(
            &p,
            dfstab_report::pages::study::page(&summary, &figures).as_bytes(),
        )?;
        files.push(p);
        Ok((summary, files))
    }
}

fn write_whole(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = OutFile::create(path)?;
    f.write(bytes);
    Ok(f.finish()?)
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
    let axis = match s.axis {
        dfstab::study::GainAxis::A0 => "a0",
        dfstab::study::GainAxis::Mu => "mu",
    };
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
            // Runs of consecutive a1 values in the region.
            let row = &c.gains[i * nx..(i + 1) * nx];
            let mut runs = Vec::new();
            let mut j = 0;
            while j < nx {
                if row[j].in_region {
                    let k0 = j;
                    while j + 1 < nx && row[j + 1].in_region {
                        j += 1;
                    }
                    runs.push(if k0 == j {
                        fnum(s.a1_values[k0])
                    } else {
                        format!("{}-{}", fnum(s.a1_values[k0]), fnum(s.a1_values[j]))
                    });
                }
                j += 1;
            }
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

// ---------------------------------------------------------------------------------------------
// Shards

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Manifest {
    format: String,
    shard: u64,
    of: u64,
    first: u64,
    end: u64,
    rows: u64,
    csv_bytes: u64,
    digest: String,
    sources: Sources,
}

const FORMAT: &str = "dfstab-study-shard-1";

fn shard_paths(dir: &Path, k: u64, n: u64) -> (PathBuf, PathBuf) {
    let s = dir.join("shards");
    (
        s.join(format!("shard-{k}-of-{n}.csv")),
        s.join(format!("shard-{k}-of-{n}.json")),
    )
}

fn read_manifest(path: &Path) -> Result<Manifest> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read shard manifest {}", path.display()))?;
    let m: Manifest = serde_json::from_str(&text)
        .with_context(|| format!("shard manifest {} is not valid", path.display()))?;
    if m.format != FORMAT {
        bail!(
            "shard manifest {}: unknown format `{}`",
            path.display(),
            m.format
        );
    }
    Ok(m)
}

/// Whether shard `k/n` is complete for this study (manifest and rows as recorded).
fn shard_complete(dir: &Path, k: u64, n: u64, digest: &str, range: &std::ops::Range<u64>) -> bool {
    let (csv, man) = shard_paths(dir, k, n);
    let Ok(m) = read_manifest(&man) else {
        return false;
    };
    m.digest == digest
        && m.shard == k
        && m.of == n
        && m.first == range.start
        && m.end == range.end
        && std::fs::metadata(&csv).is_ok_and(|md| md.len() == m.csv_bytes)
}

fn progress(total: u64, quiet: bool) -> indicatif::ProgressBar {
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
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let bar = progress(range.end - range.start, args.quiet);
    match shard {
        None => {
            let mut fin = Final::create(&args.out, &study)?;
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
            if crate::output::interrupted() {
                bail!("interrupted");
            }
            let (summary, files) = fin.finish()?;
            crate::common::print(&summary_text(&summary, &files))
        }
        Some((k, n)) => {
            let digest = sources.digest();
            let (csv_path, man_path) = shard_paths(&args.out, k, n);
            if shard_complete(&args.out, k, n, &digest, &range) {
                return crate::common::print(&format!(
                    "shard {k}/{n}: complete in {}, skipped\n",
                    csv_path.display()
                ));
            }
            std::fs::create_dir_all(args.out.join("shards"))
                .with_context(|| format!("cannot create {}", args.out.join("shards").display()))?;
            let mut out = OutFile::create(&csv_path)?;
            let mut bytes = 0u64;
            let mut rows_n = 0u64;
            let mut err = None;
            run_cases(&study, range.clone(), CHUNK, &mut |rows| {
                let n = rows.len() as u64;
                match csv_bytes(&rows, None) {
                    Ok(b) => {
                        bytes += b.len() as u64;
                        rows_n += n;
                        bar.inc(n);
                        Ok(out.write(&b))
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
            if rows_n != range.end - range.start {
                bail!("shard {k}/{n} interrupted after {rows_n} cases");
            }
            out.finish()?;
            let m = Manifest {
                format: FORMAT.into(),
                shard: k,
                of: n,
                first: range.start,
                end: range.end,
                rows: rows_n,
                csv_bytes: bytes,
                digest,
                sources,
            };
            write_whole(
                &man_path,
                (serde_json::to_string_pretty(&m)? + "\n").as_bytes(),
            )?;
            crate::common::print(&format!(
                "shard {k}/{n}: cases {}..{} of {total} written to {}\n",
                range.start,
                range.end,
                csv_path.display()
            ))
        }
    }
}

/// `dfstab merge DIR`: checks the shards' manifests (one study, one N, none missing or
/// duplicated, every row file complete) and writes the files of an unsharded run.
pub fn merge(args: &MergeArgs) -> Result<()> {
    let sdir = args.dir.join("shards");
    let entries =
        std::fs::read_dir(&sdir).with_context(|| format!("cannot read {}", sdir.display()))?;
    let mut manifests: Vec<(PathBuf, Manifest)> = Vec::new();
    for e in entries {
        let p = e
            .with_context(|| format!("cannot read {}", sdir.display()))?
            .path();
        if p.extension().is_some_and(|x| x == "json") {
            let m = read_manifest(&p)?;
            manifests.push((p, m));
        }
    }
    if manifests.is_empty() {
        bail!(
            "no shard manifests (shard-K-of-N.json) in {}",
            sdir.display()
        );
    }
    manifests.sort_by(|a, b| (a.1.shard, &a.0).cmp(&(b.1.shard, &b.0)));
    let (d0, n) = (manifests[0].1.digest.clone(), manifests[0].1.of);
    if let Some((p, m)) = manifests.iter().find(|(_, m)| m.digest != d0) {
        bail!(
            "shards of different studies in {}: {} has digest {} where {} has {d0}",
            sdir.display(),
            p.display(),
            m.digest,
            manifests[0].0.display()
        );
    }
    if let Some((p, m)) = manifests.iter().find(|(_, m)| m.of != n) {
        bail!(
            "shards of different splits in {}: {} is shard {}/{} where others are of {n}",
            sdir.display(),
            p.display(),
            m.shard,
            m.of
        );
    }
    let mut dup = Vec::new();
    for w in manifests.windows(2) {
        if w[0].1.shard == w[1].1.shard && !dup.contains(&w[0].1.shard) {
            dup.push(w[0].1.shard);
        }
    }
    if !dup.is_empty() {
        bail!(
            "duplicated shard(s) {} of {n} in {} (one manifest each is expected)",
            dup.iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            sdir.display()
        );
    }
    let missing: Vec<u64> = (1..=n)
        .filter(|k| !manifests.iter().any(|(_, m)| m.shard == *k))
        .collect();
    if !missing.is_empty() {
        bail!(
            "missing shard(s) {} of {n} in {} (rerun them with --shard K/{n}, or resubmit the array)",
            missing.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(", "),
            sdir.display()
        );
    }
    let study = manifests[0].1.sources.study()?;
    for (p, m) in &manifests {
        let r = study.shard(m.shard, n)?;
        if (m.first, m.end) != (r.start, r.end) || m.rows != r.end - r.start {
            bail!(
                "shard manifest {} does not match the study's split",
                p.display()
            );
        }
        let (csv, _) = shard_paths(&args.dir, m.shard, n);
        let len = std::fs::metadata(&csv).map(|md| md.len()).ok();
        if len != Some(m.csv_bytes) {
            bail!(
                "shard {}/{n}: rows file {} is missing or incomplete (rerun the shard)",
                m.shard,
                csv.display()
            );
        }
    }
    let mut fin = Final::create(&args.dir, &study)?;
    let nv = study.dispersions.len();
    for (_, m) in &manifests {
        let (csv_path, _) = shard_paths(&args.dir, m.shard, n);
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_path(&csv_path)
            .with_context(|| format!("cannot read {}", csv_path.display()))?;
        let mut buf = Vec::with_capacity(CHUNK as usize);
        for (i, rec) in rdr.records().enumerate() {
            let rec = rec.with_context(|| format!("{} row {}", csv_path.display(), i + 1))?;
            buf.push(
                parse_record(&rec, nv)
                    .with_context(|| format!("{} row {}", csv_path.display(), i + 1))?,
            );
            if buf.len() == CHUNK as usize && !fin.push(std::mem::take(&mut buf))? {
                bail!("interrupted");
            }
        }
        if !buf.is_empty() && !fin.push(buf)? {
            bail!("interrupted");
        }
    }
    let (summary, files) = fin.finish()?;
    crate::common::print(&summary_text(&summary, &files))
}
