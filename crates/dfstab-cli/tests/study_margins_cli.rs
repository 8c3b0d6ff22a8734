//! `dfstab study` with `[analyses] margins = true` (issue 23): the margin columns in `cases.csv`
//! and `cases.parquet`, the worst dispersed margins in `summary.json`, and sharded runs merged to
//! the same bytes as the whole run (the shards' CSV rows are read back through the margin
//! columns).

use std::path::Path;
use std::process::Command;

fn ok(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_dfstab"))
        .args(args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .expect("run dfstab");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// `examples/studies/small.toml` with the margins asked for, written beside its physical data.
fn margins_study(dir: &Path) -> String {
    let ex = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/studies");
    let text = std::fs::read_to_string(ex.join("small.toml")).unwrap();
    let text = text.replace("[analyses]\n", "[analyses]\nmargins = true\n");
    assert!(text.contains("margins = true"));
    std::fs::copy(
        ex.join("max-q-physical.toml"),
        dir.join("max-q-physical.toml"),
    )
    .unwrap();
    let p = dir.join("margins.toml");
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn margin_columns_summary_and_shards() {
    let t = tempfile::tempdir().unwrap();
    let study = margins_study(t.path());
    let whole = t.path().join("whole");
    ok(&["study", &study, "--out", whole.to_str().unwrap(), "--quiet"]);
    let sharded = t.path().join("sharded");
    for k in 1..=3 {
        ok(&[
            "study",
            &study,
            "--out",
            sharded.to_str().unwrap(),
            "--shard",
            &format!("{k}/3"),
            "--quiet",
        ]);
    }
    ok(&["merge", sharded.to_str().unwrap()]);
    for f in ["cases.csv", "cases.parquet", "summary.json"] {
        assert!(
            std::fs::read(whole.join(f)).unwrap() == std::fs::read(sharded.join(f)).unwrap(),
            "{f} differs"
        );
    }

    let csv = std::fs::read_to_string(whole.join("cases.csv")).unwrap();
    let mut r = csv::Reader::from_reader(csv.as_bytes());
    let h: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    let cols = dfstab::study::margins::COLUMNS;
    let at = h
        .iter()
        .position(|c| c == "gm_up_db")
        .expect("margin columns");
    assert_eq!(h[at..at + cols.len()], cols.map(String::from));
    assert_eq!(h.last().map(String::as_str), Some("error"));
    let (mut with, mut stable) = (0, 0);
    for rec in r.records() {
        let rec = rec.unwrap();
        let stable_case = &rec[h.iter().position(|c| c == "linear_stable").unwrap()] == "true";
        let gm = &rec[at];
        // A linearly stable case has a finite upward gain margin (the rigid vehicle's loop
        // loses stability at a larger factor); an unstable one has none.
        assert_eq!(stable_case, !gm.is_empty(), "{rec:?}");
        stable += usize::from(stable_case);
        if !gm.is_empty() {
            let v: f64 = gm.parse().unwrap();
            assert!(v > 0.0 && v.is_finite(), "{rec:?}");
            with += 1;
        }
        // No time-domain margins unless asked.
        assert!(rec[at + 7].is_empty() && rec[at + 9].is_empty(), "{rec:?}");
    }
    assert!(with > 5 && with == stable, "{with} cases with margins");

    let sum: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(whole.join("summary.json")).unwrap())
            .unwrap();
    let worst = &sum["conditions"][0]["gains"];
    let any = worst
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|g| g["worst_margins"].as_array().unwrap())
        .filter(|w| w["column"] == "gm_up_db")
        .count();
    assert!(any > 0, "{worst}");
}
