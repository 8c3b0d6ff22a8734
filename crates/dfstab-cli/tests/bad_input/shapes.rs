//! The bad-input corpus's cases of issue 24 item 5 (elements of any shape): a table, a polynomial,
//! an asymmetric saturation, a three-level relay and offsets, each refused naming its key.
//! Fixtures and cases, appended to [`super::corpus`]'s.

use std::path::Path;

/// The good loop file the fixtures break.
const LOOP: &str =
    "[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 12.0\n[nonlinearity]\n";

/// Writes the fixtures these cases use into `dir`.
pub fn fixtures(dir: &Path) {
    let w =
        |name: &str, body: &str| std::fs::write(dir.join(name), format!("{LOOP}{body}")).unwrap();
    w("loop-table-empty.toml", "kind = \"table\"\npoints = []\n");
    w(
        "loop-table-order.toml",
        "kind = \"table\"\npoints = [[0.0, 0.0], [1.0, 1.0], [0.5, 2.0]]\n",
    );
    let many: Vec<String> = (0..17).map(|i| format!("[{i}.0, 0.0]")).collect();
    w(
        "loop-table-many.toml",
        &format!("kind = \"table\"\npoints = [{}]\n", many.join(", ")),
    );
    w(
        "loop-poly-degree.toml",
        &format!(
            "kind = \"polynomial\"\ncoefficients = [{}]\n",
            ["1.0"; 17].join(", ")
        ),
    );
    w(
        "loop-poly-empty.toml",
        "kind = \"polynomial\"\ncoefficients = []\n",
    );
    w(
        "loop-asym.toml",
        "kind = \"saturation\"\nlower = 1.0\nupper = 0.5\n",
    );
    w(
        "loop-three-level.toml",
        "kind = \"three-level-relay\"\nlimit = -0.2\n",
    );
    w(
        "loop-offset-sine.toml",
        "kind = \"sine\"\ninput_offset = 0.1\n",
    );
}

/// The cases: the invocation and a word its one-line message must contain.
pub fn cases() -> Vec<(Vec<&'static str>, &'static str)> {
    let c: [(&[&'static str], &'static str); 8] = [
        (
            &["limit-cycles", "--loop", "@loop-table-empty.toml"],
            "points",
        ),
        (
            &["limit-cycles", "--loop", "@loop-table-order.toml"],
            "increasing",
        ),
        (
            &["limit-cycles", "--loop", "@loop-table-many.toml"],
            "points",
        ),
        (
            &["simulate", "--loop", "@loop-poly-degree.toml"],
            "coefficients",
        ),
        (
            &["limit-cycles", "--loop", "@loop-poly-empty.toml"],
            "coefficients",
        ),
        (&["limit-cycles", "--loop", "@loop-asym.toml"], "lower"),
        (&["simulate", "--loop", "@loop-three-level.toml"], "limit"),
        (
            &["limit-cycles", "--loop", "@loop-offset-sine.toml"],
            "input_offset",
        ),
    ];
    c.iter().map(|(a, w)| (a.to_vec(), *w)).collect()
}
