//! The integration tolerances: one type for every settings struct that integrates.
//!
//! [`OdeSettings`](super::OdeSettings), [`crate::time::sim::TimeSimSettings`],
//! [`crate::time::orbit::OrbitSettings`] and [`crate::time::attractor::AttractorSettings`] hold a
//! [`Tolerances`] (flattened in serde: the keys stay `rtol` and `atol`), checked by
//! [`Tolerances::validate`] alone. The orbit searches, the attractor and the forced engine's
//! continuation take their absolute tolerance from the relative one by one rule,
//! [`Tolerances::relative`].

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The absolute tolerance per unit of relative tolerance of [`Tolerances::relative`].
pub const ATOL_PER_RTOL: f64 = 1e-3;

/// The smallest relative tolerance accepted (a few hundred units in the last place: tighter, the
/// rounding of a step exceeds the tolerance and the step size collapses).
pub const RTOL_MIN: f64 = 1e-14;

/// The largest relative tolerance accepted (exclusive).
pub const RTOL_MAX: f64 = 1e-2;

/// The relative and absolute tolerance of an integration: the error of a step is measured in the
/// weighted RMS norm with weights `atol + rtol * max(|y_old|, |y_new|)` (see [`crate::ode`]).
///
/// In serde the fields are the keys `rtol` and `atol`; a missing `atol` is the rule of
/// [`Tolerances::relative`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "Keys")]
pub struct Tolerances {
    /// Relative tolerance, in `[1e-14, 1e-2)`.
    pub rtol: f64,
    /// Absolute tolerance, a finite number `> 0` (a zero weight would divide a component that
    /// stays exactly zero, such as a padded one, by zero).
    pub atol: f64,
}

/// The serde form of [`Tolerances`]: `atol` may be left out.
#[derive(Deserialize)]
struct Keys {
    rtol: f64,
    #[serde(default)]
    atol: Option<f64>,
}

impl From<Keys> for Tolerances {
    fn from(k: Keys) -> Self {
        match k.atol {
            Some(atol) => Tolerances::new(k.rtol, atol),
            None => Tolerances::relative(k.rtol),
        }
    }
}

impl Tolerances {
    /// The tolerances `rtol` and `atol` as given.
    pub const fn new(rtol: f64, atol: f64) -> Self {
        Tolerances { rtol, atol }
    }

    /// `rtol` with `atol = 1e-3 rtol` ([`ATOL_PER_RTOL`]): the rule of the orbit searches, the
    /// attractor and the forced engine's continuation, whose states are of order 1e-3 and more
    /// on every orbit worth finding (an absolute error well below the relative one of such a
    /// state).
    pub fn relative(rtol: f64) -> Self {
        Tolerances {
            rtol,
            atol: rtol * ATOL_PER_RTOL,
        }
    }

    /// Checks both; the error names the key (`rtol` or `atol`), its value and what is allowed.
    pub fn validate(&self) -> Result<()> {
        if !(self.rtol.is_finite() && (RTOL_MIN..RTOL_MAX).contains(&self.rtol)) {
            return Err(Error::invalid(
                "rtol",
                self.rtol,
                "must be in [1e-14, 1e-2)",
            ));
        }
        if !(self.atol.is_finite() && self.atol > 0.0) {
            return Err(Error::invalid(
                "atol",
                self.atol,
                "must be a finite number > 0",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_is_the_rule_and_validate_names_the_key() {
        let t = Tolerances::relative(1e-10);
        assert_eq!(t, Tolerances::new(1e-10, 1e-10 * 1e-3));
        assert!(t.validate().is_ok());
        for (bad, key) in [
            (Tolerances::new(0.0, 1e-12), "rtol"),
            (Tolerances::new(1e-15, 1e-12), "rtol"),
            (Tolerances::new(1e-2, 1e-12), "rtol"),
            (Tolerances::new(f64::NAN, 1e-12), "rtol"),
            (Tolerances::new(1e-10, 0.0), "atol"),
            (Tolerances::new(1e-10, -1e-12), "atol"),
            (Tolerances::new(1e-10, f64::INFINITY), "atol"),
        ] {
            let e = bad.validate().unwrap_err().to_string();
            assert!(e.contains(key), "{bad:?}: {e}");
        }
    }

    #[test]
    fn serde_keys_are_rtol_and_atol_and_a_missing_atol_is_the_rule() {
        let t = Tolerances::new(1e-9, 1e-11);
        let v = serde_json::to_value(t).unwrap();
        assert_eq!(v, serde_json::json!({"rtol": 1e-9, "atol": 1e-11}));
        assert_eq!(serde_json::from_value::<Tolerances>(v).unwrap(), t);
        let r: Tolerances = serde_json::from_value(serde_json::json!({"rtol": 1e-9})).unwrap();
        assert_eq!(r, Tolerances::relative(1e-9));
    }
}
