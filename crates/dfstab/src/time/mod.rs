//! The time domain of the general loop: any strictly proper linear part in state space closed
//! around any [`Element`], simulated event-exactly, with its exact periodic orbits.
//!
//! # The loop
//!
//! [`TimeLoop`] is `x' = A x + B u`, `e = -C x` (negative feedback, `D = 0`), `u = N(e)` with `N`
//! one of the elements of [`crate::nonlinearity`]. The state of the loop is `[x; s]`: the `n`
//! states of the linear part followed by the element's continuous states `s`
//! ([`TimeLoop::element_states`]):
//!
//! | element | `s` | modes ([`ElementMode`]) | events |
//! |---------|-----|-------------------------|--------|
//! | saturation, dead zone | none | `Inner`, `Upper`, `Lower` | `e = +-breakpoint` (each piece is smooth) |
//! | sine | none | `Inner` | none |
//! | relay | none | `High`, `Low` | `e = 0`; sliding (Zeno) is an error |
//! | relay with hysteresis | the level `+-M` | `High`, `Low` | `e = -h` falling, `e = +h` rising |
//! | backlash | `u` | `EngagedUp`, `EngagedDown`, `Free` | `e' = 0` (engaged to free), `k (e -+ b) = u` (free to engaged) |
//! | rate limiter | `u` | `Tracking`, `SlewUp`, `SlewDown` | `e' = +-rate` (tracking to slewing), `u = e` (back) |
//! | engine | `beta, beta'` | `Engine(Free / OnUpperStop / OnLowerStop)` | stops of eq. (4), by [`crate::hybrid`] |
//!
//! `e' = -C (A x + B u)` is available in every mode because `D = 0`. The mode is never an input:
//! it follows from the state ([`element`] documents the rule), so a state vector alone fixes the
//! motion and is what [`orbit`] solves for.
//!
//! # Modules
//!
//! - [`element`]: the time-domain model of every element (right-hand side, events, resets) and the
//!   event-driven driver (the engine uses [`crate::hybrid::HybridDriver`] unchanged).
//! - [`chain`]: the time domain of a chain of more than one stage (every stage's state and
//!   events, its driver behind the same runner as [`element`]'s), and the chain's
//!   describing function from its exact periodic steady state ([`chain::df`]), tabulated
//!   ([`chain::table`]).
//! - [`input`]: what excites a run: disturbances (a reference added to `e`, an input added to
//!   `u`; for vehicle loops the programmed attitude and an external moment, as in the paper) and
//!   vehicle initial states in engineering units.
//! - [`sim`]: [`sim::simulate_observed`] (and [`sim::simulate`]): one run with its time history,
//!   divergence bounds (the paper's for engine and vehicle loops).
//! - [`start`]: [`start::RunStart`], where a run starts (the vehicle's state in engineering
//!   units, a state vector or a predicted cycle), resolved the same way for every entry point.
//! - [`measure`]: the section, outcome detection ([`measure::Outcome`]), the measured
//!   fundamental of `e` (and of `u`), period, bias, events per period, and the engine's (`sigma`,
//!   `beta0_deg`, stop fractions, impacts, per-cycle bias) and the vehicle's (`theta_amp_deg`)
//!   quantities.
//! - [`orbit`]: [`orbit::find_orbit`], the exact periodic orbit by Newton on the Poincaré return map
//!   `e' = 0` falling, with its Floquet multipliers.
//!
//! # Capacity
//!
//! [`crate::ode::Dop853`] works on fixed-size arrays. The loop is integrated in a state of
//! capacity 5, 8, 16 or 32 (the smallest with `n + 2` entries; the last two slots hold the element
//! states); unused slots have derivative zero and are left out of everything reported. The
//! integrator's error norm averages over the loop's *norm capacity*, 8, 16 or 32 (the smallest
//! of those with `n + 2` entries), whatever the array's length: the unused slots add exactly zero
//! to the norm, so a loop's steps and results are the same to the bit at every capacity (the
//! paper's loop, 5 states, runs at capacity 5 with the steps it had at capacity 8; the test
//! `capacity_leaves_every_bit_of_a_run`). The padding of the norm loosens the effective tolerance by at most
//! `sqrt(8 / (n + 2))` (at most 1.6 at `n = 1`): immaterial at the default `rtol` of 1e-10.
//! Linear parts of more than 30 states are rejected.
//!
//! # References
//!
//! H. C. Lester, NASA TN D-3035 (1965), eqs. (3)-(4) (the engine). Ya. Z. Tsypkin, *Relay Control
//! Systems*, Cambridge University Press 1984 (the exact relay oscillation used in the tests).

pub mod attractor;
pub mod chain;
pub mod continuation;
pub mod delayed;
pub mod element;
pub mod history;
pub mod input;
pub mod measure;
pub mod monodromy;
pub(crate) mod newton;
pub mod orbit;
pub(crate) mod shapes;
pub mod sim;
pub mod start;
pub mod threshold;

use crate::error::{Error, Result};
use crate::lti::StateSpace;
use crate::nonlinearity::Element;
use crate::statics::StaticNonlinearity;

pub use element::ElementMode;

/// Largest order of the linear part.
pub const MAX_ORDER: usize = 30;

/// A closed loop for the time domain: `x' = A x + B u`, `e = -C x`, `u = element(e)`.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeLoop {
    /// The linear part from `u` to `y = C x` (strictly proper: `D = 0`).
    pub linear: StateSpace,
    /// The nonlinear element from `e = -y` to `u`.
    pub element: Element,
    /// For a vehicle loop ([`crate::feedback::Loop::time_loop`] of a loop with a plant): what its
    /// physical states are and how the programmed attitude and an external moment enter
    /// ([`TimeLoop::with_vehicle`]).
    pub vehicle: Option<VehicleStates>,
    /// The delay of the element's input, `u(t) = N(e(t - tau))`, with the input's history
    /// before the start ([`TimeLoop::with_delay`]; [`delayed`] documents the method). `None`: no
    /// delay.
    pub delay: Option<history::Delay>,
    /// The loop's nonlinearity when it is a chain of more than one stage ([`chain`]; `element`
    /// is then the chain's last element); `None` for a single element.
    pub chain: Option<crate::nonlinearity::Chain>,
}

/// The vehicle part of a [`TimeLoop`]: the names of the physical states of
/// [`crate::plant::VehicleLoop::state_space`] (`y_dot`, `theta`, `theta_dot` first) and its
/// external inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleStates {
    /// Names of the linear states, in order.
    pub names: Vec<String>,
    /// How the programmed attitude and an added pitch acceleration enter.
    pub inputs: crate::plant::VehicleInputs,
}

/// Index of the attitude `theta` (rad) among a vehicle loop's states.
pub const THETA: usize = 1;
/// Index of the pitch rate `theta'` (rad/s) among a vehicle loop's states.
pub const THETA_DOT: usize = 2;
/// Index of the normal velocity `y'` (in/s) among a vehicle loop's states.
pub const Y_DOT: usize = 0;

impl TimeLoop {
    /// Checks the parts: a valid element, a linear part with finite entries, `D = 0` and order
    /// `1..=`[`MAX_ORDER`].
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `d`, `order` or the element's parameter.
    pub fn new(linear: StateSpace, element: Element) -> Result<Self> {
        element.validate()?;
        let linear = StateSpace::new(linear.a, linear.b, linear.c, linear.d)?;
        if linear.d != 0.0 {
            return Err(Error::invalid(
                "d",
                linear.d,
                "must be 0: the time domain needs a strictly proper linear part (no direct feedthrough)",
            ));
        }
        let n = linear.order();
        if n == 0 || n > MAX_ORDER {
            return Err(Error::invalid(
                "order",
                n as f64,
                format!("the linear part must have 1 to {MAX_ORDER} states"),
            ));
        }
        Ok(Self {
            linear,
            element,
            vehicle: None,
            delay: None,
            chain: None,
        })
    }

    /// The loop closed around a chain ([`chain`]): a chain of one is its element
    /// ([`TimeLoop::new`], the same loop bit for bit); a longer one is checked
    /// ([`chain`]'s module docs list what it takes so far).
    ///
    /// # Errors
    ///
    /// Those of [`TimeLoop::new`], and [`Error::InvalidParameter`] naming `nonlinearity[i]` for
    /// a stage the chain's time domain does not take.
    pub fn with_chain(
        linear: StateSpace,
        nonlinearity: crate::nonlinearity::Chain,
    ) -> Result<Self> {
        // A ring of several places ([`crate::nonlinearity::ring`]) is its chain
        // `P_0 > G_0 > ... > P_{m-1}` closed by `k G_{m-1}`: the same loop, run as a chain.
        if let Some(e) = nonlinearity.single() {
            return Self::new(linear, e);
        }
        nonlinearity.validate()?;
        chain::check(&nonlinearity)?;
        let last = nonlinearity
            .stages()
            .iter()
            .rev()
            .find_map(|s| match s {
                crate::nonlinearity::Stage::Element(e) => Some(*e),
                _ => None,
            })
            .ok_or_else(|| {
                Error::invalid(
                    "nonlinearity",
                    nonlinearity.len() as f64,
                    "a chain needs at least one nonlinear element",
                )
            })?;
        let mut tl = Self::new(linear, last)?;
        chain::layout(&nonlinearity)?;
        tl.chain = Some(nonlinearity);
        capacity(tl.integration_order())?;
        Ok(tl)
    }

    /// The order the integration capacity is chosen for ([`capacity`]): `n`, plus the states of
    /// a chain's stages but the last ([`chain`]'s *The state*), plus with a delay the slot of a
    /// chain's delayed input ([`chain`]'s *The delay*).
    pub(crate) fn integration_order(&self) -> usize {
        self.order()
            + self
                .chain
                .as_ref()
                .and_then(|c| chain::layout(c).ok())
                .map_or(0, |(pre, _)| pre + usize::from(self.delay.is_some()))
    }

    /// The loop with its element (a chain's first stage: [`chain`]'s *The delay*) driven by the
    /// delayed input `e(t - tau)`, `e(t)` for `t < 0` given by `history` ([`delayed`]). A zero delay is no delay: the loop is returned
    /// unchanged, and its runs are bit for bit those without one.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `delay` (negative or not finite:
    /// [`delayed::check_element`]), `order` (a chain whose states and delayed input do not fit
    /// [`MAX_ORDER`]) or `history`
    /// ([`history::InitialHistory::check`]: not finite, samples not covering `[-tau, 0]`, or a
    /// history other than the default without a delay).
    pub fn with_delay(mut self, tau: f64, history: history::InitialHistory) -> Result<Self> {
        if tau == 0.0 {
            history.check(tau)?;
            self.delay = None;
            return Ok(self);
        }
        let d = history::Delay::new(tau, history)?;
        delayed::check_element(&self.element, tau)?;
        self.delay = Some(d);
        // A chain's delayed input takes a slot of its own ([`chain`]'s *The delay*).
        capacity(self.integration_order())?;
        Ok(self)
    }

    /// The loop as a vehicle loop: its linear states are the physical states named `names`
    /// (`y_dot`, `theta`, `theta_dot` first, as [`crate::plant::VehicleLoop::state_space`] orders
    /// them) and `inputs` says how the programmed attitude and an external moment enter.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] when the names or input vectors do not have one entry per
    /// linear state (at least three).
    pub fn with_vehicle(
        mut self,
        names: Vec<String>,
        inputs: crate::plant::VehicleInputs,
    ) -> Result<Self> {
        let n = self.order();
        for (what, len) in [
            ("vehicle state names", names.len()),
            ("attitude input", inputs.attitude_b.len()),
            ("moment input", inputs.moment_b.len()),
        ] {
            if len != n || n < 3 {
                return Err(Error::invalid(
                    what,
                    len as f64,
                    format!("must have one entry per linear state ({n}, at least 3)"),
                ));
            }
        }
        self.vehicle = Some(VehicleStates { names, inputs });
        Ok(self)
    }

    /// Names of the entries of a state vector: the vehicle's physical states (or `x0`, `x1`,
    /// ...), then the element's (`level` of a relay with hysteresis, `u` of backlash and rate
    /// limiter, `beta` and `beta_dot` of the engine).
    pub fn state_names(&self) -> Vec<String> {
        let mut v: Vec<String> = match &self.vehicle {
            Some(vs) => vs.names.clone(),
            None => (0..self.order()).map(|i| format!("x{i}")).collect(),
        };
        if let Some(names) = self.chain.as_ref().and_then(|c| chain::state_names(c).ok()) {
            v.extend(names);
            return v;
        }
        let el: &[&str] = match self.element_states() {
            0 => &[],
            2 => &["beta", "beta_dot"],
            _ => match self.element {
                Element::Static {
                    element: StaticNonlinearity::RelayHysteresis { .. },
                } => &["level"],
                _ => &["u"],
            },
        };
        v.extend(el.iter().map(|s| s.to_string()));
        v
    }

    /// The engine's stop angle `beta_l`, rad, for an engine loop.
    pub fn beta_limit(&self) -> Option<f64> {
        match self.element {
            Element::Engine { beta_limit_deg, .. } => Some(beta_limit_deg.to_radians()),
            _ => None,
        }
    }

    /// Order `n` of the linear part.
    pub fn order(&self) -> usize {
        self.linear.order()
    }

    /// Number of continuous element states after the `n` linear states (see the module docs):
    /// 0 for saturation, dead zone, sine and relay; 1 for relay with hysteresis (its level),
    /// backlash and rate limiter (their output `u`); 2 for the engine (`beta`, `beta'`).
    pub fn element_states(&self) -> usize {
        if let Some((pre, last)) = self.chain.as_ref().and_then(|c| chain::layout(c).ok()) {
            return pre + last;
        }
        states_of(&self.element)
    }

    /// Length of a state vector of this loop: `order() + element_states()`.
    pub fn state_len(&self) -> usize {
        self.order() + self.element_states()
    }

    /// `e = -C x` of a state vector (`x` its first `n` entries).
    pub fn error_signal(&self, state: &[f64]) -> f64 {
        -self
            .linear
            .c
            .iter()
            .zip(state)
            .map(|(c, x)| c * x)
            .sum::<f64>()
    }

    /// A state vector with linear state `x` and element states `s` (checked lengths).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] when a length is wrong.
    pub fn state(&self, x: &[f64], s: &[f64]) -> Result<Vec<f64>> {
        if x.len() != self.order() {
            return Err(Error::invalid(
                "x",
                x.len() as f64,
                format!("must have {} entries", self.order()),
            ));
        }
        if s.len() != self.element_states() {
            return Err(Error::invalid(
                "element state",
                s.len() as f64,
                format!("must have {} entries", self.element_states()),
            ));
        }
        Ok(x.iter().chain(s).copied().collect())
    }
}

/// The integration capacity for `n` linear states (see the module docs).
pub(crate) fn capacity(n: usize) -> Result<usize> {
    match n + 2 {
        k if k <= 5 => Ok(5),
        k if k <= 8 => Ok(8),
        k if k <= 16 => Ok(16),
        k if k <= 32 => Ok(32),
        _ => Err(Error::invalid(
            "order",
            n as f64,
            format!("the linear part must have at most {MAX_ORDER} states"),
        )),
    }
}

/// The number of components the integrator's error norm averages over for `n` linear states:
/// 8, 16 or 32, the smallest with `n + 2` entries (see the module docs), whatever the capacity.
pub(crate) fn norm_capacity(n: usize) -> usize {
    match n + 2 {
        k if k <= 8 => 8,
        k if k <= 16 => 16,
        _ => 32,
    }
}

/// Calls the const-generic function `$f::<N>` with the capacity chosen for `$order`.
macro_rules! dispatch {
    ($order:expr, $f:ident ( $($arg:expr),* $(,)? )) => {
        match $crate::time::capacity($order)? {
            5 => $f::<5>($($arg),*),
            8 => $f::<8>($($arg),*),
            16 => $f::<16>($($arg),*),
            _ => $f::<32>($($arg),*),
        }
    };
}
pub(crate) use dispatch;

/// Checks that every entry is finite and the length is `len`.
pub(crate) fn check_state(name: &str, v: &[f64], len: usize) -> Result<()> {
    if v.len() != len {
        return Err(Error::invalid(
            name,
            v.len() as f64,
            format!("must have {len} entries (linear states, then element states)"),
        ));
    }
    if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(Error::invalid(
            format!("{name}[{i}]"),
            *x,
            "must be a finite number",
        ));
    }
    Ok(())
}

/// The time domain's constructor on [`crate::feedback::Loop`], here so that the loop's module
/// does not import the time domain (the time domain builds on the loop, not the other way round).
impl crate::feedback::Loop {
    /// The loop in the time domain (this module): [`crate::feedback::Loop::state_space`] with the element;
    /// for a vehicle loop with the names of its physical states and the inputs of the programmed
    /// attitude and an external moment ([`TimeLoop::with_vehicle`]).
    ///
    /// # Errors
    ///
    /// A loop with a delay ([`crate::feedback::Loop::require_undelayed`]; simulations, periodic
    /// orbits, their continuation and attractors take [`crate::feedback::Loop::simulation_loop`]
    /// or [`crate::feedback::Loop::exact_loop`]), a chain of several stages, and the errors of
    /// [`crate::feedback::Loop::state_space`] and [`TimeLoop::new`].
    pub fn time_loop(&self) -> Result<TimeLoop> {
        self.require_undelayed("this analysis (it takes one element without a delay)")?;
        self.element
            .element("this analysis (it takes one element without a delay)")?;
        self.undelayed_time_loop()
    }

    /// The loop in the time domain for the exact orbits and their continuation without a delay:
    /// a single element's or a chain's (and so a ring's). [`crate::feedback::Loop::time_loop`]
    /// refuses a chain; a delayed loop's orbits and continuation take
    /// [`crate::feedback::Loop::simulation_loop`] and the delayed return map, and so do the
    /// attractors ([`crate::time::attractor::study_loop`]).
    ///
    /// # Errors
    ///
    /// A loop with a delay, and those of [`crate::feedback::Loop::simulation_loop`].
    pub fn exact_loop(&self) -> Result<TimeLoop> {
        self.require_undelayed(
            "this continuation of exact orbits (it takes a loop without a delay)",
        )?;
        self.simulation_loop()
    }

    /// The loop in the time domain with its delay, if any ([`TimeLoop::with_delay`], with the
    /// loop's initial history, by default the start held before `t = 0`): what simulations take
    /// ([`sim`]). Without a delay it is [`crate::feedback::Loop::time_loop`].
    ///
    /// # Errors
    ///
    /// Those of [`crate::feedback::Loop::time_loop`] but the delay's, and of
    /// [`TimeLoop::with_delay`].
    pub fn simulation_loop(&self) -> Result<TimeLoop> {
        self.undelayed_time_loop()?
            .with_delay(self.delay(), self.history.clone())
    }

    fn undelayed_time_loop(&self) -> Result<TimeLoop> {
        // A ring's stage errors name its blocks.
        let tl = TimeLoop::with_chain(self.state_space()?, self.element.clone())
            .map_err(|e| self.ring_error(e))?;
        match (&self.plant, self.a0) {
            (Some(p), Some(a0)) => {
                tl.with_vehicle(p.state_names(), p.disturbance_inputs(a0, self.linear.k)?)
            }
            _ => Ok(tl),
        }
    }
}

/// The number of states one element has in the time domain (a relay with hysteresis and the
/// backlash 1, the rate limiter 1, the engine 2, other static elements none).
pub(crate) fn states_of(element: &Element) -> usize {
    match element {
        Element::Static { element } => match element {
            StaticNonlinearity::RelayHysteresis { .. } | StaticNonlinearity::Backlash { .. } => 1,
            _ => 0,
        },
        Element::RateLimit { .. } => 1,
        Element::Engine { .. } => 2,
    }
}
