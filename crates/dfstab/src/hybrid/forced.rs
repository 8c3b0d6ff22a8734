//! The engine alone, forced open loop by a sinusoidal command, and the description of its settled
//! periodic response (events, harmonics, pieces).

use super::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The engine alone, forced open loop by `beta_c = beta0 sin(omega t)` (eqs. (3), (4), (7)).
///
/// State `[beta, beta']`. With `wn = 2 pi / Omega`, `beta0 = 1`, `omega = 2 pi` and
/// `beta_limit = 1 / sigma` it is the nondimensional system (A6)-(A8) in `tau`, with `delta` in place
/// of `beta`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SinusoidalEngine {
    /// Natural frequency (rad per time unit).
    pub wn: f64,
    /// Damping ratio.
    pub xi: f64,
    /// Stop angle.
    pub beta_limit: f64,
    /// Command amplitude.
    pub beta0: f64,
    /// Command frequency (rad per time unit).
    pub omega: f64,
}

impl EngineSystem<2> for SinusoidalEngine {
    const BETA: usize = 0;
    const BETA_DOT: usize = 1;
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
    fn beta_command(&self, t: f64, _y: &[f64; 2]) -> f64 {
        self.beta0 * (self.omega * t).sin()
    }
    fn other_rhs(&self, _t: f64, _y: &[f64; 2], _dy: &mut [f64; 2]) {}
}

/// One harmonic `amplitude * sin(2 pi order tau + phase)` of a periodic signal of period 1 in `tau`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Harmonic {
    /// Harmonic number (1 = fundamental).
    pub order: usize,
    /// Amplitude (>= 0).
    pub amplitude: f64,
    /// Phase in radians, in `(-pi, pi]`, with the convention `amplitude * sin(2 pi order tau + phase)`.
    pub phase: f64,
}

/// How the settled response meets the stops.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ResponseKind {
    /// The stops are never reached (the linear mode of eq. (A9)).
    NonImpacting,
    /// The stops are reached but the engine leaves at once (cusped response).
    Touching,
    /// The engine dwells on a stop at least once per period.
    Dwelling,
}

/// An event of the settled response, with its phase in the period.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OrbitEvent {
    /// Phase `tau` in `[0, 1)`.
    pub tau: f64,
    /// What happened.
    pub kind: EventKind,
    /// Which stop.
    pub stop: Stop,
    /// `|beta'|` just before a touch or an arrival (0 for a release), nondimensional.
    pub speed: f64,
}

/// Settings of [`engine_steady_state`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SteadyStateSettings {
    /// Driver settings (tolerances apply in the nondimensional units; `h_max` is capped at `1/16`,
    /// which keeps the 8-point Gauss–Legendre quadrature of the 9th harmonic exact to rounding).
    pub hybrid: HybridSettings,
    /// Required cycle-to-cycle change of the state at `tau = 0` (max of `|d delta|` and
    /// `|d delta'| / (2 pi)`).
    pub periodic_tol: f64,
    /// Plain periods integrated (at `transient_rtol`) before the search starts.
    pub warmup_periods: usize,
    /// Relative tolerance of the transient periods; the search switches to `hybrid.ode.rtol` once the
    /// cycle-to-cycle change falls below 1e-7. Set it equal to `hybrid.ode.rtol` to integrate every
    /// period at the tight tolerance.
    pub transient_rtol: f64,
    /// Largest number of periods integrated in all (transient, Newton, Jacobians, verification).
    pub max_periods: usize,
}

impl Default for SteadyStateSettings {
    fn default() -> Self {
        let mut hybrid = HybridSettings::default();
        hybrid.ode.h_max = 1.0 / 16.0;
        Self {
            hybrid,
            periodic_tol: 1e-12,
            warmup_periods: 0,
            transient_rtol: 1e-9,
            max_periods: 600,
        }
    }
}

/// The settled periodic response of the forced engine, found by integration (see
/// [`engine_steady_state`]). Phases are in the period `tau` in `[0, 1)` of the forcing `sin(2 pi tau)`.
#[derive(Debug, Clone, Serialize)]
pub struct IntegratedOrbit {
    /// Damping ratio `xi`.
    pub xi: f64,
    /// Frequency ratio `Omega = w / wn`.
    pub omega_ratio: f64,
    /// Amplitude ratio `sigma = beta0 / beta_l`.
    pub sigma: f64,
    /// Stop angle `beta_l` in radians (enters only `gamma`).
    pub beta_limit_rad: f64,
    /// State `[delta, d delta / d tau]` at `tau = 0` on the orbit.
    pub start: [f64; 2],
    /// How the response meets the stops.
    pub kind: ResponseKind,
    /// Events in one period, in phase order.
    pub events: Vec<OrbitEvent>,
    /// Mean of `delta` over the period.
    pub delta_mean: f64,
    /// Fundamental of `delta`.
    pub delta_fundamental: Harmonic,
    /// Mean of `gamma = sin(beta_l sigma delta)` (non-zero for an asymmetric orbit).
    pub gamma_mean: f64,
    /// Fundamental of `gamma`.
    pub gamma_fundamental: Harmonic,
    /// Harmonics 2 to 9 of `gamma`, in order.
    pub gamma_harmonics: Vec<Harmonic>,
    /// Cycle-to-cycle change of the state at `tau = 0` on the returned orbit (see
    /// [`SteadyStateSettings::periodic_tol`]).
    pub periodicity_residual: f64,
    /// Spectral radius of the monodromy matrix used last by the search, when there is one that
    /// describes this orbit: exact for a non-impacting orbit, `0` after a dwell, else from finite
    /// differences at (or, reused, near) the orbit. `< 1` for an attracting orbit; `None` when the
    /// search converged by plain periods without computing one.
    pub monodromy_radius: Option<f64>,
    /// Periods integrated in all.
    pub periods: usize,
    /// Accepted integration steps in all.
    pub steps: usize,
    #[serde(skip)]
    pub(super) pieces: Vec<(f64, f64, DenseStep<2>)>,
}

impl IntegratedOrbit {
    /// `delta(tau)` on the orbit (any `tau`; the orbit has period 1).
    pub fn delta_at(&self, tau: f64) -> f64 {
        let x = tau.rem_euclid(1.0);
        let i = self.pieces.partition_point(|p| p.1 < x);
        let i = i.min(self.pieces.len().saturating_sub(1));
        match self.pieces.get(i) {
            Some((_, _, st)) => st.eval_component(x, 0),
            None => self.start[0],
        }
    }

    /// `(tau, delta(tau))` at `n` equally spaced phases `tau = k / n`, `k = 0..n`.
    pub fn sample_delta(&self, n: usize) -> Vec<(f64, f64)> {
        (0..n)
            .map(|k| {
                let tau = k as f64 / n as f64;
                (tau, self.delta_at(tau))
            })
            .collect()
    }
}

/// 8-point Gauss–Legendre nodes on `[-1, 1]` (positive half) and weights: the rule of
/// [`crate::quadrature`] as a constant table (the tests check the two agree), also that of the
/// time domain's measurements ([`crate::time::measure`]).
#[allow(clippy::excessive_precision)]
pub(crate) const GL_X: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329_0,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
/// The weights of [`GL_X`].
#[allow(clippy::excessive_precision)]
pub(crate) const GL_W: [f64; 4] = [
    0.362_683_783_378_362_0,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// Number of harmonics accumulated (0..=9).
pub(super) const NH: usize = 10;

/// Running Fourier integrals of `delta` and `gamma`: `int x cos(2 pi k tau)`, `int x sin(2 pi k tau)`.
pub(super) struct Fourier {
    pub(super) dc: [f64; NH],
    pub(super) ds: [f64; NH],
    pub(super) gc: [f64; NH],
    pub(super) gs: [f64; NH],
    pub(super) gain: f64,
}

impl Fourier {
    pub(super) fn new(gain: f64) -> Self {
        Self {
            dc: [0.0; NH],
            ds: [0.0; NH],
            gc: [0.0; NH],
            gs: [0.0; NH],
            gain,
        }
    }

    pub(super) fn add_node(&mut self, tau: f64, w: f64, delta: f64) {
        let gamma = (self.gain * delta).sin();
        let (s1, c1) = (2.0 * PI * tau).sin_cos();
        let (mut s, mut c) = (0.0, 1.0);
        for k in 0..NH {
            self.dc[k] += w * delta * c;
            self.ds[k] += w * delta * s;
            self.gc[k] += w * gamma * c;
            self.gs[k] += w * gamma * s;
            let cn = c * c1 - s * s1;
            s = s * c1 + c * s1;
            c = cn;
        }
    }

    /// Gauss–Legendre over a free piece.
    pub(super) fn add_flow(&mut self, a: f64, b: f64, st: &DenseStep<2>) {
        let m = 0.5 * (a + b);
        let r = 0.5 * (b - a);
        for q in 0..4 {
            for sgn in [-1.0, 1.0] {
                let tau = m + sgn * r * GL_X[q];
                let delta = st.eval_component(tau, 0);
                self.add_node(tau, r * GL_W[q], delta);
            }
        }
    }

    /// Exact integrals over a dwell piece (constant `delta`).
    pub(super) fn add_const(&mut self, a: f64, b: f64, delta: f64) {
        let gamma = (self.gain * delta).sin();
        self.dc[0] += delta * (b - a);
        self.gc[0] += gamma * (b - a);
        for k in 1..NH {
            let wk = 2.0 * PI * k as f64;
            let (sa, ca) = (wk * a).sin_cos();
            let (sb, cb) = (wk * b).sin_cos();
            let ic = (sb - sa) / wk;
            let is = (ca - cb) / wk;
            self.dc[k] += delta * ic;
            self.ds[k] += delta * is;
            self.gc[k] += gamma * ic;
            self.gs[k] += gamma * is;
        }
    }
}

pub(super) fn harmonic(order: usize, c: f64, s: f64) -> Harmonic {
    // x = 2 s sin + 2 c cos = amp sin(. + phase).
    let (b, a) = (2.0 * s, 2.0 * c);
    Harmonic {
        order,
        amplitude: a.hypot(b),
        phase: a.atan2(b),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table is the 8-point rule of the one generator ([`crate::quadrature`], where its
    /// exactness to degree 15 is tested), to a few units in the last place (the generator's
    /// weights carry the round-off of its last Newton step).
    #[test]
    fn the_8_point_table_is_the_generators_rule() {
        let (x, w) = crate::quadrature::gauss_legendre(8).unwrap();
        for q in 0..4 {
            assert!(
                (GL_X[q] - x[4 + q]).abs() < 2e-16,
                "node {q}: {} vs {}",
                GL_X[q],
                x[4 + q]
            );
            assert!(
                (GL_W[q] - w[4 + q]).abs() < 1e-15,
                "weight {q}: {} vs {}",
                GL_W[q],
                w[4 + q]
            );
        }
    }

    #[test]
    fn dwell_integrals_match_quadrature_of_a_constant() {
        let mut a = Fourier::new(0.7);
        let mut b = Fourier::new(0.7);
        a.add_const(0.13, 0.41, 0.8);
        // Quadrature on many small pieces of the same constant.
        let n = 200;
        for i in 0..n {
            let t0 = 0.13 + 0.28 * i as f64 / n as f64;
            let t1 = 0.13 + 0.28 * (i + 1) as f64 / n as f64;
            let m = 0.5 * (t0 + t1);
            let r = 0.5 * (t1 - t0);
            for q in 0..4 {
                for sgn in [-1.0, 1.0] {
                    b.add_node(m + sgn * r * GL_X[q], r * GL_W[q], 0.8);
                }
            }
        }
        for k in 0..NH {
            assert!((a.dc[k] - b.dc[k]).abs() < 1e-14, "k {k}");
            assert!((a.ds[k] - b.ds[k]).abs() < 1e-14, "k {k}");
            assert!((a.gs[k] - b.gs[k]).abs() < 1e-14, "k {k}");
        }
    }
}
