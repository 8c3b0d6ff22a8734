//! The house rules that keep the layout legible (docs/conventions.md), checked on every run:
//! no import cycle between the top-level modules of any crate's `src/`, and no source file over
//! 1000 lines.
//!
//! The debts still open (issue 21: the `feedback <-> time` cycle and the time domain's long files)
//! are listed in [`KNOWN_CYCLE_EDGES`] and [`KNOWN_LONG_FILES`]: the tests fail on any new one, and
//! on a listed one that has been paid (so the lists only shrink).
//!
//! A top-level module is `src/X.rs` or `src/X/`; it imports `Y` when its non-test, non-comment code
//! names `crate::Y` (also inside `use crate::{Y, ...}` groups). Intra-doc links are comments, so
//! they do not count.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Import edges on a cycle that are known and being removed (issue 21, the time domain's house).
const KNOWN_CYCLE_EDGES: &[&str] = &[];

/// Source files over 1000 lines that are known and being split (issue 21).
const KNOWN_LONG_FILES: &[&str] = &[];

/// Fails naming what is new against `known` and what in `known` is no longer found.
fn ratchet(what: &str, found: &[String], known: &[&str]) {
    let new: Vec<&String> = found
        .iter()
        .filter(|f| !known.contains(&f.as_str()))
        .collect();
    let paid: Vec<&&str> = known
        .iter()
        .filter(|k| !found.iter().any(|f| f == *k))
        .collect();
    assert!(new.is_empty(), "new {what}: {new:?}");
    assert!(
        paid.is_empty(),
        "{what} no longer found (remove them from the known list): {paid:?}"
    );
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The code of a file without its `#[cfg(test)]` tail and its comments.
fn code(text: &str) -> String {
    let text = match text.find("#[cfg(test)]") {
        Some(i) => &text[..i],
        None => text,
    };
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let (mut i, mut in_str) = (0, false);
    while i < b.len() {
        if in_str {
            if b[i] == b'\\' {
                i += 2;
                continue;
            }
            if b[i] == b'"' {
                in_str = false;
            }
            i += 1;
            continue;
        }
        if b[i] == b'"' {
            in_str = true;
            i += 1;
        } else if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            let mut depth = 0usize;
            while i < b.len() {
                if b[i..].starts_with(b"/*") {
                    depth += 1;
                    i += 2;
                } else if b[i..].starts_with(b"*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    out
}

fn ident_at(s: &str) -> String {
    s.chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect()
}

/// The top-level module names a piece of code imports through `crate::`.
fn imports(code: &str) -> BTreeSet<String> {
    let mut names = BTreeSet::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        let before = rest[..i].chars().next_back();
        rest = &rest[i + "crate::".len()..];
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_') {
            continue;
        }
        if let Some(group) = rest.strip_prefix('{') {
            // The top-level names of a `crate::{a::b, c, d::{e, f}}` group.
            let (mut depth, mut cur) = (0i32, String::new());
            for ch in group.chars() {
                match ch {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        names.insert(ident_at(cur.trim()));
                        cur.clear();
                    }
                    _ if depth == 0 => cur.push(ch),
                    _ => {}
                }
            }
            names.insert(ident_at(cur.trim()));
        } else {
            names.insert(ident_at(rest));
        }
    }
    names.remove("");
    names
}

/// Module -> the modules it imports, for one crate's `src/`.
fn graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut modules: BTreeMap<String, Vec<PathBuf>> = BTreeMap::new();
    for e in std::fs::read_dir(src).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_stem().unwrap().to_string_lossy().into_owned();
        if p.is_dir() {
            let mut files = Vec::new();
            rust_files(&p, &mut files);
            modules.entry(name).or_default().extend(files);
        } else if p.extension().is_some_and(|x| x == "rs") && name != "lib" && name != "main" {
            modules.entry(name).or_default().push(p);
        }
    }
    let names: BTreeSet<String> = modules.keys().cloned().collect();
    modules
        .iter()
        .map(|(m, files)| {
            let mut deps = BTreeSet::new();
            for f in files {
                let text = std::fs::read_to_string(f).unwrap();
                deps.extend(
                    imports(&code(&text))
                        .into_iter()
                        .filter(|n| n != m && names.contains(n)),
                );
            }
            (m.clone(), deps)
        })
        .collect()
}

/// The modules on some cycle, as `a -> b` edges between modules that reach each other.
fn cycle_edges(g: &BTreeMap<String, BTreeSet<String>>) -> Vec<String> {
    let reach = |from: &str| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.to_string()];
        while let Some(v) = stack.pop() {
            for w in &g[&v] {
                if seen.insert(w.clone()) {
                    stack.push(w.clone());
                }
            }
        }
        seen
    };
    let mut out = Vec::new();
    for (a, deps) in g {
        for b in deps {
            if reach(b).contains(a) {
                out.push(format!("{a} -> {b}"));
            }
        }
    }
    out
}

#[test]
fn the_import_graph_sees_groups_paths_and_skips_comments() {
    let c = code(
        "use crate::{a::X, b, c::{d, e}};\n// crate::f\n/* crate::g */ let s = \"crate::h\";\n\
         fn x() { crate::i::y(); notcrate::j(); }\n#[cfg(test)]\nmod t { use crate::k; }",
    );
    let got: Vec<String> = imports(&c).into_iter().collect();
    assert_eq!(got, ["a", "b", "c", "i"]);
    let mut g = BTreeMap::new();
    g.insert("p".to_string(), BTreeSet::from(["q".to_string()]));
    g.insert("q".to_string(), BTreeSet::from(["r".to_string()]));
    g.insert("r".to_string(), BTreeSet::from(["p".to_string()]));
    g.insert("s".to_string(), BTreeSet::from(["p".to_string()]));
    assert_eq!(cycle_edges(&g), ["p -> q", "q -> r", "r -> p"]);
}

#[test]
fn no_import_cycle_between_top_level_modules() {
    let mut found = Vec::new();
    for krate in ["dfstab", "dfstab-cli", "dfstab-report", "dfstab-py"] {
        let src = workspace().join("crates").join(krate).join("src");
        let g = graph(&src);
        assert!(g.len() > 2, "{krate}: found only {g:?}");
        found.extend(cycle_edges(&g).into_iter().map(|e| format!("{krate}: {e}")));
    }
    ratchet("import edges on a cycle", &found, KNOWN_CYCLE_EDGES);
}

#[test]
fn no_source_file_over_1000_lines() {
    let root = workspace();
    let mut files = Vec::new();
    for dir in ["crates", "fuzz/fuzz_targets"] {
        let d = root.join(dir);
        if d.is_dir() {
            rust_files(&d, &mut files);
        }
    }
    assert!(files.len() > 50, "found only {} files", files.len());
    let long: Vec<String> = files
        .iter()
        .filter(|f| !f.components().any(|c| c.as_os_str() == "target"))
        .filter(|f| std::fs::read_to_string(f).unwrap().lines().count() > 1000)
        .map(|f| {
            let rel = f.strip_prefix(&root).unwrap_or(f);
            rel.to_string_lossy().replace('\\', "/")
        })
        .collect();
    ratchet("source files over 1000 lines", &long, KNOWN_LONG_FILES);
}
