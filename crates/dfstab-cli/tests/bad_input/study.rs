//! The bad-input corpus's cases of issue 22 items 7, 12 and 14 (`study`, `merge`, `report`): gain
//! ranges counted before they are built, folders holding other files refused, manifests of an
//! older format named. Fixtures and cases, appended to [`super::corpus`]'s.

use std::path::Path;

use super::corpus::STUDY;

/// Writes the fixtures these cases use into `dir` (beside [`super::corpus::fixtures`]'s).
pub fn fixtures(dir: &Path) {
    let w = |name: &str, text: &[u8]| std::fs::write(dir.join(name), text).unwrap();
    let st = STUDY;
    // Issue 22 item 7: gain ranges counted before they are built (1e9 took 16 s and 7.8 GB,
    // the largest integer panicked with "capacity overflow").
    let count = |n: &str| {
        st.replace(
            "a1 = [6.0, 20.0]",
            &format!("a1 = {{ from = 6.0, to = 20.0, count = {n} }}"),
        )
    };
    w("study-count-1e9.toml", count("1000000000").as_bytes());
    w("study-count-1e12.toml", count("1000000000000").as_bytes());
    w(
        "study-count-max.toml",
        count("9223372036854775807").as_bytes(),
    );
    w(
        "study-no-axis-huge.toml",
        count("1000000000000")
            .replace("a0 = [5.0]\n", "")
            .as_bytes(),
    );
    // Issue 23: the time-domain margins add to the others.
    w(
        "study-time-margins-alone.toml",
        st.replace(
            "[dispersions]",
            "[analyses]\ntime_margins = true\n[dispersions]",
        )
        .as_bytes(),
    );
    w(
        "study-exact-margins-alone.toml",
        st.replace(
            "[dispersions]",
            "[analyses]\nexact_margins = true\n[dispersions]",
        )
        .as_bytes(),
    );
    // Issue 22 item 14: a manifest of the format before the rows' digest.
    std::fs::create_dir_all(dir.join("old-study/shards")).unwrap();
    w(
        "old-study/shards/shard-1-of-1.json",
        b"{\"format\": \"dfstab-study-shard-1\", \"shard\": 1, \"of\": 1}\n",
    );
}

/// The cases: arguments (`@NAME` is the fixture NAME) and a word the message must contain.
pub fn cases() -> Vec<(Vec<&'static str>, &'static str)> {
    let c: Vec<(&[&str], &str)> = vec![
        // Issue 22 item 7: counted before built, refused with the key and line, forced or not.
        (
            &["study", "@study-count-1e9.toml", "--out", "o"],
            "line 8: `a1`",
        ),
        (
            &["study", "@study-count-1e12.toml", "--out", "o"],
            "line 8: `a1`",
        ),
        (
            &["study", "@study-count-max.toml", "--out", "o"],
            "line 8: `a1`",
        ),
        (
            &["--force", "study", "@study-count-1e12.toml", "--out", "o"],
            "memory",
        ),
        (
            &["--force", "study", "@study-count-max.toml", "--out", "o"],
            "memory",
        ),
        (
            &["--force", "study", "@study-no-axis-huge.toml", "--out", "o"],
            "exactly one of `a0` or `mu`",
        ),
        (
            &["study", "@study-time-margins-alone.toml", "--out", "o"],
            "line 10: `time_margins`",
        ),
        (
            &["study", "@study-exact-margins-alone.toml", "--out", "o"],
            "line 10: `exact_margins`",
        ),
        // Issue 22 item 12: a folder holding other files is refused, sharded or not, before
        // any work; so is `/`.
        (&["study", "@study.toml", "--out", "@foreign"], "notes.txt"),
        (
            &[
                "study",
                "@study.toml",
                "--out",
                "@foreign",
                "--shard",
                "1/2",
            ],
            "notes.txt",
        ),
        (
            &["study", "@study.toml", "--out", "/", "--format", "json"],
            "output directory /",
        ),
        (
            &[
                "study",
                "@study-typo.toml",
                "--out",
                "o",
                "--format",
                "json",
            ],
            "wm",
        ),
        (
            &["study", "@study.toml", "--out", "o", "--format", "yaml"],
            "yaml",
        ),
        // Issue 22 item 14: a manifest without the rows' digest is named by its format.
        (&["merge", "@old-study"], "dfstab-study-shard-1"),
        (
            &["report", "--out", "@foreign", "--format", "json"],
            "notes.txt",
        ),
    ];
    c.into_iter().map(|(a, n)| (a.to_vec(), n)).collect()
}
