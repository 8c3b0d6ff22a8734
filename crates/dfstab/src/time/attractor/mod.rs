//! What a loop's long motion settles on when no periodic orbit attracts it: the return map, the
//! residence times on either side of a symmetric loop, the largest Lyapunov exponent by two
//! independent methods, a classification with its evidence, and the amplitude band to design
//! against (issue 11, item 4: the switching of the paper's loop at `beta_l = 90 deg`).
//!
//! # Method
//!
//! - **The long run** ([`long_run`]): one continuous event-exact integration
//!   ([`crate::time::sim`]'s driver) of `transient + time` s; from `transient` on, every passage
//!   between two crossings of the Poincaré section `e' = 0` falling is one *return* `k`
//!   ([`SectionReturn`]): its duration, the peak `e` at the section, the extremes of `e`, of the
//!   engine angle `beta` and (vehicle loops) of the attitude `theta` (dense output sampled four
//!   times a step, the best sample refined by golden-section search), and the mean of `e` over
//!   the return (8-point Gauss–Legendre), the *bias* `b_k`.
//! - **The return map** is the list of pairs `(b_k, b_{k+1})` of successive biases (in the
//!   element's units, `sigma` units for the engine: divided by `beta_l`). A periodic orbit is a
//!   point of it, a torus a closed curve, a chaotic set a scatter on a bounded set.
//! - **Residence times**: a symmetric loop (`u(-e) = -u(e)`, `L` real) maps every orbit onto its
//!   mirror image `x -> -x`. The *side* of a return is the sign of its bias; a residence is a
//!   maximal run of returns on one side, its duration in s. At a heteroclinic cycle between the
//!   two mirror-image saddles they grow without bound (geometrically: the mean over the second
//!   half of the run well above that over the first half).
//! - **The largest Lyapunov exponent** ([`Lyapunov`]), along the chain of return maps
//!   `y_{k+1} = P(y_k)` of [`crate::time::orbit`] started from the first section point after the
//!   transient, in the scaled coordinates `y_i / r_i` (`r_i` the largest `|y_i|` over the first
//!   return), as `lambda = sum_k ln g_k / sum_k T_k` (Abramov: the map's exponent per return
//!   divided by the mean return time is the flow's exponent):
//!   - *Benettin* (two nearby trajectories): `w_k = y_k + d0 u_k` (`d0` =
//!     [`AttractorSettings::separation`], `|u_k| = 1`) is mapped beside `y_k`;
//!     `g_k = |P(w_k) - P(y_k)| / d0` and `u_{k+1}` is that difference normalised
//!     (renormalisation at every section crossing). No derivative is used.
//!   - *Tangent propagation*: `v_{k+1} = DP(y_k) v_k / |DP(y_k) v_k|`, `g_k = |DP(y_k) v_k|`, with
//!     the exact derivative of the return map (variational equations, saltation matrices at every
//!     impact, touch and release, and the event map at the section: [`crate::time::monodromy`]).
//!
//!   Both are reported over the whole chain (`T`) and over its first half (`T/2`): their spread is
//!   the convergence evidence.
//! - **The orbits** ([`orbits_at`]): the symmetric orbit (Newton from the long run's last section
//!   point, [`crate::time::orbit::find_orbit`]) and the one-sided pair (Newton from the section
//!   point in the middle of the longest residence on each side), each with its multipliers; the
//!   mirror image of each one-sided orbit is found by Newton from the mirrored point.
//! - **Classification** ([`Classification`]): `Periodic` when the run settles on a limit cycle
//!   (cycle-to-cycle change below 1e-6) and the exponent is negative; `HeteroclinicCycle` when the
//!   residence times grow (second-half mean above twice the first-half mean, and more than
//!   [`MIN_RESIDENCES`] residences); `Chaotic` when the exponent is positive beyond its
//!   uncertainty (`lambda > 3 delta`, `delta` the larger of the two spreads, method against method
//!   and `T` against `T/2`) and the motion stays bounded; `QuasiPeriodic` when it is within its
//!   uncertainty of zero.
//! - **A loop with a delay** ([`study_loop`]: the loop's delay and initial history): the long
//!   run, the return map, the residences and the band are measured as above on the delayed
//!   driver ([`crate::time::delayed`], the method of steps, from the loop's initial history).
//!   Its state at the section is the state vector *and* the input's history over `[-tau, 0]`:
//!   the orbits are the delayed orbits ([`crate::time::delayed::orbit`]: Newton on the return
//!   map with the history on Chebyshev nodes, refined from 12 to 24, the multipliers with their
//!   `multiplier_accuracy`; orbits of one return only so far), and the Lyapunov exponent is
//!   that of the same discretised return map with 24 nodes ([`Lyapunov::history_nodes`]),
//!   started from the first section point after the transient with its history held and
//!   warmed up by two returns (as the delayed orbits start): Benettin's pair is two
//!   trajectories of that map, the tangent method propagates with its finite-difference
//!   Jacobian (the derivative whose eigenvalues are the orbits' multipliers; no saltation
//!   matrices). The tangent method runs again with 12 nodes: the change,
//!   [`Lyapunov::node_change`], is part of the uncertainty. It costs `M + k + 2` runs of one
//!   return per return (`k` the Newton variables, `M` = 24; and `12 + k + 1` more for the
//!   coarse chain) against one for a loop without a delay.
//! - **A chain or a ring** ([`crate::time::chain`]; a ring runs as its chain): the long run on
//!   the chain's driver (every stage's state and events), the orbits by Newton on its return
//!   map and the tangent method with its exact monodromy (a saltation matrix at every event of
//!   every stage, `time::chain::monodromy`); the state vectors hold every stage's
//!   states.
//! - **The band** ([`Band`]): minimum, 1st and 99th percentiles and maximum over the returns after
//!   the transient of the per-return half peak-to-peak of `e` (`amplitude`, in the element
//!   input's units; engine loops add it over `beta_l` as `sigma`), of the largest `|beta|` (deg)
//!   and of the largest `|theta|` (deg).
//!
//! # Hazards
//!
//! - A finite run cannot prove a heteroclinic cycle or chaos; the classification states what the
//!   run shows and the numbers it rests on.
//! - Grazing returns make the return map non-smooth: the Benettin pair may then take different
//!   event sequences for one return (an outlier of `g_k`); the tangent method takes the one-sided
//!   derivative of the reference's sequence. Their agreement over many returns is the check.
//! - The transient must be long enough to reach the attractor; its default (500 s) is about 150
//!   periods of the paper's loop.
//!
//! # References
//!
//! - G. Benettin, L. Galgani, A. Giorgilli, J.-M. Strelcyn, Lyapunov characteristic exponents for
//!   smooth dynamical systems and for Hamiltonian systems; a method for computing all of them,
//!   Meccanica 15 (1980) 9-20.
//! - P. C. Müller, Calculation of Lyapunov exponents for dynamic systems with discontinuities,
//!   Chaos, Solitons & Fractals 5 (1995) 1671-1681 (saltation matrices in the tangent method).
//! - L. M. Abramov, On the entropy of a flow, Dokl. Akad. Nauk SSSR 128 (1959) (exponents of a
//!   flow from those of its return map).
//! - H. C. Lester, NASA TN D-3035 (1965), eqs. (1)-(6) (the loop).

// Exact comparisons with the stop angle are intended.
#![allow(clippy::float_cmp)]

use serde::{Deserialize, Serialize};

use crate::error::{require_positive, Error, Result};
use crate::feedback::Loop;
use crate::hybrid::HybridSettings;
use crate::nonlinearity::Element;
use crate::ode::{OdeSettings, Tolerances};
use crate::time::delayed::orbit::MULTIPLIER_FLOOR;
use crate::time::orbit::{LoopOrbit, OrbitSettings};
use crate::time::TimeLoop;

mod delayed;
mod lyapunov;
mod multi;
mod orbits;
mod run;
mod settled;

pub use lyapunov::{lyapunov, Lyapunov};
pub use multi::{find_multi_return_orbit, MultiReturnOrbit};
pub use orbits::{one_sided_branch, orbits_at};
pub use run::{long_run, residences, Band, Bands, LongRun, Residence, SectionReturn};

/// The loop's time domain for an attractor study: [`Loop::simulation_loop`], with the loop's
/// delay and initial history if it has them (a zero delay is no delay: the loop of
/// [`Loop::time_loop`], bit for bit), and a chain's or a ring's stages ([`crate::time::chain`]:
/// a ring runs as its chain, [`Loop::exact_loop`]).
///
/// # Errors
///
/// Those of [`Loop::simulation_loop`] (a bad `delay`, a `history` without a delay, a delayed
/// chain, a stage the chain's time domain does not take).
pub fn study_loop(lp: &Loop) -> Result<TimeLoop> {
    lp.simulation_loop()
}

/// Fewest residences for a trend of the residence times to count.
pub const MIN_RESIDENCES: usize = 8;

/// The settings of an attractor study, in one place.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AttractorSettings {
    /// Length of the analysed run after the transient, s (default 20000).
    pub time: f64,
    /// Transient left out at the start, s (default 500).
    pub transient: f64,
    /// Integration tolerances (keys `rtol`, `atol`), default [`Tolerances::relative`] of 1e-10.
    #[serde(flatten)]
    pub tolerances: Tolerances,
    /// Initial separation `d0` of the Benettin pair, scaled coordinates (default 1e-7).
    pub separation: f64,
}

impl Default for AttractorSettings {
    fn default() -> Self {
        Self {
            time: 20_000.0,
            transient: 500.0,
            tolerances: Tolerances::relative(1e-10),
            separation: 1e-7,
        }
    }
}

impl AttractorSettings {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<()> {
        require_positive("time", self.time)?;
        if !(self.transient.is_finite() && self.transient >= 0.0) {
            return Err(Error::invalid(
                "transient",
                self.transient,
                "must be a finite number >= 0",
            ));
        }
        self.tolerances.validate()?;
        if !(self.separation.is_finite() && (1e-12..=1e-3).contains(&self.separation)) {
            return Err(Error::invalid(
                "separation",
                self.separation,
                "must be in [1e-12, 1e-3]",
            ));
        }
        Ok(())
    }

    fn hybrid(&self) -> HybridSettings {
        HybridSettings {
            ode: OdeSettings {
                tolerances: self.tolerances,
                h_max: 0.25,
                max_steps: 100_000_000,
                ..OdeSettings::default()
            },
            max_events: 100_000_000,
            ..HybridSettings::default()
        }
    }

    fn orbit(&self) -> OrbitSettings {
        OrbitSettings {
            tolerances: self.tolerances,
            ..OrbitSettings::default()
        }
    }
}

/// What the long motion is (see the module docs for the rules).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AttractorKind {
    /// A stable periodic orbit (of one or several returns).
    Periodic,
    /// Residence times growing without bound: a heteroclinic cycle between mirror-image saddles.
    HeteroclinicCycle,
    /// A zero exponent within its uncertainty, bounded, not periodic: a torus.
    QuasiPeriodic,
    /// A positive exponent beyond its uncertainty, bounded.
    Chaotic,
    /// The motion diverged.
    Diverged,
    /// None of the rules applies to this run (e.g. a negative exponent but no period found yet).
    Undetermined,
}

/// The classification and the numbers it rests on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Classification {
    /// What it is.
    pub kind: AttractorKind,
    /// Why, in words with the numbers.
    pub reason: String,
    /// Mean residence duration over the first and the second half of the residences, s.
    pub residence_means: Option<[f64; 2]>,
    /// Smallest `K` with the section point repeating after `K` returns (scaled, to 1e-6).
    pub returns_per_period: Option<usize>,
}

/// Everything [`study`] finds (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AttractorStudy {
    /// The loop's gain.
    pub gain: f64,
    /// The unit of the `sigma` measures: `beta_l` in rad for the engine, else 1.
    pub sigma_unit: f64,
    /// The half-wave symmetric period-one orbits found (Newton from the run's section points).
    pub symmetric: Vec<LoopOrbit>,
    /// The one-sided period-one orbits found, each followed by its mirror image.
    pub one_sided: Vec<LoopOrbit>,
    /// The stable orbit the run settles on, when it does (with every element's input
    /// amplitude for a chain or a ring).
    pub settled: Option<MultiReturnOrbit>,
    /// The return map: successive biases `(b_k, b_{k+1})` in `sigma` units.
    pub return_map: Vec<[f64; 2]>,
    /// The residences on either side.
    pub residences: Vec<Residence>,
    /// The largest Lyapunov exponent by both methods.
    pub lyapunov: Lyapunov,
    /// What the motion is.
    pub classification: Classification,
    /// The bands to design against.
    pub bands: Bands,
    /// Returns after the transient.
    pub returns: usize,
}

/// The smallest `K <= max_k` with the last section point repeated `K` returns earlier (scaled
/// distance at most `tol`).
fn repeat_period(points: &[Vec<f64>], max_k: usize, tol: f64) -> Option<usize> {
    let n = points.len();
    let last = points.last()?;
    let m = last.len();
    let largest: Vec<f64> = (0..m)
        .map(|i| points.iter().fold(0.0f64, |a, p| a.max(p[i].abs())))
        .collect();
    // A coordinate that vanishes on the section (the state that is `e'` in a companion form,
    // zero to rounding at every maximum of `e`) would be compared to 1e-6 of its own rounding
    // noise: its scale is floored at 1e-3 of the largest coordinate's.
    let floor = 1e-3 * largest.iter().fold(0.0f64, |a, &b| a.max(b));
    let scale: Vec<f64> = largest
        .iter()
        .map(|&s| s.max(floor).max(f64::MIN_POSITIVE))
        .collect();
    (1..=max_k.min(n.saturating_sub(1))).find(|&k| {
        let p = &points[n - 1 - k];
        (0..m).all(|i| (p[i] - last[i]).abs() <= tol * scale[i])
    })
}

/// The attractor study of `lp` from `initial` (see the module docs): the long run, the return
/// map, the residences, the Lyapunov exponent (both methods over the whole analysed time), the
/// period-one orbits, the settled orbit when there is one, the classification and the bands.
///
/// # Errors
///
/// Bad settings or start ([`Error::InvalidParameter`]); a run with fewer than 4 returns after
/// the transient ([`Error::NoConvergence`]); integration failures.
pub fn study(lp: &Loop, initial: &[f64], settings: &AttractorSettings) -> Result<AttractorStudy> {
    let run = long_run(lp, initial, settings)?;
    let n = run.returns.len();
    if n < 4 {
        return Err(Error::NoConvergence {
            solver: "attractor study",
            detail: format!(
                "{n} returns to the section e' = 0 after the transient ({} s): no oscillation to analyse{}",
                settings.transient,
                if run.diverged { " (the motion diverged)" } else { "" }
            ),
        });
    }
    let unit = match lp.element.single() {
        Some(Element::Engine { beta_limit_deg, .. }) => beta_limit_deg.to_radians(),
        _ => 1.0,
    };
    let mean_return = run.returns.iter().map(|r| r.duration).sum::<f64>() / n as f64;
    let lyap = lyapunov(
        lp,
        &run.section_points[0],
        mean_return,
        settings.time,
        settings,
    )?;
    let (symmetric, one_sided) = orbits_at(lp, &run, settings)?;
    let k = repeat_period(&run.section_points, 200, 1e-6);
    let found = k.map(|k| {
        find_multi_return_orbit(
            lp,
            &run.section_points[n - 1],
            mean_return,
            k,
            &settings.orbit(),
        )
    });
    // A delayed loop's orbit search says why it found none (e.g. several returns).
    let why_not = match &found {
        Some(Err(e)) if lp.delay() > 0.0 => format!(" ({e})"),
        _ => String::new(),
    };
    let settled = found
        .and_then(Result::ok)
        .map(|o| settled::with_amplitudes(&study_loop(lp)?, o, settings))
        .transpose()?;
    let res = residences(&run.returns);
    let done = &res[..res.len().saturating_sub(1)];
    let residence_means = (done.len() >= 2).then(|| {
        let h = done.len() / 2;
        let mean = |r: &[Residence]| r.iter().map(|x| x.duration).sum::<f64>() / r.len() as f64;
        [mean(&done[..h]), mean(&done[h..])]
    });
    let lam = lyap.tangent;
    let delta = lyap.uncertainty;
    let (kind, reason) = if run.diverged {
        (AttractorKind::Diverged, "the motion diverged".to_string())
    } else if let Some(o) = settled
        .as_ref()
        .filter(|o| o.spectral_radius < 1.0 && lam < 0.0)
    {
        (
            AttractorKind::Periodic,
            format!(
                "the section point repeats after {} returns (period {:.6} s); Newton on the \
                 {}-return map converges (residual {:.1e}) to a stable orbit, {} against the \
                 Lyapunov exponent {:.6} 1/s (Benettin {:.6}){}",
                o.returns,
                o.period,
                o.returns,
                o.residual,
                if o.multipliers.is_empty() && o.multiplier_accuracy.is_some() {
                    // A delayed orbit reports the multipliers above a floor only.
                    format!(
                        "every multiplier below {MULTIPLIER_FLOOR:e} (ln(rho)/period below \
                         {:.6} 1/s)",
                        MULTIPLIER_FLOOR.ln() / o.period
                    )
                } else {
                    format!(
                        "spectral radius {:.6}, ln(rho)/period = {:.6} 1/s",
                        o.spectral_radius,
                        o.spectral_radius.ln() / o.period
                    )
                },
                lam,
                lyap.benettin,
                match (lyap.history_nodes, o.multiplier_accuracy) {
                    (Some(m), Some(acc)) => format!(
                        "; the delayed loop's return map with the history on {m} Chebyshev \
                         nodes (multipliers to {acc:.1e})"
                    ),
                    _ => String::new(),
                }
            ),
        )
    } else if let Some([a, b]) =
        residence_means.filter(|m| done.len() >= MIN_RESIDENCES && m[1] > 2.0 * m[0])
    {
        (
            AttractorKind::HeteroclinicCycle,
            format!(
                "{} residences whose mean duration grows from {a:.3} s (first half) to {b:.3} s \
                 (second half)",
                done.len()
            ),
        )
    } else if lam > 3.0 * delta && lam > 0.0 {
        (
            AttractorKind::Chaotic,
            format!(
                "bounded motion with a positive exponent {lam:.6} 1/s (Benettin {:.6}), above \
                 three times its uncertainty {delta:.1e}",
                lyap.benettin
            ),
        )
    } else if lam.abs() <= 3.0 * delta {
        (
            AttractorKind::QuasiPeriodic,
            format!(
                "bounded, not periodic, exponent {lam:.2e} 1/s within three times its \
                 uncertainty {delta:.1e} of zero"
            ),
        )
    } else {
        (
            AttractorKind::Undetermined,
            match k {
                Some(k) if !why_not.is_empty() => format!(
                    "exponent {lam:.6} 1/s; the section point repeats after {k} returns, but \
                     no orbit was found there{why_not}"
                ),
                _ => format!(
                    "exponent {lam:.6} 1/s, but no period of at most 200 returns found and no \
                     growing residences"
                ),
            },
        )
    };
    let amp: Vec<f64> = run
        .returns
        .iter()
        .map(|r| 0.5 * (r.e_max - r.e_min))
        .collect();
    let engine = lp.element.is_engine();
    let beta: Vec<f64> = run
        .returns
        .iter()
        .map(|r| r.beta_max_abs.to_degrees())
        .collect();
    let theta: Option<Vec<f64>> = run
        .returns
        .iter()
        .map(|r| r.theta_max_abs.map(f64::to_degrees))
        .collect();
    let bands = Bands {
        amplitude: Band::of(&amp).ok_or_else(|| Error::Numerical {
            what: "attractor study",
            detail: "non-finite amplitudes".into(),
        })?,
        sigma: if engine {
            let sig: Vec<f64> = amp.iter().map(|a| a / unit).collect();
            Band::of(&sig)
        } else {
            None
        },
        beta_deg: if engine { Band::of(&beta) } else { None },
        theta_deg: theta.as_deref().and_then(Band::of),
    };
    let return_map = run
        .returns
        .windows(2)
        .map(|w| [w[0].bias / unit, w[1].bias / unit])
        .collect();
    Ok(AttractorStudy {
        gain: lp.gain.value,
        sigma_unit: unit,
        symmetric,
        one_sided,
        settled,
        return_map,
        residences: res,
        lyapunov: lyap,
        classification: Classification {
            kind,
            reason,
            residence_means,
            returns_per_period: k,
        },
        bands,
        returns: n,
    })
}
