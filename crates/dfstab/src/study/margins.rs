//! The margin columns of a study (`[analyses] margins = true`, `time_margins = true`,
//! `exact_margins = true`): each
//! case's margins by every kind asked ([`crate::feedback::Loop::margins`]), reduced to the numbers
//! a requirement states ([`crate::margins::MarginSet::summary`]), and per flight condition and gain
//! set the worst dispersed case of each.
//!
//! "Worst" is the smallest margin: the smallest upward gain margin (dB), the downward one
//! closest to 0 dB, the smallest phase margin, the smallest delay margin. A case without a finite
//! margin of a kind (linearly unstable, or no limit cycle up to the amplitude, or every run
//! settling up to the bound) has an empty cell and does not enter that column's extreme; the
//! unstable cases are the summary's `worst` outcome already.

use serde::{Deserialize, Serialize};

use crate::margins::MarginSet;

/// The names of the margin columns, in order ([`CaseMargins::values`]).
pub const COLUMNS: [&str; 13] = [
    "gm_up_db",
    "gm_down_db",
    "pm_deg",
    "dm_s",
    "df_gm_up_db",
    "df_gm_down_db",
    "df_dm_s",
    "time_gm_up_db",
    "time_gm_down_db",
    "time_dm_s",
    "exact_gm_up_db",
    "exact_gm_down_db",
    "exact_dm_s",
];

/// One case's margins (every field `None` when the study asks for none).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct CaseMargins {
    /// Linear upward gain margin, dB.
    pub gm_up_db: Option<f64>,
    /// Linear downward gain margin, dB (negative).
    pub gm_down_db: Option<f64>,
    /// The linear phase margin of the smallest magnitude over the gain crossovers, degrees (the
    /// stable loop of an open-loop unstable vehicle also has a crossover with a large negative
    /// phase margin at low frequency; the delay margin `dm_s` accounts for every crossover).
    pub pm_deg: Option<f64>,
    /// Linear delay margin, s.
    pub dm_s: Option<f64>,
    /// Describing-function upward gain margin, dB.
    pub df_gm_up_db: Option<f64>,
    /// Describing-function downward gain margin, dB.
    pub df_gm_down_db: Option<f64>,
    /// Describing-function delay margin, s.
    pub df_dm_s: Option<f64>,
    /// Time-domain upward gain margin, dB.
    pub time_gm_up_db: Option<f64>,
    /// Time-domain downward gain margin, dB.
    pub time_gm_down_db: Option<f64>,
    /// Time-domain delay margin, s.
    pub time_dm_s: Option<f64>,
    /// Exact upward gain margin, dB.
    pub exact_gm_up_db: Option<f64>,
    /// Exact downward gain margin, dB.
    pub exact_gm_down_db: Option<f64>,
    /// Exact delay margin, s.
    pub exact_dm_s: Option<f64>,
}

impl CaseMargins {
    /// The columns of `m`.
    pub fn of(m: &MarginSet) -> Self {
        let mut c = CaseMargins::default();
        for s in m.summary() {
            let three = (s.gain_up_db, s.gain_down_db, s.delay_s);
            match s.kind {
                "linear" => (c.gm_up_db, c.gm_down_db, c.dm_s) = three,
                "describing_function" => (c.df_gm_up_db, c.df_gm_down_db, c.df_dm_s) = three,
                "time" => (c.time_gm_up_db, c.time_gm_down_db, c.time_dm_s) = three,
                _ => (c.exact_gm_up_db, c.exact_gm_down_db, c.exact_dm_s) = three,
            }
        }
        // The phase margin is the one column the summary does not reduce.
        c.pm_deg = m
            .linear
            .as_ref()
            .filter(|l| l.rhp_roots == 0)
            .and_then(|l| {
                l.phase_margins
                    .iter()
                    .map(|p| p.margin_deg)
                    .min_by(|a, b| a.abs().total_cmp(&b.abs()))
            });
        c
    }

    /// The values in [`COLUMNS`] order.
    pub fn values(&self) -> [Option<f64>; 13] {
        [
            self.gm_up_db,
            self.gm_down_db,
            self.pm_deg,
            self.dm_s,
            self.df_gm_up_db,
            self.df_gm_down_db,
            self.df_dm_s,
            self.time_gm_up_db,
            self.time_gm_down_db,
            self.time_dm_s,
            self.exact_gm_up_db,
            self.exact_gm_down_db,
            self.exact_dm_s,
        ]
    }

    /// The inverse of [`Self::values`].
    pub fn from_values(v: [Option<f64>; 13]) -> Self {
        CaseMargins {
            gm_up_db: v[0],
            gm_down_db: v[1],
            pm_deg: v[2],
            dm_s: v[3],
            df_gm_up_db: v[4],
            df_gm_down_db: v[5],
            df_dm_s: v[6],
            time_gm_up_db: v[7],
            time_gm_down_db: v[8],
            time_dm_s: v[9],
            exact_gm_up_db: v[10],
            exact_gm_down_db: v[11],
            exact_dm_s: v[12],
        }
    }
}

/// The worst value of one margin column over a gain set's dispersed cases, and its case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorstMargin {
    /// The column ([`COLUMNS`]).
    pub column: String,
    /// The worst value (module docs).
    pub value: f64,
    /// The case that has it (the smallest index among equal values).
    pub case: u64,
}

/// Whether `a` is a worse value of column `k` than `b`: smaller, except for the downward gain
/// margins, where closer to 0 dB (larger) is worse.
fn worse(k: usize, a: f64, b: f64) -> bool {
    if COLUMNS[k].contains("gm_down") {
        a > b
    } else {
        a < b
    }
}

/// Folds case `case`'s margins into the worst values so far (one entry per column that has a
/// value; independent of the order the cases come in).
pub fn fold_worst(worst: &mut Vec<WorstMargin>, case: u64, m: &CaseMargins) {
    for (k, v) in m.values().iter().enumerate() {
        let Some(v) = *v else { continue };
        let column = COLUMNS[k];
        match worst.iter_mut().find(|w| w.column == column) {
            Some(w) => {
                if worse(k, v, w.value) || (v.total_cmp(&w.value).is_eq() && case < w.case) {
                    (w.value, w.case) = (v, case);
                }
            }
            None => {
                let at = worst
                    .iter()
                    .position(|w| COLUMNS.iter().position(|c| *c == w.column) > Some(k))
                    .unwrap_or(worst.len());
                worst.insert(
                    at,
                    WorstMargin {
                        column: column.to_string(),
                        value: v,
                        case,
                    },
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_trip_and_the_worst_does_not_depend_on_the_order() {
        let a = CaseMargins {
            gm_up_db: Some(3.0),
            gm_down_db: Some(-9.0),
            dm_s: Some(0.3),
            ..Default::default()
        };
        let b = CaseMargins {
            gm_up_db: Some(2.0),
            gm_down_db: Some(-12.0),
            dm_s: Some(0.3),
            time_dm_s: Some(0.1),
            exact_dm_s: Some(0.2),
            ..Default::default()
        };
        assert_eq!(CaseMargins::from_values(b.values()), b);
        let (mut x, mut y) = (Vec::new(), Vec::new());
        fold_worst(&mut x, 4, &a);
        fold_worst(&mut x, 7, &b);
        fold_worst(&mut y, 7, &b);
        fold_worst(&mut y, 4, &a);
        assert_eq!(x, y);
        let get = |c: &str| x.iter().find(|w| w.column == c).unwrap().clone();
        assert_eq!((get("gm_up_db").value, get("gm_up_db").case), (2.0, 7));
        // Downward: closer to 0 dB is worse.
        assert_eq!((get("gm_down_db").value, get("gm_down_db").case), (-9.0, 4));
        // Equal values: the smaller case.
        assert_eq!((get("dm_s").value, get("dm_s").case), (0.3, 4));
        assert_eq!(get("time_dm_s").case, 7);
        // In column order, only the columns with a value.
        assert_eq!(
            x.iter().map(|w| w.column.as_str()).collect::<Vec<_>>(),
            ["gm_up_db", "gm_down_db", "dm_s", "time_dm_s", "exact_dm_s"]
        );
    }
}
