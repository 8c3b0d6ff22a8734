//! Harmonic balance for a loop whose nonlinearity is a chain of several stages (issue 24
//! item 1): the chain's describing function from its exact periodic steady state
//! ([`super::df`]) behind the [`Nonlinearity`] trait, so that the one global search and the
//! one continuation of [`crate::balance`] find and trace its limit cycles.
//!
//! # Where it sits
//!
//! [`crate::feedback`] and [`crate::balance`] do not import the time domain, so the chain's
//! describing function is built here, by the caller of harmonic balance ([`Loop::chain_describing`],
//! used by the CLI's `limit-cycles` and `boundaries`, Python and the loop report), and handed to
//! [`crate::balance::limit_cycles`] and [`crate::balance::boundary_branches`] as a
//! [`Nonlinearity`]. A chain of one stage never comes here: it is its element and keeps the
//! element's closed forms ([`Loop::describing`]), bit for bit.
//!
//! # The table and the cycles' accuracy
//!
//! The global search tabulates `N` on its grid ([`crate::balance::DfTable`]); each node of that
//! table is the exact steady state's `N` ([`ChainDf::branches`] runs [`chain_describing_function`]
//! at every call; the table sweeps each row in `w` with every node's shooting seeded by the node
//! before, [`super::table`], the same steady states to the settling tolerance), and Newton's method, the stability rule and the continuation evaluate the
//! exact `N` off the grid as well. Nothing is interpolated: a cycle solves the balance with the
//! exact steady state's `N` to `|Q| < 1e-11` (the search's Newton tolerance), so its accuracy is
//! that of the steady state (the chain's periodic state solved by shooting, or its fundamentals
//! settled, to `1e-11` of the amplitude, the integrator at `rtol = 1e-12`: about `1e-11` in `N`, measured in tests/chain_df.rs
//! against a fine fixed-step run). The bilinear table of [`super::table`] is not used by
//! harmonic balance: its interpolation error (up to `1e-2` on a kink of `N`) would be the
//! cycles' error.
//!
//! # Branches
//!
//! The chain's steady state is the one reached from rest (every stage state 0) under
//! `A sin(w t)`: one branch, labelled `chain`. For chains of saturations, dead zones, relays,
//! backlash and rate limiters with the input's amplitude above every hysteresis width, that
//! steady state is the only one (each stage's steady state under a periodic input forgets its
//! start: a rate limiter's and a backlash's output difference from two starts never grows and
//! vanishes at the first tracking or engaged interval); a chain whose steady state depends on
//! where it starts (an engine with coexisting steady states at the end of the chain, a
//! hysteresis wider than the amplitude) shows the branch reached from rest only. Where the
//! response does not settle to a periodic steady state of the input's period in
//! [`CHAIN_HB_PERIODS`] periods (a subharmonic or aperiodic response, met with an engine on
//! its stops behind a rate limit), `N` has no branch there: the search skips that node and
//! [`crate::ring::CyclesCase::unsettled`] counts such nodes of the table (the CLI's and Python's `unsettled`).
//!
//! # One table per chain and grid
//!
//! The table depends on the chain, the settings and the grid, not on the loop's gain or linear
//! part, and every node is a steady state (a chain ending in the engine has every node shot
//! from rest). A loop report asks for it from its limit cycles, boundaries, margins,
//! time-domain checks and rate-limit section (the rate-limited vehicle's report: 65.5 s of CPU
//! without the memo, 48.4 s with it, the same files byte for byte, at a load of 10-14 on 2
//! cores), so the process keeps the last [`TABLE_MEMO`] tables built
//! ([`Nonlinearity::tabulate`] of [`ChainDf`]): a table asked for again with the same chain,
//! settings and grid (compared exactly) is the one built before, bit for bit (the sweep is
//! deterministic), with its unsettled count. Two callers asking at once both build it (no one
//! waits on a lock while it is built, so rayon's work stealing cannot deadlock on it).
//! [`clear_table_memo`] forgets them.
//!
//! # Search box
//!
//! The loop's own box ([`Loop::search_box`]: the first element's amplitudes over eight decades,
//! the frequencies of `L`; the paper's box for a chain that ends in the engine) at a coarser
//! grid, [`CHAIN_GRID`] nodes a side at most, since every node is a steady state (about a
//! millisecond) and not a closed form. Where two roots fall in one cell the range test can
//! miss them, as for any describing function; the coarser grid makes the cells larger.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use super::df::{chain_describing_function, ChainDfPoint, ChainDfSettings};
use crate::balance::{DfTable, LimitCycle, SearchBox};
use crate::error::{Error, Result};
use crate::feedback::Loop;
use crate::labels::{BranchKind, BranchLabel, DfPoint};
use crate::nonlinearity::{Chain, DfGrid, Element, Nonlinearity, Stage};
use crate::ring::{CyclesBoundaries, CyclesCase};

/// Largest number of nodes of each axis of a chain's search grid (see the module docs).
pub const CHAIN_GRID: usize = 49;

/// The steady state's settling tolerance used by harmonic balance: `1e-11` of the amplitude
/// (tighter than the default of [`ChainDfSettings`], and at the integration's own noise
/// `10 rtol`, so that Newton reaches `|Q| < 1e-11` on the exact `N`).
pub const CHAIN_HB_TOL: f64 = 1e-11;

/// The most periods harmonic balance integrates at one point when shooting does not converge
/// (settling; module docs of [`super::df`]): a point that has not settled by then has no
/// describing function ([`ChainDf::unsettled`]).
pub const CHAIN_HB_PERIODS: usize = 400;

/// A chain's describing function from its exact steady state, as harmonic balance takes it
/// (see the module docs): `sigma` is the chain's input amplitude over
/// [`Nonlinearity::beta_limit_rad`] (the engine's stop angle, rad, for a chain ending in the
/// engine; else 1).
#[derive(Debug)]
pub struct ChainDf {
    chain: Chain,
    settings: ChainDfSettings,
    scale: f64,
    /// Points asked for where the chain's response did not settle to a periodic steady state
    /// of the input's period (no describing function there).
    unsettled: AtomicUsize,
    /// Such points among the nodes of the last table built ([`ChainDf::table_unsettled`]).
    table_unsettled: AtomicUsize,
}

impl ChainDf {
    /// The describing function of `chain` settled with `settings`.
    ///
    /// # Errors
    ///
    /// The chain's own checks ([`Chain::validate`]), a ring's chain (named `block`: rings have
    /// their own harmonic balance, [`crate::ring`]) and the settings' (`tol`, `rtol`).
    pub fn new(chain: &Chain, settings: ChainDfSettings) -> Result<Self> {
        chain.validate()?;
        if chain.is_ring() {
            return Err(Error::invalid(
                "block",
                chain.len() as f64,
                "a ring of several nonlinear blocks has its own harmonic balance (crate::ring), not a chain's",
            ));
        }
        crate::error::require_positive("tol", settings.tol)?;
        crate::ode::Tolerances::relative(settings.rtol).validate()?;
        let scale = match chain.engine() {
            Some(Element::Engine { beta_limit_deg, .. }) => beta_limit_deg.to_radians(),
            _ => 1.0,
        };
        Ok(ChainDf {
            chain: chain.clone(),
            settings,
            scale,
            unsettled: AtomicUsize::new(0),
            table_unsettled: AtomicUsize::new(0),
        })
    }

    /// The settings harmonic balance uses: [`ChainDfSettings::default`] with the settling
    /// tolerance [`CHAIN_HB_TOL`].
    pub fn hb_settings() -> ChainDfSettings {
        ChainDfSettings {
            tol: CHAIN_HB_TOL,
            max_periods: CHAIN_HB_PERIODS,
            ..ChainDfSettings::default()
        }
    }

    /// How many of the points asked for so far had no periodic steady state of the input's
    /// period within the settings' periods (see [`Nonlinearity::branches`] of [`ChainDf`]).
    pub fn unsettled(&self) -> usize {
        self.unsettled.load(Ordering::Relaxed)
    }

    /// How many nodes of the last table built on this describing function
    /// ([`Nonlinearity::tabulate`], what [`DfTable::new`] calls) had no periodic steady state of
    /// the input's period: a count of the grid alone, the same whatever was asked before or
    /// since (unlike [`ChainDf::unsettled`], which the cases at every gain add to).
    pub fn table_unsettled(&self) -> usize {
        self.table_unsettled.load(Ordering::Relaxed)
    }

    /// The chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The steady state at amplitude ratio `sigma` and frequency `w`.
    ///
    /// # Errors
    ///
    /// Those of [`chain_describing_function`].
    pub fn point(&self, sigma: f64, w: f64) -> Result<ChainDfPoint> {
        chain_describing_function(&self.chain, sigma * self.scale, w, &self.settings)
    }

    /// The fundamental amplitude of every element's input (the linear blocks' left out) at
    /// `(sigma, w)`, in each element's input units, from the first element.
    ///
    /// # Errors
    ///
    /// Those of [`chain_describing_function`].
    pub fn element_amplitudes(&self, sigma: f64, w: f64) -> Result<Vec<f64>> {
        let p = self.point(sigma, w)?;
        Ok(self
            .chain
            .stages()
            .iter()
            .zip(&p.stage_amplitudes)
            .filter(|(s, _)| matches!(s, Stage::Element(_)))
            .map(|(_, a)| *a)
            .collect())
    }
}

impl ChainDf {
    /// [`Nonlinearity::tabulate`] without the memo: every node's steady state, the rows in
    /// parallel.
    fn tabulate_now(&self, sigmas: &[f64], ws: &[f64]) -> Result<DfGrid> {
        let amps: Vec<f64> = sigmas.iter().map(|s| s * self.scale).collect();
        let rows = super::table::sweep(&self.chain, &amps, ws, &self.settings, Ok)?;
        let mut grid = DfGrid::with_capacity(sigmas.len() * ws.len());
        let mut unsettled = 0;
        for (row, &sigma) in rows.into_iter().zip(sigmas) {
            for (p, &w) in row.into_iter().zip(ws) {
                unsettled += usize::from(matches!(p, Err(Error::NoConvergence { .. })));
                grid.push(self.branch_of(p, sigma, w)?);
            }
        }
        self.table_unsettled.store(unsettled, Ordering::Relaxed);
        Ok(grid)
    }

    /// A steady state as a branch: none where it did not settle (counted), else `chain`.
    fn branch_of(&self, p: Result<ChainDfPoint>, sigma: f64, w: f64) -> Result<Option<DfPoint>> {
        let p = match p {
            Ok(p) => p,
            Err(Error::NoConvergence { .. }) => {
                self.unsettled.fetch_add(1, Ordering::Relaxed);
                return Ok(None);
            }
            Err(e) => return Err(e),
        };
        let n = p.n();
        if !(n.re.is_finite() && n.im.is_finite()) {
            return Err(Error::Numerical {
                what: "chain describing function",
                detail: format!("N is not finite at sigma = {sigma}, w = {w}"),
            });
        }
        Ok(Some(DfPoint {
            n,
            branch: BranchLabel::of(BranchKind::Chain),
            attracting: true,
        }))
    }
}

impl Nonlinearity for ChainDf {
    /// The steady state's `N` on the one branch `chain`; no branch where the chain's response
    /// does not settle to a periodic steady state of the input's period (a subharmonic or
    /// aperiodic response: no describing function there), counted by [`ChainDf::unsettled`].
    fn branches(&self, sigma: f64, w: f64) -> Result<Vec<DfPoint>> {
        Ok(self
            .branch_of(self.point(sigma, w), sigma, w)?
            .into_iter()
            .collect())
    }

    /// Every node's steady state with the rows of amplitudes in parallel, each swept in `w`
    /// from the node before (`table.rs`'s `sweep`): the same steady states as
    /// [`ChainDf::branches`] to the settling tolerance. A grid this process has tabulated for
    /// the same chain and settings is taken from the memo instead (module docs), bit for bit.
    fn tabulate(&self, sigmas: &[f64], ws: &[f64]) -> Result<DfGrid> {
        let key = TableKey {
            chain: self.chain.clone(),
            settings: self.settings,
            scale: self.scale,
            sigmas: sigmas.to_vec(),
            ws: ws.to_vec(),
        };
        if let Some((grid, unsettled)) = memo_lookup(&key) {
            self.table_unsettled.store(unsettled, Ordering::Relaxed);
            self.unsettled.fetch_add(unsettled, Ordering::Relaxed);
            return Ok(grid);
        }
        let grid = self.tabulate_now(sigmas, ws)?;
        memo_store(key, &grid, self.table_unsettled());
        Ok(grid)
    }

    /// The harmonics of the chain's output over its steady state's period
    /// ([`super::df::chain_output_harmonics`]), for the filter hypothesis's `harmonic_ratio`
    /// as for one element; `None` where the chain has no periodic steady state there.
    fn harmonics(
        &self,
        sigma: f64,
        w: f64,
        _branch: &BranchLabel,
        k_max: usize,
    ) -> Result<Option<Vec<f64>>> {
        match super::df::chain_output_harmonics(
            &self.chain,
            sigma * self.scale,
            w,
            &self.settings,
            k_max,
        ) {
            Ok(h) => Ok(Some(h)),
            Err(Error::NoConvergence { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }

    fn beta_limit_rad(&self) -> f64 {
        self.scale
    }
}

/// What a memoised table was built from ([`ChainDf`]'s `tabulate`; module docs).
#[derive(Debug, Clone, PartialEq)]
struct TableKey {
    chain: Chain,
    settings: ChainDfSettings,
    scale: f64,
    sigmas: Vec<f64>,
    ws: Vec<f64>,
}

/// A memoised table: its key, its grid and its unsettled nodes.
type Memo = (TableKey, DfGrid, usize);

/// The tables kept ([`TABLE_MEMO`] at most, the newest last).
static TABLES: Mutex<Vec<Memo>> = Mutex::new(Vec::new());

/// How many chain tables the process keeps (module docs).
pub const TABLE_MEMO: usize = 8;

fn tables() -> std::sync::MutexGuard<'static, Vec<Memo>> {
    // A panic elsewhere while the lock was held leaves a list that is still whole.
    TABLES
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn memo_lookup(key: &TableKey) -> Option<(DfGrid, usize)> {
    tables()
        .iter()
        .find(|(k, _, _)| k == key)
        .map(|(_, g, u)| (g.clone(), *u))
}

fn memo_store(key: TableKey, grid: &DfGrid, unsettled: usize) {
    let mut t = tables();
    if t.iter().any(|(k, _, _)| *k == key) {
        return;
    }
    if t.len() == TABLE_MEMO {
        t.remove(0);
    }
    t.push((key, grid.clone(), unsettled));
}

/// Forgets every memoised chain table (module docs): the next table is built node by node (what
/// a benchmark of the table measures).
pub fn clear_table_memo() {
    tables().clear();
}

/// One limit cycle of a chain loop with every element's input amplitude.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChainCycle {
    /// The cycle as harmonic balance reports it (`sigma` of the chain's input).
    pub cycle: LimitCycle,
    /// The fundamental amplitude of every element's input, from the first (the chain's input,
    /// `sigma` times the scale), in each element's input units.
    pub amplitudes: Vec<f64>,
}

/// A chain loop at one gain: its limit cycles with the linear verdict.
pub type ChainCase = CyclesCase<ChainCycle>;

/// The search box of a chain loop: [`Loop::search_box`] with each axis at most [`CHAIN_GRID`]
/// nodes (module docs).
pub fn chain_search_box(l: &Loop) -> SearchBox {
    let mut bx = l.search_box();
    bx.n_sigma = bx.n_sigma.min(CHAIN_GRID);
    bx.n_w = bx.n_w.min(CHAIN_GRID);
    bx
}

impl Loop {
    /// The chain's describing function for harmonic balance ([`ChainDf`] with
    /// [`ChainDf::hb_settings`]) and its search box ([`chain_search_box`]).
    ///
    /// # Errors
    ///
    /// Those of [`ChainDf::new`].
    pub fn chain_describing(&self) -> Result<(ChainDf, SearchBox)> {
        Ok((
            ChainDf::new(&self.element, ChainDf::hb_settings())?,
            chain_search_box(self),
        ))
    }

    /// The chain loop's limit cycles at its gain ([`Loop::chain_case_in`] on a table built here).
    ///
    /// # Errors
    ///
    /// Those of [`Loop::chain_describing`] and of the steady states.
    pub fn chain_case(&self) -> Result<ChainCase> {
        let (df, bx) = self.chain_describing()?;
        let table = DfTable::new(&df, bx)?;
        self.chain_case_in(&table)
    }

    /// The chain loop's limit cycles at its gain on a table of the chain's describing function
    /// built once (it does not depend on the gain), with every element's amplitude.
    ///
    /// # Errors
    ///
    /// The steady states' errors.
    pub fn chain_case_in(&self, table: &DfTable<'_, ChainDf>) -> Result<ChainCase> {
        let df = table.nonlinearity();
        let found = crate::balance::limit_cycles(table, &self.linear)?;
        let cycles = found
            .cycles
            .iter()
            .map(|c| {
                Ok(ChainCycle {
                    amplitudes: df.element_amplitudes(c.sigma, c.w)?,
                    cycle: c.clone(),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        ChainCase::of(
            self,
            cycles,
            |c| &c.cycle,
            df.beta_limit_rad(),
            &found,
            df.table_unsettled(),
        )
    }

    /// The chain loop's boundary branches `amplitude(k)` up to `opts.a1_max`
    /// ([`Loop::chain_boundaries_in`] on a table built here on the loop's search box).
    ///
    /// # Errors
    ///
    /// Those of [`Loop::chain_describing`], of the steady states and of the continuation.
    pub fn chain_boundaries(
        &self,
        opts: &crate::balance::ContinuationOptions,
    ) -> Result<CyclesBoundaries> {
        let (df, bx) = self.chain_describing()?;
        self.chain_boundaries_in(&DfTable::new(&df, bx)?, opts)
    }

    /// The chain loop's boundary branches up to `opts.a1_max` ([`Loop::boundaries_on`]) on a
    /// table of the chain's describing function built once: from the linear crossings of the
    /// loop closed through the chain's linearisation and from every cycle the global search
    /// finds on `table`. Every point carries every element's input amplitude
    /// ([`ChainDf::element_amplitudes`]; empty where the chain has no periodic steady state
    /// there), and `unsettled` counts the nodes of the table without one
    /// ([`ChainDf::table_unsettled`], as the chain's [`ChainCase::unsettled`]).
    ///
    /// # Errors
    ///
    /// The steady states' errors and those of the continuation.
    pub fn chain_boundaries_in(
        &self,
        table: &DfTable<'_, ChainDf>,
        opts: &crate::balance::ContinuationOptions,
    ) -> Result<CyclesBoundaries> {
        let df = table.nonlinearity();
        let (mut branches, linear_crossings) = self.boundaries_on(table, opts)?;
        use rayon::prelude::*;
        branches
            .par_iter_mut()
            .flat_map(|b| b.points.par_iter_mut())
            .try_for_each(|p| -> Result<()> {
                p.amplitudes = match df.element_amplitudes(p.sigma, p.w) {
                    Ok(a) => a,
                    // No periodic steady state of the input's period there: no amplitudes.
                    Err(Error::NoConvergence { .. }) => Vec::new(),
                    Err(e) => return Err(e),
                };
                Ok(())
            })?;
        Ok(CyclesBoundaries {
            branches,
            linear_crossings,
            unsettled: df.table_unsettled(),
        })
    }
}
