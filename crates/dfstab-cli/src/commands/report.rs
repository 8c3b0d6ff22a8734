//! `dfstab report`: one command that reproduces the paper's figures, writes the data behind them and
//! an HTML page with the comparison against the numbers the paper states. The arguments, the
//! progress bar and the signals are the CLI's; the report itself is written by
//! [`dfstab_report::write`].

use std::path::PathBuf;

use dfstab::paper as results;
use dfstab::paper::checks::Status;
use dfstab_report::write::{self, PaperInputs};

use super::study::SummaryFormat;
use crate::common::{self, VehicleArg};
use crate::progress;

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
    /// No progress bar and no summary line (--format json still prints its document).
    #[arg(long)]
    quiet: bool,
    /// The report for the loop of a loop file (TOML, see `dfstab loop --template`) instead of the
    /// paper's: its linear stability and root locus in the gain, L(jw) with the -1/N loci, the
    /// element's describing function, the limit cycles and boundaries against the gain, and a
    /// predicted cycle simulated with its exact orbit. --beta-limit typed on the command line
    /// overrides an engine's stop angle.
    #[arg(long = "loop", value_name = "FILE", conflicts_with = "vehicle")]
    loop_file: Option<PathBuf>,
    /// With --loop: the gain of the loop's gain path (default: the file's).
    #[arg(long, requires = "loop_file", allow_hyphen_values = true)]
    gain: Option<f64>,
    /// With --loop: the largest gain of the root locus, the sweep and the boundaries (default:
    /// the larger of 4 times the loop's gain and 1.5 times its first linear crossing).
    #[arg(long, requires = "loop_file", allow_hyphen_values = true)]
    gain_max: Option<f64>,
    /// Add the exact figures 12-13 (the paper's loop only): for every (a0, wn) curve, the exact
    /// periodic orbits of the nonlinear loop continued in a1 from its describing-function
    /// branches, with their stability and bifurcations (figures exact12a-e, exact13a-e), the
    /// describing function's relative error in sigma and w along them (exacterr12, exacterr13),
    /// and the gain intervals where its verdict (decays, stable cycle, diverges) is wrong
    /// (verdict_errors.csv; results.json keys exact_fig12, exact_fig13, verdict_errors). Slower:
    /// about 6.4 s on two idle cores against 2.3-2.8 s for the plain report (more under load).
    #[arg(long, conflicts_with = "loop_file")]
    exact: bool,
    /// Print the wall time of each analysis and figure on standard error (in the order they
    /// finish).
    #[arg(long)]
    timings: bool,
    /// What to print on stdout when done: `text` (one line; none with --quiet) or `json`: one
    /// document with the folder, the page, the figures' files and the counts (the paper's
    /// checks by status; a loop's limit cycles, verdict and cycles checked in the time domain),
    /// printed with --quiet too.
    #[arg(long, value_enum, default_value_t = SummaryFormat::Text)]
    format: SummaryFormat,
}

/// `--format json`: what a report wrote.
#[derive(Debug, serde::Serialize)]
struct ReportJson<'a> {
    command: &'static str,
    out: String,
    index: String,
    files: Vec<String>,
    figures: &'a [dfstab_report::document::FigureFiles],
    #[serde(flatten)]
    counts: serde_json::Value,
}

impl<'a> ReportJson<'a> {
    fn new<R>(
        out: &std::path::Path,
        done: &'a write::Written<R>,
        counts: serde_json::Value,
    ) -> Self {
        let mut files: Vec<String> = std::fs::read_dir(out)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .filter(|n| !n.starts_with('.'))
                    .collect()
            })
            .unwrap_or_default();
        files.sort();
        ReportJson {
            command: "report",
            out: out.display().to_string(),
            index: done.index.display().to_string(),
            files,
            figures: &done.figures,
            counts,
        }
    }
}

/// A progress bar that also records when each step finished, for `--timings`.
struct Steps {
    start: std::time::Instant,
    pb: indicatif::ProgressBar,
    log: std::sync::Mutex<Vec<(String, f64)>>,
}

impl Steps {
    fn new(total: u64, quiet: bool) -> Self {
        Steps {
            start: std::time::Instant::now(),
            pb: progress::bar(total, "steps", quiet),
            log: std::sync::Mutex::new(Vec::new()),
        }
    }
    fn record(&self, msg: &str) {
        if let Ok(mut l) = self.log.lock() {
            l.push((msg.to_string(), self.start.elapsed().as_secs_f64()));
        }
    }
    /// Clears the bar and prints the log with `--timings`.
    fn finish(&self, timings: bool) -> anyhow::Result<()> {
        use std::io::Write;
        self.pb.finish_and_clear();
        if !timings {
            return Ok(());
        }
        let l = self
            .log
            .lock()
            .map_err(|_| anyhow::anyhow!("timing log poisoned"))?;
        let mut err = std::io::stderr().lock();
        for (m, t) in l.iter() {
            writeln!(err, "{t:8.3} s  {m}")?;
        }
        Ok(())
    }
}

impl write::Progress for Steps {
    fn step(&self, what: &str) {
        self.pb.set_message(format!("done: {what}"));
        self.pb.inc(1);
        self.record(what);
    }
    fn phase(&self, what: &str) {
        if what == "figures done" {
            self.pb.set_message("writing files");
        }
        self.record(what);
    }
    /// A figure not drawn (its analysis is not in the results): the bar moves on, `--timings`
    /// does not list it.
    fn skipped(&self, _what: &str) {
        self.pb.inc(1);
    }
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    // Stage 1: check what was typed, before any work.
    dfstab::error::require_open_closed("beta-limit", args.beta_limit, 0.0, 90.0)?;
    if let Some(path) = &args.loop_file {
        return run_loop(args, path);
    }
    let inputs = PaperInputs {
        vehicle: args.vehicle.load()?,
        params: results::Parameters::paper(args.beta_limit),
        extras: results::Extras {
            exact: args.exact.then(results::exact::ExactSettings::default),
        },
    };
    // Stage 2: compute, render, write into a staging folder beside the target (created before
    // any computing, so that an unwritable place fails at once), swap it in.
    let steps = Steps::new(inputs.steps(), args.quiet);
    let done = write::paper_report(&args.out, &inputs, &steps, None)?;
    steps.finish(args.timings)?;
    let res = &done.results;
    let count = |s: Status| res.checks.iter().filter(|c| c.status == s).count();
    let (pass, fail) = (count(Status::Pass), count(Status::Fail));
    let pending = res.checks.len() - pass - fail;
    match args.format {
        SummaryFormat::Json => {
            let counts = serde_json::json!({
                "checks": { "pass": pass, "fail": fail, "pending": pending },
            });
            common::print(&common::to_json(&ReportJson::new(
                &args.out, &done, counts,
            ))?)?;
        }
        SummaryFormat::Text if !args.quiet => common::print(&format!(
            "wrote {} figures, results.json and {}: {}\n",
            done.figures.len(),
            done.index.display(),
            dfstab_report::pages::paper::checks_line(&done.results)
        ))?,
        SummaryFormat::Text => {}
    }
    Ok(())
}

/// `report --loop FILE`: the loop report, through the same staged folder.
fn run_loop(args: &Args, path: &std::path::Path) -> anyhow::Result<()> {
    use anyhow::Context as _;
    let o = dfstab::loopfile::Overrides {
        beta_limit_deg: crate::general::typed("--beta-limit", args.beta_limit),
        ..Default::default()
    };
    let spec = dfstab::loopfile::read(path)?
        .with_overrides(&o)
        .with_context(|| format!("loop file {}", path.display()))?;
    let mut l = spec.build()?;
    if let Some(k) = args.gain {
        dfstab::error::require_finite("gain", k)?;
        l = l.with_gain(k);
    }
    let mut params = dfstab::loop_report::LoopReportParameters::for_loop(&l);
    if let Some(g) = args.gain_max {
        dfstab::error::require_positive("gain-max", g)?;
        params.gain_max = g;
    }
    let steps = Steps::new(write::loop_steps(), args.quiet);
    let done = write::loop_report(&args.out, &l, &params, &steps, None)?;
    steps.finish(args.timings)?;
    let rep = &done.results;
    match args.format {
        SummaryFormat::Json => {
            let counts = serde_json::json!({
                "gain_name": rep.summary.gain_name,
                "gain": rep.summary.gain,
                "limit_cycles": rep.case.limit_cycles.cycles.len(),
                "verdict": rep.case.verdict,
                "verified": rep.verify.len(),
            });
            common::print(&common::to_json(&ReportJson::new(&args.out, &done, counts))?)?;
        }
        SummaryFormat::Text if !args.quiet => common::print(&format!(
            "wrote {} figures, results.json and {} ({} at {} = {}, {} checked in the time domain)\n",
            done.figures.len(),
            done.index.display(),
            dfstab_report::pages::count(rep.case.limit_cycles.cycles.len(), "limit cycle"),
            rep.summary.gain_name,
            common::sig(rep.summary.gain, 6),
            rep.verify.len()
        ))?,
        SummaryFormat::Text => {}
    }
    Ok(())
}
