//! Waveforms: integration of the closed form from a stop, sampled steady states and the paper's
//! figure 4.

use super::*;

/// Event-exact integration in closed form: leave `stop` at rest at time `tau_start` and follow the
/// engine for `periods` forcing periods. Returns every switching time (unwrapped `tau`, not reduced
/// modulo 1). This is the event-to-event map of the module docs iterated; it is used to check
/// periodicity and attraction, and to follow transients. Errors on chattering (more than
/// 48 contacts in a period).
pub fn integrate_from_stop(
    p: &EngineParams,
    stop: Stop,
    tau_start: f64,
    periods: f64,
) -> Result<Vec<Event>> {
    p.validate()?;
    crate::error::require_finite("tau-start", tau_start)?;
    require_positive("periods", periods)?;
    let d = Dyn::new(p);
    let t_end = (tau_start + periods) * TAU;
    let (mut t, mut side) = (tau_start * TAU, stop);
    let mut out = Vec::new();
    let max = MAX_CHAIN * (periods.ceil() as usize + 1);
    while out.len() < max {
        let f = d.depart(t, side);
        let Some((tc, sc, _)) = d.next_contact(&f, side, t_end)? else {
            return Ok(out);
        };
        match d.release_after(tc, sc) {
            Some(r) => {
                out.push(Event {
                    tau: tc / TAU,
                    stop: sc,
                    kind: EventKind::Arrive,
                });
                if r > t_end {
                    return Ok(out);
                }
                out.push(Event {
                    tau: r / TAU,
                    stop: sc,
                    kind: EventKind::Release,
                });
                t = r;
            }
            None => {
                out.push(Event {
                    tau: tc / TAU,
                    stop: sc,
                    kind: EventKind::Touch,
                });
                t = tc;
            }
        }
        side = sc;
    }
    Err(Error::NoConvergence {
        solver: "impact chain",
        detail: format!("more than {MAX_CHAIN} contacts per period (chattering)"),
    })
}

/// One panel of the paper's figure 4: `delta(tau)` over one period with its switching times.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WaveformPanel {
    /// Parameters of the panel.
    pub params: EngineParams,
    /// Kind of steady state shown (the default, attracting one).
    pub mode: SteadyKind,
    /// Branch label.
    pub branch: BranchLabel,
    /// `(tau, delta)` samples at `tau = k/n`.
    pub samples: Vec<(f64, f64)>,
    /// Switching times.
    pub events: Vec<Event>,
    /// The paper's `tau_1..tau_4` where they apply.
    pub paper_times: Option<[f64; 4]>,
}

/// Waveform of the default steady state at `p`, sampled at `n` points (figure 4 style).
pub fn waveform(p: &EngineParams, n: usize) -> Result<WaveformPanel> {
    let st = steady_state(p)?;
    Ok(waveform_of(&st, n))
}

/// Waveform of a given steady state, sampled at `n` points.
fn waveform_of(st: &SteadyState, n: usize) -> WaveformPanel {
    WaveformPanel {
        params: st.params,
        mode: st.mode,
        branch: st.branch,
        samples: st.sample(n.max(2)),
        events: st.events.clone(),
        paper_times: st.paper_times(),
    }
}

/// The three panels of figure 4: `(xi, Omega, sigma)` = (0.4, 1.2, 2) dwell, (0.2, 0.6, 1) and
/// (0.2, 1.0, 0.5), the cusped (touching) response; `n` samples each.
pub fn figure4(n: usize) -> Result<Vec<WaveformPanel>> {
    [(0.4, 1.2, 2.0), (0.2, 0.6, 1.0), (0.2, 1.0, 0.5)]
        .iter()
        .map(|&(xi, om, sg)| waveform(&EngineParams::new(xi, om, sg)?, n))
        .collect()
}
