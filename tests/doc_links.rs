//! Every documentation link points inside the repository: relative links in the Markdown files
//! (README, CHANGELOG, docs/, the workspace members' READMEs) name files that exist under the
//! repository root, and no doc comment or Markdown file refers to a file outside it (such as
//! the `../shared` folder the project was started from), and no doc comment or Markdown file
//! links to the web: sources are cited as text (authors, title, year), so the docs stand on
//! their own offline. Anchors are not checked. Intra-doc links in doc comments are checked by `cargo doc` (`.ci/run` denies
//! rustdoc warnings).

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn files_with(dir: &Path, ext: &str, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name();
        let name = name.to_string_lossy();
        if path.is_dir() {
            if name != "target" && !name.starts_with('.') {
                files_with(&path, ext, out);
            }
        } else if name.ends_with(ext) {
            out.push(path);
        }
    }
}

/// The targets of inline Markdown links `[text](target)` in `text`.
fn link_targets(text: &str) -> Vec<String> {
    let mut targets = Vec::new();
    let mut rest = text;
    while let Some(k) = rest.find("](") {
        let after = &rest[k + 2..];
        let Some(end) = after.find(')') else { break };
        targets.push(after[..end].trim().to_string());
        rest = &after[end..];
    }
    targets
}

#[test]
fn markdown_links_resolve_inside_the_repository() {
    let root = root().canonicalize().unwrap();
    let mut md = Vec::new();
    files_with(&root, ".md", &mut md);
    assert!(md.iter().any(|p| p.ends_with("docs/oracles.md")), "docs/oracles.md is in the repository");
    let mut broken = Vec::new();
    for file in &md {
        let text = std::fs::read_to_string(file).unwrap();
        for target in link_targets(&text) {
            if target.starts_with("http://") || target.starts_with("https://") || target.starts_with('#') {
                continue;
            }
            let path = target.split('#').next().unwrap_or_default();
            let resolved = file.parent().unwrap().join(path);
            match resolved.canonicalize() {
                Ok(p) if p.starts_with(&root) => {}
                _ => broken.push(format!("{}: ({target})", file.strip_prefix(&root).unwrap().display())),
            }
        }
    }
    assert!(broken.is_empty(), "links that do not resolve inside the repository:\n{}", broken.join("\n"));
}

#[test]
fn no_file_refers_outside_the_repository() {
    let root = root();
    let mut files = Vec::new();
    for ext in [".rs", ".md", ".toml"] {
        files_with(&root, ext, &mut files);
    }
    let this = Path::new(file!()).file_name().unwrap();
    let mut outside = Vec::new();
    for file in files.iter().filter(|f| f.file_name() != Some(this)) {
        let text = std::fs::read_to_string(file).unwrap();
        for (n, line) in text.lines().enumerate() {
            if line.contains("../shared") || line.contains("ORACLES.md") || line.contains("CRATES.md") {
                outside.push(format!("{}:{}: {line}", file.strip_prefix(&root).unwrap().display(), n + 1));
            }
        }
    }
    assert!(outside.is_empty(), "references to files outside the repository:\n{}", outside.join("\n"));
}

#[test]
fn no_doc_links_to_the_web() {
    let root = root();
    let mut files = Vec::new();
    for ext in [".rs", ".md"] {
        files_with(&root, ext, &mut files);
    }
    let this = Path::new(file!()).file_name().unwrap();
    let mut web = Vec::new();
    for file in files.iter().filter(|f| f.file_name() != Some(this)) {
        let text = std::fs::read_to_string(file).unwrap();
        let markdown = file.extension().is_some_and(|e| e == "md");
        for (n, line) in text.lines().enumerate() {
            let t = line.trim_start();
            let doc = markdown || t.starts_with("///") || t.starts_with("//!");
            if doc && (line.contains("http://") || line.contains("https://")) {
                web.push(format!("{}:{}: {line}", file.strip_prefix(&root).unwrap().display(), n + 1));
            }
        }
    }
    assert!(web.is_empty(), "doc links that leave the repository:\n{}", web.join("\n"));
}
