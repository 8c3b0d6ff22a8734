//! `dfstab df`: the describing function of the engine with stops followed by `sin(beta)`
//! (paper eqs. (9), (16), (17); figure 5), on a grid of frequency and amplitude ratios.

use anyhow::Result;
use dfstab::describing::{self, DescribingFunction, Method, DEFAULT_BETA_LIMIT_DEG};

use super::static_df::{self, NonlinearityKind, StaticArgs};
use crate::common::{self, Format, NumList};
use crate::{limits, progress};

/// Describing function N of engine-with-stops plus sin(beta) (eqs. 9, 16, 17; figure 5), of a
/// static nonlinearity, or of a loop's element.
///
/// Three forms. `--omega-ratio` and `--sigma`: the engine on the nondimensional grid of figure 5,
/// one row per (xi, omega-ratio, sigma) point, or per coexisting steady state with --all-branches;
/// |N| is per radian of command amplitude, n_phase_deg is psi_1 (negative = lag); inv_mag = 1/|N|
/// and inv_phase_deg = 180 - psi_1 are the coordinates of figure 5. `--nonlinearity KIND` with
/// `--amplitude`: a static element's closed form. `--w` (frequencies, rad/s) with `--loop FILE` or
/// the paper's flags (--xi, --wn, --beta-limit; defaults 0.4, 2, 90): the element of each loop at
/// every (amplitude, w), every branch, in the loops layout of the other loop commands
/// (`--sigma` or `--amplitude` in radians for the engine, `--amplitude` for the other elements).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Engine damping ratio xi, in (0, 1); a list `a,b,c` or `start:stop:step` (default 0.4).
    #[arg(long, value_name = "LIST")]
    pub xi: Option<NumList>,
    /// Frequency ratio Omega = w/wn (nondimensional, > 0); a list `a,b,c` or `start:stop:step`.
    #[arg(
        long = "omega-ratio",
        value_name = "LIST",
        required_unless_present_any = ["nonlinearity", "loop_file", "w"],
        conflicts_with = "w"
    )]
    pub omega_ratio: Option<NumList>,
    /// Amplitude ratio sigma = beta0/beta_l (nondimensional, > 0); a list.
    #[arg(long, value_name = "LIST", required_unless_present_any = ["nonlinearity", "loop_file", "w"])]
    pub sigma: Option<NumList>,
    /// Stop angle(s) beta_l in degrees, in (0, 90] (default 90). N depends on it, not only on
    /// sigma.
    #[arg(long = "beta-limit", value_name = "DEG")]
    pub beta_limit: Option<NumList>,
    /// Report every coexisting periodic steady state (attracting or not), not only the default
    /// attracting one (the paper's branch where it attracts). Slower: about 1 ms a point.
    #[arg(long)]
    pub all_branches: bool,
    /// How N is computed: `closed-form` (Appendix A, fast) or `integrate` (event-driven numerical
    /// integration started on each closed-form orbit; slow, attracting branches only).
    #[arg(long, value_enum, default_value_t = MethodArg::ClosedForm)]
    pub method: MethodArg,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// Instead of the engine: the closed-form describing function of a static nonlinearity
    /// (rows nonlinearity, amplitude, n_re, n_im, n_mag, n_phase_deg, inv_mag, inv_phase_deg).
    #[arg(long, value_enum, value_name = "KIND", requires = "amplitude",
          conflicts_with_all = ["omega_ratio", "sigma", "all_branches", "w"],
          help_heading = "Static nonlinearities")]
    pub nonlinearity: Option<NonlinearityKind>,
    /// Input amplitudes A of x = A sin(wt) for --nonlinearity, --loop or --w: a list, each > 0.
    #[arg(
        long,
        value_name = "LIST",
        allow_hyphen_values = true,
        help_heading = "Static nonlinearities"
    )]
    pub amplitude: Option<NumList>,
    /// Slope k of saturation, dead-zone and backlash.
    #[arg(
        long,
        default_value_t = 1.0,
        allow_negative_numbers = true,
        help_heading = "Static nonlinearities"
    )]
    pub slope: f64,
    /// Saturation breakpoint, dead-zone half-width, hysteresis half-width (switching at +-limit)
    /// or backlash half-gap (total gap 2*limit), in the input's units. Required by those four.
    #[arg(
        long,
        allow_negative_numbers = true,
        help_heading = "Static nonlinearities"
    )]
    pub limit: Option<f64>,
    /// Output level M of relay and relay-hysteresis.
    #[arg(
        long,
        default_value_t = 1.0,
        allow_negative_numbers = true,
        help_heading = "Static nonlinearities"
    )]
    pub level: f64,
    /// The element of a loop file (`dfstab loop --template`): its describing function at every
    /// (--amplitude or --sigma, --w) pair, with every branch.
    #[arg(long = "loop", value_name = "FILE", conflicts_with_all = ["nonlinearity", "omega_ratio"],
          help_heading = "Loops")]
    pub loop_file: Option<std::path::PathBuf>,
    /// Engine natural frequency(ies) wn, rad/s, of the paper's loop (with --w; default 2), or
    /// overriding a vehicle loop file's.
    #[arg(
        long,
        value_name = "LIST",
        conflicts_with = "omega_ratio",
        help_heading = "Loops"
    )]
    pub wn: Option<NumList>,
    /// Frequencies w, rad/s, of the element of a loop (--loop FILE, or the paper's engine).
    #[arg(long, value_name = "LIST", help_heading = "Loops")]
    pub w: Option<NumList>,
}

/// `--method` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Closed form of Appendix A with Gauss-Legendre quadrature.
    ClosedForm,
    /// Event-driven numerical integration (the oracle).
    Integrate,
}

#[derive(serde::Serialize)]
struct Output<'a> {
    points: &'a [DescribingFunction],
}

const HEADER: [&str; 11] = [
    "xi",
    "omega_ratio",
    "sigma",
    "beta_limit_deg",
    "mode",
    "branch",
    "attracting",
    "n_mag",
    "n_phase_deg",
    "inv_mag",
    "inv_phase_deg",
];

fn mode_name(d: &DescribingFunction) -> String {
    serde_json::to_value(d.mode)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// Bytes of output per point, about (table row, JSON object): for the memory estimate.
const BYTES_PER_POINT: u128 = 1_000;

/// The grid, checked against the limits first and computed in blocks (progress, Ctrl-C).
fn grid(
    args: &Args,
    omegas: &[f64],
    sigmas: &[f64],
    method: Method,
) -> Result<Vec<DescribingFunction>> {
    let xis = args.xi.as_ref().map_or(&[0.4][..], |l| &l.0[..]);
    let bls = args
        .beta_limit
        .as_ref()
        .map_or(&[DEFAULT_BETA_LIMIT_DEG][..], |l| &l.0[..]);
    let count = limits::product(&[xis.len(), bls.len(), omegas.len(), sigmas.len()]);
    let what = format!(
        "df grid xi x beta-limit x omega-ratio x sigma = {} x {} x {} x {}",
        xis.len(),
        bls.len(),
        omegas.len(),
        sigmas.len()
    );
    let slow = args.all_branches || method == Method::Integrate;
    limits::check(
        &what,
        count,
        if slow {
            limits::SLOW_POINTS
        } else {
            limits::POINTS
        },
    )?;
    limits::check_memory(&what, count, BYTES_PER_POINT)?;
    // Blocks of whole omega rows, about 4096 points each, in the library's order.
    let per_block = (4096 / sigmas.len().max(1)).max(1);
    let bar = progress::bar(count as u64, "points", false);
    let mut pts = Vec::new();
    for &xi in xis {
        for &bl in bls {
            for block in omegas.chunks(per_block) {
                pts.extend(describing::grid_with(
                    &[xi],
                    block,
                    sigmas,
                    bl,
                    args.all_branches,
                    method,
                )?);
                bar.inc((block.len() * sigmas.len()) as u64);
            }
        }
    }
    bar.finish_and_clear();
    Ok(pts)
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    if args.loop_file.is_some() || args.w.is_some() {
        return super::element_df::run(args);
    }
    if args.wn.is_some() {
        anyhow::bail!(
            "--wn needs --w (frequencies in rad/s): the figure-5 grid uses --omega-ratio"
        );
    }
    if args.amplitude.is_some() && args.nonlinearity.is_none() {
        anyhow::bail!("--amplitude needs --nonlinearity KIND (or --loop FILE, or --w)");
    }
    if let Some(kind) = args.nonlinearity {
        let statics = StaticArgs {
            nonlinearity: kind,
            amplitude: args.amplitude.clone().unwrap_or(NumList(Vec::new())),
            slope: args.slope,
            limit: args.limit,
            level: args.level,
        };
        return static_df::run(&statics, args.format);
    }
    let (Some(omega_ratio), Some(sigma)) = (&args.omega_ratio, &args.sigma) else {
        anyhow::bail!(
            "--omega-ratio and --sigma are required (or --nonlinearity with --amplitude)"
        );
    };
    let method = match args.method {
        MethodArg::ClosedForm => Method::ClosedForm,
        MethodArg::Integrate => Method::Integrate,
    };
    let pts = grid(args, &omega_ratio.0, &sigma.0, method)?;
    let text = match args.format {
        Format::Json => common::to_json(&Output { points: &pts })?,
        Format::Csv | Format::Table => {
            let full = args.format == Format::Csv;
            let f = |x: f64| {
                if full {
                    common::num(x)
                } else {
                    common::sig(x, 6)
                }
            };
            let rows: Vec<Vec<String>> = pts
                .iter()
                .map(|d| {
                    vec![
                        common::num(d.xi),
                        common::num(d.omega_ratio),
                        common::num(d.sigma),
                        common::num(d.beta_limit_deg),
                        mode_name(d),
                        d.value.branch.to_string(),
                        d.value.attracting.to_string(),
                        f(d.value.n_mag()),
                        f(d.value.n_phase_deg()),
                        f(d.inv_mag()),
                        f(d.inv_phase_deg()),
                    ]
                })
                .collect();
            if full {
                common::to_csv(&HEADER, &rows)?
            } else {
                common::to_table(&HEADER, &rows)
            }
        }
    };
    common::print(&text)
}
