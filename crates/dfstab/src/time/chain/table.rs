//! A chain's describing function tabulated on a grid of amplitudes and frequencies
//! ([`super::df`] at every node; the rows of amplitudes in parallel, each swept in `w` with every
//! node's shooting started from the node before, `sweep`), interpolated bilinearly in
//! `(ln A, ln w)`.
//!
//! # Accuracy
//!
//! The nodes carry the exact steady state's `N` (to about `1e-10`); between them the bilinear
//! interpolation's error is second order in the spacing, largest where `N` has a kink (the onset
//! of rate limiting at `A w = rate`, of saturation at `A = limit`). The test
//! `interpolation_error_is_what_the_docs_say` (tests/chain_df.rs) measures it at the cell centres
//! of a 41 x 41 grid over `A` in `[0.2, 5]`, `w` in `[0.1, 10]` for a rate limit then a
//! saturation: `1.0e-2` at the worst of 100 cells (on a kink) and `2.6e-4` in the median one (the
//! test holds them below `2e-2` and `5e-4`). Halving the spacing quarters the smooth cells' error.

use num_complex::Complex64;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::df::{chain_describing_function_seeded, ChainDfPoint, ChainDfSettings, ChainSeed};
use super::linear_range::linear_range_point;
use crate::error::{Error, Result};
use crate::nonlinearity::Chain;

/// A chain's `N(A, w)` on a grid (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChainDfTable {
    /// The amplitudes, increasing (> 0).
    pub amplitudes: Vec<f64>,
    /// The frequencies, rad/s, increasing (> 0).
    pub ws: Vec<f64>,
    /// `N` at `(amplitudes[i], ws[j])`, at index `i * ws.len() + j`: `(re, im)`.
    pub values: Vec<(f64, f64)>,
}

fn check_axis(name: &str, v: &[f64]) -> Result<()> {
    if v.len() < 2 {
        return Err(Error::invalid(
            name,
            v.len() as f64,
            "a table needs at least 2 values",
        ));
    }
    for (i, x) in v.iter().enumerate() {
        if !(x.is_finite() && *x > 0.0) || (i > 0 && *x <= v[i - 1]) {
            return Err(Error::invalid(
                format!("{name}[{i}]"),
                *x,
                "must be finite, > 0 and increasing",
            ));
        }
    }
    Ok(())
}

impl ChainDfTable {
    /// Tabulates `chain`'s describing function at every `(A, w)` of the grid (in parallel).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `amplitudes[i]` or `ws[j]` (not finite, not positive or
    /// not increasing, fewer than 2); those of [`super::df::chain_describing_function`] at a node.
    pub fn new(
        chain: &Chain,
        amplitudes: &[f64],
        ws: &[f64],
        settings: &ChainDfSettings,
    ) -> Result<Self> {
        check_axis("amplitudes", amplitudes)?;
        check_axis("ws", ws)?;
        let values = sweep(chain, amplitudes, ws, settings, |p| p.map(|p| (p.re, p.im)))?
            .into_iter()
            .flatten()
            .collect();
        Ok(ChainDfTable {
            amplitudes: amplitudes.to_vec(),
            ws: ws.to_vec(),
            values,
        })
    }

    /// `N(A, w)` interpolated bilinearly in `(ln A, ln w)`.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `amplitude` or `w` outside the table's range.
    pub fn interpolate(&self, amplitude: f64, w: f64) -> Result<Complex64> {
        let (i, fa) = locate("amplitude", &self.amplitudes, amplitude)?;
        let (j, fw) = locate("w", &self.ws, w)?;
        let m = self.ws.len();
        let at = |p: usize, q: usize| {
            let (re, im) = self.values[p * m + q];
            Complex64::new(re, im)
        };
        Ok(at(i, j) * ((1.0 - fa) * (1.0 - fw))
            + at(i + 1, j) * (fa * (1.0 - fw))
            + at(i, j + 1) * ((1.0 - fa) * fw)
            + at(i + 1, j + 1) * (fa * fw))
    }
}

/// Every node's steady state ([`chain_describing_function_seeded`]) on the grid
/// `amplitudes x ws`, each through `each` (which turns a node's result into the caller's value
/// or error): the rows of amplitudes in parallel, each row swept in increasing `w` with every
/// node's shooting seeded by the periodic state of the node before (a node without one, or
/// whose steady state was not found, seeds nothing). A node whose steady state stays in every
/// stage's linear range is decided by [`linear_range_point`] instead, with nothing integrated
/// (`periods` 0; its `N` is the chain's frequency response, equal to the shooting's to its
/// settling tolerance). Returns the rows.
///
/// # Errors
///
/// The first error `each` returns; [`crate::Error::Cancelled`].
pub(crate) fn sweep<T: Send>(
    chain: &Chain,
    amplitudes: &[f64],
    ws: &[f64],
    settings: &ChainDfSettings,
    each: impl Fn(Result<ChainDfPoint>) -> Result<T> + Sync,
) -> Result<Vec<Vec<T>>> {
    amplitudes
        .par_iter()
        .map(|&a| {
            let mut seed: Option<ChainSeed> = None;
            let mut row = Vec::with_capacity(ws.len());
            for &w in ws {
                crate::cancel::check()?;
                // A node in every stage's linear range is the chain's frequency response
                // (closed forms, no integration); its seed is the one the shooting would hand
                // on (the rest state, `ChainSeed::at_rest`).
                if let Some(p) = linear_range_point(chain, a, w) {
                    seed = ChainSeed::at_rest(chain);
                    row.push(each(Ok(p))?);
                    continue;
                }
                let r = chain_describing_function_seeded(chain, a, w, settings, seed.as_ref());
                let r = match r {
                    Ok((p, next)) => {
                        seed = next;
                        Ok(p)
                    }
                    Err(e) => {
                        seed = None;
                        Err(e)
                    }
                };
                row.push(each(r)?);
            }
            Ok(row)
        })
        .collect()
}

/// The cell `[v[i], v[i + 1]]` holding `x` and the fraction of `ln x` across it.
fn locate(name: &str, v: &[f64], x: f64) -> Result<(usize, f64)> {
    let (lo, hi) = (v[0], v[v.len() - 1]);
    if !(x >= lo && x <= hi) {
        return Err(Error::invalid(
            name,
            x,
            format!("must lie in the table's range [{lo}, {hi}]"),
        ));
    }
    let i = v.partition_point(|&t| t <= x).clamp(1, v.len() - 1) - 1;
    let f = (x.ln() - v[i].ln()) / (v[i + 1].ln() - v[i].ln());
    Ok((i, f))
}
