//! The page of a loop's report (`report --loop`): the loop, its linear stability, the limit cycles
//! at its gain with their time-domain checks, and every figure.

use dfstab::balance::Verdict;
use dfstab::loop_report::LoopReport;
use dfstab::verify::Agreement;

use super::{count, figures, head, opt_sig, pct, poly_text, roots_text, tail};
use crate::format::{enum_name, esc, fields_text, short, sig};
use crate::plots::Rendered;

/// The verdict of harmonic balance in words, with its amplitude (`sigma = beta0/beta_l` for an
/// engine loop, the amplitude of `e` otherwise) and frequency.
pub fn verdict_text(v: &Verdict, engine: bool) -> String {
    let amp = |x: f64| {
        if engine {
            format!("σ = {}", short(x, 4))
        } else {
            format!("amplitude {}", short(x, 4))
        }
    };
    match *v {
        Verdict::Stable => "stable: every disturbance decays".into(),
        Verdict::StableBelow { sigma } => format!(
            "stable below the unstable limit cycle at {}: smaller disturbances decay, larger ones \
             do not",
            amp(sigma)
        ),
        Verdict::StableLimitCycle { sigma, w } => format!(
            "settles on the stable limit cycle ({}, ω = {} rad/s)",
            amp(sigma),
            short(w, 4)
        ),
        Verdict::Divergent => "divergent: no stable limit cycle holds the motion".into(),
    }
}

/// The line that sums up a loop's report: the linear stability at the gain, the limit cycles,
/// the verdict, and what the time domain says of them.
pub fn summary_line(r: &LoopReport) -> String {
    let s = &r.summary;
    let engine = s.element.is_engine();
    let lin = match r.case.linearly_stable {
        Some(true) => "the linearised loop is stable",
        Some(false) => "the linearised loop is unstable",
        None => "the element has no linearisation",
    };
    let cycles = &r.case.limit_cycles.cycles;
    let list: Vec<String> = cycles
        .iter()
        .map(|c| {
            format!(
                "{} at amplitude {}, ω = {} rad/s",
                enum_name(c.stability),
                short(c.sigma * crate::plots::loops::scale(r), 4),
                short(c.w, 4)
            )
        })
        .collect();
    let cycles_text = if cycles.is_empty() {
        "no limit cycle".to_string()
    } else {
        format!(
            "{} ({})",
            count(cycles.len(), "limit cycle"),
            list.join("; ")
        )
    };
    let checked = r.verify.len();
    let confirmed = r
        .verify
        .iter()
        .filter(|v| {
            matches!(
                v.verdict,
                Agreement::Confirmed | Agreement::ConfirmedNotPeriodic | Agreement::ThresholdFound
            )
        })
        .count();
    let time = if checked == 0 {
        String::new()
    } else {
        format!(
            " Checked in the time domain: {confirmed} of {checked} {} the prediction.",
            if confirmed == 1 {
                "agrees with"
            } else {
                "agree with"
            }
        )
    };
    format!(
        "At {} = {}, {lin}; harmonic balance finds {cycles_text}. Verdict: {}.{time}",
        s.gain_name,
        short(s.gain, 6),
        verdict_text(&r.case.verdict, engine),
    )
}

/// The page of `report --loop`: the loop, its linear stability, the limit cycles at its gain with
/// their time-domain checks, and every figure.
pub fn page(r: &LoopReport, rendered: &[Rendered]) -> String {
    let s = &r.summary;
    let mut o = head("dfstab report: your loop", 2_000_000);
    o.push_str(&format!(
        "<header>\n<h1>Describing-function stability of your loop</h1>\n<p>Made by <code>{}</code> \
         with <code>dfstab report --loop FILE</code>. The loop is <code>e = −L(s) u</code>, \
         <code>u = N(e)</code>, with the {} as N, gain path <code>{}</code> = {}{}. Every number \
         below is computed; the data are in <a href=\"results.json\">results.json</a>.</p>\n\
         <p class=\"summary\" id=\"loop-summary\">{}</p>\n</header>\n",
        esc(&r.generator),
        esc(&s.kind),
        esc(&s.gain_name),
        short(s.gain, 6),
        s.a0.map_or_else(String::new, |a0| format!(", a0 = {}", short(a0, 6))),
        esc(&summary_line(r)),
    ));
    o.push_str("<nav><h2>Contents</h2><ul>\n<li><a href=\"#loop\">The loop</a></li>\n");
    o.push_str("<li><a href=\"#cycles\">Limit cycles and their checks</a></li>\n");
    o.push_str("<li><a href=\"#margins\">Stability margins</a></li>\n");
    o.push_str(&super::rate_limit::nav(r.rate_limit.as_ref()));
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
    o.push_str(
        "<section id=\"loop\">\n<h2>The loop</h2>\n<div class=\"wide\"><table id=\"loop-table\" \
         data-summary=\"the loop\">\n<tbody>\n",
    );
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
    let fields = fields_text(&s.element);
    row(
        &mut o,
        "element",
        if fields.is_empty() {
            s.kind.clone()
        } else {
            format!("{}: {fields}", s.kind)
        },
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
                if g.crossings.is_empty() {
                    "none".to_string()
                } else {
                    g.crossings
                        .iter()
                        .map(|c| format!("{} = {} (ω = {})", g.gain, short(c.a1, 6), short(c.w, 6)))
                        .collect::<Vec<_>>()
                        .join("; ")
                },
            );
        }
        (None, Some(n)) => row(&mut o, "linear stability", n.clone()),
        (None, None) => {}
    }
    if let Some(n) = &r.boundaries_note {
        row(&mut o, "boundaries", n.clone());
    }
    o.push_str("</tbody>\n</table></div>\n</section>\n");
    // Cycles.
    o.push_str(&format!(
        "<section id=\"cycles\">\n<h2>Limit cycles and their checks</h2>\n<p>Harmonic balance at \
         {} = {} (the linearised loop {}; verdict: {}), every cycle checked in the time domain: a \
         stable one by a run from its linearised cycle, an unstable one by bisection of the basin \
         threshold and the saddle cycle found exactly between the runs either side. Errors are \
         <code>simulated / predicted − 1</code>; the exact orbit is that of the run (stable) or the \
         saddle (unstable), with its largest Floquet multiplier |μ|.</p>\n",
        esc(&s.gain_name),
        short(s.gain, 6),
        match r.case.linearly_stable {
            Some(true) => "stable",
            Some(false) => "unstable",
            None => "undefined",
        },
        esc(&verdict_text(
            &r.case.verdict,
            s.element.is_engine()
        )),
    ));
    o.push_str(
        "<div class=\"wide\"><table id=\"loop-verify-table\">\n<thead><tr><th>predicted</th>\
         <th>amplitude</th><th>ω</th><th>branch</th><th>verdict</th><th>outcome</th>\
         <th>threshold</th><th>amplitude err</th><th>ω err</th><th>exact orbit amplitude, ω</th>\
         <th>|μ|</th><th>orbit</th></tr></thead>\n<tbody>\n",
    );
    for v in &r.verify {
        let outcome = match (&v.simulated, v.threshold_outcomes) {
            (Some(sim), _) => enum_name(sim.outcome).replace('_', " "),
            (None, Some((a, b))) => format!(
                "{} below / {} above",
                enum_name(a).replace('_', " "),
                enum_name(b).replace('_', " ")
            ),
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
            esc(&enum_name(v.verdict).replace('_', " ")),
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
    super::margins::loop_section(r.margins.as_ref(), r.margins_note.as_deref(), &mut o);
    super::rate_limit::section(r.rate_limit.as_ref(), &s.gain_name, &mut o);
    figures(rendered, &mut o);
    tail(&mut o);
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_summary_and_the_verdict_read_as_words() {
        let loops = crate::figure_checks::loops();
        let sat = summary_line(&loops[0]);
        assert_eq!(
            sat,
            "At k = 12, the linearised loop is unstable; harmonic balance finds 1 limit cycle \
             (stable at amplitude 2.475, ω = 1.414 rad/s). Verdict: settles on the stable limit \
             cycle (amplitude 2.475, ω = 1.414 rad/s). Checked in the time domain: 1 of 1 agrees \
             with the prediction."
        );
        let veh = summary_line(&loops[1]);
        assert!(veh.contains("finds 2 limit cycles ("), "{veh}");
        assert!(
            veh.contains("Verdict: settles on the stable limit cycle (σ = "),
            "{veh}"
        );
        assert_eq!(
            verdict_text(&Verdict::StableBelow { sigma: 1.5 }, true),
            "stable below the unstable limit cycle at σ = 1.5: smaller disturbances decay, \
             larger ones do not"
        );
        // The page's loop table names the element in words, not as JSON.
        let html = page(&loops[0], &[]);
        assert!(html.contains("<td>saturation: breakpoint = 1, slope = 1</td>"));
        assert!(!html.contains("&quot;kind&quot;") && !html.contains("<code></code>"));
    }
}
