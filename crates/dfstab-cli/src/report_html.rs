//! The report page `index.html`: one self-contained HTML file (no network, no external scripts or
//! fonts; figures embedded as PNG data URIs) that shows every figure, the comparison with the paper
//! and the parameters used. It only formats a [`Results`] and the rendered figures.
//!
//! A small inline script fills `<pre id="selfcheck">` on `load` with what the browser test checks:
//! the natural width of every image, the number of comparison rows and any script errors.
//!
//! Sections appear only when their data exist: the simulation checkpoints ("where the
//! describing-function predictions and the simulation disagree", `Results::checkpoints`) follow the
//! comparison table.

use base64::Engine as _;

use crate::common::{enum_name, sig};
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
#worked-verify-table, #checkpoint-table { font-size: 0.8em; }
.wide { overflow-x: auto; }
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
  var cps = document.querySelectorAll('#checkpoint-table tbody tr').length;
  var out = { loaded: true, images: imgs, comparisonRows: rows, checkpointRows: cps,
              errors: window.__dfstabErrors };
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

fn pct(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |d| format!("{:+.1} %", d * 100.0))
}

fn median_max_text(what: &str, v: Vec<f64>) -> String {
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

/// The section on where the describing-function predictions and the simulation disagree.
/// The simulated outcome of a verification row: the run's, or `below / above` the threshold.
fn outcome_text(v: &dfstab::verify::VerifyRow) -> String {
    v.simulated.as_ref().map_or_else(
        || {
            v.threshold_outcomes.map_or_else(
                || "—".into(),
                |(lo, hi)| format!("{} below / {} above", enum_name(lo), enum_name(hi)),
            )
        },
        |s| enum_name(s.outcome),
    )
}

/// The exact-orbit cells of a verification row: `"sigma, w"` and `"rho (stability)"`.
fn orbit_cells(v: &dfstab::verify::VerifyRow) -> (String, String) {
    v.orbit.as_ref().map_or_else(
        || ("—".to_string(), "—".to_string()),
        |o| {
            (
                format!(
                    "{}, {}",
                    sig(o.sigma().unwrap_or(f64::NAN), 4),
                    sig(o.w, 4)
                ),
                format!("{} ({})", sig(o.spectral_radius, 4), enum_name(o.stability)),
            )
        },
    )
}

fn worked_verify(r: &Results, o: &mut String) {
    let Some(rows) = r.worked_verify.as_ref() else {
        return;
    };
    let p = &r.parameters;
    o.push_str(&format!(
        "<section id=\"worked-verify\">\n<h2>The worked example against the simulation and the \
         exact orbits</h2>\n<p>a₀ = {}, ωₙ = {} rad/s, ξ = {}: every limit cycle harmonic balance \
         finds (verify::verify_loop on the paper's loop, 300 s runs). A stable prediction is run from its \
         linearised cycle and its settled oscillation measured; an unstable one is bracketed by \
         bisection on the start amplitude and the saddle cycle between the runs either side \
         found exactly. The exact periodic orbit (Newton on the Poincaré return map with the \
         exact monodromy, dfstab::time::orbit) gives σ, ω without the describing function, and its largest Floquet \
         multiplier ρ the true stability (stable when ρ &lt; 1).</p>\n",
        sig(p.gain_phase_a0, 4),
        sig(p.loop_wn, 4),
        sig(p.loop_xi, 4)
    ));
    o.push_str(
        "<div class=\"wide\"><table id=\"worked-verify-table\">\n<thead><tr><th>β_l [deg]</th><th>a₁ [s]</th>\
         <th>DF branch</th><th>predicted</th><th>σ predicted</th><th>ω predicted [rad/s]</th>\
         <th>simulated outcome</th><th>σ simulated (saddle)</th><th>ω simulated [rad/s]</th>\
         <th>Δσ/σ</th><th>Δω/ω</th><th>threshold σ</th><th>exact orbit σ, ω</th>\
         <th>Floquet ρ</th><th>stability agrees</th></tr></thead>\n<tbody>\n",
    );
    for w in rows {
        let v = &w.row;
        let stable = v.predicted_stable;
        let sim = v.simulated.as_ref();
        let saddle = v.orbit.as_ref().filter(|_| !stable);
        let outcome = outcome_text(v);
        let (orbit_sw, rho) = orbit_cells(v);
        let agrees = v
            .stability_agrees
            .map_or("—", |a| if a { "yes" } else { "no" });
        let class = if v.stability_agrees == Some(false) {
            "fail"
        } else {
            "pass"
        };
        o.push_str(&format!(
            "<tr class=\"{class}\"><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td>\
             <td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td>\
             <td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>\
             <td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>\
             <td>{}</td><td class=\"status\">{}</td></tr>\n",
            sig(w.beta_limit_deg, 4),
            sig(v.gain, 4),
            esc(&v.branch.map_or_else(|| "—".to_string(), |b| b.to_string())),
            if stable { "stable" } else { "unstable" },
            sig(v.predicted_ratio(), 4),
            sig(v.predicted_w, 4),
            esc(&outcome),
            fmt_opt(sim.and_then(|s| s.sigma()).or(saddle.and_then(|o| o.sigma()))),
            fmt_opt(sim.and_then(|s| s.w).or(saddle.map(|o| o.w))),
            pct(v.amplitude_error),
            pct(v.w_error),
            fmt_opt(v.threshold_sigma()),
            esc(&orbit_sw),
            esc(&rho),
            agrees,
        ));
    }
    o.push_str("</tbody>\n</table></div>\n</section>\n");
}

fn checkpoints(r: &Results, o: &mut String) {
    use dfstab::verify::Agreement as V;
    let Some(cps) = r.checkpoints.as_ref() else {
        return;
    };
    o.push_str(
        "<section id=\"checkpoints\">\n<h2>Where the describing-function predictions and the \
         simulation disagree</h2>\n",
    );
    let xis: Vec<String> = r
        .parameters
        .checkpoint_xi
        .iter()
        .map(|x| x.to_string())
        .collect();
    let count = |v: V| cps.iter().filter(|c| c.row.row.verdict == v).count();
    let confirmed = |c: &&crate::report::results::Checkpoint| {
        matches!(c.row.row.verdict, V::Confirmed | V::ConfirmedNotPeriodic)
    };
    let sigma_err: Vec<f64> = cps
        .iter()
        .filter(confirmed)
        .filter_map(|c| c.row.row.amplitude_error)
        .collect();
    let w_err: Vec<f64> = cps
        .iter()
        .filter(confirmed)
        .filter_map(|c| c.row.row.w_error)
        .collect();
    let thr_err: Vec<f64> = cps
        .iter()
        .filter(|c| c.row.row.verdict == V::ThresholdFound)
        .filter_map(|c| c.row.row.threshold_error)
        .collect();
    let unstable: Vec<_> = cps.iter().filter(|c| !c.row.row.predicted_stable).collect();
    let saddles: Vec<_> = unstable
        .iter()
        .filter(|c| c.row.row.orbit.is_some())
        .collect();
    let saddle_sigma: Vec<f64> = saddles
        .iter()
        .filter_map(|c| c.row.row.amplitude_error)
        .collect();
    let saddle_w: Vec<f64> = saddles.iter().filter_map(|c| c.row.row.w_error).collect();
    let with_orbit = cps.iter().filter(|c| c.row.row.orbit.is_some()).count();
    let agree = cps
        .iter()
        .filter(|c| c.row.row.stability_agrees == Some(true))
        .count();
    let stable_but_unstable = cps
        .iter()
        .filter(|c| c.row.row.predicted_stable && c.row.row.stability_agrees == Some(false))
        .count();
    let verdicts = [
        (V::Confirmed, "confirmed"),
        (
            V::ConfirmedNotPeriodic,
            "confirmed (sustained, not periodic)",
        ),
        (
            V::Mismatch,
            "mismatch (oscillates, σ or ω off by more than the tolerance)",
        ),
        (V::NotSustained, "not sustained (decays or diverges)"),
        (V::ThresholdFound, "threshold found"),
        (V::NoThreshold, "no threshold"),
    ];
    let counts: Vec<String> = verdicts
        .iter()
        .map(|&(v, label)| format!("{} {label}", count(v)))
        .collect();
    let stable = cps.iter().filter(|c| c.row.row.predicted_stable).count();
    o.push_str(&format!(
        "<p class=\"summary\" id=\"checkpoint-summary\">{} checkpoints (ξ = {}; {} stable and {} \
         unstable predicted limit cycles): {}. Confirmed stable cycles: {}; {}. Unstable cycles: \
         threshold of the start amplitude against the predicted σ, {}; saddle cycle measured at \
         the threshold in {} of {}, {}; {}. Exact periodic orbits (Floquet multipliers) found for \
         {} rows: their stability agrees with the harmonic-balance stability in {}; {} stable \
         predictions are unstable orbits.</p>\n",
        cps.len(),
        esc(&xis.join(", ")),
        stable,
        cps.len() - stable,
        esc(&counts.join(", ")),
        median_max_text("|Δσ|/σ", sigma_err),
        median_max_text("|Δω|/ω", w_err),
        median_max_text("|threshold error|", thr_err),
        saddles.len(),
        unstable.len(),
        median_max_text("|Δσ|/σ", saddle_sigma),
        median_max_text("|Δω|/ω", saddle_w),
        with_orbit,
        agree,
        stable_but_unstable,
    ));
    o.push_str(
        "<p>Points along every branch of the nonlinear stability boundaries of figures 12-13 \
         (verify::verify_branches on the paper's loop, default settings: up to three points per branch, evenly in \
         arclength, σ ≥ 0.05), each checked by the closed-loop time simulation with the \
         stop-limited engine. A stable prediction is run for 300 s from its linearised cycle and \
         the settled oscillation's σ and ω compared with the prediction (confirmed within 10 %); \
         an unstable one is bracketed by bisection on the start amplitude (runs of 200 s, relative \
         width 1 %), whose threshold should lie near the predicted σ; the saddle cycle between the \
         runs on either side is then found exactly (Newton on the Poincaré return map, \
         dfstab::time::orbit; where it is not, the bisection goes on in stages towards 1e-8 and it is \
         tried again), which is the simulated σ, ω of that row. Every \
         row also gives the exact periodic orbit of its simulated motion with the largest |Floquet \
         multiplier| ρ (stable when ρ &lt; 1): where a stable prediction oscillates without settling, \
         it is the unstable orbit the motion wanders around. Relative difference = \
         simulated/predicted − 1. The same rows are in <a href=\"checkpoints.csv\">checkpoints.csv\
         </a> and in results.json (<code>checkpoints</code>).</p>\n",
    );
    o.push_str(
        "<div class=\"wide\"><table id=\"checkpoint-table\">\n<thead><tr><th>ξ</th><th>a₀</th><th>ωₙ [rad/s]</th>\
         <th>a₁ [s]</th><th>σ predicted</th><th>ω predicted [rad/s]</th><th>stability</th>\
         <th>simulated outcome</th><th>σ simulated (saddle)</th><th>ω simulated [rad/s]</th>\
         <th>Δσ/σ</th><th>Δω/ω</th><th>threshold σ</th><th>Δ threshold/σ</th>\
         <th>exact orbit σ, ω</th><th>Floquet ρ</th><th>verdict</th></tr></thead>\n<tbody>\n",
    );
    for c in cps {
        let v = &c.row.row;
        let stable = v.predicted_stable;
        let sim = v.simulated.as_ref();
        let outcome = outcome_text(v);
        let saddle = v.orbit.as_ref().filter(|_| !stable);
        let sigma_sim = fmt_opt(sim.and_then(|s| s.sigma()).or(saddle.and_then(|o| o.sigma())));
        let w_sim = fmt_opt(sim.and_then(|s| s.w).or(saddle.map(|o| o.w)));
        let (orbit_sw, rho) = orbit_cells(v);
        let class = match v.verdict {
            V::Confirmed | V::ConfirmedNotPeriodic | V::ThresholdFound => "pass",
            V::Mismatch | V::NotSustained | V::NoThreshold => "fail",
        };
        o.push_str(&format!(
            "<tr class=\"{class}\"><td class=\"num\">{}</td><td class=\"num\">{}</td>\
             <td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>\
             <td class=\"num\">{}</td><td>{}</td><td>{}</td><td class=\"num\">{}</td>\
             <td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>\
             <td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>\
             <td>{}</td><td class=\"status\">{}</td></tr>\n",
            sig(c.xi, 4),
            sig(c.a0, 4),
            sig(c.wn, 4),
            sig(v.gain, 4),
            sig(v.predicted_ratio(), 4),
            sig(v.predicted_w, 4),
            if stable { "stable" } else { "unstable" },
            esc(&outcome),
            sigma_sim,
            w_sim,
            pct(v.amplitude_error),
            pct(v.w_error),
            fmt_opt(v.threshold_sigma()),
            pct(v.threshold_error),
            esc(&orbit_sw),
            esc(&rho),
            esc(&enum_name(v.verdict).replace('_', " ")),
        ));
    }
    o.push_str("</tbody>\n</table></div>\n</section>\n");
}

/// Whether a figure is one of the exact figures (shown in their own section).
fn is_exact_figure(f: &Rendered) -> bool {
    f.id.starts_with("exact")
}

/// One figure with its caption and file links.
fn figure_html(f: &Rendered, o: &mut String) {
    let b64 = base64::engine::general_purpose::STANDARD;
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

fn figures(rendered: &[Rendered], o: &mut String) {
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

/// The section of `report --exact`: what the exact figures show, the wrong-verdict table and
/// the exact figures.
fn exact(r: &Results, rendered: &[Rendered], o: &mut String) {
    use dfstab::paper::ExactFigure;
    let figs: Vec<&ExactFigure> = r.exact_fig12.iter().chain(&r.exact_fig13).collect();
    let (Some(errors), false) = (r.verdict_errors.as_ref(), figs.is_empty()) else {
        return;
    };
    o.push_str(
        "<section id=\"exact\">\n<h2>The exact figures 12-13: where the describing function is \
         wrong</h2>\n",
    );
    let curves: Vec<_> = figs.iter().flat_map(|f| f.curves.iter()).collect();
    let branches: usize = curves.iter().map(|c| c.branches.len()).sum();
    let failed: usize = curves.iter().map(|c| c.failed_seeds.len()).sum();
    let mut kinds: Vec<(String, usize)> = Vec::new();
    for b in curves.iter().flat_map(|c| c.bifurcations.iter()) {
        let k = enum_name(b.kind);
        match kinds.iter_mut().find(|(n, _)| *n == k) {
            Some((_, c)) => *c += 1,
            None => kinds.push((k, 1)),
        }
    }
    let kinds_text = if kinds.is_empty() {
        "none".to_string()
    } else {
        kinds
            .iter()
            .map(|(k, c)| format!("{c} {k}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let errs = || {
        curves
            .iter()
            .flat_map(|c| c.branches.iter().flat_map(|b| b.df_error.iter()))
    };
    let sigma_err: Vec<f64> = errs().map(|e| e.sigma).collect();
    let w_err: Vec<f64> = errs().map(|e| e.w).collect();
    let range: f64 = figs
        .iter()
        .map(|f| (f.verdict_range.1 - f.verdict_range.0) * f.curves.len() as f64)
        .sum();
    let wrong: f64 = errors.iter().map(|e| e.piece.hi.a1 - e.piece.lo.a1).sum();
    let stopped = errors
        .iter()
        .filter(|e| e.piece.exact_branch_stopped)
        .count();
    let unresolved = errors.iter().filter(|e| !e.piece.resolved).count();
    let unmatched = errors
        .iter()
        .filter(|e| e.piece.df_branch_unmatched)
        .count();
    let established: Vec<_> = errors.iter().filter(|e| e.piece.established()).collect();
    let est_len: f64 = established
        .iter()
        .map(|e| e.piece.hi.a1 - e.piece.lo.a1)
        .sum();
    let settings = &figs[0].settings;
    o.push_str(&format!(
        "<p class=\"summary\" id=\"exact-summary\">{} curves (ξ = {}; every (a₀, ωₙ) of figures \
         12-13): {} exact branches, bifurcations located: {}; {} seeds without an exact orbit. \
         Describing-function error along the exact branches: {}; {}. Its verdict is wrong in {} \
         gain intervals covering {:.1} % of the a₁ range compared ({} of them edged by an exact \
         branch that stopped short, {} narrower than the resolution of their edges, {} holding a \
         describing-function cycle whose branch seeded no exact branch); established (none of \
         these): {} intervals, {:.1} % of the range.</p>\n",
        curves.len(),
        esc(&figs
            .iter()
            .map(|f| f.xi.to_string())
            .collect::<Vec<_>>()
            .join(", ")),
        branches,
        esc(&kinds_text),
        failed,
        median_max_text("|σ_DF/σ − 1|", sigma_err),
        median_max_text("|ω_DF/ω − 1|", w_err),
        errors.len(),
        if range > 0.0 {
            100.0 * wrong / range
        } else {
            0.0
        },
        stopped,
        unresolved,
        unmatched,
        established.len(),
        if range > 0.0 {
            100.0 * est_len / range
        } else {
            0.0
        },
    ));
    o.push_str(&format!(
        "<p>The paper draws figures 12-13 from the describing function alone and checks a few of \
         their points on the analog computer. Here every curve has its exact counterpart: the \
         periodic orbits of the nonlinear closed loop (the engine with its stops, no \
         describing-function approximation), seeded on each describing-function branch (at \
         a₁ = {} s where it passes, else mid-branch), continued in a₁ over ({}, {}] s \
         (pseudo-arclength, up to {} points a branch), with their Floquet stability and the \
         bifurcations where cycles appear, merge or change stability. The summary above says \
         what they show: how far the describing function's amplitudes and frequencies are off \
         along the true branches, and where its verdict changes what an engineer would conclude.\
         </p>\n",
        esc(&settings
            .seed_gains
            .iter()
            .map(|g| sig(*g, 4))
            .collect::<Vec<_>>()
            .join(", ")),
        sig(figs[0].verdict_range.0, 3),
        sig(figs[0].verdict_range.1, 3),
        settings.continuation.max_points,
    ));
    o.push_str(
        "<p><b>The verdict</b> is figure 11's, per rate gain: from the exact linear stability \
         (σ → 0) and the cycles on the line a₁ = const — <i>stable</i> (linearly stable, no \
         unstable cycle: every disturbance decays), <i>stable below</i> the lowest unstable cycle \
         (smaller disturbances decay, larger ones do not), <i>stable limit cycle</i> (linearly \
         unstable, the motion settles on the lowest stable cycle), <i>divergent</i> (linearly \
         unstable, no stable cycle). The describing function's verdict uses its branches with \
         the harmonic-balance stability, the exact verdict the exact branches with their Floquet \
         stability (for them <i>divergent</i> means no stable periodic orbit among those found: \
         the motion does not settle on a cycle, but may stay bounded, wandering on a torus or a \
         chaotic set, as at the worked example); it is wrong where the two verdicts are of \
         different kinds \
         (paper::exact::verdict_comparison). Interval edges are linear crossings (exact), \
         located bifurcations (to their bracket, about 1e-8 relative), interpolated stability \
         changes (to the farther neighbouring point) or branch ends and turns at a sample point \
         (to the a₁ step there); the resolution column gives that bound. Exact cycles that no \
         describing-function branch comes near are not found, so an exact verdict can miss a \
         cycle; an interval edged by an exact branch that stopped short (corrector failure or the \
         point limit) may be an artefact and is marked, as is one narrower than the sum of its \
         edges' resolutions (plus 1e-6 relative) and one holding a describing-function cycle \
         whose branch seeded no exact branch (its exact counterpart was not found); rows with \
         none of these marks are established (red), the others grey. The same rows are in <a href=\"verdict_errors.csv\">\
         verdict_errors.csv</a> and in results.json (<code>verdict_errors</code>).</p>\n",
    );
    o.push_str(
        "<div class=\"wide\"><table id=\"verdict-table\">\n<thead><tr><th>ξ</th><th>a₀</th>\
         <th>ωₙ [rad/s]</th><th>a₁ from [s]</th><th>± [s]</th><th>edge</th><th>a₁ to [s]</th>\
         <th>± [s]</th><th>edge</th><th>describing function (σ at a₁ sample)</th>\
         <th>exact (σ)</th><th>a₁ sample [s]</th><th>exact branch stopped</th><th>resolved</th><th>DF branch unmatched</th><th>established</th></tr></thead>\n\
         <tbody>\n",
    );
    for e in errors {
        let p = &e.piece;
        let cell = |v: &dfstab::balance::Verdict| {
            let (k, s, _) = crate::report::verdict_cells(v);
            let k = k.replace('_', " ");
            match s.parse::<f64>() {
                Ok(x) => format!("{k} ({})", sig(x, 4)),
                Err(_) => k,
            }
        };
        o.push_str(&format!(
            "<tr class=\"{}\"><td class=\"num\">{}</td><td class=\"num\">{}</td>\
             <td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td>\
             <td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td class=\"num\">{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"status\">{}</td></tr>\n",
            if p.established() { "fail" } else { "pending" },
            sig(e.xi, 4),
            sig(e.a0, 4),
            sig(e.wn, 4),
            sig(p.lo.a1, 5),
            sig(p.lo.resolution, 2),
            esc(&crate::report::edge_name(&p.lo).replace('_', " ")),
            sig(p.hi.a1, 5),
            sig(p.hi.resolution, 2),
            esc(&crate::report::edge_name(&p.hi).replace('_', " ")),
            esc(&cell(&p.df)),
            esc(&cell(&p.exact)),
            sig(p.a1_sample, 4),
            if p.exact_branch_stopped { "yes" } else { "no" },
            if p.resolved { "yes" } else { "no" },
            if p.df_branch_unmatched { "yes" } else { "no" },
            if p.established() { "yes" } else { "no" },
        ));
    }
    o.push_str("</tbody>\n</table></div>\n");
    for f in rendered.iter().filter(|f| is_exact_figure(f)) {
        figure_html(f, o);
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
    if r.worked_verify.is_some() {
        o.push_str(
            "<li><a href=\"#worked-verify\">The worked example against the simulation and the \
             exact orbits</a></li>\n",
        );
    }
    if r.checkpoints.is_some() {
        o.push_str(
            "<li><a href=\"#checkpoints\">Where the describing-function predictions and the \
             simulation disagree</a></li>\n",
        );
    }
    if r.verdict_errors.is_some() {
        o.push_str(
            "<li><a href=\"#exact\">The exact figures 12-13: where the describing function is \
             wrong</a><ul>\n",
        );
        for f in rendered.iter().filter(|f| is_exact_figure(f)) {
            o.push_str(&format!(
                "<li><a href=\"#fig-{}\">{}</a></li>\n",
                esc(f.id),
                esc(f.title)
            ));
        }
        o.push_str("</ul></li>\n");
    }
    o.push_str("<li><a href=\"#figures\">Figures</a><ul>\n");
    for f in rendered.iter().filter(|f| !is_exact_figure(f)) {
        o.push_str(&format!(
            "<li><a href=\"#fig-{}\">{}</a></li>\n",
            esc(f.id),
            esc(f.title)
        ));
    }
    o.push_str("</ul></li>\n<li><a href=\"#parameters\">Parameters</a></li>\n</ul></nav>\n");
    comparison(r, &mut o);
    worked_verify(r, &mut o);
    checkpoints(r, &mut o);
    exact(r, rendered, &mut o);
    figures(rendered, &mut o);
    parameters(r, &mut o);
    o.push_str("<pre id=\"selfcheck\" hidden></pre>\n");
    o.push_str(&format!("<script>{SELFCHECK}</script>\n</body>\n</html>\n"));
    o
}

fn opt_sig(v: Option<f64>, d: usize) -> String {
    v.map_or_else(|| "–".into(), |x| sig(x, d))
}

/// The page of `report --loop`: the loop, its linear stability, the limit cycles at its gain with
/// their time-domain checks, and every figure.
pub fn loop_page(r: &dfstab::loop_report::LoopReport, rendered: &[Rendered]) -> String {
    let s = &r.summary;
    let mut o = String::with_capacity(2_000_000);
    o.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    o.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    o.push_str("<title>dfstab report: your loop</title>\n");
    o.push_str(&format!(
        "<script>{ERROR_HOOK}</script>\n<style>{STYLE}</style>\n</head>\n<body>\n"
    ));
    o.push_str(&format!(
        "<header>\n<h1>Describing-function stability of your loop</h1>\n<p>Made by <code>{}</code> \
         with <code>dfstab report --loop FILE</code>. The loop is <code>e = −L(s) u</code>, \
         <code>u = N(e)</code>, with the {} as N, gain path <code>{}</code> = {}{}. Every number \
         below is computed; the data are in <a href=\"results.json\">results.json</a>.</p>\n</header>\n",
        esc(&r.generator),
        esc(&s.kind),
        esc(&s.gain_name),
        sig(s.gain, 6),
        s.a0.map_or_else(String::new, |a0| format!(", a0 = {}", sig(a0, 6))),
    ));
    o.push_str("<nav><h2>Contents</h2><ul>\n<li><a href=\"#loop\">The loop</a></li>\n");
    o.push_str("<li><a href=\"#cycles\">Limit cycles and their checks</a></li>\n");
    o.push_str("<li><a href=\"#figures\">Figures</a><ul>\n");
    for f in rendered {
        o.push_str(&format!(
            "<li><a href=\"#fig-{}\">{}</a></li>\n",
            esc(f.id),
            esc(f.title)
        ));
    }
    o.push_str("</ul></li>\n</ul></nav>\n");
    // The loop.
    o.push_str("<section id=\"loop\">\n<h2>The loop</h2>\n<table>\n<tbody>\n");
    let row = |o: &mut String, k: &str, v: String| {
        o.push_str(&format!(
            "<tr><th>{}</th><td>{}</td></tr>\n",
            esc(k),
            esc(&v)
        ));
    };
    row(&mut o, "L(s) numerator", poly_text(&s.num));
    row(&mut o, "L(s) denominator", poly_text(&s.den));
    row(&mut o, "poles of L", roots_text(&s.poles));
    row(&mut o, "zeros of L", roots_text(&s.zeros));
    row(&mut o, "order of the realisation", s.order.to_string());
    if let Some((b, sl, f)) = s.modes {
        row(
            &mut o,
            "vehicle",
            format!("{b} bending modes, {sl} slosh modes, {f} filters"),
        );
    }
    row(
        &mut o,
        "element",
        serde_json::to_string(&s.element).unwrap_or_default(),
    );
    match (&r.linear, &r.linear_note) {
        (Some(g), _) => {
            let iv = if g.stable.is_empty() {
                "none".to_string()
            } else {
                g.stable
                    .iter()
                    .map(|i| match i.hi {
                        Some(h) => format!("({}, {})", sig(i.lo, 6), sig(h, 6)),
                        None => format!("({}, ∞)", sig(i.lo, 6)),
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            row(&mut o, &format!("stable {} (linearised loop)", g.gain), iv);
            row(
                &mut o,
                "imaginary-axis crossings",
                g.crossings
                    .iter()
                    .map(|c| format!("{} = {} (ω = {})", g.gain, sig(c.a1, 6), sig(c.w, 6)))
                    .collect::<Vec<_>>()
                    .join("; "),
            );
        }
        (None, Some(n)) => row(&mut o, "linear stability", n.clone()),
        (None, None) => {}
    }
    if let Some(n) = &r.boundaries_note {
        row(&mut o, "boundaries", n.clone());
    }
    o.push_str("</tbody>\n</table>\n</section>\n");
    // Cycles.
    o.push_str(&format!(
        "<section id=\"cycles\">\n<h2>Limit cycles and their checks</h2>\n<p>Harmonic balance at \
         {} = {} (linearly {}; verdict <code>{}</code>), every cycle checked in the time domain: a \
         stable one by a run from its linearised cycle, an unstable one by bisection of the basin \
         threshold and the saddle cycle found exactly between the runs either side. Errors are \
         <code>simulated / predicted − 1</code>; the exact orbit is that of the run (stable) or the \
         saddle (unstable), with its largest Floquet multiplier |μ|.</p>\n",
        esc(&s.gain_name),
        sig(s.gain, 6),
        match r.case.linearly_stable {
            Some(true) => "stable",
            Some(false) => "unstable",
            None => "undefined",
        },
        esc(&enum_name(r.case.verdict)),
    ));
    o.push_str(
        "<div class=\"wide\"><table id=\"loop-verify-table\">\n<thead><tr><th>predicted</th>\
         <th>amplitude</th><th>ω</th><th>branch</th><th>verdict</th><th>outcome</th>\
         <th>threshold</th><th>amplitude err</th><th>ω err</th><th>exact orbit amplitude, ω</th>\
         <th>|μ|</th><th>orbit</th></tr></thead>\n<tbody>\n",
    );
    for v in &r.verify {
        let outcome = match (&v.simulated, v.threshold_outcomes) {
            (Some(sim), _) => enum_name(sim.outcome),
            (None, Some((a, b))) => format!("{}/{}", enum_name(a), enum_name(b)),
            _ => "–".into(),
        };
        let orbit = v.orbit.as_ref().map_or_else(
            || {
                (
                    v.orbit_note.clone().unwrap_or_else(|| "–".into()),
                    "–".into(),
                    "–".into(),
                )
            },
            |ob| {
                (
                    format!("{}, {}", sig(ob.amplitude, 5), sig(ob.w, 5)),
                    sig(ob.spectral_radius, 4),
                    enum_name(ob.stability),
                )
            },
        );
        o.push_str(&format!(
            "<tr><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td>\
             <td>{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>\
             <td class=\"num\">{}</td><td>{}</td><td class=\"num\">{}</td><td>{}</td></tr>\n",
            if v.predicted_stable {
                "stable"
            } else {
                "unstable"
            },
            sig(v.predicted_amplitude, 5),
            sig(v.predicted_w, 5),
            esc(&v.branch.map(|b| b.to_string()).unwrap_or_default()),
            esc(&enum_name(v.verdict)),
            esc(&outcome),
            opt_sig(v.threshold_amplitude, 5),
            pct(v.amplitude_error),
            pct(v.w_error),
            esc(&orbit.0),
            orbit.1,
            esc(&orbit.2),
        ));
    }
    if r.verify.is_empty() {
        o.push_str("<tr><td colspan=\"12\">no limit cycle at this gain</td></tr>\n");
    }
    o.push_str("</tbody>\n</table></div>\n</section>\n");
    figures(rendered, &mut o);
    o.push_str("<pre id=\"selfcheck\" hidden></pre>\n");
    o.push_str(&format!("<script>{SELFCHECK}</script>\n</body>\n</html>\n"));
    o
}
