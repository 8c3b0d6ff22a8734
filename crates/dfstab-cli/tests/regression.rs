//! Regression of the paper's report across the general-loop redesign (issue 10).
//!
//! Before the loop was made general, a compact digest of `results.json` was committed as
//! `tests/fixtures/results_digest.json`: every scalar (every check and checkpoint value), every
//! string and flag, and for each array longer than [`KEEP`] its length and an evenly spaced sample
//! of [`KEEP`] elements (first and last included), recursively. This test recomputes the report
//! and compares the digest of the new `results.json` with the fixture: strings, flags and lengths
//! exactly, numbers to 1e-9 relative (with an absolute floor of 1e-12 for values near zero).
//!
//! Re-bless only for an intended change of the paper's numbers: `DFSTAB_BLESS=1 cargo test
//! --release -p dfstab-cli --test regression`, and say why in the commit.

mod common;

use serde_json::{Map, Value};

/// Elements kept of a long array.
const KEEP: usize = 9;
const REL: f64 = 1e-9;
const ABS: f64 = 1e-12;

fn digest(v: &Value) -> Value {
    match v {
        Value::Array(a) if a.len() > KEEP => {
            let n = a.len();
            let picks: Vec<Value> = (0..KEEP)
                .map(|i| {
                    let k = i * (n - 1) / (KEEP - 1);
                    let mut m = Map::new();
                    m.insert("index".into(), Value::from(k));
                    m.insert("value".into(), digest(&a[k]));
                    Value::Object(m)
                })
                .collect();
            let mut m = Map::new();
            m.insert("len".into(), Value::from(n));
            m.insert("sample".into(), Value::Array(picks));
            Value::Object(m)
        }
        Value::Array(a) => Value::Array(a.iter().map(digest).collect()),
        Value::Object(o) => Value::Object(o.iter().map(|(k, v)| (k.clone(), digest(v))).collect()),
        other => other.clone(),
    }
}

fn compare(path: &str, want: &Value, got: &Value, errs: &mut Vec<String>) {
    match (want, got) {
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (
                a.as_f64().unwrap_or(f64::NAN),
                b.as_f64().unwrap_or(f64::NAN),
            );
            let close = (a - b).abs() <= REL * a.abs().max(b.abs()) + ABS;
            if !close {
                errs.push(format!("{path}: {a} -> {b}"));
            }
        }
        (Value::Object(a), Value::Object(b)) => {
            for (k, va) in a {
                match b.get(k) {
                    Some(vb) => compare(&format!("{path}.{k}"), va, vb, errs),
                    None => errs.push(format!("{path}.{k}: missing")),
                }
            }
            for k in b.keys().filter(|k| !a.contains_key(*k)) {
                errs.push(format!("{path}.{k}: new key"));
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                errs.push(format!("{path}: length {} -> {}", a.len(), b.len()));
            }
            for (i, (va, vb)) in a.iter().zip(b).enumerate() {
                compare(&format!("{path}[{i}]"), va, vb, errs);
            }
        }
        (a, b) => {
            if a != b {
                errs.push(format!("{path}: {a} -> {b}"));
            }
        }
    }
}

#[test]
fn paper_report_matches_the_pre_redesign_digest() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("report");
    let run = common::dfstab(&["report", "--out", out.to_str().unwrap(), "--quiet"]);
    assert!(run.status.success(), "{run:?}");
    let text = std::fs::read_to_string(out.join("results.json")).expect("results.json");
    let got = digest(&serde_json::from_str::<Value>(&text).expect("json"));
    let fixture =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/results_digest.json");
    if std::env::var_os("DFSTAB_BLESS").is_some() {
        // One line: a few hundred kB; pretty-printed it would be more than twice that.
        let mut s = serde_json::to_string(&got).expect("serialise");
        s.push('\n');
        std::fs::write(&fixture, s).expect("write fixture");
        return;
    }
    let want: Value = serde_json::from_str(
        &std::fs::read_to_string(&fixture).expect("fixture results_digest.json"),
    )
    .expect("fixture json");
    let mut errs = Vec::new();
    compare("results", &want, &got, &mut errs);
    assert!(
        errs.is_empty(),
        "{} differences from the pre-redesign report, first ones:\n{}",
        errs.len(),
        errs.iter().take(30).cloned().collect::<Vec<_>>().join("\n")
    );
}

#[test]
fn the_digest_comparison_can_fail() {
    // The comparison itself: a change at 1e-8 relative, a changed label and a missing key are found.
    let a: Value = serde_json::json!({"x": [1.0, 2.0], "b": "touch", "k": {"y": 3.0}});
    let b: Value = serde_json::json!({"x": [1.0, 2.0 * (1.0 + 1e-8)], "b": "dwell", "k": {}});
    let mut errs = Vec::new();
    compare("r", &digest(&a), &digest(&b), &mut errs);
    assert_eq!(errs.len(), 3, "{errs:?}");
    let mut same = Vec::new();
    let c: Value =
        serde_json::json!({"x": [1.0, 2.0 * (1.0 + 1e-11)], "b": "touch", "k": {"y": 3.0}});
    compare("r", &digest(&a), &digest(&c), &mut same);
    assert!(same.is_empty(), "{same:?}");
}
