//! The self-contained HTML pages (no network, no external scripts or fonts; figures embedded as
//! PNG data URIs): the paper's report ([`paper::page`], with the section of `--exact` in
//! [`exact`]), a loop's report ([`loop_page::page`]) and a study's page ([`study::page`]). They
//! only format library results and rendered figures.
//!
//! A small inline script fills `<pre id="selfcheck">` on `load` with what the browser test checks:
//! the natural width of every image, the number of comparison rows, any script errors, and what
//! a first-time reader would trip over: raw JSON or empty values in a summary, tables wider than
//! the page outside their own scroll box, legends outside their plot area (every image carries
//! its figure's layout, [`crate::plots::Layout`], in `data-layout`).

pub mod exact;
pub mod loop_page;
pub mod margins;
pub mod paper;
pub mod rate_limit;
pub mod study;

use base64::Engine as _;

use crate::format::{esc, sig};
use crate::plots::Rendered;

const STYLE: &str = r#"
body { font-family: "DejaVu Sans", Verdana, sans-serif; margin: 0 auto; max-width: 1100px;
       padding: 1em 2em 4em; color: #222; line-height: 1.45; }
h1 { font-size: 1.7em; margin-bottom: 0.2em; }
h2 { border-bottom: 2px solid #ddd; padding-bottom: 0.2em; margin-top: 2em; }
nav li { margin: 0.1em 0; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.6em; text-align: left; vertical-align: top; }
th { background: #f2f2f2; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tr.pass td.status { background: #d9f2dd; color: #145a1f; font-weight: bold; }
tr.fail td.status { background: #f9d6d5; color: #8a1410; font-weight: bold; }
tr.known td.status { background: #fbecc7; color: #6b4a00; font-weight: bold; }
tr.pending td.status { background: #f0f0f0; color: #666; }
tr:target td { background: #fff6bf; }
td.note { font-size: 0.85em; min-width: 15em; }
#comparison-table td:first-child { min-width: 11em; }
#worked-verify-table, #checkpoint-table, #checkpoint-worst-table { font-size: 0.8em; }
.wide { overflow-x: auto; max-width: 100%; }
details { margin: 0.5em 0 1em; }
details > summary { cursor: pointer; color: #1a4f8a; }
figure { margin: 1.5em 0 2.5em; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.92em; color: #444; margin-top: 0.4em; }
code { background: #f4f4f4; padding: 0 0.2em; }
.summary { font-weight: bold; }
.summary-table td, .summary-table th { font-weight: normal; }
"#;

/// The script that records errors (first thing in `head`).
const ERROR_HOOK: &str = r#"window.__dfstabErrors = [];
window.addEventListener('error', function (e) {
  window.__dfstabErrors.push(String(e.message || (e.target && e.target.src) || e));
}, true);"#;

/// The self-check script (end of `body`): the images and their decoded size, the rows of the
/// comparison and checkpoint tables, script errors, and what a reader would notice at once: a
/// summary (`.summary`, `[data-summary]`) holding raw JSON or an empty value, a table wider than
/// the page's body outside a box that scrolls it, a page wider than the window, a figure's legend
/// outside its plot area (from the layout each image carries in `data-layout`).
const SELFCHECK: &str = r#"window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images).map(function (im) {
    return { id: im.id, naturalWidth: im.naturalWidth, naturalHeight: im.naturalHeight };
  });
  var rows = document.querySelectorAll('#comparison-table tbody tr').length;
  var cps = document.querySelectorAll('#checkpoint-table tbody tr').length;
  var summaryProblems = [];
  var summaries = document.querySelectorAll('.summary, [data-summary]');
  Array.prototype.forEach.call(summaries, function (el) {
    var text = el.textContent;
    if (/[{}]|"\w+"\s*:|\b(NaN|undefined|null)\b/.test(text)) {
      summaryProblems.push((el.id || el.tagName) + ': raw value in "' + text.slice(0, 120) + '"');
    }
    Array.prototype.forEach.call(el.querySelectorAll('code, td, th, b, span'), function (c) {
      if (c.textContent.trim() === '') {
        summaryProblems.push((el.id || el.tagName) + ': empty ' + c.tagName.toLowerCase());
      }
    });
    if (text.trim() === '') { summaryProblems.push((el.id || el.tagName) + ': empty'); }
  });
  var body = document.body.getBoundingClientRect();
  var cs = getComputedStyle(document.body);
  var inner = body.width - parseFloat(cs.paddingLeft) - parseFloat(cs.paddingRight);
  var wideTables = [];
  Array.prototype.forEach.call(document.querySelectorAll('table'), function (t) {
    if (t.getBoundingClientRect().width <= inner + 1) { return; }
    var box = null;
    for (var p = t.parentElement; p && p !== document.body; p = p.parentElement) {
      var ov = getComputedStyle(p).overflowX;
      if (ov === 'auto' || ov === 'scroll') { box = p; break; }
    }
    if (!box || box.getBoundingClientRect().width > inner + 1) {
      wideTables.push((t.id || 'table') + ': ' + Math.round(t.getBoundingClientRect().width) +
                      ' px in a body of ' + Math.round(inner) + ' px');
    }
  });
  var pageWidth = document.documentElement.scrollWidth;
  var legendProblems = [];
  var legends = 0;
  Array.prototype.forEach.call(document.images, function (im) {
    var l = im.getAttribute('data-layout');
    if (!l) { return; }
    var layout = JSON.parse(l);
    layout.panels.forEach(function (p, k) {
      if (!p.legend) { return; }
      legends += 1;
      var g = p.legend, a = p.plot;
      var inside = a && g.x0 >= a.x0 && g.y0 >= a.y0 && g.x1 <= a.x1 && g.y1 <= a.y1;
      var onImage = g.x0 >= 0 && g.y0 >= 0 && g.x1 <= im.naturalWidth && g.y1 <= im.naturalHeight;
      if (!inside || !onImage) {
        legendProblems.push(im.id + ' panel ' + k + ': legend ' + JSON.stringify(g) +
                            ' not inside the plot ' + JSON.stringify(a));
      }
    });
  });
  var out = { loaded: true, images: imgs, comparisonRows: rows, checkpointRows: cps,
              summaries: summaries.length, summaryProblems: summaryProblems,
              wideTables: wideTables, pageWidth: pageWidth, windowWidth: window.innerWidth,
              legends: legends, legendProblems: legendProblems,
              errors: window.__dfstabErrors };
  document.getElementById('selfcheck').textContent = JSON.stringify(out);
});"#;

/// The start of a report page, up to the opening `body` tag: the title, the error hook and the
/// style sheet.
fn head(title: &str, capacity: usize) -> String {
    let mut o = String::with_capacity(capacity);
    o.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    o.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    o.push_str(&format!("<title>{title}</title>\n"));
    o.push_str(&format!(
        "<script>{ERROR_HOOK}</script>\n<style>{STYLE}</style>\n</head>\n<body>\n"
    ));
    o
}

/// Opens the collapsed section holding the element a link points to (`#cp-12` in the full
/// checkpoint table, say), on load and on every change of the fragment.
const OPEN_TARGET: &str = r#"function dfstabOpenTarget() {
  var id = decodeURIComponent(location.hash.slice(1));
  var el = id && document.getElementById(id);
  if (!el) { return; }
  for (var p = el.parentElement; p; p = p.parentElement) {
    if (p.tagName === 'DETAILS') { p.open = true; }
  }
  el.scrollIntoView();
}
window.addEventListener('hashchange', dfstabOpenTarget);
window.addEventListener('load', dfstabOpenTarget);"#;

/// The end of a report page: the self-check's output element and script.
fn tail(o: &mut String) {
    o.push_str("<pre id=\"selfcheck\" hidden></pre>\n");
    o.push_str(&format!(
        "<script>{OPEN_TARGET}</script>\n<script>{SELFCHECK}</script>\n</body>\n</html>\n"
    ));
}

/// A number with 4 significant digits, or a dash.
pub(super) fn fmt_opt(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |v| sig(v, 4))
}

/// A number with `d` significant digits, or a dash.
pub(super) fn opt_sig(v: Option<f64>, d: usize) -> String {
    v.map_or_else(|| "–".into(), |x| sig(x, d))
}

pub(super) fn pct(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |d| format!("{:+.1} %", d * 100.0))
}

/// Whether a figure is one of the exact figures (shown in their own section).
pub(super) fn is_exact_figure(f: &Rendered) -> bool {
    f.id.starts_with("exact")
}

/// The layout of a figure as the value of a `data-layout` attribute (JSON, escaped).
pub(super) fn layout_attr(l: &crate::plots::Layout) -> String {
    esc(&serde_json::to_string(l).unwrap_or_else(|_| "{\"panels\":[]}".into()))
}

/// One figure with its caption and file links.
pub(super) fn figure_html(f: &Rendered, o: &mut String) {
    let b64 = base64::engine::general_purpose::STANDARD;
    o.push_str(&format!(
        "<figure id=\"fig-{id}\">\n<h3>{title}</h3>\n<img id=\"img-{id}\" alt=\"{title}\" \
         width=\"{w}\" height=\"{h}\" data-layout=\"{layout}\" \
         src=\"data:image/png;base64,{data}\">\n<figcaption>{cap} \
         Files: <a href=\"{id}.svg\">{id}.svg</a>, <a href=\"{id}.png\">{id}.png</a>, \
         <a href=\"{id}.csv\">{id}.csv</a>.</figcaption>\n</figure>\n",
        id = esc(f.id),
        title = esc(f.title),
        cap = esc(f.caption),
        w = crate::plots::SIZE.0,
        h = crate::plots::SIZE.1,
        layout = layout_attr(&f.layout),
        data = b64.encode(&f.png),
    ));
}

/// A page with the reports' style sheet, error hook and self-check around the HTML `body`: for
/// checking the self-check itself (the browser tests load one with known faults).
pub fn probe(title: &str, body: &str) -> String {
    let mut o = head(&esc(title), body.len() + 8192);
    o.push_str(body);
    tail(&mut o);
    o
}

/// `n` and the noun, plural unless `n` is 1 (`1 limit cycle`, `2 limit cycles`).
pub fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

pub(super) fn figures(rendered: &[Rendered], o: &mut String) {
    o.push_str("<section id=\"figures\">\n<h2>Figures</h2>\n");
    o.push_str(
        "<p>Every figure is also written beside this page as SVG and PNG, with the data behind it as \
         CSV.</p>\n",
    );
    for f in rendered.iter().filter(|f| !is_exact_figure(f)) {
        figure_html(f, o);
    }
    o.push_str("</section>\n");
}

/// A polynomial from its coefficients (constant term first), highest power first.
pub(super) fn poly_text(c: &[f64]) -> String {
    let mut terms = Vec::new();
    for (k, &a) in c.iter().enumerate().rev() {
        if a == 0.0 {
            continue;
        }
        let mag = sig(a.abs(), 5);
        let body = match k {
            0 => mag,
            1 => format!("{mag} s"),
            _ => format!("{mag} s^{k}"),
        };
        let sign = if a < 0.0 { "−" } else { "+" };
        if terms.is_empty() {
            terms.push(if a < 0.0 { format!("−{body}") } else { body });
        } else {
            terms.push(format!("{sign} {body}"));
        }
    }
    if terms.is_empty() {
        "0".into()
    } else {
        terms.join(" ")
    }
}

/// Complex roots as `a ± bj` pairs and reals.
pub(super) fn roots_text(roots: &[num_complex::Complex64]) -> String {
    let parts: Vec<String> = roots
        .iter()
        .filter(|z| z.im >= 0.0)
        .map(|z| {
            if z.im.abs() < 1e-12 * z.norm().max(1.0) {
                sig(z.re, 4)
            } else {
                format!("{} ± {}j", sig(z.re, 4), sig(z.im, 4))
            }
        })
        .collect();
    if parts.is_empty() {
        "none".into()
    } else {
        parts.join(", ")
    }
}

/// Median and maximum of `|v|`; `None` for no values.
fn median_max(mut v: Vec<f64>) -> Option<(f64, f64)> {
    v.retain(|x| x.is_finite());
    for x in &mut v {
        *x = x.abs();
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let max = *v.last()?;
    let med = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    Some((med, max))
}

pub(super) fn median_max_text(what: &str, v: Vec<f64>) -> String {
    median_max(v).map_or_else(
        || format!("no {what}"),
        |(med, max)| {
            format!(
                "{what} median {:.1} %, max {:.1} %",
                med * 100.0,
                max * 100.0
            )
        },
    )
}
