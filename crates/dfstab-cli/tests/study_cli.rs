//! `dfstab study` and `dfstab merge` (issue 13; issue 22 items 12, 14; `--format json` of study,
//! merge and report, issue 25): sharded and unsharded runs give the same bytes on
//! 1 and 2 threads, missing and duplicated shards are named, a resubmission redoes only the
//! missing shards, the Slurm array variables choose the shard, and the Parquet file reads back
//! with the CSV's values.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn study_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/studies/small.toml")
}

fn dfstab(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dfstab"));
    c.args(args);
    for v in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
    ] {
        c.env_remove(v);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run dfstab")
}

fn ok(args: &[&str], env: &[(&str, &str)]) -> String {
    let out = dfstab(args, env);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

const FILES: [&str; 8] = [
    "cases.csv",
    "cases.parquet",
    "summary.json",
    "region-0.svg",
    "region-0.png",
    "region-1.svg",
    "region-1.png",
    "index.html",
];

fn assert_same(a: &Path, b: &Path) {
    for f in FILES {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(
            x == y,
            "{f} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

fn run_unsharded(dir: &Path, threads: &str) {
    let s = study_file();
    ok(
        &[
            "study",
            s.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--quiet",
        ],
        &[("RAYON_NUM_THREADS", threads)],
    );
}

fn run_shards(dir: &Path, n: u64, threads: &str) {
    let s = study_file();
    for k in 1..=n {
        ok(
            &[
                "study",
                s.to_str().unwrap(),
                "--out",
                dir.to_str().unwrap(),
                "--shard",
                &format!("{k}/{n}"),
                "--quiet",
            ],
            &[("RAYON_NUM_THREADS", threads)],
        );
    }
}

#[test]
fn sharded_and_unsharded_runs_are_byte_identical_on_1_and_2_threads() {
    let t = tempfile::tempdir().unwrap();
    let base = t.path().join("whole-1");
    run_unsharded(&base, "1");
    let whole2 = t.path().join("whole-2");
    run_unsharded(&whole2, "2");
    assert_same(&base, &whole2);
    for (n, threads) in [(3u64, "1"), (4, "2"), (60, "2"), (7, "1")] {
        let d = t.path().join(format!("sharded-{n}-{threads}"));
        run_shards(&d, n, threads);
        let out = ok(&["merge", d.to_str().unwrap()], &[]);
        assert!(out.contains("60 cases"), "{out}");
        assert_same(&base, &d);
    }
    // The CSV has one row per case, in case order, under one header.
    let csv = std::fs::read_to_string(base.join("cases.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 61);
    assert!(
        lines[0].starts_with("case,condition,time,sample,a0,a1,pitch_stiffness,control_moment,")
    );
    for (i, l) in lines[1..].iter().enumerate() {
        assert!(l.starts_with(&format!("{i},")), "{l}");
    }
}

#[test]
fn missing_and_duplicated_shards_are_named() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("out");
    run_shards(&d, 4, "2");
    let shards = d.join("shards");
    // Missing: shards 2 and 4.
    for k in [2, 4] {
        std::fs::rename(
            shards.join(format!("shard-{k}-of-4.json")),
            t.path().join(format!("m{k}.json")),
        )
        .unwrap();
    }
    let out = dfstab(&["merge", d.to_str().unwrap()], &[]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("missing shard(s) 2, 4 of 4"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(!d.join("cases.csv").exists());
    for k in [2, 4] {
        std::fs::rename(
            t.path().join(format!("m{k}.json")),
            shards.join(format!("shard-{k}-of-4.json")),
        )
        .unwrap();
    }
    // Duplicated: a second manifest claiming shard 3.
    std::fs::copy(
        shards.join("shard-3-of-4.json"),
        shards.join("shard-3-of-4 (copy).json"),
    )
    .unwrap();
    let out = dfstab(&["merge", d.to_str().unwrap()], &[]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("duplicated shard(s) 3 of 4"), "{err}");
    std::fs::remove_file(shards.join("shard-3-of-4 (copy).json")).unwrap();
    // A truncated rows file is refused too.
    let p = shards.join("shard-1-of-4.csv");
    let text = std::fs::read(&p).unwrap();
    std::fs::write(&p, &text[..text.len() / 2]).unwrap();
    let out = dfstab(&["merge", d.to_str().unwrap()], &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("shard 1/4"));
}

#[test]
fn a_resubmitted_array_redoes_only_the_missing_shards() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("out");
    run_shards(&d, 3, "2");
    let shards = d.join("shards");
    let stamp = |k: u64| {
        std::fs::metadata(shards.join(format!("shard-{k}-of-3.csv")))
            .unwrap()
            .modified()
            .unwrap()
    };
    let (t1, t3) = (stamp(1), stamp(3));
    // Shard 2 "failed": its rows are there but its manifest is not (it is written last).
    std::fs::remove_file(shards.join("shard-2-of-3.json")).unwrap();
    let s = study_file();
    let mut said = Vec::new();
    for k in 1..=3 {
        said.push(ok(
            &[
                "study",
                s.to_str().unwrap(),
                "--out",
                d.to_str().unwrap(),
                "--quiet",
            ],
            &[
                ("SLURM_ARRAY_TASK_ID", &(k + 9).to_string()),
                ("SLURM_ARRAY_TASK_MIN", "10"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ],
        ));
    }
    assert!(
        said[0].contains("shard 1/3: complete") && said[0].contains("skipped"),
        "{}",
        said[0]
    );
    assert!(said[1].contains("shard 2/3: cases"), "{}", said[1]);
    assert!(said[2].contains("shard 3/3: complete"), "{}", said[2]);
    assert_eq!(
        (stamp(1), stamp(3)),
        (t1, t3),
        "complete shards were rewritten"
    );
    ok(&["merge", d.to_str().unwrap()], &[]);
    let whole = t.path().join("whole");
    run_unsharded(&whole, "2");
    assert_same(&whole, &d);
}

#[test]
fn slurm_variables_that_do_not_fit_are_refused() {
    let t = tempfile::tempdir().unwrap();
    let s = study_file();
    let d = t.path().join("out");
    let out = dfstab(
        &["study", s.to_str().unwrap(), "--out", d.to_str().unwrap()],
        &[
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("SLURM_ARRAY_TASK_COUNT"), "{err}");
    let out = dfstab(
        &["study", s.to_str().unwrap(), "--out", d.to_str().unwrap()],
        &[("SLURM_ARRAY_TASK_ID", "1")],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(!d.exists());
}

#[test]
fn parquet_reads_back_with_the_csv_values() {
    use arrow_array::{Array, BooleanArray, Float64Array, StringArray, UInt32Array, UInt64Array};
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("out");
    run_unsharded(&d, "2");
    let mut rdr = csv::Reader::from_path(d.join("cases.csv")).unwrap();
    let header: Vec<String> = rdr.headers().unwrap().iter().map(str::to_string).collect();
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    let f = std::fs::File::open(d.join("cases.parquet")).unwrap();
    let reader = ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap();
    let mut n = 0usize;
    let mut checked = 0usize;
    for batch in reader {
        let batch = batch.unwrap();
        let names: Vec<String> = batch
            .schema()
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect();
        assert_eq!(names, header);
        for i in 0..batch.num_rows() {
            let row = &rows[n + i];
            for (j, col) in batch.columns().iter().enumerate() {
                let cell = &row[j];
                let any = col.as_any();
                if col.is_null(i) {
                    assert_eq!(cell, "", "row {} column {}", n + i, header[j]);
                    checked += 1;
                    continue;
                }
                if let Some(a) = any.downcast_ref::<Float64Array>() {
                    let want: f64 = cell.parse().unwrap();
                    assert_eq!(
                        a.value(i).to_bits(),
                        want.to_bits(),
                        "{} {}",
                        header[j],
                        cell
                    );
                } else if let Some(a) = any.downcast_ref::<UInt64Array>() {
                    assert_eq!(a.value(i).to_string(), cell);
                } else if let Some(a) = any.downcast_ref::<UInt32Array>() {
                    assert_eq!(a.value(i).to_string(), cell);
                } else if let Some(a) = any.downcast_ref::<BooleanArray>() {
                    assert_eq!(a.value(i).to_string(), cell);
                } else if let Some(a) = any.downcast_ref::<StringArray>() {
                    assert_eq!(a.value(i), cell);
                } else {
                    panic!("unexpected column type {:?}", col.data_type());
                }
                checked += 1;
            }
        }
        n += batch.num_rows();
    }
    assert_eq!(n, rows.len());
    assert_eq!(checked, n * header.len());
    // The summary reads back and counts every case.
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["cases"], 60);
    assert_eq!(s["conditions"].as_array().unwrap().len(), 2);
}

/// Every file below `dir` by relative path, with its bytes.
fn tree(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

/// Issue 22 item 14: `merge` checked only each shard's size, so a shard with one digit changed
/// merged silently into a study with a wrong row. The manifest records the rows' SHA-256; a
/// changed shard of the same size is refused, naming it, and the folder is left as it was.
#[test]
fn a_shard_with_one_digit_changed_is_refused_by_merge() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("out");
    run_shards(&d, 3, "2");
    let csv = d.join("shards/shard-2-of-3.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    // One digit of the first row's a1 (the sixth field), same length.
    let first = text.lines().next().unwrap();
    let fields: Vec<&str> = first.split(',').collect();
    let a1 = fields[5];
    // The first digit, one up (9 becomes 1: never a leading 0).
    let first_digit = a1.chars().next().unwrap().to_digit(10).unwrap();
    let changed_a1 = format!(
        "{}{}",
        if first_digit == 9 { 1 } else { first_digit + 1 },
        &a1[1..]
    );
    assert_ne!(a1, changed_a1, "{first}");
    let mut f2 = fields.clone();
    f2[5] = &changed_a1;
    let changed = text.replacen(first, &f2.join(","), 1);
    assert_eq!(changed.len(), text.len());
    std::fs::write(&csv, &changed).unwrap();
    let before = tree(&d);
    let out = dfstab(&["merge", d.to_str().unwrap()], &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("shard 2/3") && err.contains("SHA-256") && err.lines().count() == 1,
        "{err}"
    );
    assert!(out.stdout.is_empty());
    assert!(tree(&d) == before, "merge changed the folder");
    // Put back, it merges; the shard run itself skips only an intact shard.
    std::fs::write(&csv, &text).unwrap();
    ok(&["merge", d.to_str().unwrap()], &[]);
    std::fs::write(&csv, &changed).unwrap();
    let s = study_file();
    let again = ok(
        &[
            "study",
            s.to_str().unwrap(),
            "--out",
            d.to_str().unwrap(),
            "--shard",
            "2/3",
            "--quiet",
        ],
        &[],
    );
    assert!(!again.contains("skipped"), "{again}");
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), text);
}

/// Issue 22 item 12: `study --out` wrote its files into any folder (a user's `index.html` was
/// replaced; `--out /` wrote eight files into `/`). A folder holding anything but a study's
/// files is refused before any work, sharded or not; a previous study (with its shards) is
/// replaced whole and its shards are kept.
#[test]
fn a_folder_of_other_files_is_refused_and_a_previous_study_is_replaced_whole() {
    let t = tempfile::tempdir().unwrap();
    let s = study_file();
    let s = s.to_str().unwrap();
    let user = t.path().join("mine");
    std::fs::create_dir(&user).unwrap();
    std::fs::write(user.join("index.html"), "the user's page").unwrap();
    std::fs::write(user.join("thesis.tex"), "the user's thesis").unwrap();
    let before = tree(&user);
    let u = user.to_str().unwrap();
    for args in [
        vec!["study", s, "--out", u, "--quiet"],
        vec!["study", s, "--out", u, "--quiet", "--shard", "1/2"],
        vec!["merge", u],
    ] {
        let out = dfstab(&args, &[]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("thesis.tex") || err.contains("shards"),
            "{args:?}: {err}"
        );
        assert!(tree(&user) == before, "{args:?} changed the folder");
    }
    assert_eq!(std::fs::read_dir(t.path()).unwrap().count(), 1);
    // A previous sharded study: an unsharded run replaces the files and keeps the shards.
    let d = t.path().join("study");
    run_shards(&d, 2, "2");
    ok(&["merge", d.to_str().unwrap()], &[]);
    let shards_before: Vec<_> = tree(&d)
        .into_iter()
        .filter(|(k, _)| k.starts_with("shards/"))
        .collect();
    assert_eq!(shards_before.len(), 4);
    std::fs::write(d.join("summary.json"), "stale").unwrap();
    run_unsharded(&d, "2");
    let after = tree(&d);
    assert_ne!(after["summary.json"], b"stale");
    for (k, v) in &shards_before {
        assert!(after.get(k) == Some(v), "{k} not kept");
    }
    ok(&["merge", d.to_str().unwrap()], &[]);
    let names: Vec<String> = std::fs::read_dir(t.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "nothing beside the folders: {names:?}");
}

/// `study --format json` and `merge --format json` (issue 25): one JSON document naming the
/// files written (each exists), the counts, and per flight condition the `a1` intervals in the
/// region, which agree with `summary.json`'s gain sets.
#[test]
fn study_and_merge_print_a_json_summary() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("j");
    let s = study_file();
    let out = ok(
        &[
            "study",
            s.to_str().unwrap(),
            "--out",
            d.to_str().unwrap(),
            "--quiet",
            "--format",
            "json",
        ],
        &[],
    );
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["command"], "study");
    assert_eq!(v["total_cases"], 60);
    let files = v["files"].as_array().unwrap();
    assert_eq!(files.len(), FILES.len());
    for f in files {
        assert!(Path::new(f.as_str().unwrap()).is_file(), "{f}");
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("summary.json")).unwrap()).unwrap();
    let a1: Vec<f64> = serde_json::from_value(v["a1_values"].clone()).unwrap();
    for (c, sc) in v["region"]
        .as_array()
        .unwrap()
        .iter()
        .zip(summary["conditions"].as_array().unwrap())
    {
        assert_eq!(c["gain_sets_in_region"], sc["gains_in_region"]);
        // The intervals, expanded back to gain sets, are the summary's in-region sets.
        let mut from_json = Vec::new();
        for (i, row) in c["a1_in_region"].as_array().unwrap().iter().enumerate() {
            for iv in row.as_array().unwrap() {
                let (lo, hi) = (iv[0].as_f64().unwrap(), iv[1].as_f64().unwrap());
                for (j, x) in a1.iter().enumerate() {
                    if *x >= lo && *x <= hi {
                        from_json.push(i * a1.len() + j);
                    }
                }
            }
        }
        let from_summary: Vec<usize> = sc["gains"]
            .as_array()
            .unwrap()
            .iter()
            .enumerate()
            .filter(|(_, g)| g["in_region"] == true)
            .map(|(k, _)| k)
            .collect();
        assert_eq!(from_json, from_summary);
    }
    // A shard, then merge, in JSON too.
    let m = t.path().join("m");
    let shard = ok(
        &[
            "study",
            s.to_str().unwrap(),
            "--out",
            m.to_str().unwrap(),
            "--shard",
            "1/1",
            "--quiet",
            "--format",
            "json",
        ],
        &[],
    );
    let sv: serde_json::Value = serde_json::from_str(&shard).unwrap();
    assert_eq!(
        (sv["first"].as_u64(), sv["end"].as_u64()),
        (Some(0), Some(60))
    );
    assert_eq!(sv["skipped"], false);
    let merged = ok(&["merge", m.to_str().unwrap(), "--format", "json"], &[]);
    let mv: serde_json::Value = serde_json::from_str(&merged).unwrap();
    assert_eq!(mv["command"], "merge");
    assert_eq!(mv["region"], v["region"]);
}

/// Issue 25: `study --help` said only "see examples/studies/"; it documents the study file
/// (every table) and names the README section, and `--format`.
#[test]
fn study_help_documents_the_file_format() {
    let help = ok(&["study", "--help"], &[]);
    for word in [
        "[engine]",
        "[gains]",
        "[analyses]",
        "[[condition]]",
        "[dispersions]",
        "[[dispersion]]",
        "Trade studies: physical data, flight conditions",
        "--format",
        "shards/",
    ] {
        assert!(help.contains(word), "`{word}` missing from study --help");
    }
}

/// `report --format json` (issue 25: the README said every command takes `--format`; `report`
/// did not): one document, printed with `--quiet` too, naming the page and the files (each
/// exists) and the checks by status, which add up to `results.json`'s.
#[test]
fn report_prints_a_json_summary() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("r");
    let out = ok(
        &[
            "report",
            "--quiet",
            "--out",
            d.to_str().unwrap(),
            "--format",
            "json",
        ],
        &[],
    );
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["command"], "report");
    assert!(Path::new(v["index"].as_str().unwrap()).is_file());
    let files = v["files"].as_array().unwrap();
    assert!(files.len() > 10);
    for f in files {
        assert!(d.join(f.as_str().unwrap()).is_file(), "{f}");
    }
    let results: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("results.json")).unwrap()).unwrap();
    let checks = results["checks"].as_array().unwrap();
    let count = |s: &str| checks.iter().filter(|c| c["status"] == s).count() as u64;
    assert_eq!(v["checks"]["pass"].as_u64(), Some(count("pass")));
    assert_eq!(v["checks"]["fail"].as_u64(), Some(count("fail")));
    let total: u64 = ["pass", "fail", "pending"]
        .iter()
        .map(|k| v["checks"][k].as_u64().unwrap())
        .sum();
    assert_eq!(total, checks.len() as u64);
    assert_eq!(
        v["figures"].as_array().unwrap().len(),
        files
            .iter()
            .filter(|f| f.as_str().unwrap().ends_with(".svg"))
            .count()
    );
}
