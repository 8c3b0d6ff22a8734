//! The paper page's margins section (issue 23): every kind of margin of the worked example and of
//! linearly stable designs, side by side ([`dfstab::paper::margins`]).

use dfstab::margins::{ExactSearch, MarginSet, MarginSummary, TimeSearch};
use dfstab::paper::Results;

use crate::format::{esc, short, sig};

/// The section's id (the contents entry links to it).
pub const ID: &str = "margins";

/// The contents entry, when the section is there.
pub fn nav(r: &Results) -> Option<String> {
    r.margins.as_ref().map(|_| {
        format!(
            "<li><a href=\"#{ID}\">Stability margins with the stops: linear, describing function, \
             time domain, exact</a></li>\n"
        )
    })
}

fn cell(x: Option<f64>, digits: usize) -> String {
    x.map_or_else(|| "—".to_string(), |v| sig(v, digits))
}

/// Why a loop has no finite margin of a kind, if it has none at all.
fn why_none(m: &MarginSet, k: &MarginSummary) -> Option<String> {
    if k.gain_up_db.is_some() || k.gain_down_db.is_some() || k.delay_s.is_some() {
        return None;
    }
    Some(match k.kind {
        "linear" => match &m.linear {
            Some(l) if l.rhp_roots > 0 => {
                format!("unstable: {} roots in the right half-plane", l.rhp_roots)
            }
            _ => "no finite margin".into(),
        },
        "describing_function" => match m.describing_function.nominal {
            Some(c) => format!(
                "a limit cycle at the design itself (σ = {}, ω = {} rad/s)",
                sig(c.sigma, 4),
                sig(c.w, 4)
            ),
            None => format!(
                "no limit cycle with σ ≤ {}",
                short(m.describing_function.amplitude, 3)
            ),
        },
        "exact" => match m.exact.as_ref().map(|x| &x.gain_up) {
            Some(ExactSearch::NominalUnstable { rhp_roots }) => {
                format!("the equilibrium is unstable: {rhp_roots} roots in the right half-plane")
            }
            Some(ExactSearch::NominalOrbit { orbit }) => format!(
                "an exact periodic orbit at the design itself (amplitude {}, ω = {} rad/s)",
                sig(orbit.amplitude, 4),
                sig(orbit.w, 4)
            ),
            _ => "no event up to the bounds".into(),
        },
        _ => match m.time.as_ref().map(|t| &t.gain_up) {
            Some(TimeSearch::NominalUnsettled { outcome }) => format!(
                "the run at the design does not settle ({})",
                crate::format::enum_name(outcome)
            ),
            _ => "no unsettled run up to the bounds".into(),
        },
    })
}

/// Why the time-domain delay margin is absent: every run settled up to the bound.
fn time_delay_note(m: &MarginSet) -> Option<String> {
    match m.time.as_ref().map(|t| &t.delay) {
        Some(TimeSearch::SettlesToBound { bound, .. }) => {
            Some(format!("settles up to the bound {} s", short(*bound, 4)))
        }
        _ => None,
    }
}

/// The cells of one kind's row: its name, the three margins and the note.
fn kind_cells(m: &MarginSet, k: &MarginSummary) -> String {
    let note = why_none(m, k)
        .or_else(|| (k.kind == "time").then(|| time_delay_note(m)).flatten())
        .or_else(|| (k.kind == "exact").then(|| exact_note(m)).flatten())
        .unwrap_or_default();
    format!(
        "<td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>\
         <td>{}</td>",
        kind_name(k.kind),
        cell(k.gain_up_db, 4),
        cell(k.gain_down_db, 4),
        cell(k.delay_s, 4),
        esc(&note)
    )
}

/// The loop page's margins section (`report --loop`): every kind at the loop's gain, or why they
/// could not be computed.
pub fn loop_section(m: Option<&MarginSet>, note: Option<&str>, o: &mut String) {
    o.push_str(&format!(
        "<section id=\"{ID}\">\n<h2>Stability margins</h2>\n<p>How much gain and delay the loop \
         takes with its nonlinearity, by every kind (dfstab::margins; as <code>dfstab margins \
         --time --exact --loop FILE</code>): a factor on the whole linear part up and down, and an extra \
         pure delay. Linear: the loop closed through the element's small-signal gain (exact \
         crossings). Describing function: where harmonic balance first has a limit cycle of \
         amplitude ratio at most the amplitude. Time domain: where a run from the state \
         disturbance of that amplitude stops settling (bisection on runs; on the safe side by the \
         decay a run is too short to show). Exact: where the exact picture changes (the \
         equilibrium's crossing, or the end of the exact periodic orbit's branch nearest the \
         loop's gain: a fold or other bifurcation, or where the orbit's amplitude reaches the \
         amplitude; the note names the event).</p>\n"
    ));
    match m {
        Some(m) => {
            o.push_str(
                "<div class=\"wide\"><table id=\"margins-table\">\n<thead><tr><th>kind</th>\
                 <th>gain up [dB]</th><th>gain down [dB]</th><th>delay [s]</th><th>note</th></tr>\
                 </thead>\n<tbody>\n",
            );
            for k in m.summary() {
                o.push_str(&format!("<tr>{}</tr>\n", kind_cells(m, &k)));
            }
            o.push_str("</tbody>\n</table></div>\n");
        }
        None => o.push_str(&format!(
            "<p class=\"note\">Not computed: {}</p>\n",
            esc(note.unwrap_or("no reason given"))
        )),
    }
    o.push_str("</section>\n");
}

fn kind_name(k: &str) -> &'static str {
    match k {
        "linear" => "linear",
        "describing_function" => "describing function",
        "exact" => "exact",
        _ => "time domain",
    }
}

/// What bounds each exact margin (`crossing`, `fold`, ...), when the kind is there.
fn exact_note(m: &MarginSet) -> Option<String> {
    let x = m.exact.as_ref()?;
    let name = |s: &ExactSearch| match s {
        ExactSearch::Event { event, .. } => Some(event.name().replace('_', " ")),
        ExactSearch::NoneToBound { .. } => Some("none to the bound".into()),
        ExactSearch::Unresolved { .. } => Some("unresolved".into()),
        ExactSearch::Unavailable { .. } => Some("unavailable".into()),
        _ => None,
    };
    let parts: Vec<String> = [
        ("up", &x.gain_up),
        ("down", &x.gain_down),
        ("delay", &x.delay),
    ]
    .into_iter()
    .filter_map(|(k, s)| name(s).map(|n| format!("{k}: {n}")))
    .collect();
    (!parts.is_empty()).then(|| parts.join(", "))
}

/// The section.
pub fn section(r: &Results, o: &mut String) {
    let Some(designs) = r.margins.as_ref() else {
        return;
    };
    let p = &r.parameters;
    o.push_str(&format!(
        "<section id=\"{ID}\">\n<h2>Stability margins with the stops: linear, describing function, \
         time domain, exact</h2>\n<p>How much gain and delay each design takes, as launch-vehicle \
         programmes state their requirements (dfstab::margins). A factor g multiplies the whole \
         open loop; the delay is an extra pure delay between the autopilot and the engine \
         command. <b>Linear</b>: the loop closed through the engine without its stops (exact \
         crossings: the gain margins up and down, the delay margin PM/ω_c). <b>Describing \
         function</b>: the factor and the extra delay at which harmonic balance first has a limit \
         cycle with σ ≤ {amp} (the stops make the loop's effective gain fall with amplitude, so \
         its downward margin is smaller in magnitude than the linear one when the design is \
         conditionally stable). <b>Time domain</b> (SAVANT's practice): the factor and the extra \
         delay at which a 300 s run from the start e(0)/β_l = {amp} stops settling, by bisection on runs to \
         1e-3 relative; runs count a decay too slow to show within 300 s as unsettled, so these \
         margins lie on the safe side. <b>Exact</b>: the factor and the extra delay where the \
         exact picture changes: the equilibrium's crossing, or the fold (or other end) of the \
         exact periodic orbit's branch nearest the design, or where that orbit's amplitude reaches \
         σ = {amp} (exact orbits continued in the factor and the delay; the note names the event). \
         Designs: the worked example (a₁ = 35 s, linearly \
         unstable at a₀ = 20, ωₙ = 2 rad/s: it has no margin, only its limit cycle) and stable \
         designs at the geometric middle of their stable a₁ interval, β_l = {bl} deg. Each row is \
         <code>dfstab margins --time --exact --xi XI --a0 A0 --wn WN --a1 A1 --beta-limit {bl}</code>.</p>\n",
        amp = short(p.margin_amplitude, 3),
        bl = short(p.beta_limit_deg, 4),
    ));
    o.push_str(
        "<div class=\"wide\"><table id=\"margins-table\">\n<thead><tr><th>#</th><th>ξ</th><th>a₀</th>\
         <th>ωₙ [rad/s]</th><th>a₁ [s]</th><th>stable a₁ interval [s]</th><th>kind</th>\
         <th>gain up [dB]</th><th>gain down [dB]</th><th>delay [s]</th><th>note</th></tr></thead>\n\
         <tbody>\n",
    );
    for (number, d) in designs.iter().enumerate() {
        let kinds = d.margins.summary();
        for (i, k) in kinds.iter().enumerate() {
            let lead = if i == 0 {
                format!(
                    "<td class=\"num\" rowspan=\"{n}\">#{}</td>\
                     <td class=\"num\" rowspan=\"{n}\">{}</td><td class=\"num\" rowspan=\"{n}\">{}</td>\
                     <td class=\"num\" rowspan=\"{n}\">{}</td><td class=\"num\" rowspan=\"{n}\">{}</td>\
                     <td class=\"num\" rowspan=\"{n}\">{}</td>",
                    number + 1,
                    short(d.xi, 3),
                    short(d.a0, 4),
                    short(d.wn, 4),
                    sig(d.a1, 5),
                    d.a1_interval.map_or_else(
                        || "given".to_string(),
                        |(lo, hi)| format!("{} – {}", sig(lo, 5), sig(hi, 5))
                    ),
                    n = kinds.len()
                )
            } else {
                String::new()
            };
            o.push_str(&format!("<tr>{lead}{}</tr>\n", kind_cells(&d.margins, k)));
        }
    }
    o.push_str("</tbody>\n</table></div>\n</section>\n");
}
