//! The ring's describing function on the search grid, with the work that depends on one axis
//! only done once per row or column: the links `G_i(jw)` once per frequency, a first place whose
//! describing function depends on the amplitude only once per amplitude. The values are those of
//! [`RingDf`]'s `branches` at every node, bit for bit (the same operations in the same order).

use num_complex::Complex64;
use rayon::prelude::*;

use super::RingDf;
use crate::error::Result;
use crate::labels::DfPoint;
use crate::nonlinearity::DfGrid;

impl RingDf {
    /// `N_eq(a0, w)` on the default branches ([`crate::ring`]: `U_{m-1}/A_0` at `s = jw`), with
    /// the inner links' values `links[i] = G_i(jw)` given and, when `first` is given, the first
    /// place's point at `a0` (for a first place that does not depend on `w`). `None` where a place
    /// has no describing function or an amplitude is not finite and positive.
    pub(super) fn n_eq(
        &self,
        a0: f64,
        w: f64,
        links: &[Complex64],
        first: Option<Option<DfPoint>>,
    ) -> Result<Option<DfPoint>> {
        let m = self.n_places();
        let mut e = Complex64::new(a0, 0.0);
        let mut head: Option<DfPoint> = None;
        for i in 0..m {
            // `|a0 + 0j|` is `a0` itself (`hypot(x, 0) = |x|`): no `hypot` at the first place.
            let a = if i == 0 { a0.abs() } else { e.norm() };
            if !(a > 0.0 && a.is_finite()) {
                return Ok(None);
            }
            let d = match (i, first) {
                (0, Some(p)) => p,
                _ => self.n_at(i, a, w)?,
            };
            let Some(d) = d else {
                return Ok(None);
            };
            if i == 0 {
                head = Some(d);
            }
            let u = d.n * e;
            // `links` holds the m - 1 inner links: none after the last place.
            e = links.get(i).map_or(u, |g| *g * u);
        }
        Ok(head.map(|d| DfPoint {
            n: e / a0,
            branch: d.branch,
            attracting: d.attracting,
        }))
    }

    /// [`crate::nonlinearity::Nonlinearity::tabulate`] for the ring: rows in parallel, the
    /// links once per frequency, a static first place once per row.
    pub(super) fn tabulate_grid(&self, sigmas: &[f64], ws: &[f64]) -> Result<DfGrid> {
        let nl = self.inner_links().len();
        let links: Vec<Complex64> = ws
            .iter()
            .flat_map(|&w| self.inner_links().iter().map(move |t| t.eval_jw(w)))
            .collect();
        let scale = crate::nonlinearity::Nonlinearity::beta_limit_rad(self);
        let rows = sigmas
            .par_iter()
            .map(|&sigma| {
                crate::cancel::check()?;
                let a0 = sigma * scale;
                let first = if self.is_static(0) && a0 > 0.0 && a0.is_finite() {
                    Some(self.n_at(0, a0, 0.0)?)
                } else {
                    None
                };
                let mut row = DfGrid::with_capacity(ws.len());
                for (j, &w) in ws.iter().enumerate() {
                    row.push(self.n_eq(a0, w, &links[j * nl..(j + 1) * nl], first)?);
                }
                Ok(row)
            })
            .collect::<Result<Vec<DfGrid>>>()?;
        Ok(DfGrid::concat(&rows))
    }
}
