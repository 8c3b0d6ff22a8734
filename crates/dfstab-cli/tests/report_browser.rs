//! The pages in a real browser: Debian's headless `chromium` opens the paper's report, a loop's
//! report and a study's page from disk, at a window 1400 and 800 pixels wide. Each page's own
//! self-check (filled on `load` into `<pre id="selfcheck">`) must show no script errors, a
//! non-zero natural width for every image, one comparison row per check in `results.json`, and
//! what a first-time reader would trip over must be absent: raw JSON or empty values in a summary
//! (`.summary`, `[data-summary]`), a table wider than the page's body outside its own scroll box,
//! a page wider than the window, a figure's legend outside its plot area (every image carries its
//! figure's layout in `data-layout`). The browser's console log must show no errors; a probe page
//! with each fault shows that the checks see them; and a screenshot is saved for people to look
//! at (`<target>/tmp/report-screenshot.png`).
//!
//! The test fails, with a message saying how to install it, when chromium is missing: CI installs it
//! (`.ci/run` does so whenever a test here mentions chromium).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The browser executable: `$DFSTAB_CHROMIUM`, else `chromium` (or `chromium-browser`) on `PATH`.
fn chromium() -> PathBuf {
    if let Some(p) = std::env::var_os("DFSTAB_CHROMIUM") {
        let p = PathBuf::from(p);
        assert!(
            p.is_file(),
            "DFSTAB_CHROMIUM={} is not a file: the browser test of the HTML report needs chromium",
            p.display()
        );
        return p;
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    for dir in std::env::split_paths(&path) {
        for name in ["chromium", "chromium-browser"] {
            let p = dir.join(name);
            if p.is_file() {
                return p;
            }
        }
    }
    panic!(
        "chromium not found on PATH: the browser test of the HTML report needs Debian's chromium \
         (`apt-get install -y chromium`; CI's .ci/run installs it), or set DFSTAB_CHROMIUM"
    );
}

/// Runs headless chromium with a fresh profile on `url` plus `extra` arguments; returns stdout and
/// stderr. A browser that hangs is killed after a generous limit (a safety net, not a timing test).
fn run_chromium(extra: &[String], url: &str) -> (String, String) {
    let profile = tempfile::tempdir().unwrap();
    let out_file = profile.path().join("stdout.txt");
    let err_file = profile.path().join("stderr.txt");
    let mut child = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-quic",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!(
            "--user-data-dir={}",
            profile.path().join("profile").display()
        ))
        .args(extra)
        .arg(url)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_file).unwrap())
        .stderr(std::fs::File::create(&err_file).unwrap())
        .spawn()
        .expect("start chromium");
    let limit = Instant::now() + Duration::from_secs(180);
    loop {
        if let Some(status) = child.try_wait().expect("wait for chromium") {
            let out = std::fs::read_to_string(&out_file).unwrap_or_default();
            let err = std::fs::read_to_string(&err_file).unwrap_or_default();
            assert!(status.success(), "chromium failed ({status}): {err}");
            return (out, err);
        }
        if Instant::now() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium did not finish");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The text of `<pre id="selfcheck" ...>...</pre>` in a serialized DOM, unescaped.
fn selfcheck(dom: &str) -> serde_json::Value {
    let start = dom
        .find("<pre id=\"selfcheck\"")
        .unwrap_or_else(|| panic!("no selfcheck element in the DOM:\n{dom:.2000}"));
    let rest = &dom[start..];
    let open_end = rest.find('>').unwrap() + 1;
    let close = rest.find("</pre>").unwrap();
    let text = rest[open_end..close]
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&amp;", "&");
    assert!(
        !text.trim().is_empty(),
        "the page's load handler did not run (selfcheck empty)"
    );
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("selfcheck `{text}`: {e}"))
}

/// Console messages in chromium's log (`[...:INFO:CONSOLE:1] "message", source: ...`). Chromium logs
/// every console message, errors and uncaught exceptions included, at INFO level without its
/// severity, so every console message counts: the page writes none.
fn console_errors(log: &str) -> Vec<&str> {
    log.lines().filter(|l| l.contains(":CONSOLE")).collect()
}

fn file_url(p: &Path) -> String {
    format!("file://{}", p.canonicalize().unwrap().display())
}

/// The window widths every page is checked at, pixels.
const WIDTHS: [u32; 2] = [1400, 800];

/// Loads `page` in chromium at each of [`WIDTHS`] and checks what every page must hold (see the
/// module doc); returns the self-check at the first width. `figures` is the number of figures
/// the page shows (each with a legend).
fn check_page(page: &Path, figures: usize) -> serde_json::Value {
    let url = file_url(page);
    let mut first = None;
    for w in WIDTHS {
        let (dom, log) = run_chromium(
            &["--dump-dom".to_string(), format!("--window-size={w},1000")],
            &url,
        );
        let check = selfcheck(&dom);
        let at = format!("{} at {w} px", page.display());
        assert_eq!(check["loaded"], true, "{at}");
        assert_eq!(
            check["errors"].as_array().map(Vec::len),
            Some(0),
            "{at}: {check}"
        );
        let images = check["images"].as_array().unwrap();
        assert_eq!(images.len(), figures, "{at}: {check}");
        for im in images {
            assert!(
                im["naturalWidth"].as_u64().unwrap_or(0) > 0,
                "{at}: image not decoded: {im}"
            );
        }
        assert!(
            check["summaries"].as_u64().unwrap_or(0) > 0,
            "{at}: no summary"
        );
        for key in ["summaryProblems", "wideTables", "legendProblems"] {
            let v = check[key].as_array().unwrap();
            assert!(v.is_empty(), "{at}: {key}: {v:#?}");
        }
        assert!(
            check["pageWidth"].as_u64().unwrap() <= check["windowWidth"].as_u64().unwrap(),
            "{at}: the page is wider than the window: {check}"
        );
        assert!(
            check["legends"].as_u64().unwrap() >= figures as u64,
            "{at}: a figure without a legend in its layout: {check}"
        );
        let errors = console_errors(&log);
        assert!(errors.is_empty(), "{at}: console errors: {errors:#?}");
        first.get_or_insert(check);
    }
    first.unwrap()
}

#[test]
fn report_page_loads_in_chromium_with_all_images_and_rows() {
    chromium(); // fail first, and clearly, when the browser is missing
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("report");
    let out = Command::new(env!("CARGO_BIN_EXE_dfstab"))
        .args(["report", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .expect("run dfstab");
    assert!(out.status.success(), "{out:?}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    let n_figures = doc["figures"].as_array().unwrap().len();
    let n_checks = doc["checks"].as_array().unwrap().len();
    let check = check_page(&dir.join("index.html"), n_figures);
    assert_eq!(check["comparisonRows"].as_u64(), Some(n_checks as u64));
    let n_checkpoints = doc["checkpoints"].as_array().map_or(0, Vec::len);
    assert!(n_checkpoints > 0, "results.json has no checkpoints");
    assert_eq!(
        check["checkpointRows"].as_u64(),
        Some(n_checkpoints as u64),
        "{check}"
    );

    let url = file_url(&dir.join("index.html"));
    let shot = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("report-screenshot.png");
    let _ = std::fs::remove_file(&shot);
    let (_, log) = run_chromium(
        &[
            format!("--screenshot={}", shot.display()),
            "--window-size=1280,2000".to_string(),
            "--hide-scrollbars".to_string(),
        ],
        &url,
    );
    let errors = console_errors(&log);
    assert!(errors.is_empty(), "console errors: {errors:#?}");
    let png = std::fs::read(&shot).expect("screenshot written");
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 10_000);
}

/// The loop files of the loop reports' browser test: a saturation loop (one stable cycle) and
/// the paper's vehicle with a bending mode (two cycles).
const LOOPS: [(&str, &str); 2] = [
    (
        "saturation",
        "[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 12.0\n[nonlinearity]\nkind = \"saturation\"\nlimit = 1.0\n",
    ),
    (
        "bending",
        "[vehicle]\npreset = \"max-q\"\n[[vehicle.bending]]\nfrequency = 8.0\ndamping = 0.01\ngain = 0.5\nslope = 0.1\n[autopilot]\na0 = 20.0\na1 = 12.0\n[engine]\nxi = 0.4\nwn = 2.0\nbeta_limit_deg = 90.0\n",
    ),
];

#[test]
fn loop_report_pages_load_in_chromium_and_read_at_a_glance() {
    chromium();
    let tmp = tempfile::tempdir().unwrap();
    for (name, text) in LOOPS {
        let file = tmp.path().join(format!("{name}.toml"));
        std::fs::write(&file, text).unwrap();
        let dir = tmp.path().join(name);
        let out = Command::new(env!("CARGO_BIN_EXE_dfstab"))
            .args(["report", "--quiet", "--loop"])
            .arg(&file)
            .arg("--out")
            .arg(&dir)
            .output()
            .expect("run dfstab");
        assert!(out.status.success(), "{name}: {out:?}");
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap())
                .unwrap();
        let n_figures = doc["figures"].as_array().unwrap().len();
        check_page(&dir.join("index.html"), n_figures);
    }
}

#[test]
fn study_page_loads_in_chromium_and_reads_at_a_glance() {
    chromium();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("study");
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/studies/small.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_dfstab"))
        .arg("study")
        .arg(&file)
        .args(["--quiet", "--out"])
        .arg(&dir)
        .output()
        .expect("run dfstab");
    assert!(out.status.success(), "{out:?}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let conditions = summary["conditions"].as_array().unwrap().len();
    assert_eq!(conditions, 2);
    check_page(&dir.join("index.html"), conditions);
}

#[test]
fn the_self_check_sees_raw_json_empty_values_wide_tables_and_stray_legends() {
    // A page with each fault the checks above look for: they must all be reported, or those
    // checks prove nothing.
    chromium();
    let tmp = tempfile::tempdir().unwrap();
    let wide: String = (0..60).map(|i| format!("<td>column{i}</td>")).collect();
    let body = format!(
        "<p class=\"summary\" id=\"s1\">verdict <code></code> of {{\"kind\":\"stable\"}}</p>\n\
         <table id=\"loose\"><tr>{wide}</tr></table>\n\
         <div class=\"wide\"><table id=\"boxed\"><tr>{wide}</tr></table></div>\n\
         <img id=\"img-probe\" width=\"10\" height=\"10\" data-layout=\"{{&quot;panels&quot;:[\
         {{&quot;plot&quot;:{{&quot;x0&quot;:0,&quot;y0&quot;:0,&quot;x1&quot;:5,&quot;y1&quot;:5}},\
         &quot;legend&quot;:{{&quot;x0&quot;:3,&quot;y0&quot;:3,&quot;x1&quot;:8,&quot;y1&quot;:8}},\
         &quot;labels&quot;:[],&quot;names&quot;:[]}}]}}\" src=\"data:image/png;base64,\
         iVBORw0KGgoAAAANSUhEUgAAAAoAAAAKCAIAAAACUFjqAAAAEklEQVR4nGP4z8CAB+GTG8HSALfKY52fTcuYAAAAAElFTkSuQmCC\">\n"
    );
    let page = tmp.path().join("probe.html");
    std::fs::write(&page, dfstab_report::pages::probe("probe", &body)).unwrap();
    let (dom, _) = run_chromium(
        &[
            "--dump-dom".to_string(),
            "--window-size=800,600".to_string(),
        ],
        &file_url(&page),
    );
    let check = selfcheck(&dom);
    let text = |k: &str| check[k].to_string();
    assert!(text("summaryProblems").contains("raw value"), "{check}");
    assert!(text("summaryProblems").contains("empty code"), "{check}");
    assert!(text("wideTables").contains("loose"), "{check}");
    assert!(!text("wideTables").contains("boxed"), "{check}");
    assert!(text("legendProblems").contains("img-probe"), "{check}");
    assert!(
        check["pageWidth"].as_u64().unwrap() > check["windowWidth"].as_u64().unwrap(),
        "{check}"
    );
}

#[test]
fn console_errors_are_detected() {
    // The detector must see a real error, or the check above proves nothing: a page whose script
    // throws is loaded and its log scanned.
    chromium();
    let tmp = tempfile::tempdir().unwrap();
    let page = tmp.path().join("bad.html");
    std::fs::write(
        &page,
        "<!DOCTYPE html><html><body><script>console.error('dfstab-probe'); \
         undefinedFunction();</script></body></html>",
    )
    .unwrap();
    let (_, log) = run_chromium(&["--dump-dom".to_string()], &file_url(&page));
    let errors = console_errors(&log);
    assert!(
        errors.iter().any(|l| l.contains("dfstab-probe")),
        "console.error not detected in:\n{log}"
    );
    assert!(
        errors.iter().any(|l| l.contains("Uncaught ReferenceError")),
        "uncaught exception not detected in:\n{log}"
    );
}
