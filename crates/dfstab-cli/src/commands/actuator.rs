//! `dfstab actuator`: the steady-state waveforms of the engine with stops under a sinusoidal command
//! (paper Appendix A, eqs. (A9)-(A26); figure 4), every coexisting periodic steady state labelled.

use anyhow::{bail, Result};
use dfstab::actuator::{self, EngineParams, Event, SteadyKind, SteadyState};
use dfstab::labels::Attraction;

use crate::common::{self, Format};

/// Steady-state waveforms delta(tau) = beta/beta0 of the engine with stops (Appendix A; figure 4).
///
/// Lists every periodic steady state at the point (linear, touch, dwell, one-sided, ...), whether it
/// attracts (Floquet multiplier), its switching times, and delta sampled over one period.
/// tau = w t/(2 pi) is time in forcing periods; the stops are at delta = +-1/sigma. Ratios are
/// nondimensional.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Engine damping ratio xi, in (0, 1).
    #[arg(long, default_value_t = 0.4)]
    pub xi: f64,
    /// Frequency ratio Omega = w/wn (nondimensional, > 0).
    #[arg(long = "omega-ratio")]
    pub omega_ratio: f64,
    /// Amplitude ratio sigma = beta0/beta_l (nondimensional, > 0).
    #[arg(long)]
    pub sigma: f64,
    /// Samples of delta per period (2 to 1000000).
    #[arg(long, default_value_t = 512)]
    pub points: usize,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

#[derive(serde::Serialize)]
struct StateOut<'a> {
    branch: &'a dfstab::labels::BranchLabel,
    mode: SteadyKind,
    stability: Attraction,
    attracting: bool,
    paper_branch: bool,
    floquet_multiplier: f64,
    half_period_multiplier: Option<f64>,
    contacts_per_period: usize,
    events: &'a [Event],
    paper_times: Option<[f64; 4]>,
    samples: Vec<(f64, f64)>,
}

#[derive(serde::Serialize)]
struct Output<'a> {
    params: EngineParams,
    linear_amplitude: f64,
    limit: f64,
    states: Vec<StateOut<'a>>,
}

fn name<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

fn state_out(st: &SteadyState, n: usize) -> StateOut<'_> {
    StateOut {
        branch: &st.branch,
        mode: st.mode,
        stability: st.stability,
        attracting: st.attracting(),
        paper_branch: st.paper_branch,
        floquet_multiplier: st.floquet_multiplier,
        half_period_multiplier: st.half_period_multiplier,
        contacts_per_period: st.contacts_per_period,
        events: &st.events,
        paper_times: st.paper_times(),
        samples: st.sample(n),
    }
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    if !(2..=1_000_000).contains(&args.points) {
        bail!(
            "invalid parameter `points` = {}: must be in [2, 1000000]",
            args.points
        );
    }
    let p = EngineParams::new(args.xi, args.omega_ratio, args.sigma)?;
    let states = actuator::all_steady_states(&p)?;
    let out = Output {
        params: p,
        linear_amplitude: p.linear_amplitude(),
        limit: p.limit(),
        states: states.iter().map(|s| state_out(s, args.points)).collect(),
    };
    let text = match args.format {
        Format::Json => common::to_json(&out)?,
        Format::Csv => {
            let header = [
                "branch",
                "mode",
                "attracting",
                "record",
                "tau",
                "delta",
                "stop",
            ];
            let mut rows = Vec::new();
            for s in &out.states {
                let lead = |rec: &str| {
                    vec![
                        s.branch.to_string(),
                        name(&s.mode),
                        s.attracting.to_string(),
                        rec.to_string(),
                    ]
                };
                for e in s.events {
                    let mut r = lead(&name(&e.kind));
                    let delta = e.stop.sign() * p.limit();
                    r.extend([common::num(e.tau), common::num(delta), name(&e.stop)]);
                    rows.push(r);
                }
                for &(tau, delta) in &s.samples {
                    let mut r = lead("sample");
                    r.extend([common::num(tau), common::num(delta), String::new()]);
                    rows.push(r);
                }
            }
            common::to_csv(&header, &rows)?
        }
        Format::Table => {
            let mut t = format!(
                "xi = {}, omega-ratio = {}, sigma = {}: A = {}, stops at delta = +-{}\n\n",
                p.xi,
                p.omega_ratio,
                p.sigma,
                common::sig(p.linear_amplitude(), 6),
                common::sig(p.limit(), 6)
            );
            let header = [
                "branch",
                "mode",
                "stability",
                "paper",
                "multiplier",
                "contacts",
                "switching times (tau: stop event)",
            ];
            let rows: Vec<Vec<String>> = out
                .states
                .iter()
                .map(|s| {
                    let ev: Vec<String> = s
                        .events
                        .iter()
                        .map(|e| {
                            format!(
                                "{}: {} {}",
                                common::sig(e.tau, 6),
                                name(&e.stop),
                                name(&e.kind)
                            )
                        })
                        .collect();
                    vec![
                        s.branch.to_string(),
                        name(&s.mode),
                        name(&s.stability),
                        s.paper_branch.to_string(),
                        common::sig(s.floquet_multiplier, 6),
                        s.contacts_per_period.to_string(),
                        ev.join(", "),
                    ]
                })
                .collect();
            t.push_str(&common::to_table(&header, &rows));
            for s in &out.states {
                t.push_str(&format!("\nwaveform of branch `{}`\n", s.branch));
                let rows: Vec<Vec<String>> = s
                    .samples
                    .iter()
                    .map(|&(tau, d)| vec![common::sig(tau, 6), common::sig(d, 8)])
                    .collect();
                t.push_str(&common::to_table(&["tau", "delta"], &rows));
            }
            t
        }
    };
    common::print(&text)
}
