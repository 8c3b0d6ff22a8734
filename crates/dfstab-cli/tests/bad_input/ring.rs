//! The bad-input corpus's cases of issue 24 item 2 (rings of blocks): a ring without a
//! nonlinear block, an improper linear block, an unknown kind, a bad element and a bad `[ring]`
//! key, each refused with one line naming the entry; a valid ring refused by the commands that
//! do not take it yet, naming `block`; what the ring's time domain does not take (a table, a
//! chain block's polynomial stage, an engine before the last place) refused naming the block,
//! `block[i]` or `block[i].stage[j]`, not the chain's stage. Fixtures and cases, appended to [`super::corpus`]'s.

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
    // Rings read from block 1 (block 0 is the closing link's), so that a stage of the ring's
    // chain and its block have different indices: what the time domain refuses names the block.
    let from1 = |third: &str| {
        format!(
            "[ring]\ngain = 2.0\n[[block]]\nkind = \"linear\"\nnum = [1.0]\nden = [1.0, 2.0, 0.0]\n\
             [[block]]\nkind = \"saturation\"\nlimit = 1.0\n[[block]]\nkind = \"linear\"\nnum = [1.0]\n\
             den = [1.0, 1.0]\n{third}"
        )
    };
    w(
        "ring-time-table.toml",
        &from1("[[block]]\nkind = \"table\"\npoints = [[-1.0, -1.0], [1.0, 1.0]]\n"),
    );
    w(
        "ring-time-stage.toml",
        &from1(
            "[[block]]\nkind = \"chain\"\n[[block.stage]]\nkind = \"saturation\"\nlimit = 2.0\n\
             [[block.stage]]\nkind = \"polynomial\"\ncoefficients = [0.0, 1.0, 0.0, -0.1]\n",
        ),
    );
    w(
        "ring-time-engine.toml",
        &from1("[[block]]\nkind = \"saturation\"\nlimit = 0.5\n").replace(
            "kind = \"saturation\"\nlimit = 1.0",
            "kind = \"engine\"\nxi = 0.4\nwn = 2.0\nbeta_limit_deg = 90.0",
        ),
    );
}

/// The cases: the invocation and a word its one-line message must contain.
pub fn cases() -> Vec<(Vec<&'static str>, &'static str)> {
    let c: [(&[&'static str], &'static str); 9] = [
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
        // Exact orbits, verify and attractors take rings, with a delay too (a ring runs as its
        // chain); a bad delay is refused by name.
        (
            &["orbit", "--loop", "@ring-ok.toml", "--delay", "-0.5"],
            "delay",
        ),
        // What the time domain does not take is named by its block (the ring's chain's stage
        // 2 is block 3, stage 3 is block 3's stage 1, stage 0 is block 1), as at load.
        (&["simulate", "--loop", "@ring-time-table.toml"], "block[3]"),
        (
            &["simulate", "--loop", "@ring-time-stage.toml"],
            "block[3].stage[1]",
        ),
        (&["orbit", "--loop", "@ring-time-engine.toml"], "block[1]"),
    ];
    c.iter().map(|(a, w)| (a.to_vec(), *w)).collect()
}
