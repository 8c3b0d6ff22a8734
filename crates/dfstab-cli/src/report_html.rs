//! The report page `index.html`: one self-contained HTML file (no network, no external scripts or
//! fonts; figures embedded as PNG data URIs) that shows every figure, the comparison with the paper
//! and the parameters used. It only formats a [`Results`] and the rendered figures.
//!
//! A small inline script fills `<pre id="selfcheck">` on `load` with what the browser test checks:
//! the natural width of every image, the number of comparison rows and any script errors.
//!
//! Sections appear only when their data exist. When the closed-loop simulation lands, its section
//! ("where the describing-function predictions and the simulation disagree") goes after the
//! comparison table, built from its own `Option` field of `Results`.

use base64::Engine as _;

use crate::common::sig;
use crate::plots::Rendered;
use crate::report::checks::Status;
use crate::report::results::Results;

/// Escapes text for HTML content and attribute values.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            _ => o.push(c),
        }
    }
    o
}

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
tr.pending td.status { background: #f0f0f0; color: #666; }
td.note { font-size: 0.85em; min-width: 15em; }
#comparison-table td:first-child { min-width: 11em; }
figure { margin: 1.5em 0 2.5em; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.92em; color: #444; margin-top: 0.4em; }
code { background: #f4f4f4; padding: 0 0.2em; }
.summary { font-weight: bold; }
"#;

/// The script that records errors (first thing in `head`).
const ERROR_HOOK: &str = r#"window.__dfstabErrors = [];
window.addEventListener('error', function (e) {
  window.__dfstabErrors.push(String(e.message || (e.target && e.target.src) || e));
}, true);"#;

/// The self-check script (end of `body`).
const SELFCHECK: &str = r#"window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images).map(function (im) {
    return { id: im.id, naturalWidth: im.naturalWidth, naturalHeight: im.naturalHeight };
  });
  var rows = document.querySelectorAll('#comparison-table tbody tr').length;
  var out = { loaded: true, images: imgs, comparisonRows: rows, errors: window.__dfstabErrors };
  document.getElementById('selfcheck').textContent = JSON.stringify(out);
});"#;

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |v| sig(v, 4))
}

fn comparison(r: &Results, o: &mut String) {
    let count = |s: Status| r.checks.iter().filter(|c| c.status == s).count();
    o.push_str("<section id=\"comparison\">\n<h2>Comparison with the paper</h2>\n");
    o.push_str(&format!(
        "<p class=\"summary\">{} pass, {} fail ({} of them known discrepancies, explained in their \
         note), {} pending (analysis not yet in dfstab).</p>\n",
        count(Status::Pass),
        count(Status::Fail),
        r.checks
            .iter()
            .filter(|c| c.status == Status::Fail && c.known_discrepancy)
            .count(),
        count(Status::Pending)
    ));
    o.push_str(
        "<p>One row per number the paper states. Difference = (dfstab − paper)/|paper|; a row passes \
         when its magnitude is within the tolerance. Values read off the paper's figure 8 carry a 15 % \
         tolerance, those its text reads off the figure-10 construction 5 %; a stability must match \
         exactly. Rows marked known discrepancy fail their tolerance for the reason in their note.</p>\n",
    );
    o.push_str(
        "<table id=\"comparison-table\">\n<thead><tr><th>quantity</th><th>unit</th><th>paper</th>\
         <th>dfstab</th><th>difference</th><th>tolerance</th><th>result</th><th>source</th><th>note</th></tr></thead>\n<tbody>\n",
    );
    for c in &r.checks {
        let tolerance = if c.tolerance < 1e-6 {
            "exact".to_string()
        } else {
            format!("{:.0} %", c.tolerance * 100.0)
        };
        let status = if c.known_discrepancy && c.status == Status::Fail {
            "fail (known discrepancy)"
        } else {
            c.status.as_str()
        };
        o.push_str(&format!(
            "<tr id=\"check-{}\" class=\"{}\"><td>{}</td><td>{}</td><td class=\"num\">{}</td>\
             <td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>\
             <td class=\"status\">{}</td><td>{}</td><td class=\"note\">{}</td></tr>\n",
            esc(&c.id),
            c.status.as_str(),
            esc(&c.quantity),
            esc(&c.unit),
            sig(c.paper, 4),
            fmt_opt(c.dfstab),
            c.difference
                .map_or_else(|| "—".into(), |d| format!("{:+.1} %", d * 100.0)),
            tolerance,
            status,
            esc(&c.source),
            esc(&c.note),
        ));
    }
    o.push_str("</tbody>\n</table>\n</section>\n");
}

fn figures(rendered: &[Rendered], o: &mut String) {
    o.push_str("<section id=\"figures\">\n<h2>Figures</h2>\n");
    o.push_str(
        "<p>Every figure is also written beside this page as SVG and PNG, with the data behind it as \
         CSV.</p>\n",
    );
    let b64 = base64::engine::general_purpose::STANDARD;
    for f in rendered {
        o.push_str(&format!(
            "<figure id=\"fig-{id}\">\n<h3>{title}</h3>\n<img id=\"img-{id}\" alt=\"{title}\" \
             width=\"{w}\" height=\"{h}\" src=\"data:image/png;base64,{data}\">\n<figcaption>{cap} \
             Files: <a href=\"{id}.svg\">{id}.svg</a>, <a href=\"{id}.png\">{id}.png</a>, \
             <a href=\"{id}.csv\">{id}.csv</a>.</figcaption>\n</figure>\n",
            id = esc(f.id),
            title = esc(f.title),
            cap = esc(f.caption),
            w = crate::plots::SIZE.0,
            h = crate::plots::SIZE.1,
            data = b64.encode(&f.png),
        ));
    }
    o.push_str("</section>\n");
}

/// A polynomial from its coefficients (constant term first), highest power first.
fn poly_text(c: &[f64]) -> String {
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
fn roots_text(roots: &[num_complex::Complex64]) -> String {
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

fn parameters(r: &Results, o: &mut String) {
    let p = &r.parameters;
    o.push_str("<section id=\"parameters\">\n<h2>Parameters</h2>\n");
    o.push_str(&format!(
        "<h3>Vehicle <code>{}</code> (eqs. 1-2; lengths in inches)</h3>\n",
        esc(&r.vehicle.name)
    ));
    o.push_str(
        "<table id=\"vehicle-table\"><thead><tr><th>coefficient</th><th>value</th><th>unit</th>\
         <th>meaning</th></tr></thead><tbody>\n",
    );
    for ((key, unit, meaning), v) in dfstab::vehicle::KEYS.iter().zip(r.vehicle.values()) {
        o.push_str(&format!(
            "<tr><td><code>{}</code></td><td class=\"num\">{}</td><td>{}</td><td>{}</td></tr>\n",
            esc(key),
            sig(v, 5),
            esc(unit),
            esc(meaning)
        ));
    }
    o.push_str("</tbody></table>\n");
    let pl = &r.plant;
    o.push_str(&format!(
        "<p id=\"plant\">Plant θ/γ = A(s)/C(s) (eq. 21, common factors cancelled): A(s) = {}, \
         C(s) = {}; zeros {}; poles {} (1/s).</p>\n",
        esc(&poly_text(&pl.num)),
        esc(&poly_text(&pl.den)),
        esc(&roots_text(&pl.zeros)),
        esc(&roots_text(&pl.poles)),
    ));
    o.push_str("<h3>Analyses</h3>\n<table id=\"analysis-table\"><tbody>\n");
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let rows: Vec<(&str, String)> = vec![
        ("stop angle β_l", format!("{} deg", p.beta_limit_deg)),
        (
            "figure 8: ξ; ωₙ [rad/s]",
            format!("{}; {}", list(&p.fig8_xi), list(&p.fig8_wn)),
        ),
        (
            "figure 8: boundary frequencies",
            format!(
                "{} log-spaced from {} to {} rad/s",
                p.fig8_w_range.2, p.fig8_w_range.0, p.fig8_w_range.1
            ),
        ),
        (
            "figure 9, Nichols: a₀; a₁ [s]",
            format!("{}; {}", p.gain_phase_a0, list(&p.gain_phase_a1)),
        ),
        (
            "figure 9, Nichols: frequencies",
            format!(
                "{} log-spaced from {} to {} rad/s",
                p.gain_phase_w_range.2, p.gain_phase_w_range.0, p.gain_phase_w_range.1
            ),
        ),
        (
            "Nichols, root locus: ξ; ωₙ [rad/s]",
            format!("{}; {}", p.loop_xi, p.loop_wn),
        ),
        (
            "root locus: a₁",
            format!(
                "{} values from 0 to {} s",
                p.root_locus_a1.1, p.root_locus_a1.0
            ),
        ),
        (
            "figure 4: (ξ, Ω, σ)",
            p.fig4_cases
                .iter()
                .map(|(x, w, s)| format!("({x}, {w}, {s})"))
                .collect::<Vec<_>>()
                .join(", "),
        ),
    ];
    for (k, v) in rows {
        o.push_str(&format!(
            "<tr><th>{}</th><td>{}</td></tr>\n",
            esc(k),
            esc(&v)
        ));
    }
    o.push_str("</tbody></table>\n</section>\n");
}

/// The whole page.
pub fn page(r: &Results, rendered: &[Rendered]) -> String {
    let mut o = String::with_capacity(2_000_000);
    o.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    o.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    o.push_str("<title>dfstab report: Lester (1965), NASA TN D-3035, reproduced</title>\n");
    o.push_str(&format!(
        "<script>{ERROR_HOOK}</script>\n<style>{STYLE}</style>\n</head>\n<body>\n"
    ));
    o.push_str(&format!(
        "<header>\n<h1>Describing-function stability of a launch vehicle with a stop-limited control \
         engine</h1>\n<p>A reproduction of H. C. Lester, <i>A describing-function analysis of the \
         stability of a launch vehicle with nonlinear thrust vectoring</i>, NASA TN D-3035 (1965), \
         made by <code>{}</code> with <code>dfstab report</code> (vehicle <code>{}</code>, stop angle \
         β_l = {} deg). Every number below is computed; the data are in <a href=\"results.json\">\
         results.json</a>. To make it again: <code>cargo run --release -- report</code> in the \
         repository (options: <code>--out DIR</code>, <code>--vehicle FILE</code>, \
         <code>--beta-limit DEG</code>, <code>--quiet</code>).</p>\n</header>\n",
        esc(&r.generator),
        esc(&r.vehicle.name),
        r.parameters.beta_limit_deg
    ));
    o.push_str("<nav><h2>Contents</h2><ul>\n<li><a href=\"#comparison\">Comparison with the paper</a></li>\n");
    o.push_str("<li><a href=\"#figures\">Figures</a><ul>\n");
    for f in rendered {
        o.push_str(&format!(
            "<li><a href=\"#fig-{}\">{}</a></li>\n",
            esc(f.id),
            esc(f.title)
        ));
    }
    o.push_str("</ul></li>\n<li><a href=\"#parameters\">Parameters</a></li>\n</ul></nav>\n");
    comparison(r, &mut o);
    figures(rendered, &mut o);
    parameters(r, &mut o);
    o.push_str("<pre id=\"selfcheck\" hidden></pre>\n");
    o.push_str(&format!("<script>{SELFCHECK}</script>\n</body>\n</html>\n"));
    o
}
