//! The state-space form of a loop file's linear parts (`[linear]` and a ring's linear blocks):
//! `a`, `b`, `c` (and `d`) to the transfer function, checked once for both.

use super::{parse_err, MAX_ORDER};
use crate::error::Result;
use crate::lti::StateSpace;
use crate::tf::Tf;

/// The transfer function of a state-space form `a`, `b`, `c` (and `d`, default 0) of a loop
/// file, `[linear]` or a ring's linear block: `a` square of order at most the loop's, `b` and
/// `c` one entry per row; errors name the key and its line.
pub(super) fn state_space_tf(
    text: &str,
    a: Vec<Vec<f64>>,
    b: Option<Vec<f64>>,
    c: Option<Vec<f64>>,
    d: Option<f64>,
) -> Result<Tf> {
    let n = a.len();
    if n > MAX_ORDER {
        return Err(parse_err(
            text,
            Some("a"),
            format!("`a` is {n} x {n}, above the largest order of L(s), {MAX_ORDER}"),
        ));
    }
    if n == 0 || a.iter().any(|r| r.len() != n) {
        return Err(parse_err(
            text,
            Some("a"),
            "`a` must be a non-empty square matrix",
        ));
    }
    let (Some(b), Some(c)) = (b, c) else {
        return Err(parse_err(
            text,
            Some("a"),
            "the state-space form needs `a`, `b` and `c` (and optionally `d`)",
        ));
    };
    if b.len() != n || c.len() != n {
        return Err(parse_err(
            text,
            Some(if b.len() != n { "b" } else { "c" }),
            format!("`b` and `c` must have {n} entries, one per row of `a`"),
        ));
    }
    let ss = StateSpace::new(
        nalgebra::DMatrix::from_fn(n, n, |i, j| a[i][j]),
        nalgebra::DVector::from_vec(b),
        nalgebra::DVector::from_vec(c),
        d.unwrap_or(0.0),
    )?;
    Ok(ss.transfer_function())
}
