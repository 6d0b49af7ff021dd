//! The physics crate's modules form layers (src/lib.rs): each uses only modules below it, so
//! the module graph has no cycle, and no module uses an ancestor of its own (a child that
//! reaches back into its parent closes a cycle through the parent's `mod` declaration).
//!
//! The graph is read from the source: every `crate::a::b` path, every `super::` path, and
//! every `use child::` of a declared child module, resolved to the longest module prefix.
//! Comments and `#[cfg(test)]` sections are left out (unit tests may `use super::*`). The
//! command line (`src/cli`, `src/main.rs`) and the studies (`src/scenarios.rs`) are not part
//! of the physics and are leaving the crate (README, layer table); they are not checked.
//! `crate::hybrid` is not a module of this crate but the package thermoreg-hybrid re-exported
//! (src/lib.rs): a layer below the physics whose direction cargo enforces (it cannot depend on
//! this crate), so paths into it are no edges of this graph.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Names in the crate root that are other packages re-exported (`pub use thermoreg_hybrid as
/// hybrid`), not modules of this crate.
const REEXPORTED_PACKAGES: [&str; 1] = ["hybrid"];

/// Module paths of the crate's files, relative to `src`, not counting what is not physics.
fn modules(src: &Path) -> BTreeMap<String, PathBuf> {
    let mut out = BTreeMap::new();
    let mut dirs = vec![src.to_path_buf()];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
                continue;
            }
            if path.extension().and_then(|e| e.to_str()) != Some("rs") {
                continue;
            }
            let rel = path.strip_prefix(src).unwrap().with_extension("");
            let mut parts: Vec<String> = rel
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            if matches!(parts.last().map(String::as_str), Some("mod" | "lib")) {
                parts.pop();
            }
            if matches!(
                parts.first().map(String::as_str),
                Some("cli" | "main" | "scenarios")
            ) {
                continue;
            }
            out.insert(parts.join("::"), path);
        }
    }
    out
}

/// The code of a file without comments and without its `#[cfg(test)]` part.
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let text = text.split("#[cfg(test)]").next().unwrap();
    text.lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n")
}

/// The `a::b::c` path that starts at byte `at` of `s`.
fn path_at(s: &str, at: usize) -> Vec<String> {
    let tail = &s[at..];
    let end = tail
        .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
        .unwrap_or(tail.len());
    tail[..end]
        .split("::")
        .filter(|p| !p.is_empty())
        .map(str::to_owned)
        .collect()
}

fn join(parts: &[String]) -> String {
    parts.join("::")
}

/// Edges `user -> used` between modules.
fn edges(mods: &BTreeMap<String, PathBuf>) -> BTreeSet<(String, String)> {
    let mut out = BTreeSet::new();
    for (m, path) in mods {
        let here: Vec<String> = if m.is_empty() {
            vec![]
        } else {
            m.split("::").map(str::to_owned).collect()
        };
        let parent = &here[..here.len().saturating_sub(1)];
        let src = code(path);
        let mut refs: Vec<Vec<String>> = Vec::new();
        for (at, _) in src.match_indices("crate::") {
            refs.push(path_at(&src, at + "crate::".len()));
        }
        for (at, _) in src.match_indices("super::") {
            let mut p = parent.to_vec();
            p.extend(path_at(&src, at + "super::".len()));
            refs.push(p);
        }
        for line in src.lines() {
            let line = line.trim_start().trim_start_matches("pub ");
            if let Some(rest) = line.strip_prefix("use ") {
                let mut p = here.clone();
                p.extend(path_at(rest, 0));
                refs.push(p);
            }
        }
        for r in refs {
            if r.first()
                .is_some_and(|first| REEXPORTED_PACKAGES.contains(&first.as_str()))
            {
                continue;
            }
            let target = (0..=r.len())
                .rev()
                .map(|k| join(&r[..k]))
                .find(|c| mods.contains_key(c));
            if let Some(t) = target {
                if &t != m {
                    out.insert((m.clone(), t));
                }
            }
        }
    }
    out
}

#[test]
fn physics_modules_have_no_cycles() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mods = modules(&src);
    assert!(
        mods.contains_key("exact::derived") && mods.contains_key("params"),
        "module scan found {:?}",
        mods.keys()
    );
    // The hybrid solvers are their own package (hybrid/), no longer a module here.
    assert!(
        !mods.contains_key("hybrid"),
        "src/hybrid is back; the integrator lives in the package thermoreg-hybrid (hybrid/)"
    );
    let edges = edges(&mods);
    for (a, b) in &edges {
        println!("{} -> {}", if a.is_empty() { "crate" } else { a }, b);
    }
    // A use of an ancestor (the crate root included) closes a cycle with its `mod` line.
    let upward: Vec<_> = edges
        .iter()
        .filter(|(a, b)| a != b && (b.is_empty() || a.starts_with(&format!("{b}::"))))
        .collect();
    assert!(upward.is_empty(), "modules using an ancestor: {upward:?}");
    // Depth-first search for a cycle among the use edges and the `mod` declarations (a
    // parent depends on its children: `exact -> circuit` and `circuit::buffer -> exact` is a
    // cycle through `circuit -> circuit::buffer`, though `exact` names only `crate::circuit`).
    let mut graph: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for (a, b) in &edges {
        graph.entry(a).or_default().push(b);
    }
    for m in mods.keys().filter(|m| !m.is_empty()) {
        let parent = m.rsplit_once("::").map_or("", |(p, _)| p);
        graph.entry(parent).or_default().push(m);
    }
    fn visit<'a>(
        n: &'a str,
        graph: &BTreeMap<&'a str, Vec<&'a str>>,
        stack: &mut Vec<&'a str>,
        done: &mut BTreeSet<&'a str>,
    ) {
        if let Some(i) = stack.iter().position(|&s| s == n) {
            panic!("module cycle: {}", stack[i..].join(" -> ") + " -> " + n);
        }
        if done.contains(n) {
            return;
        }
        stack.push(n);
        for &m in graph.get(n).into_iter().flatten() {
            visit(m, graph, stack, done);
        }
        stack.pop();
        done.insert(n);
    }
    let mut done = BTreeSet::new();
    for m in mods.keys() {
        visit(m, &graph, &mut Vec::new(), &mut done);
    }
}
