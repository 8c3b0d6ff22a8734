//! The loop: a linear part, a nonlinearity and a gain path, the one path every analysis takes.
//!
//! # The loop
//!
//! ```text
//!   u = N(e)            the nonlinearity (a [`Chain`] of elements; most often one [`Element`]):
//!                       engine with stops + sin, saturation, relay, rate limiter, ...
//!   e = -L(s) u         the linear part, L = (p0(s) + k p1(s)) F(s), affine in the gain k
//! ```
//!
//! The gain path names the parameter `k` that sweeps and continuations run along: `a1` (s) for
//! vehicle loops, any named gain (`k` by default) for a transfer function given by the user. The
//! closed loop with the nonlinearity's small-signal linearisation `Nlin(s)` ([`Loop::linearisation`])
//! has the characteristic polynomial `P = P0 + k P1`, affine in `k`, so the exact crossing method of
//! [`crate::linear`] gives the stable gains. Harmonic balance (`1 + N G = 0`, [`crate::balance`])
//! runs on [`Loop::describing`], the element's describing function with its branches; the time
//! domain on a state-space realisation of `L` ([`Loop::state_space`]).
//!
//! Constructors: [`Loop::lester`] (the paper's loop, eqs. (1)-(6), `L = (a0 + a1 s) A/C`) and
//! [`Loop::siso`] (`L = k num/den` with any element).
//!
//! # Amplitude
//!
//! Describing functions and limit cycles use an amplitude ratio `sigma = amplitude / scale` where
//! `scale` is [`Nonlinearity::beta_limit_rad`]: the stop angle `beta_l` (rad) for the engine, as in
//! the paper, and 1 for every other element, whose `amplitude` is in the input's own units.

use std::f64::consts::TAU;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::balance::LinearPart;
use crate::describing::EngineDf;
use crate::error::{require_finite, Error, Result};
use crate::labels::{BranchKind, BranchLabel, DfPoint};
use crate::lti::{AffineTf, StateSpace};
use crate::nonlinearity::{Chain, Element, Nonlinearity};
use crate::poly::Poly;
use crate::statics::StaticNonlinearity;
use crate::tf::Tf;
use crate::vehicle::Vehicle;

/// Largest number of frequencies of a delayed loop's harmonic-balance grid
/// ([`Loop::search_box`]).
pub const MAX_DELAY_GRID: usize = 4000;

/// The parameter a loop sweeps and continues along.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GainPath {
    /// Its name (`a1` for vehicle loops, `k` by default otherwise).
    pub name: String,
    /// Its value in the loop as built.
    pub value: f64,
}

/// A feedback loop `e = -L(s) u`, `u = N(e)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Loop {
    /// The linear part at the gain [`Loop::gain`].
    pub linear: LinearPart,
    /// The nonlinearity: a chain of elements and linear blocks from `e` to `u`, a single element
    /// being a chain of one ([`crate::nonlinearity::chain`]).
    pub element: Chain,
    /// The gain path.
    pub gain: GainPath,
    /// For vehicle loops, the attitude gain `a0` (kept for reports; the gain path is `a1`).
    pub a0: Option<f64>,
    /// For vehicle loops built from a loop file, the vehicle with its modes and filters (its
    /// physical state-space realisation serves the time domain).
    pub plant: Option<crate::plant::VehicleLoop>,
    /// For loops built from a state space ([`Loop::from_state_space`]), that realisation of `L/k`:
    /// the time domain runs on its states, so initial states are the user's.
    pub realisation: Option<StateSpace>,
    /// For loops built from a ring of several nonlinear blocks ([`crate::ring`]), the ring (the
    /// linear part is its closing link, the element its chain from the first place on).
    pub ring: Option<crate::nonlinearity::Ring>,
    /// For a loop with a delay, the delayed signal before the start of a time-domain run
    /// ([`crate::initial_history`]; the start held by default; set by `Loop::with_history`).
    pub history: crate::initial_history::InitialHistory,
}

impl Loop {
    /// A loop from its parts; checks the element (or chain), the gain and that `L` is proper.
    pub fn new(linear: LinearPart, element: impl Into<Chain>, gain_name: &str) -> Result<Self> {
        let element = element.into();
        element.validate()?;
        require_finite(gain_name, linear.k)?;
        let tf = linear.transfer_function();
        if tf.den.is_zero() {
            return Err(Error::invalid(
                "den",
                0.0,
                "must not be the zero polynomial",
            ));
        }
        let (dn, dd) = (tf.num.degree(), tf.den.degree().unwrap_or(0));
        if dn.is_some_and(|d| d > dd) {
            return Err(Error::invalid(
                "num",
                dn.unwrap_or(0) as f64,
                format!("numerator degree must not exceed the denominator degree {dd} (improper transfer function)"),
            ));
        }
        Ok(Loop {
            gain: GainPath {
                name: gain_name.to_string(),
                value: linear.k,
            },
            linear,
            element,
            a0: None,
            plant: None,
            realisation: None,
            ring: None,
            history: Default::default(),
        })
    }

    /// The paper's loop (eqs. (1)-(6)): the vehicle's plant `theta/gamma = A/C`, the autopilot
    /// `a0 + a1 s`, the engine with stops at `beta_limit_deg` and `gamma = sin(beta)`; the gain path
    /// is `a1`.
    pub fn lester(
        vehicle: &Vehicle,
        a0: f64,
        a1: f64,
        xi: f64,
        wn: f64,
        beta_limit_deg: f64,
    ) -> Result<Self> {
        crate::plant::check_gains(a0, a1)?;
        let plant = vehicle.plant()?;
        let mut l = Loop::new(
            LinearPart::paper(&plant, a0, a1),
            Element::engine(xi, wn, beta_limit_deg)?,
            "a1",
        )?;
        l.a0 = Some(a0);
        l.plant = Some(crate::plant::VehicleLoop::rigid(vehicle.clone()));
        Ok(l)
    }

    /// `L = k num/den` with the element `element`; the gain path is `gain_name` at `k`.
    pub fn siso(tf: &Tf, element: impl Into<Chain>, gain_name: &str, k: f64) -> Result<Self> {
        Loop::new(
            LinearPart::affine(&AffineTf::gain_times(tf)?, k),
            element,
            gain_name,
        )
    }

    /// `L = k (C (sI - A)^-1 B + D)` with the element `element`; the gain path is `gain_name` at
    /// `k`. Harmonic balance and linear stability use the transfer function of `ss`; the time
    /// domain runs on the states of `ss` (an initial state is in its coordinates).
    pub fn from_state_space(
        ss: &StateSpace,
        element: impl Into<Chain>,
        gain_name: &str,
        k: f64,
    ) -> Result<Self> {
        let mut l = Loop::siso(&ss.transfer_function(), element, gain_name, k)?;
        l.realisation = Some(ss.clone());
        Ok(l)
    }

    /// The same loop at another value of its gain.
    pub fn with_gain(&self, k: f64) -> Self {
        let mut l = self.clone();
        l.linear.k = k;
        l.gain.value = k;
        l
    }

    /// `L(s) = (n0 + k n1)/d` in one common denominator.
    pub fn affine(&self) -> AffineTf {
        let lp = &self.linear;
        AffineTf {
            n0: &lp.p0 * &lp.tf.num,
            n1: &lp.p1 * &lp.tf.num,
            d: lp.tf.den.clone(),
        }
    }

    /// The small-signal linearisation `Nlin(s)` of the loop's nonlinearity: the product of its
    /// stages' ([`Chain::linearisation`], [`Element::linearisation`]); for a single element the
    /// element's own.
    ///
    /// # Errors
    ///
    /// The relays have no small-signal gain (infinite at zero amplitude): linear stability is not
    /// defined for them.
    pub fn linearisation(&self) -> Result<Tf> {
        // A ring's stage errors name its blocks.
        self.element.linearisation().map_err(|e| self.ring_error(e))
    }

    /// The characteristic polynomial `P = P0 + k P1` of the loop closed through
    /// [`Loop::linearisation`].
    pub fn char_poly_parts(&self) -> Result<(Poly, Poly)> {
        let lp = &self.linear;
        if let Some(Element::Engine { xi, wn, .. }) = self.element.single() {
            if lp.p1 == Poly::monomial(1.0, 1) && lp.p0.degree().unwrap_or(0) == 0 {
                // The paper's form (a0 + a1 s) A/C: the same polynomials as `linear`, bit for bit.
                let p = crate::linear::LoopParams {
                    xi,
                    wn,
                    a0: lp.p0.coeff(0),
                };
                return Ok(crate::linear::char_poly_parts(&lp.tf, &p));
            }
        }
        Ok(self.affine().char_poly_parts(&self.linearisation()?))
    }

    /// The describing function of the element, as harmonic balance takes it; `every_branch` asks for
    /// every coexisting steady state of the engine.
    pub fn describing(&self, every_branch: bool) -> Result<ElementDf> {
        ElementDf::new(self.element.element("harmonic balance")?, every_branch)
    }

    /// A state-space realisation of `L` at the loop's gain, from the nonlinearity's output `u` to
    /// `y = L u` (so `e = -y`): the vehicle's physical states for vehicle loops
    /// ([`crate::plant::VehicleLoop::state_space`]), the user's realisation times the gain for loops
    /// from a state space ([`Loop::from_state_space`]), otherwise the controllable canonical form of
    /// the common-denominator transfer function.
    pub fn state_space(&self) -> Result<StateSpace> {
        match (&self.plant, self.a0, &self.realisation) {
            (Some(p), Some(a0), _) => p.state_space(a0, self.linear.k),
            (_, _, Some(ss)) => {
                let k = self.linear.k;
                StateSpace::new(ss.a.clone(), ss.b.clone(), &ss.c * k, ss.d * k)
            }
            _ => StateSpace::from_tf(&self.linear.transfer_function()),
        }
    }

    /// The exact set of stable gains `k > 0` of the loop closed through its linearisation, with
    /// every gain where a closed-loop root crosses the imaginary axis ([`crate::linear`]'s crossing
    /// method on `P = P0 + k P1`). For the paper's loop this is [`crate::linear::stable_set`].
    /// With a delay, the certified crossings of `|k| <=` [`Loop::default_gain_bound`]
    /// ([`Loop::stable_gains_within`]).
    pub fn stable_gains(&self) -> Result<GainStability> {
        if self.delay() > 0.0 {
            return Ok(self.stable_gains_within(self.default_gain_bound())?.0);
        }
        let (p0, p1) = self.char_poly_parts()?;
        let (stable, crossings) = match (self.element.single(), self.a0) {
            (Some(Element::Engine { wn, .. }), Some(_)) => {
                crate::linear::stable_gain_intervals_scaled(&p0, &p1, wn.max(1.0))
            }
            _ => crate::linear::stable_gain_intervals(&p0, &p1),
        };
        Ok(GainStability {
            gain: self.gain.name.clone(),
            stable,
            crossings,
        })
    }

    /// The boundary branches `amplitude(k)` (figures 12-13 for the paper's loop) along the gain up
    /// to `opts.a1_max`, by pseudo-arclength continuation from the linear crossings and from the
    /// limit cycles the global search finds ([`crate::balance::boundary_branches`]).
    pub fn boundaries(
        &self,
        opts: &crate::balance::ContinuationOptions,
        every_branch: bool,
    ) -> Result<(Vec<crate::balance::Branch>, Vec<f64>)> {
        let df = self.describing(every_branch)?;
        let table = crate::balance::DfTable::new(&df, self.search_box())?;
        self.boundaries_on(&table, opts)
    }

    /// The boundary branches on a table of the loop's describing function, whatever it is (an
    /// element's, a chain's, a ring's): [`crate::balance::boundary_branches`] from the crossings
    /// of the loop closed through its linearisation (none where it has none) and from every
    /// cycle the global search finds on `table`; with the linear crossings' gains.
    ///
    /// # Errors
    ///
    /// Those of the continuation.
    pub fn boundaries_on<N: crate::nonlinearity::Nonlinearity + ?Sized>(
        &self,
        table: &crate::balance::DfTable<'_, N>,
        opts: &crate::balance::ContinuationOptions,
    ) -> Result<(Vec<crate::balance::Branch>, Vec<f64>)> {
        let cr = match self.stable_gains() {
            Ok(g) => g.crossings,
            Err(_) => Vec::new(),
        };
        crate::balance::boundary_branches(table, &self.linear, &cr, opts)
    }
}

/// The stable gains of a loop: [`Loop::stable_gains`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GainStability {
    /// The gain's name.
    pub gain: String,
    /// Stable intervals of the gain (`k > 0`).
    pub stable: Vec<crate::linear::Interval>,
    /// Gains where a closed-loop root is on the imaginary axis, ascending, with the frequency.
    pub crossings: Vec<crate::linear::Crossing>,
}

/// The describing function of an [`Element`] (see the module docs for the amplitude scale).
#[derive(Debug, Clone, PartialEq)]
pub struct ElementDf {
    element: Element,
    engine: Option<EngineDf>,
}

impl ElementDf {
    /// The describing function of `element`; `every_branch` asks for every coexisting steady state
    /// of the engine (the other elements have one branch).
    pub fn new(element: Element, every_branch: bool) -> Result<Self> {
        element.validate()?;
        let engine = match element {
            Element::Engine {
                xi,
                wn,
                beta_limit_deg,
                coupling,
            } => {
                crate::describing::check_domain(xi, wn)?;
                let e = EngineDf::new(xi, wn, beta_limit_deg)?.with_coupling(coupling);
                Some(if every_branch {
                    e.with_every_branch()
                } else {
                    e
                })
            }
            _ => None,
        };
        Ok(ElementDf { element, engine })
    }

    /// The element.
    pub fn element(&self) -> &Element {
        &self.element
    }
}

/// Harmonic amplitudes `k = 1..=k_max` of a periodic waveform sampled on `samples` equal steps of
/// one period (trapezoidal rule, spectrally accurate for smooth periodic signals).
fn harmonic_amplitudes(values: &[f64], k_max: usize) -> Vec<f64> {
    let m = values.len() as f64;
    (1..=k_max)
        .map(|k| {
            let (mut a, mut b) = (0.0, 0.0);
            for (i, v) in values.iter().enumerate() {
                let t = TAU * k as f64 * i as f64 / m;
                a += v * t.sin();
                b += v * t.cos();
            }
            2.0 * a.hypot(b) / m
        })
        .collect()
}

impl Nonlinearity for ElementDf {
    fn branches(&self, sigma: f64, w: f64) -> Result<Vec<DfPoint>> {
        if let Some(e) = &self.engine {
            return e.branches(sigma, w);
        }
        match self.element {
            Element::Static { element } => {
                if let StaticNonlinearity::RelayHysteresis { half_width, .. } = element {
                    if sigma < half_width {
                        // The relay never switches: no describing function, no branch.
                        return Ok(Vec::new());
                    }
                }
                Ok(vec![element.df_point(sigma)?])
            }
            Element::RateLimit { rate } => {
                let rl = crate::ratelimit::RateLimiter::new(rate)?;
                Ok(vec![DfPoint {
                    n: rl.describing_function(sigma, w)?,
                    branch: BranchLabel::of(BranchKind::RateLimit),
                    attracting: true,
                }])
            }
            Element::Engine { .. } => Err(Error::Numerical {
                what: "engine describing function",
                detail: "built without its engine table".into(),
            }),
        }
    }

    fn harmonics(
        &self,
        sigma: f64,
        w: f64,
        branch: &BranchLabel,
        k_max: usize,
    ) -> Result<Option<Vec<f64>>> {
        if let Some(e) = &self.engine {
            return e.harmonics(sigma, w, branch, k_max);
        }
        match self.element {
            Element::Static { element } => {
                if matches!(element, StaticNonlinearity::RelayHysteresis { half_width, .. } if sigma < half_width)
                {
                    return Ok(None);
                }
                let pts = element.periodic_response(sigma, 2048)?;
                let ys: Vec<f64> = pts[..pts.len() - 1].iter().map(|p| p.y).collect();
                Ok(Some(harmonic_amplitudes(&ys, k_max)))
            }
            Element::RateLimit { rate } => Ok(Some(
                crate::ratelimit::RateLimiter::new(rate)?.harmonics(sigma, w, k_max)?,
            )),
            Element::Engine { .. } => Ok(None),
        }
    }

    fn beta_limit_rad(&self) -> f64 {
        match &self.engine {
            Some(e) => e.beta_limit_rad(),
            None => 1.0,
        }
    }

    fn domain_edge(&self) -> Option<f64> {
        self.element.domain_edge()
    }
}

/// The loop at one gain with a linear verdict: what [`crate::balance::case`] gives for the paper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoopCase {
    /// The gain.
    pub gain: f64,
    /// Whether the linearised loop is stable (`None` where the element has no linearisation); for
    /// an element with a dead band, whether small motions come to rest
    /// ([`crate::linear::small_motions_rest`]).
    pub linearly_stable: Option<bool>,
    /// The limit cycles.
    pub limit_cycles: crate::balance::LimitCycles,
    /// The figure-11 verdict (with an undefined linear verdict taken as unstable).
    pub verdict: crate::balance::Verdict,
}

impl Loop {
    /// The limit cycles of the loop at its gain in the search box `bx` (every branch of the engine
    /// with `every_branch`), with the linear verdict when the element has a linearisation.
    pub fn case(&self, bx: crate::balance::SearchBox, every_branch: bool) -> Result<LoopCase> {
        let df = self.describing(every_branch)?;
        let table = crate::balance::DfTable::new(&df, bx)?;
        self.case_in(&table)
    }

    /// [`Loop::case`] on a table of the element's describing function built once (it does not
    /// depend on the gain: sweeps build it once for every gain).
    pub fn case_in(&self, table: &crate::balance::DfTable<'_, ElementDf>) -> Result<LoopCase> {
        let mut limit_cycles = crate::balance::limit_cycles(table, &self.linear)?;
        // An asymmetric static element's cycles are biased: the dual-input balance finds them
        // (and the symmetric ones it has too).
        if let Some(Element::Static { element }) = self.element.single() {
            if !element.is_odd() {
                limit_cycles.cycles = crate::balance::biased_limit_cycles(
                    &element,
                    &self.linear,
                    table.search_box(),
                )?
                .iter()
                .map(|c| c.to_limit_cycle(&element))
                .collect();
            }
        }
        let linearly_stable = self.linear_verdict()?;
        let verdict =
            crate::balance::verdict(&limit_cycles.cycles, linearly_stable.unwrap_or(false));
        Ok(LoopCase {
            gain: self.linear.k,
            linearly_stable,
            limit_cycles,
            verdict,
        })
    }

    /// Whether the loop closed through its nonlinearity's linearisation is stable (`None` where
    /// the nonlinearity has none); with a dead band, whether small motions come to rest.
    pub fn linear_verdict(&self) -> Result<Option<bool>> {
        Ok(match self.char_poly_parts() {
            // With a delay the count of the quasi-polynomial's right-half-plane roots (a dead
            // band opens the loop for small motions, and then the delay plays no part).
            Ok(_) if self.delay() > 0.0 && !self.element.has_dead_band() => {
                Some(self.delayed_stable()?)
            }
            Ok((p0, p1)) => Some(crate::linear::small_motions_rest(
                &(&p0 + &p1.scale(self.linear.k)),
                self.element.has_dead_band(),
            )),
            Err(_) => None,
        })
    }

    /// A search box that fits the loop: the engine keeps the paper's box
    /// ([`crate::balance::SearchBox::default`]); other elements search amplitudes over eight decades
    /// around their own scale (breakpoint, half-width, level or gap) and frequencies from a tenth of
    /// the smallest to ten times the largest non-zero pole or zero magnitude of `L` (0.01-100 rad/s
    /// when there is none), clamped to `[1e-6, 1e6]` rad/s. With a delay `tau`, the frequencies
    /// of the elements other than the engine reach at least `2 pi/tau` (the delay alone brings
    /// the phase to `-180` degrees at `pi/tau`, and a lagging `L` sooner), at the same density of
    /// the log grid (the engine keeps the paper's box, whose top already lies where the engine
    /// attenuates the loop by orders of magnitude); and the grid is refined (up to
    /// [`MAX_DELAY_GRID`] frequencies) until the delay turns the phase by at most a quarter turn
    /// from one frequency to the next, so that no crossing of `-180` degrees falls between two
    /// nodes unseen.
    pub fn search_box(&self) -> crate::balance::SearchBox {
        let mut bx = self.rational_search_box();
        let tau = self.delay();
        if tau > 0.0 {
            let top = (std::f64::consts::TAU / tau).min(1e6);
            if !self.element.is_engine() && top > bx.w_max {
                let grow = (top / bx.w_min).ln() / (bx.w_max / bx.w_min).ln();
                bx.n_w = (((bx.n_w - 1) as f64 * grow).ceil() as usize + 1).min(MAX_DELAY_GRID);
                bx.w_max = top;
            }
            let r = 1.0 + std::f64::consts::FRAC_PI_2 / (tau * bx.w_max);
            let need = 1.0 + (bx.w_max / bx.w_min).ln() / r.ln();
            bx.n_w = bx.n_w.max((need.ceil() as usize).min(MAX_DELAY_GRID));
        }
        bx
    }

    fn rational_search_box(&self) -> crate::balance::SearchBox {
        use crate::balance::SearchBox;
        // A chain with the engine keeps the paper's box; another chain's amplitude is its first
        // element's input's, and that element sets the scale.
        let first = self.element.stages().iter().find_map(|s| match s {
            crate::nonlinearity::Stage::Element(e) => Some(*e),
            crate::nonlinearity::Stage::Linear(_) => None,
        });
        let (Some(first), None) = (first, self.element.engine()) else {
            return SearchBox::default();
        };
        let a_ref = match first {
            Element::Engine { .. } => return SearchBox::default(),
            Element::RateLimit { .. } => 1.0,
            Element::Static { element } => match element {
                StaticNonlinearity::Saturation { breakpoint, .. } => breakpoint,
                StaticNonlinearity::DeadZone { half_width, .. } => {
                    if half_width > 0.0 {
                        half_width
                    } else {
                        1.0
                    }
                }
                StaticNonlinearity::Relay { level } => level,
                StaticNonlinearity::RelayHysteresis { level, half_width } => half_width.max(level),
                StaticNonlinearity::Backlash { half_gap, .. } => {
                    if half_gap > 0.0 {
                        half_gap
                    } else {
                        1.0
                    }
                }
                StaticNonlinearity::Sine => 1.0,
                other => other.amplitude_scale(),
            },
        };
        // Keep the amplitude range finite for extreme element parameters (fuzz target `loop_file`:
        // a hysteresis half-width of 1e308 gave `sigma_max = inf`); the analyses then refuse the
        // box by `SearchBox`'s own range check, naming the amplitude range.
        let a_ref = a_ref.min(1e300);
        let tf = self.linear.transfer_function();
        let mags: Vec<f64> = tf
            .poles()
            .into_iter()
            .chain(tf.zeros())
            .map(|r| r.norm())
            .filter(|m| m.is_finite() && *m > 1e-9)
            .collect();
        let (lo, hi) = if mags.is_empty() {
            (0.01, 100.0)
        } else {
            let lo = mags.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = mags.iter().copied().fold(0.0, f64::max);
            (0.1 * lo, 10.0 * hi)
        };
        SearchBox {
            sigma_min: 1e-4 * a_ref,
            sigma_max: 1e4 * a_ref,
            w_min: lo.clamp(1e-6, 1e6),
            w_max: hi.clamp(1e-6, 1e6).max(10.0 * lo.clamp(1e-6, 1e6)),
            n_sigma: 97,
            n_w: 110,
            margin: 0.25,
        }
    }

    /// `L(jw)` at the loop's gain, times `e^{-j w tau}` when the loop has a delay.
    pub fn l_jw(&self, w: f64) -> Complex64 {
        self.linear.g(w)
    }
}

impl Loop {
    /// A state of [`Loop::time_loop`] on the linearised limit cycle of a harmonic-balance
    /// prediction (`amplitude` of `e` in the element's units, `sigma` for the engine, frequency
    /// `w`), at the instant `e = 0` rising: `e(t) = A sin(w t)`, the element's output's fundamental
    /// `u ~ Im(N A e^{jwt})`, the linear state `x(t) = Im((jwI - A)^-1 B N A e^{jwt})` (so that
    /// `e = -C x` is the assumed sine where `1 + N L = 0`), and the element's own states from the
    /// same harmonics (the engine's angle from its linear response `E(jw) A`, clipped to the stops;
    /// a hysteretic relay below its upper switching point; backlash and rate limiter at `Im(N A)`).
    ///
    /// # Errors
    ///
    /// A frequency at a pole of the state matrix, no describing-function branch at the point, or
    /// the errors of [`Loop::simulation_loop`].
    pub fn cycle_start(&self, amplitude: f64, w: f64) -> Result<Vec<f64>> {
        crate::error::require_positive("amplitude", amplitude)?;
        crate::error::require_positive("w", w)?;
        if self.element.single().is_none() {
            // A chain's or a ring's stages from their steady state under the sine.
            return self.chain_cycle_start(amplitude, w);
        }
        let tl = self.simulation_loop()?;
        let df = self.describing(false)?;
        let n = df
            .branches(amplitude, w)?
            .first()
            .map(|b| b.n)
            .ok_or_else(|| Error::Numerical {
                what: "linearised cycle",
                detail: format!("no describing-function branch at amplitude {amplitude}, w {w}"),
            })?;
        let a_e = amplitude * df.beta_limit_rad();
        // With a delay the element's output lags its input by `w tau`.
        let u = if self.delay() > 0.0 {
            n * a_e * Complex64::from_polar(1.0, -w * self.delay())
        } else {
            n * a_e
        };
        let xs = forced_state(&tl.linear, w, u)?;
        let s: Vec<f64> = match self.element.element("the linearised cycle")? {
            Element::Engine {
                xi,
                wn,
                beta_limit_deg,
                ..
            } => {
                let bl = beta_limit_deg.to_radians();
                let b = crate::linear::engine_tf(xi, wn).eval_jw(w) * a_e;
                let beta = b.im.clamp(-bl, bl);
                let beta_dot = if beta.abs() < bl { w * b.re } else { 0.0 };
                vec![beta, beta_dot]
            }
            Element::RateLimit { .. } => vec![u.im],
            Element::Static { element } => match element {
                StaticNonlinearity::RelayHysteresis { level, .. } => vec![-level],
                StaticNonlinearity::Backlash { .. } => vec![u.im],
                _ => Vec::new(),
            },
        };
        if xs.iter().chain(&s).any(|v| !v.is_finite()) {
            // Regression: `--near-cycle 1e308:1e308` overflowed to a NaN start reported as a
            // state the user never set. Name the cycle's own values instead.
            return Err(Error::invalid(
                "amplitude",
                amplitude,
                format!(
                    "with w = {} rad/s the start on the linearised cycle overflows (not finite)",
                    crate::error::show(w)
                ),
            ));
        }
        tl.state(&xs, &s)
    }
}

/// The linear part's state at `t = 0` of its forced response to the input `u(t) = Im(U e^{jwt})`:
/// `x = Im((jwI - A)^-1 B U)` ([`Loop::cycle_start`], and a chain's,
/// [`crate::time::chain`]'s start).
///
/// # Errors
///
/// [`Error::Numerical`] when `jw I - A` is singular.
pub(crate) fn forced_state(ss: &StateSpace, w: f64, u: Complex64) -> Result<Vec<f64>> {
    let k = ss.order();
    let m = nalgebra::DMatrix::from_fn(k, k, |i, j| {
        let v = Complex64::new(-ss.a[(i, j)], 0.0);
        if i == j {
            v + Complex64::new(0.0, w)
        } else {
            v
        }
    });
    let rhs = nalgebra::DVector::from_iterator(k, ss.b.iter().map(|&b| u * b));
    let x = m.lu().solve(&rhs).ok_or_else(|| Error::Numerical {
        what: "linearised cycle",
        detail: format!("jw I - A is singular at w = {w}"),
    })?;
    Ok(x.iter().map(|z| z.im).collect())
}
