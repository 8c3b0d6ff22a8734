//! `dfstab`: the command-line front end of the dfstab library.
//!
//! `main` stays thin: parse the arguments (clap), run one command, map any error to a single line on
//! standard error and exit status 2.

mod commands;
mod common;
mod general;
mod history_arg;
mod limits;
mod output;
mod progress;
mod render;
mod resolve;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

/// Describing-function stability analysis of a launch vehicle with a stop-limited, large-angle
/// control engine (after Lester, NASA TN D-3035, 1965).
///
/// Units everywhere: time in seconds, frequencies in rad/s, angles in degrees, gains as in the paper
/// (attitude gain a0 dimensionless, rate gain a1 in seconds, mu = a0/a1 in 1/s).
#[derive(Debug, Parser)]
#[command(name = "dfstab", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Run work above the limits on counts, grids and run lengths (see `limits` in the docs:
    /// 10^7 points, 10^5 slow points or engine periods, a quarter of the memory).
    #[arg(long, global = true)]
    force: bool,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Show the vehicle coefficients in use, or print an editable TOML template.
    Vehicle(commands::vehicle::Args),
    /// Loop files (--loop FILE): a commented template, or the loop a file builds.
    Loop(commands::loop_file::Args),
    /// Linear stability boundaries (paper figure 8): stable a1 and mu intervals per (xi, wn, a0).
    Linear(commands::linear::Args),
    /// Gain-phase data of G(jw) (paper figure 9) and the linear loop's margins.
    GainPhase(commands::gain_phase::Args),
    /// Closed-loop roots of the linear loop as the rate gain a1 varies.
    RootLocus(commands::root_locus::Args),
    /// Stability margins, linear (gain up and down, phase, delay) and describing-function (the
    /// gain factor and extra delay at which harmonic balance first has a limit cycle).
    Margins(commands::margins::Args),
    /// Time simulation of the nonlinear closed loop (the paper's analog computer): outcome and
    /// measured oscillation (sigma, w, bias, time on the stops); optionally the time history.
    Simulate(commands::simulate::Args),
    /// Exact periodic orbit of the nonlinear closed loop near a simulated motion, with its Floquet
    /// multipliers and stability (Newton on the Poincaré return map).
    Orbit(commands::orbit::Args),
    /// What the long motion settles on (a periodic orbit, a heteroclinic cycle, a torus, a chaotic
    /// set): return map, residence times, Lyapunov exponent by two methods, the orbits with their
    /// multipliers, and the amplitude band to design against.
    Attractor(commands::attractor::Args),
    /// Predicted limit cycles checked by simulation (the analog-computer checkpoints): stable ones
    /// from their linearised cycle, unstable ones by bisection on the start amplitude with the
    /// saddle cycle measured there; each with its exact periodic orbit and Floquet stability.
    Verify(commands::verify::Args),
    /// Describing function of the engine with stops plus sin(beta) (paper eqs. 9, 16, 17; figure 5).
    Df(commands::df::Args),
    /// Steady-state waveforms of the engine with stops, every branch labelled (Appendix A; figure 4).
    Actuator(commands::actuator::Args),
    /// Limit cycles of 1 + N G = 0 (eqs. 27-28, figure 10): sigma, w, stability and verdict.
    LimitCycles(commands::limit_cycles::Args),
    /// Nonlinear stability boundaries (figures 12-13): limit-cycle sigma against a1 per (a0, wn).
    Boundaries(commands::boundaries::Args),
    /// Reproduce the paper: every figure as SVG and PNG, the data as CSV, results.json and a
    /// self-contained index.html with the comparison against the paper's numbers.
    Report(commands::report::Args),
    /// Trade study over flight conditions, dispersions and a gain grid (a study file): tidy rows
    /// (CSV, Parquet), summary, region figures and a page; --shard K/N (or a Slurm array) for one
    /// share of the cases.
    Study(commands::study::Args),
    /// Combine the shards of a study (DIR/shards/) into the files of an unsharded run.
    Merge(commands::merge::Args),
}

fn main() {
    let cli = match common::vehicle_excludes_loop(common::numeric_hyphen_values(Cli::command()))
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m))
    {
        Ok(cli) => cli,
        Err(e) => common::exit_with_clap(e),
    };
    limits::set_force(cli.force);
    if let Err(err) = output::install_signal_handlers() {
        common::exit_with(err);
    }
    let result = match &cli.command {
        Command::Vehicle(a) => commands::vehicle::run(a),
        Command::Linear(a) => commands::linear::run(a),
        Command::Loop(a) => commands::loop_file::run(a),
        Command::GainPhase(a) => commands::gain_phase::run(a),
        Command::RootLocus(a) => commands::root_locus::run(a),
        Command::Margins(a) => commands::margins::run(a),
        Command::Simulate(a) => commands::simulate::run(a),
        Command::Orbit(a) => commands::orbit::run(a),
        Command::Attractor(a) => commands::attractor::run(a),
        Command::Verify(a) => commands::verify::run(a),
        Command::Df(a) => commands::df::run(a),
        Command::Actuator(a) => commands::actuator::run(a),
        Command::LimitCycles(a) => commands::limit_cycles::run(a),
        Command::Boundaries(a) => commands::boundaries::run(a),
        Command::Report(a) => commands::report::run(a),
        Command::Study(a) => commands::study::run(a),
        Command::Merge(a) => commands::merge::run(a),
    };
    if let Err(err) = result {
        common::exit_with(err);
    }
}
