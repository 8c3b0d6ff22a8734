//! Every kind of margin of one loop at one gain, side by side: what `dfstab margins`, Python's
//! `Loop.margins()`, the report's margins section and the studies' margin columns all show.
//!
//! [`Loop::margins`] runs the kinds the settings ask for ([`MarginSettings`]): the linear margins
//! (absent for an element without a small-signal gain, the relays), the describing-function
//! margins, and, when asked, the time-domain ones. [`MarginSet::summary`] reduces each kind to the
//! three numbers a requirement states (the upward and the downward gain margin in dB, the delay
//! margin in s), so that the kinds can be compared in one table or one figure.

use serde::{Deserialize, Serialize};

use crate::delay::DelayMargin;
use crate::error::Result;
use crate::feedback::Loop;

use super::{
    DfMargins, ExactMarginSettings, ExactMargins, LinearMargins, TimeMarginSettings, TimeMargins,
    TimeSearch,
};

/// Which margins [`Loop::margins`] computes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MarginSettings {
    /// Largest amplitude ratio `sigma` of the describing-function margins' limit cycles.
    pub amplitude: f64,
    /// The time-domain margins' settings (their disturbance is [`Self::amplitude`] too), or
    /// `None` for no time-domain margins.
    pub time: Option<TimeMarginSettings>,
    /// The exact margins' settings (their amplitude becomes [`Self::amplitude`]), or `None` for
    /// no exact margins.
    #[serde(default)]
    pub exact: Option<ExactMarginSettings>,
}

impl MarginSettings {
    /// Linear and describing-function margins for amplitudes up to `amplitude`.
    pub fn new(amplitude: f64) -> Self {
        MarginSettings {
            amplitude,
            time: None,
            exact: None,
        }
    }

    /// The same with the exact margins of `exact` (whose amplitude becomes this one).
    pub fn with_exact(mut self, exact: ExactMarginSettings) -> Self {
        self.exact = Some(ExactMarginSettings {
            runs: TimeMarginSettings {
                amplitude: self.amplitude,
                ..exact.runs
            },
            ..exact
        });
        self
    }

    /// The same with the time-domain margins of `time` (whose amplitude becomes this one).
    pub fn with_time(mut self, time: TimeMarginSettings) -> Self {
        self.time = Some(TimeMarginSettings {
            amplitude: self.amplitude,
            ..time
        });
        self
    }

    /// Checks the settings; the error names the first bad field.
    pub fn validate(&self) -> Result<()> {
        crate::error::require_positive("amplitude", self.amplitude)?;
        if let Some(t) = &self.time {
            t.validate()?;
        }
        match &self.exact {
            Some(x) => x.validate(),
            None => Ok(()),
        }
    }
}

/// The margins of one loop at one gain (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MarginSet {
    /// The loop's gain.
    pub gain: f64,
    /// The linear margins; `None` for an element without a small-signal gain (the relays).
    pub linear: Option<LinearMargins>,
    /// The describing-function margins.
    pub describing_function: DfMargins,
    /// The time-domain margins, when asked for.
    pub time: Option<TimeMargins>,
    /// The exact margins, when asked for.
    pub exact: Option<ExactMargins>,
}

/// One kind of margin reduced to three numbers ([`MarginSet::summary`]); `None` where the kind
/// has no finite margin (unstable at the nominal point, no limit cycle or no unsettled run up to
/// the bound, no delay simulation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MarginSummary {
    /// `linear`, `describing_function`, `time` or `exact`.
    pub kind: &'static str,
    /// The upward gain margin, dB (> 0).
    pub gain_up_db: Option<f64>,
    /// The downward gain margin, dB (< 0).
    pub gain_down_db: Option<f64>,
    /// The delay margin (the smallest extra delay that destabilises), s.
    pub delay_s: Option<f64>,
}

fn db(factor: f64) -> f64 {
    20.0 * factor.log10()
}

fn bracket(s: &TimeSearch) -> Option<f64> {
    match s {
        TimeSearch::Bracket { value, .. } => Some(*value),
        _ => None,
    }
}

impl MarginSet {
    /// Each kind computed, in the order linear, describing function, time, exact (module docs).
    pub fn summary(&self) -> Vec<MarginSummary> {
        let mut out = Vec::with_capacity(4);
        if let Some(m) = &self.linear {
            out.push(MarginSummary {
                kind: "linear",
                gain_up_db: m.gain_up.map(|g| g.db),
                gain_down_db: m.gain_down.map(|g| g.db),
                delay_s: match m.delay_margin {
                    DelayMargin::Extra { delay, .. } => Some(delay),
                    _ => None,
                },
            });
        }
        let d = &self.describing_function;
        out.push(MarginSummary {
            kind: "describing_function",
            gain_up_db: d.gain_up.map(|g| g.db),
            gain_down_db: d.gain_down.map(|g| g.db),
            delay_s: d.delay.map(|x| x.extra_delay),
        });
        if let Some(t) = &self.time {
            out.push(MarginSummary {
                kind: "time",
                gain_up_db: bracket(&t.gain_up).map(db),
                gain_down_db: bracket(&t.gain_down).map(db),
                delay_s: bracket(&t.delay),
            });
        }
        if let Some(x) = &self.exact {
            out.push(MarginSummary {
                kind: "exact",
                gain_up_db: x.gain_up.value().map(db),
                gain_down_db: x.gain_down.value().map(db),
                delay_s: x.delay.value(),
            });
        }
        out
    }
}

impl Loop {
    /// Every margin `s` asks for, at the loop's gain and delay (module docs).
    ///
    /// # Errors
    ///
    /// Bad settings (naming the field), and the errors of [`Loop::linear_margins`],
    /// [`Loop::df_margins`] and [`Loop::time_margins`].
    pub fn margins(&self, s: &MarginSettings) -> Result<MarginSet> {
        s.validate()?;
        // Relays have no linearisation: their linear margins are undefined.
        let linear = match self.linearisation() {
            Ok(_) => Some(self.linear_margins()?),
            Err(_) => None,
        };
        let time = match &s.time {
            Some(t) => Some(self.time_margins(&TimeMarginSettings {
                amplitude: s.amplitude,
                ..*t
            })?),
            None => None,
        };
        let describing_function = self.df_margins(s.amplitude)?;
        let exact = match &s.exact {
            Some(x) => Some(self.exact_margins(
                linear.as_ref(),
                &describing_function,
                &ExactMarginSettings {
                    runs: TimeMarginSettings {
                        amplitude: s.amplitude,
                        ..x.runs
                    },
                    ..*x
                },
            )?),
            None => None,
        };
        Ok(MarginSet {
            gain: self.linear.k,
            linear,
            describing_function,
            time,
            exact,
        })
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // the set must hold the kinds' own values, bit for bit
mod tests {
    use super::*;
    use crate::vehicle::Vehicle;

    fn design() -> Loop {
        // A linearly stable design of the paper's vehicle (a0 = 10, wn = 2: a1 in (4.76, 18.37)).
        Loop::lester(&Vehicle::max_q(), 10.0, 10.0, 0.4, 2.0, 90.0).unwrap()
    }

    #[test]
    fn the_set_is_the_kinds_computed_one_by_one() {
        let l = design();
        let t = TimeMarginSettings {
            t_end: 100.0,
            resolution: 1e-2,
            ..TimeMarginSettings::default()
        };
        let m = l.margins(&MarginSettings::new(0.5).with_time(t)).unwrap();
        assert_eq!(m.gain, 10.0);
        assert_eq!(m.linear.as_ref(), Some(&l.linear_margins().unwrap()));
        assert_eq!(m.describing_function, l.df_margins(0.5).unwrap());
        let alone = l
            .time_margins(&TimeMarginSettings {
                amplitude: 0.5,
                ..t
            })
            .unwrap();
        assert_eq!(m.time.as_ref(), Some(&alone));
        let s = m.summary();
        assert_eq!(
            s.iter().map(|k| k.kind).collect::<Vec<_>>(),
            ["linear", "describing_function", "time"]
        );
        let lin = m.linear.unwrap();
        assert_eq!(s[0].gain_up_db, Some(lin.gain_up.unwrap().db));
        assert_eq!(s[0].gain_down_db, Some(lin.gain_down.unwrap().db));
        match lin.delay_margin {
            DelayMargin::Extra { delay, .. } => assert_eq!(s[0].delay_s, Some(delay)),
            other => panic!("a stable design has a delay margin, not {other:?}"),
        }
        match alone.gain_up {
            TimeSearch::Bracket { value, .. } => {
                assert_eq!(s[2].gain_up_db, Some(20.0 * value.log10()))
            }
            other => panic!("the time-domain search brackets the upward margin, not {other:?}"),
        }
        // The describing function's upward margin is the linear one (the element is linear
        // near zero amplitude, where the first cycle appears) to the search's tolerance.
        let (d, li) = (s[1].gain_up_db.unwrap(), s[0].gain_up_db.unwrap());
        assert!((d - li).abs() < 1e-2, "{d} vs {li}");
    }

    #[test]
    fn an_unstable_design_has_no_linear_margin_and_bad_settings_are_refused() {
        // The worked example (a0 = 20, wn = 2) is linearly unstable at every a1.
        let l = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 90.0).unwrap();
        let m = l.margins(&MarginSettings::new(1.0)).unwrap();
        let s = m.summary();
        assert_eq!(s.len(), 2);
        assert_eq!(
            (s[0].gain_up_db, s[0].gain_down_db, s[0].delay_s),
            (None, None, None)
        );
        let e = l.margins(&MarginSettings::new(-1.0)).unwrap_err();
        assert!(e.to_string().contains("`amplitude` = -1"), "{e}");
        let e = l
            .margins(&MarginSettings::new(1.0).with_time(TimeMarginSettings {
                max_runs: 2,
                ..TimeMarginSettings::default()
            }))
            .unwrap_err();
        assert!(e.to_string().contains("`max_runs` = 2"), "{e}");
    }
}
