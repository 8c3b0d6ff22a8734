//! The page of a study (`dfstab study`): the summary per flight condition with its region figure
//! and the table of its gain sets. It only formats a [`Summary`].

use dfstab::study::run::Summary;

use crate::format::{esc, num_sci};

/// The HTML page: the summary per flight condition with its figure.
pub fn page(s: &Summary, figures: &[String]) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">");
    h.push_str(&format!("<title>{}</title>", esc(&s.study)));
    h.push_str("<style>body{font-family:sans-serif;max-width:960px;margin:2em auto}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}</style></head><body>\n");
    h.push_str(&format!(
        "<h1>{}</h1>\n<p>{} cases: {} flight conditions x {} dispersion samples (nominal included) x {} gain sets. A gain set is in the region when every sample is linearly stable and free of limit cycles up to &sigma; = {}. Rows: <a href=\"cases.csv\">cases.csv</a>, <a href=\"cases.parquet\">cases.parquet</a>; summary: <a href=\"summary.json\">summary.json</a>.</p>\n",
        esc(&s.study),
        s.total_cases,
        s.conditions.len(),
        s.samples,
        s.conditions.first().map_or(0, |c| c.gains.len()),
        s.amplitude
    ));
    for (c, fig) in s.conditions.iter().zip(figures) {
        h.push_str(&format!(
            "<h2>{} (t = {} s)</h2>\n<p>{} of {} gain sets in the region; {} failed cases.</p>\n<img src=\"{fig}.svg\" alt=\"region of {}\" width=\"900\">\n",
            esc(&c.name),
            c.time,
            c.gains_in_region,
            c.gains.len(),
            c.errors,
            esc(&c.name)
        ));
        h.push_str("<table><tr><th>a0</th><th>a1</th><th>cycle-free</th><th>worst case</th><th>worst outcome</th><th>sigma</th></tr>\n");
        for g in &c.gains {
            let w = g.worst.as_ref();
            h.push_str(&format!(
                "<tr><td>{}</td><td>{}</td><td>{}/{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                num_sci(g.a0),
                num_sci(g.a1),
                g.cycle_free,
                g.cases,
                w.map(|w| w.case.to_string()).unwrap_or_default(),
                w.map(|w| esc(&w.outcome)).unwrap_or_default(),
                w.and_then(|w| w.sigma).map(num_sci).unwrap_or_default()
            ));
        }
        h.push_str("</table>\n");
    }
    h.push_str("</body></html>\n");
    h
}
