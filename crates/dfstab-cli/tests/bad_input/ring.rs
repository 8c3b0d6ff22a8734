//! The bad-input corpus's cases of issue 24 item 2 (rings of blocks): a ring without a
//! nonlinear block, an improper linear block, an unknown kind, a bad element and a bad `[ring]`
//! key, each refused with one line naming the entry; a valid ring refused by the commands that
//! do not take it yet, naming `block`. Fixtures and cases, appended to [`super::corpus`]'s.

use std::path::Path;

/// A valid ring: saturation, `1/(s+1)`, saturation, `1/(s(s+2))`, gain 10.
const RING: &str = "[ring]\ngain = 10.0\n[[block]]\nkind = \"saturation\"\nlimit = 1.0\n[[block]]\nkind = \"linear\"\nnum = [1.0]\nden = [1.0, 1.0]\n[[block]]\nkind = \"saturation\"\nlimit = 0.5\n[[block]]\nkind = \"linear\"\nnum = [1.0]\nden = [1.0, 2.0, 0.0]\n";

/// Writes the fixtures these cases use into `dir`.
pub fn fixtures(dir: &Path) {
    let w = |name: &str, body: &str| std::fs::write(dir.join(name), body).unwrap();
    w("ring-ok.toml", RING);
    w(
        "ring-only-linear.toml",
        "[[block]]\nkind = \"linear\"\nnum = [1.0]\nden = [1.0, 1.0]\n",
    );
    w(
        "ring-improper.toml",
        &RING.replace(
            "num = [1.0]\nden = [1.0, 1.0]",
            "num = [1.0, 0.0, 0.0]\nden = [1.0, 1.0]",
        ),
    );
    w(
        "ring-unknown.toml",
        &RING.replace(
            "kind = \"saturation\"\nlimit = 0.5",
            "kind = \"spring\"\nlimit = 0.5",
        ),
    );
    w(
        "ring-bad-element.toml",
        &RING.replace("limit = 0.5", "limit = -0.5"),
    );
    w(
        "ring-bad-key.toml",
        &RING.replace("gain = 10.0", "gain = 10.0\ndelay = 0.1"),
    );
}

/// The cases: the invocation and a word its one-line message must contain.
pub fn cases() -> Vec<(Vec<&'static str>, &'static str)> {
    let c: [(&[&'static str], &'static str); 7] = [
        (
            &["limit-cycles", "--loop", "@ring-only-linear.toml"],
            "nonlinear block",
        ),
        (
            &["limit-cycles", "--loop", "@ring-improper.toml"],
            "block[1].num",
        ),
        (
            &["limit-cycles", "--loop", "@ring-unknown.toml"],
            "block[2]",
        ),
        (
            &["limit-cycles", "--loop", "@ring-bad-element.toml"],
            "block[2].limit",
        ),
        (&["limit-cycles", "--loop", "@ring-bad-key.toml"], "[ring]"),
        // A ring that a command does not take yet is refused naming `block`.
        // Exact orbits, verify and attractors take rings; a delay does not yet.
        (
            &["attractor", "--loop", "@ring-ok.toml", "--delay", "0.5"],
            "block",
        ),
        (
            &["orbit", "--loop", "@ring-ok.toml", "--delay", "0.5"],
            "block",
        ),
    ];
    c.iter().map(|(a, w)| (a.to_vec(), *w)).collect()
}
