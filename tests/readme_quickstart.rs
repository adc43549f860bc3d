//! The README's quick start is `examples/quickstart_cloth.rs`, character for character: the
//! README's block is doc-tested (through `ReadmeDoctests` in `src/lib.rs`), the example is built
//! by `cargo test`, and this test keeps the two the same text.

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
