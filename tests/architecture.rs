//! ARCHITECTURE.md's dependency block is what the Cargo.toml files say, and no dependency
//! (normal or dev) closes a cycle between the crates: `cargo metadata` is asked, the block
//! is read, and the two compared.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;

type Graph = BTreeMap<String, BTreeSet<String>>;

/// `(normal, dev)` dependencies among the workspace's own crates, from `cargo metadata`.
fn cargo_graph() -> (Graph, Graph) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let o = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(root)
        .output()
        .expect("cargo metadata runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).expect("metadata is JSON");
    let (mut normal, mut dev) = (Graph::new(), Graph::new());
    for p in m["packages"].as_array().expect("packages") {
        let name = p["name"].as_str().expect("name").to_string();
        let (n, d) = (
            normal.entry(name.clone()).or_default(),
            dev.entry(name).or_default(),
        );
        for dep in p["dependencies"].as_array().expect("dependencies") {
            let dn = dep["name"].as_str().expect("dependency name");
            if !dn.starts_with("snowscape") {
                continue;
            }
            match dep["kind"].as_str() {
                None => n.insert(dn.to_string()),
                Some("dev") => d.insert(dn.to_string()),
                Some(_) => false,
            };
        }
    }
    (normal, dev)
}

/// The ```deps block of ARCHITECTURE.md: `crate: a, b` lines, short names for
/// `snowscape-a`.
fn documented() -> Graph {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("ARCHITECTURE.md"))
            .expect("ARCHITECTURE.md");
    let block = text
        .split("```deps\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a ```deps block");
    block
        .lines()
        .filter_map(|l| l.split_once(':'))
        .map(|(krate, deps)| {
            let deps = deps
                .split(',')
                .map(str::trim)
                .filter(|d| !d.is_empty())
                .map(|d| format!("snowscape-{d}"))
                .collect();
            (krate.trim().to_string(), deps)
        })
        .collect()
}

/// Every crate `from` reaches through normal dependencies.
fn reach(g: &Graph, from: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut todo = vec![from.to_string()];
    while let Some(c) = todo.pop() {
        for d in g.get(&c).into_iter().flatten() {
            if seen.insert(d.clone()) {
                todo.push(d.clone());
            }
        }
    }
    seen
}

#[test]
fn architecture_md_lists_the_dependencies_cargo_has() {
    let (normal, _) = cargo_graph();
    assert_eq!(documented(), normal);
}

#[test]
fn the_scene_names_no_stage_crate_and_no_dependency_closes_a_cycle() {
    let (normal, dev) = cargo_graph();
    let scene = reach(&normal, "snowscape-scene");
    for stage in ["voxel", "snowfall", "surface", "texture", "render"] {
        assert!(
            !scene.contains(&format!("snowscape-{stage}")),
            "scene reaches {stage}"
        );
    }
    for (krate, deps) in normal.iter().chain(&dev) {
        for d in deps {
            assert!(
                !reach(&normal, d).contains(krate),
                "{krate} -> {d} closes a cycle"
            );
        }
    }
}
