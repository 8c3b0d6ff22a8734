//! `dfstab verify`: predicted limit cycles checked by simulation (the paper's analog-computer
//! checkpoints): stable ones simulated from their linearised cycle, unstable ones bracketed by
//! bisection on the start amplitude.

use std::str::FromStr;

use dfstab::simulate::{verify, verify_balance, PredictedCycle, SimConfig, VerifySettings};

use crate::common::{self, Format, NumList, VehicleArg};

/// The `--cycle A1:SIGMA:W:stable|unstable` value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleSpec(pub PredictedCycle);

impl FromStr for CycleSpec {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let parts: Vec<&str> = s.split(':').map(str::trim).collect();
        let [a1, sigma, w, kind] = parts.as_slice() else {
            return Err(format!("`{s}`: expected A1:SIGMA:W:stable|unstable"));
        };
        let num = |t: &str, what: &str| -> Result<f64, String> {
            match t.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(format!("{what} `{t}` is not a finite number")),
            }
        };
        let stable = match *kind {
            "stable" => true,
            "unstable" => false,
            other => return Err(format!("`{other}`: expected stable or unstable")),
        };
        Ok(CycleSpec(PredictedCycle {
            a1: num(a1, "A1")?,
            sigma: num(sigma, "SIGMA")?,
            w: num(w, "W")?,
            stable,
        }))
    }
}

/// Arguments of `dfstab verify`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Attitude gain a0 (dimensionless).
    #[arg(long, default_value_t = 20.0, allow_hyphen_values = true)]
    a0: f64,
    /// Engine natural frequency wn, rad/s.
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    wn: f64,
    /// Engine damping ratio xi.
    #[arg(long, default_value_t = 0.4, allow_hyphen_values = true)]
    xi: f64,
    /// Engine stop angle beta_l, degrees, in (0, 90].
    #[arg(long, default_value_t = 90.0, allow_hyphen_values = true)]
    beta_limit: f64,
    /// Rate gain(s) a1, s: verify every limit cycle that harmonic balance (`dfstab limit-cycles`)
    /// predicts for them. Lists: `a,b,c` or `start:stop:step`.
    #[arg(long, allow_hyphen_values = true, required_unless_present = "cycle")]
    a1: Option<NumList>,
    /// Instead of (or besides) --a1, a given prediction A1:SIGMA:W:stable|unstable (rate gain a1 in
    /// s, amplitude ratio beta0/beta_l, frequency in rad/s, stability); repeatable.
    #[arg(long, value_name = "A1:SIGMA:W:KIND")]
    cycle: Vec<CycleSpec>,
    /// Simulated time per run, s.
    #[arg(long, default_value_t = 300.0, allow_hyphen_values = true)]
    t_end: f64,
    /// Relative tolerance on sigma and w for a confirmed stable cycle.
    #[arg(long, default_value_t = 0.1, allow_hyphen_values = true)]
    rel_tol: f64,
    #[command(flatten)]
    vehicle: VehicleArg,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "-".into(), |v| common::sig(v, 5))
}

fn name<T: serde::Serialize>(v: T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|v| v.as_str().map(String::from))
        .unwrap_or_default()
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let mut base = SimConfig::new(args.xi, args.wn, args.a0, 0.0);
    base.vehicle = args.vehicle.load()?;
    base.beta_limit_deg = args.beta_limit;
    base.t_end = args.t_end;
    let settings = VerifySettings {
        rel_tol: args.rel_tol,
        ..VerifySettings::default()
    };
    let mut rows = match &args.a1 {
        Some(a1s) => verify_balance(&base, &a1s.0, &settings)?,
        None => Vec::new(),
    };
    let cycles: Vec<PredictedCycle> = args.cycle.iter().map(|c| c.0).collect();
    rows.extend(verify(&base, &cycles, &settings)?);
    if args.format == Format::Json {
        return common::print(&common::to_json(&rows)?);
    }
    let header = [
        "a1",
        "branch",
        "predicted",
        "sigma_pred",
        "w_pred",
        "verdict",
        "outcome",
        "sigma_sim",
        "w_sim",
        "sigma_err",
        "w_err",
        "threshold_sigma",
    ];
    let table: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            let p = &r.predicted;
            let sim = r.simulated.as_ref();
            vec![
                common::num(p.a1),
                r.branch.clone().unwrap_or_else(|| "-".into()),
                if p.stable { "stable" } else { "unstable" }.into(),
                common::sig(p.sigma, 5),
                common::sig(p.w, 5),
                name(r.verdict),
                sim.map_or_else(
                    || {
                        r.threshold_outcomes
                            .map_or("-".into(), |(a, b)| format!("{}/{}", name(a), name(b)))
                    },
                    |s| name(s.outcome),
                ),
                opt(sim.and_then(|s| s.sigma)),
                opt(sim.and_then(|s| s.w)),
                opt(r.sigma_error),
                opt(r.w_error),
                opt(r.threshold_sigma),
            ]
        })
        .collect();
    if args.format == Format::Csv {
        return common::print(&common::to_csv(&header, &table)?);
    }
    let mut s = format!(
        "Predicted limit cycles against simulation: a0 = {}, wn = {} rad/s, xi = {}, beta_l = {} \
         deg, {} s per run\n\n",
        args.a0, args.wn, args.xi, args.beta_limit, args.t_end
    );
    s.push_str(&common::to_table(&header, &table));
    common::print(&s)
}
