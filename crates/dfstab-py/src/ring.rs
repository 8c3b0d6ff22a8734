//! Rings of blocks from Python (issue 24 item 2): `dfstab.Loop.ring(blocks, gain, gain_name)`,
//! the loop file's `[[block]]` entries as a list. Each entry comes from Python tagged:
//! `("nonlinear", [Element, ...])` (one element, or a chain at one place), `("tf", num, den)`
//! (descending coefficients) or `("ss", a, b, c, d)`. The ring is checked once, by the library
//! ([`dfstab::nonlinearity::Ring::new`]): an error names the entry, `block[i]` (0-based).

use dfstab::feedback::Loop;
use dfstab::nonlinearity::{Block, Chain, Ring};
use dfstab::tf::Tf;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

use crate::element::PyElement;
use crate::loops::Core;
use crate::run::guarded;
use crate::{ascending, err, finite};

/// One tagged entry as a block; errors name `block[i]`.
fn block(i: usize, entry: &Bound<'_, PyAny>) -> PyResult<Block> {
    let at = |e: dfstab::Error| err(dfstab::nonlinearity::ring::at_block(i, e));
    let tag: String = entry.get_item(0).and_then(|t| t.extract()).map_err(|_| {
        PyTypeError::new_err(format!("invalid parameter `block[{i}]`: not a block"))
    })?;
    match tag.as_str() {
        "nonlinear" => {
            let els: Vec<PyRef<'_, PyElement>> = entry.get_item(1)?.extract()?;
            let stages = els
                .iter()
                .map(|e| dfstab::nonlinearity::Stage::Element(e.el));
            let chain = if els.len() == 1 {
                Chain::from(els[0].el)
            } else {
                Chain::new(stages.collect()).map_err(at)?
            };
            Ok(Block::Nonlinear(chain))
        }
        "tf" => {
            let (_, num, den): (String, Vec<f64>, Vec<f64>) = entry.extract()?;
            let name = |n: &str| format!("block[{i}].{n}");
            Ok(Block::Linear(Tf {
                num: ascending(&name("num"), &num)?,
                den: ascending(&name("den"), &den)?,
            }))
        }
        "ss" => {
            let (_, a, b, c, d): (String, Vec<Vec<f64>>, Vec<f64>, Vec<f64>, f64) =
                entry.extract()?;
            let n = a.len();
            let ss = dfstab::lti::StateSpace::new(
                nalgebra::DMatrix::from_fn(n, n, |r, k| a[r][k]),
                nalgebra::DVector::from_vec(b),
                nalgebra::DVector::from_vec(c),
                d,
            )
            .map_err(at)?;
            Ok(Block::Linear(ss.transfer_function()))
        }
        other => Err(PyTypeError::new_err(format!(
            "invalid parameter `block[{i}]`: unknown block tag {other:?}"
        ))),
    }
}

/// The loop of a ring of `blocks` in signal order, closed with negative feedback, the gain
/// `k` (named `gain_name`) on the link that closes the ring (as a loop file's `[ring]`).
#[pyfunction]
pub(crate) fn ring_core(blocks: Vec<Bound<'_, PyAny>>, gain_name: &str, k: f64) -> PyResult<Core> {
    let k = finite(gain_name, k)?;
    let blocks = blocks
        .iter()
        .enumerate()
        .map(|(i, b)| block(i, b))
        .collect::<PyResult<Vec<_>>>()?;
    let lp = guarded(|| {
        let ring = Ring::new(blocks).map_err(err)?;
        Loop::from_ring(&ring, gain_name, k).map_err(err)
    })?;
    Ok(Core::of_loop(lp))
}
