//! What the CLI says about the pages it writes (issue 25): the report's summary line says the
//! failing checks are the known discrepancies, the loop report's counts its cycles in good
//! English, `--timings` lists only the figures drawn, and `study --help` documents the study
//! file (or names the README section that does).

mod common;

use common::dfstab;

#[test]
fn the_report_line_explains_its_failures_and_timings_list_only_drawn_figures() {
    // A plain report draws no exact figure: `--timings` once listed exact12a-e, exacterr12, ...
    // as finished although none was drawn.
    let tmp = tempfile::tempdir().unwrap();
    let out_dir = tmp.path().join("report");
    let out = dfstab(&["report", "--timings", "--out", out_dir.to_str().unwrap()]);
    assert!(out.status.success(), "{out:?}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains(
            ": 8 of 11 checks pass; the other 3 fail by known discrepancies, each explained in \
             its note."
        ),
        "{stdout}"
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("results.json")).unwrap())
            .unwrap();
    let ids: Vec<&str> = doc["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids.len(), 25);
    // Every line is `   t s  what`; the figures among them are exactly the drawn ones.
    let listed: Vec<&str> = stderr
        .lines()
        .filter_map(|l| l.split_once(" s  ").map(|(_, what)| what.trim()))
        .collect();
    for id in &ids {
        assert_eq!(
            listed.iter().filter(|w| *w == id).count(),
            1,
            "{id} in {stderr}"
        );
    }
    assert!(
        !listed.iter().any(|w| w.starts_with("exact")),
        "exact figures listed: {stderr}"
    );
}

#[test]
fn the_loop_report_line_counts_its_cycles() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("sat.toml");
    std::fs::write(
        &file,
        "[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 12.0\n[nonlinearity]\n\
         kind = \"saturation\"\nlimit = 1.0\n",
    )
    .unwrap();
    let dir = tmp.path().join("sat");
    let out = dfstab(&[
        "report",
        "--loop",
        file.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{out:?}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("(1 limit cycle at k = 12.0000, 1 checked in the time domain)"),
        "{stdout}"
    );
}

#[test]
fn study_help_documents_the_study_file() {
    let out = dfstab(&["study", "--help"]);
    assert!(out.status.success(), "{out:?}");
    let help = String::from_utf8_lossy(&out.stdout);
    let flat = help.split_whitespace().collect::<Vec<_>>().join(" ");
    for key in [
        "[engine]",
        "[gains]",
        "[analyses]",
        "[dispersions]",
        "[[dispersion]]",
        "[[condition]]",
        "physical_file",
        "amplitude",
    ] {
        assert!(flat.contains(key), "`{key}` not in: {help}");
    }
    // The README section it names exists.
    let section = "Trade studies: physical data, flight conditions, dispersions";
    assert!(flat.contains(section), "{help}");
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
    assert!(
        readme.contains(&format!("## {section}")),
        "README has no `{section}`"
    );
}
