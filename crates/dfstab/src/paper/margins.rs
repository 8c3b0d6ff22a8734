//! The report's margins section (issue 23): the margins of the paper's loop with its stops by
//! every kind ([`crate::margins`]: linear, describing function, time domain, exact) for the worked
//! example and a few linearly stable designs of the figure-12 grid, side by side.
//!
//! Each design is `(xi, a0, wn)` at the report's stop angle, with its rate gain `a1` given
//! (the worked example, `a1 = 35`) or at the geometric middle of the stable `a1` interval of that
//! `(a0, wn)` (so that its margins up and down are comparable). The settings are those of
//! `dfstab margins --time --exact` (amplitude 1: `sigma <= 1` for the describing function, the start
//! `e(0) = beta_l` for the runs): every row is reproduced by
//! `dfstab margins --time --exact --xi XI --a0 A0 --wn WN --a1 A1 --beta-limit BL`.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::feedback::Loop;
use crate::margins::{ExactMarginSettings, MarginSet, MarginSettings, TimeMarginSettings};
use crate::vehicle::Vehicle;

use super::Parameters;

/// One design's margins.
#[derive(Debug, Clone, Serialize)]
pub struct DesignMargins {
    /// Engine damping ratio.
    pub xi: f64,
    /// Attitude gain.
    pub a0: f64,
    /// Engine natural frequency, rad/s.
    pub wn: f64,
    /// Rate gain, s.
    pub a1: f64,
    /// The stable `a1` interval the rate gain was taken from (`None` for a given `a1`).
    pub a1_interval: Option<(f64, f64)>,
    /// Every kind of margin at `a1`.
    pub margins: MarginSet,
}

/// The rate gain of design `(a0, wn)`: `a1` when given, else the geometric middle of the first
/// bounded stable interval of `a1`.
fn rate_gain(
    vehicle: &Vehicle,
    par: &Parameters,
    (xi, a0, wn): (f64, f64, f64),
    a1: Option<f64>,
) -> Result<(f64, Option<(f64, f64)>)> {
    if let Some(a1) = a1 {
        return Ok((a1, None));
    }
    let l = Loop::lester(vehicle, a0, 1.0, xi, wn, par.beta_limit_deg)?;
    let iv = l
        .stable_gains()?
        .stable
        .into_iter()
        .find_map(|iv| iv.hi.map(|hi| (iv.lo.max(0.0), hi)))
        .filter(|(lo, _)| *lo > 0.0)
        .ok_or_else(|| {
            Error::invalid(
                "margin_designs",
                a0,
                format!("design (xi {xi}, a0 {a0}, wn {wn}) has no bounded stable a1 interval"),
            )
        })?;
    Ok(((iv.0 * iv.1).sqrt(), Some(iv)))
}

/// The margins of every design of `par.margin_designs` (in parallel).
pub(super) fn design_margins(vehicle: &Vehicle, par: &Parameters) -> Result<Vec<DesignMargins>> {
    use rayon::prelude::*;
    let settings = MarginSettings::new(par.margin_amplitude)
        .with_time(TimeMarginSettings::default())
        .with_exact(ExactMarginSettings::default());
    par.margin_designs
        .par_iter()
        .map(|&(xi, a0, wn, a1)| {
            let (a1, a1_interval) = rate_gain(vehicle, par, (xi, a0, wn), a1)?;
            let l = Loop::lester(vehicle, a0, a1, xi, wn, par.beta_limit_deg)?;
            let margins = l.margins(&settings).map_err(|e| Error::Context {
                what: format!("margins of xi {xi}, a0 {a0}, wn {wn}, a1 {a1}"),
                source: Box::new(e),
            })?;
            Ok(DesignMargins {
                xi,
                a0,
                wn,
                a1,
                a1_interval,
                margins,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn designs_sit_mid_interval_and_carry_every_kind() {
        let mut par = Parameters::paper(45.0);
        par.margin_designs = vec![(0.4, 10.0, 2.0, None), (0.4, 20.0, 2.0, Some(35.0))];
        let d = design_margins(&Vehicle::max_q(), &par).unwrap();
        assert_eq!(d.len(), 2);
        let (lo, hi) = d[0].a1_interval.unwrap();
        // The figure-8 boundary of a0 = 10, wn = 2 (dfstab linear: 4.75952 to 18.3672).
        assert!(
            (lo - 4.75952).abs() < 1e-4 && (hi - 18.3672).abs() < 1e-4,
            "{lo} {hi}"
        );
        assert!((d[0].a1 - (lo * hi).sqrt()).abs() < 1e-12);
        let kinds: Vec<&str> = d[0].margins.summary().iter().map(|k| k.kind).collect();
        assert_eq!(kinds, ["linear", "describing_function", "time", "exact"]);
        // The worked example is linearly unstable: no linear margin, and the runs do not settle.
        assert_eq!(d[1].a1_interval, None);
        let s = d[1].margins.summary();
        assert_eq!((s[0].gain_up_db, s[0].delay_s), (None, None));
        assert_eq!((s[2].gain_up_db, s[2].delay_s), (None, None));
        assert_eq!((s[3].gain_up_db, s[3].delay_s), (None, None));
        // A design without a stable interval is refused, naming it.
        par.margin_designs = vec![(0.4, 20.0, 2.0, None)];
        let e = design_margins(&Vehicle::max_q(), &par).unwrap_err();
        assert!(e.to_string().contains("a0 20"), "{e}");
    }
}
