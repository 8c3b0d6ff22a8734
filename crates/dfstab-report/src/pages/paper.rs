//! The paper's report page `index.html`: every figure, the comparison with the paper and the
//! parameters used. It only formats a [`Results`] and the rendered figures.
//!
//! Sections appear only when their data exist: the simulation checkpoints ("where the
//! describing-function predictions and the simulation disagree", `Results::checkpoints`) follow the
//! comparison table; the exact figures of `--exact` have a section of their own
//! ([`super::exact`]).

use dfstab::paper::checks::Status;
use dfstab::paper::Results;
use dfstab::verify::Agreement as V;

use super::{
    figures, fmt_opt, head, is_exact_figure, median_max_text, pct, poly_text, roots_text, tail,
};
use crate::format::{enum_name, esc, short, sig};
use crate::plots::Rendered;

fn comparison(r: &Results, o: &mut String) {
    o.push_str("<section id=\"comparison\">\n<h2>Comparison with the paper</h2>\n");
    o.push_str(&format!(
        "<p class=\"summary\" id=\"comparison-summary\">{}</p>\n",
        esc(&checks_line(r))
    ));
    o.push_str(
        "<p>One row per number the paper states. Difference = (dfstab − paper)/|paper|; a row passes \
         when its magnitude is within the tolerance. Values read off the paper's figure 8 carry a 15 % \
         tolerance, those its text reads off the figure-10 construction 5 %; a stability must match \
         exactly. Rows marked known discrepancy fail their tolerance for the reason in their note.</p>\n",
    );
    o.push_str(
        "<div class=\"wide\"><table id=\"comparison-table\">\n<thead><tr><th>quantity</th><th>unit</th><th>paper</th>\
         <th>dfstab</th><th>difference</th><th>tolerance</th><th>result</th><th>source</th><th>note</th></tr></thead>\n<tbody>\n",
    );
    for c in &r.checks {
        let tolerance = if c.tolerance < 1e-6 {
            "exact".to_string()
        } else {
            format!("{:.0} %", c.tolerance * 100.0)
        };
        let known = c.known_discrepancy && c.status == Status::Fail;
        let status = if known {
            "fail (known discrepancy)"
        } else {
            c.status.as_str()
        };
        o.push_str(&format!(
            "<tr id=\"check-{}\" class=\"{}\"><td>{}</td><td>{}</td><td class=\"num\">{}</td>\
             <td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>\
             <td class=\"status\">{}</td><td>{}</td><td class=\"note\">{}</td></tr>\n",
            esc(&c.id),
            if known { "known" } else { c.status.as_str() },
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
    o.push_str("</tbody>\n</table></div>\n</section>\n");
}

/// The line that sums up the comparison with the paper: how many checks pass, and that the ones
/// that fail are the known discrepancies explained in their notes (or how many are not).
pub fn checks_line(r: &Results) -> String {
    let count = |s: Status| r.checks.iter().filter(|c| c.status == s).count();
    let (pass, fail, pending) = (
        count(Status::Pass),
        count(Status::Fail),
        count(Status::Pending),
    );
    let known = r
        .checks
        .iter()
        .filter(|c| c.status == Status::Fail && c.known_discrepancy)
        .count();
    let mut t = format!("{pass} of {} checks pass", r.checks.len());
    if fail > 0 {
        t.push_str(&match (fail, known) {
            (1, 1) => "; 1 fails by a known discrepancy, explained in its note".to_string(),
            (f, k) if f == k => {
                format!("; the other {f} fail by known discrepancies, each explained in its note")
            }
            (f, 0) => format!("; {} fail{}", f, if f == 1 { "s" } else { "" }),
            (f, k) => format!(
                "; {f} fail: {k} by known discrepancies (explained in their notes), {} not",
                f - k
            ),
        });
    }
    if pending > 0 {
        t.push_str(&format!(
            "; {} pending (analysis not yet in dfstab)",
            pending
        ));
    }
    t.push('.');
    t
}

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

/// A pair of numbers `a, b` (4 significant digits, a dash for a missing one).
fn pair(a: Option<f64>, b: Option<f64>) -> String {
    format!("{}, {}", fmt_opt(a), fmt_opt(b))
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
        short(p.gain_phase_a0, 4),
        short(p.loop_wn, 4),
        short(p.loop_xi, 4)
    ));
    o.push_str(
        "<div class=\"wide\"><table id=\"worked-verify-table\">\n<thead><tr><th>β_l [deg]</th>\
         <th>a₁ [s]</th><th>DF branch</th><th>predicted</th><th>σ, ω predicted</th>\
         <th>simulated outcome</th><th>σ, ω simulated (saddle)</th><th>Δσ/σ, Δω/ω</th>\
         <th>threshold σ</th><th>exact orbit σ, ω</th><th>Floquet ρ</th><th>stability agrees</th>\
         </tr></thead>\n<tbody>\n",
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
             <td>{}</td><td class=\"num\">{}</td><td>{}</td><td class=\"num\">{}</td>\
             <td class=\"num\">{}, {}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>\
             <td>{}</td><td class=\"status\">{}</td></tr>\n",
            short(w.beta_limit_deg, 4),
            sig(v.gain, 4),
            esc(&v.branch.map_or_else(|| "—".to_string(), |b| b.to_string())),
            if stable { "stable" } else { "unstable" },
            pair(Some(v.predicted_ratio()), Some(v.predicted_w)),
            esc(&outcome),
            pair(
                sim.and_then(|s| s.sigma())
                    .or(saddle.and_then(|o| o.sigma())),
                sim.and_then(|s| s.w).or(saddle.map(|o| o.w))
            ),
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

/// Whether a checkpoint's verdict agrees with the describing function's prediction.
fn agrees(v: V) -> bool {
    matches!(
        v,
        V::Confirmed | V::ConfirmedNotPeriodic | V::ThresholdFound
    )
}

/// The verdicts of the checkpoints in table order, with their names and what they mean.
const VERDICTS: [(V, &str, &str); 7] = [
    (
        V::Confirmed,
        "confirmed",
        "stable prediction; the run settles on a cycle within 10 % of the predicted σ and ω",
    ),
    (
        V::ConfirmedNotPeriodic,
        "confirmed (sustained, not periodic)",
        "stable prediction; the run oscillates within 10 % without settling exactly",
    ),
    (
        V::Mismatch,
        "mismatch",
        "stable prediction; the run oscillates, but σ or ω is off by more than 10 %",
    ),
    (
        V::NotSustained,
        "not sustained",
        "stable prediction; the run decays or diverges",
    ),
    (
        V::ThresholdFound,
        "threshold found",
        "unstable prediction; the start amplitude has a threshold between decay and growth",
    ),
    (
        V::NoThreshold,
        "no threshold",
        "unstable prediction; no threshold of the start amplitude was found",
    ),
    (
        V::NoExactOrbit,
        "no exact orbit",
        "unstable prediction; the outcome changes only at the dead band's edge and no unstable orbit exists near it",
    ),
];

/// How far off a checkpoint is, for ranking the worst rows of a verdict: the larger relative
/// error in `sigma` and `w`, else the threshold's; `None` without either.
fn badness(c: &dfstab::paper::Checkpoint) -> Option<f64> {
    let v = &c.row.row;
    let e = v
        .amplitude_error
        .into_iter()
        .chain(v.w_error)
        .map(f64::abs)
        .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))));
    e.or(v.threshold_error.map(f64::abs))
}

/// The checkpoints shown as the worst of each verdict: per verdict, the (up to) `n` with the
/// largest `badness` (in table order where it is undefined), as indices into `cps`.
pub fn worst_checkpoints(cps: &[dfstab::paper::Checkpoint], n: usize) -> Vec<usize> {
    let mut out = Vec::new();
    for (verdict, _, _) in VERDICTS {
        let mut idx: Vec<usize> = (0..cps.len())
            .filter(|&i| cps[i].row.row.verdict == verdict)
            .collect();
        idx.sort_by(|&a, &b| {
            let (ea, eb) = (badness(&cps[a]), badness(&cps[b]));
            eb.unwrap_or(f64::NEG_INFINITY)
                .total_cmp(&ea.unwrap_or(f64::NEG_INFINITY))
                .then(a.cmp(&b))
        });
        // For verdicts that agree, the rows worth a look are the ones with the largest errors;
        // a verdict without any error value shows its first rows.
        idx.truncate(if agrees(verdict) { n.min(3) } else { n });
        out.extend(idx);
    }
    out
}

/// One row of a checkpoint table (`id` the row's anchor).
fn checkpoint_row(c: &dfstab::paper::Checkpoint, id: &str, lead: &str, o: &mut String) {
    let b = &c.row;
    let v = &b.row;
    let sim = v.simulated.as_ref();
    let outcome = outcome_text(v);
    let saddle = v.orbit.as_ref().filter(|_| !v.predicted_stable);
    let (orbit_sw, rho) = orbit_cells(v);
    let class = if agrees(v.verdict) { "pass" } else { "fail" };
    let threshold = match (v.threshold_sigma(), v.threshold_error) {
        (Some(t), Some(e)) => format!("{} ({})", sig(t, 4), pct(Some(e))),
        (Some(t), None) => sig(t, 4),
        _ => "—".into(),
    };
    o.push_str(&format!(
        "<tr id=\"{id}\" class=\"{class}\">{lead}<td class=\"num\">{}, {}, {}</td>\
         <td class=\"num\">{}</td><td>{} {}</td><td>{}</td><td class=\"num\">{}</td>\
         <td class=\"num\">{}, {}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>\
         <td>{}</td><td class=\"status\">{}</td></tr>\n",
        short(c.xi, 4),
        short(c.a0, 4),
        short(c.wn, 4),
        sig(v.gain, 4),
        if v.predicted_stable {
            "stable"
        } else {
            "unstable"
        },
        pair(Some(v.predicted_ratio()), Some(v.predicted_w)),
        esc(&outcome),
        pair(
            sim.and_then(|s| s.sigma())
                .or(saddle.and_then(|o| o.sigma())),
            sim.and_then(|s| s.w).or(saddle.map(|o| o.w))
        ),
        pct(v.amplitude_error),
        pct(v.w_error),
        threshold,
        esc(&orbit_sw),
        esc(&rho),
        esc(&enum_name(v.verdict).replace('_', " ")),
    ));
}

/// The header cells of a checkpoint table (after `lead`).
fn checkpoint_head(lead: &str) -> String {
    format!(
        "<thead><tr>{lead}<th>ξ, a₀, ωₙ [rad/s]</th><th>a₁ [s]</th>\
         <th>predicted: stability σ, ω</th><th>simulated outcome</th>\
         <th>σ, ω simulated (saddle)</th><th>Δσ/σ, Δω/ω</th><th>threshold σ (Δ/σ)</th>\
         <th>exact orbit σ, ω</th><th>Floquet ρ</th><th>verdict</th></tr></thead>\n"
    )
}

fn checkpoints(r: &Results, o: &mut String) {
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
    let agreeing = cps.iter().filter(|c| agrees(c.row.row.verdict)).count();
    let with_orbit = cps.iter().filter(|c| c.row.row.orbit.is_some()).count();
    let stability_agrees = cps
        .iter()
        .filter(|c| c.row.row.stability_agrees == Some(true))
        .count();
    let stable_but_unstable = cps
        .iter()
        .filter(|c| c.row.row.predicted_stable && c.row.row.stability_agrees == Some(false))
        .count();
    let kinds = |agree: bool| {
        VERDICTS
            .iter()
            .filter(|(v, _, _)| agrees(*v) == agree && count(*v) > 0)
            .map(|(v, name, _)| format!("{} {name}", count(*v)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let disagreeing = cps.len() - agreeing;
    o.push_str(&format!(
        "<p class=\"summary\" id=\"checkpoint-summary\">{} along the branches of figures 12-13 \
         (ξ = {}): {} agree with the describing function's prediction ({}){}. Exact periodic \
         orbits found for {} rows: their Floquet stability agrees with harmonic balance in {}; {} \
         stable {} unstable orbits.</p>\n",
        super::count(cps.len(), "simulation checkpoint"),
        esc(&xis.join(", ")),
        agreeing,
        esc(&kinds(true)),
        if disagreeing > 0 {
            format!(", {disagreeing} do not ({})", esc(&kinds(false)))
        } else {
            String::new()
        },
        with_orbit,
        stability_agrees,
        stable_but_unstable,
        if stable_but_unstable == 1 {
            "prediction is an"
        } else {
            "predictions are"
        },
    ));
    // Counts and errors by verdict.
    let errors = |v: V| -> String {
        let rows = || cps.iter().filter(move |c| c.row.row.verdict == v);
        let parts: Vec<String> = match v {
            V::ThresholdFound => vec![median_max_text(
                "|threshold − σ|/σ",
                rows().filter_map(|c| c.row.row.threshold_error).collect(),
            )],
            V::Confirmed | V::ConfirmedNotPeriodic | V::Mismatch => vec![
                median_max_text(
                    "|Δσ|/σ",
                    rows().filter_map(|c| c.row.row.amplitude_error).collect(),
                ),
                median_max_text("|Δω|/ω", rows().filter_map(|c| c.row.row.w_error).collect()),
            ],
            V::NotSustained | V::NoThreshold | V::NoExactOrbit => vec!["—".to_string()],
        };
        parts.join("; ")
    };
    o.push_str(
        "<div class=\"wide\"><table id=\"checkpoint-counts\" class=\"summary-table\" \
         data-summary=\"checkpoint counts\">\n<thead><tr><th>verdict</th><th>rows</th>\
         <th>meaning</th><th>error (median, max)</th></tr></thead>\n<tbody>\n",
    );
    for (v, name, meaning) in VERDICTS {
        let class = if agrees(v) { "pass" } else { "fail" };
        o.push_str(&format!(
            "<tr class=\"{class}\"><td class=\"status\">{}</td><td class=\"num\">{}</td><td>{}</td>\
             <td>{}</td></tr>\n",
            esc(name),
            count(v),
            esc(meaning),
            esc(&errors(v)),
        ));
    }
    o.push_str("</tbody>\n</table></div>\n");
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
    // The worst rows of each verdict, linked to their row in the full table.
    let worst = worst_checkpoints(cps, 5);
    o.push_str(&format!(
        "<h3 id=\"checkpoint-worst\">The worst rows of each verdict</h3>\n<p>Of the rows that \
         disagree, up to five per verdict (those off the most first); of those that agree, the \
         three with the largest errors. {} of {} rows; the row number links to the row in the \
         full table below.</p>\n",
        worst.len(),
        cps.len()
    ));
    o.push_str(&format!(
        "<div class=\"wide\"><table id=\"checkpoint-worst-table\">\n{}<tbody>\n",
        checkpoint_head("<th>row</th>")
    ));
    for &i in &worst {
        let lead = format!(
            "<td class=\"num\"><a href=\"#cp-{}\">{}</a></td>",
            i + 1,
            i + 1
        );
        checkpoint_row(&cps[i], &format!("worst-{}", i + 1), &lead, o);
    }
    o.push_str("</tbody>\n</table></div>\n");
    o.push_str(&format!(
        "<details id=\"checkpoint-details\">\n<summary>All {} checkpoints (the table of \
         checkpoints.csv)</summary>\n<div class=\"wide\"><table id=\"checkpoint-table\">\n{}<tbody>\n",
        cps.len(),
        checkpoint_head("<th>row</th>")
    ));
    for (i, c) in cps.iter().enumerate() {
        let lead = format!("<td class=\"num\">{}</td>", i + 1);
        checkpoint_row(c, &format!("cp-{}", i + 1), &lead, o);
    }
    o.push_str("</tbody>\n</table></div>\n</details>\n</section>\n");
}

fn parameters(r: &Results, o: &mut String) {
    let p = &r.parameters;
    o.push_str("<section id=\"parameters\">\n<h2>Parameters</h2>\n");
    o.push_str(&format!(
        "<h3>Vehicle <code>{}</code> (eqs. 1-2; lengths in inches)</h3>\n",
        esc(&r.vehicle.name)
    ));
    o.push_str(
        "<div class=\"wide\"><table id=\"vehicle-table\"><thead><tr><th>coefficient</th><th>value</th><th>unit</th>\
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
    o.push_str("</tbody></table></div>\n");
    let pl = &r.plant;
    o.push_str(&format!(
        "<p id=\"plant\">Plant θ/γ = A(s)/C(s) (eq. 21, common factors cancelled): A(s) = {}, \
         C(s) = {}; zeros {}; poles {} (1/s).</p>\n",
        esc(&poly_text(&pl.num)),
        esc(&poly_text(&pl.den)),
        esc(&roots_text(&pl.zeros)),
        esc(&roots_text(&pl.poles)),
    ));
    o.push_str("<h3>Analyses</h3>\n<div class=\"wide\"><table id=\"analysis-table\"><tbody>\n");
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
    o.push_str("</tbody></table></div>\n</section>\n");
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
    if let Some(entry) = super::margins::nav(r) {
        o.push_str(&entry);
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
    super::margins::section(r, &mut o);
    super::exact::section(r, rendered, &mut o);
    figures(rendered, &mut o);
    parameters(r, &mut o);
    tail(&mut o);
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_summary_line_says_the_failures_are_the_known_discrepancies() {
        let r = crate::figure_checks::paper();
        assert_eq!(
            checks_line(r),
            "8 of 11 checks pass; the other 3 fail by known discrepancies, each explained in \
             its note."
        );
        // Were one of them not a known discrepancy, the line would say so.
        let mut r2 = r.clone();
        let c = r2
            .checks
            .iter_mut()
            .find(|c| c.status == Status::Fail)
            .unwrap();
        c.known_discrepancy = false;
        assert_eq!(
            checks_line(&r2),
            "8 of 11 checks pass; 3 fail: 2 by known discrepancies (explained in their notes), \
             1 not."
        );
        for c in &mut r2.checks {
            c.known_discrepancy = false;
        }
        r2.checks[0].status = Status::Pending;
        assert_eq!(
            checks_line(&r2),
            "7 of 11 checks pass; 3 fail; 1 pending (analysis not yet in dfstab)."
        );
    }

    #[test]
    fn the_worst_rows_are_the_farthest_off_of_each_verdict() {
        let cps = crate::figure_checks::paper().checkpoints.as_ref().unwrap();
        let worst = worst_checkpoints(cps, 5);
        for (verdict, _, _) in VERDICTS {
            let all: Vec<usize> = (0..cps.len())
                .filter(|&i| cps[i].row.row.verdict == verdict)
                .collect();
            let shown: Vec<usize> = worst
                .iter()
                .copied()
                .filter(|&i| cps[i].row.row.verdict == verdict)
                .collect();
            let cap = if agrees(verdict) { 3 } else { 5 };
            assert_eq!(shown.len(), all.len().min(cap), "{verdict:?}");
            // Nothing left out is farther off than what is shown.
            let least = shown
                .iter()
                .filter_map(|&i| badness(&cps[i]))
                .fold(f64::INFINITY, f64::min);
            for i in all.iter().filter(|i| !shown.contains(i)) {
                assert!(
                    badness(&cps[*i]).is_none_or(|b| b <= least),
                    "{verdict:?} {i}"
                );
            }
        }
        // The page links each of them to its row of the full table, which is collapsed.
        let html = page(crate::figure_checks::paper(), &[]);
        for &i in &worst {
            assert!(html.contains(&format!("href=\"#cp-{}\"", i + 1)));
            assert!(html.contains(&format!("<tr id=\"cp-{}\"", i + 1)));
        }
        let details = html.find("<details id=\"checkpoint-details\">").unwrap();
        assert!(html.find("id=\"checkpoint-table\"").unwrap() > details);
        assert!(html.find("id=\"checkpoint-worst-table\"").unwrap() < details);
    }
}
