//! `dfstab study` and `dfstab merge` (issue 13): sharded and unsharded runs give the same bytes on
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
