//! The report page in a real browser: Debian's headless `chromium` opens `index.html` from disk; the
//! page's own self-check (filled on `load` into `<pre id="selfcheck">`) must show no script errors,
//! a non-zero natural width for every image and one comparison row per check in `results.json`;
//! the browser's console log must show no errors; and a screenshot is saved for people to look at
//! (`<target>/tmp/report-screenshot.png`).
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
    let url = file_url(&dir.join("index.html"));

    let (dom, log) = run_chromium(&["--dump-dom".to_string()], &url);
    let check = selfcheck(&dom);
    assert_eq!(check["loaded"], true);
    assert_eq!(check["errors"].as_array().map(Vec::len), Some(0), "{check}");
    let images = check["images"].as_array().unwrap();
    assert_eq!(images.len(), n_figures, "{check}");
    for im in images {
        assert!(
            im["naturalWidth"].as_u64().unwrap_or(0) > 0,
            "image not decoded: {im}"
        );
    }
    assert_eq!(check["comparisonRows"].as_u64(), Some(n_checks as u64));
    let n_checkpoints = doc["checkpoints"].as_array().map_or(0, Vec::len);
    assert!(n_checkpoints > 0, "results.json has no checkpoints");
    assert_eq!(
        check["checkpointRows"].as_u64(),
        Some(n_checkpoints as u64),
        "{check}"
    );
    let errors = console_errors(&log);
    assert!(errors.is_empty(), "console errors: {errors:#?}");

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
