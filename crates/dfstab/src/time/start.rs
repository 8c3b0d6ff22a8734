//! Where a run starts, as every entry point gives it (command-line flags, Python keywords): the
//! vehicle's state in engineering units, the linear part's state vector, or the linearised cycle
//! of a harmonic-balance prediction. [`RunStart::state`] resolves it against one loop, with the
//! same rules and refusals everywhere.
//!
//! | given | loop | state |
//! |-------|------|-------|
//! | nothing | vehicle loop with the engine | `theta = 5 deg`, every other state at rest ([`DEFAULT_THETA0_DEG`]) |
//! | nothing | any other loop | [`TimeLoop::default_start`]: `0.01 / max(1, |c_1|)` in the first linear state (so `|e(0)| <= 0.01`), the element at rest |
//! | `theta0_deg`, `theta_dot0_deg_s`, `y_dot0` | vehicle loop with the engine | [`InitialState::to_state`] |
//! | `x0` | any | the linear part's states; the engine (if any) at `beta_init_deg`, `beta_dot0_deg_s` |
//! | `near_cycle = (sigma, w)` | any | [`Loop::cycle_start`] |
//!
//! A field that the loop has no use for is refused, never ignored: the vehicle's fields on a loop
//! without a vehicle or without the engine, the engine's on a loop without the engine, and two
//! ways of giving the start at once (`x0` with a vehicle field, `near_cycle` with either).

use crate::error::{Error, Result};
use crate::feedback::Loop;
use crate::time::input::InitialState;
use crate::time::TimeLoop;

/// Attitude of the default start of a vehicle loop, degrees (the paper's runs start there).
pub const DEFAULT_THETA0_DEG: f64 = 5.0;

/// The start of a run; `None` is "not given" (see the module docs for the defaults).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunStart {
    /// Vehicle loops: attitude `theta`, degrees.
    pub theta0_deg: Option<f64>,
    /// Vehicle loops: pitch rate `theta'`, deg/s.
    pub theta_dot0_deg_s: Option<f64>,
    /// Vehicle loops: normal velocity `y'`, in/s.
    pub y_dot0: Option<f64>,
    /// Engine loops: engine angle `beta`, degrees (`|beta| <= beta_l`).
    pub beta_init_deg: Option<f64>,
    /// Engine loops: engine rate `beta'`, deg/s.
    pub beta_dot0_deg_s: Option<f64>,
    /// The linear part's state, one value per state.
    pub x0: Option<Vec<f64>>,
    /// The linearised cycle of a prediction: (amplitude, `w` rad/s); the amplitude is
    /// `sigma = beta0 / beta_l` for the engine, the amplitude of `e` otherwise.
    pub near_cycle: Option<(f64, f64)>,
}

impl RunStart {
    fn vehicle_field(&self) -> Option<(&'static str, f64)> {
        [
            ("theta0_deg", self.theta0_deg),
            ("theta_dot0_deg_s", self.theta_dot0_deg_s),
            ("y_dot0", self.y_dot0),
        ]
        .into_iter()
        .find_map(|(n, v)| v.map(|v| (n, v)))
    }

    fn engine_field(&self) -> Option<(&'static str, f64)> {
        [
            ("beta_init_deg", self.beta_init_deg),
            ("beta_dot0_deg_s", self.beta_dot0_deg_s),
        ]
        .into_iter()
        .find_map(|(n, v)| v.map(|v| (n, v)))
    }

    /// The state vector of `lp` (whose time domain is `tl`) this start names.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming the field: one the loop has no use for, two ways of
    /// giving the start, a wrong `x0` length, a non-finite value, `|beta| > beta_l`; and the errors
    /// of [`Loop::cycle_start`] and [`InitialState::to_state`].
    pub fn state(&self, lp: &Loop, tl: &TimeLoop) -> Result<Vec<f64>> {
        let beta_limit = tl.beta_limit();
        let engine = beta_limit.is_some();
        let vehicle = tl.vehicle.is_some() && engine;
        if let Some((name, v)) = self.vehicle_field() {
            if !vehicle {
                return Err(Error::invalid(
                    name,
                    v,
                    "applies to vehicle loops with the engine only; x0 sets this loop's states",
                ));
            }
            if self.x0.is_some() {
                return Err(Error::invalid(
                    name,
                    v,
                    "x0 and the vehicle's initial state both set the start: give one",
                ));
            }
        }
        if let Some((name, v)) = self.engine_field() {
            if !engine {
                return Err(Error::invalid(
                    name,
                    v,
                    "applies to loops with the engine only",
                ));
            }
        }
        if let Some((amplitude, w)) = self.near_cycle {
            if let Some((name, v)) = self.vehicle_field().or(self.engine_field()) {
                return Err(Error::invalid(
                    name,
                    v,
                    "near_cycle and an initial state both set the start: give one",
                ));
            }
            if self.x0.is_some() {
                return Err(Error::invalid(
                    "near_cycle",
                    amplitude,
                    "near_cycle and x0 both set the start: give one",
                ));
            }
            return lp.cycle_start(amplitude, w);
        }
        let n = tl.order();
        let engine_state = InitialState {
            beta_deg: self.beta_init_deg.unwrap_or(0.0),
            beta_dot_deg_s: self.beta_dot0_deg_s.unwrap_or(0.0),
            ..InitialState::default()
        };
        let mut x = match &self.x0 {
            None if vehicle => {
                return InitialState {
                    y_dot: self.y_dot0.unwrap_or(0.0),
                    theta_deg: self.theta0_deg.unwrap_or(DEFAULT_THETA0_DEG),
                    theta_dot_deg_s: self.theta_dot0_deg_s.unwrap_or(0.0),
                    ..engine_state
                }
                .to_state(tl);
            }
            None => tl.default_start(),
            Some(v) => {
                if v.len() != n {
                    return Err(Error::invalid(
                        "x0",
                        v.len() as f64,
                        format!("must have one value per state of the loop's linear part ({n})"),
                    ));
                }
                for (i, xi) in v.iter().enumerate() {
                    if !xi.is_finite() {
                        return Err(Error::invalid(
                            format!("x0[{i}]"),
                            *xi,
                            "must be a finite number",
                        ));
                    }
                }
                let mut x = vec![0.0; tl.state_len()];
                x[..n].copy_from_slice(v);
                x
            }
        };
        if let Some(bl) = beta_limit {
            let b = engine_state.beta_deg;
            if !b.is_finite() || b.abs() > bl.to_degrees() {
                return Err(Error::invalid(
                    "beta_init_deg",
                    b,
                    format!(
                        "must satisfy |beta| <= beta_limit_deg = {}",
                        bl.to_degrees()
                    ),
                ));
            }
            let bd = engine_state.beta_dot_deg_s;
            if !bd.is_finite() {
                return Err(Error::invalid(
                    "beta_dot0_deg_s",
                    bd,
                    "must be a finite number",
                ));
            }
            x[n] = b.to_radians().clamp(-bl, bl);
            x[n + 1] = bd.to_radians();
        }
        Ok(x)
    }
}
