//! Studies (`dfstab::study`): every case reproducible from its index alone (any chunking, any
//! thread count), shards that partition the cases, dispersions that draw what they say, study
//! files whose errors name the key and line, and case rows that agree with the analyses run
//! directly.
#![allow(clippy::float_cmp)] // rows are compared exactly: each case is reproducible bit for bit

use dfstab::study::dispersion::{deviations, Method};
use dfstab::study::run::{evaluate_case, run_cases, CaseRow, Summary};
use dfstab::study::Study;

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/studies");

fn reader(p: &str) -> dfstab::Result<String> {
    std::fs::read_to_string(format!("{DIR}/{p}")).map_err(|e| dfstab::Error::InputFile {
        what: "test",
        line: None,
        detail: e.to_string(),
    })
}

fn small() -> Study {
    Study::parse(
        &std::fs::read_to_string(format!("{DIR}/small.toml")).unwrap(),
        &reader,
    )
    .unwrap()
}

fn rows(study: &Study, range: std::ops::Range<u64>, chunk: u64) -> Vec<CaseRow> {
    let mut out = Vec::new();
    run_cases(study, range, chunk, &mut |r| {
        out.extend(r);
        Ok(true)
    })
    .unwrap();
    out
}

/// Rows compared bit for bit (NaN-safe through `Debug`, which prints the exact float).
fn same(a: &[CaseRow], b: &[CaseRow]) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

#[test]
fn every_case_is_reproducible_from_its_index_alone() {
    let s = small();
    assert_eq!(s.total_cases(), 60);
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let one = pool(1).install(|| rows(&s, 0..60, 256));
    let two = pool(2).install(|| rows(&s, 0..60, 7));
    assert!(same(&one, &two));
    for c in [0u64, 13, 29, 30, 59] {
        let alone = evaluate_case(&s, c).unwrap();
        assert!(same(&[alone], &one[c as usize..c as usize + 1]), "case {c}");
    }
    // Shards of any count partition the cases in order.
    for n in [1u64, 2, 7, 60, 61] {
        let mut all = Vec::new();
        for k in 1..=n {
            all.extend(rows(&s, s.shard(k, n).unwrap(), 5));
        }
        assert!(same(&all, &one), "{n} shards");
    }
    assert!(s.shard(0, 3).is_err() && s.shard(4, 3).is_err());
}

#[test]
fn nominal_rows_agree_with_the_analyses_run_directly() {
    use dfstab::balance::{SearchBox, Verdict};
    use dfstab::feedback::Loop;
    let s = small();
    let all = rows(&s, 0..s.total_cases(), 64);
    let mut checked = 0;
    for r in all.iter().filter(|r| r.sample == 0) {
        let c = &s.conditions[r.condition as usize];
        let v = match &c.base {
            dfstab::study::Base::Coefficients(v) => v.clone(),
            dfstab::study::Base::Physical(p) => p.vehicle().unwrap(),
        };
        let e = s.engine;
        // Linear: the exact stable set of the paper's loop (linear::stable_set).
        let set = dfstab::linear::stable_set(
            &v.plant().unwrap(),
            &dfstab::linear::LoopParams::new(e.xi, e.wn, r.a0).unwrap(),
        );
        let iv = set.stable_a1.iter().find(|iv| iv.contains(r.a1));
        assert_eq!(r.a1_low, iv.map(|iv| iv.lo), "{r:?}");
        // Limit cycles: a fresh table and search per case.
        let l = Loop::lester(&v, r.a0, r.a1, e.xi, e.wn, e.beta_limit_deg).unwrap();
        let case = l.case(SearchBox::default(), false).unwrap();
        let name = match case.verdict {
            Verdict::Stable => "stable",
            Verdict::StableBelow { .. } => "stable_below",
            Verdict::StableLimitCycle { .. } => "stable_limit_cycle",
            Verdict::Divergent => "divergent",
        };
        assert_eq!(r.verdict.as_deref(), Some(name), "{r:?}");
        assert_eq!(r.cycles, Some(case.limit_cycles.cycles.len() as u32));
        assert_eq!(r.linear_stable, case.linearly_stable);
        checked += 1;
    }
    assert_eq!(checked, 12);
}

#[test]
fn corners_take_every_corner_once_and_sample_zero_is_nominal() {
    let s = small();
    assert_eq!(s.samples(), 5);
    let mut seen: Vec<Vec<f64>> = (1..5)
        .map(|k| deviations(&s.dispersions, s.method, s.seed, k).unwrap())
        .collect();
    seen.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(
        seen,
        vec![
            vec![-0.2, -0.1],
            vec![-0.2, 0.1],
            vec![0.2, -0.1],
            vec![0.2, 0.1]
        ]
    );
    assert_eq!(
        deviations(&s.dispersions, s.method, s.seed, 0).unwrap(),
        vec![0.0, 0.0]
    );
    // The dispersed values in the rows are the nominal ones scaled (relative mode).
    let r = evaluate_case(&s, 6).unwrap(); // condition 0, sample 1, gain 0
    let nominal = match &s.conditions[0].base {
        dfstab::study::Base::Physical(p) => p.vehicle().unwrap(),
        _ => unreachable!(),
    };
    let d = deviations(&s.dispersions, s.method, s.seed, 1).unwrap();
    assert_eq!(r.values[0], nominal.pitch_stiffness * (1.0 + d[0]));
    assert_eq!(r.values[1], nominal.control_moment * (1.0 + d[1]));
}

#[test]
fn monte_carlo_samples_stay_in_bounds_and_repeat_exactly() {
    let text = std::fs::read_to_string(format!("{DIR}/ascent.toml")).unwrap();
    let s = Study::parse(&text, &reader).unwrap();
    assert_eq!(s.method, Method::MonteCarlo { cases: 16 });
    assert_eq!(s.total_cases(), 3 * 17 * 40);
    for k in 1..=16 {
        let d = deviations(&s.dispersions, s.method, s.seed, k).unwrap();
        assert_eq!(d, deviations(&s.dispersions, s.method, s.seed, k).unwrap());
        for (x, disp) in d.iter().zip(&s.dispersions) {
            let (lo, hi) = disp.distribution.bounds();
            assert!((lo..=hi).contains(x), "{x} outside [{lo}, {hi}]");
        }
    }
    let other_seed = deviations(&s.dispersions, s.method, s.seed + 1, 1).unwrap();
    assert_ne!(
        other_seed,
        deviations(&s.dispersions, s.method, s.seed, 1).unwrap()
    );
}

#[test]
fn the_summary_region_is_the_set_of_gains_whose_every_case_is_cycle_free() {
    let s = small();
    let all = rows(&s, 0..s.total_cases(), 64);
    let mut sum = Summary::new(&s);
    for r in all.iter().rev() {
        sum.add(&s, r); // in reverse: the summary does not depend on the order
    }
    sum.finish();
    let mut fwd = Summary::new(&s);
    for r in &all {
        fwd.add(&s, r);
    }
    fwd.finish();
    assert_eq!(sum, fwd);
    for (ci, c) in sum.conditions.iter().enumerate() {
        for (g, gs) in c.gains.iter().enumerate() {
            let mine: Vec<&CaseRow> = all
                .iter()
                .filter(|r| {
                    let k = s.case_key(r.case);
                    k.condition == ci && k.gain == g
                })
                .collect();
            assert_eq!(mine.len(), 5);
            assert_eq!(gs.in_region, mine.iter().all(|r| r.cycle_free));
            let w = gs.worst.as_ref().unwrap();
            assert!(mine.iter().any(|r| r.case == w.case));
            if mine
                .iter()
                .any(|r| r.verdict.as_deref() == Some("divergent"))
            {
                assert_eq!(w.outcome, "divergent");
            }
        }
    }
}

fn err_of(text: &str) -> String {
    Study::parse(text, &reader).unwrap_err().to_string()
}

#[test]
fn study_file_errors_name_the_key_and_line() {
    let base = std::fs::read_to_string(format!("{DIR}/small.toml")).unwrap();
    // Unknown key (line of the key).
    let e = err_of(&base.replace("wn = 3.0", "wn = 3.0\nwm = 3.0"));
    assert!(e.contains("wm") && e.contains("line 9"), "{e}");
    let e = err_of(&base.replace("amplitude = 1.0", "amplitude = 1.0\nlinera = true"));
    assert!(e.contains("linera"), "{e}");
    // Empty ranges.
    let e = err_of(&base.replace(
        "a1 = [6.0, 20.0, 40.0]",
        "a1 = { from = 6.0, to = 40.0, count = 0 }",
    ));
    assert!(
        e.contains("`a1`") && e.contains("empty range") && e.contains("line 13"),
        "{e}"
    );
    let e = err_of(&base.replace(
        "a1 = [6.0, 20.0, 40.0]",
        "a1 = { from = 40.0, to = 6.0, count = 3 }",
    ));
    assert!(e.contains("`a1`") && e.contains("empty range"), "{e}");
    let e = err_of(&base.replace("a0 = [5.0, 20.0]", "a0 = []"));
    assert!(e.contains("`a0`") && e.contains("empty"), "{e}");
    let e = err_of(&base.replace("low = -0.1\nhigh = 0.1", "low = 0.1\nhigh = 0.1"));
    assert!(
        e.contains("control_moment") && e.contains("empty range"),
        "{e}"
    );
    // Dispersions without bounds.
    let e = err_of(&base.replacen("low = -0.2\n", "", 1));
    assert!(
        e.contains("dispersion[0]") && e.contains("`low`") && e.contains("line 21"),
        "{e}"
    );
    let e = err_of(&base.replacen("high = 0.1\n", "", 1));
    assert!(e.contains("dispersion[1]") && e.contains("`high`"), "{e}");
    let e = err_of(&base.replacen("\"uniform\"", "\"normal\"", 1));
    assert!(e.contains("`sd`"), "{e}");
    // Unknown parameter, method, both a0 and mu.
    let e = err_of(&base.replace("\"control_moment\"", "\"control_momnet\""));
    assert!(e.contains("control_momnet"), "{e}");
    let e = err_of(&base.replace("\"corners\"", "\"latin-hypercube\""));
    assert!(e.contains("method") && e.contains("latin-hypercube"), "{e}");
    let e = err_of(&base.replace("a0 = [5.0, 20.0]", "a0 = [5.0]\nmu = [1.0]"));
    assert!(e.contains("mu"), "{e}");
    // A condition without data, with both.
    let e = err_of(&base.replace("physical_file = \"max-q-physical.toml\"", ""));
    assert!(e.contains("condition[0]") && e.contains("line 33"), "{e}");
}

#[test]
fn conditions_from_a_csv_table() {
    let csv = "# t, the eight coefficients\n\
               time,name,normal_damping,normal_attitude,normal_attitude_rate,control_force,pitch_normal_rate,pitch_stiffness,pitch_damping,control_moment\n\
               62,max-q,-8.955e-3,1036,-6.92,42.7,-9.764e-6,-0.1992,-2.655e-2,7.29e-2\n\
               140,burnout,-1.5e-3,2150,-1.9,105,-2.6e-6,-0.052,-7.5e-3,0.185\n";
    let c = dfstab::study::parse_conditions_csv(csv, None).unwrap();
    assert_eq!(c.len(), 2);
    assert_eq!(c[1].name, "burnout");
    match &c[0].base {
        dfstab::study::Base::Coefficients(v) => {
            assert_eq!(v.values(), dfstab::vehicle::Vehicle::max_q().values())
        }
        _ => panic!(),
    }
    let e =
        dfstab::study::parse_conditions_csv(&csv.replace("140,burnout,", "140,burnout,x"), None)
            .unwrap_err()
            .to_string();
    assert!(e.contains("line 4") && e.contains("normal_damping"), "{e}");
    let e = dfstab::study::parse_conditions_csv("time,mass\n1,2\n", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing column"), "{e}");
}

#[test]
fn verification_by_simulation_confirms_the_worked_example_cycle() {
    // The paper's worked example with 45-degree stops (a0 = 20, a1 = 35, wn = 2, xi = 0.4): a
    // stable limit cycle at sigma = 1.0713 that the simulation confirms (balance docs).
    let text = r#"
[engine]
xi = 0.4
wn = 2.0
beta_limit_deg = 45.0
[gains]
a0 = [20.0]
a1 = [35.0, 12.0]
[analyses]
verify = true
[[condition]]
time = 62.0
vehicle = { normal_damping = -8.955e-3, normal_attitude = 1036.0, normal_attitude_rate = -6.92, control_force = 42.7, pitch_normal_rate = -9.764e-6, pitch_stiffness = -0.1992, pitch_damping = -2.655e-2, control_moment = 7.29e-2 }
"#;
    let s = Study::parse(text, &reader).unwrap();
    let r = evaluate_case(&s, 0).unwrap();
    assert_eq!(r.verdict.as_deref(), Some("stable_limit_cycle"), "{r:?}");
    assert!((r.verdict_sigma.unwrap() - 1.0713).abs() < 5e-4, "{r:?}");
    assert_eq!(r.verify.as_deref(), Some("confirmed"), "{r:?}");
    assert_eq!(r.linear_stable, Some(false));
    assert!(!r.cycle_free);
    // No stable cycle to check at a1 = 12 (the branch folds at 12.01 for 45-degree stops).
    let r = evaluate_case(&s, 1).unwrap();
    assert!(
        r.verify.as_deref().unwrap().starts_with("not_checked"),
        "{r:?}"
    );
}

#[test]
fn a_dispersed_engine_gets_its_own_table_per_sample() {
    // wn and beta_limit_deg dispersed on corners: each sample has its own describing-function
    // table, built per chunk; rows do not depend on the chunking and match cases run alone.
    let base = std::fs::read_to_string(format!("{DIR}/small.toml")).unwrap();
    let text = base
        .replace("\"pitch_stiffness\"", "\"wn\"")
        .replace("\"control_moment\"", "\"beta_limit_deg\"");
    let s = Study::parse(&text, &reader).unwrap();
    assert!(s.engine_dispersed());
    let a = rows(&s, 0..s.total_cases(), 256);
    let b = rows(&s, 0..s.total_cases(), 4);
    assert!(same(&a, &b));
    assert!(a.iter().all(|r| r.error.is_none()), "{a:?}");
    for c in [7u64, 44] {
        assert!(same(
            &[evaluate_case(&s, c).unwrap()],
            &a[c as usize..c as usize + 1]
        ));
    }
    // The engine values in the rows are the corners of the bounds.
    let r = &a[6]; // condition 0, sample 1 (corner 0: both low), gain 0
    assert_eq!(r.values, vec![3.0 * 0.8, 45.0 * 0.9]);
    // And agree with the loop analysed directly with that engine.
    let v = match &s.conditions[0].base {
        dfstab::study::Base::Physical(p) => p.vehicle().unwrap(),
        _ => unreachable!(),
    };
    let l = dfstab::feedback::Loop::lester(&v, r.a0, r.a1, 0.4, 2.4, 40.5).unwrap();
    let case = l
        .case(dfstab::balance::SearchBox::default(), false)
        .unwrap();
    assert_eq!(r.cycles, Some(case.limit_cycles.cycles.len() as u32));
}

/// A study with `verify = true` checks the cases of a vehicle with a bending mode in the time
/// domain (it said "not_checked: the simulation has the rigid vehicle only" before the paper's
/// loop ran on the general time domain): the worked example's stable 45-degree cycle with a
/// light bending mode is confirmed, and the row's verdict is that of `verify_predictions` on the
/// same loop.
#[test]
fn verify_checks_the_cases_of_a_vehicle_with_a_bending_mode() {
    let text = r#"
[engine]
xi = 0.4
wn = 2.0
beta_limit_deg = 45.0
[gains]
a0 = [20.0]
a1 = [35.0]
[analyses]
verify = true
[[condition]]
time = 62.0
vehicle = { normal_damping = -8.955e-3, normal_attitude = 1036.0, normal_attitude_rate = -6.92, control_force = 42.7, pitch_normal_rate = -9.764e-6, pitch_stiffness = -0.1992, pitch_damping = -2.655e-2, control_moment = 7.29e-2 }
bending = [{ frequency = 18.0, damping = 0.02, gain = 2.0, slope = -0.002 }]
"#;
    let s = Study::parse(text, &reader).unwrap();
    let r = evaluate_case(&s, 0).unwrap();
    println!("{r:?}");
    assert_eq!(r.verdict.as_deref(), Some("stable_limit_cycle"), "{r:?}");
    let l = dfstab::loopfile::LoopSpec::Vehicle {
        plant: dfstab::plant::VehicleLoop {
            vehicle: match &s.conditions[0].base {
                dfstab::study::Base::Coefficients(v) => v.clone(),
                dfstab::study::Base::Physical(_) => unreachable!("coefficients given"),
            },
            bending: s.conditions[0].bending.clone(),
            slosh: vec![],
            filters: vec![],
            mass: None,
            delay: 0.0,
            actuator: Default::default(),
            history: Default::default(),
        },
        a0: 20.0,
        a1: 35.0,
        xi: 0.4,
        wn: 2.0,
        beta_limit_deg: 45.0,
    }
    .build()
    .unwrap();
    assert_eq!(l.time_loop().unwrap().order(), 5);
    let mut settings = dfstab::verify::LoopVerifySettings::default();
    settings.verify.find_orbits = false;
    let rows = dfstab::verify::verify_predictions(
        &l,
        &[dfstab::verify::Prediction {
            gain: 35.0,
            sigma: r.verdict_sigma.unwrap(),
            w: r.verdict_w.unwrap(),
            stable: true,
            branch: None,
        }],
        &settings,
    )
    .unwrap();
    let name = serde_json::to_value(rows[0].verdict).unwrap();
    assert_eq!(r.verify.as_deref(), name.as_str(), "{r:?} {rows:?}");
    assert!(
        matches!(
            r.verify.as_deref(),
            Some("confirmed" | "confirmed_not_periodic")
        ),
        "{r:?}"
    );
}

#[test]
fn bending_modes_and_csv_tables_of_physical_data() {
    // A condition with a bending mode: the row is the loop built from a loop file's vehicle.
    let text = r#"
[engine]
xi = 0.4
wn = 3.0
beta_limit_deg = 45.0
[gains]
a0 = [5.0]
a1 = [6.0, 20.0]
[[condition]]
time = 62.0
vehicle = { normal_damping = -8.955e-3, normal_attitude = 1036.0, normal_attitude_rate = -6.92, control_force = 42.7, pitch_normal_rate = -9.764e-6, pitch_stiffness = -0.1992, pitch_damping = -2.655e-2, control_moment = 7.29e-2 }
bending = [{ frequency = 18.0, damping = 0.01, gain = 2.0, slope = -0.05 }]
"#;
    let s = Study::parse(text, &reader).unwrap();
    assert_eq!(s.conditions[0].bending.len(), 1);
    let all = rows(&s, 0..2, 8);
    for r in &all {
        assert!(r.error.is_none(), "{r:?}");
        let spec = dfstab::loopfile::LoopSpec::Vehicle {
            plant: dfstab::plant::VehicleLoop {
                vehicle: dfstab::vehicle::Vehicle::max_q(),
                bending: s.conditions[0].bending.clone(),
                slosh: vec![],
                filters: vec![],
                mass: None,
                delay: 0.0,
                actuator: Default::default(),
                history: Default::default(),
            },
            a0: r.a0,
            a1: r.a1,
            xi: 0.4,
            wn: 3.0,
            beta_limit_deg: 45.0,
        };
        let l = spec.build().unwrap();
        let case = l
            .case(dfstab::balance::SearchBox::default(), false)
            .unwrap();
        assert_eq!(r.cycles, Some(case.limit_cycles.cycles.len() as u32));
        assert_eq!(r.linear_stable, case.linearly_stable);
    }
    // Physical data in a CSV table, the body from the study file's [body].
    let phys = PhysicalTable::new();
    let s = Study::parse(&phys.study, &|p| phys.read(p)).unwrap();
    assert_eq!(s.conditions.len(), 2);
    match &s.conditions[1].base {
        dfstab::study::Base::Physical(p) => {
            let v = p.vehicle().unwrap();
            let paper = dfstab::vehicle::Vehicle::max_q();
            assert!((v.pitch_stiffness / paper.pitch_stiffness - 1.0).abs() < 1e-3);
        }
        _ => panic!("not physical"),
    }
}

struct PhysicalTable {
    study: String,
    csv: String,
}

impl PhysicalTable {
    fn new() -> Self {
        let study = "[engine]\nxi = 0.4\nwn = 3.0\nbeta_limit_deg = 45.0\n[gains]\na0 = [5.0]\na1 = [6.0]\nconditions = \"t.csv\"\n[body]\nstations = [0.0, 6.0, 66.6750, 78.6750]\nradii = [2.39007, 2.0, 2.0, 0.0]\n";
        // `conditions` must sit at the top level: put it before the tables.
        let study = format!(
            "conditions = \"t.csv\"\n{}",
            study.replace("conditions = \"t.csv\"\n", "")
        );
        let csv = "time,mass,pitch_inertia,velocity,density,thrust,drag,control_thrust,cg_station,gimbal_station\n\
                   50,2.1e5,9.3e7,480,0.25,4.8e6,4.5e5,216916,30.2,0\n\
                   62,2.0e5,9.14483e7,518.197,0.192589,4.83479e6,5.0e5,216916,30.7335,0\n"
            .to_string();
        PhysicalTable { study, csv }
    }
    fn read(&self, p: &str) -> dfstab::Result<String> {
        assert_eq!(p, "t.csv");
        Ok(self.csv.clone())
    }
}

/// Issue 22 item 9: a study with `wn = 1000` called every gain set cycle-free, and a negative
/// `a0` was accepted. Both are refused by the same checks as flags and loop files, at the key's
/// line.
#[test]
fn study_files_get_the_same_limits_as_flags_and_loop_files() {
    let text = std::fs::read_to_string(format!("{DIR}/small.toml")).unwrap();
    let err = |t: &str| Study::parse(t, &reader).unwrap_err().to_string();
    let line_of = |t: &str, key: &str| {
        t.lines()
            .position(|l| l.trim_start().starts_with(key))
            .map(|i| i + 1)
            .unwrap()
    };
    let wn = text
        .lines()
        .find(|l| l.trim_start().starts_with("wn"))
        .unwrap()
        .to_string();
    let bad = text.replace(&wn, "wn = 1000.0");
    let e = err(&bad);
    assert!(
        e.contains(&format!("line {}", line_of(&bad, "wn ="))) && e.contains("(0, 50]"),
        "{e}"
    );
    let a0 = text
        .lines()
        .find(|l| l.trim_start().starts_with("a0"))
        .map(str::to_string);
    if let Some(a0) = a0 {
        let bad = text.replace(&a0, "a0 = [-20.0]");
        let e = err(&bad);
        assert!(
            e.contains(&format!("line {}", line_of(&bad, "a0 ="))) && e.contains("a0"),
            "{e}"
        );
    }
}

/// Issue 22 item 7: a gain range `{ from, to, count }` was built in memory before the work limit
/// was checked: `count = 1000000000` took 16 s and 7.8 GB before the case limit refused it,
/// `count = 10^12` aborted on allocation, and the largest integer panicked with "capacity
/// overflow". Every count is now taken first: refused (unforced) above the limit, and (forced)
/// when the summary would not fit the machine's memory, with the key and its line, before any
/// value is built. A grid without `a0` or `mu` is refused before its `a1` range is built.
#[test]
fn gain_ranges_are_counted_before_they_are_built() {
    let text = std::fs::read_to_string(format!("{DIR}/small.toml")).unwrap();
    let a1_line = text
        .lines()
        .position(|l| l.trim_start().starts_with("a1 ="))
        .unwrap()
        + 1;
    let with = |a1: &str| text.replace("a1 = [6.0, 20.0, 40.0]", a1);
    for count in ["1000000000", "1000000000000", &i64::MAX.to_string()] {
        let t = with(&format!(
            "a1 = {{ from = 1.0, to = 80.0, count = {count} }}"
        ));
        for force in [false, true] {
            let e = Study::parse_with(&t, &reader, force).unwrap_err();
            let msg = e.to_string();
            assert!(
                matches!(
                    (&e, force),
                    (dfstab::Error::OverLimit { .. }, false)
                        | (dfstab::Error::OverMemory { .. }, true)
                ),
                "count {count}, force {force}: {msg}"
            );
            assert!(
                msg.contains(&format!("line {a1_line}")) && msg.contains("`a1`"),
                "count {count}: {msg}"
            );
        }
    }
    // The second axis counts too (10^6 values of a0 x 3 of a1 are 3e6 gain sets).
    let t = text.replace(
        "a0 = [5.0, 20.0]",
        "a0 = { from = 1.0, to = 80.0, count = 1000000 }",
    );
    let e = Study::parse(&t, &reader).unwrap_err().to_string();
    assert!(e.contains("`a0`") && e.contains("1000000 x 3"), "{e}");
    // Neither a0 nor mu: refused before the huge a1 range is built.
    let t = with("a1 = { from = 1.0, to = 80.0, count = 1000000000000 }")
        .replace("a0 = [5.0, 20.0]\n", "");
    let e = Study::parse_with(&t, &reader, true)
        .unwrap_err()
        .to_string();
    assert!(e.contains("exactly one of `a0` or `mu`"), "{e}");
    // Just at the limit, forced or not, the grid is built (and the case count is the CLI's).
    let t = with("a1 = { from = 1.0, to = 80.0, count = 50000 }");
    let s = Study::parse(&t, &reader).unwrap();
    assert_eq!(s.gains.len(), 100_000);
    assert_eq!(s.gains.a1[49_999], 80.0);
}
