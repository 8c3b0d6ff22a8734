//! The launch vehicle as a loop: rigid body, bending modes, propellant slosh, sensors and the
//! autopilot with its filters, from the engine's thrust input `gamma` to the engine command
//! `beta_c` ([`VehicleLoop`]).
//!
//! # The model
//!
//! Units as in [`crate::vehicle`]: inches, seconds, radians; `gamma = sin(beta)` is the engine's
//! thrust-direction input (eq. (16) of the paper).
//!
//! **Rigid body**, eqs. (1)-(2) of the paper, with the slosh reactions of the spring-mass model
//! (below) added; `v = y'` is the normal velocity of the vehicle's c.g. (the paper's `y` enters only
//! through `y'`):
//!
//! ```text
//! v'      = normal_damping v + normal_attitude theta + normal_attitude_rate theta' - control_force gamma
//!           - sum_j mu_j xi_j''                                                                   (1s)
//! theta'' = pitch_normal_rate v - pitch_stiffness theta + pitch_damping theta' + control_moment gamma
//!           - sum_j (mu_j / r^2) (l_j xi_j'' - a_x xi_j)                                           (2s)
//! ```
//!
//! **Bending modes** `i` (generalised coordinate `q_i`, excited by the engine, not feeding back on the
//! rigid body):
//!
//! ```text
//! q_i'' + 2 damping_i frequency_i q_i' + frequency_i^2 q_i = gain_i gamma
//! theta_sensed      = theta  + sum_i slope_attitude_i q_i      (attitude gyro station)
//! theta_rate_sensed = theta' + sum_i slope_rate_i q_i'         (rate gyro station)
//! ```
//!
//! **Slosh modes** `j`: the spring-mass model of Abramson (1966, ch. 6; Bauer's mechanical analogy).
//! Mass `m_j = mu_j m` on a spring of natural frequency `frequency_j` (`omega_j`) and damping
//! `damping_j` (`zeta_j`), at body station `l_j` (`station`, inches, positive forward of the c.g.),
//! with lateral displacement `xi_j` relative to the tank, in a vehicle of mass `m`, pitch inertia
//! `I = m r^2` (`r` = [`MassProperties::gyration_radius`]) and axial acceleration `a_x`
//! ([`MassProperties::axial_acceleration`]). The slosh mass is driven by the tank's normal
//! acceleration in body axes, `v' - a_x theta + l_j theta''`:
//!
//! ```text
//! xi_j'' + 2 zeta_j omega_j xi_j' + omega_j^2 xi_j = -(v' + l_j theta'') + a_x theta               (S)
//! ```
//!
//! and (1s)-(2s) are the momentum and moment balances of the whole vehicle about the c.g. of the
//! frozen-propellant vehicle: the eight coefficients of [`Vehicle`] describe that frozen vehicle
//! (mass `m` and inertia `I` include the slosh masses), and the slosh mass's motion relative to it
//! adds `m_j xi_j''` to the normal momentum and `m_j (l_j xi_j'' - a_x xi_j)` to the pitching moment
//! (the last term is the moment of the axial inertia force of the displaced mass). With every
//! `mu_j = 0` the rigid equations are exactly the paper's. The model is physical (positive kinetic
//! energy of the non-sloshing part) only when
//! `1 - sum mu_j l_j^2/r^2 - (sum mu_j l_j)^2 / (r^2 (1 - sum mu_j)) > 0`, which [`VehicleLoop::validate`]
//! checks.
//!
//! **Autopilot**: `beta_c = -F(s) (a0 theta_sensed + a1 theta_rate_sensed)` with the cascaded
//! filters `F(s) = prod_k num_k(s)/den_k(s)` (each proper, coefficients highest power first as in
//! python-control and MATLAB). The linear part of the loop is therefore
//! `L(s) = F(s) (a0 theta_sensed + a1 theta_rate_sensed)/gamma` with `e = beta_c = -L(s) gamma`,
//! affine in the loop gain `a1` ([`VehicleLoop::linear_part`]); for the rigid vehicle without
//! filters it is the paper's `(a0 + a1 s) A(s)/C(s)` (eq. (24)).
//!
//! # Two independent routes
//!
//! [`VehicleLoop::linear_part`] is polynomial algebra: the rigid/slosh transfer function
//! `theta/gamma` by Cramer's rule on the Laplace matrix of (1s), (2s), (S) (an arrowhead matrix,
//! whose determinant is expanded in closed form), the bending modes and filters as factors.
//! Modes that cannot reach the output (a bending mode with zero gain or zero slopes, a slosh mode
//! with zero mass) and identity filters (`num == den`) contribute a factor common to numerator and
//! denominator; it is cancelled exactly by leaving them out, so such a loop gives bit for bit the
//! linear part of the loop without them. [`VehicleLoop::state_space`] is built physically by blocks
//! (every mode is a state, whether it is observable or not) and solves the mass matrix of
//! (1s), (2s), (S) numerically; the tests check one against the other.
//!
//! # Numerical hazards
//!
//! The linear part is held in coefficient form. For the 12th-order example ([`example_12th_order`])
//! the closed-loop polynomial has degree 14 and its coefficients span many decades. The crossing
//! gains of [`crate::linear::stable_gain_intervals`] still put an eigenvalue of the closed-loop
//! state matrix within 4e-14 (relative to `max(w, 1)`) of `+-jw` in the tests, but the margin
//! shrinks with the order and with the spread of the mode frequencies. Eigenvalues of these
//! physically scaled matrices need balancing ([`crate::lti::eigenvalues`] does it). Enter high-order filters as cascades of first- and second-order
//! sections: each filter is realised on its own, in a frequency-scaled companion form, so no
//! high-order companion matrix is formed in the state space.
//!
//! # References
//!
//! H. N. Abramson (ed.), *The dynamic behavior of liquids in moving containers*, NASA SP-106, 1966,
//! chapter 6 (mechanical models of sloshing; spring-mass analogy after H. F. Bauer).
//! H. C. Lester, NASA TN D-3035, 1965, eqs. (1)-(2), (5)-(6), (20)-(24).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Deserializer, Serialize};

use crate::error::{Error, Result, VehicleError};
use crate::lti::{AffineTf, StateSpace};
use crate::poly::Poly;
use crate::vehicle::Vehicle;

/// One bending mode: `q'' + 2 damping frequency q' + frequency^2 q = gain gamma`, seen by the
/// attitude gyro as `slope_attitude q` and by the rate gyro as `slope_rate q'`.
///
/// In a file, `slope` sets both slopes (one sensor station); `slope_attitude` and `slope_rate`
/// set them separately (two stations).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "BendingModeFile")]
pub struct BendingMode {
    /// Natural frequency, rad/s (> 0).
    pub frequency: f64,
    /// Damping ratio (>= 0).
    pub damping: f64,
    /// Modal gain: generalised force per unit `gamma`, in units of `q` per s^2.
    pub gain: f64,
    /// Mode slope at the attitude gyro, rad per unit `q`.
    pub slope_attitude: f64,
    /// Mode slope at the rate gyro, rad per unit `q`.
    pub slope_rate: f64,
}

/// The file form of a bending mode (`slope`, or `slope_attitude` and `slope_rate`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct BendingModeFile {
    frequency: f64,
    damping: f64,
    gain: f64,
    slope: Option<f64>,
    slope_attitude: Option<f64>,
    slope_rate: Option<f64>,
}

impl TryFrom<BendingModeFile> for BendingMode {
    type Error = String;
    fn try_from(f: BendingModeFile) -> std::result::Result<Self, String> {
        let (slope_attitude, slope_rate) = match (f.slope, f.slope_attitude, f.slope_rate) {
            (Some(s), None, None) => (s, s),
            (None, Some(a), Some(r)) => (a, r),
            (None, None, None) => {
                return Err("missing key `slope` (or `slope_attitude` and `slope_rate`)".into())
            }
            (Some(_), _, _) => {
                return Err(
                    "give either `slope` or `slope_attitude` and `slope_rate`, not both".into(),
                )
            }
            (None, None, Some(_)) => return Err("missing key `slope_attitude`".into()),
            (None, Some(_), None) => return Err("missing key `slope_rate`".into()),
        };
        Ok(BendingMode {
            frequency: f.frequency,
            damping: f.damping,
            gain: f.gain,
            slope_attitude,
            slope_rate,
        })
    }
}

impl BendingMode {
    /// A mode seen by one sensor station (`slope_attitude = slope_rate = slope`).
    pub fn new(frequency: f64, damping: f64, gain: f64, slope: f64) -> Self {
        BendingMode {
            frequency,
            damping,
            gain,
            slope_attitude: slope,
            slope_rate: slope,
        }
    }

    /// `s^2 + 2 damping frequency s + frequency^2`.
    fn den(&self) -> Poly {
        Poly::new(vec![
            self.frequency * self.frequency,
            2.0 * self.damping * self.frequency,
            1.0,
        ])
    }

    /// Whether the mode reaches the sensors from `gamma` (otherwise its factor cancels exactly).
    fn is_active(&self) -> bool {
        self.gain != 0.0 && (self.slope_attitude != 0.0 || self.slope_rate != 0.0)
    }
}

/// One slosh mode of the spring-mass model (module docs, eqs. (1s), (2s), (S)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SloshMode {
    /// `mu = m_slosh / m`, the sloshing mass as a fraction of the vehicle mass, in `[0, 1)`.
    pub mass_ratio: f64,
    /// Body station of the spring-mass attachment, inches, positive forward of the c.g.
    pub station: f64,
    /// Natural frequency of the slosh mode, rad/s (> 0).
    pub frequency: f64,
    /// Damping ratio of the slosh mode (>= 0; baffles give about 0.01-0.05).
    pub damping: f64,
}

impl SloshMode {
    /// `s^2 + 2 damping frequency s + frequency^2`.
    fn den(&self) -> Poly {
        Poly::new(vec![
            self.frequency * self.frequency,
            2.0 * self.damping * self.frequency,
            1.0,
        ])
    }
}

/// The vehicle's mass properties that the slosh model needs beyond the eight coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassProperties {
    /// Pitch radius of gyration `r = sqrt(I/m)`, inches (> 0).
    pub gyration_radius: f64,
    /// Axial (thrust-direction) acceleration `a_x`, in/s^2 (finite).
    pub axial_acceleration: f64,
}

/// One autopilot filter `num(s)/den(s)`, coefficients highest power first (python-control, MATLAB).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Filter {
    /// Numerator coefficients, highest power first.
    pub num: Vec<f64>,
    /// Denominator coefficients, highest power first; the first must not be zero.
    pub den: Vec<f64>,
}

impl Filter {
    /// A filter from its coefficients, highest power first.
    pub fn new(num: Vec<f64>, den: Vec<f64>) -> Self {
        Filter { num, den }
    }

    /// The second-order low-pass `w^2/(s^2 + 2 zeta w s + w^2)`.
    pub fn low_pass_2(w: f64, zeta: f64) -> Self {
        Filter::new(vec![w * w], vec![1.0, 2.0 * zeta * w, w * w])
    }

    /// The first-order low-pass `w/(s + w)`.
    pub fn low_pass_1(w: f64) -> Self {
        Filter::new(vec![w], vec![1.0, w])
    }

    /// Numerator as a [`Poly`] (ascending powers).
    fn num_poly(&self) -> Poly {
        Poly::new(self.num.iter().rev().copied().collect())
    }

    /// Denominator as a [`Poly`] (ascending powers).
    fn den_poly(&self) -> Poly {
        Poly::new(self.den.iter().rev().copied().collect())
    }

    /// Order of the filter (degree of the denominator).
    pub fn order(&self) -> usize {
        self.den_poly().degree().unwrap_or(0)
    }

    /// Checks the coefficients; errors name `prefix.num` / `prefix.den`.
    fn validate(&self, prefix: &str) -> Result<()> {
        for (key, c) in [("num", &self.num), ("den", &self.den)] {
            if c.is_empty() {
                return Err(Error::invalid(
                    format!("{prefix}.{key}"),
                    0.0,
                    "must have at least one coefficient",
                ));
            }
            if let Some((i, v)) = c.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(Error::invalid(
                    format!("{prefix}.{key}[{i}]"),
                    *v,
                    "coefficients must be finite",
                ));
            }
        }
        if self.den[0] == 0.0 {
            return Err(Error::invalid(
                format!("{prefix}.den[0]"),
                0.0,
                "the leading (highest-power) denominator coefficient must not be zero",
            ));
        }
        let num = self.num_poly();
        let Some(dn) = num.degree() else {
            return Err(Error::invalid(
                format!("{prefix}.num"),
                0.0,
                "must not be identically zero (the filter would open the loop)",
            ));
        };
        let dd = self.den.len() - 1;
        if dn > dd {
            return Err(Error::invalid(
                format!("{prefix}.num"),
                dn as f64,
                format!(
                    "numerator degree must not exceed the denominator degree {dd} (improper filter)"
                ),
            ));
        }
        Ok(())
    }

    /// True when `num == den` exactly (the identity, whose factor cancels exactly).
    fn is_identity(&self) -> bool {
        self.num_poly() == self.den_poly()
    }

    /// Frequency-scaled controllable canonical realisation: the companion form of the monic
    /// denominator under the diagonal similarity `x = diag(1, rho, .., rho^(n-1)) x~`,
    /// `rho = |a_0|^(1/n)`, so every entry of `A` is of the order of the filter's frequency.
    fn realise(&self) -> Result<StateSpace> {
        let tf = crate::tf::Tf::new(self.num_poly(), self.den_poly())?;
        let mut ss = StateSpace::from_tf(&tf)?;
        let n = ss.order();
        if n == 0 {
            return Ok(ss);
        }
        let a0 = (tf.den.coeff(0) / tf.den.leading()).abs();
        let rho = a0.powf(1.0 / n as f64);
        if !(rho.is_finite() && rho > 0.0) {
            return Ok(ss);
        }
        for i in 0..n {
            for j in 0..n {
                ss.a[(i, j)] *= rho.powi(j as i32 - i as i32);
            }
            ss.b[i] /= rho.powi(i as i32);
            ss.c[i] *= rho.powi(i as i32);
        }
        Ok(ss)
    }
}

/// A launch vehicle with its sensors and autopilot filters: the linear part of the loop from the
/// engine's thrust input `gamma` to the engine command `beta_c` (module docs).
///
/// The gains `a0`, `a1` are not part of it: [`VehicleLoop::linear_part`] takes `a0` and keeps
/// `a1` as the gain path; [`VehicleLoop::state_space`] takes both.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleLoop {
    /// The rigid vehicle, eqs. (1)-(2). In a file: `preset = "max-q"` or the eight coefficients
    /// (and an optional `name`), as in `dfstab vehicle --template`.
    #[serde(deserialize_with = "rigid_body")]
    pub vehicle: Vehicle,
    /// Bending modes, any number.
    #[serde(default)]
    pub bending: Vec<BendingMode>,
    /// Slosh modes, any number (need [`VehicleLoop::mass`]).
    #[serde(default)]
    pub slosh: Vec<SloshMode>,
    /// Autopilot filters in cascade, any number.
    #[serde(default)]
    pub filters: Vec<Filter>,
    /// Mass properties for the slosh model; required when `slosh` is not empty.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<MassProperties>,
    /// A pure delay between the autopilot's output and the engine command, s (loop files:
    /// `[autopilot] delay`; 0: none). The frequency-domain analyses take it exactly
    /// ([`crate::feedback::Loop::with_delay`]); the time domain does not take one yet.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub delay: f64,
    /// The engine command before the start of a time-domain run, rad (loop files: `[autopilot]
    /// history`, in degrees; [`crate::initial_history`]). The start held by default. Not part
    /// of the plant's JSON: the loop summary shows the loop's `history`.
    #[serde(skip)]
    pub history: crate::initial_history::InitialHistory,
    /// Limits before the engine (loop files: `[autopilot] command_limit_deg`, `[engine]
    /// rate_limit_deg_s`): the loop's nonlinearity is then a chain ending in the engine
    /// ([`crate::nonlinearity::chain::ActuatorLimits`]).
    #[serde(
        default,
        skip_serializing_if = "crate::nonlinearity::chain::ActuatorLimits::is_none"
    )]
    pub actuator: crate::nonlinearity::chain::ActuatorLimits,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// Reads the rigid body of a loop file: `preset = "max-q"` (and an optional `name`), or the eight
/// coefficients through [`Vehicle::from_toml_str`] (same keys, same checks, same messages).
fn rigid_body<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Vehicle, D::Error> {
    use serde::de::Error as _;
    let table = toml::Table::deserialize(d)?;
    if let Some(preset) = table.get("preset") {
        if let Some(key) = table.keys().find(|k| *k != "preset" && *k != "name") {
            return Err(D::Error::custom(format!(
                "vehicle: key `{key}` cannot be combined with `preset`"
            )));
        }
        return match preset.as_str() {
            Some("max-q") => {
                let mut v = Vehicle::max_q();
                if let Some(name) = table.get("name") {
                    v.name = name
                        .as_str()
                        .ok_or_else(|| D::Error::custom("vehicle: key `name` must be a string"))?
                        .to_string();
                }
                Ok(v)
            }
            _ => Err(D::Error::custom(format!(
                "vehicle: unknown preset {preset} (allowed: \"max-q\")"
            ))),
        };
    }
    let text = toml::to_string(&table).map_err(D::Error::custom)?;
    Vehicle::from_toml_str(&text).map_err(D::Error::custom)
}

/// `(v, theta)`-plane Laplace data of the rigid body with the slosh modes: `theta/gamma = num/den`.
struct RigidTf {
    num: Poly,
    den: Poly,
}

/// Checks the autopilot gains of a vehicle loop, the same at every entry point (flags, loop files,
/// studies, Python): `a0` in `(0, 1e12]` ([`crate::linear::MAX_A0`], beyond which the closed-loop
/// polynomial loses every digit) and the rate gain `a1 > 0`, both finite.
///
/// # Errors
///
/// [`Error::InvalidParameter`] naming `a0` or `a1`.
pub fn check_gains(a0: f64, a1: f64) -> Result<()> {
    crate::error::require_open_closed("a0", a0, 0.0, crate::linear::MAX_A0)?;
    crate::error::require_positive("a1", a1)?;
    Ok(())
}

impl VehicleLoop {
    /// The rigid vehicle alone: no modes, no filters.
    pub fn rigid(vehicle: Vehicle) -> Self {
        VehicleLoop {
            vehicle,
            bending: Vec::new(),
            slosh: Vec::new(),
            filters: Vec::new(),
            mass: None,
            delay: 0.0,
            history: Default::default(),
            actuator: Default::default(),
        }
    }

    /// Whether this is the rigid vehicle alone (no bending or slosh modes, no filters): the
    /// paper's loop, [`crate::feedback::Loop::lester`].
    pub fn is_rigid(&self) -> bool {
        self.bending.is_empty() && self.slosh.is_empty() && self.filters.is_empty()
    }

    /// Reads a loop from TOML (the keys of [`VehicleLoop`]) and validates it. Unknown keys,
    /// missing keys and wrong types are [`VehicleError::Parse`] errors whose message names the key
    /// and line; bad values are [`Error::InvalidParameter`] naming the field.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let l: VehicleLoop =
            toml::from_str(text).map_err(|e| VehicleError::Parse(e.to_string()))?;
        l.validate()?;
        Ok(l)
    }

    /// Number of states of [`VehicleLoop::state_space`]: 3 (rigid `v, theta, theta'`) + 2 per
    /// slosh mode + 2 per bending mode + the filter orders.
    pub fn order(&self) -> usize {
        3 + 2 * self.slosh.len()
            + 2 * self.bending.len()
            + self.filters.iter().map(Filter::order).sum::<usize>()
    }

    /// Checks every parameter; errors name the field, e.g. `bending[1].frequency`, and the loop's
    /// order is at most [`crate::limits::MAX_LOOP_ORDER`].
    pub fn validate(&self) -> Result<()> {
        self.vehicle.validate()?;
        let n = self.order();
        if n > crate::limits::MAX_LOOP_ORDER {
            // Regression (issue 22 item 16): 401 bending modes expanded L(s) into infinite
            // coefficients, refused as `num` = inf at an unrelated line.
            let filters: usize = self.filters.iter().map(Filter::order).sum();
            let parts = [
                ("bending", 2 * self.bending.len(), self.bending.len()),
                ("slosh", 2 * self.slosh.len(), self.slosh.len()),
                ("filter", filters, self.filters.len()),
            ];
            let (name, _, count) = parts
                .iter()
                .copied()
                .max_by_key(|p| p.1)
                .unwrap_or(parts[0]);
            return Err(Error::invalid(
                name,
                count as f64,
                format!(
                    "{} bending modes, {} slosh modes and filters of order {} make L(s) of order \
                     {n}, above the largest order {}",
                    self.bending.len(),
                    self.slosh.len(),
                    filters,
                    crate::limits::MAX_LOOP_ORDER
                ),
            ));
        }
        for (i, m) in self.bending.iter().enumerate() {
            let p = format!("bending[{i}]");
            positive(&format!("{p}.frequency"), m.frequency)?;
            non_negative(&format!("{p}.damping"), m.damping)?;
            finite(&format!("{p}.gain"), m.gain)?;
            finite(&format!("{p}.slope_attitude"), m.slope_attitude)?;
            finite(&format!("{p}.slope_rate"), m.slope_rate)?;
        }
        for (j, m) in self.slosh.iter().enumerate() {
            let p = format!("slosh[{j}]");
            if !(m.mass_ratio.is_finite() && (0.0..1.0).contains(&m.mass_ratio)) {
                return Err(Error::invalid(
                    format!("{p}.mass_ratio"),
                    m.mass_ratio,
                    "must be in [0, 1)",
                ));
            }
            finite(&format!("{p}.station"), m.station)?;
            positive(&format!("{p}.frequency"), m.frequency)?;
            non_negative(&format!("{p}.damping"), m.damping)?;
        }
        if !self.slosh.is_empty() {
            let Some(mp) = self.mass else {
                return Err(Error::invalid(
                    "mass",
                    f64::NAN,
                    "is required with slosh modes (gyration_radius, axial_acceleration)",
                ));
            };
            positive("mass.gyration_radius", mp.gyration_radius)?;
            finite("mass.axial_acceleration", mp.axial_acceleration)?;
            let r2 = mp.gyration_radius * mp.gyration_radius;
            let mu: f64 = self.slosh.iter().map(|m| m.mass_ratio).sum();
            let first: f64 = self.slosh.iter().map(|m| m.mass_ratio * m.station).sum();
            let second: f64 = self
                .slosh
                .iter()
                .map(|m| m.mass_ratio * m.station * m.station)
                .sum();
            let rest = 1.0 - second / r2 - first * first / (r2 * (1.0 - mu));
            if !(mu < 1.0 && rest > 0.0 && rest.is_finite()) {
                return Err(Error::invalid(
                    "slosh",
                    rest,
                    "the slosh masses leave the rest of the vehicle with no positive mass or inertia \
                     (1 - sum mu l^2/r^2 - (sum mu l)^2/(r^2 (1 - sum mu)) must be > 0)",
                ));
            }
        } else if let Some(mp) = self.mass {
            positive("mass.gyration_radius", mp.gyration_radius)?;
            finite("mass.axial_acceleration", mp.axial_acceleration)?;
        }
        for (k, f) in self.filters.iter().enumerate() {
            f.validate(&format!("filters[{k}]"))?;
        }
        Ok(())
    }

    /// `theta/gamma` of the rigid body with the active slosh modes, by Cramer's rule on the
    /// Laplace matrix of (1s), (2s), (S) in the unknowns `(v, theta, xi_1, ..)`. That matrix is
    /// an arrowhead: the top 2x2 block `T`, columns `u_j`, rows `v_j^T` and the diagonal
    /// `D_j = s^2 + 2 zeta_j omega_j s + omega_j^2`, so
    /// `det = det(T) prod D - sum_j v_j^T adj(T) u_j prod_(k != j) D + sum_(i<j) (u_i x u_j)(v_i x v_j) prod_(k != i,j) D`.
    /// Without active slosh this is [`Vehicle::plant`] (eq. (21)).
    fn rigid_tf(&self) -> Result<RigidTf> {
        let active: Vec<&SloshMode> = self.slosh.iter().filter(|m| m.mass_ratio != 0.0).collect();
        if active.is_empty() {
            let p = self.vehicle.plant()?;
            return Ok(RigidTf {
                num: p.num,
                den: p.den,
            });
        }
        let mp = self
            .mass
            .ok_or_else(|| Error::invalid("mass", f64::NAN, "is required with slosh modes"))?;
        let v = &self.vehicle;
        let r2 = mp.gyration_radius * mp.gyration_radius;
        let ax = mp.axial_acceleration;
        let t11 = Poly::new(vec![-v.normal_damping, 1.0]);
        let t12 = Poly::new(vec![-v.normal_attitude, -v.normal_attitude_rate]);
        let t21 = Poly::constant(-v.pitch_normal_rate);
        let t22 = Poly::new(vec![v.pitch_stiffness, -v.pitch_damping, 1.0]);
        // u_j: the xi_j column in rows (1s), (2s); w_j: the row (S_j) in columns (v, theta).
        let u: Vec<[Poly; 2]> = active
            .iter()
            .map(|m| {
                [
                    Poly::monomial(m.mass_ratio, 2),
                    Poly::new(vec![-ax, 0.0, m.station]).scale(m.mass_ratio / r2),
                ]
            })
            .collect();
        let w: Vec<[Poly; 2]> = active
            .iter()
            .map(|m| [Poly::monomial(1.0, 1), Poly::new(vec![-ax, 0.0, m.station])])
            .collect();
        let dj: Vec<Poly> = active.iter().map(|m| m.den()).collect();
        let den = arrowhead_det([[&t11, &t12], [&t21, &t22]], &u, &w, &dj);
        // Cramer: the theta column replaced by the right-hand side (-control_force, control_moment, 0..).
        let r1 = Poly::constant(-v.control_force);
        let r2p = Poly::constant(v.control_moment);
        let w_num: Vec<[Poly; 2]> = w
            .iter()
            .map(|wj| [wj[0].clone(), Poly::default()])
            .collect();
        let num = arrowhead_det([[&t11, &r1], [&t21, &r2p]], &u, &w_num, &dj);
        if num.is_zero() || den.is_zero() {
            return Err(
                VehicleError::Degenerate("theta/gamma with slosh is degenerate".into()).into(),
            );
        }
        Ok(RigidTf { num, den })
    }

    /// The linear part `L(s) = (n0 + a1 n1)/d` from `gamma` to `beta_c` (`beta_c = -L gamma`) at
    /// attitude gain `a0`, with the rate gain `a1` as the gain path:
    /// `n0 = a0 F_n (N_theta M + D_r sum_i slope_attitude_i gain_i M/M_i)`,
    /// `n1 = s F_n (N_theta M + D_r sum_i slope_rate_i gain_i M/M_i)`, `d = F_d D_r M`, with
    /// `theta/gamma = N_theta/D_r` (rigid body and slosh), `M = prod M_i` the bending-mode
    /// denominators and `F = F_n/F_d` the filters. Modes that do not reach the sensors and identity
    /// filters are left out (their factors cancel exactly; module docs).
    ///
    /// ```
    /// use dfstab::{plant::VehicleLoop, vehicle::Vehicle};
    /// let l = VehicleLoop::rigid(Vehicle::max_q()).linear_part(20.0).unwrap();
    /// let a = Vehicle::max_q().plant().unwrap().num;
    /// assert_eq!(l.n0, a.scale(20.0)); // the paper's (a0 + a1 s) A/C
    /// ```
    pub fn linear_part(&self, a0: f64) -> Result<AffineTf> {
        self.validate()?;
        finite("a0", a0)?;
        let r = self.rigid_tf()?;
        let modes: Vec<&BendingMode> = self.bending.iter().filter(|m| m.is_active()).collect();
        let dens: Vec<Poly> = modes.iter().map(|m| m.den()).collect();
        let mprod = product(dens.iter());
        let mut att = &r.num * &mprod;
        let mut rate = att.clone();
        for (i, m) in modes.iter().enumerate() {
            let others = product(
                dens.iter()
                    .enumerate()
                    .filter(|(k, _)| *k != i)
                    .map(|x| x.1),
            );
            let base = &r.den * &others;
            att = &att + &base.scale(m.slope_attitude * m.gain);
            rate = &rate + &base.scale(m.slope_rate * m.gain);
        }
        let mut n0 = att.scale(a0);
        let mut n1 = &Poly::monomial(1.0, 1) * &rate;
        let mut d = &r.den * &mprod;
        for f in self.filters.iter().filter(|f| !f.is_identity()) {
            let (fnum, fden) = (f.num_poly(), f.den_poly());
            n0 = &n0 * &fnum;
            n1 = &n1 * &fnum;
            d = &d * &fden;
        }
        AffineTf::new(n0, n1, d)
    }

    /// The state-space realisation of the linear part at gains `(a0, a1)`, built by blocks: input
    /// `gamma`, output `L`'s output (so `beta_c = -C x`), `D = 0`. States, in order: `v, theta,
    /// theta'`; `xi_j, xi_j'` per slosh mode; `q_i, q_i'` per bending mode; the filter states, filter
    /// by filter (each in the frequency-scaled companion form). The accelerations of (1s), (2s), (S)
    /// come from an LU solve with their mass matrix.
    pub fn state_space(&self, a0: f64, a1: f64) -> Result<StateSpace> {
        self.validate()?;
        finite("a0", a0)?;
        finite("a1", a1)?;
        let n = self.order();
        let ns = self.slosh.len();
        let nb = self.bending.len();
        let v = &self.vehicle;
        let mut a = DMatrix::zeros(n, n);
        let mut b = DVector::zeros(n);
        // Indices.
        let (iv, ith, iw) = (0, 1, 2);
        let ixi = |j: usize| 3 + 2 * j;
        let iq = |i: usize| 3 + 2 * ns + 2 * i;
        let ifl = 3 + 2 * ns + 2 * nb;
        // Mass matrix M z = F x + G gamma for z = (v', theta'', xi_1'', ..).
        let m = 2 + ns;
        let mut mm = DMatrix::<f64>::identity(m, m);
        let mut rhs = DMatrix::<f64>::zeros(m, n + 1);
        let g = n; // column of gamma
        rhs[(0, iv)] = v.normal_damping;
        rhs[(0, ith)] = v.normal_attitude;
        rhs[(0, iw)] = v.normal_attitude_rate;
        rhs[(0, g)] = -v.control_force;
        rhs[(1, iv)] = v.pitch_normal_rate;
        rhs[(1, ith)] = -v.pitch_stiffness;
        rhs[(1, iw)] = v.pitch_damping;
        rhs[(1, g)] = v.control_moment;
        if ns > 0 {
            let mp = self
                .mass
                .ok_or_else(|| Error::invalid("mass", f64::NAN, "is required with slosh modes"))?;
            let r2 = mp.gyration_radius * mp.gyration_radius;
            let ax = mp.axial_acceleration;
            for (j, s) in self.slosh.iter().enumerate() {
                let rho = s.mass_ratio / r2;
                mm[(0, 2 + j)] = s.mass_ratio;
                mm[(1, 2 + j)] = rho * s.station;
                rhs[(1, ixi(j))] = rho * ax;
                mm[(2 + j, 0)] = 1.0;
                mm[(2 + j, 1)] = s.station;
                rhs[(2 + j, ith)] = ax;
                rhs[(2 + j, ixi(j))] = -s.frequency * s.frequency;
                rhs[(2 + j, ixi(j) + 1)] = -2.0 * s.damping * s.frequency;
            }
        }
        let z = if ns > 0 {
            mm.lu().solve(&rhs).ok_or_else(|| Error::Numerical {
                what: "slosh mass matrix",
                detail: "singular".into(),
            })?
        } else {
            rhs
        };
        let put = |a: &mut DMatrix<f64>, b: &mut DVector<f64>, row: usize, zr: usize| {
            for k in 0..n {
                a[(row, k)] = z[(zr, k)];
            }
            b[row] = z[(zr, g)];
        };
        put(&mut a, &mut b, iv, 0);
        a[(ith, iw)] = 1.0;
        put(&mut a, &mut b, iw, 1);
        for j in 0..ns {
            a[(ixi(j), ixi(j) + 1)] = 1.0;
            put(&mut a, &mut b, ixi(j) + 1, 2 + j);
        }
        // Bending modes and the sensed combination a0 theta_s + a1 theta_rate_s.
        let mut row = DVector::zeros(n);
        row[ith] = a0;
        row[iw] = a1;
        for (i, md) in self.bending.iter().enumerate() {
            let q = iq(i);
            a[(q, q + 1)] = 1.0;
            a[(q + 1, q)] = -md.frequency * md.frequency;
            a[(q + 1, q + 1)] = -2.0 * md.damping * md.frequency;
            b[q + 1] = md.gain;
            row[q] += a0 * md.slope_attitude;
            row[q + 1] += a1 * md.slope_rate;
        }
        // Filters in cascade: each takes the previous output row (a function of the states only).
        let mut at = ifl;
        for f in &self.filters {
            let fs = f.realise()?;
            let k = fs.order();
            for i in 0..k {
                for j in 0..k {
                    a[(at + i, at + j)] = fs.a[(i, j)];
                }
                for col in 0..n {
                    a[(at + i, col)] += fs.b[i] * row[col];
                }
            }
            let mut next = &row * fs.d;
            for i in 0..k {
                next[at + i] += fs.c[i];
            }
            row = next;
            at += k;
        }
        StateSpace::new(a, b, row, 0.0)
    }

    /// How the two external inputs of the paper's `simulate` enter [`VehicleLoop::state_space`]
    /// at gains `(a0, a1)`: the programmed attitude `theta_p` (rad), which the autopilot compares
    /// with the sensed attitude (eq. (5): `beta_c = -F(s) (a0 (theta_sensed - theta_p) + a1
    /// theta_rate_sensed)`), and an added pitch acceleration `m` (rad/s^2, an external moment over
    /// the inertia) on the right of eq. (2s), solved with the mass matrix like the control moment.
    /// With these, `x' = A x + B gamma + attitude_b theta_p + moment_b m` and
    /// `beta_c = -C x + attitude_d theta_p`; for the rigid vehicle without filters
    /// `attitude_b = 0`, `attitude_d = a0` and `moment_b` is the unit vector of `theta'`, so
    /// `beta_c = a0 (theta_p - theta) - a1 theta'` as in the paper.
    pub fn disturbance_inputs(&self, a0: f64, a1: f64) -> Result<VehicleInputs> {
        self.validate()?;
        finite("a0", a0)?;
        finite("a1", a1)?;
        let n = self.order();
        let ns = self.slosh.len();
        let nb = self.bending.len();
        let ixi = |j: usize| 3 + 2 * j;
        let ifl = 3 + 2 * ns + 2 * nb;
        // The moment: the unit right-hand side of (2s) through the mass matrix.
        let m = 2 + ns;
        let mut mm = DMatrix::<f64>::identity(m, m);
        let mut rhs = DVector::<f64>::zeros(m);
        rhs[1] = 1.0;
        if ns > 0 {
            let mp = self
                .mass
                .ok_or_else(|| Error::invalid("mass", f64::NAN, "is required with slosh modes"))?;
            let r2 = mp.gyration_radius * mp.gyration_radius;
            for (j, s) in self.slosh.iter().enumerate() {
                mm[(0, 2 + j)] = s.mass_ratio;
                mm[(1, 2 + j)] = s.mass_ratio / r2 * s.station;
                mm[(2 + j, 0)] = 1.0;
                mm[(2 + j, 1)] = s.station;
            }
        }
        let z = if ns > 0 {
            mm.lu().solve(&rhs).ok_or_else(|| Error::Numerical {
                what: "slosh mass matrix",
                detail: "singular".into(),
            })?
        } else {
            rhs
        };
        let mut moment_b = DVector::zeros(n);
        moment_b[0] = z[0];
        moment_b[2] = z[1];
        for j in 0..ns {
            moment_b[ixi(j) + 1] = z[2 + j];
        }
        // The attitude: `-a0 theta_p` beside the sensed combination, through the filters.
        let mut attitude_b = DVector::zeros(n);
        let mut coef = -a0;
        let mut at = ifl;
        for f in &self.filters {
            let fs = f.realise()?;
            let k = fs.order();
            for i in 0..k {
                attitude_b[at + i] += fs.b[i] * coef;
            }
            coef *= fs.d;
            at += k;
        }
        Ok(VehicleInputs {
            attitude_b,
            attitude_d: -coef,
            moment_b,
        })
    }

    /// Names of the states of [`VehicleLoop::state_space`], in order: `y_dot` (in/s), `theta`
    /// (rad), `theta_dot` (rad/s), `slosh{j}_xi`, `slosh{j}_xi_dot`, `bending{i}_q`,
    /// `bending{i}_q_dot`, `filter{k}_x{i}`.
    pub fn state_names(&self) -> Vec<String> {
        let mut v: Vec<String> = ["y_dot", "theta", "theta_dot"].map(String::from).to_vec();
        for j in 0..self.slosh.len() {
            v.push(format!("slosh{j}_xi"));
            v.push(format!("slosh{j}_xi_dot"));
        }
        for i in 0..self.bending.len() {
            v.push(format!("bending{i}_q"));
            v.push(format!("bending{i}_q_dot"));
        }
        for (k, f) in self.filters.iter().enumerate() {
            for i in 0..f.order() {
                v.push(format!("filter{k}_x{i}"));
            }
        }
        v
    }
}

/// The external inputs of a vehicle loop's state space ([`VehicleLoop::disturbance_inputs`]).
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleInputs {
    /// How the programmed attitude `theta_p` (rad) enters the state equation (the filters'
    /// inputs).
    pub attitude_b: DVector<f64>,
    /// How it enters the engine command: `beta_c = -C x + attitude_d theta_p`.
    pub attitude_d: f64,
    /// How an added pitch acceleration (rad/s^2) enters the state equation.
    pub moment_b: DVector<f64>,
}

/// The determinant of the polynomial arrowhead matrix `[[T, U], [W^T, diag(D)]]` with a 2x2 `T`
/// (see [`VehicleLoop::rigid_tf`]).
fn arrowhead_det(t: [[&Poly; 2]; 2], u: &[[Poly; 2]], w: &[[Poly; 2]], d: &[Poly]) -> Poly {
    let n = d.len();
    let prod_except = |skip: &[usize]| {
        product(
            d.iter()
                .enumerate()
                .filter(|(k, _)| !skip.contains(k))
                .map(|x| x.1),
        )
    };
    let det_t = &(t[0][0] * t[1][1]) - &(t[0][1] * t[1][0]);
    let mut out = &det_t * &prod_except(&[]);
    for j in 0..n {
        // w^T adj(T) u with adj(T) = [[t22, -t12], [-t21, t11]].
        let au0 = &(t[1][1] * &u[j][0]) - &(t[0][1] * &u[j][1]);
        let au1 = &(t[0][0] * &u[j][1]) - &(t[1][0] * &u[j][0]);
        let q = &(&w[j][0] * &au0) + &(&w[j][1] * &au1);
        out = &out - &(&q * &prod_except(&[j]));
    }
    for i in 0..n {
        for j in i + 1..n {
            let cu = &(&u[i][0] * &u[j][1]) - &(&u[i][1] * &u[j][0]);
            let cw = &(&w[i][0] * &w[j][1]) - &(&w[i][1] * &w[j][0]);
            out = &out + &(&(&cu * &cw) * &prod_except(&[i, j]));
        }
    }
    out
}

fn product<'a>(it: impl Iterator<Item = &'a Poly>) -> Poly {
    it.fold(Poly::constant(1.0), |acc, p| &acc * p)
}

fn positive(name: &str, v: f64) -> Result<()> {
    crate::error::require_positive(name, v).map(|_| ())
}

fn non_negative(name: &str, v: f64) -> Result<()> {
    crate::error::require_non_negative(name, v).map(|_| ())
}

fn finite(name: &str, v: f64) -> Result<()> {
    crate::error::require_finite(name, v).map(|_| ())
}

/// A 12th-order vehicle loop for benchmarks and cross-checks: the paper's `max-q` vehicle (3
/// states), three bending modes (6 states) and two filters of total order 3.
///
/// * Bending modes at 8, 19 and 33 rad/s with damping 0.01, 0.005 and 0.02; the first mode is seen
///   by two sensor stations (`slope_attitude = 0.010`, `slope_rate = 0.012`), the others by one.
///   The modal gains and slopes put the first mode's resonance at about 3.5 times the rigid
///   `|theta/gamma|` at 8 rad/s, as for a lightly filtered first bending mode.
/// * A second-order low-pass (bending filter) `18^2/(s^2 + 2 0.5 18 s + 18^2)` and a first-order
///   noise filter `50/(s + 50)`.
///
/// ```
/// let l = dfstab::plant::example_12th_order();
/// assert_eq!(l.order(), 12);
/// assert_eq!(l.state_space(20.0, 12.0).unwrap().order(), 12);
/// ```
pub fn example_12th_order() -> VehicleLoop {
    VehicleLoop {
        vehicle: Vehicle::max_q(),
        bending: vec![
            BendingMode {
                frequency: 8.0,
                damping: 0.01,
                gain: 0.5,
                slope_attitude: 0.010,
                slope_rate: 0.012,
            },
            BendingMode::new(19.0, 0.005, 0.8, -0.006),
            BendingMode::new(33.0, 0.02, 1.2, 0.004),
        ],
        slosh: Vec::new(),
        filters: vec![Filter::low_pass_2(18.0, 0.5), Filter::low_pass_1(50.0)],
        mass: None,
        delay: 0.0,
        history: Default::default(),
        actuator: Default::default(),
    }
}
