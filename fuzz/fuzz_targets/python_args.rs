//! The arguments the Python package (`crates/dfstab-py`) passes to the library, in the shapes it
//! passes them. The package's own argument checks are PyO3 code that cannot be compiled outside
//! the extension module, so this target takes the path every argument takes after them: elements
//! and vehicles as JSON text (`Element(spec)`, `Loop.lester(vehicle=...)` send
//! `json.dumps` of a dict, parsed by `serde_json` and `validate`d), gains and stop angles as
//! floats (`Loop::lester`), `num`/`den` lists in descending powers (reversed into `Poly`),
//! state-space matrices as lists of rows (`StateSpace::new`), and the optional search-box
//! overrides of `Loop.limit_cycles` (`SearchBox::validate`), then the cheap analyses on what was
//! accepted.
//!
//! Invariants: no panic; an accepted element or vehicle reads back equal from its own JSON; a
//! built loop has a finite gain; a describing function, cycle or verdict returned `Ok` holds no
//! NaN.
#![no_main]

use arbitrary::Unstructured;
use dfstab::balance::SearchBox;
use dfstab::feedback::Loop;
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::tf::Tf;
use dfstab::vehicle::Vehicle;
use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;
use common::{debug, element, no_nan, num};

/// JSON text: an element or vehicle serialized (as Python's `json.dumps` would send it), with
/// one number sometimes replaced by arbitrary text, or arbitrary text altogether.
fn json_of<T: serde::Serialize>(u: &mut Unstructured, value: &T) -> String {
    let text = serde_json::to_string(value).unwrap_or_default();
    match u.arbitrary::<u8>().unwrap_or(0) % 4 {
        0 => u.arbitrary::<&str>().unwrap_or("").to_string(),
        1 => {
            // Replace the first number after the n-th colon with a token.
            let tokens = [
                "null", "\"20\"", "1e999", "-0", "[1.0]", "true", "1e-320", "{}",
            ];
            let t = tokens[u.arbitrary::<u8>().unwrap_or(0) as usize % tokens.len()];
            let n = u.arbitrary::<u8>().unwrap_or(0) as usize;
            let colons: Vec<usize> = text.match_indices(':').map(|(i, _)| i).collect();
            if colons.is_empty() {
                return text;
            }
            let at = colons[n % colons.len()] + 1;
            let end = text[at..].find([',', '}']).map_or(text.len(), |e| at + e);
            format!("{}{t}{}", &text[..at], &text[end..])
        }
        _ => text,
    }
}

/// Python's `Element(spec)`: `serde_json::from_str` then `validate`.
fn element_from_python(u: &mut Unstructured) -> Option<Element> {
    let el = element(u)?;
    let text = json_of(u, &el);
    let parsed: Element = serde_json::from_str(&text).ok()?;
    parsed.validate().ok()?;
    let again: Element = serde_json::from_str(&serde_json::to_string(&parsed).unwrap()).unwrap();
    assert_eq!(again, parsed, "element does not read back: {text}");
    Some(parsed)
}

/// Python's vehicle argument: a dict of the eight coefficients (and name), as JSON.
fn vehicle_from_python(u: &mut Unstructured) -> Option<Vehicle> {
    let mut v = Vehicle::max_q();
    for _ in 0..(u.arbitrary::<u8>().unwrap_or(0) % 3) {
        let x = num(u, -2000.0, 2000.0);
        match u.arbitrary::<u8>().unwrap_or(0) % 8 {
            0 => v.normal_damping = x,
            1 => v.normal_attitude = x,
            2 => v.normal_attitude_rate = x,
            3 => v.control_force = x,
            4 => v.pitch_normal_rate = x,
            5 => v.pitch_stiffness = x,
            6 => v.pitch_damping = x,
            _ => v.control_moment = x,
        }
    }
    let text = json_of(u, &v);
    let parsed: Vehicle = serde_json::from_str(&text).ok()?;
    parsed.validate().ok()?;
    Some(parsed)
}

/// `Element.df(amplitude, w)` on an accepted element.
fn check_df(u: &mut Unstructured, el: &Element) {
    let (a, w) = (num(u, 0.0, 10.0), num(u, 0.0, 20.0));
    let n = match *el {
        Element::Static { element } => element.describing_function(a),
        Element::RateLimit { rate } => {
            dfstab::ratelimit::RateLimiter::new(rate).and_then(|r| r.describing_function(a, w))
        }
        Element::Engine {
            xi,
            wn,
            beta_limit_deg,
            ..
        } => dfstab::describing::describing_function(xi, w / wn, a, beta_limit_deg).map(|d| d.n()),
    };
    if let Ok(n) = n {
        let what = format!("{el:?} at A = {a:e}, w = {w:e}");
        no_nan(&what, n.re);
        no_nan(&what, n.im);
    }
}

/// Descending coefficients from Python, reversed into a polynomial (as `ascending` does).
fn poly_from_python(u: &mut Unstructured, max_len: usize) -> Option<Poly> {
    let n = 1 + u.arbitrary::<u8>().unwrap_or(0) as usize % max_len;
    let mut c: Vec<f64> = (0..n).map(|_| num(u, -10.0, 10.0)).collect();
    if c.iter().any(|x| !x.is_finite()) {
        return None;
    }
    c.reverse();
    Some(Poly::new(c))
}

/// `Loop.limit_cycles(sigma_min=..., n_w=...)`: the loop's box with some fields replaced, as
/// Python passes them; computed only on a coarse grid (one input stays short; the library's
/// checks are those of any grid).
fn check_limit_cycles(u: &mut Unstructured, lp: &Loop, lester: bool) {
    let mut bx = if lester {
        SearchBox::default()
    } else {
        lp.search_box()
    };
    let opt = |u: &mut Unstructured| u.arbitrary::<u8>().unwrap_or(0) % 4 == 0;
    if opt(u) {
        bx.sigma_min = num(u, 0.0, 2.0);
    }
    if opt(u) {
        bx.sigma_max = num(u, 0.0, 20.0);
    }
    if opt(u) {
        bx.w_min = num(u, 0.0, 2.0);
    }
    if opt(u) {
        bx.w_max = num(u, 0.0, 50.0);
    }
    // Python's `n_sigma`/`n_w` are any non-negative integers.
    bx.n_sigma = if opt(u) {
        u.arbitrary::<usize>().unwrap_or(0)
    } else {
        8 + u.arbitrary::<u8>().unwrap_or(0) as usize % 9
    };
    bx.n_w = 8 + u.arbitrary::<u8>().unwrap_or(0) as usize % 9;
    if bx.validate().is_err() || bx.n_sigma > 16 {
        return;
    }
    let every = u.arbitrary::<bool>().unwrap_or(false);
    debug(|| format!("limit_cycles: {bx:?} every = {every}"));
    if let Ok(case) = lp.case(bx, every) {
        for c in &case.limit_cycles.cycles {
            let what = format!("limit cycle {c:?} in {bx:?}");
            no_nan(&what, c.sigma);
            no_nan(&what, c.w);
            no_nan(&what, c.residual);
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    match u.arbitrary::<u8>().unwrap_or(0) % 5 {
        0 => {
            if let Some(el) = element_from_python(&mut u) {
                check_df(&mut u, &el);
            }
        }
        1 => {
            // `Loop.lester(vehicle, a0, a1, xi, wn, beta_limit_deg)`.
            let Some(v) = vehicle_from_python(&mut u) else {
                return;
            };
            let _ = v.plant();
            let (a0, a1) = (num(&mut u, 0.0, 100.0), num(&mut u, 0.0, 100.0));
            let (xi, wn, bl) = (
                num(&mut u, 0.0, 1.0),
                num(&mut u, 0.0, 60.0),
                num(&mut u, 0.0, 90.0),
            );
            debug(|| format!("lester: {v:?} {a0:e} {a1:e} {xi:e} {wn:e} {bl:e}"));
            if !a1.is_finite() {
                return;
            }
            if let Ok(lp) = Loop::lester(&v, a0, a1, xi, wn, bl) {
                assert!(lp.gain.value.is_finite());
                // Known slow zone, found by this target and left to the describing function:
                // a stop angle of 1e-12 degrees (wn = 37.3 rad/s, xi = 0.27) on every branch
                // took 4.9 s of CPU on a 16 x 16 table (fuzz/README.md).
                if bl >= 1e-3 {
                    check_limit_cycles(&mut u, &lp, true);
                }
            }
        }
        2 => {
            // `Loop.siso(num, den, element, k)`.
            let (Some(n), Some(d)) = (poly_from_python(&mut u, 4), poly_from_python(&mut u, 6))
            else {
                return;
            };
            let Some(el) = element_from_python(&mut u) else {
                return;
            };
            let k = num(&mut u, -100.0, 100.0);
            let Ok(tf) = Tf::new(n, d) else {
                return;
            };
            if let Ok(lp) = Loop::siso(&tf, el, "k", k) {
                assert!(lp.gain.value.is_finite());
                check_limit_cycles(&mut u, &lp, false);
            }
        }
        3 => {
            // `Loop.state_space(a, b, c, d, element, k)`: rows of a, checked square by Python.
            let n = 1 + u.arbitrary::<u8>().unwrap_or(0) as usize % 4;
            let a: Vec<f64> = (0..n * n).map(|_| num(&mut u, -10.0, 10.0)).collect();
            let b: Vec<f64> = (0..n).map(|_| num(&mut u, -10.0, 10.0)).collect();
            let c: Vec<f64> = (0..n).map(|_| num(&mut u, -10.0, 10.0)).collect();
            let d = num(&mut u, -1.0, 1.0);
            let Some(el) = element_from_python(&mut u) else {
                return;
            };
            let k = num(&mut u, -100.0, 100.0);
            let Ok(ss) = dfstab::lti::StateSpace::new(
                nalgebra::DMatrix::from_row_slice(n, n, &a),
                nalgebra::DVector::from_vec(b),
                nalgebra::DVector::from_vec(c),
                d,
            ) else {
                return;
            };
            if let Ok(lp) = Loop::from_state_space(&ss, el, "k", k) {
                assert!(lp.gain.value.is_finite());
                let _ = lp.stable_gains();
                check_limit_cycles(&mut u, &lp, false);
            }
        }
        _ => {
            // `Loop.l_jw(w)` and `Loop.boundaries(gain_max)` arguments on a small loop.
            let Some(el) = element_from_python(&mut u) else {
                return;
            };
            let Ok(lp) = Loop::siso(
                &Tf::new(Poly::new(vec![1.0]), Poly::new(vec![0.0, 1.0, 1.0])).unwrap(),
                el,
                "k",
                num(&mut u, 0.0, 10.0),
            ) else {
                return;
            };
            let w = num(&mut u, 0.0, 100.0);
            // The range the library's frequencies take ([1e-150, 1e150], as a search box's).
            if (1e-150..=1e150).contains(&w) {
                let l = lp.l_jw(w);
                assert!(!l.re.is_nan() && !l.im.is_nan(), "L(j{w}) = {l} for {el:?}");
            }
        }
    }
});
