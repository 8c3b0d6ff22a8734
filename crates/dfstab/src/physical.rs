//! A vehicle from physical data: the eight lumped coefficients of eqs. (1)-(2) from mass, inertia,
//! flight condition, thrust and the body's slender-body cross-section `S(x)`.
//!
//! # The formulas
//!
//! Eqs. (1)-(2) of the paper, with `x` measured along the body from the engine gimbal forward, `xbar`
//! the centre-of-gravity station on that axis, `l` the body length and `S(x)` the local
//! cross-sectional area (slender-body momentum theory: the lift per unit length is proportional to
//! `S'(x)`):
//!
//! ```text
//! normal_damping       =  rho V/m   J0              J0 = int_0^l S'(x) dx
//! normal_attitude      = (T_b - D)/m - rho V^2/m J0
//! normal_attitude_rate =  rho V/m   J1              J1 = int_0^l (x - xbar) S'(x) dx
//! control_force        =  T_c/m
//! pitch_normal_rate    =  rho V/I   J1
//! pitch_stiffness      =  rho V^2/I J1              (subtracted in eq. 2)
//! pitch_damping        =  rho V/I   J2              J2 = int_0^l (x - xbar)^2 S'(x) dx
//! control_moment       =  T_c xbar/I
//! ```
//!
//! `T_b` is the thrust that is not vectored (booster), `T_c` the swivelling control engine's and `D`
//! the drag; eq. (1) keeps `T_b theta` of the normal thrust `(T_b + T_c cos beta) theta - T_c sin beta`
//! as the paper does.
//!
//! # Stations and units
//!
//! Input is in SI units (kg, m, s, N, kg/m^3, kg m^2). Stations may use any datum but must
//! **increase towards the nose**; the paper's `x` is `station - gimbal_station` (so its `xbar` is
//! `cg_station - gimbal_station`, the control engine's moment arm), and `x - xbar` is
//! `station - cg_station`. The coefficients come out in the paper's units (inches, seconds,
//! radians; [`crate::vehicle`]), so a vehicle from physical data can stand wherever the Appendix B
//! one does.
//!
//! # The body table
//!
//! The body is a table of stations and radii, the radius varying linearly between stations
//! (cones and frustums); `S(x) = pi r(x)^2`. A station listed twice is a step in radius (a shoulder
//! or a flare's base), whose `S'` is a Dirac impulse of weight `Delta S`. Because `r` is linear on a
//! segment, `(x - xbar)^k S'(x)` is a polynomial of degree `k + 1 <= 3` there and the three-point
//! Gauss-Legendre rule integrates it exactly; [`body_integrals`] does that. The tests compare it with
//! the cone-cylinder integrals in closed form (integration by parts) to 1e-12.
//!
//! With the nose at the last station (`r = 0`) and the tail at the first, `J0 = -S(tail)`, which is
//! why Appendix B's `normal_damping` is negative.
//!
//! # References
//!
//! H. C. Lester, NASA TN D-3035 (1965), eqs. (1)-(2) and Appendix B. Slender-body theory: the
//! paper's ref. 7 (M. M. Munk's momentum theory as used for launch vehicles).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::plant::BendingMode;
use crate::vehicle::Vehicle;

/// One inch in metres (exact): the coefficients are in the paper's inch units.
pub const INCH: f64 = 0.0254;

/// The scalar physical parameters by name, with units, in file order (these are the names a study
/// disperses).
pub const PARAMS: [(&str, &str, &str); 9] = [
    ("mass", "kg", "vehicle mass m"),
    (
        "pitch_inertia",
        "kg m^2",
        "pitch moment of inertia I about the c.g.",
    ),
    ("velocity", "m/s", "flight speed V"),
    ("density", "kg/m^3", "air density rho"),
    ("thrust", "N", "thrust T_b that is not vectored"),
    ("drag", "N", "drag D"),
    (
        "control_thrust",
        "N",
        "thrust T_c of the swivelling control engine",
    ),
    ("cg_station", "m", "centre-of-gravity station"),
    ("gimbal_station", "m", "engine gimbal station"),
];

/// Physical data of one flight condition: what [`PhysicalData::vehicle`] turns into the eight
/// coefficients of eqs. (1)-(2). Units SI; stations increase towards the nose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicalData {
    /// A name for reports.
    #[serde(default = "default_name")]
    pub name: String,
    /// Mass `m`, kg (> 0).
    pub mass: f64,
    /// Pitch moment of inertia `I` about the centre of gravity, kg m^2 (> 0).
    pub pitch_inertia: f64,
    /// Flight speed `V`, m/s (> 0).
    pub velocity: f64,
    /// Air density `rho`, kg/m^3 (>= 0).
    pub density: f64,
    /// Thrust `T_b` that is not vectored, N (finite).
    pub thrust: f64,
    /// Drag `D`, N (finite).
    pub drag: f64,
    /// Thrust `T_c` of the swivelling control engine, N (> 0).
    pub control_thrust: f64,
    /// Centre-of-gravity station, m.
    pub cg_station: f64,
    /// Engine gimbal station, m (aft of the c.g. for a conventional vehicle).
    pub gimbal_station: f64,
    /// Body stations, m, non-decreasing towards the nose (a station listed twice is a step).
    pub stations: Vec<f64>,
    /// Body radii at [`Self::stations`], m (>= 0); linear in between.
    pub radii: Vec<f64>,
    /// Bending modes that go along with this condition ([`crate::plant::BendingMode`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bending: Vec<BendingMode>,
}

fn default_name() -> String {
    "physical data".to_string()
}

/// The slender-body integrals of the paper over the body: `[J0, J1, J2]` with
/// `Jk = int (x - xbar)^k S'(x) dx`, `S = pi r^2`, `r` linear between stations (exact; see the
/// module docs). Units m^2, m^3, m^4.
///
/// # Errors
///
/// Fewer than two stations, tables of different lengths, a station that decreases, a negative or
/// non-finite radius, or a body of zero length; each names `stations` or `radii`.
#[allow(clippy::float_cmp)] // a station listed twice is an exact repeat: a step
pub fn body_integrals(stations: &[f64], radii: &[f64], cg_station: f64) -> Result<[f64; 3]> {
    check_body(stations, radii)?;
    // Three-point Gauss-Legendre nodes and weights on [-1, 1]: exact for degree <= 5.
    let s35 = (0.6f64).sqrt();
    let gl = [(-s35, 5.0 / 9.0), (0.0, 8.0 / 9.0), (s35, 5.0 / 9.0)];
    let mut j = [0.0; 3];
    for i in 0..stations.len() - 1 {
        let (a, b) = (stations[i], stations[i + 1]);
        let (ra, rb) = (radii[i], radii[i + 1]);
        if b == a {
            // A step: S' = (S_b - S_a) delta(x - a).
            let ds = std::f64::consts::PI * (rb * rb - ra * ra);
            let d = a - cg_station;
            j[0] += ds;
            j[1] += d * ds;
            j[2] += d * d * ds;
            continue;
        }
        let k = (rb - ra) / (b - a);
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        for (t, w) in gl {
            let x = mid + half * t;
            let r = ra + k * (x - a);
            let sp = 2.0 * std::f64::consts::PI * r * k; // S'(x)
            let d = x - cg_station;
            let f = w * half * sp;
            j[0] += f;
            j[1] += d * f;
            j[2] += d * d * f;
        }
    }
    Ok(j)
}

#[allow(clippy::float_cmp)] // exact repeats of a station are steps
fn check_body(stations: &[f64], radii: &[f64]) -> Result<()> {
    if stations.len() < 2 {
        return Err(Error::invalid(
            "stations",
            stations.len() as f64,
            "needs at least two stations (tail and nose)",
        ));
    }
    if radii.len() != stations.len() {
        return Err(Error::invalid(
            "radii",
            radii.len() as f64,
            format!("needs one radius per station ({} stations)", stations.len()),
        ));
    }
    for (i, &x) in stations.iter().enumerate() {
        if !x.is_finite() {
            return Err(Error::invalid(
                format!("stations[{i}]"),
                x,
                "must be a finite number",
            ));
        }
        if i > 0 && x < stations[i - 1] {
            return Err(Error::invalid(
                format!("stations[{i}]"),
                x,
                format!(
                    "stations must not decrease (increase towards the nose); the one before is {}",
                    stations[i - 1]
                ),
            ));
        }
        if i > 1 && x == stations[i - 1] && x == stations[i - 2] {
            return Err(Error::invalid(
                format!("stations[{i}]"),
                x,
                "a station may be listed at most twice (a step in radius)",
            ));
        }
    }
    for (i, &r) in radii.iter().enumerate() {
        if !(r.is_finite() && r >= 0.0) {
            return Err(Error::invalid(
                format!("radii[{i}]"),
                r,
                "must be a finite number >= 0",
            ));
        }
    }
    let length = stations[stations.len() - 1] - stations[0];
    if !(length > 0.0 && length.is_finite()) {
        return Err(Error::invalid(
            "stations",
            length,
            "the body must have a finite length > 0 (last station minus first)",
        ));
    }
    Ok(())
}

impl PhysicalData {
    /// Reads physical data from TOML (the keys of [`PARAMS`], `stations`, `radii`, optional `name`
    /// and `[[bending]]` modes). Unknown keys and type errors name the key and the line.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let p: PhysicalData = toml::from_str(text).map_err(|e| Error::InputFile {
            what: "physical data",
            line: e.span().map(|s| line_of(text, s.start)),
            detail: e.message().to_string(),
        })?;
        p.validate()?;
        Ok(p)
    }

    /// The scalar parameter `name` (one of [`PARAMS`]).
    pub fn get(&self, name: &str) -> Option<f64> {
        Some(match name {
            "mass" => self.mass,
            "pitch_inertia" => self.pitch_inertia,
            "velocity" => self.velocity,
            "density" => self.density,
            "thrust" => self.thrust,
            "drag" => self.drag,
            "control_thrust" => self.control_thrust,
            "cg_station" => self.cg_station,
            "gimbal_station" => self.gimbal_station,
            _ => return None,
        })
    }

    /// Sets the scalar parameter `name` (one of [`PARAMS`]); `false` for an unknown name.
    pub fn set(&mut self, name: &str, value: f64) -> bool {
        let slot = match name {
            "mass" => &mut self.mass,
            "pitch_inertia" => &mut self.pitch_inertia,
            "velocity" => &mut self.velocity,
            "density" => &mut self.density,
            "thrust" => &mut self.thrust,
            "drag" => &mut self.drag,
            "control_thrust" => &mut self.control_thrust,
            "cg_station" => &mut self.cg_station,
            "gimbal_station" => &mut self.gimbal_station,
            _ => return false,
        };
        *slot = value;
        true
    }

    /// Checks every value (names the key) and the body table.
    pub fn validate(&self) -> Result<()> {
        use crate::error::{require_finite, require_non_negative, require_positive};
        require_positive("mass", self.mass)?;
        require_positive("pitch_inertia", self.pitch_inertia)?;
        require_positive("velocity", self.velocity)?;
        require_non_negative("density", self.density)?;
        require_finite("thrust", self.thrust)?;
        require_finite("drag", self.drag)?;
        require_positive("control_thrust", self.control_thrust)?;
        require_finite("cg_station", self.cg_station)?;
        require_finite("gimbal_station", self.gimbal_station)?;
        #[allow(clippy::float_cmp)] // exactly zero moment arm is the degenerate case
        let no_arm = self.cg_station == self.gimbal_station;
        if no_arm {
            return Err(Error::invalid(
                "gimbal_station",
                self.gimbal_station,
                "must differ from cg_station (the control engine would give no pitching moment)",
            ));
        }
        check_body(&self.stations, &self.radii)
    }

    /// The slender-body integrals `[J0, J1, J2]` about the c.g. ([`body_integrals`]), SI units.
    pub fn integrals(&self) -> Result<[f64; 3]> {
        body_integrals(&self.stations, &self.radii, self.cg_station)
    }

    /// The eight coefficients of eqs. (1)-(2) in the paper's units (see the module docs).
    ///
    /// # Errors
    ///
    /// Invalid data ([`Self::validate`]), or coefficients that overflow or give a degenerate
    /// vehicle ([`Vehicle::validate`]).
    pub fn vehicle(&self) -> Result<Vehicle> {
        self.validate()?;
        let [j0, j1, j2] = self.integrals()?;
        let (m, i, v, rho) = (self.mass, self.pitch_inertia, self.velocity, self.density);
        let arm = self.cg_station - self.gimbal_station;
        let vehicle = Vehicle {
            name: self.name.clone(),
            normal_damping: rho * v / m * j0,
            normal_attitude: ((self.thrust - self.drag) / m - rho * v * v / m * j0) / INCH,
            normal_attitude_rate: rho * v / m * j1 / INCH,
            control_force: self.control_thrust / m / INCH,
            pitch_normal_rate: rho * v / i * j1 * INCH,
            pitch_stiffness: rho * v * v / i * j1,
            pitch_damping: rho * v / i * j2,
            control_moment: self.control_thrust * arm / i,
        };
        vehicle.validate()?;
        Ok(vehicle)
    }
}

/// The 1-based line of byte `offset` in `text`.
pub(crate) fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_is_an_impulse() {
        // A cylinder with a step at its base: only the step contributes.
        let j = body_integrals(&[0.0, 0.0, 10.0], &[0.0, 1.0, 1.0], 4.0).unwrap();
        let pi = std::f64::consts::PI;
        assert!((j[0] - pi).abs() < 1e-15);
        assert!((j[1] + 4.0 * pi).abs() < 1e-14);
        assert!((j[2] - 16.0 * pi).abs() < 1e-13);
    }

    #[test]
    fn bad_tables_name_the_key() {
        let e = body_integrals(&[0.0, 2.0, 1.0], &[1.0, 1.0, 0.0], 0.5).unwrap_err();
        assert!(e.to_string().contains("stations[2]"), "{e}");
        let e = body_integrals(&[0.0, 1.0], &[1.0, -1.0], 0.5).unwrap_err();
        assert!(e.to_string().contains("radii[1]"), "{e}");
        let e = body_integrals(&[0.0, 1.0], &[1.0], 0.5).unwrap_err();
        assert!(e.to_string().contains("radii"), "{e}");
    }
}
