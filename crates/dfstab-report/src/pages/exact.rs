//! The section of `report --exact` in the paper's report page: what the exact figures show, the
//! gain intervals where the describing function's verdict is wrong, and the exact figures.

use dfstab::paper::Results;

use super::{figure_html, is_exact_figure, median_max_text};
use crate::format::{enum_name, esc, sig};
use crate::plots::Rendered;

/// The section of `report --exact`: what the exact figures show, the wrong-verdict table and
/// the exact figures.
pub(super) fn section(r: &Results, rendered: &[Rendered], o: &mut String) {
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
            let (k, s, _) = crate::document::verdict_cells(v);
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
            esc(&crate::document::edge_name(&p.lo).replace('_', " ")),
            sig(p.hi.a1, 5),
            sig(p.hi.resolution, 2),
            esc(&crate::document::edge_name(&p.hi).replace('_', " ")),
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
