//! The paper's report page `index.html`: every figure, the comparison with the paper and the
//! parameters used. It only formats a [`Results`] and the rendered figures.
//!
//! Sections appear only when their data exist: the simulation checkpoints ("where the
//! describing-function predictions and the simulation disagree", `Results::checkpoints`) follow the
//! comparison table; the exact figures of `--exact` have a section of their own
//! ([`super::exact`]).

use dfstab::paper::checks::Status;
use dfstab::paper::Results;

use super::{
    figures, fmt_opt, head, is_exact_figure, median_max_text, pct, poly_text, roots_text, tail,
};
use crate::format::{enum_name, esc, sig};
use crate::plots::Rendered;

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
                format!("{}, {}", sig(o.sigma().unwrap_or(f64::NAN), 4), sig(o.w, 4)),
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
            fmt_opt(
                sim.and_then(|s| s.sigma())
                    .or(saddle.and_then(|o| o.sigma()))
            ),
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
    let confirmed = |c: &&dfstab::paper::Checkpoint| {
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
        let sigma_sim = fmt_opt(
            sim.and_then(|s| s.sigma())
                .or(saddle.and_then(|o| o.sigma())),
        );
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
    let mut o = head(
        "dfstab report: Lester (1965), NASA TN D-3035, reproduced",
        2_000_000,
    );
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
    super::exact::section(r, rendered, &mut o);
    figures(rendered, &mut o);
    parameters(r, &mut o);
    tail(&mut o);
    o
}
