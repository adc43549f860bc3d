//! A program that depends on `stiff` with default features compiles none of what only the
//! command line needs (clap, indicatif, plotters, the PNG and GIF encoders of `stiff render`:
//! they live in the workspace member `cli/`), nor vtkio (feature `vtk`, off by default).
//!
//! The test writes a tiny downstream crate (`stiff = { path = … }`, default features) into
//! Cargo's per-test scratch directory and asks `cargo tree` for its normal (non-dev, non-build)
//! dependency graph, offline, with the workspace's lock file so the versions are the ones the
//! workspace resolved.

use std::path::Path;
use std::process::Command;

/// Packages a library user must not compile.
const CLI_ONLY: &[&str] =
    &["clap", "clap_derive", "clap_builder", "indicatif", "plotters", "criterion", "png", "gif", "vtkio", "quick-xml"];

/// Package names in `cargo tree --prefix none` output (`name vX.Y.Z (...)`), deduplicated.
fn packages(tree: &str) -> Vec<String> {
    let mut names: Vec<String> = tree.lines().filter_map(|l| l.split_whitespace().next()).map(str::to_string).collect();
    names.sort();
    names.dedup();
    names
}

fn downstream_tree(default_features: bool) -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("downstream-{default_features}"));
    std::fs::create_dir_all(dir.join("src")).unwrap();
    let dependency =
        format!("stiff = {{ path = {:?}, default-features = {default_features} }}", root.display().to_string());
    // The empty [workspace] keeps Cargo from treating the crate as part of a workspace above it.
    let manifest = format!(
        "[package]\nname = \"downstream\"\nversion = \"0.0.0\"\nedition = \"2021\"\npublish = false\n\n\
         [dependencies]\n{dependency}\n\n[workspace]\n"
    );
    std::fs::write(dir.join("Cargo.toml"), manifest).unwrap();
    std::fs::write(
        dir.join("src/main.rs"),
        "use stiff::prelude::*;\nfn main() { let _ = ParticleSystem::<3>::new(); }\n",
    )
    .unwrap();
    std::fs::copy(root.join("Cargo.lock"), dir.join("Cargo.lock")).unwrap();
    let out = Command::new(env!("CARGO"))
        .args(["tree", "--offline", "-e", "normal", "--prefix", "none", "--manifest-path"])
        .arg(dir.join("Cargo.toml"))
        .output()
        .expect("cargo runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "cargo tree failed: {stderr}");
    packages(&String::from_utf8_lossy(&out.stdout))
}

#[test]
fn default_features_pull_in_no_cli_crate() {
    let names = downstream_tree(true);
    assert!(names.iter().any(|n| n == "stiff"), "stiff is in the tree: {names:?}");
    assert!(names.iter().any(|n| n == "faer"), "faer is in the tree: {names:?}");
    let leaked: Vec<&String> = names.iter().filter(|n| CLI_ONLY.contains(&n.as_str())).collect();
    assert!(leaked.is_empty(), "a library user compiles {leaked:?}");
}

#[test]
fn without_default_features_there_is_no_rayon() {
    let names = downstream_tree(false);
    assert!(!names.iter().any(|n| n.starts_with("rayon")), "rayon without the rayon feature: {names:?}");
}
