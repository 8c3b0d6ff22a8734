//! The engine as a harmonic-balance nonlinearity ([`crate::nonlinearity::Nonlinearity`]),
//! dimensioned by `wn`, with the branch choice of harmonic balance.

use super::*;

/// Where the default engine branch is the linear response with `sigma A` at least this (`A` the
/// engine's linear amplitude ratio, grazing at `sigma A = 1`), [`EngineDf`] also looks for the
/// attracting impacting steady states that coexist with it in the jump band.
pub const JUMP_SCAN: f64 = 0.85;

/// The paper's nonlinearity: the control engine with stops followed by `gamma = sin(beta)`
/// ([`crate::describing`], eqs. (7)-(17)), dimensioned by `wn` (`Omega = w/wn`, eq. (10)).
///
/// With `every_branch = false` (the default of [`EngineDf::new`]) the default, attracting steady
/// state of [`crate::describing::describing_function`] is used (about 4 us a value), and, where that
/// is the linear response with `sigma A >= JUMP_SCAN` ([`JUMP_SCAN`]), also the attracting dwell and
/// single-touch states that coexist with it in the jump band ([`crate::actuator::impacting_attractors`],
/// a few microseconds more); with `true`
/// every coexisting steady state ([`crate::describing::all_branches`], about 0.3 ms a value) is a
/// branch, attracting ones first, mirror images (equal `N`) listed once. Where the engine has no
/// period-one steady state (thin windows next to grazing; the actuator reports
/// [`Error::NoConvergence`]) there is no describing function and no branch: continuation ends there
/// with [`crate::balance::BranchEnd::BranchLost`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineDf {
    /// Engine damping ratio, in (0, 1).
    pub xi: f64,
    /// Engine natural frequency, rad/s.
    pub wn: f64,
    /// Stop angle `beta_l`, degrees in (0, 90] (default 90).
    pub beta_limit_deg: f64,
    /// Use every coexisting steady state, not only the default one.
    pub every_branch: bool,
    /// What the engine drives: `gamma = sin(beta)` (the paper's, [`EngineDf::new`]) or `beta`
    /// itself ([`EngineDf::with_coupling`]; then `N` is the fundamental of `beta` over `beta0`,
    /// [`fundamental_of_beta`], on the same steady states and branches).
    pub coupling: crate::nonlinearity::Coupling,
}

/// The parameters the engine's describing function takes: `0 < xi < 1` (the closed form of
/// Appendix A is for an underdamped engine) and `0 < wn <= `[`crate::limits::MAX_ENGINE_WN`] rad/s
/// (the searches reach `w = 0.05` rad/s and the steady states are enumerated for `w/wn >= 1e-3`).
/// The engine element itself takes more ([`crate::nonlinearity::Element::validate`]), and so does
/// the describing function alone ([`EngineDf::new`]: `wn > 0`, with the quasi-static limit below
/// the enumeration floor); every analysis that searches for cycles with it refuses the rest through
/// this check ([`crate::feedback::ElementDf::new`], studies, the CLI's paper flags).
///
/// # Errors
///
/// [`crate::Error::InvalidParameter`] naming `xi` or `wn`.
pub fn check_domain(xi: f64, wn: f64) -> Result<()> {
    crate::error::require_open("xi", xi, 0.0, 1.0)?;
    check_wn(wn)
}

/// The natural-frequency half of [`check_domain`]: `0 < wn <=`
/// [`crate::limits::MAX_ENGINE_WN`] rad/s.
///
/// # Errors
///
/// [`crate::error::Error::InvalidParameter`] naming `wn`.
pub fn check_wn(wn: f64) -> Result<()> {
    if !(wn > 0.0 && wn <= crate::limits::MAX_ENGINE_WN) {
        return Err(crate::error::Error::invalid(
            "wn",
            wn,
            format!(
                "must be in (0, {}] rad/s for the engine's describing function (see dfstab::limits)",
                crate::limits::MAX_ENGINE_WN
            ),
        ));
    }
    Ok(())
}

impl EngineDf {
    /// The default-branch engine describing function; checks the parameters (`0 < xi < 1`,
    /// `wn > 0`; the searches built on it take less: [`check_domain`]).
    pub fn new(xi: f64, wn: f64, beta_limit_deg: f64) -> Result<Self> {
        crate::error::require_open("xi", xi, 0.0, 1.0)?;
        require_positive("wn", wn)?;
        crate::error::require_open_closed("beta-limit", beta_limit_deg, 0.0, 90.0)?;
        Ok(EngineDf {
            xi,
            wn,
            beta_limit_deg,
            every_branch: false,
            coupling: crate::nonlinearity::Coupling::Sine,
        })
    }
    /// The same with another coupling.
    pub fn with_coupling(self, coupling: crate::nonlinearity::Coupling) -> Self {
        EngineDf { coupling, ..self }
    }

    /// [`Nonlinearity::branches`] with the identity coupling: the steady states and their order
    /// are those of the sine coupling's branches (the default state, with the attracting impacting
    /// states of the jump band; or every state, attracting paper branch first, equal `N` once),
    /// and `N = fundamental_of_beta / beta0`.
    pub(super) fn identity_branches(&self, sigma: f64, w: f64) -> Result<Vec<DfPoint>> {
        use crate::actuator::{
            all_steady_states, impacting_attractors, steady_state, EngineParams,
        };
        let bl = self.beta_limit_deg.to_radians();
        let p = EngineParams::new(self.xi, w / self.wn, sigma)?;
        let to = |st: &crate::actuator::SteadyState| DfPoint {
            n: fundamental_of_beta(st, bl, Quadrature::default()) / (sigma * bl),
            branch: st.branch,
            attracting: st.attracting(),
        };
        let states = if self.every_branch {
            let mut all = all_steady_states(&p)?;
            all.sort_by_key(|d| (!(d.attracting() && d.paper_branch), !d.attracting()));
            all
        } else {
            match steady_state(&p) {
                Ok(st) => {
                    let jump =
                        st.mode == SteadyKind::Linear && sigma * p.linear_amplitude() >= JUMP_SCAN;
                    let mut v = vec![st];
                    if jump {
                        v.extend(
                            impacting_attractors(&p)?
                                .into_iter()
                                .filter(|s| s.attracting()),
                        );
                    }
                    v
                }
                Err(Error::NoConvergence {
                    solver: "actuator steady state",
                    ..
                }) => Vec::new(),
                Err(e) => return Err(e),
            }
        };
        let mut out: Vec<DfPoint> = Vec::with_capacity(states.len());
        for st in &states {
            let d = to(st);
            if !out
                .iter()
                .any(|o| (o.n - d.n).norm() <= 1e-12 * d.n.norm().max(1e-300))
            {
                out.push(d);
            }
        }
        Ok(out)
    }
    /// The same with every coexisting branch.
    pub fn with_every_branch(self) -> Self {
        EngineDf {
            every_branch: true,
            ..self
        }
    }
    pub(super) fn state(
        &self,
        sigma: f64,
        w: f64,
        branch: &crate::labels::BranchLabel,
    ) -> Result<Option<crate::actuator::SteadyState>> {
        use crate::actuator::{all_steady_states, steady_state, EngineParams};
        let p = EngineParams::new(self.xi, w / self.wn, sigma)?;
        let default = if self.every_branch {
            None
        } else {
            Some(steady_state(&p)?)
        };
        match default {
            Some(st) if st.branch == *branch => Ok(Some(st)),
            // the default mode's other branches are the jump band's attractors (cheap searches,
            // any damping)
            Some(_) => Ok(crate::actuator::impacting_attractors(&p)?
                .into_iter()
                .find(|s| s.branch == *branch)),
            None => Ok(all_steady_states(&p)?
                .into_iter()
                .find(|s| s.branch == *branch)),
        }
    }
}

/// `N` rebuilt from `|N|` and its phase in degrees, as harmonic balance has always received the
/// engine's value (the closed form's table rows stored it so before [`DfPoint`] held `N` itself).
///
/// The change is a perturbation of `N` by about one unit in the last place, but the paper's
/// boundaries and checkpoints are not that robust: with `N` passed directly, the continuation of
/// one figure-12 curve (`xi = 0.4, a0 = 30, wn = 3`) takes another path (one branch of 125
/// points instead of a lost branch of 75 and a restart), the stability of a few points next to
/// the linear crossings, where `sigma -> 0` and the Loeb determinant is round-off, flips between
/// `stable`, `unstable` and `indeterminate`, and the checkpoints' finite-difference Floquet
/// multipliers move by up to 2e-4 (measured; `hazards.md`). So the report's digest
/// (`dfstab-cli/tests/regression.rs`) is kept by keeping this path.
pub(super) fn via_polar_degrees(v: DfPoint) -> DfPoint {
    DfPoint {
        n: Complex64::from_polar(v.n_mag(), v.n_phase_deg().to_radians()),
        ..v
    }
}

impl Nonlinearity for EngineDf {
    fn branches(&self, sigma: f64, w: f64) -> Result<Vec<DfPoint>> {
        use crate::actuator::{impacting_attractors, EngineParams};
        if self.coupling == crate::nonlinearity::Coupling::Identity {
            return self.identity_branches(sigma, w);
        }
        use crate::describing::{all_branches, describing_function, of_state};
        let om = w / self.wn;
        let to = |d: crate::describing::DescribingFunction| via_polar_degrees(d.value);
        if !self.every_branch {
            return match describing_function(self.xi, om, sigma, self.beta_limit_deg) {
                Ok(d) => {
                    let first = to(d);
                    // Below `MIN_ENUMERATION_OMEGA` the jump scan is refused for its cost; there
                    // an impacting attractor can coexist with the linear response only within
                    // O(Omega) of grazing (see `crate::quasistatic`).
                    if first.branch
                        != crate::labels::BranchLabel::of(crate::labels::BranchKind::Linear)
                        || om < crate::actuator::MIN_ENUMERATION_OMEGA
                        || sigma * EngineParams::new(self.xi, om, sigma)?.linear_amplitude()
                            < JUMP_SCAN
                    {
                        return Ok(vec![first]);
                    }
                    // Close below grazing the linear response may coexist with an attracting
                    // impacting one (the jump band): those are branches too.
                    let mut out = vec![first];
                    let ep = EngineParams::new(self.xi, om, sigma)?;
                    for st in impacting_attractors(&ep)? {
                        let p = to(of_state(&st, self.beta_limit_deg)?);
                        if p.attracting
                            && !out
                                .iter()
                                .any(|o| (o.n - p.n).norm() <= 1e-12 * p.n.norm().max(1e-300))
                        {
                            out.push(p);
                        }
                    }
                    Ok(out)
                }
                // No period-one steady state (thin windows next to grazing where the response has a
                // longer period): the describing function does not exist there, which is "no branch".
                Err(Error::NoConvergence {
                    solver: "actuator steady state",
                    ..
                }) => Ok(Vec::new()),
                Err(e) => Err(e),
            };
        }
        let mut all = all_branches(self.xi, om, sigma, self.beta_limit_deg)?;
        all.sort_by_key(|d| (!(d.value.attracting && d.paper_branch), !d.value.attracting));
        let mut out: Vec<DfPoint> = Vec::with_capacity(all.len());
        for d in all {
            let p = to(d);
            if !out
                .iter()
                .any(|o| (o.n - p.n).norm() <= 1e-12 * p.n.norm().max(1e-300))
            {
                out.push(p);
            }
        }
        Ok(out)
    }
    fn harmonics(
        &self,
        sigma: f64,
        w: f64,
        branch: &crate::labels::BranchLabel,
        k_max: usize,
    ) -> Result<Option<Vec<f64>>> {
        let p = crate::actuator::EngineParams::new(self.xi, w / self.wn, sigma)?;
        if !self.every_branch && crate::quasistatic::applies(&p) {
            return Ok((*branch == crate::quasistatic::branch_label(&p)).then_some(
                crate::quasistatic::harmonic_amplitudes(
                    &p,
                    validate_beta_limit(self.beta_limit_deg)?.to_radians(),
                    k_max.max(2),
                )?,
            ));
        }
        match self.state(sigma, w, branch) {
            Ok(Some(st)) => Ok(Some(match self.coupling {
                crate::nonlinearity::Coupling::Sine => {
                    crate::describing::harmonics(&st, self.beta_limit_deg, k_max)?.amplitudes
                }
                crate::nonlinearity::Coupling::Identity => {
                    harmonics_of_beta(&st, self.beta_limit_deg, k_max)?.amplitudes
                }
            })),
            Ok(None) | Err(Error::NoConvergence { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }
    fn beta_limit_rad(&self) -> f64 {
        self.beta_limit_deg.to_radians()
    }
}
