//! The page of a study (`dfstab study`), in the style of the reports: what the study is, a
//! summary line per flight condition, and per condition its region figure, the table of its gain
//! sets (each with its worst case linked to that case's row) and the table of those worst cases
//! with what was dispersed in them. It only formats a [`Summary`] (and reads the study's
//! dispersions to say what varied in a case).

use dfstab::study::dispersion::deviations;
use dfstab::study::run::{ConditionSummary, GainSummary, Summary, WorstCase};
use dfstab::study::{GainAxis, Mode, Study};

use super::{count, head, layout_attr, tail};
use crate::format::{esc, short};

/// The line that sums up a condition: how many gain sets are in the region, and failed cases.
fn condition_line(s: &Summary, c: &ConditionSummary) -> String {
    let mut t = format!(
        "{} of {} cycle-free up to σ = {} in all {} samples",
        c.gains_in_region,
        count(c.gains.len(), "gain set"),
        short(s.amplitude, 4),
        s.samples
    );
    if c.errors > 0 {
        t.push_str(&format!("; {} failed", count(c.errors as usize, "case")));
    }
    t.push('.');
    t
}

/// What was dispersed in sample `sample` of `study`: every parameter with its deviation
/// (`pitch_stiffness −20 %`, `wn +0.3`), `nominal` for the nominal sample, or why it cannot be
/// said.
pub fn what_varied(study: &Study, sample: u64) -> String {
    if sample == 0 || study.dispersions.is_empty() {
        return "nominal".into();
    }
    match deviations(&study.dispersions, study.method, study.seed, sample) {
        Ok(d) => study
            .dispersions
            .iter()
            .zip(d)
            .map(|(p, d)| match p.mode {
                Mode::Relative => format!("{} {}", p.parameter, signed(100.0 * d, " %")),
                Mode::Absolute => format!("{} {}", p.parameter, signed(d, "")),
            })
            .collect::<Vec<_>>()
            .join(", "),
        Err(e) => format!("(deviations not available: {e})"),
    }
}

/// `x` with its sign (a true minus), 3 significant digits, and `unit`.
fn signed(x: f64, unit: &str) -> String {
    let t = short(x.abs(), 3);
    if x < 0.0 {
        format!("−{t}{unit}")
    } else {
        format!("+{t}{unit}")
    }
}

/// A worst case's outcome in words.
fn outcome_text(w: &WorstCase) -> String {
    match w.error.as_deref() {
        Some(e) => format!("failed: {e}"),
        None => w.outcome.replace('_', " "),
    }
}

/// The anchor of case `case`'s row.
fn case_id(case: u64) -> String {
    format!("case-{case}")
}

fn gain_table(s: &Summary, c: &ConditionSummary, o: &mut String) {
    let axis = match s.axis {
        GainAxis::A0 => "a₀",
        GainAxis::Mu => "μ [1/s]",
    };
    o.push_str(&format!(
        "<div class=\"wide\"><table id=\"gains-{}\">\n<thead><tr><th>{axis}</th><th>a₁ [s]</th>\
         <th>cycle-free samples</th><th>worst case</th><th>its outcome</th><th>σ</th>\
         <th>ω [rad/s]</th></tr></thead>\n<tbody>\n",
        c.index
    ));
    let nx = s.a1_values.len().max(1);
    for (g, gs) in c.gains.iter().enumerate() {
        let second = s.axis_values.get(g / nx).copied().unwrap_or(gs.a0);
        let class = if gs.in_region { "pass" } else { "fail" };
        let (worst, outcome, sigma, w) = match &gs.worst {
            Some(wc) => (
                format!(
                    "<a href=\"#{}\">case {}</a> (sample {})",
                    case_id(wc.case),
                    wc.case,
                    wc.sample
                ),
                esc(&outcome_text(wc)),
                wc.sigma.map_or_else(|| "—".into(), |x| short(x, 4)),
                wc.w.map_or_else(|| "—".into(), |x| short(x, 4)),
            ),
            None => ("—".into(), "—".into(), "—".into(), "—".into()),
        };
        o.push_str(&format!(
            "<tr class=\"{class}\"><td class=\"num\">{}</td><td class=\"num\">{}</td>\
             <td class=\"status\">{}/{}</td><td>{worst}</td><td>{outcome}</td>\
             <td class=\"num\">{sigma}</td><td class=\"num\">{w}</td></tr>\n",
            short(second, 4),
            short(gs.a1, 4),
            gs.cycle_free,
            gs.cases,
        ));
    }
    o.push_str("</tbody>\n</table></div>\n");
}

/// The worst cases of a condition's gain sets, each once, in case order.
fn worst_cases(c: &ConditionSummary) -> Vec<(&GainSummary, &WorstCase)> {
    let mut v: Vec<(&GainSummary, &WorstCase)> = c
        .gains
        .iter()
        .filter_map(|g| Some((g, g.worst.as_ref()?)))
        .collect();
    v.sort_by_key(|(_, w)| w.case);
    v.dedup_by_key(|(_, w)| w.case);
    v
}

fn worst_table(study: &Study, c: &ConditionSummary, o: &mut String) {
    let cases = worst_cases(c);
    if cases.is_empty() {
        return;
    }
    o.push_str(&format!(
        "<h3>The worst case of each gain set</h3>\n<p>What was dispersed in each (the deviation \
         from the condition's nominal value; sample 0 is the nominal vehicle); the full row of \
         every case is in <a href=\"cases.csv\">cases.csv</a> under its case number.</p>\n\
         <div class=\"wide\"><table id=\"worst-{}\">\n<thead><tr><th>case</th><th>sample</th>\
         <th>what varied</th><th>a₀</th><th>a₁ [s]</th><th>outcome</th><th>σ</th>\
         <th>ω [rad/s]</th></tr></thead>\n<tbody>\n",
        c.index
    ));
    for (g, w) in cases {
        o.push_str(&format!(
            "<tr id=\"{}\"><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td>\
             <td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td><td class=\"num\">{}</td>\
             <td class=\"num\">{}</td></tr>\n",
            case_id(w.case),
            w.case,
            w.sample,
            esc(&what_varied(study, w.sample)),
            short(g.a0, 4),
            short(g.a1, 4),
            esc(&outcome_text(w)),
            w.sigma.map_or_else(|| "—".into(), |x| short(x, 4)),
            w.w.map_or_else(|| "—".into(), |x| short(x, 4)),
        ));
    }
    o.push_str("</tbody>\n</table></div>\n");
}

/// The HTML page of a study: the summary per flight condition with its region figure (the files
/// `figures[i]`.svg beside the page), its gain sets and their worst cases.
pub fn page(study: &Study, s: &Summary, figures: &[String]) -> String {
    let mut h = head(&format!("dfstab study: {}", esc(&s.study)), 64_000);
    let gain_sets = s.conditions.first().map_or(0, |c| c.gains.len());
    h.push_str(&format!(
        "<header>\n<h1>Trade study: {}</h1>\n<p>{}: {} × {} (the nominal \
         one included) × {}. A gain set is in the region when every sample is linearly stable \
         and free of limit cycles up to σ = {}. Rows: <a href=\"cases.csv\">cases.csv</a>, \
         <a href=\"cases.parquet\">cases.parquet</a>; summary: <a href=\"summary.json\">\
         summary.json</a>.</p>\n",
        esc(&s.study),
        count(s.total_cases as usize, "case"),
        count(s.conditions.len(), "flight condition"),
        count(s.samples as usize, "dispersion sample"),
        count(gain_sets, "gain set"),
        short(s.amplitude, 4),
    ));
    let lines: Vec<String> = s
        .conditions
        .iter()
        .map(|c| format!("{}: {}", c.name, condition_line(s, c)))
        .collect();
    h.push_str(&format!(
        "<p class=\"summary\" id=\"study-summary\">{}</p>\n</header>\n",
        esc(&lines.join(" "))
    ));
    h.push_str("<nav><h2>Contents</h2><ul>\n");
    for c in &s.conditions {
        h.push_str(&format!(
            "<li><a href=\"#condition-{}\">{} (t = {} s)</a></li>\n",
            c.index,
            esc(&c.name),
            short(c.time, 6)
        ));
    }
    h.push_str("</ul></nav>\n");
    for (c, fig) in s.conditions.iter().zip(figures) {
        h.push_str(&format!(
            "<section id=\"condition-{}\">\n<h2>{} (t = {} s)</h2>\n<p class=\"summary\" \
             id=\"condition-summary-{}\">{}</p>\n",
            c.index,
            esc(&c.name),
            short(c.time, 6),
            c.index,
            esc(&condition_line(s, c)),
        ));
        let layout = crate::plots::study::layout(s, c).unwrap_or_default();
        let (w, hgt) = crate::plots::study::SIZE;
        h.push_str(&format!(
            "<figure id=\"fig-{fig}\">\n<img id=\"img-{fig}\" src=\"{fig}.svg\" alt=\"region of {}\" \
             width=\"{w}\" height=\"{hgt}\" data-layout=\"{}\">\n<figcaption>Every gain set of the \
             grid, coloured by how many of its {} samples are cycle-free (linearly stable and \
             without a limit cycle up to σ = {}): all of them, more than half, half or fewer, \
             none; the count is in the cell. Files: <a href=\"{fig}.svg\">{fig}.svg</a>, \
             <a href=\"{fig}.png\">{fig}.png</a>.</figcaption>\n</figure>\n",
            esc(&c.name),
            layout_attr(&layout),
            s.samples,
            short(s.amplitude, 4),
        ));
        gain_table(s, c, &mut h);
        worst_table(study, c, &mut h);
        h.push_str("</section>\n");
    }
    tail(&mut h);
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_names_what_varied_in_each_worst_case_and_links_it() {
        let (study, s) = crate::figure_checks::study();
        let html = page(study, s, &["region-0".into(), "region-1".into()]);
        // Every worst case linked from the gain table has its row, saying what was dispersed.
        for c in &s.conditions {
            for g in &c.gains {
                let w = g.worst.as_ref().expect("every gain set has a worst case");
                let link = format!("href=\"#case-{}\"", w.case);
                let row = format!("<tr id=\"case-{}\">", w.case);
                assert!(
                    html.contains(&link) && html.contains(&row),
                    "case {}",
                    w.case
                );
            }
        }
        // The corners of +-20 % in pitch stiffness and +-10 % in control moment.
        assert!(html.contains("pitch_stiffness +20 %") || html.contains("pitch_stiffness −20 %"));
        assert!(html.contains("control_moment +10 %") || html.contains("control_moment −10 %"));
        // Styled as the reports, with no number printed to 17 digits.
        assert!(html.contains("<style>") && html.contains("id=\"selfcheck\""));
        let long = html
            .split(|ch: char| !(ch.is_ascii_digit() || ch == '.'))
            .filter(|t| t.contains('.'))
            .map(|t| t.len())
            .max()
            .unwrap_or(0);
        assert!(long <= 8, "a number of {long} characters");
    }

    #[test]
    fn deviations_read_as_signed_percentages() {
        assert_eq!(signed(-20.000000000000004, " %"), "−20 %");
        assert_eq!(signed(0.3, ""), "+0.3");
    }
}
