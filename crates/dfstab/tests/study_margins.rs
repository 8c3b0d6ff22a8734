//! The margin columns of studies (`[analyses] margins = true`, issue 23): each case's margins
//! against an independent computation, and the summary's worst dispersed margins against the rows.
#![allow(clippy::float_cmp)] // rows and summaries are compared exactly: the summary holds the rows' values

use dfstab::feedback::Loop;
use dfstab::study::run::{run_cases, CaseRow, Summary};
use dfstab::study::Study;
use dfstab::vehicle::Vehicle;

fn no_files(p: &str) -> dfstab::Result<String> {
    Err(dfstab::Error::InputFile {
        what: "test",
        line: None,
        detail: format!("no file {p}"),
    })
}

/// Max-q with the control moment dispersed to its corners, `a0 = mu a1` with `mu = 1`.
fn study(analyses: &str) -> String {
    format!(
        r#"
name = "margins"
seed = 3

[engine]
xi = 0.4
wn = 2.0
beta_limit_deg = 45.0

[gains]
mu = [1.0]
a1 = [6.0, 10.0, 14.0]

[analyses]
{analyses}

[dispersions]
method = "corners"

[[dispersion]]
parameter = "control_moment"
distribution = "uniform"
low = -0.1
high = 0.1

[[condition]]
time = 62.0
name = "max-q"
vehicle = {{ normal_damping = -0.008955, normal_attitude = 1036.0, normal_attitude_rate = -6.92, control_force = 42.7, pitch_normal_rate = -9.764e-6, pitch_stiffness = -0.1992, pitch_damping = -0.02655, control_moment = 0.0729 }}
"#
    )
}

fn rows(s: &Study) -> Vec<CaseRow> {
    let mut out = Vec::new();
    run_cases(s, 0..s.total_cases(), 4, &mut |r| {
        out.extend(r);
        Ok(true)
    })
    .unwrap();
    out
}

#[test]
fn linear_gain_margins_are_where_the_scaled_gains_leave_the_stable_interval() {
    // A factor g on the whole loop is the autopilot (g a0, g a1): the case's linear gain margins
    // must put (g a0, g a1) on the edge of the stable a1 interval at the attitude gain g a0,
    // which the exact crossings in a1 give (a different computation from the margins' factor
    // sweep): stable just inside the margins, unstable just outside.
    let s = Study::parse(&study("margins = true\namplitude = 0.5"), &no_files).unwrap();
    let rs = rows(&s);
    assert_eq!(rs.len(), 9);
    let mut stable = 0;
    for r in &rs {
        assert!(r.error.is_none(), "{r:?}");
        if r.linear_stable != Some(true) {
            assert_eq!((r.margins.gm_up_db, r.margins.dm_s), (None, None), "{r:?}");
            continue;
        }
        stable += 1;
        let mut v = Vehicle::max_q();
        v.control_moment = r.values[0];
        let holds = |g: f64| {
            Loop::lester(&v, g * r.a0, g * r.a1, 0.4, 2.0, 45.0)
                .unwrap()
                .stable_gains()
                .unwrap()
                .stable
                .iter()
                .any(|iv| iv.contains(g * r.a1))
        };
        let (gu, gd) = (r.margins.gm_up_db.unwrap(), r.margins.gm_down_db.unwrap());
        for (db, name) in [(gu, "up"), (gd, "down")] {
            let g = 10f64.powf(db / 20.0);
            let inside = if db > 0.0 { 1.0 - 1e-7 } else { 1.0 + 1e-7 };
            assert!(holds(g * inside), "{name}: {db} dB, case {}", r.case);
            assert!(!holds(g / inside), "{name}: {db} dB, case {}", r.case);
        }
        assert!(
            r.margins.pm_deg.is_some() && r.margins.dm_s.unwrap() > 0.0,
            "{r:?}"
        );
        // No time-domain margins unless asked.
        assert_eq!(r.margins.time_gm_up_db, None);
        // Harmonic balance's first cycle of small amplitude appears where the linear loop
        // loses stability: its upward margin is at most the linear one.
        if let Some(d) = r.margins.df_gm_up_db {
            assert!(d <= gu + 1e-3, "{d} vs {gu}");
        }
    }
    assert!(stable >= 3, "{stable} stable cases");

    // The summary's worst margins are the extremes over the rows of each gain set.
    let mut sum = Summary::new(&s);
    for r in rs.iter().rev() {
        sum.add(&s, r);
    }
    sum.finish();
    for (g, gs) in sum.conditions[0].gains.iter().enumerate() {
        let of_set: Vec<&CaseRow> = rs.iter().filter(|r| r.a1 == gs.a1).collect();
        assert_eq!(of_set.len(), 3, "gain set {g}");
        let lowest_up = of_set
            .iter()
            .filter_map(|r| r.margins.gm_up_db.map(|v| (v, r.case)))
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let w = gs.worst_margins.iter().find(|w| w.column == "gm_up_db");
        assert_eq!(w.map(|w| (w.value, w.case)), lowest_up, "gain set {g}");
        let closest_down = of_set
            .iter()
            .filter_map(|r| r.margins.gm_down_db.map(|v| (v, r.case)))
            .max_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
        let w = gs.worst_margins.iter().find(|w| w.column == "gm_down_db");
        assert_eq!(w.map(|w| (w.value, w.case)), closest_down, "gain set {g}");
    }
}

#[test]
fn time_domain_margins_of_a_small_disturbance_are_the_linear_ones() {
    // A disturbance of 1 % of the stop angle leaves the engine in its linear range (sin beta
    // ~ beta to 2e-5): the runs' margins must be the linear ones within the bisection's
    // resolution (1e-3 relative: 0.0087 dB) and the run length's safe-side bias.
    let s = Study::parse(
        &study("margins = true\ntime_margins = true\namplitude = 0.01\nlimit_cycles = false"),
        &no_files,
    )
    .unwrap();
    let r = dfstab::study::run::evaluate_case(&s, 1).unwrap();
    assert_eq!(r.linear_stable, Some(true), "{r:?}");
    let (lu, tu) = (
        r.margins.gm_up_db.unwrap(),
        r.margins.time_gm_up_db.unwrap(),
    );
    // 300 s runs count a decay too slow to show as unsettled: the runs' margin lies on the safe
    // side, by about 0.6 % of the factor here (docs/output.md's `margins` section).
    assert!(
        tu <= lu + 0.01,
        "the runs' margin is on the safe side: {tu} vs {lu}"
    );
    assert!(tu > lu - 0.1, "time {tu} dB vs linear {lu} dB");
}

#[test]
fn time_margins_need_margins() {
    let e = Study::parse(&study("time_margins = true"), &no_files)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("time_margins") && e.contains("margins = true") && e.contains("line"),
        "{e}"
    );
}

#[test]
fn exact_margin_columns_are_the_loops_exact_margins() {
    // The study's `exact_*` columns are the exact kind's summary of `Loop::margins` for the
    // case's loop; with a small disturbance the upward margin is the equilibrium's crossing, the
    // linear column, exactly.
    let s = Study::parse(
        &study("margins = true\nexact_margins = true\namplitude = 0.01\nlimit_cycles = false"),
        &no_files,
    )
    .unwrap();
    let r = dfstab::study::run::evaluate_case(&s, 1).unwrap();
    assert_eq!(r.linear_stable, Some(true), "{r:?}");
    assert_eq!(r.margins.exact_gm_up_db, r.margins.gm_up_db, "{r:?}");
    assert_eq!(r.margins.exact_dm_s, r.margins.dm_s, "{r:?}");
    assert!(r.margins.time_gm_up_db.is_none());
    let e = Study::parse(&study("exact_margins = true"), &no_files)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("exact_margins") && e.contains("margins = true") && e.contains("line"),
        "{e}"
    );
}
