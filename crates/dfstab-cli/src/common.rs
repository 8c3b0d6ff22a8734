//! Pieces shared by every command: number lists, output formats, the vehicle option
//! and the mapping of errors to one line and exit status 2 (files: [`crate::output`]).

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use dfstab::vehicle::Vehicle;
pub use dfstab_report::format::{enum_name, num, sig};

/// Output format of a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum Format {
    /// Aligned, human-readable table.
    #[default]
    Table,
    /// One JSON document.
    Json,
    /// Comma-separated values with a header row.
    Csv,
}

/// The closed loop of one run (`simulate`, `orbit`): gains, engine and stop angle, with the
/// worked example's values as defaults.
#[derive(Debug, Clone, clap::Args)]
pub struct LoopArgs {
    /// Attitude gain a0 (dimensionless).
    #[arg(long, default_value_t = 20.0, allow_hyphen_values = true)]
    pub a0: f64,
    /// Rate gain a1, s.
    #[arg(long, default_value_t = 35.0, allow_hyphen_values = true)]
    pub a1: f64,
    /// Engine natural frequency wn, rad/s.
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    pub wn: f64,
    /// Engine damping ratio xi.
    #[arg(long, default_value_t = 0.4, allow_hyphen_values = true)]
    pub xi: f64,
    /// Engine stop angle beta_l, degrees, in (0, 90].
    #[arg(long, default_value_t = 90.0, allow_hyphen_values = true)]
    pub beta_limit: f64,
}

/// The `--vehicle FILE` option, shared by the commands that use the plant.
#[derive(Debug, Clone, clap::Args)]
pub struct VehicleArg {
    /// Vehicle coefficients from a TOML file (see `dfstab vehicle --template`); default: the
    /// paper's Appendix B maximum-dynamic-pressure vehicle (`max-q`). Not with --loop (a loop
    /// file names its own vehicle).
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
}

impl VehicleArg {
    /// Loads the vehicle named by the option, or the default one.
    pub fn load(&self) -> anyhow::Result<Vehicle> {
        match &self.vehicle {
            None => Ok(Vehicle::max_q()),
            Some(path) => {
                let text = crate::limits::read_input(path, "vehicle file")?;
                Vehicle::from_toml_str(&text)
                    .with_context(|| format!("vehicle file {}", path.display()))
            }
        }
    }
}

/// A list of numbers as typed on the command line: `a,b,c`, `start:stop:step`, or a mix
/// (`1,2,5:10:1`). Every value must be finite.
#[derive(Debug, Clone, PartialEq)]
pub struct NumList(pub Vec<f64>);

impl std::str::FromStr for NumList {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let mut out = Vec::new();
        for part in s.split(',') {
            let part = part.trim();
            if part.is_empty() {
                return Err(format!("empty item in list `{s}`"));
            }
            if part.contains(':') {
                let fields: Vec<&str> = part.split(':').collect();
                if fields.len() != 3 {
                    return Err(format!("range `{part}` must be start:stop:step"));
                }
                let num = |t: &str| -> Result<f64, String> {
                    parse_num(t).map_err(|e| format!("in range `{part}`: {e}"))
                };
                let (a, b, h) = (num(fields[0])?, num(fields[1])?, num(fields[2])?);
                if h <= 0.0 {
                    return Err(format!("range `{part}`: step must be > 0"));
                }
                if b < a {
                    return Err(format!("range `{part}`: stop must be >= start"));
                }
                // Counted in f64 before anything is allocated: `0:1e300:1e-300` is refused here.
                let n = ((b - a) / h + 1e-9).floor();
                let max = crate::limits::POINTS.max as f64;
                if n >= max {
                    return Err(format!(
                        "range `{part}` has {n:e} values, over the limit of {max:e} for one range"
                    ));
                }
                let n = n as usize;
                out.extend((0..=n).map(|i| a + i as f64 * h));
            } else {
                out.push(parse_num(part)?);
            }
            if out.len() as u128 > crate::limits::POINTS.max {
                return Err(format!(
                    "list `{s}` has more than {} values",
                    crate::limits::POINTS.max
                ));
            }
        }
        Ok(NumList(out))
    }
}

fn parse_num(t: &str) -> Result<f64, String> {
    let v: f64 = t
        .trim()
        .parse()
        .map_err(|_| format!("`{t}` is not a number"))?;
    if !v.is_finite() {
        return Err(format!("`{t}` is not a finite number"));
    }
    Ok(v)
}

/// Writes `text` to standard output; a closed pipe (`| head`) ends the program quietly.
pub fn print(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => Err(e).context("cannot write to standard output"),
    }
}

/// Serializes `value` as pretty JSON followed by a newline ([`dfstab_report::format::to_json`]).
pub fn to_json<T: serde::Serialize>(value: &T) -> anyhow::Result<String> {
    Ok(dfstab_report::format::to_json(value)?)
}

/// Builds CSV text from a header and rows of already formatted fields
/// ([`dfstab_report::format::to_csv`]).
pub fn to_csv(header: &[&str], rows: &[Vec<String>]) -> anyhow::Result<String> {
    Ok(dfstab_report::format::to_csv(header, rows)?)
}

/// Formats rows as an aligned text table (right-aligned columns).
pub fn to_table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut width: Vec<usize> = header.iter().map(|h| h.len()).collect();
    for r in rows {
        for (i, c) in r.iter().enumerate() {
            if i < width.len() {
                width[i] = width[i].max(c.len());
            }
        }
    }
    let mut s = String::new();
    let line = |s: &mut String, cells: &mut dyn Iterator<Item = &str>| {
        let parts: Vec<String> = cells
            .zip(&width)
            .map(|(c, w)| format!("{c:>w$}", w = *w))
            .collect();
        s.push_str(parts.join("  ").trim_end());
        s.push('\n');
    };
    line(&mut s, &mut header.iter().copied());
    line(
        &mut s,
        &mut width
            .iter()
            .map(|w| "-".repeat(*w))
            .collect::<Vec<_>>()
            .iter()
            .map(|x| x.as_str()),
    );
    for r in rows {
        line(&mut s, &mut r.iter().map(|x| x.as_str()));
    }
    s
}

/// Prints `err` as one line on standard error and exits with status 2.
pub fn exit_with(err: anyhow::Error) -> ! {
    // An error that a signal caused (a write refused once the signal arrived): the signal
    // thread prints its one line and exits with 128 + the signal; this thread waits for it
    // (issue 22 item 13: an interrupted study exited 2 with two lines on stderr).
    if crate::output::interrupted() {
        loop {
            std::thread::park();
        }
    }
    let mut msg = format!("{err}");
    for cause in err.chain().skip(1) {
        // A library error that wraps another shows its text already (`#[from]` is also the
        // source): regression for vehicle-file errors that printed their text twice.
        let text = cause.to_string();
        if !msg.contains(&text) {
            msg.push_str(": ");
            msg.push_str(&text);
        }
    }
    let msg = msg.replace('\n', " ");
    eprintln!("dfstab: error: {msg}");
    std::process::exit(2);
}

/// Lets every option that takes a value other than a path take one starting with `-`, so that
/// `--sigma -inf` or `--a0 -1` reach the value's own check (and its message) instead of reading
/// as an unknown flag `-i`. Paths keep clap's default: `--out --quiet` is a missing value.
pub fn numeric_hyphen_values(cmd: clap::Command) -> clap::Command {
    fn fix(cmd: clap::Command) -> clap::Command {
        let cmd = cmd.mut_args(|a| {
            let path = a.get_value_parser().type_id() == std::any::TypeId::of::<PathBuf>();
            if a.get_action().takes_values() && !path && !a.is_positional() {
                a.allow_hyphen_values(true)
            } else {
                a
            }
        });
        cmd.mut_subcommands(fix)
    }
    fix(cmd)
}

/// Handles a clap error: help and version go to standard output (status 0), also the help shown
/// when no command is given; a usage error becomes one line on standard error and exit status
/// 2, with everything clap says before its usage text (so a missing argument is named).
pub fn exit_with_clap(e: clap::Error) -> ! {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => e.exit(),
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let help = e.render().to_string();
            // A closed pipe is not an error here either.
            let _ = std::io::stdout().lock().write_all(help.as_bytes());
            std::process::exit(0);
        }
        _ => {
            let text = e.render().to_string();
            let first: Vec<&str> = text
                .lines()
                .skip_while(|l| l.trim().is_empty())
                .take_while(|l| !l.trim().is_empty())
                .map(str::trim)
                .collect();
            let first = if first.is_empty() {
                "invalid arguments".to_string()
            } else {
                first.join(" ")
            };
            let first = first.trim_start_matches("error: ");
            eprintln!("dfstab: error: {first} (see --help)");
            std::process::exit(2);
        }
    }
}

/// `--vehicle FILE` and `--loop FILE` exclude each other on every command that takes both: clap
/// refuses the pair with one line before anything is read (issue 22 item 8: `--vehicle` was
/// silently ignored beside `--loop`, even a file that does not exist).
pub fn vehicle_excludes_loop(cmd: clap::Command) -> clap::Command {
    cmd.mut_subcommands(|sc| {
        let has = |id: &str| sc.get_arguments().any(|a| a.get_id() == id);
        if has("vehicle") && has("loop_file") {
            sc.mut_arg("vehicle", |a| a.conflicts_with("loop_file"))
        } else {
            sc
        }
    })
}
