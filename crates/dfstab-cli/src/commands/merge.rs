//! The shards of a study: `dfstab study --shard K/N` writes its share of the rows to
//! `DIR/shards/shard-K-of-N.csv` and then its manifest `shard-K-of-N.json` (the range, the row
//! count, the size and the SHA-256 of the rows, the study's sources and their SHA-256), each
//! atomically; `dfstab merge DIR` checks the manifests (one study, one `N`, none missing or
//! duplicated) and every rows file against its size and digest, and writes the files of an
//! unsharded run, byte for byte, into `DIR` (staged and swapped in whole, `shards/` kept).
//!
//! Regression (issue 22 item 14): `merge` checked only each shard's size, so a shard with one
//! digit changed merged silently; the digest names the shard that does not match.

use std::io::Read;
use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use dfstab::study::run::run_cases;
use dfstab::study::Study;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::study::{
    csv_bytes, hex, is_study_file, parse_record, print_summary, progress, shards_subfolder,
    write_whole, Final, Sources, SummaryFormat, CHUNK,
};
use crate::output::OutFile;

/// Arguments of `dfstab merge`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The study's output folder, with the shards in DIR/shards/.
    #[arg(value_name = "DIR")]
    dir: PathBuf,
    /// What to print on stdout: `text` (the summary) or `json` (as `dfstab study --format
    /// json`).
    #[arg(long, value_enum, default_value_t = SummaryFormat::Text)]
    format: SummaryFormat,
}

/// A shard's manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Manifest {
    format: String,
    shard: u64,
    of: u64,
    first: u64,
    end: u64,
    rows: u64,
    csv_bytes: u64,
    /// SHA-256 of the rows file, hex.
    csv_sha256: String,
    /// SHA-256 of the study's sources ([`Sources::digest`]), hex.
    digest: String,
    sources: Sources,
}

/// The manifests' format; version 1 (without `csv_sha256`) is refused by name.
const FORMAT: &str = "dfstab-study-shard-2";

fn shard_paths(dir: &Path, k: u64, n: u64) -> (PathBuf, PathBuf) {
    let s = dir.join("shards");
    (
        s.join(format!("shard-{k}-of-{n}.csv")),
        s.join(format!("shard-{k}-of-{n}.json")),
    )
}

fn read_manifest(path: &Path) -> Result<Manifest> {
    let text = crate::limits::read_input(path, "shard manifest")?;
    let invalid = || format!("shard manifest {} is not valid", path.display());
    let v: serde_json::Value = serde_json::from_str(&text).with_context(invalid)?;
    // The format first, so that a manifest of an older version is named as such.
    let format = v.get("format").and_then(|f| f.as_str()).unwrap_or("");
    if format != FORMAT {
        bail!(
            "shard manifest {}: unknown format `{format}` (expected `{FORMAT}`; rerun the shard)",
            path.display(),
        );
    }
    serde_json::from_value(v).with_context(invalid)
}

/// The size and SHA-256 (hex) of the file at `path`.
fn file_digest(path: &Path) -> std::io::Result<(u64, String)> {
    let mut f = std::fs::File::open(path)?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    let mut len = 0u64;
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
        len += n as u64;
    }
    Ok((len, hex(&h.finalize())))
}

/// Whether the rows file of manifest `m` is as it recorded (size, then digest).
fn rows_intact(csv: &Path, m: &Manifest) -> bool {
    std::fs::metadata(csv).is_ok_and(|md| md.len() == m.csv_bytes)
        && file_digest(csv).is_ok_and(|(len, d)| len == m.csv_bytes && d == m.csv_sha256)
}

/// Whether shard `k/n` is complete for this study (manifest and rows as recorded).
fn shard_complete(dir: &Path, k: u64, n: u64, digest: &str, range: &Range<u64>) -> bool {
    let (csv, man) = shard_paths(dir, k, n);
    let Ok(m) = read_manifest(&man) else {
        return false;
    };
    m.digest == digest
        && m.shard == k
        && m.of == n
        && m.first == range.start
        && m.end == range.end
        && rows_intact(&csv, &m)
}

/// One shard to run.
pub(super) struct ShardJob<'a> {
    /// The study's output folder.
    pub(super) out: &'a Path,
    /// The study.
    pub(super) study: &'a Study,
    /// Its sources.
    pub(super) sources: Sources,
    /// Shard `k` of `n`.
    pub(super) k: u64,
    /// Number of shards.
    pub(super) n: u64,
    /// Its cases.
    pub(super) range: Range<u64>,
}

/// `--format json` of a shard.
#[derive(Debug, Serialize)]
struct ShardJson<'a> {
    command: &'a str,
    shard: u64,
    of: u64,
    first: u64,
    end: u64,
    total_cases: u64,
    skipped: bool,
    files: Vec<String>,
}

/// Runs one shard (`study --shard K/N`) into `DIR/shards/`.
pub(super) fn run_shard(job: &ShardJob<'_>, quiet: bool, format: SummaryFormat) -> Result<()> {
    let (k, n, range) = (job.k, job.n, &job.range);
    // The folder checked as an unsharded run checks it: only a study's files and its shards.
    dfstab_report::output::check_output_dir(
        job.out,
        "study",
        &is_study_file,
        Some(&shards_subfolder()),
    )?;
    let digest = job.sources.digest();
    let (csv_path, man_path) = shard_paths(job.out, k, n);
    let total = job.study.total_cases();
    let report = |skipped: bool| -> Result<()> {
        let text = match format {
            SummaryFormat::Json => crate::common::to_json(&ShardJson {
                command: "study",
                shard: k,
                of: n,
                first: range.start,
                end: range.end,
                total_cases: total,
                skipped,
                files: vec![
                    csv_path.display().to_string(),
                    man_path.display().to_string(),
                ],
            })?,
            SummaryFormat::Text if skipped => format!(
                "shard {k}/{n}: complete in {}, skipped\n",
                csv_path.display()
            ),
            SummaryFormat::Text => format!(
                "shard {k}/{n}: cases {}..{} of {total} written to {}\n",
                range.start,
                range.end,
                csv_path.display()
            ),
        };
        crate::common::print(&text)
    };
    if shard_complete(job.out, k, n, &digest, range) {
        return report(true);
    }
    let sdir = job.out.join("shards");
    std::fs::create_dir_all(&sdir).with_context(|| format!("cannot create {}", sdir.display()))?;
    let mut out = OutFile::create(&csv_path)?;
    let bar = progress(range.end - range.start, quiet);
    let (mut bytes, mut rows_n) = (0u64, 0u64);
    let mut hash = Sha256::new();
    let mut err = None;
    run_cases(job.study, range.clone(), CHUNK, &mut |rows| {
        let m = rows.len() as u64;
        match csv_bytes(&rows, None) {
            Ok(b) => {
                bytes += b.len() as u64;
                rows_n += m;
                hash.update(&b);
                bar.inc(m);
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
        csv_sha256: hex(&hash.finalize()),
        digest,
        sources: job.sources.clone(),
    };
    write_whole(
        &man_path,
        (serde_json::to_string_pretty(&m)? + "\n").as_bytes(),
    )?;
    report(false)
}

/// `dfstab merge DIR`: checks the shards' manifests (one study, one N, none missing or
/// duplicated, every rows file of its recorded size and digest) and writes the files of an
/// unsharded run.
pub fn run(args: &Args) -> Result<()> {
    let sdir = args.dir.join("shards");
    let entries =
        std::fs::read_dir(&sdir).with_context(|| format!("cannot read {}", sdir.display()))?;
    let mut manifests: Vec<(PathBuf, Manifest)> = Vec::new();
    for e in entries {
        let p = e
            .with_context(|| format!("cannot read {}", sdir.display()))?
            .path();
        let hidden = p
            .file_name()
            .is_some_and(|f| f.to_string_lossy().starts_with('.'));
        if !hidden && p.extension().is_some_and(|x| x == "json") {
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
    if manifests[0].1.sources.digest() != d0 {
        bail!(
            "shard manifest {}: its sources do not match their digest (rerun the shard)",
            manifests[0].0.display()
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
        if !rows_intact(&csv, m) {
            bail!(
                "shard {}/{n}: rows file {} does not match the SHA-256 its manifest records \
                 (changed after it was written; rerun the shard)",
                m.shard,
                csv.display()
            );
        }
    }
    let stage = super::study::stage(&args.dir)?;
    let mut fin = Final::create(&stage, &study)?;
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
    stage.commit()?;
    print_summary("merge", args.format, &summary, &args.dir, &files)
}
