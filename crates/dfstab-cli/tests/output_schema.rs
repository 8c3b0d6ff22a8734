//! One output schema per command (issue 21 point 2, docs/output.md).
//!
//! For `linear`, `limit-cycles`, `boundaries`, `gain-phase`, `root-locus`, `df` (a loop's element)
//! and `loop --show`:
//! - the paper's flags and the same loop written as a vehicle loop file give identical JSON, CSV and
//!   tables, byte for byte (also with lists typed beside the file);
//! - the JSON of the paper's loop, a saturation loop, a relay loop and a `[linear]` loop with the
//!   engine has exactly the keys docs/output.md lists for the command (engine keys exactly on
//!   engine loops, vehicle keys exactly on vehicle loops), and every listed path occurs;
//! - the CSV header is `loop`, the varying parameters, then the documented columns.

mod common;

use std::collections::{BTreeMap, BTreeSet};

use serde_json::Value;

/// The key spec of one path: (key, optional, condition).
type Spec = Vec<(String, bool, Option<String>)>;

/// The `keys` and `columns` blocks of every section of docs/output.md (the conventions'
/// summary block under the name `*`).
fn documented() -> BTreeMap<String, (BTreeMap<String, Spec>, Vec<String>)> {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/output.md"))
            .expect("docs/output.md");
    let mut out: BTreeMap<String, (BTreeMap<String, Spec>, Vec<String>)> = BTreeMap::new();
    let mut section = "*".to_string();
    let mut block: Option<String> = None;
    for line in text.lines() {
        if let Some(h) = line.strip_prefix("## ") {
            section = h.trim_matches('`').to_string();
            continue;
        }
        if let Some(info) = line.strip_prefix("```") {
            block = match block {
                Some(_) => None,
                None => Some(info.trim().to_string()),
            };
            continue;
        }
        let entry = out.entry(section.clone()).or_default();
        match block.as_deref() {
            Some("keys") => {
                let (path, keys) = line.split_once(':').expect("path: keys");
                let spec = keys
                    .split_whitespace()
                    .map(|k| {
                        let (k, cond) = match k.split_once('[') {
                            Some((k, c)) => (k, Some(c.trim_end_matches(']').to_string())),
                            None => (k, None),
                        };
                        let opt = k.ends_with('?');
                        (k.trim_end_matches('?').to_string(), opt, cond)
                    })
                    .collect();
                entry.0.insert(path.trim().to_string(), spec);
            }
            Some("columns") => entry.1 = line.split_whitespace().map(String::from).collect(),
            _ => {}
        }
    }
    out
}

/// The conditions a loop meets: `engine`, `vehicle`, `paper`.
fn conditions(summary: &Value) -> BTreeSet<&'static str> {
    let mut c = BTreeSet::new();
    if summary["element"]["kind"] == "engine" {
        c.insert("engine");
    }
    if let Some(p) = summary.get("plant") {
        c.insert("vehicle");
        let rigid = ["bending", "slosh", "filters"]
            .iter()
            .all(|k| p[k].as_array().is_some_and(|a| a.is_empty()));
        if rigid && c.contains("engine") {
            c.insert("paper");
        }
    }
    c
}

/// The objects (or values) at `path` below `v`: `a[]` is every element of `a`, `a.b` a key.
fn at<'a>(v: &'a Value, path: &str) -> Vec<&'a Value> {
    let mut cur = vec![v];
    for seg in path.split('.') {
        let (key, arrays) = match seg.find('[') {
            Some(i) => (&seg[..i], seg[i..].matches("[]").count()),
            None => (seg, 0),
        };
        let mut next: Vec<&Value> = cur.iter().filter_map(|x| x.get(key)).collect();
        for _ in 0..arrays {
            next = next
                .iter()
                .flat_map(|x| x.as_array().into_iter().flatten())
                .collect();
        }
        cur = next;
    }
    cur
}

/// Checks one JSON document against the command's and the summary's key specs; returns the paths
/// seen.
fn check_keys(
    cmd: &str,
    what: &str,
    doc: &Value,
    specs: &BTreeMap<String, Spec>,
    seen: &mut BTreeSet<String>,
) {
    let keys: Vec<&String> = doc.as_object().unwrap().keys().collect();
    assert_eq!(keys, ["loops"], "{cmd} {what}: top-level keys");
    for lp in doc["loops"].as_array().unwrap() {
        let cond = conditions(&lp["loop"]);
        let wrapped = serde_json::json!({ "loops": [lp] });
        for (path, spec) in specs {
            for obj in at(&wrapped, path) {
                seen.insert(path.clone());
                let have: BTreeSet<&str> = obj
                    .as_object()
                    .unwrap_or_else(|| panic!("{cmd} {what}: {path} is not an object: {obj}"))
                    .keys()
                    .map(String::as_str)
                    .collect();
                for k in &have {
                    assert!(
                        spec.iter().any(|(s, _, _)| s == k),
                        "{cmd} {what}: undocumented key `{k}` at {path}"
                    );
                }
                for (k, opt, c) in spec {
                    let applies = c.as_deref().is_none_or(|c| cond.contains(c));
                    let present = have.contains(k.as_str());
                    if !applies {
                        assert!(!present, "{cmd} {what}: `{k}` at {path} only for {c:?}");
                    } else if !opt {
                        assert!(present, "{cmd} {what}: `{k}` missing at {path}");
                    }
                }
            }
        }
    }
}

fn run(args: &[&str]) -> Vec<u8> {
    let out = common::dfstab(args);
    assert!(out.status.success(), "{args:?}: {out:?}");
    out.stdout
}

fn write(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

const VEHICLE: &str = "[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 20\na1 = 35\n[engine]\nxi = 0.4\nwn = 2\nbeta_limit_deg = 90\n";
const SAT: &str = "[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 12.0\n[nonlinearity]\nkind = \"saturation\"\nlimit = 1.0\n";
const RELAY: &str = "[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 2.0\n[nonlinearity]\nkind = \"relay\"\n";
const ENGINE: &str = "[linear]\nnum = [4.0]\nden = [1.0, 1.0, 0.0]\ngain = 1.0\n[nonlinearity]\nkind = \"engine\"\nxi = 0.4\nwn = 2.0\nbeta_limit_deg = 45.0\n";

/// Per command: (paper flags, the same as arguments beside the vehicle file, extra arguments for
/// the other loop files, whether the relay loop applies).
struct Case {
    cmd: &'static [&'static str],
    paper: &'static [&'static str],
    file: &'static [&'static str],
    other: &'static [&'static str],
    relay: bool,
}

const CASES: &[Case] = &[
    Case {
        cmd: &["linear"],
        paper: &["--xi", "0.4", "--wn", "2,3", "--a0", "20"],
        file: &["--wn", "2,3"],
        other: &[],
        relay: false,
    },
    Case {
        cmd: &["limit-cycles"],
        paper: &["--a1", "12,35", "--beta-limit", "90,45"],
        file: &["--a1", "12,35", "--beta-limit", "90,45"],
        other: &[],
        relay: true,
    },
    Case {
        cmd: &["boundaries"],
        paper: &["--a0", "20", "--wn", "2", "--a1-max", "40"],
        file: &["--a1-max", "40"],
        other: &["--a1-max", "20"],
        relay: true,
    },
    Case {
        cmd: &["gain-phase"],
        paper: &["--a1", "12,35", "--points", "20"],
        file: &["--a1", "12,35", "--points", "20"],
        other: &["--points", "20"],
        relay: true,
    },
    Case {
        cmd: &["root-locus"],
        paper: &["--points", "11", "--a0", "10,20"],
        file: &["--points", "11", "--a0", "10,20"],
        other: &["--points", "11", "--a1-max", "10"],
        relay: false,
    },
    Case {
        cmd: &["margins"],
        paper: &["--a1", "35"],
        file: &["--a1", "35"],
        other: &[],
        relay: true,
    },
    Case {
        cmd: &["df"],
        paper: &["--w", "1,2", "--sigma", "0.5,1.5"],
        file: &["--w", "1,2", "--sigma", "0.5,1.5"],
        other: &["--w", "1,2", "--amplitude", "0.5,2"],
        relay: true,
    },
    Case {
        cmd: &["orbit", "--continue"],
        paper: &["34:36", "--a1", "35", "--beta-limit", "45"],
        file: &["34:36", "--a1", "35", "--beta-limit", "45"],
        other: &["12:13", "--gain", "12"],
        relay: false,
    },
    Case {
        cmd: &["attractor"],
        paper: &["--a1", "35", "--beta-limit", "45", "--time", "2000"],
        file: &["--a1", "35", "--beta-limit", "45", "--time", "2000"],
        other: &["--time", "2000"],
        relay: true,
    },
    Case {
        cmd: &["loop", "--show"],
        paper: &["--xi", "0.4,0.7"],
        file: &["--xi", "0.4,0.7"],
        other: &[],
        relay: true,
    },
];

#[test]
fn every_command_prints_the_documented_layout_for_flags_and_files_alike() {
    let docs = documented();
    let summary = docs["*"].0.clone();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let vehicle = write(d, "vehicle.toml", VEHICLE);
    let others = [
        ("saturation", write(d, "sat.toml", SAT), false),
        ("relay", write(d, "relay.toml", RELAY), true),
        ("engine", write(d, "engine.toml", ENGINE), false),
    ];
    for case in CASES {
        let name = case.cmd.join(" ");
        let section = if name == "loop --show" || name == "orbit --continue" {
            &name
        } else {
            case.cmd[0]
        };
        let (specs, columns) = docs
            .get(section)
            .unwrap_or_else(|| panic!("docs/output.md has no section for `{name}`"));
        assert!(!specs.is_empty() && !columns.is_empty(), "{name}");
        let mut specs = specs.clone();
        specs.extend(summary.clone());
        let mut seen = BTreeSet::new();
        let with = |extra: &[&str], fmt: &str| -> Vec<u8> {
            let mut a: Vec<&str> = case.cmd.to_vec();
            a.extend(extra);
            a.extend(["--format", fmt]);
            run(&a)
        };
        for fmt in ["json", "csv", "table"] {
            let paper = with(case.paper, fmt);
            // `--loop FILE` after the case's arguments (`--continue` takes the next word).
            let mut file_args = case.file.to_vec();
            file_args.extend(["--loop", vehicle.as_str()]);
            let file = with(&file_args, fmt);
            assert!(
                paper == file,
                "{name} --format {fmt}: the paper's flags and the file differ:\n{}\n---\n{}",
                String::from_utf8_lossy(&paper),
                String::from_utf8_lossy(&file)
            );
            if fmt == "json" {
                let v: Value = serde_json::from_slice(&paper).unwrap();
                check_keys(&name, "paper", &v, &specs, &mut seen);
            }
            if fmt == "csv" {
                // The varying parameters of the case, then the documented columns.
                let text = String::from_utf8(paper).unwrap();
                let head: Vec<&str> = text.lines().next().unwrap().split(',').collect();
                let v: Value = serde_json::from_slice(&with(case.paper, "json")).unwrap();
                let cond = conditions(&v["loops"][0]["loop"]);
                check_columns(&name, &head, columns, &cond);
            }
        }
        if name == "boundaries" {
            let v: Value =
                serde_json::from_slice(&with(&["--a0", "20", "--wn", "2", "--exact"], "json"))
                    .unwrap();
            check_keys(&name, "exact", &v, &specs, &mut seen);
        }
        for (what, f, relay) in &others {
            if *relay && !case.relay {
                continue;
            }
            let mut a = case.other.to_vec();
            a.extend(["--loop", f.as_str()]);
            let v: Value = serde_json::from_slice(&with(&a, "json")).unwrap();
            check_keys(&name, what, &v, &specs, &mut seen);
            let text = String::from_utf8(with(&a, "csv")).unwrap();
            let head: Vec<&str> = text.lines().next().unwrap().split(',').collect();
            check_columns(&name, &head, columns, &conditions(&v["loops"][0]["loop"]));
        }
        for path in specs.keys() {
            assert!(seen.contains(path), "{name}: no output had {path}");
        }
    }
}

/// `head` is `loop`, the parameters that vary, then the documented columns that apply.
fn check_columns(cmd: &str, head: &[&str], doc: &[String], cond: &BTreeSet<&str>) {
    assert_eq!(head[0], "loop", "{cmd}: {head:?}");
    let params = ["xi", "wn", "a0", "beta_limit_deg"];
    let n = head[1..].iter().take_while(|c| params.contains(c)).count();
    let rest = &head[1 + n..];
    let mut want = Vec::new();
    for c in doc {
        let (c, cnd) = match c.split_once('[') {
            Some((c, k)) => (c, Some(k.trim_end_matches(']'))),
            None => (c.as_str(), None),
        };
        if cnd.is_some_and(|k| !cond.contains(k)) {
            continue;
        }
        let opt = c.ends_with('?');
        let c = c.trim_end_matches('?');
        if opt && !rest.contains(&c) {
            continue;
        }
        want.push(c);
    }
    assert_eq!(rest, want.as_slice(), "{cmd}: CSV columns {head:?}");
}

/// The lists typed beside a file are the same product as the paper's flags: `linear --wn 2,3`
/// gives two loops, with `wn` as the only varying column.
#[test]
fn lists_beside_a_file_vary_the_loop() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "v.toml", VEHICLE);
    let text = String::from_utf8(run(&[
        "linear", "--loop", &f, "--wn", "2,3", "--a0", "10,20", "--format", "csv",
    ]))
    .unwrap();
    let head = text.lines().next().unwrap();
    assert!(head.starts_with("loop,wn,a0,row,"), "{head}");
    let v: Value = serde_json::from_slice(&run(&[
        "linear", "--loop", &f, "--wn", "2,3", "--a0", "10,20", "--format", "json",
    ]))
    .unwrap();
    let got: Vec<(f64, f64)> = v["loops"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| {
            (
                l["loop"]["element"]["wn"].as_f64().unwrap(),
                l["loop"]["a0"].as_f64().unwrap(),
            )
        })
        .collect();
    assert_eq!(got, [(2.0, 10.0), (2.0, 20.0), (3.0, 10.0), (3.0, 20.0)]);
}
