//! Describing functions of the static nonlinearities (library module `dfstab::statics`) over a list
//! of input amplitudes, as a table, CSV or JSON.
//!
//! Convention: input `x = A sin(wt)`, `N(A) = (b1 + j a1)/A` from the output's fundamental
//! `b1 sin + a1 cos`, so a lag is a negative phase. `inv_*` are the magnitude and phase of `1/N`
//! (the critical locus `-1/N` has the same magnitude and phase `inv_phase_deg - 180`); they are
//! empty (CSV), `-` (table) or `null` (JSON) where `N = 0`.

use anyhow::{bail, Context};
use dfstab::labels::StaticKind;
use dfstab::statics::{DescribingPoint, StaticNonlinearity};
use serde::Serialize;

use crate::common::{self, Format, NumList};

/// The static nonlinearity, by its kebab-case name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
#[value(rename_all = "kebab-case")]
pub enum NonlinearityKind {
    /// Ideal saturation: slope `--slope` up to the breakpoint `--limit`.
    Saturation,
    /// Dead zone of half-width `--limit`, slope `--slope` beyond.
    DeadZone,
    /// Ideal relay with output `+-level`.
    Relay,
    /// Relay with output `+-level` switching at `x = +-limit` (hysteresis half-width).
    RelayHysteresis,
    /// Backlash of slope `--slope` and half-gap `--limit` (total gap twice that).
    Backlash,
    /// The element `y = sin(x)`: `N = 2 J1(A)/A`.
    Sine,
}

impl NonlinearityKind {
    fn to_lib(self) -> StaticKind {
        match self {
            NonlinearityKind::Saturation => StaticKind::Saturation,
            NonlinearityKind::DeadZone => StaticKind::DeadZone,
            NonlinearityKind::Relay => StaticKind::Relay,
            NonlinearityKind::RelayHysteresis => StaticKind::RelayHysteresis,
            NonlinearityKind::Backlash => StaticKind::Backlash,
            NonlinearityKind::Sine => StaticKind::Sine,
        }
    }

    /// What `--limit` means for this kind, or `None` if the kind does not use it.
    fn limit_meaning(self) -> Option<&'static str> {
        match self {
            NonlinearityKind::Saturation => Some("the saturation breakpoint"),
            NonlinearityKind::DeadZone => Some("the dead-zone half-width"),
            NonlinearityKind::RelayHysteresis => Some("the hysteresis half-width"),
            NonlinearityKind::Backlash => Some("the backlash half-gap"),
            NonlinearityKind::Relay | NonlinearityKind::Sine => None,
        }
    }
}

/// Options of the static describing-function listing.
#[derive(Debug, Clone, clap::Args)]
pub struct StaticArgs {
    /// The static nonlinearity.
    #[arg(long, value_enum, value_name = "KIND")]
    pub nonlinearity: NonlinearityKind,
    /// Input amplitudes A of x = A sin(wt): `a,b,c`, `start:stop:step` or a mix; each > 0 (and
    /// > --limit for relay-hysteresis).
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    pub amplitude: NumList,
    /// Slope k of saturation, dead-zone and backlash.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub slope: f64,
    /// Saturation breakpoint, dead-zone half-width, hysteresis half-width (switching at +-limit) or
    /// backlash half-gap (total gap 2*limit); in the input's units. Required by those four kinds,
    /// refused by relay and sine.
    #[arg(long, allow_negative_numbers = true)]
    pub limit: Option<f64>,
    /// Output level M of relay and relay-hysteresis.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub level: f64,
}

/// One output row: the nonlinearity's name and the library's point.
#[derive(Debug, Clone, Serialize)]
struct Row {
    nonlinearity: &'static str,
    #[serde(flatten)]
    point: DescribingPoint,
}

#[derive(Debug, Serialize)]
struct Output {
    points: Vec<Row>,
}

const HEADER: [&str; 8] = [
    "nonlinearity",
    "amplitude",
    "n_re",
    "n_im",
    "n_mag",
    "n_phase_deg",
    "inv_mag",
    "inv_phase_deg",
];

/// Checks the options and builds the element (first stage: what the user typed).
fn element(args: &StaticArgs) -> anyhow::Result<StaticNonlinearity> {
    let kind = args.nonlinearity;
    let limit = match (kind.limit_meaning(), args.limit) {
        (Some(meaning), None) => {
            bail!(
                "--limit is required for --nonlinearity {}: it is {meaning}",
                kind.to_lib()
            )
        }
        (None, Some(_)) => bail!("--limit is not used by --nonlinearity {}", kind.to_lib()),
        (_, limit) => limit.unwrap_or(0.0),
    };
    let nl = StaticNonlinearity::from_kind(kind.to_lib(), args.slope, limit, args.level);
    match kind.limit_meaning() {
        Some(meaning) => nl.with_context(|| format!("--limit is {meaning}")),
        None => nl.map_err(anyhow::Error::from),
    }
}

/// Computes the rows (second stage: the configured element over the amplitudes).
fn rows(args: &StaticArgs) -> anyhow::Result<Vec<Row>> {
    let nl = element(args)?;
    if args.amplitude.0.is_empty() {
        bail!("--amplitude: the list is empty");
    }
    let name = nl.kind().name();
    let points = nl
        .sweep(&args.amplitude.0)
        .with_context(|| format!("--nonlinearity {name}"))?;
    Ok(points
        .into_iter()
        .map(|point| Row {
            nonlinearity: name,
            point,
        })
        .collect())
}

/// Formats the rows as `format` asks.
fn render(rows: Vec<Row>, format: Format) -> anyhow::Result<String> {
    let cells = |num: &dyn Fn(f64) -> String, missing: &str| -> Vec<Vec<String>> {
        rows.iter()
            .map(|r| {
                let p = &r.point;
                let opt = |x: Option<f64>| x.map_or_else(|| missing.to_string(), num);
                vec![
                    r.nonlinearity.to_string(),
                    num(p.amplitude),
                    num(p.value.n.re),
                    num(p.value.n.im),
                    num(p.value.n_mag()),
                    num(p.value.n_phase_deg()),
                    opt(p.value.inv_mag()),
                    opt(p.value.inv_phase_deg()),
                ]
            })
            .collect()
    };
    match format {
        Format::Table => Ok(common::to_table(
            &HEADER,
            &cells(&|x| common::sig(x, 6), "-"),
        )),
        Format::Csv => common::to_csv(&HEADER, &cells(&common::num, "")),
        Format::Json => common::to_json(&Output { points: rows }),
    }
}

/// Prints the describing function of the chosen static nonlinearity at every amplitude.
pub fn run(args: &StaticArgs, format: Format) -> anyhow::Result<()> {
    let n = args.amplitude.0.len() as u128;
    let what = format!("--amplitude list of {n} values");
    crate::limits::check(&what, n, crate::limits::POINTS)?;
    crate::limits::check_memory(&what, n, 500)?;
    let text = render(rows(args)?, format)?;
    common::print(&text)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(kind: NonlinearityKind, amplitude: &str, limit: Option<f64>) -> StaticArgs {
        StaticArgs {
            nonlinearity: kind,
            amplitude: amplitude.parse().unwrap(),
            slope: 1.0,
            limit,
            level: 1.0,
        }
    }

    #[derive(Debug, clap::Parser)]
    struct Wrapper {
        #[command(flatten)]
        args: StaticArgs,
    }

    #[test]
    fn clap_parses_kebab_case_kinds_and_number_lists() {
        use clap::Parser;
        let w = Wrapper::try_parse_from([
            "x",
            "--nonlinearity",
            "relay-hysteresis",
            "--amplitude",
            "1:2:0.5,4",
            "--limit",
            "0.5",
        ])
        .unwrap();
        assert_eq!(w.args.nonlinearity, NonlinearityKind::RelayHysteresis);
        assert_eq!(w.args.amplitude.0, vec![1.0, 1.5, 2.0, 4.0]);
        assert!((w.args.slope - 1.0).abs() <= 0.0 && (w.args.level - 1.0).abs() <= 0.0);
        for name in ["saturation", "dead-zone", "relay", "backlash", "sine"] {
            let w = Wrapper::try_parse_from(["x", "--nonlinearity", name, "--amplitude", "1"]);
            assert_eq!(w.unwrap().args.nonlinearity.to_lib().name(), name);
        }
        assert!(
            Wrapper::try_parse_from(["x", "--nonlinearity", "deadzone", "--amplitude", "1"])
                .is_err()
        );
    }

    #[test]
    fn csv_has_the_header_and_one_row_per_amplitude() {
        let a = args(NonlinearityKind::Saturation, "0.5,1:3:1", Some(1.0));
        let text = render(rows(&a).unwrap(), Format::Csv).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], HEADER.join(","));
        assert_eq!(lines.len(), 5);
        assert!(
            lines[1].starts_with("saturation,0.5,1,0,1,0,1,"),
            "{}",
            lines[1]
        );
    }

    #[test]
    fn json_has_points_and_null_inverse_where_n_is_zero() {
        let a = args(NonlinearityKind::DeadZone, "0.5,2", Some(1.0));
        let text = render(rows(&a).unwrap(), Format::Json).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let pts = v["points"].as_array().unwrap();
        assert_eq!(pts.len(), 2);
        assert_eq!(pts[0]["nonlinearity"], "dead-zone");
        assert!(pts[0]["inv_mag"].is_null());
        assert!(pts[1]["inv_mag"].as_f64().unwrap() > 1.0);
    }

    #[test]
    fn table_shows_the_lag_of_the_hysteretic_relay() {
        let a = args(NonlinearityKind::RelayHysteresis, "1", Some(0.5));
        let text = render(rows(&a).unwrap(), Format::Table).unwrap();
        assert!(text.contains("relay-hysteresis"));
        assert!(text.contains("-30.0000"), "{text}");
    }

    #[test]
    fn bad_options_are_errors_naming_the_option() {
        let missing = rows(&args(NonlinearityKind::Backlash, "1", None)).unwrap_err();
        assert!(
            missing.to_string().contains("--limit is required"),
            "{missing}"
        );
        let unused = rows(&args(NonlinearityKind::Sine, "1", Some(1.0))).unwrap_err();
        assert!(unused.to_string().contains("not used"), "{unused}");
        let negative = rows(&args(NonlinearityKind::Saturation, "1", Some(-1.0))).unwrap_err();
        assert!(
            format!("{negative:#}").contains("breakpoint"),
            "{negative:#}"
        );
        let never = rows(&args(NonlinearityKind::RelayHysteresis, "0.2", Some(0.5))).unwrap_err();
        assert!(format!("{never:#}").contains("amplitude"), "{never:#}");
        let zero = rows(&args(NonlinearityKind::Relay, "0", None)).unwrap_err();
        assert!(format!("{zero:#}").contains("amplitude"), "{zero:#}");
    }
}
