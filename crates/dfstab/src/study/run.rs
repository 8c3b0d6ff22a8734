//! Running a study: one [`CaseRow`] per case, computed from the case index alone, and the
//! [`Summary`] per flight condition and gain.
//!
//! [`run_cases`] evaluates a range of cases in chunks, in parallel on the rayon pool, and hands
//! each chunk's rows to a sink in case order, so output can be streamed with memory flat in the
//! number of cases. A case whose analysis fails (a dispersed vehicle that is degenerate, say) gives
//! a row with the error's message in [`CaseRow::error`] instead of stopping the study; such a case
//! counts as the worst outcome.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::dispersion::{deviations, Target};
use super::{Base, Study};
use crate::balance::{DfTable, Verdict};
use crate::error::Result;
use crate::feedback::{ElementDf, Loop};
use crate::nonlinearity::Element;
use crate::vehicle::Vehicle;

/// The result of one case: a row of the tidy output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseRow {
    /// Case index.
    pub case: u64,
    /// Flight condition index.
    pub condition: u32,
    /// Flight time, s.
    pub time: f64,
    /// Dispersion sample (0 = nominal).
    pub sample: u64,
    /// Attitude gain.
    pub a0: f64,
    /// Rate gain, s.
    pub a1: f64,
    /// The dispersed parameters' values in this case, in the study's dispersion order (NaN only
    /// where the case failed before they were known, with [`Self::error`] set).
    pub values: Vec<f64>,
    /// Whether the linearised loop is stable (`None` when the case failed).
    pub linear_stable: Option<bool>,
    /// Linear analysis: lower end of the stable interval of `a1` that holds `a1`.
    pub a1_low: Option<f64>,
    /// Linear analysis: its upper end (infinite when unbounded).
    pub a1_high: Option<f64>,
    /// Limit-cycle analysis: number of limit cycles found.
    pub cycles: Option<u32>,
    /// Limit-cycle analysis: the figure-11 verdict (`stable`, `stable_below`,
    /// `stable_limit_cycle`, `divergent`).
    pub verdict: Option<String>,
    /// The verdict's amplitude ratio (threshold or limit cycle).
    pub verdict_sigma: Option<f64>,
    /// The verdict's frequency, rad/s (stable limit cycle).
    pub verdict_w: Option<f64>,
    /// Linearly stable and no limit cycle (on an attracting branch) with `sigma <=` the study's
    /// amplitude.
    pub cycle_free: bool,
    /// Verification by simulation of a stable limit cycle ([`crate::verify::Agreement`],
    /// snake_case), or `not_checked: ...`.
    pub verify: Option<String>,
    /// The margins (`[analyses] margins = true`; every field empty otherwise).
    #[serde(flatten)]
    pub margins: super::margins::CaseMargins,
    /// Why the case failed, if it did.
    pub error: Option<String>,
}

/// The describing-function tables a chunk of cases uses.
enum Tables<'a> {
    Shared(&'a DfTable<'a, ElementDf>),
    PerSample(Vec<(u64, DfTable<'a, ElementDf>)>),
    None,
}

/// The engine of sample `sample` (dispersed where the study says so).
fn engine_of(study: &Study, devs: &[f64]) -> (f64, f64, f64) {
    let e = study.engine;
    let (mut xi, mut wn, mut bl) = (e.xi, e.wn, e.beta_limit_deg);
    for (d, dev) in study.dispersions.iter().zip(devs) {
        if let Target::Engine(name) = &d.target {
            match name.as_str() {
                "xi" => xi = d.apply(xi, *dev),
                "wn" => wn = d.apply(wn, *dev),
                _ => bl = d.apply(bl, *dev),
            }
        }
    }
    (xi, wn, bl)
}

fn set_coefficient(v: &mut Vehicle, i: usize, x: f64) {
    let slot = match i {
        0 => &mut v.normal_damping,
        1 => &mut v.normal_attitude,
        2 => &mut v.normal_attitude_rate,
        3 => &mut v.control_force,
        4 => &mut v.pitch_normal_rate,
        5 => &mut v.pitch_stiffness,
        6 => &mut v.pitch_damping,
        _ => &mut v.control_moment,
    };
    *slot = x;
}

/// The element's describing function for an engine.
fn engine_df(study: &Study, xi: f64, wn: f64, bl: f64) -> Result<ElementDf> {
    ElementDf::new(Element::engine(xi, wn, bl)?, study.analyses.every_branch)
}

/// Evaluates the cases `range` of `study` in chunks of `chunk` cases (in parallel within a
/// chunk) and gives each chunk's rows, in case order, to `sink`; `sink` returns `false` to stop.
/// The rows do not depend on the chunk size or the number of threads.
///
/// # Errors
///
/// The describing-function table cannot be built for the study's engine, or `sink` fails.
pub fn run_cases(
    study: &Study,
    range: std::ops::Range<u64>,
    chunk: u64,
    sink: &mut dyn FnMut(Vec<CaseRow>) -> Result<bool>,
) -> Result<()> {
    let chunk = chunk.max(1);
    let bx = crate::balance::SearchBox::default();
    let shared_df;
    let shared_table;
    let lc = study.analyses.limit_cycles;
    let dispersed = study.engine_dispersed();
    let shared = if lc && !dispersed {
        let e = study.engine;
        shared_df = engine_df(study, e.xi, e.wn, e.beta_limit_deg)?;
        shared_table = DfTable::new(&shared_df, bx)?;
        Some(&shared_table)
    } else {
        None
    };
    let mut lo = range.start;
    while lo < range.end {
        let hi = (lo + chunk).min(range.end);
        // Samples of this chunk whose engine is dispersed: one table each, built in parallel.
        let mut samples: Vec<u64> = Vec::new();
        if lc && dispersed {
            for c in lo..hi {
                let s = study.case_key(c).sample;
                if samples.last() != Some(&s) && !samples.contains(&s) {
                    samples.push(s);
                }
            }
        }
        let dfs: Vec<(u64, Result<ElementDf>)> = samples
            .par_iter()
            .map(|&s| {
                let df =
                    deviations(&study.dispersions, study.method, study.seed, s).and_then(|devs| {
                        let (xi, wn, bl) = engine_of(study, &devs);
                        engine_df(study, xi, wn, bl)
                    });
                (s, df)
            })
            .collect();
        let tables = match shared {
            Some(t) => Tables::Shared(t),
            None if lc => Tables::PerSample(
                dfs.par_iter()
                    .filter_map(|(s, df)| match df {
                        Ok(df) => DfTable::new(df, bx).ok().map(|t| (*s, t)),
                        Err(_) => None,
                    })
                    .collect(),
            ),
            None => Tables::None,
        };
        let rows: Vec<CaseRow> = (lo..hi)
            .into_par_iter()
            .map(|c| evaluate(study, c, &tables))
            .collect();
        if !sink(rows)? {
            return Ok(());
        }
        lo = hi;
    }
    Ok(())
}

/// Evaluates case `c` alone (its own describing-function table): what [`run_cases`] gives for it.
pub fn evaluate_case(study: &Study, c: u64) -> Result<CaseRow> {
    let mut out = None;
    run_cases(study, c..c + 1, 1, &mut |mut rows| {
        out = rows.pop();
        Ok(true)
    })?;
    out.ok_or_else(|| crate::error::Error::invalid("case", c as f64, "is not a case of the study"))
}

fn evaluate(study: &Study, c: u64, tables: &Tables<'_>) -> CaseRow {
    let key = study.case_key(c);
    let cond = &study.conditions[key.condition];
    let (a0, a1) = study.gains.get(key.gain);
    let mut row = CaseRow {
        case: c,
        condition: key.condition as u32,
        time: cond.time,
        sample: key.sample,
        a0,
        a1,
        values: vec![f64::NAN; study.dispersions.len()],
        linear_stable: None,
        a1_low: None,
        a1_high: None,
        cycles: None,
        verdict: None,
        verdict_sigma: None,
        verdict_w: None,
        cycle_free: false,
        verify: None,
        margins: Default::default(),
        error: None,
    };
    if let Err(e) = fill(study, key.sample, cond, tables, &mut row) {
        row.error = Some(e.to_string());
        row.cycle_free = false;
    }
    row
}

fn fill(
    study: &Study,
    sample: u64,
    cond: &super::Condition,
    tables: &Tables<'_>,
    row: &mut CaseRow,
) -> Result<()> {
    let devs = deviations(&study.dispersions, study.method, study.seed, sample)?;
    // Physical data first, then the coefficients, then the engine.
    let mut vehicle = match &cond.base {
        Base::Coefficients(v) => v.clone(),
        Base::Physical(p) => {
            let mut p = p.clone();
            for (k, (d, dev)) in study.dispersions.iter().zip(&devs).enumerate() {
                if let Target::Physical(name) = &d.target {
                    let nominal = p.get(name).unwrap_or(f64::NAN);
                    let x = d.apply(nominal, *dev);
                    p.set(name, x);
                    row.values[k] = x;
                }
            }
            p.vehicle()?
        }
    };
    let nominal = vehicle.values();
    for (k, (d, dev)) in study.dispersions.iter().zip(&devs).enumerate() {
        if let Target::Coefficient(i) = d.target {
            let x = d.apply(nominal[i], *dev);
            set_coefficient(&mut vehicle, i, x);
            row.values[k] = x;
        }
    }
    vehicle.validate()?;
    let (xi, wn, bl) = engine_of(study, &devs);
    for (k, d) in study.dispersions.iter().enumerate() {
        if let Target::Engine(name) = &d.target {
            row.values[k] = match name.as_str() {
                "xi" => xi,
                "wn" => wn,
                _ => bl,
            };
        }
    }
    let (a0, a1) = (row.a0, row.a1);
    let lp = if cond.bending.is_empty() {
        Loop::lester(&vehicle, a0, a1, xi, wn, bl)?
    } else {
        crate::loopfile::LoopSpec::Vehicle {
            plant: crate::plant::VehicleLoop {
                vehicle: vehicle.clone(),
                bending: cond.bending.clone(),
                slosh: vec![],
                filters: vec![],
                mass: None,
                delay: 0.0,
                history: Default::default(),
                actuator: Default::default(),
            },
            a0,
            a1,
            xi,
            wn,
            beta_limit_deg: bl,
        }
        .build()?
    };
    let mut linear_stable = None;
    if study.analyses.linear {
        let gs = lp.stable_gains()?;
        let iv = gs.stable.iter().find(|iv| iv.contains(a1));
        linear_stable = Some(iv.is_some());
        if let Some(iv) = iv {
            row.a1_low = Some(iv.lo);
            row.a1_high = Some(iv.hi.unwrap_or(f64::INFINITY));
        }
    }
    let mut cycle_free;
    if study.analyses.limit_cycles {
        let table = match tables {
            Tables::Shared(t) => *t,
            Tables::PerSample(v) => match v.iter().find(|(s, _)| *s == sample) {
                Some((_, t)) => t,
                None => {
                    // The table could not be built for this engine: say why.
                    let df = engine_df(study, xi, wn, bl)?;
                    DfTable::new(&df, crate::balance::SearchBox::default())?;
                    return Err(crate::error::Error::Numerical {
                        what: "describing-function table",
                        detail: "not built for this sample".into(),
                    });
                }
            },
            Tables::None => unreachable_table()?,
        };
        let case = lp.case_in(table)?;
        // The verdict's linear stability, so that verdict and region agree.
        let ls = case.linearly_stable.unwrap_or(false);
        linear_stable = Some(ls);
        row.cycles = Some(case.limit_cycles.cycles.len() as u32);
        let (name, sigma, w) = match case.verdict {
            Verdict::Stable => ("stable", None, None),
            Verdict::StableBelow { sigma } => ("stable_below", Some(sigma), None),
            Verdict::StableLimitCycle { sigma, w } => ("stable_limit_cycle", Some(sigma), Some(w)),
            Verdict::Divergent => ("divergent", None, None),
        };
        row.verdict = Some(name.to_string());
        row.verdict_sigma = sigma;
        row.verdict_w = w;
        cycle_free = ls
            && !case
                .limit_cycles
                .cycles
                .iter()
                .any(|lc| lc.df_attracting && lc.sigma <= study.analyses.amplitude);
        if study.analyses.verify {
            row.verify = Some(match case.verdict {
                Verdict::StableLimitCycle { sigma, w } => {
                    // Any vehicle the study builds (rigid or with bending modes) runs in the
                    // general time domain.
                    let mut settings = crate::verify::LoopVerifySettings::default();
                    settings.verify.find_orbits = false;
                    let r = crate::verify::verify_predictions(
                        &lp,
                        &[crate::verify::Prediction {
                            gain: a1,
                            sigma,
                            w,
                            stable: true,
                            branch: None,
                        }],
                        &settings,
                    )?;
                    agreement_name(r[0].verdict).to_string()
                }
                _ => "not_checked: no stable limit cycle".to_string(),
            });
        }
    } else {
        cycle_free = linear_stable.unwrap_or(false);
    }
    if !study.analyses.limit_cycles && !study.analyses.linear {
        cycle_free = false;
    }
    if study.analyses.margins {
        let mut s = crate::margins::MarginSettings::new(study.analyses.amplitude);
        if study.analyses.time_margins {
            s = s.with_time(crate::margins::TimeMarginSettings::default());
        }
        if study.analyses.exact_margins {
            s = s.with_exact(crate::margins::ExactMarginSettings::default());
        }
        row.margins = super::margins::CaseMargins::of(&lp.margins(&s)?);
    }
    row.linear_stable = linear_stable;
    row.cycle_free = cycle_free;
    Ok(())
}

fn agreement_name(a: crate::verify::Agreement) -> &'static str {
    use crate::verify::Agreement::*;
    match a {
        Confirmed => "confirmed",
        ConfirmedNotPeriodic => "confirmed_not_periodic",
        Mismatch => "mismatch",
        NotSustained => "not_sustained",
        ThresholdFound => "threshold_found",
        NoThreshold => "no_threshold",
        NoExactOrbit => "no_exact_orbit",
    }
}

fn unreachable_table<'a>() -> Result<&'a DfTable<'a, ElementDf>> {
    Err(crate::error::Error::Numerical {
        what: "study",
        detail: "limit cycles asked without a describing-function table".into(),
    })
}

// ---------------------------------------------------------------------------------------------
// Summary

/// The worst dispersed case of one gain set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorstCase {
    /// Case index.
    pub case: u64,
    /// Dispersion sample.
    pub sample: u64,
    /// Its verdict (or `linearly_unstable`/`linearly_stable` without limit cycles, `error`).
    pub outcome: String,
    /// The verdict's amplitude ratio, if any.
    pub sigma: Option<f64>,
    /// The verdict's frequency, if any.
    pub w: Option<f64>,
    /// The error, for a failed case.
    pub error: Option<String>,
}

/// One gain set of one flight condition over every dispersion sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GainSummary {
    /// Attitude gain.
    pub a0: f64,
    /// Rate gain, s.
    pub a1: f64,
    /// `mu = a0/a1`, 1/s.
    pub mu: f64,
    /// Cases seen.
    pub cases: u64,
    /// Of them, linearly stable and free of limit cycles up to the amplitude.
    pub cycle_free: u64,
    /// Whether every case is (the gain set is in the robust region).
    pub in_region: bool,
    /// The worst case.
    pub worst: Option<WorstCase>,
    /// The worst value of each margin column over the cases (`[analyses] margins = true`;
    /// [`super::margins`]), in column order; empty without margins.
    #[serde(default)]
    pub worst_margins: Vec<super::margins::WorstMargin>,
    #[serde(skip)]
    worst_key: Option<(u8, f64)>,
}

/// One flight condition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConditionSummary {
    /// Index.
    pub index: usize,
    /// Name.
    pub name: String,
    /// Flight time, s.
    pub time: f64,
    /// Cases seen.
    pub cases: u64,
    /// Cases that failed.
    pub errors: u64,
    /// Gain sets in the robust region (every dispersed case cycle-free).
    pub gains_in_region: usize,
    /// Every gain set, in grid order (the outer axis `a0` or `mu`, the inner `a1`).
    pub gains: Vec<GainSummary>,
}

/// The summary of a study (per flight condition and gain set); independent of the order in which
/// rows are added.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Study name.
    pub study: String,
    /// Cases in the study.
    pub total_cases: u64,
    /// Cases added.
    pub cases: u64,
    /// Dispersion samples per condition and gain set (nominal included).
    pub samples: u64,
    /// Amplitude ratio up to which the region is free of limit cycles.
    pub amplitude: f64,
    /// The gain grid's second axis (`a0` or `mu`).
    pub axis: super::GainAxis,
    /// Its values.
    pub axis_values: Vec<f64>,
    /// The `a1` values.
    pub a1_values: Vec<f64>,
    /// Per flight condition.
    pub conditions: Vec<ConditionSummary>,
}

/// Severity of an outcome (larger is worse) and a tie-break value (larger is worse).
fn severity(r: &CaseRow) -> (u8, f64) {
    if r.error.is_some() {
        return (5, 0.0);
    }
    match r.verdict.as_deref() {
        Some("divergent") => (4, 0.0),
        Some("stable_limit_cycle") => (3, r.verdict_sigma.unwrap_or(0.0)),
        Some("stable_below") => (2, -r.verdict_sigma.unwrap_or(0.0)),
        Some(_) => (1, margin_badness(r)),
        None => match r.linear_stable {
            Some(false) | None => (4, 0.0),
            Some(true) => (1, margin_badness(r)),
        },
    }
}

/// Smaller relative distance to the ends of the stable `a1` interval is worse.
fn margin_badness(r: &CaseRow) -> f64 {
    match (r.a1_low, r.a1_high) {
        (Some(lo), Some(hi)) => {
            let lo_f = if lo > 0.0 { r.a1 / lo } else { f64::INFINITY };
            let hi_f = hi / r.a1;
            -lo_f.min(hi_f).min(1e300)
        }
        _ => 0.0,
    }
}

fn outcome(r: &CaseRow) -> String {
    if r.error.is_some() {
        return "error".into();
    }
    match (&r.verdict, r.linear_stable) {
        (Some(v), _) => v.clone(),
        (None, Some(true)) => "linearly_stable".into(),
        (None, _) => "linearly_unstable".into(),
    }
}

impl Summary {
    /// An empty summary of `study`.
    pub fn new(study: &Study) -> Self {
        let conditions = study
            .conditions
            .iter()
            .enumerate()
            .map(|(index, c)| ConditionSummary {
                index,
                name: c.name.clone(),
                time: c.time,
                cases: 0,
                errors: 0,
                gains_in_region: 0,
                gains: (0..study.gains.len())
                    .map(|g| {
                        let (a0, a1) = study.gains.get(g);
                        GainSummary {
                            a0,
                            a1,
                            mu: a0 / a1,
                            cases: 0,
                            cycle_free: 0,
                            in_region: false,
                            worst: None,
                            worst_margins: Vec::new(),
                            worst_key: None,
                        }
                    })
                    .collect(),
            })
            .collect();
        Summary {
            study: study.name.clone(),
            total_cases: study.total_cases(),
            cases: 0,
            samples: study.samples(),
            amplitude: study.analyses.amplitude,
            axis: study.gains.axis,
            axis_values: study.gains.second.clone(),
            a1_values: study.gains.a1.clone(),
            conditions,
        }
    }

    /// Adds one row (of `study`, whose case key places it).
    pub fn add(&mut self, study: &Study, r: &CaseRow) {
        let key = study.case_key(r.case);
        self.cases += 1;
        let c = &mut self.conditions[key.condition];
        c.cases += 1;
        if r.error.is_some() {
            c.errors += 1;
        }
        let g = &mut c.gains[key.gain];
        g.cases += 1;
        super::margins::fold_worst(&mut g.worst_margins, r.case, &r.margins);
        if r.cycle_free {
            g.cycle_free += 1;
        }
        let (rank, v) = severity(r);
        let worse = match &g.worst {
            None => true,
            Some(w) => {
                let (wr, wv) = g.worst_key.unwrap_or((0, f64::NEG_INFINITY));
                (rank, v.total_cmp(&wv), std::cmp::Reverse(r.case))
                    > (wr, std::cmp::Ordering::Equal, std::cmp::Reverse(w.case))
            }
        };
        if worse {
            g.worst_key = Some((rank, v));
            g.worst = Some(WorstCase {
                case: r.case,
                sample: r.sample,
                outcome: outcome(r),
                sigma: r.verdict_sigma,
                w: r.verdict_w,
                error: r.error.clone(),
            });
        }
    }

    /// Closes the summary: which gain sets are in the region (every sample seen and cycle-free).
    pub fn finish(&mut self) {
        let samples = self.samples;
        for c in &mut self.conditions {
            for g in &mut c.gains {
                g.in_region = g.cases == samples && g.cycle_free == samples;
            }
            c.gains_in_region = c.gains.iter().filter(|g| g.in_region).count();
        }
    }
}
