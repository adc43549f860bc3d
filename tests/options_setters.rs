//! Every `#[non_exhaustive]` options struct that declares chainable setters
//! (`chainable_setters!(Type { field: T, … })`, see `src/setters.rs`) lists each of its public
//! fields: outside the crate a struct literal does not compile, so a field without a setter could
//! only be assigned, never chained. The test reads the sources, so a field added later without
//! its setter line fails here with the struct's and the field's name.

use std::path::{Path, PathBuf};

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

/// The text between the `{` that follows `start` and its matching `}`.
fn braced(text: &str, start: usize) -> &str {
    let open = start + text[start..].find('{').unwrap();
    let mut depth = 0;
    for (i, c) in text[open..].char_indices() {
        match c {
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    return &text[open + 1..open + i];
                }
            }
            _ => {}
        }
    }
    panic!("unbalanced braces after byte {start}")
}

/// Names before the top-level `:` of each comma-separated entry (`name: Type`).
fn setter_names(list: &str) -> Vec<String> {
    let (mut names, mut depth, mut entry) = (Vec::new(), 0i32, String::new());
    for c in list.chars().chain(std::iter::once(',')) {
        match c {
            '<' | '(' | '[' => depth += 1,
            '>' | ')' | ']' => depth -= 1,
            ',' if depth == 0 => {
                if let Some((name, _)) = entry.split_once(':') {
                    names.push(name.trim().to_string());
                }
                entry.clear();
                continue;
            }
            _ => {}
        }
        entry.push(c);
    }
    names
}

#[test]
fn every_public_field_of_an_options_struct_has_its_setter() {
    let mut files = Vec::new();
    rust_files(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"), &mut files);
    let (mut checked, mut missing) = (0, Vec::new());
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        let mut from = 0;
        while let Some(k) = text[from..].find("\nchainable_setters!(") {
            let at = from + k + "\nchainable_setters!(".len();
            from = at;
            let ty = text[at..].split(|c: char| !c.is_alphanumeric() && c != '_').next().unwrap();
            let setters = setter_names(braced(&text, at));
            let decl = format!("pub struct {ty} {{");
            let Some(s) = text.find(&decl) else {
                missing.push(format!("{}: {ty} is not declared in the same file", file.display()));
                continue;
            };
            let before = &text[..s];
            let attributes = &before[before.rfind("\n\n").unwrap_or(0)..];
            assert!(attributes.contains("#[non_exhaustive]"), "{ty} has setters but is not #[non_exhaustive]");
            for line in braced(&text, s).lines() {
                let Some(field) = line.trim().strip_prefix("pub ").and_then(|l| l.split_once(':')) else { continue };
                if !setters.iter().any(|n| n == field.0.trim()) {
                    missing.push(format!("{ty}.{} ({})", field.0.trim(), file.display()));
                }
            }
            checked += 1;
        }
    }
    assert!(checked >= 20, "found only {checked} chainable_setters! lists");
    assert!(missing.is_empty(), "public fields without a chainable setter:\n{}", missing.join("\n"));
}
