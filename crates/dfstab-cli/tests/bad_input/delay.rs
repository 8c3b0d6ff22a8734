//! The bad-input corpus of issue 23 (delays and margins): bad delays, the continuation in the
//! delay of a loop without one or over negative delays, the attractor's negative delay, the
//! exact boundaries' negative delay, and the time-domain and exact margins' bounds. Its fixtures
//! (`loop.toml`, `loop-delay.toml`) are the main corpus's.

/// The cases: the invocation and a word its one-line message must contain.
pub fn cases() -> Vec<(Vec<&'static str>, &'static str)> {
    let c: &[(&[&'static str], &'static str)] = &[
        // Delays in the time domain (issue 23): bad values; the continuation in the delay of a
        // loop without one, or over negative delays; the attractor's and the exact boundaries'
        // negative delays.
        (&["simulate", "--delay", "-1"], "delay"),
        (&["simulate", "--delay", "nan"], "delay"),
        (
            &["simulate", "--loop", "@loop.toml", "--delay", "inf"],
            "delay",
        ),
        (
            &["simulate", "--loop", "@loop.toml", "--delay", "1e9"],
            "delay",
        ),
        (
            &[
                "orbit",
                "--continue",
                "0:1",
                "--in",
                "delay",
                "--loop",
                "@loop.toml",
            ],
            "delay",
        ),
        (
            &[
                "orbit",
                "--continue",
                "-1:1",
                "--in",
                "delay",
                "--loop",
                "@loop-delay.toml",
            ],
            "delay",
        ),
        (
            &["attractor", "--loop", "@loop-delay.toml", "--delay", "-1"],
            "delay",
        ),
        (&["boundaries", "--exact", "--delay", "-1"], "delay"),
        // The time-domain margins' bounds (issue 23): a search needs them.
        (&["margins", "--time", "--factor-max", "1"], "factor_max"),
        (&["margins", "--time", "--factor-max", "inf"], "factor_max"),
        (&["margins", "--time", "--delay-max", "0"], "delay_max"),
        (&["margins", "--time", "--delay-max", "nan"], "delay_max"),
        (&["margins", "--time", "--resolution", "0"], "resolution"),
        (&["margins", "--time", "--max-runs", "2"], "max_runs"),
        (&["margins", "--time", "--t-end", "-1"], "t_end"),
        (&["margins", "--time", "--t-end", "1e308"], "t_end"),
        // The exact margins' bounds and seed runs (issue 23): the same checks.
        (&["margins", "--exact", "--factor-max", "1"], "factor_max"),
        (&["margins", "--exact", "--delay-max", "nan"], "delay_max"),
        (&["margins", "--exact", "--resolution", "0.9"], "resolution"),
        (&["margins", "--exact", "--t-end", "-1"], "t_end"),
    ];
    c.iter().map(|(a, w)| (a.to_vec(), *w)).collect()
}
