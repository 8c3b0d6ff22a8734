//! The loop file's spelling of the shaped static elements ([`crate::statics::shapes`]) and of
//! offsets and asymmetric limits on the others:
//!
//! ```toml
//! [nonlinearity]
//! kind = "table"                       # piecewise linear, extended by its end slopes
//! points = [[-2.0, -1.0], [-1.0, -1.0], [1.0, 1.0], [2.0, 1.0]]   # [input, output], inputs increasing
//! # kind = "polynomial",        coefficients = [0.0, 1.0, 0.0, -0.2]   # c_0, c_1, ...: lowest power first
//! # kind = "three-level-relay", level = 1.0, limit = 0.2               # limit: the dead band's half-width
//! # kind = "saturation",        lower = -0.5, upper = 1.0, slope = 1.0 # asymmetric output limits
//! input_offset = 0.0                   # added to the input (saturation, dead-zone and the kinds above)
//! output_offset = 0.0                  # added to the output
//! ```
//!
//! Every value is checked once, by the library ([`StaticNonlinearity::validate`],
//! [`StaticNonlinearity::with_offsets`], [`Table::new`], [`Coefficients::new`]); the error names
//! the key and its line.

use super::{located, no_more, number, numbers, parse_err, required, Table as Toml};
use crate::error::Result;
use crate::nonlinearity::Element;
use crate::statics::shapes::{Coefficients, Table};
use crate::statics::StaticNonlinearity;

/// The kinds this file reads.
pub(super) const KINDS: &[&str] = &["table", "polynomial", "three-level-relay"];

/// The shaped element of `[nonlinearity]` (kinds [`KINDS`], or a saturation or dead zone with
/// `lower`/`upper` or an offset); `None` for the other kinds, which `super` reads.
pub(super) fn element(text: &str, kind: &str, t: &mut Toml) -> Result<Option<Element>> {
    let sec = "nonlinearity";
    let shaped_keys = ["lower", "upper", "input_offset", "output_offset"];
    let takes_offsets = matches!(kind, "saturation" | "dead-zone");
    let shaped = takes_offsets && shaped_keys.iter().any(|k| t.contains_key(*k));
    if !(KINDS.contains(&kind) || shaped) {
        if let Some(k) = shaped_keys.iter().find(|k| t.contains_key(**k)) {
            return Err(parse_err(
                text,
                Some(k),
                format!(
                    "`{k}` is not taken by kind `{kind}` (offsets: saturation, dead-zone, table, polynomial, three-level-relay; lower/upper: saturation)"
                ),
            ));
        }
        return Ok(None);
    }
    let input_offset = number(text, t, "input_offset")?.unwrap_or(0.0);
    let output_offset = number(text, t, "output_offset")?.unwrap_or(0.0);
    let loc = |e| located(text, "kind", e);
    let base = match kind {
        "table" => {
            let points = points(text, t)?;
            no_more(text, t, sec, "kind, points, input_offset, output_offset")?;
            StaticNonlinearity::Table {
                points: Table::new(&points).map_err(|e| located(text, "points", e))?,
            }
        }
        "polynomial" => {
            let c = numbers(text, t, "coefficients")?.ok_or_else(|| {
                parse_err(
                    text,
                    Some(sec),
                    "missing key `coefficients` in [nonlinearity]",
                )
            })?;
            no_more(
                text,
                t,
                sec,
                "kind, coefficients, input_offset, output_offset",
            )?;
            StaticNonlinearity::Polynomial {
                coefficients: Coefficients::new(&c)
                    .map_err(|e| located(text, "coefficients", e))?,
                input_offset: 0.0,
                output_offset: 0.0,
            }
        }
        "three-level-relay" => {
            let level = number(text, t, "level")?.unwrap_or(1.0);
            let half_width = required(text, t, sec, "limit")?;
            no_more(
                text,
                t,
                sec,
                "kind, level, limit, input_offset, output_offset",
            )?;
            let e = StaticNonlinearity::ThreeLevelRelay {
                level,
                half_width,
                input_offset: 0.0,
                output_offset: 0.0,
            };
            e.validate()
                .map_err(|e| loc(rename(e, "half_width", "limit")))?;
            e
        }
        "saturation" if t.contains_key("lower") || t.contains_key("upper") => {
            let slope = number(text, t, "slope")?.unwrap_or(1.0);
            if t.contains_key("limit") {
                return Err(parse_err(
                    text,
                    Some("limit"),
                    "a saturation takes `limit` (symmetric) or `lower` and `upper`, not both",
                ));
            }
            let lower = required(text, t, sec, "lower")?;
            let upper = required(text, t, sec, "upper")?;
            no_more(
                text,
                t,
                sec,
                "kind, slope, lower, upper, input_offset, output_offset",
            )?;
            let e = StaticNonlinearity::AsymmetricSaturation {
                slope,
                lower,
                upper,
                input_offset: 0.0,
                output_offset: 0.0,
            };
            e.validate().map_err(loc)?;
            e
        }
        "saturation" | "dead-zone" => {
            let slope = number(text, t, "slope")?.unwrap_or(1.0);
            let limit = required(text, t, sec, "limit")?;
            no_more(
                text,
                t,
                sec,
                "kind, limit, slope, input_offset, output_offset",
            )?;
            let e = if kind == "saturation" {
                StaticNonlinearity::Saturation {
                    slope,
                    breakpoint: limit,
                }
            } else {
                StaticNonlinearity::DeadZone {
                    slope,
                    half_width: limit,
                }
            };
            e.validate().map_err(|e| loc(super::file_key(e, kind)))?;
            e
        }
        _ => return Ok(None),
    };
    let element = base
        .with_offsets(input_offset, output_offset)
        .map_err(loc)?;
    Ok(Some(Element::Static { element }))
}

/// `points = [[x, y], ...]`.
fn points(text: &str, t: &mut Toml) -> Result<Vec<(f64, f64)>> {
    let bad = || {
        parse_err(
            text,
            Some("points"),
            "`points` must be an array of [input, output] pairs of finite numbers",
        )
    };
    let Some(v) = t.remove("points") else {
        return Err(parse_err(
            text,
            Some("nonlinearity"),
            "missing key `points` in [nonlinearity]",
        ));
    };
    let toml::Value::Array(rows) = v else {
        return Err(bad());
    };
    rows.into_iter()
        .map(|row| {
            let toml::Value::Array(p) = row else {
                return Err(bad());
            };
            let xy: Vec<f64> = p
                .into_iter()
                .map(|x| match x {
                    toml::Value::Float(f) if f.is_finite() => Ok(f),
                    toml::Value::Integer(i) => Ok(i as f64),
                    _ => Err(bad()),
                })
                .collect::<Result<_>>()?;
            match xy[..] {
                [x, y] => Ok((x, y)),
                _ => Err(bad()),
            }
        })
        .collect()
}

/// The library's parameter name as the file's key.
fn rename(e: crate::Error, from: &str, to: &str) -> crate::Error {
    match e {
        crate::Error::InvalidParameter {
            name,
            value,
            allowed,
        } if name == from => crate::Error::InvalidParameter {
            name: to.into(),
            value,
            allowed,
        },
        other => other,
    }
}
