//! `dfstab orbit`: the exact periodic orbit of the nonlinear closed loop near a simulated motion,
//! with its Floquet multipliers (the describing function's cycle checked without the
//! approximation).

use anyhow::Context;
use dfstab::ode::Tolerances;
use dfstab::time::chain::orbit::element_amplitudes;
use dfstab::time::orbit::{orbit_after_run, LoopOrbit, OrbitSettings};
use dfstab::time::TimeLoop;

use super::time_domain::{self, Cell, LoopOutput, StartArgs};
use crate::common::{Format, LoopArgs, VehicleArg};

/// Arguments of `dfstab orbit`.
///
/// Simulates the closed loop from the given start for --t-end s (as `dfstab simulate`), then finds
/// the periodic orbit through the run's last crossing of the Poincaré section e' = 0 falling (a
/// maximum of the element's input; of beta_c for the engine) by Newton's method on the return
/// map with its exact derivative (the monodromy with saltation matrices), and reports it: the
/// fundamental amplitude of e (sigma = amplitude / beta_l for the engine), w, period, mean, events
/// per period (the engine's impacts, touches, releases and time on the stops), and the Floquet
/// multipliers with the stability they give (stable when all lie inside the unit circle). A run
/// that has not settled gives the unstable orbit it passes near: at beta_l = 90 deg, a1 = 35 the
/// symmetric orbit (multipliers 1.65, 1.20, 0.20), while the motion settles only later, on a
/// stable 25-return orbit (`dfstab attractor`).
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    lp: LoopArgs,
    #[command(flatten)]
    start: StartArgs,
    /// Simulated time of the warm-up run, s.
    #[arg(long, default_value_t = 300.0, allow_hyphen_values = true)]
    t_end: f64,
    /// Required scaled residual of the return map, P(y) - y.
    #[arg(long, default_value = "1e-9", allow_hyphen_values = true)]
    tol: f64,
    /// Relative tolerance of the integration of the return map.
    #[arg(long, default_value = "1e-11", allow_hyphen_values = true)]
    rtol: f64,
    #[command(flatten)]
    vehicle: VehicleArg,
    #[command(flatten)]
    looparg: crate::general::LoopFileArg,
    /// A pure delay between the element's input and output, seconds (as `simulate --delay`):
    /// the orbit's state then holds the history over [-delay, 0] on Chebyshev nodes, refined from
    /// 12 to 24 (`multiplier_accuracy` is the multipliers' change). Overrides a loop file's
    /// `delay`. 0 <= delay <= 1000. With --continue the branch's orbits are the delayed ones,
    /// each with its `multiplier_accuracy`.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    delay: Option<f64>,
    #[command(flatten)]
    history: crate::history_arg::HistoryArg,
    /// Continue the exact orbit in the gain (a1, or the loop file's gain) over START:STOP by
    /// pseudo-arclength from the orbit at --a1 (or the loop's gain), with its bifurcations
    /// (fold, flip, Neimark-Sacker, grazing, symmetry breaking). At every flip the period-doubled
    /// branch is switched onto and continued on the two-return map (its `returns` is 2).
    #[arg(long = "continue", value_name = "START:STOP")]
    continue_range: Option<String>,
    /// With --continue: where the branches start. `simulation`: the orbit the warm-up run settles
    /// near; `df`: every harmonic-balance limit cycle at the start gain (stable and unstable,
    /// each brought onto the section by a run from its linearised cycle to its first maximum, then
    /// Newton), one pair of branches per cycle that converges; `saddle`: every saddle cycle that
    /// `verify` finds at the start gain (threshold bisection, then the saddle between the runs
    /// either side).
    #[arg(long, value_enum, default_value_t = super::orbit_continue::From::Simulation, requires = "continue_range")]
    from: super::orbit_continue::From,
    /// With --continue: the parameter continued in. `gain`: the loop's gain (a1, or the loop
    /// file's gain); `delay`: the loop's delay, s (the loop needs one: --delay or the loop
    /// file's), START:STOP then a delay range within [0, 1000] containing the delay.
    #[arg(long = "in", value_enum, default_value_t = super::orbit_continue::In::Gain, requires = "continue_range")]
    parameter: super::orbit_continue::In,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// The fields of every orbit, in the order of the CSV and table columns (after `gain`).
pub const FIELDS: [&str; 15] = [
    "stability",
    "spectral_radius",
    "multipliers",
    "amplitude",
    "peak",
    "w",
    "period",
    "bias",
    "output_amplitude",
    "output_phase",
    "events",
    "residual",
    "iterations",
    "map_evaluations",
    "amplitudes",
];

/// The CSV and table header of a loop's orbits.
pub fn header(tl: &TimeLoop) -> Vec<&'static str> {
    let mut h = vec!["gain"];
    h.extend(FIELDS);
    if tl.beta_limit().is_some() {
        h.extend(time_domain::ENGINE_FIELDS);
    }
    if tl.vehicle.is_some() {
        h.push("theta_amp_deg");
    }
    if tl.delay.is_some() {
        h.push("multiplier_accuracy");
    }
    h
}

/// One orbit's row: `gain`, then the fields of [`header`]; `amplitudes` is every element's
/// input amplitude ([`element_amplitudes`]).
pub fn cells(k: f64, o: &LoopOrbit, amplitudes: &[f64]) -> Vec<Cell> {
    let mut v = vec![
        Cell::Num(k),
        Cell::name(o.stability),
        Cell::Num(o.spectral_radius),
        Cell::Text(time_domain::multipliers_text(&o.multipliers)),
        Cell::Num(o.amplitude),
        Cell::Num(o.peak),
        Cell::Num(o.w),
        Cell::Num(o.period),
        Cell::Num(o.bias),
        Cell::Num(o.output_amplitude),
        Cell::Num(o.output_phase),
        Cell::Int(o.events),
        Cell::Num(o.residual),
        Cell::Int(o.iterations),
        Cell::Int(o.map_evaluations),
        super::ring_cycles::amplitudes_cell(amplitudes),
    ];
    if let Some(e) = o.engine {
        v.extend(time_domain::engine_cells(&e.into()));
    }
    if let Some(vm) = &o.vehicle {
        v.push(Cell::Opt(vm.theta_amp_deg));
    }
    if o.multiplier_accuracy.is_some() {
        v.push(Cell::Opt(o.multiplier_accuracy));
    }
    v
}

/// An orbit as a JSON row: `gain` and every field of [`LoopOrbit`] (the engine's and the
/// vehicle's beside the others; multipliers as `{re, im, abs}`), and `amplitudes`.
pub fn json(k: f64, o: &LoopOrbit, amplitudes: &[f64]) -> anyhow::Result<serde_json::Value> {
    let mut v = serde_json::to_value(o)?;
    v["gain"] = k.into();
    v["amplitudes"] = serde_json::to_value(amplitudes)?;
    Ok(v)
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let mut r = time_domain::resolve(&args.lp, &args.vehicle, &args.looparg)?;
    if let Some(tau) = args.delay {
        dfstab::delay::check_delay(tau)?;
        r.base = r.base.with_delay(tau)?;
    }
    r.base = args.history.apply(r.base)?;
    if let Some(range) = &args.continue_range {
        let range = super::orbit_continue::parse_range(range)?;
        return super::orbit_continue::run(
            &r.base,
            &args.start,
            range,
            args.t_end,
            args.from,
            args.parameter,
            args.format,
        );
    }
    let settings = OrbitSettings {
        tol: args.tol,
        tolerances: Tolerances::relative(args.rtol),
        ..OrbitSettings::default()
    };
    // Checked before the warm-up run, so that a bad value fails at once.
    settings.validate()?;
    // With a delay the history is part of the orbit's state (dfstab::time::delayed::orbit).
    let jobs = time_domain::runs("orbit", &r, args.t_end, &args.start, |_| Ok(()))?;
    let mut orbits = Vec::new();
    for (k, tl, init) in &jobs {
        let o = orbit_after_run(tl, init, args.t_end, &settings)
            .with_context(|| format!("exact orbit at {} = {k}", r.base.gain.name))?;
        let amps = element_amplitudes(tl, &o, &settings)?;
        orbits.push((*k, o, amps));
    }
    let mut out = LoopOutput::default();
    out.key(
        "orbits",
        orbits
            .iter()
            .map(|(k, o, a)| json(*k, o, a))
            .collect::<anyhow::Result<Vec<_>>>()?,
    )?;
    out.rows = orbits.iter().map(|(k, o, a)| cells(*k, o, a)).collect();
    let title = format!(
        "Periodic orbit of the closed loop at {} = {} (Newton from the last section crossing of \
         a {} s run)",
        r.base.gain.name,
        r.gains
            .iter()
            .map(|g| crate::common::sig(*g, 6))
            .collect::<Vec<_>>()
            .join(", "),
        args.t_end
    );
    time_domain::print(
        args.format,
        &[&r.base],
        &header(&jobs[0].1),
        vec![out],
        &title,
        "multipliers: the non-trivial Floquet multipliers, largest first (stable when all lie \
         inside the unit circle); residual: scaled |P(y) - y|; sigma = amplitude / beta_l; \
         amplitudes: every element's input amplitude, from the first.",
    )
}
