//! Every command's `--help` reads as a user expects: defaults written as they would be typed.
//!
//! Issue 25: `simulate --help` showed the `--rtol` default as `0.0000000001` (clap prints an
//! `f64` default with `Display`); the small defaults are now given as text (`1e-10`).

use std::process::Command;

fn help(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_dfstab"))
        .args(args)
        .arg("--help")
        .output()
        .expect("dfstab runs");
    assert!(out.status.success(), "{args:?} --help: {:?}", out.status);
    String::from_utf8(out.stdout).expect("UTF-8 help")
}

/// The subcommands `dfstab --help` lists.
fn commands() -> Vec<String> {
    let top = help(&[]);
    let start = top.find("Commands:").expect("a Commands: section");
    top[start..]
        .lines()
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        // a command's line; its wrapped description continues further in
        .filter(|l| !l.starts_with("   "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|c| c != "help")
        .collect()
}

#[test]
fn no_default_is_printed_as_a_long_decimal() {
    let cmds = commands();
    assert!(cmds.len() >= 15, "{cmds:?}");
    for c in &cmds {
        let h = help(&[c]);
        for line in h.lines().filter(|l| l.contains("[default:")) {
            let d = &line[line.find("[default:").unwrap()..];
            assert!(!d.contains("0.0000"), "{c}: {line}");
        }
    }
    let sim = help(&["simulate"]);
    assert!(sim.contains("[default: 1e-10]"), "{sim}");
    let orbit = help(&["orbit"]);
    assert!(orbit.contains("[default: 1e-9]") && orbit.contains("[default: 1e-11]"));
}
