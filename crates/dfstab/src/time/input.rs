//! What excites a run of the loop: its initial state (for vehicle loops in engineering units) and
//! an external disturbance that starts at `t = 0`.
//!
//! # Where a disturbance enters
//!
//! With `w(t)` the disturbance's signal (piecewise constant: a step, or a pulse of given length),
//! the loop of [`TimeLoop`] becomes `x' = A x + B u + b_w w(t)`, `e = -C x + d_w w(t)`:
//!
//! | [`Disturbance`] | loops | `w` | enters |
//! |-----------------|-------|-----|--------|
//! | `reference_step`, `reference_pulse` | every loop | `value`, in the element input's units | added to `e` (`b_w = 0`, `d_w = 1`): a reference input of the loop |
//! | `input_step`, `input_pulse` | every loop | `value`, in the element output's units | added to `u` where it enters the linear part (`b_w = B`, `d_w = 0`): an input disturbance; the element's own output is unchanged |
//! | `attitude_step`, `attitude_pulse` | vehicle loops | the programmed attitude `theta_p = deg` | the autopilot's attitude input, eq. (5): `beta_c = -F(s) (a0 (theta_sensed - theta_p) + a1 theta_rate_sensed)` ([`crate::plant::VehicleLoop::disturbance_inputs`]) |
//! | `moment_pulse` | vehicle loops | an added pitch acceleration `rad_s2` (an external moment over the inertia, a gust stand-in) | the right of eq. (2) (`theta''`), with the slosh masses through the mass matrix |
//!
//! For the paper's rigid loop the attitude input is `beta_c = a0 (theta_p - theta) - a1 theta'`
//! and the moment pulse is added to `theta''`, as in the paper's analog-computer runs. A pulse
//! of length `T` splits the run into two segments; the integration restarts exactly at `T`, so no
//! step straddles the discontinuity.
//!
//! # Initial states of vehicle loops
//!
//! [`InitialState`] gives the rigid body's `y'` (in/s), `theta` (deg), `theta'` (deg/s) and the
//! engine's `beta` (deg, `|beta| <= beta_l`) and `beta'` (deg/s);
//! [`InitialState::to_state`] puts them on the vehicle loop's physical states
//! ([`crate::plant::VehicleLoop::state_space`]), with every other state (slosh, bending modes,
//! the autopilot's filters) at rest.

use serde::{Deserialize, Serialize};

use crate::error::{require_positive, Error, Result};
use crate::time::{TimeLoop, THETA, THETA_DOT, Y_DOT};

/// An external disturbance starting at `t = 0` (see the module docs for where each enters).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Disturbance {
    /// None (the initial state is the only excitation).
    #[default]
    None,
    /// Vehicle loops: programmed attitude `theta_p = deg` for all `t >= 0` (eq. 5's reference
    /// input).
    AttitudeStep {
        /// Step size, degrees.
        deg: f64,
    },
    /// Vehicle loops: programmed attitude `theta_p = deg` for `0 <= t < seconds`, then 0.
    AttitudePulse {
        /// Pulse height, degrees.
        deg: f64,
        /// Pulse length, s (> 0).
        seconds: f64,
    },
    /// Vehicle loops: external pitching moment, `rad_s2` added to `theta''` in eq. (2) for
    /// `0 <= t < seconds`.
    MomentPulse {
        /// Added angular acceleration, rad/s^2.
        rad_s2: f64,
        /// Pulse length, s (> 0).
        seconds: f64,
    },
    /// Any loop: `value` added to `e` for all `t >= 0` (a reference step).
    ReferenceStep {
        /// Step size, in the element input's units.
        value: f64,
    },
    /// Any loop: `value` added to `e` for `0 <= t < seconds`.
    ReferencePulse {
        /// Pulse height, in the element input's units.
        value: f64,
        /// Pulse length, s (> 0).
        seconds: f64,
    },
    /// Any loop: `value` added to `u` at the linear part's input for all `t >= 0`.
    InputStep {
        /// Step size, in the element output's units.
        value: f64,
    },
    /// Any loop: `value` added to `u` at the linear part's input for `0 <= t < seconds`.
    InputPulse {
        /// Pulse height, in the element output's units.
        value: f64,
        /// Pulse length, s (> 0).
        seconds: f64,
    },
}

/// One segment of a disturbed run: `[t0, t1)` with the constant input `x' += fx`, `e += fe`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Segment {
    pub(crate) t0: f64,
    pub(crate) t1: f64,
    pub(crate) fx: Vec<f64>,
    pub(crate) fe: f64,
}

impl Disturbance {
    /// The same disturbance with its size multiplied by `k` (its length kept).
    pub fn scaled(&self, k: f64) -> Self {
        use Disturbance as D;
        match *self {
            D::None => D::None,
            D::AttitudeStep { deg } => D::AttitudeStep { deg: k * deg },
            D::AttitudePulse { deg, seconds } => D::AttitudePulse {
                deg: k * deg,
                seconds,
            },
            D::MomentPulse { rad_s2, seconds } => D::MomentPulse {
                rad_s2: k * rad_s2,
                seconds,
            },
            D::ReferenceStep { value } => D::ReferenceStep { value: k * value },
            D::ReferencePulse { value, seconds } => D::ReferencePulse {
                value: k * value,
                seconds,
            },
            D::InputStep { value } => D::InputStep { value: k * value },
            D::InputPulse { value, seconds } => D::InputPulse {
                value: k * value,
                seconds,
            },
        }
    }

    /// `(size, its name, pulse length)`: the size in the signal's own units.
    fn parts(&self) -> Option<(f64, &'static str, Option<f64>)> {
        use Disturbance as D;
        Some(match *self {
            D::None => return None,
            D::AttitudeStep { deg } => (deg, "attitude-step degrees", None),
            D::AttitudePulse { deg, seconds } => (deg, "attitude-pulse degrees", Some(seconds)),
            D::MomentPulse { rad_s2, seconds } => (rad_s2, "moment-pulse rad/s^2", Some(seconds)),
            D::ReferenceStep { value } => (value, "reference-step value", None),
            D::ReferencePulse { value, seconds } => (value, "reference-pulse value", Some(seconds)),
            D::InputStep { value } => (value, "input-step value", None),
            D::InputPulse { value, seconds } => (value, "input-pulse value", Some(seconds)),
        })
    }

    /// Checks the disturbance: finite sizes, positive pulse lengths, and a vehicle loop for the
    /// attitude and moment kinds.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming the disturbance's field (`attitude-pulse seconds`, ...).
    pub fn validate(&self, lp: &TimeLoop) -> Result<()> {
        let Some((size, name, seconds)) = self.parts() else {
            return Ok(());
        };
        if !size.is_finite() {
            return Err(Error::invalid(name, size, "must be a finite number"));
        }
        if let Some(t) = seconds {
            let kind = name.split(' ').next().unwrap_or(name);
            require_positive(&format!("{kind} seconds"), t)?;
        }
        if self.needs_vehicle() && lp.vehicle.is_none() {
            return Err(Error::invalid(
                name,
                size,
                "needs a vehicle loop (its attitude and pitch equation); for any loop use a \
                 reference (added to e) or input (added to u) disturbance",
            ));
        }
        Ok(())
    }

    /// Whether the disturbance acts on a vehicle's attitude or pitch equation.
    fn needs_vehicle(&self) -> bool {
        matches!(
            self,
            Disturbance::AttitudeStep { .. }
                | Disturbance::AttitudePulse { .. }
                | Disturbance::MomentPulse { .. }
        )
    }

    /// Time at which the disturbance has ended (0 for none or a step).
    pub fn end(&self) -> f64 {
        match self.parts() {
            Some((_, _, Some(t))) => t,
            _ => 0.0,
        }
    }

    /// The segments of a run of `lp` to `t_end` (checked with [`Disturbance::validate`] first).
    pub(crate) fn segments(&self, lp: &TimeLoop, t_end: f64) -> Result<Vec<Segment>> {
        self.validate(lp)?;
        let n = lp.order();
        let rest = |t0: f64| Segment {
            t0,
            t1: t_end,
            fx: vec![0.0; n],
            fe: 0.0,
        };
        let Some((size, _, seconds)) = self.parts() else {
            return Ok(vec![rest(0.0)]);
        };
        let (fx, fe): (Vec<f64>, f64) = match *self {
            Disturbance::AttitudeStep { .. } | Disturbance::AttitudePulse { .. } => {
                let w = size.to_radians();
                let inp = &lp.vehicle.as_ref().map(|v| &v.inputs);
                let inp =
                    inp.ok_or_else(|| Error::invalid("disturbance", size, "needs a vehicle loop"))?;
                (
                    inp.attitude_b.iter().map(|b| b * w).collect(),
                    inp.attitude_d * w,
                )
            }
            Disturbance::MomentPulse { .. } => {
                let inp = &lp.vehicle.as_ref().map(|v| &v.inputs);
                let inp =
                    inp.ok_or_else(|| Error::invalid("disturbance", size, "needs a vehicle loop"))?;
                (inp.moment_b.iter().map(|b| b * size).collect(), 0.0)
            }
            Disturbance::ReferenceStep { .. } | Disturbance::ReferencePulse { .. } => {
                (vec![0.0; n], size)
            }
            _ => (lp.linear.b.iter().map(|b| b * size).collect(), 0.0),
        };
        let on = |t1: f64| Segment {
            t0: 0.0,
            t1,
            fx: fx.clone(),
            fe,
        };
        Ok(match seconds {
            None => vec![on(t_end)],
            Some(t) if t >= t_end => vec![on(t_end)],
            Some(t) => vec![on(t), rest(t)],
        })
    }
}

/// The initial state of a vehicle loop in engineering units (see the module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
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
    /// Multiplies every component by `k` (a start of the same shape, scaled).
    pub fn scaled(&self, k: f64) -> Self {
        Self {
            y_dot: k * self.y_dot,
            theta_deg: k * self.theta_deg,
            theta_dot_deg_s: k * self.theta_dot_deg_s,
            beta_deg: k * self.beta_deg,
            beta_dot_deg_s: k * self.beta_dot_deg_s,
        }
    }

    /// The state vector of the vehicle loop `lp` (linear states, then the engine's): `y'`,
    /// `theta`, `theta'` on their physical states (in/s, rad, rad/s), the engine at `beta`,
    /// `beta'` (rad, rad/s; a degree conversion that rounds beyond the stop is put on it), every
    /// other state at rest.
    ///
    /// # Errors
    ///
    /// A loop that is not a vehicle loop with the engine; a non-finite component or
    /// `|beta| > beta_l` ([`Error::InvalidParameter`] naming `y_dot0`, `theta0_deg`,
    /// `theta_dot0_deg_s`, `beta_init_deg` or `beta_dot0_deg_s`).
    pub fn to_state(&self, lp: &TimeLoop) -> Result<Vec<f64>> {
        for (name, v) in [
            ("y_dot0", self.y_dot),
            ("theta0_deg", self.theta_deg),
            ("theta_dot0_deg_s", self.theta_dot_deg_s),
            ("beta_init_deg", self.beta_deg),
            ("beta_dot0_deg_s", self.beta_dot_deg_s),
        ] {
            if !v.is_finite() {
                return Err(Error::invalid(name, v, "must be a finite number"));
            }
        }
        let (Some(_), Some(bl)) = (&lp.vehicle, lp.beta_limit()) else {
            return Err(Error::invalid(
                "initial state",
                self.theta_deg,
                "an initial state in engineering units (theta0_deg, ...) needs a vehicle loop \
                 with the engine; give the state vector instead",
            ));
        };
        let bl_deg = bl.to_degrees();
        if self.beta_deg.abs() > bl_deg {
            return Err(Error::invalid(
                "beta_init_deg",
                self.beta_deg,
                format!("must satisfy |beta| <= beta_limit_deg = {bl_deg}"),
            ));
        }
        let n = lp.order();
        let mut x = vec![0.0; lp.state_len()];
        x[Y_DOT] = self.y_dot;
        x[THETA] = self.theta_deg.to_radians();
        x[THETA_DOT] = self.theta_dot_deg_s.to_radians();
        x[n] = self.beta_deg.to_radians().clamp(-bl, bl);
        x[n + 1] = self.beta_dot_deg_s.to_radians();
        Ok(x)
    }
}
