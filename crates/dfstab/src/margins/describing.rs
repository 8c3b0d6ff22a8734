//! Describing-function margins: the factor on the linear part and the extra delay at which
//! harmonic balance first has a solution of amplitude ratio `sigma <= amplitude`.
//!
//! With the factor `g` on `G(jw) e^{-j w tau}` (the loop's linear part with its delay), harmonic
//! balance `1 + g N(sigma, w) G(jw) e^{-j w tau} = 0` has a solution at `(sigma, w)` exactly when
//! `H = N G e^{-j w tau}` is real and negative there, with `g = 1/|H|`; with an extra delay
//! `d tau` instead, when `|H| = 1` and `d tau = ((pi + arg H) mod 2 pi)/w`. So for each
//! amplitude ratio `sigma` on a log grid from the search box's `sigma_min` up to `amplitude`
//! ([`MAX_AMPLITUDE_GRID`] values), every phase crossover (sign change of `Im H` with `Re H < 0`)
//! and every gain crossover (sign change of `ln |H|`) on the loop's frequency grid
//! ([`Loop::search_box`]) is bisected in `w` to `1e-14` relative. The upward margin is the smallest
//! `g > 1`, the downward one the largest `g < 1`, the delay margin the smallest `d tau` over all
//! of them; each is refined in `ln sigma` by golden-section search between the grid's neighbours
//! of the best value (to `1e-10` in `ln sigma`). Where `N` does not depend on `sigma` (an element
//! that is linear up to the amplitude), every `sigma` gives the same crossings and the margins are
//! the linear margins of `N G e^{-s tau}` (a test checks them against [`Loop::linear_margins`]).
//!
//! When the nominal loop already has a limit cycle with `sigma <= amplitude`
//! ([`Loop::case`] in the loop's search box) there is no margin: [`DfMargins::nominal`] gives it.
//!
//! # Chains and rings
//!
//! A chain of several stages takes its own describing function from its exact steady state
//! ([`Loop::chain_describing`]: the chain's search box, each amplitude's row of `N` swept in `w`,
//! the crossings bisected on the exact steady state), and its nominal cycles are the chain's
//! harmonic balance ([`Loop::chain_case_in`]); a ring of several nonlinear blocks its ring
//! function `N_eq` ([`crate::ring`]: `H = N_eq k G_{m-1}`, the factor on the closing link, as
//! the time-domain margins put it) and the ring's harmonic balance. `sigma` is then the chain's
//! (the first place's) input amplitude over its scale. Where the chain stays in every stage's
//! linear range at every amplitude up to `amplitude` its `N` is the product of the stages'
//! gains and the margins are the linear ones (tests/margins_chain.rs).
//!
//! # Hazards
//!
//! The frequency grid is that of the limit-cycle search: crossovers closer together than one
//! grid step can be missed in pairs (as there). The search uses the element's first
//! describing-function branch; coexisting engine branches are not searched. The margins share
//! the describing function's filter hypothesis ([`crate::balance`]).

use std::f64::consts::{PI, TAU};

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use rayon::prelude::*;

use crate::balance::{DfTable, LimitCycle, SearchBox};
use crate::error::{require_positive, Result};
use crate::feedback::Loop;
use crate::nonlinearity::{DfGrid, Nonlinearity};

/// Amplitude ratios on the margin search's grid.
pub const MAX_AMPLITUDE_GRID: usize = 48;

/// A describing-function gain margin: the factor on the linear part at which harmonic balance
/// first has a solution, and that solution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DfFactor {
    /// The factor `g` (above 1 upward, below 1 downward).
    pub factor: f64,
    /// `20 log10 g`, dB.
    pub db: f64,
    /// Amplitude ratio of the limit cycle there.
    pub sigma: f64,
    /// Its frequency, rad/s.
    pub w: f64,
}

/// A describing-function delay margin: the extra delay at which harmonic balance first has a
/// solution, and that solution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DfDelay {
    /// The extra delay, s.
    pub extra_delay: f64,
    /// Amplitude ratio of the limit cycle there.
    pub sigma: f64,
    /// Its frequency, rad/s.
    pub w: f64,
}

/// A limit cycle of the nominal loop (no margin).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DfOutcome {
    /// Amplitude ratio.
    pub sigma: f64,
    /// Frequency, rad/s.
    pub w: f64,
}

/// The describing-function margins of a loop (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DfMargins {
    /// The amplitude ratio bound `sigma <=`.
    pub amplitude: f64,
    /// The nominal loop's limit cycle of smallest amplitude up to the bound, if any (then there
    /// are no margins).
    pub nominal: Option<DfOutcome>,
    /// The upward gain margin (`None`: no solution with `1 < g <= 1/|H|` on the grid).
    pub gain_up: Option<DfFactor>,
    /// The downward gain margin (`None`: no solution with `g < 1`).
    pub gain_down: Option<DfFactor>,
    /// The delay margin (`None`: `|H| != 1` everywhere on the grid).
    pub delay: Option<DfDelay>,
}

/// Every phase and gain crossover of `H = N G e^{-j w tau}` at one amplitude ratio.
#[derive(Default)]
struct Crossings {
    /// `(g = 1/|H|, w)` where `H < 0`.
    factors: Vec<(f64, f64)>,
    /// `(d tau, w)` where `|H| = 1`.
    delays: Vec<(f64, f64)>,
}

fn bisect(f: &dyn Fn(f64) -> Option<f64>, mut a: f64, mut b: f64) -> Option<f64> {
    let fa = f(a)?;
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if b - a <= 1e-14 * m {
            break;
        }
        if f(m)?.signum() == fa.signum() {
            a = m;
        } else {
            b = m;
        }
    }
    Some(0.5 * (a + b))
}

/// The nominal loop's smallest cycle with `sigma <= amplitude` (then there is no margin).
fn smallest<'a>(cycles: impl Iterator<Item = &'a LimitCycle>, amplitude: f64) -> Option<DfOutcome> {
    cycles
        .filter(|c| c.sigma <= amplitude)
        .min_by(|a, b| a.sigma.total_cmp(&b.sigma))
        .map(|c| DfOutcome {
            sigma: c.sigma,
            w: c.w,
        })
}

/// Which crossings one objective needs: the factors (`H < 0`) or the delays (`|H| = 1`).
#[derive(Clone, Copy, PartialEq)]
enum Want {
    Factors,
    Delays,
    Both,
}

impl Loop {
    /// The describing-function margins of the loop for amplitude ratios up to `amplitude`
    /// (module docs): on the element's describing function ([`Loop::describing`]), a chain's
    /// from its exact steady state ([`Loop::chain_describing`]) or a ring's ([`crate::ring`]),
    /// the nominal cycles by the same harmonic balance as `limit-cycles`.
    ///
    /// # Errors
    ///
    /// `amplitude` not positive and finite (`amplitude`); the errors of the describing function
    /// and of [`Loop::case`] ([`Loop::chain_case_in`], [`Loop::ring_case_in`]).
    pub fn df_margins(&self, amplitude: f64) -> Result<DfMargins> {
        require_positive("amplitude", amplitude)?;
        if self.ring.is_some() {
            let (df, bx) = self.ring_describing()?;
            let case = self.ring_case_in(&DfTable::new(&df, bx)?)?;
            let nominal = smallest(case.cycles.iter().map(|c| &c.cycle), amplitude);
            return self.df_margins_of(&df, &bx, nominal, amplitude);
        }
        if self.element.single().is_none() {
            let (df, bx) = self.chain_describing()?;
            let case = self.chain_case_in(&DfTable::new(&df, bx)?)?;
            let nominal = smallest(case.cycles.iter().map(|c| &c.cycle), amplitude);
            return self.df_margins_of(&df, &bx, nominal, amplitude);
        }
        let bx = self.search_box();
        let nominal = smallest(self.case(bx, false)?.limit_cycles.cycles.iter(), amplitude);
        self.df_margins_of(&self.describing(false)?, &bx, nominal, amplitude)
    }

    /// The margins' search (module docs) on the describing function `df` in the box `bx`, none
    /// when the nominal loop has a cycle up to `amplitude` (`nominal`). Each amplitude's row of `N` on the box's
    /// frequencies is [`Nonlinearity::tabulate`] (the element's own values, a chain's swept
    /// steady states), the crossings bisected on [`Nonlinearity::branches`].
    fn df_margins_of<N: Nonlinearity>(
        &self,
        df: &N,
        bx: &SearchBox,
        nominal: Option<DfOutcome>,
        amplitude: f64,
    ) -> Result<DfMargins> {
        if let Some(nominal) = nominal {
            return Ok(DfMargins {
                amplitude,
                nominal: Some(nominal),
                gain_up: None,
                gain_down: None,
                delay: None,
            });
        }
        let ws = bx.ws();
        let h = |sigma: f64, w: f64| -> Result<Option<Complex64>> {
            Ok(df
                .branches(sigma, w)?
                .first()
                .map(|d| d.n * self.linear.g(w)))
        };
        let row = |grid: &DfGrid, i: usize| -> Vec<Option<Complex64>> {
            (0..ws.len())
                .map(|j| {
                    grid.node(i * ws.len() + j)
                        .first()
                        .map(|d| d.n * self.linear.g(ws[j]))
                })
                .collect()
        };
        let crossings = |sigma: f64, hs: &[Option<Complex64>], want: Want| -> Result<Crossings> {
            let im = |w: f64| h(sigma, w).ok().flatten().map(|v| v.im);
            let lnm = |w: f64| h(sigma, w).ok().flatten().map(|v| v.norm().ln());
            let mut out = Crossings::default();
            for j in 0..ws.len() - 1 {
                let (Some(a), Some(b)) = (hs[j], hs[j + 1]) else {
                    continue;
                };
                if want != Want::Delays
                    && a.im.signum() != b.im.signum()
                    && (a.re < 0.0 || b.re < 0.0)
                {
                    if let Some(w) = bisect(&im, ws[j], ws[j + 1]) {
                        if let Some(v) = h(sigma, w)?.filter(|v| v.re < 0.0) {
                            out.factors.push((1.0 / v.norm(), w));
                        }
                    }
                }
                if want != Want::Factors && (a.norm().ln()).signum() != (b.norm().ln()).signum() {
                    if let Some(w) = bisect(&lnm, ws[j], ws[j + 1]) {
                        if let Some(v) = h(sigma, w)? {
                            out.delays.push(((PI + v.arg()).rem_euclid(TAU) / w, w));
                        }
                    }
                }
            }
            Ok(out)
        };
        // One amplitude off the grid: its row, then its crossings.
        let at = |sigma: f64, want: Want| -> Result<Crossings> {
            let grid = df.tabulate(&[sigma], &ws)?;
            crossings(sigma, &row(&grid, 0), want)
        };
        let lo = bx.sigma_min.min(1e-2 * amplitude).ln();
        let hi = amplitude.ln();
        let n = MAX_AMPLITUDE_GRID;
        let grid: Vec<f64> = (0..n)
            .map(|i| (lo + (hi - lo) * i as f64 / (n - 1) as f64).exp())
            .collect();
        let table = df.tabulate(&grid, &ws)?;
        let all = grid
            .par_iter()
            .enumerate()
            .map(|(i, &s)| crossings(s, &row(&table, i), Want::Both))
            .collect::<Result<Vec<_>>>()?;
        // The three objectives at one amplitude: (value to minimise, w, reported value).
        type Pick = fn(&Crossings) -> Option<(f64, f64, f64)>;
        let up: Pick = |c| {
            c.factors
                .iter()
                .filter(|(g, _)| *g > 1.0)
                .map(|&(g, w)| (g, w, g))
                .min_by(|a, b| a.0.total_cmp(&b.0))
        };
        let down: Pick = |c| {
            c.factors
                .iter()
                .filter(|(g, _)| *g < 1.0)
                .map(|&(g, w)| (-g, w, g))
                .min_by(|a, b| a.0.total_cmp(&b.0))
        };
        let delay: Pick = |c| {
            c.delays
                .iter()
                .map(|&(d, w)| (d, w, d))
                .min_by(|a, b| a.0.total_cmp(&b.0))
        };
        let best = |pick: Pick, want: Want| -> Result<Option<(f64, f64, f64)>> {
            let Some((i, _)) = all
                .iter()
                .enumerate()
                .filter_map(|(i, c)| pick(c).map(|v| (i, v.0)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
            else {
                return Ok(None);
            };
            let f = |ls: f64| -> Result<Option<(f64, f64, f64)>> { Ok(pick(&at(ls.exp(), want)?)) };
            let val = |r: &Option<(f64, f64, f64)>| r.map_or(f64::INFINITY, |v| v.0);
            let (mut a, mut b) = (
                grid[i.saturating_sub(1)].ln(),
                grid[(i + 1).min(n - 1)].ln(),
            );
            let mut best = (grid[i].ln(), pick(&all[i]));
            let g = 0.5 * (5f64.sqrt() - 1.0);
            let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
            let (mut fc, mut fd) = (f(c)?, f(d)?);
            while b - a > 1e-10 {
                if val(&fc) < val(&fd) {
                    b = d;
                    d = c;
                    fd = fc;
                    c = b - g * (b - a);
                    fc = f(c)?;
                } else {
                    a = c;
                    c = d;
                    fc = fd;
                    d = a + g * (b - a);
                    fd = f(d)?;
                }
            }
            for (ls, r) in [(c, fc), (d, fd)] {
                if val(&r) < val(&best.1) {
                    best = (ls, r);
                }
            }
            Ok(best.1.map(|(_, w, v)| (best.0.exp(), w, v)))
        };
        let factor = |r: Option<(f64, f64, f64)>| {
            r.map(|(sigma, w, g)| DfFactor {
                factor: g,
                db: 20.0 * g.log10(),
                sigma,
                w,
            })
        };
        // The three refinements are independent: in parallel.
        let ((up, down), delay) = rayon::join(
            || rayon::join(|| best(up, Want::Factors), || best(down, Want::Factors)),
            || best(delay, Want::Delays),
        );
        Ok(DfMargins {
            amplitude,
            nominal: None,
            gain_up: factor(up?),
            gain_down: factor(down?),
            delay: delay?.map(|(sigma, w, d)| DfDelay {
                extra_delay: d,
                sigma,
                w,
            }),
        })
    }
}
