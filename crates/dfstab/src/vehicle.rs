//! The rigid launch vehicle in the pitch plane, eqs. (1)-(2) of the paper.
//!
//! In the paper's notation, with `y` the normal perturbation of the centre of gravity (inches),
//! `theta` the attitude perturbation (rad) and `gamma = sin(beta)` the control-engine coupling (eq. 16):
//!
//! ```text
//! y''     = normal_damping y' + normal_attitude theta + normal_attitude_rate theta' - control_force gamma   (1)
//! theta'' = pitch_normal_rate y' - pitch_stiffness theta + pitch_damping theta' + control_moment gamma     (2)
//! ```
//!
//! Each coefficient is one bracket of eqs. (1)-(2); [`Vehicle::max_q`] holds the values of Appendix B
//! (maximum dynamic pressure). `pitch_stiffness` is the bracket `rho V^2/I int (x - xbar) S'(x) dx`,
//! which eq. (2) subtracts, so its negative Appendix B value makes the vehicle statically unstable.
//!
//! [`Vehicle::plant`] derives `theta/gamma = A(s)/C(s)` (eqs. 20-21) by Cramer's rule from the 2x2
//! Laplace matrix and cancels the common factor `s` (only `y'` appears, so lateral drift is a pure
//! integrator common to `A` and `C`).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, VehicleError};
use crate::poly::Poly;
use crate::tf::Tf;

/// The eight lumped coefficients of eqs. (1)-(2). Lengths in inches, time in seconds, angles in rad.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Vehicle {
    /// A name for reports (optional in files).
    pub name: String,
    /// `rho V/m int S'(x) dx`, 1/s: normal force per unit normal velocity.
    pub normal_damping: f64,
    /// `(T_b - D)/m - rho V^2/m int S'(x) dx`, in/s^2 per rad: normal force per unit attitude.
    pub normal_attitude: f64,
    /// `rho V/m int (x - xbar) S'(x) dx`, in/s per (rad/s): normal force per unit pitch rate.
    pub normal_attitude_rate: f64,
    /// `T_c/m`, in/s^2 per unit `sin(beta)`: normal force of the control engine.
    pub control_force: f64,
    /// `rho V/I int (x - xbar) S'(x) dx`, rad/s^2 per (in/s): pitching moment per unit normal velocity.
    pub pitch_normal_rate: f64,
    /// `rho V^2/I int (x - xbar) S'(x) dx`, 1/s^2: aerodynamic pitch stiffness (subtracted in eq. 2).
    pub pitch_stiffness: f64,
    /// `rho V/I int (x - xbar)^2 S'(x) dx`, 1/s: pitch damping.
    pub pitch_damping: f64,
    /// `T_c xbar/I`, rad/s^2 per unit `sin(beta)`: pitching moment of the control engine.
    pub control_moment: f64,
}

/// The coefficient keys of a vehicle file, in file order, with units and meaning.
pub const KEYS: [(&str, &str, &str); 8] = [
    ("normal_damping", "1/s", "rho V/m int S'(x) dx"),
    (
        "normal_attitude",
        "in/s^2 per rad",
        "(T_b - D)/m - rho V^2/m int S'(x) dx",
    ),
    (
        "normal_attitude_rate",
        "in/s per rad/s",
        "rho V/m int (x - xbar) S'(x) dx",
    ),
    ("control_force", "in/s^2", "T_c/m"),
    (
        "pitch_normal_rate",
        "rad/s^2 per in/s",
        "rho V/I int (x - xbar) S'(x) dx",
    ),
    (
        "pitch_stiffness",
        "1/s^2",
        "rho V^2/I int (x - xbar) S'(x) dx (subtracted in eq. 2)",
    ),
    ("pitch_damping", "1/s", "rho V/I int (x - xbar)^2 S'(x) dx"),
    ("control_moment", "rad/s^2", "T_c xbar/I"),
];

impl Default for Vehicle {
    fn default() -> Self {
        Vehicle::max_q()
    }
}

impl Vehicle {
    /// The paper's vehicle at maximum dynamic pressure (Appendix B).
    pub fn max_q() -> Self {
        Vehicle {
            name: "max-q".into(),
            normal_damping: -8.955e-3,
            normal_attitude: 1.036e3,
            normal_attitude_rate: -6.92,
            control_force: 42.7,
            pitch_normal_rate: -9.764e-6,
            pitch_stiffness: -0.1992,
            pitch_damping: -2.655e-2,
            control_moment: 7.29e-2,
        }
    }

    /// The coefficients in [`KEYS`] order.
    pub fn values(&self) -> [f64; 8] {
        [
            self.normal_damping,
            self.normal_attitude,
            self.normal_attitude_rate,
            self.control_force,
            self.pitch_normal_rate,
            self.pitch_stiffness,
            self.pitch_damping,
            self.control_moment,
        ]
    }

    fn from_values(name: String, v: [f64; 8]) -> Self {
        Vehicle {
            name,
            normal_damping: v[0],
            normal_attitude: v[1],
            normal_attitude_rate: v[2],
            control_force: v[3],
            pitch_normal_rate: v[4],
            pitch_stiffness: v[5],
            pitch_damping: v[6],
            control_moment: v[7],
        }
    }

    /// Reads a vehicle from TOML: the eight keys of [`KEYS`] (numbers) and an optional `name`.
    /// Unknown keys, missing keys, non-numbers and non-finite values are errors naming the key.
    ///
    /// ```
    /// let v = dfstab::vehicle::Vehicle::from_toml_str(&dfstab::vehicle::Vehicle::max_q().to_toml_template()).unwrap();
    /// assert_eq!(v, dfstab::vehicle::Vehicle::max_q());
    /// ```
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let table: toml::Table =
            toml::from_str(text).map_err(|e| VehicleError::Parse(e.message().to_string()))?;
        let allowed = std::iter::once("name")
            .chain(KEYS.iter().map(|k| k.0))
            .collect::<Vec<_>>()
            .join(", ");
        for key in table.keys() {
            if key != "name" && !KEYS.iter().any(|k| k.0 == key) {
                return Err(VehicleError::UnknownKey {
                    key: key.clone(),
                    allowed,
                }
                .into());
            }
        }
        let name = match table.get("name") {
            None => "vehicle file".to_string(),
            Some(toml::Value::String(s)) => s.clone(),
            Some(_) => return Err(VehicleError::Parse("key `name` must be a string".into()).into()),
        };
        let mut v = [0.0; 8];
        for (i, (key, _, _)) in KEYS.iter().enumerate() {
            let x = match table.get(*key) {
                None => return Err(VehicleError::MissingKey(key.to_string()).into()),
                Some(toml::Value::Float(f)) => *f,
                Some(toml::Value::Integer(n)) => *n as f64,
                Some(_) => {
                    return Err(VehicleError::Parse(format!("key `{key}` must be a number")).into())
                }
            };
            if !x.is_finite() {
                return Err(VehicleError::NotFinite {
                    key: key.to_string(),
                    value: x,
                }
                .into());
            }
            v[i] = x;
        }
        let vehicle = Vehicle::from_values(name, v);
        vehicle.validate()?;
        Ok(vehicle)
    }

    /// Checks that every coefficient is finite and that the vehicle can be controlled in pitch.
    pub fn validate(&self) -> Result<()> {
        for ((key, _, _), x) in KEYS.iter().zip(self.values()) {
            if !x.is_finite() {
                return Err(VehicleError::NotFinite {
                    key: key.to_string(),
                    value: x,
                }
                .into());
            }
        }
        // Regression: a vehicle with `control_moment = 0` was accepted and its report read
        // "0 pass, 0 fail, 11 pending": every analysis that starts on a cycle divides by it.
        if self.control_moment == 0.0 {
            return Err(VehicleError::Degenerate(
                "control_moment = 0: the engine gives no pitching moment".into(),
            )
            .into());
        }
        let (a, c) = self.laplace_determinants();
        if a.is_zero() {
            return Err(VehicleError::Degenerate(
                "theta/gamma is identically zero (control_moment and control_force give no pitch authority)".into(),
            )
            .into());
        }
        if c.is_zero() {
            return Err(
                VehicleError::Degenerate("characteristic determinant C(s) is zero".into()).into(),
            );
        }
        Ok(())
    }

    /// A commented TOML file with this vehicle's values, ready to edit.
    pub fn to_toml_template(&self) -> String {
        let mut s = String::new();
        s.push_str("# dfstab vehicle file: the eight lumped coefficients of eqs. (1)-(2) of\n");
        s.push_str(
            "# Lester (1965), at one flight condition. Lengths in inches, time in seconds,\n",
        );
        s.push_str("# angles in radians. Every key is required; unknown keys are rejected.\n");
        s.push_str("#\n");
        s.push_str("#   y''     = normal_damping y' + normal_attitude theta + normal_attitude_rate theta'\n");
        s.push_str("#             - control_force sin(beta)\n");
        s.push_str(
            "#   theta'' = pitch_normal_rate y' - pitch_stiffness theta + pitch_damping theta'\n",
        );
        s.push_str("#             + control_moment sin(beta)\n\n");
        // A TOML string, not Rust's `{:?}`: `"\u{85}"` is not TOML and the template did not read
        // back (found by fuzzing, `tests/fuzz_regressions.rs`).
        s.push_str(&format!(
            "name = {}\n\n",
            toml::Value::String(self.name.clone())
        ));
        for ((key, unit, what), x) in KEYS.iter().zip(self.values()) {
            s.push_str(&format!("# {what} [{unit}]\n{key} = {x:e}\n\n"));
        }
        s
    }

    /// The determinants `A(s)` and `C(s)` of eqs. (20)-(21), before cancellation.
    ///
    /// Laplace transform of eqs. (1)-(2) with zero initial conditions, written as in eq. (20):
    ///
    /// ```text
    /// a11 = s^2 - normal_damping s        a12 = -(normal_attitude + normal_attitude_rate s)   a13 = -control_force
    /// a21 = -pitch_normal_rate s          a22 = s^2 - pitch_damping s + pitch_stiffness       a23 = control_moment
    /// A(s) = a11 a23 - a13 a21,           C(s) = a11 a22 - a12 a21
    /// ```
    pub fn laplace_determinants(&self) -> (Poly, Poly) {
        let a11 = Poly::new(vec![0.0, -self.normal_damping, 1.0]);
        let a12 = Poly::new(vec![-self.normal_attitude, -self.normal_attitude_rate]);
        let a13 = Poly::constant(-self.control_force);
        let a21 = Poly::new(vec![0.0, -self.pitch_normal_rate]);
        let a22 = Poly::new(vec![self.pitch_stiffness, -self.pitch_damping, 1.0]);
        let a23 = Poly::constant(self.control_moment);
        let a = &(&a11 * &a23) - &(&a13 * &a21);
        let c = &(&a11 * &a22) - &(&a12 * &a21);
        (a, c)
    }

    /// The plant `theta(s)/gamma(s) = A(s)/C(s)` (eq. 21) with common factors cancelled
    /// (for the Appendix B vehicle, the factor `s`: a first-order numerator over a cubic).
    pub fn plant(&self) -> Result<Tf> {
        self.validate()?;
        // Regression: a vehicle with `control_moment = 0` was accepted and its report read
        // "0 pass, 0 fail, 11 pending": every analysis that starts on a cycle divides by it.
        if self.control_moment == 0.0 {
            return Err(VehicleError::Degenerate(
                "control_moment = 0: the engine gives no pitching moment".into(),
            )
            .into());
        }
        let (a, c) = self.laplace_determinants();
        let (tf, _) = Tf::new(a, c)?.cancel(1e-10);
        if tf.num.is_zero() {
            return Err(Error::from(VehicleError::Degenerate(
                "plant numerator is zero".into(),
            )));
        }
        Ok(tf)
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact values are intended in these tests
mod tests {
    use super::*;

    #[test]
    fn appendix_b_determinants() {
        let (a, c) = Vehicle::max_q().laplace_determinants();
        // The issue quotes the coefficients rounded to 6 significant digits.
        let close = |x: f64, y: f64| (x - y).abs() <= 5e-6 * y.abs();
        assert!(close(a.coeff(2), 0.0729) && close(a.coeff(1), 1.06974e-3) && a.coeff(0) == 0.0);
        assert!(close(c.coeff(4), 1.0) && close(c.coeff(3), 0.035505));
        assert!(close(c.coeff(2), -0.19902981) && close(c.coeff(1), 8.33167e-3));
        assert_eq!(c.coeff(0), 0.0);
    }
}
