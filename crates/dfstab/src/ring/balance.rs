//! The ring's equivalent describing function, its limit cycles with every element's amplitude,
//! the stability rule and the continuation in the gain (see [`crate::ring`]).

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::balance::{DfTable, LimitCycle, LinearPart, SearchBox, Stability, Verdict};
use crate::error::{Error, Result};
use crate::feedback::{ElementDf, Loop};
use crate::labels::DfPoint;
use crate::nonlinearity::ring::at_block;
use crate::nonlinearity::{Element, Nonlinearity, Ring};
use crate::statics::StaticNonlinearity;
use crate::tf::Tf;

/// Relative step of the difference quotients of the stability rule.
const H_REL: f64 = 1e-6;

/// The ring's equivalent describing function `N_eq(A_0, w)` from the first place's input to the
/// last place's output ([`crate::ring`]), as harmonic balance takes it: `sigma` is the first
/// element's amplitude ratio (its amplitude over [`Nonlinearity::beta_limit_rad`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RingDf {
    places: Vec<ElementDf>,
    links: Vec<Tf>,
    /// For each place, its static element when its describing function depends on the amplitude
    /// only and has no domain edge (every static element but the relay with hysteresis): taken
    /// directly, as [`ElementDf`]'s `branches` would give it, without its `Vec`.
    statics: Vec<Option<StaticNonlinearity>>,
}

impl RingDf {
    /// The describing function of `ring`: every place must be a single element.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `block[i]` for a place that is a chain of several
    /// stages (its describing function is not available to rings yet), and the elements' own
    /// describing-function checks.
    pub fn new(ring: &Ring) -> Result<Self> {
        let p = ring.places()?;
        let mut places = Vec::with_capacity(p.places.len());
        for (c, &i) in p.places.iter().zip(&p.block_index) {
            let e = c
                .single()
                .ok_or_else(|| {
                    Error::invalid(
                        format!("block[{i}]"),
                        c.len() as f64,
                        format!(
                            "a chain at one place of a ring ({}): the ring's harmonic balance takes one element at each place so far (put a linear block between the elements)",
                            c.kind_name()
                        ),
                    )
                })?;
            places.push(ElementDf::new(e, false).map_err(|err| at_block(i, err))?);
        }
        let statics = places
            .iter()
            .map(|d| match *d.element() {
                Element::Static { element }
                    if !matches!(element, StaticNonlinearity::RelayHysteresis { .. }) =>
                {
                    Some(element)
                }
                _ => None,
            })
            .collect();
        Ok(RingDf {
            places,
            links: p.links,
            statics,
        })
    }

    /// The links `G_0, ..., G_{m-2}` between the places (without the closing one).
    pub(super) fn inner_links(&self) -> &[Tf] {
        &self.links[..self.places.len() - 1]
    }

    /// Whether place `i`'s describing function depends on the amplitude only.
    pub(super) fn is_static(&self, i: usize) -> bool {
        self.statics[i].is_some()
    }

    /// The number of places.
    pub fn n_places(&self) -> usize {
        self.places.len()
    }

    /// `N_i(A, w)` of place `i` on its default branch, `None` where it has none.
    pub(super) fn n_at(&self, i: usize, a: f64, w: f64) -> Result<Option<DfPoint>> {
        if let Some(el) = &self.statics[i] {
            // `beta_limit_rad` is 1 for every element but the engine.
            return Ok(Some(el.df_point(a)?));
        }
        let df = &self.places[i];
        Ok(df.branches(a / df.beta_limit_rad(), w)?.into_iter().next())
    }

    /// The propagation around the ring at `s = sig + j w` (module docs of [`crate::ring`]):
    /// `N_eq`, the amplitude every place sees, and the first place's point; `None` where a place
    /// has no describing function. With `sig != 0` the links are taken at `s` and each `N_i` is
    /// continued to first order, `N_i - j sig dN_i/dw`.
    fn propagate(
        &self,
        a0: f64,
        w: f64,
        sig: f64,
    ) -> Result<Option<(Complex64, Vec<f64>, DfPoint)>> {
        let m = self.places.len();
        let s = Complex64::new(sig, w);
        let mut e = Complex64::new(a0, 0.0);
        let mut amps = Vec::with_capacity(m);
        let mut first: Option<DfPoint> = None;
        for i in 0..m {
            let a = e.norm();
            if !(a > 0.0 && a.is_finite()) {
                return Ok(None);
            }
            amps.push(a);
            let Some(d) = self.n_at(i, a, w)? else {
                return Ok(None);
            };
            let mut n = d.n;
            if sig != 0.0 {
                let h = H_REL * w;
                let (Some(p), Some(q)) = (self.n_at(i, a, w + h)?, self.n_at(i, a, w - h)?) else {
                    return Ok(None);
                };
                n -= Complex64::i() * sig * (p.n - q.n) / (2.0 * h);
            }
            if i == 0 {
                first = Some(d);
            }
            let u = n * e;
            e = if i + 1 < m {
                if sig == 0.0 {
                    self.links[i].eval_jw(w) * u
                } else {
                    self.links[i].eval_c(s) * u
                }
            } else {
                u
            };
        }
        Ok(first.map(|d| (e / a0, amps, d)))
    }

    /// The amplitude each place's input has when the first place's is `a0` at `w` (in each
    /// element's input units).
    ///
    /// # Errors
    ///
    /// [`Error::Numerical`] where a place has no describing function.
    pub fn amplitudes(&self, a0: f64, w: f64) -> Result<Vec<f64>> {
        self.propagate(a0, w, 0.0)?
            .map(|p| p.1)
            .ok_or_else(|| Error::Numerical {
                what: "ring harmonic balance",
                detail: format!("a place has no describing function at A_0 = {a0}, w = {w}"),
            })
    }

    /// The ring's loop function `R(A_0, w, sig)` with the linear part `lp` closing it.
    fn loop_fn(&self, lp: &LinearPart, a0: f64, w: f64, sig: f64) -> Result<Complex64> {
        let Some((n, _, _)) = self.propagate(a0, w, sig)? else {
            return Err(Error::Numerical {
                what: "ring stability",
                detail: format!("a place has no describing function near A_0 = {a0}, w = {w}"),
            });
        };
        let l = if sig == 0.0 {
            lp.g(w)
        } else {
            lp.g_c(Complex64::new(sig, w))
        };
        Ok(n * l)
    }

    /// `sigma/dA` of the stability rule (module docs of [`crate::ring`]) at a cycle `(a0, w)`
    /// of the loop closed by `lp`: negative for a stable cycle.
    ///
    /// # Errors
    ///
    /// A place without a describing function next to the cycle.
    pub fn growth(&self, lp: &LinearPart, a0: f64, w: f64) -> Result<f64> {
        let (ha, hw, hs) = (H_REL * a0, H_REL * w, H_REL * w);
        let d_a =
            (self.loop_fn(lp, a0 + ha, w, 0.0)? - self.loop_fn(lp, a0 - ha, w, 0.0)?) / (2.0 * ha);
        let d_w =
            (self.loop_fn(lp, a0, w + hw, 0.0)? - self.loop_fn(lp, a0, w - hw, 0.0)?) / (2.0 * hw);
        let d_s = (self.loop_fn(lp, a0, w, hs)? - self.loop_fn(lp, a0, w, -hs)?) / (2.0 * hs);
        let num = (d_w.conj() * d_a).im;
        let den = (d_w.conj() * d_s).im;
        Ok(-num / den)
    }
}

impl Nonlinearity for RingDf {
    fn branches(&self, sigma: f64, w: f64) -> Result<Vec<DfPoint>> {
        let a0 = sigma * self.places[0].beta_limit_rad();
        let links: Vec<Complex64> = self.inner_links().iter().map(|t| t.eval_jw(w)).collect();
        Ok(self.n_eq(a0, w, &links, None)?.into_iter().collect())
    }

    fn tabulate(&self, sigmas: &[f64], ws: &[f64]) -> Result<crate::nonlinearity::DfGrid> {
        self.tabulate_grid(sigmas, ws)
    }

    fn harmonics(
        &self,
        _sigma: f64,
        _w: f64,
        _branch: &crate::labels::BranchLabel,
        _k_max: usize,
    ) -> Result<Option<Vec<f64>>> {
        // Each place's harmonics pass through the links to the next place, which takes only the
        // fundamental: no filter ratio for the ring (module docs).
        Ok(None)
    }

    fn beta_limit_rad(&self) -> f64 {
        self.places[0].beta_limit_rad()
    }

    fn domain_edge(&self) -> Option<f64> {
        self.places[0].domain_edge()
    }
}

/// One limit cycle of a ring.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RingCycle {
    /// The cycle as harmonic balance reports it (`sigma` the first element's amplitude ratio;
    /// `stability` by the ring's rule).
    pub cycle: LimitCycle,
    /// The amplitude of every place's input, in ring order from the first place (element input
    /// units).
    pub amplitudes: Vec<f64>,
    /// `sigma/dA` of the ring's stability rule, 1/(s unit): negative for a stable cycle.
    pub growth: f64,
}

/// A loop of several nonlinear elements at one gain (a ring's, or a chain's,
/// [`crate::time::chain::balance::ChainCase`]): its limit cycles `C` with the linear verdict, as
/// [`crate::feedback::LoopCase`] for one element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CyclesCase<C> {
    /// The gain.
    pub gain: f64,
    /// Whether the loop closed through every element's linearisation is stable (`None` where
    /// an element has none).
    pub linearly_stable: Option<bool>,
    /// The limit cycles, ascending in the (first) element's amplitude.
    pub cycles: Vec<C>,
    /// The figure-11 verdict (an undefined linear verdict taken as unstable).
    pub verdict: Verdict,
    /// The (first) element's amplitude scale (`amplitude = sigma * scale`: `beta_l` in rad for
    /// the engine, else 1).
    pub scale: f64,
    /// Candidate cells of the global search ([`crate::balance::LimitCycles::candidates`]).
    pub candidates: usize,
    /// Candidates whose Newton iteration did not converge or left the box.
    pub unconverged: usize,
    /// Nodes of the search's table where a chain had no periodic steady state of the input's
    /// period in [`crate::time::chain::balance::CHAIN_HB_PERIODS`] periods ([`crate::time::chain::balance::ChainDf::table_unsettled`]): nodes without a
    /// describing function, which the search skips (a cycle there is not found). A count of the
    /// grid, the same at every gain on one table; always 0 for a ring, whose places are single
    /// elements with closed-form describing functions.
    pub unsettled: usize,
}

/// A ring at one gain: its limit cycles with the linear verdict.
pub type RingCase = CyclesCase<RingCycle>;

impl<C> CyclesCase<C> {
    /// The case of `l` at its gain: its `cycles` (`plain` gives each one's [`LimitCycle`], for
    /// the figure-11 verdict), the linear verdict of `l`, the amplitude `scale`, the global
    /// search's counts `found` (its cycles are not read) and the table's `unsettled` nodes.
    ///
    /// # Errors
    ///
    /// Those of [`Loop::linear_verdict`].
    pub(crate) fn of(
        l: &Loop,
        cycles: Vec<C>,
        plain: impl Fn(&C) -> &LimitCycle,
        scale: f64,
        found: &crate::balance::LimitCycles,
        unsettled: usize,
    ) -> Result<Self> {
        let linearly_stable = l.linear_verdict()?;
        let plain: Vec<LimitCycle> = cycles.iter().map(|c| plain(c).clone()).collect();
        let verdict = crate::balance::verdict(&plain, linearly_stable.unwrap_or(false));
        Ok(CyclesCase {
            gain: l.linear.k,
            linearly_stable,
            cycles,
            verdict,
            scale,
            candidates: found.candidates,
            unconverged: found.unconverged,
            unsettled,
        })
    }
}

/// The search box of a ring's loop: [`Loop::search_box`] (the first element's amplitudes), its
/// frequencies widened to a tenth of the smallest and ten times the largest pole or zero
/// magnitude of every link, at the same density of the log grid (at most 400 frequencies).
pub fn ring_search_box(l: &Loop, ring: &Ring) -> Result<SearchBox> {
    let mut bx = l.search_box();
    let p = ring.places()?;
    let mags: Vec<f64> = p
        .links
        .iter()
        .flat_map(|t| t.poles().into_iter().chain(t.zeros()))
        .map(|r| r.norm())
        .filter(|m| m.is_finite() && *m > 1e-9)
        .collect();
    if let (Some(lo), Some(hi)) = (
        mags.iter().copied().reduce(f64::min),
        mags.iter().copied().reduce(f64::max),
    ) {
        let (lo, hi) = ((0.1 * lo).clamp(1e-6, 1e6), (10.0 * hi).clamp(1e-6, 1e6));
        let decades = (bx.w_max / bx.w_min).ln();
        let (w_min, w_max) = (bx.w_min.min(lo), bx.w_max.max(hi));
        let grow = (w_max / w_min).ln() / decades;
        bx.n_w = ((((bx.n_w - 1) as f64) * grow).ceil() as usize + 1).min(400);
        bx.w_min = w_min;
        bx.w_max = w_max;
    }
    Ok(bx)
}

impl Loop {
    /// The ring of a loop built by [`Loop::from_ring`] from several places.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `block` for a loop that is not such a ring.
    pub fn ring_of(&self) -> Result<&Ring> {
        self.ring.as_ref().ok_or_else(|| {
            Error::invalid(
                "block",
                1.0,
                "the loop is not a ring of several nonlinear blocks (a ring of one is the ordinary loop)",
            )
        })
    }

    /// The ring's describing function ([`RingDf`]) and search box ([`ring_search_box`]).
    pub fn ring_describing(&self) -> Result<(RingDf, SearchBox)> {
        let ring = self.ring_of()?;
        Ok((RingDf::new(ring)?, ring_search_box(self, ring)?))
    }

    /// The ring's limit cycles at the loop's gain, with the linear verdict ([`crate::ring`]).
    pub fn ring_case(&self) -> Result<RingCase> {
        let (df, bx) = self.ring_describing()?;
        let table = DfTable::new(&df, bx)?;
        self.ring_case_in(&table)
    }

    /// [`Loop::ring_case`] on a table of the ring's describing function built once (it does
    /// not depend on the gain).
    pub fn ring_case_in(&self, table: &DfTable<'_, RingDf>) -> Result<RingCase> {
        let df = table.nonlinearity();
        let found = crate::balance::limit_cycles(table, &self.linear)?;
        let mut cycles = Vec::with_capacity(found.cycles.len());
        for mut c in found.cycles.iter().cloned() {
            let a0 = c.sigma * df.beta_limit_rad();
            let growth = df.growth(&self.linear, a0, c.w)?;
            c.stability = stability_of(growth, a0, c.w);
            cycles.push(RingCycle {
                amplitudes: df.amplitudes(a0, c.w)?,
                cycle: c,
                growth,
            });
        }
        RingCase::of(self, cycles, |c| &c.cycle, df.beta_limit_rad(), &found, 0)
    }

    /// The ring's limit cycles continued in the gain up to `opts.a1_max`
    /// ([`Loop::boundaries_on`] on [`RingDf`], its table built once for every gain): from the
    /// linear crossings of the loop closed through every element's linearisation and from
    /// every cycle the global search finds. Each point's stability is the ring's rule at its
    /// own gain ([`RingDf::growth`], as [`Loop::ring_case`] gives it; indeterminate where a
    /// place has no describing function next to the point), and every point carries every
    /// place's input amplitude ([`RingDf::amplitudes`]); `unsettled` is 0 (the places' describing
    /// functions are closed forms).
    ///
    /// # Errors
    ///
    /// Those of [`Loop::ring_describing`] and of the continuation.
    pub fn ring_boundaries(
        &self,
        opts: &crate::balance::ContinuationOptions,
    ) -> Result<CyclesBoundaries> {
        let (df, bx) = self.ring_describing()?;
        let table = DfTable::new(&df, bx)?;
        let (mut branches, linear_crossings) = self.boundaries_on(&table, opts)?;
        let scale = df.beta_limit_rad();
        for p in branches.iter_mut().flat_map(|b| b.points.iter_mut()) {
            let lp = self.linear.with_gain(p.a1);
            p.stability = match df.growth(&lp, p.sigma * scale, p.w) {
                Ok(g) => stability_of(g, p.sigma * scale, p.w),
                Err(_) => Stability::Indeterminate,
            };
            // Empty where a place has no describing function next to the point.
            p.amplitudes = df.amplitudes(p.sigma * scale, p.w).unwrap_or_default();
        }
        Ok(CyclesBoundaries {
            branches,
            linear_crossings,
            unsettled: 0,
        })
    }
}

/// The boundary branches of a loop along its gain ([`Loop::ring_boundaries`],
/// [`Loop::chain_boundaries`]): what `boundaries` prints of a ring or a chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CyclesBoundaries {
    /// The branches of limit cycles, each point with every element's input amplitude (a ring's
    /// or chain's; empty for one element).
    pub branches: Vec<crate::balance::Branch>,
    /// The gains in `(0, a1_max]` where a branch meets amplitude 0 (the linear boundary).
    pub linear_crossings: Vec<f64>,
    /// Nodes of the search's table where a chain had no periodic steady state of the input's
    /// period ([`CyclesCase::unsettled`], the same count as the chain's `limit-cycles`): the
    /// global search that seeds the branches skips them, so a branch seeded only there is not
    /// traced (a branch that runs into such a region ends `branch_lost`). 0 for one element
    /// and for a ring.
    pub unsettled: usize,
}

/// The ring's stability from `sigma/dA` ([`RingDf::growth`]) at a cycle `(a0, w)`: stable where
/// a larger amplitude decays; indeterminate where the rule is neutral to rounding, the relative
/// growth `|sigma/dA| a0/w` below `1e-9` (every place in its linear range, as at a linear
/// crossing: the describing functions do not change with the amplitude there).
fn stability_of(growth: f64, a0: f64, w: f64) -> Stability {
    if !growth.is_finite() || (growth * a0 / w).abs() < 1e-9 {
        Stability::Indeterminate
    } else if growth < 0.0 {
        Stability::Stable
    } else {
        Stability::Unstable
    }
}
