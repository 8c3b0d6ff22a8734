//! `dfstab attractor`: what the long motion of a loop settles on (issue 11, item 4):
//! the return map, residence times, the largest Lyapunov exponent by two methods, the period-one
//! orbits with their multipliers, a classification and the amplitude band to design against
//! ([`dfstab::time::attractor`]).

use anyhow::{Context, Result};
use dfstab::ode::Tolerances;
use dfstab::time::attractor::{study, AttractorSettings, AttractorStudy, Band};

use super::time_domain::{self, StartArgs};
use crate::common::{self, Format, LoopArgs, VehicleArg};
use crate::limits;
use crate::output::OutFile;

/// Arguments of `dfstab attractor`.
///
/// Integrates the closed loop (the paper's, or that of --loop FILE) from its start (as
/// `simulate`: for vehicle loops theta = --theta0-deg) for --transient + --time s, and analyses
/// the last --time s: every passage between two maxima of beta_c (the section beta_c' = 0
/// falling) is one return. Reports the largest Lyapunov exponent (1/s) by Benettin's two nearby
/// trajectories and by tangent propagation with the exact return-map derivative, each over --time
/// and over its first half; the periodic orbits Newton finds from the run (symmetric and
/// one-sided, with their Floquet multipliers); the stable orbit the run settles on, when it does
/// (its number of returns, period and multipliers); the residence times on either side (sign of
/// the mean of beta_c over a return); the classification (periodic, heteroclinic cycle,
/// quasi-periodic, chaotic) with its reason; and the band of the per-return half peak-to-peak of
/// e (amplitude, input units; for the engine also over beta_l, sigma), of the largest |beta| and
/// |theta| (deg): minimum, 1st and 99th percentiles, maximum. With a delay (--delay, or the loop
/// file's) the run is the delayed one, and the orbits and the Lyapunov exponent are those of the
/// return map with the history over [-delay, 0] on Chebyshev nodes (see --delay). A chain of
/// elements or a ring of blocks runs on the chain's driver, its tangent exponent with the
/// chain's exact monodromy.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    lp: LoopArgs,
    #[command(flatten)]
    start: StartArgs,
    /// Analysed time after the transient, s.
    #[arg(long, default_value_t = 20000.0, allow_hyphen_values = true)]
    time: f64,
    /// Transient left out at the start, s.
    #[arg(long, default_value_t = 500.0, allow_hyphen_values = true)]
    transient: f64,
    /// Relative integration tolerance.
    #[arg(long, default_value = "1e-10", allow_hyphen_values = true)]
    rtol: f64,
    /// Write the return map (successive biases b_k, b_k+1 of e over a return; for the engine
    /// over beta_l) to this CSV file.
    #[arg(long, value_name = "FILE.csv")]
    return_map: Option<std::path::PathBuf>,
    #[command(flatten)]
    vehicle: VehicleArg,
    #[command(flatten)]
    looparg: crate::general::LoopFileArg,
    /// A pure delay between the element's input and output, seconds (as `simulate --delay`):
    /// the long run by the method of steps from the loop's initial history; the orbits with the
    /// history over [-delay, 0] in their state (Chebyshev nodes, refined from 12 to 24:
    /// `multiplier_accuracy`); the Lyapunov exponent of the return map with the history on 24
    /// nodes (`history_nodes`; `node_change`, its change from 12 nodes, is part of its
    /// uncertainty). Overrides a loop file's `delay`. 0 <= delay <= 1000.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    delay: Option<f64>,
    #[command(flatten)]
    history: crate::history_arg::HistoryArg,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

fn band_row(name: &str, unit: &str, b: &Band) -> Vec<String> {
    vec![
        name.to_string(),
        common::sig(b.min, 7),
        common::sig(b.p01, 7),
        common::sig(b.p99, 7),
        common::sig(b.max, 7),
        unit.to_string(),
    ]
}

fn table(args: &Args, l: &dfstab::feedback::Loop, st: &AttractorStudy) -> String {
    let u = st.sigma_unit;
    let ly = &st.lyapunov;
    let mut s = format!(
        "Long motion of the closed loop at {} = {}{} (loop 0; {} returns over {} s after a {} s \
         transient)\n\n",
        l.gain.name,
        l.gain.value,
        if l.delay() > 0.0 {
            format!(" with a delay of {} s", l.delay())
        } else {
            String::new()
        },
        st.returns,
        args.time,
        args.transient
    );
    s.push_str(&format!(
        "Classification: {}\n  {}\n\n",
        common::enum_name(st.classification.kind),
        st.classification.reason
    ));
    s.push_str("Largest Lyapunov exponent, 1/s\n\n");
    s.push_str(&common::to_table(
        &["method", "over T", "over T/2"],
        &[
            vec![
                "Benettin (two trajectories)".into(),
                common::sig(ly.benettin, 7),
                common::sig(ly.benettin_half, 7),
            ],
            vec![
                if ly.history_nodes.is_some() {
                    "tangent (discretised map)".into()
                } else {
                    "tangent (exact saltation)".into()
                },
                common::sig(ly.tangent, 7),
                common::sig(ly.tangent_half, 7),
            ],
        ],
    ));
    s.push_str(&format!(
        "  {} returns over {} s; uncertainty {:.2e} 1/s\n",
        ly.returns,
        common::sig(ly.time, 7),
        ly.uncertainty
    ));
    if let (Some(m), Some(dm)) = (ly.history_nodes, ly.node_change) {
        s.push_str(&format!(
            "  of the return map with the history on {m} Chebyshev nodes (tangent method: \
             derivative by finite differences); change from {} nodes {:.2e} 1/s\n",
            m / 2,
            dm
        ));
    }
    s.push('\n');
    if let Some(o) = &st.settled {
        let mu: Vec<String> = o
            .multipliers
            .iter()
            .map(|m| format!("{}{:+.3e}j", common::sig(m.re, 7), m.im))
            .collect();
        s.push_str(&format!(
            "Settled orbit: {} returns, period {} s, spectral radius {} ({}), multipliers {}{}\n\n",
            o.returns,
            common::sig(o.period, 9),
            common::sig(o.spectral_radius, 7),
            common::enum_name(o.stability),
            mu.join(" "),
            o.multiplier_accuracy
                .map_or(String::new(), |a| format!(" (accuracy {a:.1e})"))
        ));
    }
    s.push_str("Period-one orbits found from the run\n\n");
    let rows: Vec<Vec<String>> = st
        .symmetric
        .iter()
        .map(|o| ("symmetric", o))
        .chain(st.one_sided.iter().map(|o| ("one-sided", o)))
        .map(|(kind, o)| {
            let mu: Vec<String> = o
                .multipliers
                .iter()
                .map(|m| format!("{}{:+.3e}j", common::sig(m.re, 6), m.im))
                .collect();
            vec![
                kind.to_string(),
                common::sig(o.amplitude / u, 7),
                common::sig(o.peak / u, 7),
                common::sig(o.bias / u, 7),
                common::sig(o.w, 7),
                common::sig(o.spectral_radius, 7),
                mu.join(" "),
            ]
        })
        .collect();
    let engine = l.element.is_engine();
    let [amplitude, peak, bias] = if engine {
        ["sigma", "sigma_peak", "bias_sigma"]
    } else {
        ["amplitude", "peak", "bias"]
    };
    s.push_str(&common::to_table(
        &[
            "kind",
            amplitude,
            peak,
            bias,
            "w_rad_s",
            "spectral_radius",
            "multipliers",
        ],
        &rows,
    ));
    let done = &st.residences[..st.residences.len().saturating_sub(1)];
    s.push_str(&format!("\nResidences: {} completed", done.len()));
    if let Some([a, b]) = st.classification.residence_means {
        s.push_str(&format!(
            ", mean duration {} s (first half), {} s (second half)",
            common::sig(a, 6),
            common::sig(b, 6)
        ));
    }
    s.push_str("\n\nBand to design against (per return, after the transient)\n\n");
    let mut rows = vec![band_row(
        "amplitude_peak",
        "half peak-to-peak of e, input units",
        &st.bands.amplitude,
    )];
    if let Some(b) = &st.bands.sigma {
        rows.push(band_row(
            "sigma_peak",
            "half peak-to-peak of beta_c / beta_l",
            b,
        ));
    }
    if let Some(b) = &st.bands.beta_deg {
        rows.push(band_row("beta_max_deg", "largest |beta|, deg", b));
    }
    if let Some(b) = &st.bands.theta_deg {
        rows.push(band_row("theta_max_deg", "largest |theta|, deg", b));
    }
    s.push_str(&common::to_table(
        &["measure", "min", "p01", "p99", "max", "meaning"],
        &rows,
    ));
    s
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    let settings = AttractorSettings {
        time: args.time,
        transient: args.transient,
        tolerances: Tolerances::relative(args.rtol),
        ..AttractorSettings::default()
    };
    settings.validate()?;
    let mut r = time_domain::resolve(&args.lp, &args.vehicle, &args.looparg)?;
    if let Some(tau) = args.delay {
        dfstab::delay::check_delay(tau)?;
        r.base = r.base.with_delay(tau)?;
    }
    r.base = args.history.apply(r.base)?;
    if r.gains.len() != 1 {
        anyhow::bail!("attractor studies one gain: give one value of --gain");
    }
    let l = r.base;
    limits::check_attractor(args.time, args.transient, time_domain::wn_of(&l))?;
    let tl = dfstab::time::attractor::study_loop(&l)?;
    let init = time_domain::start(&l, &tl, &args.start)?;
    // The output file is opened first, so that a path that cannot be written fails at once.
    let context = |path: &std::path::Path| format!("--return-map {}", path.display());
    let file = match &args.return_map {
        Some(path) => Some(OutFile::create(path).with_context(|| context(path))?),
        None => None,
    };
    let st = study(&l, &init, &settings)?;
    if let (Some(mut file), Some(path)) = (file, &args.return_map) {
        let mut text = String::from(if l.element.is_engine() {
            "k,bias_sigma_k,bias_sigma_k1\n"
        } else {
            "k,bias_k,bias_k1\n"
        });
        for (k, [a, b]) in st.return_map.iter().enumerate() {
            text.push_str(&format!("{k},{a},{b}\n"));
        }
        file.write(text.as_bytes());
        file.finish().with_context(|| context(path))?;
    }
    match args.format {
        Format::Json => common::print(&common::to_json(&serde_json::json!({
            "loops": [{"loop": crate::resolve::summary(&l), "gain": l.gain.value, "attractor": st}],
        }))?),
        Format::Csv => {
            let ly = &st.lyapunov;
            let b = &st.bands.amplitude;
            let mut header = vec![
                "loop",
                "gain",
                "kind",
                "lambda_benettin",
                "lambda_benettin_half",
                "lambda_tangent",
                "lambda_tangent_half",
                "returns",
                "settled_returns",
                "settled_period_s",
                "settled_spectral_radius",
                "amplitude_peak_min",
                "amplitude_peak_p01",
                "amplitude_peak_p99",
                "amplitude_peak_max",
            ];
            let mut row = vec![
                "0".to_string(),
                common::num(l.gain.value),
                common::enum_name(st.classification.kind),
                common::num(ly.benettin),
                common::num(ly.benettin_half),
                common::num(ly.tangent),
                common::num(ly.tangent_half),
                st.returns.to_string(),
                st.settled
                    .as_ref()
                    .map_or(String::new(), |o| o.returns.to_string()),
                st.settled
                    .as_ref()
                    .map_or(String::new(), |o| common::num(o.period)),
                st.settled
                    .as_ref()
                    .map_or(String::new(), |o| common::num(o.spectral_radius)),
                common::num(b.min),
                common::num(b.p01),
                common::num(b.p99),
                common::num(b.max),
            ];
            for (names, band) in [
                (
                    [
                        "sigma_peak_min",
                        "sigma_peak_p01",
                        "sigma_peak_p99",
                        "sigma_peak_max",
                    ],
                    &st.bands.sigma,
                ),
                (
                    [
                        "beta_max_deg_min",
                        "beta_max_deg_p01",
                        "beta_max_deg_p99",
                        "beta_max_deg_max",
                    ],
                    &st.bands.beta_deg,
                ),
                (
                    [
                        "theta_max_deg_min",
                        "theta_max_deg_p01",
                        "theta_max_deg_p99",
                        "theta_max_deg_max",
                    ],
                    &st.bands.theta_deg,
                ),
            ] {
                if let Some(b) = band {
                    header.extend(names);
                    row.extend([b.min, b.p01, b.p99, b.max].map(common::num));
                }
            }
            common::print(&common::to_csv(&header, &[row])?)
        }
        Format::Table => common::print(&table(args, &l, &st)),
    }
}
