//! What the fuzz targets share (included with `#[path]`): finite numbers over the whole double
//! range, the library's elements built from them, and the NaN checks of `Ok` results.
#![allow(dead_code)]

use arbitrary::Unstructured;
use dfstab::labels::StaticKind;
use dfstab::nonlinearity::Element;
use dfstab::statics::StaticNonlinearity;

/// A finite number: mostly uniform in `[lo, hi]`, sometimes log-uniform over the whole double
/// range with either sign, sometimes any finite bit pattern, sometimes a special value.
pub fn num(u: &mut Unstructured, lo: f64, hi: f64) -> f64 {
    let sel: u8 = u.arbitrary().unwrap_or(0);
    let frac = |u: &mut Unstructured| u.arbitrary::<u32>().unwrap_or(0) as f64 / u32::MAX as f64;
    match sel % 16 {
        0 => {
            let v = f64::from_bits(u.arbitrary().unwrap_or(0));
            if v.is_finite() {
                v
            } else {
                lo
            }
        }
        1 => {
            let e = -300.0 + 600.0 * frac(u);
            let s = if u.arbitrary::<bool>().unwrap_or(false) {
                -1.0
            } else {
                1.0
            };
            s * 10f64.powf(e)
        }
        2 => [
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e-12,
            1e12,
            f64::MIN_POSITIVE,
            f64::MAX,
            lo,
            hi,
        ][u.arbitrary::<u8>().unwrap_or(0) as usize % 10],
        _ => lo + (hi - lo) * frac(u),
    }
}

/// `FUZZ_DEBUG=1` prints each input's parameters (to reproduce a timeout outside the fuzzer).
pub fn debug(what: impl FnOnce() -> String) {
    if std::env::var_os("FUZZ_DEBUG").is_some() {
        eprintln!("{}", what());
    }
}

pub fn no_nan(what: &str, v: f64) {
    assert!(!v.is_nan(), "NaN in an Ok result: {what}");
}

pub fn no_nan_opt(what: &str, v: Option<f64>) {
    if let Some(v) = v {
        no_nan(what, v);
    }
}

pub fn static_element(u: &mut Unstructured) -> StaticNonlinearity {
    let kind = match u.arbitrary::<u8>().unwrap_or(0) % 6 {
        0 => StaticKind::Saturation,
        1 => StaticKind::DeadZone,
        2 => StaticKind::Relay,
        3 => StaticKind::RelayHysteresis,
        4 => StaticKind::Backlash,
        _ => StaticKind::Sine,
    };
    let (slope, limit, level) = (num(u, 0.0, 10.0), num(u, 0.0, 2.0), num(u, 0.0, 10.0));
    StaticNonlinearity::from_kind(kind, slope, limit, level).unwrap_or(StaticNonlinearity::Sine)
}

pub fn element(u: &mut Unstructured) -> Option<Element> {
    match u.arbitrary::<u8>().unwrap_or(0) % 4 {
        0 | 1 => Some(Element::Static {
            element: static_element(u),
        }),
        2 => Some(Element::RateLimit {
            rate: num(u, 0.0, 10.0),
        }),
        _ => Element::engine(num(u, 0.0, 1.0), num(u, 0.0, 20.0), num(u, 0.0, 90.0)).ok(),
    }
}
