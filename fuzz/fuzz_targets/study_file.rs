//! The study-file parser `dfstab::study::Study::parse` (what `dfstab study FILE` reads), with
//! the files a study names read from a fixed set (a physical-data file and a table of flight
//! conditions, as `examples/studies/` has them; any other name is an error), then the queries
//! every run makes of the study: its counts, the case index of every shard's ends, the keys of
//! cases, and the first case evaluated when the study is small.
//!
//! Invariants: no panic, no allocation beyond the limits (issue 22 item 7: a `count` of 1e12
//! aborted, the largest integer panicked with "capacity overflow"); an accepted study has a
//! non-empty, finite gain grid of at most 10^5 sets, at least one condition and at most 2^40
//! cases; shards partition the cases in order; a case's key is inside the study; an evaluated
//! case row holds no NaN.
#![no_main]

use dfstab::study::{Study, MAX_CASES};
use libfuzzer_sys::fuzz_target;

const PHYSICAL: &str = include_str!("../../examples/studies/max-q-physical.toml");
const TABLE: &str = "time,name,normal_damping,normal_attitude,normal_attitude_rate,control_force,\
pitch_normal_rate,pitch_stiffness,pitch_damping,control_moment\n\
62,max-q,-8.955e-3,1036.0,-6.92,42.7,-9.764e-6,-0.1992,-2.655e-2,7.29e-2\n";

fn read(p: &str) -> dfstab::Result<String> {
    match p {
        "max-q-physical.toml" => Ok(PHYSICAL.to_string()),
        "table.csv" => Ok(TABLE.to_string()),
        _ => Err(dfstab::Error::InputFile {
            what: "fuzz",
            line: None,
            detail: format!("no file {p}"),
        }),
    }
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(study) = Study::parse(text, &read) else {
        return;
    };
    let g = &study.gains;
    assert!(!g.is_empty() && g.len() <= 100_000, "{} gain sets", g.len());
    assert!(g
        .a1
        .iter()
        .chain(&g.second)
        .all(|x| x.is_finite() && *x > 0.0));
    assert!(!study.conditions.is_empty());
    let total = study.total_cases();
    assert!(total >= 1 && (total as u128) <= MAX_CASES, "{total} cases");
    // Shards partition the cases in order.
    for n in [1u64, 2, 7, total.min(1000)] {
        let mut next = 0;
        for k in [1, n / 2 + 1, n] {
            let r = study.shard(k, n).expect("a shard of a valid split");
            assert!(r.start <= r.end && r.end <= total);
            if k == 1 {
                assert_eq!(r.start, 0);
            }
            if k == n {
                assert_eq!(r.end, total);
            }
            next = next.max(r.end);
        }
        assert!(next == total);
    }
    for c in [0, total / 2, total - 1] {
        let key = study.case_key(c);
        assert!(key.condition < study.conditions.len() && key.gain < g.len());
        assert!(key.sample < study.samples());
    }
    // One case of a small study without a dispersed engine (one table, ~20 ms), no simulation.
    if total <= 64 && !study.engine_dispersed() && !study.analyses.verify {
        if let Ok(row) = dfstab::study::run::evaluate_case(&study, 0) {
            for x in [row.a0, row.a1, row.time]
                .into_iter()
                .chain(row.values.iter().copied())
                .chain(row.a1_low)
                .chain(row.a1_high)
                .chain(row.verdict_sigma)
                .chain(row.verdict_w)
            {
                assert!(!x.is_nan(), "NaN in case 0: {row:?}");
            }
        }
    }
});
