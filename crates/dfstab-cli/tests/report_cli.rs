//! `dfstab report` end to end: every file the report lists exists and parses, `results.json` has the
//! fields the page shows, the PNGs carry rendered text, and bad input exits 2 with one line.

mod common;
use common::{assert_bad, dfstab};

use std::path::Path;

fn run_report(dir: &Path) -> serde_json::Value {
    let out = dfstab(&["report", "--out", dir.to_str().unwrap(), "--quiet"]);
    assert!(out.status.success(), "{out:?}");
    assert!(out.stdout.is_empty(), "--quiet printed {:?}", out.stdout);
    assert!(out.stderr.is_empty(), "--quiet printed {:?}", out.stderr);
    let text = std::fs::read_to_string(dir.join("results.json")).expect("results.json");
    serde_json::from_str(&text).expect("results.json parses")
}

/// The figures whose analyses are on main; later figures add to this list.
const EXPECTED_FIGURES: [&str; 24] = [
    "fig04a",
    "fig04b",
    "fig04c",
    "fig05a",
    "fig05b",
    "fig08a",
    "fig08b",
    "fig09",
    "fig10a",
    "fig10b",
    "fig11",
    "fig12a",
    "fig12b",
    "fig12c",
    "fig12d",
    "fig12e",
    "fig13a",
    "fig13b",
    "fig13c",
    "fig13d",
    "fig13e",
    "margins",
    "nichols",
    "rootlocus",
];

/// Decodes a PNG into (width, height, RGB rows).
fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("PNG buffer size")];
    let info = reader.next_frame(&mut buf).expect("PNG data");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

#[test]
fn report_writes_every_listed_file_and_they_parse() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    let doc = run_report(&dir);

    // The fields index.html shows.
    for key in [
        "generator",
        "vehicle",
        "parameters",
        "checks",
        "figures",
        "fig4",
        "fig5",
        "fig8",
        "fig9",
        "worked",
        "fig10",
        "fig11",
        "boundaries",
        "checkpoints",
    ] {
        assert!(doc.get(key).is_some(), "results.json lacks `{key}`");
    }
    assert_eq!(doc["parameters"]["beta_limit_deg"], 90.0);
    assert_eq!(doc["vehicle"]["name"], "max-q");
    // Figure 4: the integrated and the closed-form waveforms agree.
    for w in doc["fig4"].as_array().unwrap() {
        let d = w["max_difference"].as_f64().expect("closed form present");
        assert!(d < 1e-8, "figure 4 waveforms differ by {d}");
    }

    let figures = doc["figures"].as_array().unwrap();
    let ids: Vec<&str> = figures.iter().map(|f| f["id"].as_str().unwrap()).collect();
    for id in EXPECTED_FIGURES {
        assert!(ids.contains(&id), "figure {id} missing from {ids:?}");
    }
    assert!(dir.join("index.html").is_file());
    for f in figures {
        assert!(f["title"].as_str().is_some_and(|t| !t.is_empty()));
        // SVG: well-formed XML with an <svg> root of the documented size, and text in it.
        let svg = std::fs::read_to_string(dir.join(f["svg"].as_str().unwrap())).unwrap();
        let xml = roxmltree::Document::parse(&svg)
            .unwrap_or_else(|e| panic!("{}: SVG does not parse: {e}", f["id"]));
        let root = xml.root_element();
        assert_eq!(root.tag_name().name(), "svg");
        assert_eq!(root.attribute("width"), Some("1000"));
        assert!(
            xml.descendants().any(|n| n.has_tag_name("text")),
            "{}: SVG without text",
            f["id"]
        );
        // PNG: 1000 x 700, with dark (text) pixels in the caption band at the top.
        let png = std::fs::read(dir.join(f["png"].as_str().unwrap())).unwrap();
        let (w, h, rgb) = decode_png(&png);
        assert_eq!((w, h), (1000, 700), "{}", f["id"]);
        let dark = rgb[..(w * 45 * 3) as usize]
            .chunks(3)
            .filter(|p| p.iter().all(|&c| c < 100))
            .count();
        assert!(
            dark > 200,
            "{}: caption text not rendered ({dark})",
            f["id"]
        );
        // CSV: a header and data rows, every row as wide as the header.
        let csv = std::fs::read_to_string(dir.join(f["csv"].as_str().unwrap())).unwrap();
        let mut lines = csv.lines();
        let width = lines.next().expect("CSV header").split(',').count();
        let mut rows = 0;
        for line in lines {
            assert_eq!(line.split(',').count(), width, "{}: {line}", f["id"]);
            rows += 1;
        }
        assert!(rows > 10, "{}: only {rows} rows", f["id"]);
    }

    // The comparison rows: every field shown, computed rows pass, the rest are pending.
    let checks = doc["checks"].as_array().unwrap();
    assert!(checks.len() >= 10);
    for c in checks {
        for key in [
            "id",
            "quantity",
            "unit",
            "paper",
            "dfstab",
            "difference",
            "tolerance",
            "status",
            "source",
            "known_discrepancy",
            "note",
        ] {
            assert!(c.get(key).is_some(), "check lacks `{key}`: {c}");
        }
        let status = c["status"].as_str().unwrap();
        // A row may fail only as a known, explained discrepancy.
        assert!(
            status == "pass"
                || status == "pending"
                || (status == "fail"
                    && c["known_discrepancy"] == true
                    && !c["note"].as_str().unwrap().is_empty()),
            "{c}"
        );
        assert_eq!(status == "pending", c["dfstab"].is_null(), "{c}");
    }
    let passing = checks.iter().filter(|c| c["status"] == "pass").count();
    assert!(
        passing >= 8,
        "the five figure-8 rows and the three a1 = 35 rows should pass"
    );
    let known = checks
        .iter()
        .filter(|c| c["known_discrepancy"] == true)
        .count();
    assert_eq!(known, 3, "beta_l = 45 and the a1 = 12 unstable limit cycle");

    // The page embeds every figure and needs nothing from the network.
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert_eq!(
        html.matches("src=\"data:image/png;base64,").count(),
        figures.len()
    );
    assert!(!html.contains("http://") && !html.contains("https://"));
    assert_eq!(
        html.matches("<tr id=\"check-").count(),
        checks.len(),
        "one table row per check"
    );

    // The simulation checkpoints (figure 12): every field of a row, in results.json, in
    // checkpoints.csv and as one row each of the page's disagreement table.
    let cps = doc["checkpoints"].as_array().expect("checkpoints array");
    assert!(!cps.is_empty(), "no simulation checkpoints");
    for c in cps {
        for key in [
            "xi",
            "a0",
            "wn",
            "branch_index",
            "point_index",
            "branch",
            "predicted_sigma",
            "predicted_stable",
            "verdict",
            "simulated",
            "amplitude_error",
            "w_error",
            "threshold_sigma",
            "threshold_error",
            "orbit",
            "orbit_note",
            "orbit_amplitude_error",
            "orbit_w_error",
            "stability_agrees",
        ] {
            assert!(c.get(key).is_some(), "checkpoint lacks `{key}`: {c}");
        }
        // An exact orbit has four multipliers and a stability that matches its spectral radius;
        // without one, the reason is given.
        if c["orbit"].is_null() {
            assert!(
                c["orbit_note"].is_string()
                    || c["verdict"] == "not_sustained"
                    || c["verdict"] == "no_threshold",
                "{c}"
            );
        } else {
            let o = &c["orbit"];
            assert_eq!(o["multipliers"].as_array().unwrap().len(), 4, "{c}");
            let rho = o["spectral_radius"].as_f64().unwrap();
            assert_eq!(o["stability"] == "stable", rho < 1.0, "{c}");
            assert_eq!(
                c["stability_agrees"].as_bool().unwrap(),
                (o["stability"] == "stable") == c["predicted_stable"].as_bool().unwrap(),
                "{c}"
            );
        }
        for key in ["gain", "predicted_sigma", "predicted_w", "predicted_stable"] {
            assert!(c.get(key).is_some(), "prediction lacks `{key}`: {c}");
        }
        // Stable predictions are simulated, unstable ones bisected for a threshold.
        let stable = c["predicted_stable"].as_bool().unwrap();
        if stable {
            assert!(c["threshold_sigma"].is_null(), "{c}");
        } else {
            assert!(c["simulated"].is_null(), "{c}");
        }
        if c["verdict"] == "threshold_found" {
            assert!(c["threshold_error"].is_f64(), "{c}");
        }
        // An unstable row's simulated differences are those of the saddle measured there.
        if !stable && !c["orbit"].is_null() {
            assert_eq!(c["amplitude_error"], c["orbit_amplitude_error"], "{c}");
            assert_eq!(c["orbit"]["stability"], "unstable", "{c}");
        }
    }
    assert!(
        cps.iter()
            .any(|c| !c["predicted_stable"].as_bool().unwrap() && !c["orbit"].is_null()),
        "no saddle cycle measured"
    );
    assert!(
        cps.iter().any(|c| c["verdict"] == "confirmed"),
        "no stable prediction confirmed"
    );
    // The worked example by simulation: one row per harmonic-balance cycle of the three cases,
    // the unstable one with its saddle, and one page row each.
    let wv = doc["worked_verify"]
        .as_array()
        .expect("worked_verify array");
    assert!(wv.len() >= 4, "{wv:?}");
    assert!(wv
        .iter()
        .all(|w| w["beta_limit_deg"].is_f64() && w.get("orbit").is_some()));
    let saddle = wv
        .iter()
        .find(|w| w["predicted_stable"] == false)
        .expect("the unstable a1 = 12 prediction");
    assert_eq!(saddle["orbit"]["stability"], "unstable", "{saddle}");
    let wsec = html
        .split("<section id=\"worked-verify\">")
        .nth(1)
        .expect("worked-example section")
        .split("</section>")
        .next()
        .unwrap();
    assert_eq!(wsec.matches("<tr class=").count(), wv.len());
    assert!(
        html.contains("href=\"#worked-verify\""),
        "no contents entry"
    );
    let csv = std::fs::read_to_string(dir.join("checkpoints.csv")).expect("checkpoints.csv");
    assert_eq!(
        csv.lines().count(),
        cps.len() + 1,
        "one CSV row per checkpoint"
    );
    // Figures 12-13 mark the saddle cycles measured at the thresholds: one `saddle` row in their
    // CSVs per unstable checkpoint with an exact orbit.
    let mut saddle_rows = 0;
    for part in ["a", "b", "c", "d", "e"] {
        for fig in ["fig12", "fig13"] {
            let text = std::fs::read_to_string(dir.join(format!("{fig}{part}.csv"))).unwrap();
            saddle_rows += text
                .lines()
                .filter(|l| l.split(',').nth(3) == Some("saddle"))
                .count();
        }
    }
    let saddles = cps
        .iter()
        .filter(|c| c["predicted_stable"] == false && !c["orbit"].is_null())
        .count();
    assert!(saddles > 0);
    assert_eq!(saddle_rows, saddles);
    // The DF-error figure: one row per checkpoint with an exact orbit, each of a known kind.
    let dfe = std::fs::read_to_string(dir.join("dferror.csv")).expect("dferror.csv");
    let with_orbit = cps.iter().filter(|c| !c["orbit"].is_null()).count();
    let mut dfe_reader = csv::Reader::from_reader(dfe.as_bytes());
    let kinds: Vec<String> = dfe_reader
        .records()
        .map(|r| r.unwrap().get(11).unwrap().to_string())
        .collect();
    assert_eq!(kinds.len(), with_orbit);
    assert!(kinds.iter().all(|k| [
        "stable_confirmed",
        "stable_predicted_orbit_unstable",
        "saddle"
    ]
    .contains(&k.as_str())));
    assert_eq!(kinds.iter().filter(|k| *k == "saddle").count(), saddles);
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let header = reader.headers().unwrap().clone();
    assert!(
        header.iter().any(|h| h == "orbit_spectral_radius"),
        "{header:?}"
    );
    for rec in reader.records() {
        assert_eq!(rec.unwrap().len(), header.len());
    }
    let section = html
        .split("<section id=\"checkpoints\">")
        .nth(1)
        .expect("disagreement section")
        .split("</section>")
        .next()
        .unwrap();
    assert!(section.contains("predictions and the simulation disagree"));
    assert!(section.contains("id=\"checkpoint-summary\""));
    assert!(section.contains("median"));
    // The full table (collapsed under the counts and the worst rows).
    let body = section
        .split("id=\"checkpoint-table\"")
        .nth(1)
        .and_then(|t| t.split("<tbody>").nth(1))
        .and_then(|t| t.split("</tbody>").next())
        .expect("checkpoint table body");
    assert_eq!(
        body.matches("<tr").count(),
        cps.len(),
        "one table row per checkpoint"
    );
    margins_section(&doc, &html);
}

/// The margins section (issue 23): one row per design and kind, each design's margins those of
/// `dfstab margins --time --exact` for it (as the section says), the worked example's describing-function
/// outcome its harmonic-balance cycle, and a stable design's linear gain margins the edges of the
/// exact stable interval of the scaled gains.
fn margins_section(doc: &serde_json::Value, html: &str) {
    let ds = doc["margins"].as_array().expect("margins");
    assert_eq!(
        ds.len(),
        doc["parameters"]["margin_designs"]
            .as_array()
            .unwrap()
            .len()
    );
    let worked = &ds[0];
    assert_eq!(worked["a1"], 35.0);
    assert!(worked["margins"]["linear"]["gain_up"].is_null());
    let cycle = &doc["worked"][0]["case"]["limit_cycles"]["cycles"][0];
    assert_eq!(
        worked["margins"]["describing_function"]["nominal"]["sigma"],
        cycle["sigma"]
    );
    let d = &ds[1];
    let f = |k: &str| d[k].as_f64().unwrap();
    let (lo, hi) = (
        d["a1_interval"][0].as_f64().unwrap(),
        d["a1_interval"][1].as_f64().unwrap(),
    );
    assert!((f("a1") - (lo * hi).sqrt()).abs() < 1e-12);
    let arg = |k: &str| dfstab_report::format::num(f(k));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dfstab"))
        .args([
            "margins",
            "--time",
            "--exact",
            "--format",
            "json",
            "--xi",
            &arg("xi"),
            "--a0",
            &arg("a0"),
            "--wn",
            &arg("wn"),
            "--a1",
            &arg("a1"),
            "--beta-limit",
            "90",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let cli: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(cli["loops"][0]["margins"][0], d["margins"]);
    let holds = |g: f64| {
        dfstab::feedback::Loop::lester(
            &dfstab::vehicle::Vehicle::max_q(),
            g * f("a0"),
            g * f("a1"),
            f("xi"),
            f("wn"),
            90.0,
        )
        .unwrap()
        .stable_gains()
        .unwrap()
        .stable
        .iter()
        .any(|iv| iv.contains(g * f("a1")))
    };
    for dir in ["gain_up", "gain_down"] {
        let g = d["margins"]["linear"][dir]["factor"].as_f64().unwrap();
        let inside = if g > 1.0 { 1.0 - 1e-7 } else { 1.0 + 1e-7 };
        assert!(holds(g * inside) && !holds(g / inside), "{dir}: {g}");
    }
    let section = html
        .split("<section id=\"margins\">")
        .nth(1)
        .expect("margins section")
        .split("</section>")
        .next()
        .unwrap();
    let rows: usize = ds
        .iter()
        .map(|d| {
            // linear (when the element has one), describing function, time, exact
            if d["margins"]["linear"].is_null() {
                3
            } else {
                4
            }
        })
        .sum();
    // One row per design and kind, under the header row.
    assert_eq!(section.matches("<tr>").count(), rows + 1, "{section}");
    assert!(section.contains("#1") && section.contains("unstable: 2 roots"));
    assert!(html.contains("href=\"#margins\""));
}

#[test]
fn report_is_deterministic() {
    // Regression guard for the parallel rendering: the order and content of the files must not
    // depend on which thread finishes first.
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run_report(&a);
    run_report(&b);
    for name in ["results.json", "index.html", "fig08a.svg", "fig09.png"] {
        assert_eq!(
            std::fs::read(a.join(name)).unwrap(),
            std::fs::read(b.join(name)).unwrap(),
            "{name} differs between runs"
        );
    }
}

#[test]
fn report_bad_input_exits_2() {
    let tmp = tempfile::tempdir().unwrap();
    // An output "directory" below a regular file cannot be created.
    let file = tmp.path().join("plain-file");
    std::fs::write(&file, "x").unwrap();
    let below = file.join("report");
    assert_bad(
        &["report", "--quiet", "--out", below.to_str().unwrap()],
        "cannot create output directory",
    );
    let out = tmp.path().join("r");
    let out = out.to_str().unwrap();
    assert_bad(
        &["report", "--quiet", "--out", out, "--beta-limit", "120"],
        "beta-limit",
    );
    assert_bad(
        &["report", "--quiet", "--out", out, "--beta-limit", "0"],
        "beta-limit",
    );
    assert_bad(
        &[
            "report",
            "--quiet",
            "--out",
            out,
            "--vehicle",
            "/nonexistent.toml",
        ],
        "vehicle file",
    );
    assert!(!Path::new(out).exists(), "nothing written on bad input");
}

#[test]
fn report_uses_the_vehicle_file_and_stop_angle() {
    let tmp = tempfile::tempdir().unwrap();
    let template = dfstab(&["vehicle", "--template"]);
    assert!(template.status.success());
    let text = String::from_utf8(template.stdout)
        .unwrap()
        .replace("max-q", "edited");
    let file = tmp.path().join("v.toml");
    std::fs::write(&file, text).unwrap();
    let dir = tmp.path().join("out");
    let out = dfstab(&[
        "report",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
        "--vehicle",
        file.to_str().unwrap(),
        "--beta-limit",
        "45",
    ]);
    assert!(out.status.success(), "{out:?}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    assert_eq!(doc["parameters"]["beta_limit_deg"], 45.0);
    assert_eq!(doc["vehicle"]["name"], "edited");
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(
        html.contains("β_l = 45 deg"),
        "the page states the stop angle"
    );
}
