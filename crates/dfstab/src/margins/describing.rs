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
//! # Hazards
//!
//! The frequency grid is that of the limit-cycle search: crossovers closer together than one
//! grid step can be missed in pairs (as there). The search uses the element's first
//! describing-function branch; coexisting engine branches are not searched. The margins share
//! the describing function's filter hypothesis ([`crate::balance`]).

use std::cell::RefCell;
use std::collections::HashMap;
use std::f64::consts::{PI, TAU};
use std::rc::Rc;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{require_positive, Result};
use crate::feedback::Loop;
use crate::nonlinearity::Nonlinearity;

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
#[derive(Default, Clone)]
struct Crossings {
    /// `(g = 1/|H|, w)` where `H < 0`.
    factors: Vec<(f64, f64)>,
    /// `(d tau, w)` where `|H| = 1`.
    delays: Vec<(f64, f64)>,
    /// Whether `factors` were looked for (a golden-section search looks for one kind only).
    has_factors: bool,
    /// Whether `delays` were looked for.
    has_delays: bool,
}

/// What the shared golden-section searches have met, by the bits of `sigma`: `H` on the frequency
/// grid there and the crossings looked for so far.
type SigmaMemo = HashMap<u64, (Rc<[Option<Complex64>]>, Crossings)>;

/// The kind of crossover: of the phase (a factor), of the gain (an extra delay).
#[derive(Clone, Copy)]
enum Kind {
    Factor,
    Delay,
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

impl Loop {
    /// The describing-function margins of the loop for amplitude ratios up to `amplitude`
    /// (module docs).
    ///
    /// # Errors
    ///
    /// `amplitude` not positive and finite (`amplitude`); the errors of the describing function
    /// and of [`Loop::case`].
    pub fn df_margins(&self, amplitude: f64) -> Result<DfMargins> {
        self.df_margins_by(amplitude, true)
    }

    /// [`Loop::df_margins`]; with `shared` the golden-section searches look for their own kind
    /// of crossover only and share the `sigma` they meet, else each evaluation finds every
    /// crossover afresh (the plain path, which the test holds the shared one to bit for bit).
    fn df_margins_by(&self, amplitude: f64, shared: bool) -> Result<DfMargins> {
        require_positive("amplitude", amplitude)?;
        let bx = self.search_box();
        let nominal = self
            .case(bx, false)?
            .limit_cycles
            .cycles
            .iter()
            .filter(|c| c.sigma <= amplitude)
            .min_by(|a, b| a.sigma.total_cmp(&b.sigma))
            .map(|c| DfOutcome {
                sigma: c.sigma,
                w: c.w,
            });
        if nominal.is_some() {
            return Ok(DfMargins {
                amplitude,
                nominal,
                gain_up: None,
                gain_down: None,
                delay: None,
            });
        }
        let df = self.describing(false)?;
        let ws = bx.ws();
        let h = |sigma: f64, w: f64| -> Result<Option<Complex64>> {
            Ok(df
                .branches(sigma, w)?
                .first()
                .map(|d| d.n * self.linear.g(w)))
        };
        // `H` on the frequency grid at `sigma`, then the crossovers of the kinds asked for.
        let on_grid = |sigma: f64| -> Result<Vec<Option<Complex64>>> {
            ws.iter().map(|&w| h(sigma, w)).collect()
        };
        let crossovers = |sigma: f64, hs: &[Option<Complex64>], kind: Kind| -> Result<_> {
            let im = |w: f64| h(sigma, w).ok().flatten().map(|v| v.im);
            let lnm = |w: f64| h(sigma, w).ok().flatten().map(|v| v.norm().ln());
            let mut out = Vec::new();
            for j in 0..ws.len() - 1 {
                let (Some(a), Some(b)) = (hs[j], hs[j + 1]) else {
                    continue;
                };
                match kind {
                    Kind::Factor => {
                        if a.im.signum() != b.im.signum() && (a.re < 0.0 || b.re < 0.0) {
                            if let Some(w) = bisect(&im, ws[j], ws[j + 1]) {
                                if let Some(v) = h(sigma, w)?.filter(|v| v.re < 0.0) {
                                    out.push((1.0 / v.norm(), w));
                                }
                            }
                        }
                    }
                    Kind::Delay => {
                        if (a.norm().ln()).signum() != (b.norm().ln()).signum() {
                            if let Some(w) = bisect(&lnm, ws[j], ws[j + 1]) {
                                if let Some(v) = h(sigma, w)? {
                                    out.push(((PI + v.arg()).rem_euclid(TAU) / w, w));
                                }
                            }
                        }
                    }
                }
            }
            Ok(out)
        };
        let crossings = |sigma: f64| -> Result<Crossings> {
            let hs = on_grid(sigma)?;
            Ok(Crossings {
                factors: crossovers(sigma, &hs, Kind::Factor)?,
                delays: crossovers(sigma, &hs, Kind::Delay)?,
                has_factors: true,
                has_delays: true,
            })
        };
        // The golden-section searches need only their own kind of crossover; a `sigma` met by
        // more than one of them (their brackets coincide) is evaluated once. The values are
        // those of `crossings` at each `sigma`, bit for bit.
        let memo: RefCell<SigmaMemo> = RefCell::default();
        let crossings_of = |sigma: f64, kind: Kind| -> Result<Crossings> {
            if !shared {
                return crossings(sigma);
            }
            let known = memo.borrow().get(&sigma.to_bits()).cloned();
            let (hs, mut c) = match known {
                Some(k) => k,
                None => (on_grid(sigma)?.into(), Crossings::default()),
            };
            let done = match kind {
                Kind::Factor => c.has_factors,
                Kind::Delay => c.has_delays,
            };
            if !done {
                let found = crossovers(sigma, &hs, kind)?;
                match kind {
                    Kind::Factor => (c.factors, c.has_factors) = (found, true),
                    Kind::Delay => (c.delays, c.has_delays) = (found, true),
                }
                memo.borrow_mut()
                    .insert(sigma.to_bits(), (hs.clone(), c.clone()));
            }
            Ok(c)
        };
        let lo = bx.sigma_min.min(1e-2 * amplitude).ln();
        let hi = amplitude.ln();
        let n = MAX_AMPLITUDE_GRID;
        let grid: Vec<f64> = (0..n)
            .map(|i| (lo + (hi - lo) * i as f64 / (n - 1) as f64).exp())
            .collect();
        let all = grid
            .iter()
            .map(|&s| crossings(s))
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
        let best = |pick: Pick, kind: Kind| -> Result<Option<(f64, f64, f64)>> {
            let Some((i, _)) = all
                .iter()
                .enumerate()
                .filter_map(|(i, c)| pick(c).map(|v| (i, v.0)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
            else {
                return Ok(None);
            };
            let f = |ls: f64| -> Result<Option<(f64, f64, f64)>> {
                Ok(pick(&crossings_of(ls.exp(), kind)?))
            };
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
        Ok(DfMargins {
            amplitude,
            nominal: None,
            gain_up: factor(best(up, Kind::Factor)?),
            gain_down: factor(best(down, Kind::Factor)?),
            delay: best(delay, Kind::Delay)?.map(|(sigma, w, d)| DfDelay {
                extra_delay: d,
                sigma,
                w,
            }),
        })
    }
}

#[cfg(test)]
mod tests {
    use crate::feedback::Loop;
    use crate::vehicle::Vehicle;

    /// The shared golden-section searches give the plain path's margins bit for bit, on designs
    /// of the report's margins section with all three margins (`PartialEq` compares every `f64`
    /// exactly).
    #[test]
    fn shared_searches_give_the_plain_margins_bit_for_bit() {
        let v = Vehicle::max_q();
        for (a0, wn, a1) in [(10.0, 2.0, 9.35), (20.0, 3.0, 13.1)] {
            let l = Loop::lester(&v, a0, a1, 0.4, wn, 90.0).unwrap();
            let shared = l.df_margins_by(1.0, true).unwrap();
            let plain = l.df_margins_by(1.0, false).unwrap();
            assert_eq!(shared, plain);
            assert!(shared.nominal.is_none(), "{shared:?}");
            assert!(
                shared.gain_up.is_some() && shared.delay.is_some(),
                "{shared:?}"
            );
        }
    }
}
