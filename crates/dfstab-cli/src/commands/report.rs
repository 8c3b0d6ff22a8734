//! `dfstab report`: one command that reproduces the paper's figures, writes the data behind them and
//! an HTML page with the comparison against the numbers the paper states.

use std::path::PathBuf;

use crate::common::{self, VehicleArg};
use crate::output::StagedDir;
use crate::progress;
use crate::report::{self, results};

/// Arguments of `dfstab report`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory (created if missing); existing report files in it are replaced.
    #[arg(long, value_name = "DIR", default_value = "report")]
    out: PathBuf,
    #[command(flatten)]
    vehicle: VehicleArg,
    /// Stop angle beta_l of the control engine, degrees, in (0, 90].
    #[arg(long, default_value_t = 90.0, allow_hyphen_values = true)]
    beta_limit: f64,
    /// No progress bar and no summary line.
    #[arg(long)]
    quiet: bool,
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    // Stage 1: check what was typed, before any work.
    dfstab::error::require_open_closed("beta-limit", args.beta_limit, 0.0, 90.0)?;
    let vehicle = args.vehicle.load()?;
    let params = results::Parameters::paper(args.beta_limit);
    // The staging folder beside the target is created now: an unwritable place fails before
    // any computing, and the target is only ever replaced whole (crate::output).
    let stage = StagedDir::create(&args.out, report::is_report_file)?;

    // Stage 2: compute, render, write into the staging folder, swap it in.
    let figures = crate::plots::registry().len() as u64;
    let pb = progress::bar(results::ANALYSES + figures + 1, "steps", args.quiet);
    let tick = |msg: &str| {
        pb.set_message(format!("done: {msg}"));
        pb.inc(1);
    };
    let res = results::compute(&vehicle, &params, &tick)?;
    let rendered = crate::plots::render_all(&res, &tick)?;
    pb.set_message("writing files");
    let index = report::write(&stage, &res, &rendered)?;
    stage.commit()?;
    pb.inc(1);
    pb.finish_and_clear();
    if !args.quiet {
        let pass = res
            .checks
            .iter()
            .filter(|c| c.status == report::checks::Status::Pass)
            .count();
        let fail = res
            .checks
            .iter()
            .filter(|c| c.status == report::checks::Status::Fail)
            .count();
        common::print(&format!(
            "wrote {} figures, results.json and {} ({pass} checks pass, {fail} fail, {} pending)\n",
            rendered.len(),
            index.display(),
            res.checks.len() - pass - fail
        ))?;
    }
    Ok(())
}
