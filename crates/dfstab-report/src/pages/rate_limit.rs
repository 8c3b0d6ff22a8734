//! The loop page's rate-limit section (issue 24 item 6): for a loop whose nonlinearity has a
//! rate limiter, the limit cycles with and without it by describing function, the exact orbits
//! with it and harmonic balance's error against them ([`dfstab::loop_report::rate_limit`]).

use dfstab::loop_report::{RateCycle, RateLimitSection};

use super::pct;
use crate::format::{enum_name, esc, sig};

/// The section's id (the contents entry links to it).
pub const ID: &str = "rate-limit";

/// The contents entry, when the section is there.
pub fn nav(s: Option<&RateLimitSection>) -> String {
    s.map_or_else(String::new, |_| {
        format!(
            "<li><a href=\"#{ID}\">The rate limit: describing function and exact orbits</a></li>\n"
        )
    })
}

fn cycles_text(cs: &[RateCycle]) -> String {
    if cs.is_empty() {
        return "none".into();
    }
    cs.iter()
        .map(|c| {
            format!(
                "{}, {} ({})",
                sig(c.amplitude, 5),
                sig(c.w, 5),
                enum_name(c.stability)
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// The section (nothing when the loop has no rate limiter).
pub fn section(s: Option<&RateLimitSection>, gain_name: &str, o: &mut String) {
    let Some(s) = s else {
        return;
    };
    o.push_str(&format!(
        "<section id=\"{ID}\">\n<h2>The rate limit: describing function and exact orbits</h2>\n\
         <p>The loop's nonlinearity has a rate limiter ({}/s in the units of its input e; for a \
         vehicle, <code>[engine] rate_limit_deg_s</code> on the command β<sub>c</sub>, rad). \
         Harmonic balance without it (the nonlinearity <code>{}</code>) and with it (the chain's \
         describing function from its exact steady state), and the exact periodic orbit with it \
         that a run of the loop from its stable predicted cycle settles on (Newton on the return \
         map, Floquet multipliers). Amplitudes of e, frequencies in rad/s; errors are \
         <code>predicted / exact − 1</code> of the stable cycle with the limit. The figure \
         <a href=\"#fig-looprate\">looprate</a> draws the boundaries of both against the \
         gain.</p>\n<div class=\"wide\"><table id=\"rate-limit-table\">\n<thead><tr><th>{}</th>\
         <th>harmonic balance without the limit: amplitude, ω</th><th>with the limit</th>\
         <th>exact orbit with the limit: amplitude, ω</th><th>|μ|</th><th>amplitude err</th>\
         <th>ω err</th></tr></thead>\n<tbody>\n",
        sig(s.rate, 5),
        esc(&s.without_kind),
        esc(gain_name),
    ));
    for p in &s.points {
        let (orbit, rho) = p.orbit.as_ref().map_or_else(
            || {
                (
                    p.orbit_note.clone().unwrap_or_else(|| "–".into()),
                    "–".into(),
                )
            },
            |ob| {
                (
                    format!(
                        "{}, {} ({})",
                        sig(ob.amplitude, 7),
                        sig(ob.w, 7),
                        enum_name(ob.stability)
                    ),
                    sig(ob.spectral_radius, 4),
                )
            },
        );
        o.push_str(&format!(
            "<tr><td class=\"num\">{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{}</td>\
             <td class=\"num\">{}</td><td class=\"num\">{}</td></tr>\n",
            sig(p.gain, 6),
            esc(&cycles_text(&p.without_limit)),
            esc(&cycles_text(&p.with_limit)),
            esc(&orbit),
            rho,
            pct(p.amplitude_error),
            pct(p.w_error),
        ));
    }
    if let Some(n) = &s.without_limit_note {
        o.push_str(&format!(
            "<tr><td colspan=\"7\">boundaries without the limit: {}</td></tr>\n",
            esc(n)
        ));
    }
    o.push_str("</tbody>\n</table></div>\n</section>\n");
}
