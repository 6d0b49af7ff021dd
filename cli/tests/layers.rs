//! The layer table of the README holds for the dependency graph: the FMU crates link the
//! physics and the FMI export, never the master, the command line parser or the plotting
//! library. Checked twice, because feature unification is what once leaked them (the physics
//! crate had a default `cli` feature that a workspace build turned on for every dependent):
//! - `cargo tree -p <fmu crate> -e normal`: the crate built on its own;
//! - `cargo tree --workspace -e normal`: the same crate's subtree with the features of a
//!   whole-workspace build, and the inverse trees of the forbidden packages (no dependent of
//!   `cosim`, `clap` or `plotters` is the physics crate or an FMU crate).
//!
//! And the master stands beside the physics, not on it: `cosim` uses the hybrid solvers of
//! package `thermoreg-hybrid` for Model Exchange, never the physics crate `thermoreg`.

use std::process::Command;

/// Packages that only the studies and the command line may link.
const FORBIDDEN: [&str; 3] = ["cosim", "clap", "plotters"];
/// The FMU crates: each links the physics crate (the plants and the profile for its `Range`).
const FMU_CRATES: [&str; 4] = [
    "spiking-regulator",
    "thermal-plant",
    "peltier-plant",
    "ambient-profile",
];
/// The physics crate and the FMU crates built on it.
const PHYSICS_SIDE: [&str; 5] = [
    "thermoreg",
    "spiking-regulator",
    "thermal-plant",
    "peltier-plant",
    "ambient-profile",
];

/// `cargo tree` on this workspace with `--prefix depth` (each line: depth, then `name vX.Y.Z`).
fn cargo_tree(args: &[&str]) -> Vec<(usize, String)> {
    let manifest = concat!(env!("CARGO_MANIFEST_DIR"), "/../Cargo.toml");
    let output = Command::new(env!("CARGO"))
        .args(["tree", "--offline", "--manifest-path", manifest])
        .args(["-e", "normal", "--prefix", "depth"])
        .args(args)
        .output()
        .expect("run cargo tree");
    assert!(
        output.status.success(),
        "cargo tree {args:?} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout)
        .lines()
        .filter_map(|line| {
            let digits = line.chars().take_while(char::is_ascii_digit).count();
            let depth = line[..digits].parse().ok()?;
            let name = line[digits..].split_whitespace().next()?.to_string();
            Some((depth, name))
        })
        .collect()
}

fn assert_clean(root: &str, tree: &[(usize, String)], context: &str) {
    let leaked: Vec<&str> = tree
        .iter()
        .map(|(_, name)| name.as_str())
        .filter(|name| FORBIDDEN.contains(name))
        .collect();
    assert!(
        leaked.is_empty(),
        "{root} links {leaked:?} ({context}); the FMU crates must depend on the physics only"
    );
}

#[test]
fn fmu_crates_link_neither_the_master_nor_clap_nor_plotters() {
    // Each FMU crate built on its own.
    for root in FMU_CRATES {
        let tree = cargo_tree(&["-p", root]);
        assert!(
            tree.first().is_some_and(|(d, n)| *d == 0 && n == root),
            "cargo tree -p {root} printed no tree for it: {tree:?}"
        );
        assert_clean(root, &tree, "cargo tree -p");
    }
    // The whole workspace, features unified: each member's subtree is printed after a line
    // of depth 0 naming it.
    let workspace = cargo_tree(&["--workspace"]);
    for root in FMU_CRATES {
        let start = workspace
            .iter()
            .position(|(d, n)| *d == 0 && n == root)
            .unwrap_or_else(|| panic!("no {root} in cargo tree --workspace"));
        let end = workspace[start + 1..]
            .iter()
            .position(|(d, _)| *d == 0)
            .map_or(workspace.len(), |i| start + 1 + i);
        assert_clean(root, &workspace[start..end], "cargo tree --workspace");
    }
    // And nothing on the physics side depends on a forbidden package in a workspace build.
    for forbidden in FORBIDDEN {
        let dependents = cargo_tree(&["--workspace", "-i", forbidden]);
        let bad: Vec<&str> = dependents
            .iter()
            .map(|(_, name)| name.as_str())
            .filter(|name| PHYSICS_SIDE.contains(name))
            .collect();
        assert!(
            bad.is_empty(),
            "{forbidden} is a dependency of {bad:?} in a workspace build (cargo tree --workspace -i {forbidden})"
        );
    }
}

#[test]
fn the_master_uses_the_hybrid_solvers_not_the_physics() {
    let tree = cargo_tree(&["-p", "cosim"]);
    assert!(
        tree.first().is_some_and(|(d, n)| *d == 0 && n == "cosim"),
        "cargo tree -p cosim printed no tree for it: {tree:?}"
    );
    let names: Vec<&str> = tree.iter().map(|(_, n)| n.as_str()).collect();
    assert!(
        names.contains(&"thermoreg-hybrid"),
        "cosim does not link thermoreg-hybrid: {names:?}"
    );
    assert!(
        !names.contains(&"thermoreg"),
        "cosim links the physics crate thermoreg: {names:?}"
    );
    // In a workspace build too: no dependent of the physics crate is the master.
    let dependents = cargo_tree(&["--workspace", "-i", "thermoreg"]);
    assert!(
        dependents.iter().all(|(_, n)| n != "cosim"),
        "cosim depends on thermoreg in a workspace build: {dependents:?}"
    );
    // The hybrid solvers depend on nothing of the project.
    let hybrid = cargo_tree(&["-p", "thermoreg-hybrid"]);
    assert!(
        hybrid
            .iter()
            .skip(1)
            .all(|(_, n)| !n.starts_with("thermoreg") && !n.starts_with("fmi2") && n != "cosim"),
        "{hybrid:?}"
    );
}
