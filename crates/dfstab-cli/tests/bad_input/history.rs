//! The bad-input corpus of a user's initial history (issue 23): the loop file's `history` key
//! (`[linear]`, and `[autopilot]` in degrees) malformed, not covering `[-delay, 0]`, without a
//! delay, uncovered after `--delay`, and the commands that refuse a history.

use std::path::Path;

/// A delayed loop file with a `history` line.
fn with_history(line: &str) -> String {
    format!(
        "[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 12.0\ndelay = 0.1\n{line}\n\
         [nonlinearity]\nkind = \"saturation\"\nlimit = 1.0\n"
    )
}

/// The fixtures: a good history file and broken ones.
pub fn fixtures(dir: &Path) {
    let w = |name: &str, body: &str| std::fs::write(dir.join(name), body).unwrap();
    let good = "history = { t = [-0.1, -0.05, 0.0], value = [0.0, 0.5, 0.2] }";
    w("hist-ok.toml", &with_history(good));
    w(
        "hist-short.toml",
        &with_history("history = { t = [-0.05, 0.0], value = [0.0, 0.5] }"),
    );
    w(
        "hist-nodelay.toml",
        &with_history(good).replace("delay = 0.1\n", ""),
    );
    w(
        "hist-order.toml",
        &with_history("history = { t = [-0.1, -0.02, -0.05, 0.0], value = [0, 1, 2, 3] }"),
    );
    w(
        "hist-future.toml",
        &with_history("history = { t = [-0.1, 0.5], value = [0.0, 1.0] }"),
    );
    w(
        "hist-lengths.toml",
        &with_history("history = { t = [-0.1, 0.0], value = [0.0, 1.0, 2.0] }"),
    );
    w(
        "hist-string.toml",
        &with_history("history = { t = [-0.1, 0.0], value = [\"a\", 1.0] }"),
    );
    w(
        "hist-missing.toml",
        &with_history("history = { t = [-0.1, 0.0] }"),
    );
    w(
        "hist-key.toml",
        &with_history("history = { t = [-0.1, 0.0], value_deg = [0.0, 1.0] }"),
    );
    w("hist-type.toml", &with_history("history = \"soon\""));
    w(
        "hist-vehicle.toml",
        "[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 20.0\na1 = 35.0\ndelay = 0.02\n\
         history = { t = [-0.02, 0.0], value = [0.0, 1.0] }\n\
         [engine]\nxi = 0.4\nwn = 2.0\nbeta_limit_deg = 45.0\n",
    );
}

/// The cases: the invocation and a word its one-line message must contain.
pub fn cases() -> Vec<(Vec<&'static str>, &'static str)> {
    let c: &[(&[&'static str], &'static str)] = &[
        (&["simulate", "--loop", "@hist-short.toml"], "history"),
        (&["simulate", "--loop", "@hist-nodelay.toml"], "history"),
        (&["simulate", "--loop", "@hist-order.toml"], "increasing"),
        (&["simulate", "--loop", "@hist-future.toml"], "history"),
        (&["simulate", "--loop", "@hist-lengths.toml"], "history"),
        (
            &["simulate", "--loop", "@hist-string.toml"],
            "history.value",
        ),
        (&["simulate", "--loop", "@hist-missing.toml"], "history"),
        (&["simulate", "--loop", "@hist-key.toml"], "value_deg"),
        (&["simulate", "--loop", "@hist-type.toml"], "history"),
        // The vehicle's history is in degrees: `value_deg`.
        (&["simulate", "--loop", "@hist-vehicle.toml"], "value_deg"),
        // A longer delay than the samples cover.
        (
            &["simulate", "--loop", "@hist-ok.toml", "--delay", "0.3"],
            "history",
        ),
        // The commands whose runs start from states of their own refuse a history.
        (&["margins", "--time", "--loop", "@hist-ok.toml"], "history"),
        (&["verify", "--loop", "@hist-ok.toml"], "history"),
    ];
    c.iter().map(|(a, w)| (a.to_vec(), *w)).collect()
}
