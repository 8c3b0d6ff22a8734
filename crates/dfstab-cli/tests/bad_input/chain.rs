//! The bad-input corpus's cases of issue 24 item 1 (chains of elements): an empty chain, an
//! unknown kind in a chain, an improper linear block, a bad element inside a chain (named by its
//! index), bad vehicle actuator limits and the stages a chain's time domain does not take yet,
//! each refused with one line naming the entry.
//! Fixtures and cases, appended to [`super::corpus`]'s.

use std::path::Path;

/// The linear part the fixtures close around their chains.
const LINEAR: &str = "[linear]\nnum = [1.0]\nden = [1.0, 1.0, 0.0]\ngain = 2.0\n";

/// Writes the fixtures these cases use into `dir`.
pub fn fixtures(dir: &Path) {
    let w =
        |name: &str, body: &str| std::fs::write(dir.join(name), format!("{LINEAR}{body}")).unwrap();
    // A top-level key goes before the first table header.
    std::fs::write(
        dir.join("chain-empty.toml"),
        format!("nonlinearity = []\n{LINEAR}"),
    )
    .unwrap();
    w(
        "chain-unknown.toml",
        "[[nonlinearity]]\nkind = \"rate-limit\"\nrate = 1.0\n[[nonlinearity]]\nkind = \"spring\"\n",
    );
    w(
        "chain-improper.toml",
        "[[nonlinearity]]\nkind = \"rate-limit\"\nrate = 1.0\n[[nonlinearity]]\nkind = \"linear\"\nnum = [1.0, 0.0, 0.0]\nden = [1.0, 1.0]\n[[nonlinearity]]\nkind = \"saturation\"\nlimit = 1.0\n",
    );
    w(
        "chain-bad-element.toml",
        "[[nonlinearity]]\nkind = \"rate-limit\"\nrate = 1.0\n[[nonlinearity]]\nkind = \"saturation\"\nlimit = -1.0\n",
    );
    w(
        "chain-ok.toml",
        "[[nonlinearity]]\nkind = \"rate-limit\"\nrate = 1.0\n[[nonlinearity]]\nkind = \"saturation\"\nlimit = 1.0\n",
    );
    w(
        "chain-sine.toml",
        "[[nonlinearity]]\nkind = \"sine\"\n[[nonlinearity]]\nkind = \"saturation\"\nlimit = 1.0\n",
    );
    w(
        "chain-engine-first.toml",
        "[[nonlinearity]]\nkind = \"engine\"\nxi = 0.5\nwn = 5.0\nbeta_limit_deg = 30.0\n[[nonlinearity]]\nkind = \"saturation\"\nlimit = 1.0\n",
    );
    w(
        "chain-only-linear.toml",
        "[[nonlinearity]]\nkind = \"linear\"\nnum = [1.0]\nden = [1.0, 1.0]\n",
    );
    let vehicle = |body: &str| {
        format!("[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 20.0\na1 = 12.0\n{body}")
    };
    std::fs::write(
        dir.join("vehicle-rate-limit.toml"),
        vehicle("[engine]\nxi = 0.4\nwn = 3.0\nrate_limit_deg_s = -30.0\n"),
    )
    .unwrap();
    std::fs::write(
        dir.join("vehicle-command-limit.toml"),
        vehicle("command_limit_deg = 0.0\n[engine]\nxi = 0.4\nwn = 3.0\n"),
    )
    .unwrap();
}

/// The cases: the invocation and a word its one-line message must contain.
pub fn cases() -> Vec<(Vec<&'static str>, &'static str)> {
    let c: [(&[&'static str], &'static str); 14] = [
        (&["linear", "--loop", "@chain-empty.toml"], "empty chain"),
        (
            &["linear", "--loop", "@chain-unknown.toml"],
            "nonlinearity[1]",
        ),
        // The allowed kinds name the chain's linear block too.
        (
            &["linear", "--loop", "@chain-unknown.toml"],
            "linear, with num and den",
        ),
        (&["linear", "--loop", "@chain-improper.toml"], "proper"),
        (
            &["linear", "--loop", "@chain-bad-element.toml"],
            "nonlinearity[1].limit",
        ),
        (
            &["linear", "--loop", "@chain-only-linear.toml"],
            "nonlinear element",
        ),
        (
            &["limit-cycles", "--loop", "@vehicle-rate-limit.toml"],
            "rate_limit_deg_s",
        ),
        (
            &["linear", "--loop", "@vehicle-command-limit.toml"],
            "command_limit_deg",
        ),
        // A chain that an analysis does not take yet is refused by name, not run as one element.
        // Harmonic balance of a chain runs its time domain's steady state: what that does not
        // take is named by the stage.
        (
            &["limit-cycles", "--loop", "@chain-sine.toml"],
            "nonlinearity[0]",
        ),
        (
            &["boundaries", "--loop", "@chain-sine.toml"],
            "nonlinearity[0]",
        ),
        // Exact orbits, verify and attractors take chains, with a delay too; a bad delay is
        // refused by name.
        (
            &["orbit", "--loop", "@chain-ok.toml", "--delay", "-0.5"],
            "delay",
        ),
        // What the chain's time domain does not take yet, named by the stage.
        (
            &["simulate", "--loop", "@chain-sine.toml"],
            "nonlinearity[0]",
        ),
        (
            &["simulate", "--loop", "@chain-engine-first.toml"],
            "last stage",
        ),
        (
            &["simulate", "--loop", "@chain-bad-element.toml"],
            "nonlinearity[1].limit",
        ),
    ];
    c.iter().map(|(a, w)| (a.to_vec(), *w)).collect()
}
