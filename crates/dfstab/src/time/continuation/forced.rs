//! The engine alone, forced (non-autonomous: the period is the forcing's).

#![allow(clippy::float_cmp)]

use super::palc::{correct, make, tests_of, trace, trace_from, Eval, OnBranch, Problem};
use super::*;

/// One point of a branch of periodic responses of the forced engine (see
/// [`continue_forced_engine`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ForcedPoint {
    /// The command amplitude ratio `sigma = beta0 / beta_l` (the continuation parameter).
    pub sigma: f64,
    /// The forcing phase `tau_s` (periods) of the section: where the start motion is farthest
    /// from the stops (at a step end of its first period), the same for the whole branch.
    pub phase: f64,
    /// The state `[x, dx/dtau]` at `tau = tau_s`, `x = beta / beta_l = sigma delta`.
    pub state: [f64; 2],
    /// Forcing periods per period of the orbit (1; 2 on a period-doubled branch).
    pub periods: usize,
    /// The state at `tau = tau_s + 1/2`.
    pub half_state: [f64; 2],
    /// Both Floquet multipliers (eigenvalues of the one-period map's Jacobian), largest modulus
    /// first.
    pub multipliers: Vec<Multiplier>,
    /// Largest modulus of the multipliers.
    pub spectral_radius: f64,
    /// Stable or unstable, from the multipliers.
    pub stability: OrbitStability,
    /// Events (touches, impacts, releases) in one period.
    pub events: usize,
    /// Whether `x(tau + 1/2) = -x(tau)` (to 1e-7).
    pub symmetric: bool,
    /// The `sigma` component of the unit tangent (scaled coordinates); its sign change is a fold.
    pub tangent_gain: f64,
}

impl OnBranch for ForcedPoint {
    fn gain(&self) -> f64 {
        self.sigma
    }
    fn set_gain(&mut self, g: f64) {
        self.sigma = g;
    }
    fn events(&self) -> usize {
        self.events
    }
    fn symmetric(&self) -> bool {
        self.symmetric
    }
    fn flip_tangent(&mut self) {
        self.tangent_gain = -self.tangent_gain;
    }
}

/// The forced engine in the units of [`ForcedPoint`]: `x'' + 2 xi (2 pi / Omega) x' +
/// (2 pi / Omega)^2 x = (2 pi / Omega)^2 sigma sin(2 pi tau)`, `|x| <= 1` (eqs. (A6)-(A8) times
/// `sigma`, so that the stops stay at `+-1` and `sigma` enters the forcing only).
pub(super) struct Forced<'a> {
    xi: f64,
    omega_ratio: f64,
    s: &'a ContinuationSettings,
    hs: HybridSettings,
    /// Scales of `x` and `dx/dtau`.
    r: [f64; 2],
    rp: f64,
    /// `exp(A)`, the exact one-period map's matrix of the free engine.
    phi: DMatrix<f64>,
    /// The forcing phase `tau_s` of the stroboscopic section.
    phase: f64,
    /// Forcing periods per map (1; 2 on a period-doubled branch).
    periods: usize,
}

/// One period of the forced engine from `y`.
pub(super) struct ForcedRun {
    y: [f64; 2],
    end: [f64; 2],
    half: [f64; 2],
    events: usize,
}

/// The free engine's matrix over one forcing period in `tau`: `x'' + 2 xi wn x' + wn^2 x = 0`,
/// `wn = 2 pi / Omega`.
pub(super) fn free_matrix(xi: f64, omega_ratio: f64) -> DMatrix<f64> {
    let wn = TAU / omega_ratio;
    DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * xi * wn])
}

impl<'a> Forced<'a> {
    /// The one-period problem of the free engine at `(xi, Omega)`, with the amplitude scale `rp`
    /// and the section at forcing phase `phase`.
    fn new(
        xi: f64,
        omega_ratio: f64,
        settings: &'a ContinuationSettings,
        rp: f64,
        phase: f64,
    ) -> Self {
        let mut hs = HybridSettings::default();
        hs.ode.tolerances = settings.orbit.tolerances;
        hs.ode.h_max = 1.0 / 16.0;
        Forced {
            xi,
            omega_ratio,
            s: settings,
            hs,
            r: [1.0, TAU],
            rp,
            phi: free_matrix(xi, omega_ratio).exp(),
            phase,
            periods: 1,
        }
    }

    fn engine(&self, sigma: f64) -> SinusoidalEngine {
        SinusoidalEngine {
            wn: TAU / self.omega_ratio,
            xi: self.xi,
            beta_limit: 1.0,
            beta0: sigma,
            omega: TAU,
        }
    }

    fn period(&self, sigma: f64, y: [f64; 2]) -> Result<ForcedRun> {
        self.period_observed(sigma, y, |_, _| {})
    }

    /// One period from `y` at the section phase; `obs(tau, state)` sees the state at the end of
    /// every step (`tau` from the section).
    fn period_observed(
        &self,
        sigma: f64,
        y: [f64; 2],
        mut obs: impl FnMut(f64, [f64; 2]),
    ) -> Result<ForcedRun> {
        let sys = self.engine(sigma);
        let t0 = self.phase;
        let mut d = HybridDriver::new(&sys, t0, y, self.hs)?;
        let mut half = None;
        let t1 = t0 + self.periods as f64;
        d.run(t1, |piece| {
            if half.is_none() && piece.t0 <= t0 + 0.5 && t0 + 0.5 <= piece.t1 {
                half = Some(piece.step.eval(t0 + 0.5));
            }
            obs(piece.t1 - t0, piece.step.eval(piece.t1));
            Control::Continue
        })?;
        let end = d.state();
        if !(end.iter().all(|x| x.is_finite()) && (d.t() - t1).abs() <= 1e-12) {
            return Err(Error::NoConvergence {
                solver: "forced engine period map",
                detail: format!("the period from {y:?} did not end one period later"),
            });
        }
        Ok(ForcedRun {
            y,
            end,
            half: half.unwrap_or(end),
            events: d.events().len(),
        })
    }
}

impl Problem for Forced<'_> {
    type Data = ForcedRun;
    type Point = ForcedPoint;

    fn settings(&self) -> &ContinuationSettings {
        self.s
    }
    fn k(&self) -> usize {
        2
    }
    fn rp(&self) -> f64 {
        self.rp
    }

    /// `F = (P(y) - y) / r`. For a period without events the map is affine,
    /// `P = exp(A) y + sigma b`, so `D_y P = exp(A)` and `D_sigma P = (P - exp(A) y) / sigma`
    /// exactly (finite differences there would cross the grazing of an orbit just inside the
    /// stops). Otherwise `D_y F` by central differences (step `fd_step` scaled; the engine on a
    /// stop is perturbed inward only) and `D_sigma F` by a forward difference.
    fn eval(&self, z: &DVector<f64>) -> Result<Eval<ForcedRun>> {
        let sigma = z[2] * self.rp;
        let mut y = [z[0] * self.r[0], z[1] * self.r[1]];
        if y[0].abs() > 1.0 {
            return Err(Error::Numerical {
                what: "forced engine continuation",
                detail: format!("x = {} beyond the stops", y[0]),
            });
        }
        if y[0].abs() == 1.0 && y[0] * y[1] > 0.0 {
            y[1] = 0.0;
        }
        let run = self.period(sigma, y)?;
        let mut jf = DMatrix::zeros(2, 3);
        let f = DVector::from_fn(2, |i, _| (run.end[i] - y[i]) / self.r[i]);
        if run.events == 0 {
            let py = &self.phi * DVector::from_column_slice(&y);
            for i in 0..2 {
                for j in 0..2 {
                    jf[(i, j)] =
                        self.phi[(i, j)] * self.r[j] / self.r[i] - if i == j { 1.0 } else { 0.0 };
                }
                jf[(i, 2)] = (run.end[i] - py[i]) / sigma * self.rp / self.r[i];
            }
            let resid = f.amax();
            return Ok(Eval {
                f,
                jf,
                resid,
                data: run,
            });
        }
        for j in 0..2 {
            let h = self.s.orbit.fd_step * self.r[j];
            let (mut a, mut b) = (y, y);
            a[j] += h;
            b[j] -= h;
            let (pa, pb, den) = if a[0].abs() > 1.0 {
                (run.end, self.period(sigma, b)?.end, h)
            } else if b[0].abs() > 1.0 {
                (self.period(sigma, a)?.end, run.end, h)
            } else {
                (
                    self.period(sigma, a)?.end,
                    self.period(sigma, b)?.end,
                    2.0 * h,
                )
            };
            for i in 0..2 {
                jf[(i, j)] =
                    (pa[i] - pb[i]) / den * self.r[j] / self.r[i] - if i == j { 1.0 } else { 0.0 };
            }
        }
        let hp = self.s.gain_step * sigma.abs().max(1.0);
        let e2 = self.period(sigma + hp, y)?.end;
        for i in 0..2 {
            jf[(i, 2)] = (e2[i] - run.end[i]) / hp * self.rp / self.r[i];
        }
        let resid = f.amax();
        Ok(Eval {
            f,
            jf,
            resid,
            data: run,
        })
    }

    fn record(
        &self,
        z: &DVector<f64>,
        ev: &Eval<ForcedRun>,
        tau: &DVector<f64>,
    ) -> Result<(ForcedPoint, [f64; 3], [usize; 3])> {
        use num_complex::Complex64 as C;
        let dp = |i: usize, j: usize| {
            (ev.jf[(i, j)] + if i == j { 1.0 } else { 0.0 }) * self.r[i] / self.r[j]
        };
        // Eigenvalues of the 2x2 DP.
        let tr = dp(0, 0) + dp(1, 1);
        let det = dp(0, 0) * dp(1, 1) - dp(0, 1) * dp(1, 0);
        let disc = C::new(0.25 * tr * tr - det, 0.0).sqrt();
        let mut multipliers: Vec<Multiplier> = [0.5 * tr + disc, 0.5 * tr - disc]
            .iter()
            .map(|m| Multiplier {
                re: m.re,
                im: m.im,
                abs: m.norm(),
            })
            .collect();
        multipliers.sort_by(|a, b| b.abs.total_cmp(&a.abs));
        if !multipliers.iter().all(|m| m.abs.is_finite()) {
            return Err(Error::Numerical {
                what: "forced engine continuation",
                detail: "multipliers not finite".into(),
            });
        }
        let spectral_radius = multipliers[0].abs;
        let run = &ev.data;
        let sym = (0..2).fold(0.0f64, |m, i| {
            m.max((run.half[i] + run.y[i]).abs() / self.r[i])
        });
        let (tests, config) = tests_of(&multipliers);
        Ok((
            ForcedPoint {
                sigma: z[2] * self.rp,
                phase: self.phase,
                periods: self.periods,
                state: run.y,
                half_state: run.half,
                multipliers,
                spectral_radius,
                stability: if spectral_radius < 1.0 {
                    OrbitStability::Stable
                } else {
                    OrbitStability::Unstable
                },
                events: run.events,
                symmetric: sym <= 1e-7,
                tangent_gain: tau[2],
            },
            tests,
            config,
        ))
    }

    fn equilibrium(&self, _p: &ForcedPoint) -> bool {
        false
    }
    fn returns(&self) -> usize {
        self.periods
    }
}

/// Continues the periodic response of the engine alone under `beta_c = sigma beta_l
/// sin(2 pi tau)` (eqs. (A1)-(A8)) in `sigma`, from the state `start = [x, dx/dtau]` at `tau = 0`
/// (`x = beta / beta_l`) at `sigma0`, towards increasing `sigma` if `direction > 0`, within the
/// gain interval of `settings` (in `sigma`). The period is the forcing's, so the map is the
/// one-period (stroboscopic) map; its Jacobian is taken by central differences (a 2x2 problem).
/// The same predictor, corrector, step control and bifurcation tests as [`continue_orbit`]; the
/// Appendix A closed form of [`crate::actuator`] is the oracle of the tests (the two folds of the
/// jump band).
///
/// # Errors
///
/// Bad parameters or settings ([`Error::InvalidParameter`]); no orbit at the start
/// ([`Error::NoConvergence`]).
pub fn continue_forced_engine(
    xi: f64,
    omega_ratio: f64,
    sigma0: f64,
    start: [f64; 2],
    direction: f64,
    settings: &ContinuationSettings,
) -> Result<Continuation<ForcedPoint>> {
    settings.validate()?;
    check_direction(direction)?;
    require_positive("xi", xi)?;
    require_positive("omega_ratio", omega_ratio)?;
    require_positive("sigma0", sigma0)?;
    for (i, v) in start.iter().enumerate() {
        if !v.is_finite() {
            return Err(Error::invalid(
                format!("start[{i}]"),
                *v,
                "must be a finite number",
            ));
        }
    }
    if start[0].abs() > 1.0 {
        return Err(Error::invalid(
            "start[0]",
            start[0],
            "must satisfy |beta / beta_l| <= 1",
        ));
    }
    let pr = Forced::new(xi, omega_ratio, settings, sigma0.abs().max(1.0), 0.0);
    // The section where the start motion is farthest from the stops (the map is not smooth
    // where a contact crosses the section), with the state there.
    let (mut best, mut phase, mut y0) = (f64::INFINITY, 0.0, start);
    pr.period_observed(sigma0, start, |tau, y| {
        if y[0].abs() < best && tau < 1.0 {
            (best, phase, y0) = (y[0].abs(), tau, y);
        }
    })?;
    let pr = Forced { phase, ..pr };
    let z0 = DVector::from_vec(vec![y0[0] / pr.r[0], y0[1] / pr.r[1], sigma0 / pr.rp]);
    let mut e_p = DVector::zeros(3);
    e_p[2] = direction.signum();
    trace(&pr, &z0, &e_p)
}

/// The period-doubled branch born at a flip of the forced engine's branch (`flip`, a located
/// [`BifurcationKind::Flip`] point of [`continue_forced_engine`]), continued in `sigma` within the
/// gain interval of `settings`. Branch switching: the eigenvector `v` of the one-period map's
/// Jacobian for the multiplier at -1 is the direction of the new branch at the flip (it leaves
/// perpendicular to the gain, `sigma - sigma_f ~ w^2` along `w v`), so the first point is
/// corrected on the hyperplane `v^T (z - z_f) = eps` of the two-period map (`eps` 1e-3 scaled,
/// then 1e-2 and 1e-4 if that fails; the hyperplane excludes the period-one orbit at the flip),
/// and the continuation goes on from there away from the flip.
///
/// # Errors
///
/// Bad settings or a point that is not a period-one flip ([`Error::InvalidParameter`]); no
/// period-two orbit near the flip ([`Error::NoConvergence`]).
pub fn continue_period_doubled(
    xi: f64,
    omega_ratio: f64,
    flip: &ForcedPoint,
    settings: &ContinuationSettings,
) -> Result<Continuation<ForcedPoint>> {
    settings.validate()?;
    require_positive("xi", xi)?;
    require_positive("omega_ratio", omega_ratio)?;
    if flip.periods != 1 {
        return Err(Error::invalid(
            "flip.periods",
            flip.periods as f64,
            "must be 1 (a flip of a period-one branch)",
        ));
    }
    let near = flip
        .multipliers
        .iter()
        .map(|m| ((m.re + 1.0).hypot(m.im), m))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    if !near.is_some_and(|(d, m)| d <= 1e-3 && m.im == 0.0) {
        return Err(Error::invalid(
            "flip.multipliers",
            flip.spectral_radius,
            "must include a real multiplier at -1 (to 1e-3)",
        ));
    }
    let one = Forced::new(
        xi,
        omega_ratio,
        settings,
        flip.sigma.abs().max(1.0),
        flip.phase,
    );
    let zf = DVector::from_vec(vec![
        flip.state[0] / one.r[0],
        flip.state[1] / one.r[1],
        flip.sigma / one.rp,
    ]);
    // The null vector of DP + I (scaled) at the flip.
    let ev = one.eval(&zf)?;
    let m = DMatrix::from_fn(2, 2, |i, j| {
        ev.jf[(i, j)] + 2.0 * f64::from(u8::from(i == j))
    });
    let (r0, r1) = (m.row(0).norm(), m.row(1).norm());
    let row = if r0 >= r1 { m.row(0) } else { m.row(1) };
    let v = DVector::from_vec(vec![row[1], -row[0]]);
    let vn = v.norm();
    if !(vn.is_finite() && vn > 0.0) {
        return Err(Error::Numerical {
            what: "period doubling",
            detail: "no eigenvector for the multiplier -1".into(),
        });
    }
    let mut dir = DVector::zeros(3);
    dir[0] = v[0] / vn;
    dir[1] = v[1] / vn;
    let two = Forced {
        periods: 2,
        phi: (free_matrix(xi, omega_ratio) * 2.0).exp(),
        ..one
    };
    let mut last = None;
    for eps in [1e-3, 1e-2, 1e-4] {
        let zp = &zf + &dir * eps;
        match correct(&two, &zp, &dir).and_then(|(z, ev, _)| make(&two, z, ev, &dir)) {
            Ok(first) => return trace_from(&two, first),
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or(Error::NoConvergence {
        solver: "period doubling",
        detail: "no period-two orbit near the flip".into(),
    }))
}
