//! Dispersions: which parameter, how it is drawn, and the counter-based generator that makes every
//! sample reproducible from its index alone.
//!
//! A dispersion draws a deviation `d`: uniform in `[low, high]`, or normal with mean 0 and standard
//! deviation `sd` truncated to `[low, high]` (by rejection, at most [`MAX_DRAWS`] draws). The value
//! used is `nominal (1 + d)` (`mode = "relative"`, the default) or `nominal + d`
//! (`mode = "absolute"`, in the parameter's units). Sample 0 is the nominal vehicle.
//!
//! **Monte Carlo**: sample `s >= 1`, parameter `p`, draw `k` takes the 53 high bits of
//! `mix(seed, s, p, k)`, a chain of SplitMix64 finalisers (Steele, Lea and Flood 2014) over the
//! four integers, as a uniform number in `[0, 1)`; normals come from pairs of such draws by the
//! Box-Muller transform. Nothing depends on any other sample, so sample `s` is the same whether it
//! is computed alone, in a shard or in parallel.
//!
//! **Corners**: sample `s >= 1` is corner `s - 1` of the box of bounds: parameter `p` takes `high`
//! where bit `p` of `s - 1` is set, `low` otherwise (`2^P` corners for `P` parameters).
//!
//! # References
//!
//! G. L. Steele, D. Lea, C. H. Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014
//! (SplitMix64). G. E. P. Box, M. E. Muller, "A note on the generation of random normal deviates",
//! Ann. Math. Stat. 29 (1958).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::vehicle::KEYS;

/// Largest number of draws for one truncated normal value before it is an error.
pub const MAX_DRAWS: u64 = 10_000;

/// What a dispersion changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// One of the eight coefficients ([`crate::vehicle::KEYS`] index), after any physical data has
    /// been turned into coefficients.
    Coefficient(usize),
    /// One of the physical parameters ([`crate::physical::PARAMS`] name).
    Physical(String),
    /// An engine parameter: `xi`, `wn` or `beta_limit_deg`.
    Engine(String),
}

/// How a deviation is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Distribution {
    /// Uniform in `[low, high]`.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// Normal, mean 0, standard deviation `sd`, truncated to `[low, high]`.
    Normal {
        /// Standard deviation.
        sd: f64,
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
}

impl Distribution {
    /// The bounds `(low, high)`.
    pub fn bounds(&self) -> (f64, f64) {
        match *self {
            Distribution::Uniform { low, high } | Distribution::Normal { low, high, .. } => {
                (low, high)
            }
        }
    }
}

/// How a deviation is applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// `nominal (1 + d)`.
    Relative,
    /// `nominal + d`.
    Absolute,
}

/// How samples are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Method {
    /// No dispersion: the nominal sample only.
    None,
    /// `cases` Monte Carlo samples besides the nominal one.
    MonteCarlo {
        /// Number of dispersed samples.
        cases: u64,
    },
    /// Every corner of the box of bounds.
    Corners,
}

/// One dispersed parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dispersion {
    /// The parameter's name as in the file.
    pub parameter: String,
    /// What it changes.
    pub target: Target,
    /// How it is drawn.
    pub distribution: Distribution,
    /// How it is applied.
    pub mode: Mode,
}

impl Dispersion {
    /// Checks one `[[dispersion]]` table (`index` is its place in the file); the error message names
    /// the key.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn from_file(
        index: usize,
        parameter: &str,
        distribution: &str,
        mode: Option<&str>,
        low: Option<f64>,
        high: Option<f64>,
        sd: Option<f64>,
    ) -> std::result::Result<Self, String> {
        let at = |s: String| format!("dispersion[{index}] (`{parameter}`): {s}");
        let target = if let Some(i) = KEYS.iter().position(|k| k.0 == parameter) {
            Target::Coefficient(i)
        } else if crate::physical::PARAMS.iter().any(|k| k.0 == parameter) {
            Target::Physical(parameter.to_string())
        } else if ["xi", "wn", "beta_limit_deg"].contains(&parameter) {
            Target::Engine(parameter.to_string())
        } else {
            return Err(format!(
                "dispersion[{index}]: unknown `parameter` = \"{parameter}\" (allowed: {}, {}, xi, wn, beta_limit_deg)",
                KEYS.map(|k| k.0).join(", "),
                crate::physical::PARAMS.map(|k| k.0).join(", ")
            ));
        };
        let mode = match mode {
            None | Some("relative") => Mode::Relative,
            Some("absolute") => Mode::Absolute,
            Some(m) => {
                return Err(at(format!(
                    "unknown `mode` = \"{m}\" (allowed: \"relative\", \"absolute\")"
                )))
            }
        };
        let (low, high) = match (low, high) {
            (Some(l), Some(h)) => (l, h),
            (None, _) => {
                return Err(at(
                    "missing key `low`: a dispersion needs its bounds `low` and `high`".into(),
                ))
            }
            (_, None) => {
                return Err(at(
                    "missing key `high`: a dispersion needs its bounds `low` and `high`".into(),
                ))
            }
        };
        if !(low.is_finite() && high.is_finite() && low < high) {
            return Err(at(format!(
                "`low` = {low}, `high` = {high}: empty range, needs finite low < high"
            )));
        }
        if mode == Mode::Relative && low <= -1.0 {
            return Err(at(format!(
                "`low` = {low}: a relative deviation must be > -1 (the value is nominal (1 + d))"
            )));
        }
        let distribution = match distribution {
            "uniform" => {
                if sd.is_some() {
                    return Err(at("`sd` belongs to distribution \"normal\"".into()));
                }
                Distribution::Uniform { low, high }
            }
            "normal" => match sd {
                Some(sd) if sd.is_finite() && sd > 0.0 => {
                    // Rejection needs the bounds to hold a fair share of the distribution.
                    if low > 3.0 * sd || high < -3.0 * sd {
                        return Err(at(format!(
                            "bounds [{low}, {high}] lie beyond 3 sd = {} of the mean 0",
                            3.0 * sd
                        )));
                    }
                    Distribution::Normal { sd, low, high }
                }
                Some(sd) => return Err(at(format!("`sd` = {sd}: must be a finite number > 0"))),
                None => return Err(at("missing key `sd` for distribution \"normal\"".into())),
            },
            d => {
                return Err(at(format!(
                    "unknown `distribution` = \"{d}\" (allowed: \"uniform\", \"normal\")"
                )))
            }
        };
        Ok(Dispersion {
            parameter: parameter.to_string(),
            target,
            distribution,
            mode,
        })
    }

    /// The value of the parameter with deviation `d` from `nominal`.
    pub fn apply(&self, nominal: f64, d: f64) -> f64 {
        match self.mode {
            Mode::Relative => nominal * (1.0 + d),
            Mode::Absolute => nominal + d,
        }
    }
}

/// SplitMix64's finaliser.
fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number in `[0, 1)` from `(seed, sample, parameter, draw)` alone.
pub fn uniform(seed: u64, sample: u64, parameter: u64, draw: u64) -> f64 {
    let h = mix64(mix64(mix64(mix64(seed) ^ sample) ^ parameter) ^ draw);
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The deviations of sample `sample` (0 = nominal: all zero), one per dispersion.
///
/// # Errors
///
/// A truncated normal that needed more than [`MAX_DRAWS`] draws.
pub fn deviations(
    dispersions: &[Dispersion],
    method: Method,
    seed: u64,
    sample: u64,
) -> Result<Vec<f64>> {
    if sample == 0 {
        return Ok(vec![0.0; dispersions.len()]);
    }
    dispersions
        .iter()
        .enumerate()
        .map(|(p, d)| match method {
            Method::None => Ok(0.0),
            Method::Corners => {
                let (low, high) = d.distribution.bounds();
                Ok(if (sample - 1) >> p & 1 == 1 {
                    high
                } else {
                    low
                })
            }
            Method::MonteCarlo { .. } => draw(d, seed, sample, p as u64),
        })
        .collect()
}

fn draw(d: &Dispersion, seed: u64, sample: u64, p: u64) -> Result<f64> {
    match d.distribution {
        Distribution::Uniform { low, high } => {
            let u = uniform(seed, sample, p, 0);
            Ok((low + (high - low) * u).min(high))
        }
        Distribution::Normal { sd, low, high } => {
            for k in 0..MAX_DRAWS {
                let u1 = 1.0 - uniform(seed, sample, p, 2 * k); // (0, 1]
                let u2 = uniform(seed, sample, p, 2 * k + 1);
                let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                let x = sd * z;
                if (low..=high).contains(&x) {
                    return Ok(x);
                }
            }
            Err(Error::NoConvergence {
                solver: "truncated normal sampling",
                detail: format!(
                    "dispersion `{}`: no draw in [{low}, {high}] after {MAX_DRAWS} tries",
                    d.parameter
                ),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_draws_fill_the_unit_interval_evenly() {
        // 10^5 draws: every tenth of [0, 1) holds 10 % within 4 standard errors (0.38 %).
        let n = 100_000u64;
        let mut bins = [0u64; 10];
        for s in 0..n {
            let u = uniform(7, s, 3, 0);
            assert!((0.0..1.0).contains(&u));
            bins[(u * 10.0) as usize] += 1;
        }
        for b in bins {
            let f = b as f64 / n as f64;
            assert!((f - 0.1).abs() < 0.0038, "{bins:?}");
        }
    }

    #[test]
    fn normal_draws_have_the_asked_spread() {
        let d = Dispersion::from_file(0, "xi", "normal", None, Some(-0.5), Some(0.5), Some(0.1))
            .unwrap();
        let n = 20_000u64;
        let xs: Vec<f64> = (1..=n).map(|s| draw(&d, 11, s, 0).unwrap()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        // Standard error of the mean 7e-4, of the sd about 5e-4.
        assert!(mean.abs() < 3e-3, "{mean}");
        assert!((var.sqrt() - 0.1).abs() < 3e-3, "{}", var.sqrt());
    }
}
