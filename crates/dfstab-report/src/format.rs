//! Formatting shared by the figures' CSV files, the pages and the CLI's tables: numbers (the
//! shortest form that round-trips, or a number of significant digits), serde names of enum
//! variants, JSON and CSV documents, and HTML escaping.

use crate::error::{Error, Result};

/// Formats a float for tables and CSV: shortest representation that round-trips.
pub fn num(x: f64) -> String {
    format!("{x}")
}

/// Formats a float as a study's files write it: the shortest representation that round-trips,
/// in exponent form outside `[1e-5, 1e16)`.
pub fn num_sci(x: f64) -> String {
    let a = x.abs();
    if x.is_finite() && a != 0.0 && !(1e-5..1e16).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Formats a float with `digits` significant digits for tables.
pub fn sig(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let mag = x.abs().log10().floor() as i32;
    if (-4..8).contains(&mag) {
        let dec = (digits as i32 - 1 - mag).max(0) as usize;
        format!("{x:.dec$}")
    } else {
        format!("{x:.p$e}", p = digits.saturating_sub(1))
    }
}

/// The serde name of a unit enum variant (`Verdict::ConfirmedNotPeriodic` gives
/// `confirmed_not_periodic`); empty when `v` does not serialize to a string.
pub fn enum_name<T: serde::Serialize>(v: T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|v| v.as_str().map(String::from))
        .unwrap_or_default()
}

/// The parameters of a serde value in words: every scalar field as `name = value` (numbers
/// with up to 6 significant digits, without trailing zeros), those of nested objects in place,
/// names in alphabetical order; the `kind` fields that name an enum's variant are left out. A
/// saturation element (`{"kind": "static", "element": {"kind": "saturation", "slope": 1.0,
/// "breakpoint": 1.0}}`) gives `breakpoint = 1, slope = 1`.
pub fn fields_text<T: serde::Serialize>(v: &T) -> String {
    fn walk(v: &serde_json::Value, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Object(m) => {
                for (k, x) in m {
                    match x {
                        serde_json::Value::Object(_) => walk(x, out),
                        serde_json::Value::String(_) if k == "kind" => {}
                        serde_json::Value::Number(n) => {
                            let t = n.as_f64().map_or_else(|| n.to_string(), |f| short(f, 6));
                            out.push(format!("{k} = {t}"));
                        }
                        serde_json::Value::String(t) => out.push(format!("{k} = {t}")),
                        serde_json::Value::Bool(b) => out.push(format!("{k} = {b}")),
                        serde_json::Value::Null => {}
                        serde_json::Value::Array(a) => out.push(format!(
                            "{k} = [{}]",
                            a.iter()
                                .map(|x| x.to_string())
                                .collect::<Vec<_>>()
                                .join(", ")
                        )),
                    }
                }
            }
            other => out.push(other.to_string()),
        }
    }
    let mut out = Vec::new();
    if let Ok(v) = serde_json::to_value(v) {
        walk(&v, &mut out);
    }
    out.join(", ")
}

/// `x` with `digits` significant digits, trailing zeros (and a trailing point) removed: `1`,
/// `0.5`, `2.475`.
pub fn short(x: f64, digits: usize) -> String {
    let t = sig(x, digits);
    if t.contains('e') || !t.contains('.') {
        return t;
    }
    t.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Serializes `value` as pretty JSON followed by a newline.
///
/// # Errors
///
/// [`Error::Serialize`] when `value` cannot be written as JSON (a map with non-string keys).
pub fn to_json<T: serde::Serialize>(value: &T) -> Result<String> {
    let mut s = serde_json::to_string_pretty(value).map_err(|e| Error::Serialize {
        what: "JSON",
        source: Box::new(e),
    })?;
    s.push('\n');
    Ok(s)
}

/// Builds CSV text from a header and rows of already formatted fields.
///
/// # Errors
///
/// [`Error::Serialize`] when the CSV writer fails (it writes into memory, so only on a bug).
pub fn to_csv(header: &[&str], rows: &[Vec<String>]) -> Result<String> {
    let err = |e: Box<dyn std::error::Error + Send + Sync>| Error::Serialize {
        what: "CSV",
        source: e,
    };
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header).map_err(|e| err(Box::new(e)))?;
    for r in rows {
        w.write_record(r).map_err(|e| err(Box::new(e)))?;
    }
    let bytes = w.into_inner().map_err(|e| err(e.to_string().into()))?;
    String::from_utf8(bytes).map_err(|e| err(Box::new(e)))
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_or_keep_their_digits() {
        for x in [0.1, 1.0 / 3.0, -2.5e-300, 6.02e23] {
            assert_eq!(num(x).parse::<f64>().unwrap().to_bits(), x.to_bits());
        }
        assert_eq!(sig(1.0 / 3.0, 4), "0.3333");
        assert_eq!(sig(1234.5678, 6), "1234.57");
        assert_eq!(sig(1.5e-7, 3), "1.50e-7");
        assert_eq!(sig(0.0, 3), "0");
        assert_eq!(num_sci(2.5e-6), "2.5e-6");
        assert_eq!(num_sci(0.5), "0.5");
        assert_eq!(num_sci(1e16), "1e16");
    }

    #[test]
    fn fields_read_as_words_without_the_variant_names() {
        let v = serde_json::json!({
            "kind": "static",
            "element": {"kind": "saturation", "slope": 1.0, "breakpoint": 0.25}
        });
        assert_eq!(fields_text(&v), "breakpoint = 0.25, slope = 1");
        let e = serde_json::json!({"kind": "engine", "xi": 0.4, "wn": 2.0, "coupling": "sine"});
        assert_eq!(fields_text(&e), "coupling = sine, wn = 2, xi = 0.4");
        assert_eq!(short(2.4754144, 4), "2.475");
        assert_eq!(short(12.0, 6), "12");
        assert_eq!(short(1.5e-7, 3), "1.50e-7");
    }

    #[test]
    fn html_is_escaped() {
        assert_eq!(
            esc("a<b & \"c\" 'd'>"),
            "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;"
        );
    }

    #[test]
    fn csv_quotes_fields_that_need_it() {
        let s = to_csv(&["a", "b"], &[vec!["1".into(), "x,y".into()]]).unwrap();
        assert_eq!(s, "a,b\n1,\"x,y\"\n");
    }
}
