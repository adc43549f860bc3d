//! Every scheme of the registry (`src/integrator/registry.rs`, the `Variant => Type` lines) has
//! a doc-tested example on its type: the doc comment above `pub struct Type` or `pub type Type`
//! contains a code block. The examples themselves run as doc tests; this test catches a new
//! scheme added without one (issue 16: "a doc example on every integrator type").

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The types named on the right of the registry's `Variant => Type,` lines.
fn registry_types() -> Vec<String> {
    let text = std::fs::read_to_string(root().join("src/integrator/registry.rs")).unwrap();
    let start = text.find("registry! {").expect("the registry! invocation");
    let body = &text[start..text[start..].find('}').map(|e| start + e).unwrap()];
    body.lines()
        .filter_map(|line| line.trim().strip_suffix(',')?.split_once("=>").map(|(_, ty)| ty.trim().to_string()))
        .collect()
}

/// The doc comment lines directly above the line that declares `ty` (attributes skipped), if
/// some file under `src/integrator` declares it.
fn doc_of(ty: &str, files: &[(PathBuf, String)]) -> Option<(PathBuf, Vec<String>)> {
    for (path, text) in files {
        let lines: Vec<&str> = text.lines().collect();
        let Some(k) = lines.iter().position(|l| {
            let rest = l.strip_prefix("pub struct ").or_else(|| l.strip_prefix("pub type "));
            rest.is_some_and(|r| r.strip_prefix(ty).is_some_and(|t| t.starts_with([' ', '<', '='])))
        }) else {
            continue;
        };
        let mut doc = Vec::new();
        for line in lines[..k].iter().rev() {
            let t = line.trim_start();
            if t.starts_with("#[") {
                continue;
            }
            match t.strip_prefix("///") {
                Some(d) => doc.push(d.to_string()),
                None => break,
            }
        }
        doc.reverse();
        return Some((path.clone(), doc));
    }
    None
}

#[test]
fn every_registry_scheme_type_has_a_doc_example() {
    let types = registry_types();
    assert!(types.len() >= 18, "registry parsed to {types:?}");
    let mut paths = Vec::new();
    rust_files(&root().join("src/integrator"), &mut paths);
    let files: Vec<(PathBuf, String)> =
        paths.into_iter().map(|p| (p.clone(), std::fs::read_to_string(&p).unwrap())).collect();
    let mut missing = Vec::new();
    for ty in &types {
        match doc_of(ty, &files) {
            None => missing.push(format!("{ty}: declaration not found under src/integrator")),
            Some((path, doc)) => {
                if !doc.iter().any(|l| l.trim_start().starts_with("```")) {
                    missing.push(format!("{ty} ({}): no code block in its doc comment", path.display()));
                }
            }
        }
    }
    assert!(missing.is_empty(), "schemes without a doc example:\n{}", missing.join("\n"));
}
