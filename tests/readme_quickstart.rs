//! The README's quick start is `examples/quickstart_cloth.rs`, character for character: the
//! README's block is doc-tested (through `ReadmeDoctests` in `src/lib.rs`), the example is built
//! by `cargo test`, and this test keeps the two the same text. Every example also has its line
//! in the README's examples table.

#[test]
fn readme_quick_start_is_the_quickstart_example() {
    let readme = include_str!("../README.md");
    let example = include_str!("../examples/quickstart_cloth.rs");
    let section = readme.split("## Quick start").nth(1).expect("README has a Quick start section");
    let block = section.split("```rust\n").nth(1).and_then(|b| b.split("```").next()).expect("a rust block");
    assert_eq!(block, example, "README quick start and examples/quickstart_cloth.rs differ");
    assert!(example.contains("fn main"), "a complete program");
    assert!(example.lines().count() <= 15, "the quick start stays within 15 lines");
}

/// Every example (`examples/NAME.rs` or `examples/NAME/main.rs`) has its row in the README's
/// examples table, `| \`NAME\` | what it shows |` (issue 16: every example with one line).
#[test]
fn every_example_has_a_line_in_the_readme() {
    let readme = include_str!("../README.md");
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut missing = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        let name = if path.is_dir() && path.join("main.rs").exists() {
            entry.file_name().to_string_lossy().into_owned()
        } else if path.extension().is_some_and(|e| e == "rs") {
            path.file_stem().unwrap().to_string_lossy().into_owned()
        } else {
            continue;
        };
        if !readme.contains(&format!("| `{name}` |")) {
            missing.push(name);
        }
    }
    assert!(missing.is_empty(), "examples without a row in the README's examples table: {missing:?}");
}
