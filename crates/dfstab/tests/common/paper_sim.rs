//! The paper's analog computer as it was before the general time domain took it over: the
//! 5-state closed loop `(y', theta, theta', beta, beta')` of eqs. (1)-(6) on the engine driver,
//! with its own outcome rules (Poincaré section `theta' = 0` falling), written for this loop
//! only. Kept as the test oracle of [`dfstab::time::sim`] (`tests/time_paper.rs`): the general
//! loop of `Loop::lester` must give the same motions and outcomes.

// Each test binary uses a different part of the oracle and of its re-exports.
#![allow(dead_code, unused_imports, clippy::all)]
// Exact comparisons with the stop angle are intended: resets put `beta` exactly on the stop.
#![allow(clippy::float_cmp)]

use dfstab::error::{require_positive, Error, Result};
use dfstab::hybrid::{Control, EngineSystem, HybridDriver, HybridSettings, Mode, Piece};
use dfstab::ode::{brent_root, DenseStep, OdeSettings, Tolerances};
use dfstab::vehicle::Vehicle;
use num_complex::Complex64;
use std::f64::consts::PI;
use std::ops::ControlFlow;

mod measure;
mod run;

pub use dfstab::time::measure::Outcome;
pub use measure::{extremes, integrals, near_cycle_initial, overlapping};
pub use run::{
    section_crossings, simulate, simulate_observed, Sample, SectionCrossing, SimResult, Simulation,
    Stored, MAX_COLLECTED_SAMPLES,
};

/// Fewest whole cycles in the window for a limit cycle or for a fundamental to be measured.
pub const MIN_CYCLES: usize = 4;

/// The closed loop as an [`EngineSystem`]: state `[y', theta, theta', beta, beta']`, eqs. (1)-(6),
/// with a constant programmed attitude and a constant added pitch acceleration (one segment of a
/// run).
#[derive(Debug, Clone, PartialEq)]
pub struct LoopSystem {
    /// The eight coefficients of eqs. (1)-(2), in [`Vehicle::values`] order.
    pub coef: [f64; 8],
    /// Engine damping ratio `xi` (eq. 3).
    pub xi: f64,
    /// Engine natural frequency `wn`, rad/s (eq. 3).
    pub wn: f64,
    /// Stop angle `beta_l`, rad (eq. 4).
    pub beta_limit: f64,
    /// Attitude gain `a0` (eq. 6).
    pub a0: f64,
    /// Rate gain `a1`, s (eq. 6).
    pub a1: f64,
    /// Programmed attitude `theta_p`, rad.
    pub theta_p: f64,
    /// Added pitch acceleration (external moment / inertia), rad/s^2.
    pub moment: f64,
}

impl LoopSystem {
    /// The command `beta_c = a0 (theta_p - theta) - a1 theta'` (eqs. 5-6).
    #[inline]
    pub fn command(&self, y: &[f64; 5]) -> f64 {
        self.a0 * (self.theta_p - y[1]) - self.a1 * y[2]
    }
}

impl EngineSystem<5> for LoopSystem {
    const BETA: usize = 3;
    const BETA_DOT: usize = 4;
    fn wn(&self) -> f64 {
        self.wn
    }
    fn xi(&self) -> f64 {
        self.xi
    }
    fn beta_limit(&self) -> f64 {
        self.beta_limit
    }
    #[inline]
    fn beta_command(&self, _t: f64, y: &[f64; 5]) -> f64 {
        self.command(y)
    }
    #[inline]
    fn other_rhs(&self, _t: f64, y: &[f64; 5], dy: &mut [f64; 5]) {
        let c = &self.coef;
        let gamma = y[3].sin();
        dy[0] = c[0] * y[0] + c[1] * y[1] + c[2] * y[2] - c[3] * gamma;
        dy[1] = y[2];
        dy[2] = c[4] * y[0] - c[5] * y[1] + c[6] * y[2] + c[7] * gamma + self.moment;
    }
}

/// Initial state of the loop, in engineering units.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct InitialState {
    /// Normal velocity `y'`, in/s.
    pub y_dot: f64,
    /// Attitude `theta`, degrees.
    pub theta_deg: f64,
    /// Pitch rate `theta'`, deg/s.
    pub theta_dot_deg_s: f64,
    /// Engine angle `beta`, degrees (`|beta| <= beta_l`).
    pub beta_deg: f64,
    /// Engine rate `beta'`, deg/s.
    pub beta_dot_deg_s: f64,
}

impl InitialState {
    /// The state vector `[y', theta, theta', beta, beta']` in in/s and radians.
    pub fn to_state(&self) -> [f64; 5] {
        [
            self.y_dot,
            self.theta_deg.to_radians(),
            self.theta_dot_deg_s.to_radians(),
            self.beta_deg.to_radians(),
            self.beta_dot_deg_s.to_radians(),
        ]
    }

    /// Multiplies every component by `k` (a disturbance of the same shape, scaled).
    pub fn scaled(&self, k: f64) -> Self {
        Self {
            y_dot: k * self.y_dot,
            theta_deg: k * self.theta_deg,
            theta_dot_deg_s: k * self.theta_dot_deg_s,
            beta_deg: k * self.beta_deg,
            beta_dot_deg_s: k * self.beta_dot_deg_s,
        }
    }
}

/// An external disturbance starting at `t = 0`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum Disturbance {
    /// None (the initial state is the only excitation).
    #[default]
    None,
    /// Programmed attitude `theta_p = deg` for all `t >= 0` (eq. 5's reference input).
    AttitudeStep {
        /// Step size, degrees.
        deg: f64,
    },
    /// Programmed attitude `theta_p = deg` for `0 <= t < seconds`, then 0.
    AttitudePulse {
        /// Pulse height, degrees.
        deg: f64,
        /// Pulse length, s (> 0).
        seconds: f64,
    },
    /// External pitching moment: `rad_s2` added to `theta''` in eq. (2) for `0 <= t < seconds`.
    MomentPulse {
        /// Added angular acceleration, rad/s^2.
        rad_s2: f64,
        /// Pulse length, s (> 0).
        seconds: f64,
    },
}

impl Disturbance {
    /// The same disturbance with its size (degrees or rad/s^2) multiplied by `k`.
    pub fn scaled(&self, k: f64) -> Self {
        match *self {
            Disturbance::None => Disturbance::None,
            Disturbance::AttitudeStep { deg } => Disturbance::AttitudeStep { deg: k * deg },
            Disturbance::AttitudePulse { deg, seconds } => Disturbance::AttitudePulse {
                deg: k * deg,
                seconds,
            },
            Disturbance::MomentPulse { rad_s2, seconds } => Disturbance::MomentPulse {
                rad_s2: k * rad_s2,
                seconds,
            },
        }
    }

    /// The segments `(t_start, t_stop, theta_p, moment)` of a run to `t_end`.
    fn segments(&self, t_end: f64) -> Vec<(f64, f64, f64, f64)> {
        match *self {
            Disturbance::None => vec![(0.0, t_end, 0.0, 0.0)],
            Disturbance::AttitudeStep { deg } => vec![(0.0, t_end, deg.to_radians(), 0.0)],
            Disturbance::AttitudePulse { deg, seconds } => {
                let mut v = vec![(0.0, seconds.min(t_end), deg.to_radians(), 0.0)];
                if seconds < t_end {
                    v.push((seconds, t_end, 0.0, 0.0));
                }
                v
            }
            Disturbance::MomentPulse { rad_s2, seconds } => {
                let mut v = vec![(0.0, seconds.min(t_end), 0.0, rad_s2)];
                if seconds < t_end {
                    v.push((seconds, t_end, 0.0, 0.0));
                }
                v
            }
        }
    }

    /// Time at which the disturbance has ended (0 for none or a step).
    fn end(&self) -> f64 {
        match *self {
            Disturbance::None | Disturbance::AttitudeStep { .. } => 0.0,
            Disturbance::AttitudePulse { seconds, .. }
            | Disturbance::MomentPulse { seconds, .. } => seconds,
        }
    }
}

/// Tolerances, bounds and output options of a simulation, in one place.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSettings {
    /// Relative tolerance of the integration (default 1e-10).
    pub rtol: f64,
    /// Absolute tolerance (default 1e-12; states are in in/s and rad).
    pub atol: f64,
    /// Largest step, s (default 0.25, a fraction of the fastest period of interest).
    pub h_max: f64,
    /// Largest number of integration steps (default 10 million).
    pub max_steps: usize,
    /// Fraction of the run, at its end, used for the analysis (in (0, 1], default 0.5).
    pub window_fraction: f64,
    /// Equilibrium: half the peak-to-peak of `beta_c` over the window at most this times `beta_l`
    /// (default 1e-6).
    pub equilibrium_tol: f64,
    /// Limit cycle: largest relative cycle-to-cycle change of the section state (default 1e-6).
    pub cycle_tol: f64,
    /// Divergence bound on `|theta|`, degrees (default 45).
    pub theta_limit_deg: f64,
    /// Divergence bound on `|beta_c|` in multiples of `beta_l` (default 100).
    pub beta_c_limit: f64,
    /// Sample interval of the recorded time history, s; `None` records none (default).
    pub sample_dt: Option<f64>,
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 1e-12,
            h_max: 0.25,
            max_steps: 10_000_000,
            window_fraction: 0.5,
            equilibrium_tol: 1e-6,
            cycle_tol: 1e-6,
            theta_limit_deg: 45.0,
            beta_c_limit: 100.0,
            sample_dt: None,
        }
    }
}

/// One simulation: loop, initial state, disturbance, duration and settings.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// The vehicle (eqs. 1-2).
    pub vehicle: Vehicle,
    /// Engine damping ratio `xi` (finite, >= 0).
    pub xi: f64,
    /// Engine natural frequency `wn`, rad/s (> 0).
    pub wn: f64,
    /// Stop angle `beta_l`, degrees, in (0, 90].
    pub beta_limit_deg: f64,
    /// Attitude gain `a0` (finite).
    pub a0: f64,
    /// Rate gain `a1`, s (finite).
    pub a1: f64,
    /// Initial state.
    pub initial: InitialState,
    /// External disturbance.
    pub disturbance: Disturbance,
    /// Duration, s (> 0).
    pub t_end: f64,
    /// Tolerances and options.
    pub settings: SimSettings,
}

impl SimConfig {
    /// A configuration with the default vehicle, `beta_l = 90 deg`, zero initial state, no
    /// disturbance, `t_end = 300 s` and default settings.
    pub fn new(xi: f64, wn: f64, a0: f64, a1: f64) -> Self {
        Self {
            vehicle: Vehicle::max_q(),
            xi,
            wn,
            beta_limit_deg: 90.0,
            a0,
            a1,
            initial: InitialState::default(),
            disturbance: Disturbance::None,
            t_end: 300.0,
            settings: SimSettings::default(),
        }
    }

    /// The loop of this configuration as an [`EngineSystem`], with the programmed attitude
    /// `theta_p` (rad) and added pitch acceleration `moment` (rad/s^2) held constant.
    pub fn loop_system(&self, theta_p: f64, moment: f64) -> LoopSystem {
        LoopSystem {
            coef: self.vehicle.values(),
            xi: self.xi,
            wn: self.wn,
            beta_limit: self.beta_limit_deg.to_radians(),
            a0: self.a0,
            a1: self.a1,
            theta_p,
            moment,
        }
    }

    /// Checks every field; the error names the parameter.
    pub fn validate(&self) -> Result<()> {
        self.vehicle.validate()?;
        if !(self.xi.is_finite() && self.xi >= 0.0) {
            return Err(Error::invalid(
                "xi",
                self.xi,
                "must be a finite number >= 0",
            ));
        }
        require_positive("wn", self.wn)?;
        let bl = self.beta_limit_deg;
        if !(bl.is_finite() && bl > 0.0 && bl <= 90.0) {
            return Err(Error::invalid("beta_limit_deg", bl, "must be in (0, 90]"));
        }
        for (name, v) in [("a0", self.a0), ("a1", self.a1)] {
            if !v.is_finite() {
                return Err(Error::invalid(name, v, "must be a finite number"));
            }
        }
        require_positive("t_end", self.t_end)?;
        let i = &self.initial;
        for (name, v) in [
            ("y_dot0", i.y_dot),
            ("theta0_deg", i.theta_deg),
            ("theta_dot0_deg_s", i.theta_dot_deg_s),
            ("beta_init_deg", i.beta_deg),
            ("beta_dot0_deg_s", i.beta_dot_deg_s),
        ] {
            if !v.is_finite() {
                return Err(Error::invalid(name, v, "must be a finite number"));
            }
        }
        if i.beta_deg.abs() > bl {
            return Err(Error::invalid(
                "beta_init_deg",
                i.beta_deg,
                format!("must satisfy |beta| <= beta_limit_deg = {bl}"),
            ));
        }
        if i.theta_deg.abs() > self.settings.theta_limit_deg {
            return Err(Error::invalid(
                "theta0_deg",
                i.theta_deg,
                format!(
                    "must satisfy |theta0| <= theta_limit_deg = {}",
                    self.settings.theta_limit_deg
                ),
            ));
        }
        match self.disturbance {
            Disturbance::None => {}
            Disturbance::AttitudeStep { deg } => {
                if !deg.is_finite() {
                    return Err(Error::invalid(
                        "attitude-step degrees",
                        deg,
                        "must be a finite number",
                    ));
                }
            }
            Disturbance::AttitudePulse { deg, seconds } => {
                if !deg.is_finite() {
                    return Err(Error::invalid(
                        "attitude-pulse degrees",
                        deg,
                        "must be a finite number",
                    ));
                }
                require_positive("attitude-pulse seconds", seconds)?;
            }
            Disturbance::MomentPulse { rad_s2, seconds } => {
                if !rad_s2.is_finite() {
                    return Err(Error::invalid(
                        "moment-pulse rad/s^2",
                        rad_s2,
                        "must be a finite number",
                    ));
                }
                require_positive("moment-pulse seconds", seconds)?;
            }
        }
        let s = &self.settings;
        if !(s.rtol.is_finite() && (1e-14..1e-2).contains(&s.rtol)) {
            return Err(Error::invalid("rtol", s.rtol, "must be in [1e-14, 1e-2)"));
        }
        if !(s.atol.is_finite() && s.atol > 0.0) {
            return Err(Error::invalid(
                "atol",
                s.atol,
                "must be a finite number > 0",
            ));
        }
        require_positive("h_max", s.h_max)?;
        if s.max_steps == 0 {
            return Err(Error::invalid("max_steps", 0.0, "must be >= 1"));
        }
        if !(s.window_fraction.is_finite() && s.window_fraction > 0.0 && s.window_fraction <= 1.0) {
            return Err(Error::invalid(
                "window_fraction",
                s.window_fraction,
                "must be in (0, 1]",
            ));
        }
        require_positive("equilibrium_tol", s.equilibrium_tol)?;
        require_positive("cycle_tol", s.cycle_tol)?;
        require_positive("theta_limit_deg", s.theta_limit_deg)?;
        require_positive("beta_c_limit", s.beta_c_limit)?;
        if let Some(dt) = s.sample_dt {
            require_positive("sample_dt", dt)?;
        }
        Ok(())
    }
}
