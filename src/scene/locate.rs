//! Maps places in the text of a JSON file to [`JsonPath`]s and back.
//!
//! serde_json reports parse errors by line and column; the builder reports semantic errors by
//! path. A single forward scan over the text (tracking the open objects and arrays) turns one
//! into the other, so every error can name both. The scanner assumes the text is JSON up to the
//! place asked about, which is true for any place serde_json reached.

use std::ops::ControlFlow;

use super::echo;
use super::path::{JsonPath, Location, PathSegment};

enum Frame {
    Object { key: Option<String>, expect_key: bool },
    Array { index: usize, started: bool },
}

fn path_of(stack: &[Frame]) -> Vec<PathSegment> {
    stack
        .iter()
        .filter_map(|f| match f {
            Frame::Object { key: Some(k), .. } => Some(PathSegment::Key(k.clone())),
            Frame::Array { index, started: true } => Some(PathSegment::Index(*index)),
            _ => None,
        })
        .collect()
}

/// Scans `text[..end]`, calling `on_value(offset, stack)` at the first byte of every value.
/// Returns the stack of open containers where the scan stopped.
fn scan(text: &str, end: usize, mut on_value: impl FnMut(usize, &[Frame]) -> ControlFlow<()>) -> Vec<Frame> {
    let b = text.as_bytes();
    let end = end.min(b.len());
    let mut stack: Vec<Frame> = Vec::new();
    let mut in_scalar = false;
    let mut i = 0;
    macro_rules! value_start {
        ($at:expr) => {
            if let Some(Frame::Array { started, .. }) = stack.last_mut() {
                *started = true;
            }
            if on_value($at, &stack).is_break() {
                return stack;
            }
        };
    }
    while i < end {
        let c = b[i];
        let scalar_byte = !matches!(c, b'"' | b'{' | b'}' | b'[' | b']' | b',' | b':' | b' ' | b'\t' | b'\n' | b'\r');
        if !scalar_byte {
            in_scalar = false;
        }
        match c {
            b'"' => {
                let mut j = i + 1;
                while j < b.len() && b[j] != b'"' {
                    j += if b[j] == b'\\' { 2 } else { 1 };
                }
                if let Some(Frame::Object { key, expect_key: expect @ true }) = stack.last_mut() {
                    *key = Some(echo::literal(&String::from_utf8_lossy(&b[i + 1..j.min(b.len())])));
                    *expect = false;
                } else {
                    value_start!(i);
                }
                i = j + 1;
                continue;
            }
            b'{' => {
                value_start!(i);
                stack.push(Frame::Object { key: None, expect_key: true });
            }
            b'[' => {
                value_start!(i);
                stack.push(Frame::Array { index: 0, started: false });
            }
            b'}' | b']' => {
                stack.pop();
            }
            b',' => match stack.last_mut() {
                Some(Frame::Object { key, expect_key }) => {
                    *key = None;
                    *expect_key = true;
                }
                Some(Frame::Array { index, .. }) => *index += 1,
                None => {}
            },
            _ if scalar_byte && !in_scalar => {
                in_scalar = true;
                value_start!(i);
            }
            _ => {}
        }
        i += 1;
    }
    stack
}

/// Byte offset just past the character serde_json reports at (`line`, `column`), both 1-based.
fn offset_after(text: &str, line: usize, column: usize) -> usize {
    let line_start =
        if line <= 1 { 0 } else { text.match_indices('\n').nth(line - 2).map_or(text.len(), |(i, _)| i + 1) };
    (line_start + column).min(text.len())
}

/// The path of the innermost value that is open at (`line`, `column`) — where serde_json
/// stopped reading when it reported an error there.
pub fn path_at(text: &str, line: usize, column: usize) -> JsonPath {
    let stack = scan(text, offset_after(text, line, column), |_, _| ControlFlow::Continue(()));
    JsonPath::from_segments(path_of(&stack))
}

/// The line and column where the value at `path` starts, if the text has it.
pub fn location_of(text: &str, path: &JsonPath) -> Option<Location> {
    let target = path.segments();
    let mut found = None;
    scan(text, text.len(), |offset, stack| {
        if path_of(stack) == target {
            found = Some(offset);
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    found.map(|offset| location_of_offset(text, offset))
}

fn location_of_offset(text: &str, offset: usize) -> Location {
    let before = &text.as_bytes()[..offset];
    let line = 1 + before.iter().filter(|&&c| c == b'\n').count();
    let line_start = before.iter().rposition(|&c| c == b'\n').map_or(0, |i| i + 1);
    Location { line, column: offset - line_start + 1 }
}

/// The number literal that ends at or contains the byte just before `end`, if there is one.
/// Works on bytes: serde_json's column may fall inside a multi-byte character.
pub(crate) fn number_before(text: &str, line: usize, column: usize) -> Option<&str> {
    let end = offset_after(text, line, column);
    let b = text.as_bytes();
    let is_num = |c: u8| c.is_ascii_digit() || matches!(c, b'+' | b'-' | b'.' | b'e' | b'E');
    let mut stop = end;
    while stop < b.len() && is_num(b[stop]) {
        stop += 1;
    }
    let mut start = end.min(stop);
    while start > 0 && is_num(b[start - 1]) {
        start -= 1;
    }
    // ASCII bytes only, so always UTF-8; empty when `end` is inside another character.
    let literal = std::str::from_utf8(&b[start..stop]).ok()?;
    literal.starts_with(|c: char| c.is_ascii_digit() || c == '-').then_some(literal)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "{\n  \"particles\": [\n    {\"position\": [0, 1], \"mass\": 2},\n    {\"position\": [3, 4]}\n  ],\n  \"run\": {\"dt\": 0.1}\n}\n";

    #[test]
    fn locates_values_by_path() {
        let p = JsonPath::root().key("particles").index(1).key("position").index(1);
        assert_eq!(location_of(TEXT, &p), Some(Location { line: 4, column: 22 }));
        let p = JsonPath::root().key("run").key("dt");
        assert_eq!(location_of(TEXT, &p), Some(Location { line: 6, column: 17 }));
        assert_eq!(location_of(TEXT, &JsonPath::root().key("forces")), None);
    }

    #[test]
    fn finds_the_path_at_a_position() {
        // The closing brace of particle 1 (where serde_json reports a missing field).
        assert_eq!(path_at(TEXT, 4, 24).to_string(), "particles[1]");
        // Inside the number `2` of particle 0's mass.
        assert_eq!(path_at(TEXT, 3, 34).to_string(), "particles[0].mass");
        assert_eq!(path_at(TEXT, 7, 1).to_string(), "(top level)");
    }

    #[test]
    fn finds_the_number_literal() {
        assert_eq!(number_before("[1e999, 2]", 1, 6), Some("1e999"));
        assert_eq!(number_before("[true]", 1, 5), None);
    }
}
