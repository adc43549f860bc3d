//! A JSON layout for scene and state files: the top two levels one entry per line, everything
//! deeper on one line, except arrays of objects (lists of springs), which get one object per
//! line. Line numbers in error messages then point at one particle or one spring.

use std::io::{self, Write};

use serde::Serialize;

/// Writes `value` in the layout described in the module docs.
pub fn to_string_pretty<T: Serialize + ?Sized>(value: &T) -> serde_json::Result<String> {
    let mut out = Vec::new();
    write_pretty(&mut out, value)?;
    // serde_json writes UTF-8 only.
    Ok(String::from_utf8(out).unwrap_or_default())
}

/// Writes `value` to `writer` in the layout described in the module docs, followed by a
/// newline, without building the text in memory first (buffer the writer: the formatter
/// makes many small writes).
pub fn write_pretty<W: Write, T: Serialize + ?Sized>(mut writer: W, value: &T) -> serde_json::Result<()> {
    let mut ser = serde_json::Serializer::with_formatter(&mut writer, LineFormatter::default());
    value.serialize(&mut ser)?;
    writer.write_all(b"\n").map_err(serde_json::Error::io)
}

pub(crate) fn to_string<T: Serialize + ?Sized>(value: &T) -> String {
    // Serializing plain data (string keys only) into memory has no failure mode.
    to_string_pretty(value).expect("serializing a scene to memory")
}

/// Containers up to this depth are written one entry per line.
const EXPANDED_DEPTH: usize = 2;

struct Frame {
    expanded: bool,
    has_items: bool,
    /// An array whose first element has not yet shown whether it is an object.
    pending_first: bool,
}

#[derive(Default)]
struct LineFormatter {
    stack: Vec<Frame>,
}

impl LineFormatter {
    fn newline<W: ?Sized + Write>(&self, w: &mut W) -> io::Result<()> {
        let level = self.stack.iter().filter(|f| f.expanded).count();
        w.write_all(b"\n")?;
        (0..level).try_for_each(|_| w.write_all(b"  "))
    }

    /// Called when a container starts; an array whose first element is an object is expanded.
    fn open<W: ?Sized + Write>(&mut self, w: &mut W, is_object: bool) -> io::Result<()> {
        if let Some(parent) = self.stack.last_mut() {
            if parent.pending_first {
                parent.pending_first = false;
                if is_object {
                    parent.expanded = true;
                    self.newline(w)?;
                }
            }
        }
        let expanded = self.stack.len() < EXPANDED_DEPTH;
        self.stack.push(Frame { expanded, has_items: false, pending_first: false });
        w.write_all(if is_object { b"{" } else { b"[" })
    }

    fn close<W: ?Sized + Write>(&mut self, w: &mut W, is_object: bool) -> io::Result<()> {
        if let Some(frame) = self.stack.pop() {
            if frame.expanded && frame.has_items {
                self.newline(w)?;
            }
        }
        w.write_all(if is_object { b"}" } else { b"]" })
    }

    fn item<W: ?Sized + Write>(&mut self, w: &mut W, first: bool, is_array: bool) -> io::Result<()> {
        let Some(frame) = self.stack.last_mut() else { return Ok(()) };
        frame.has_items = true;
        let expanded = frame.expanded;
        if first && is_array && !expanded {
            frame.pending_first = true;
        }
        if !first {
            w.write_all(if expanded { b"," } else { b", " })?;
        }
        if expanded {
            self.newline(w)?;
        }
        Ok(())
    }
}

impl serde_json::ser::Formatter for LineFormatter {
    fn begin_array<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.open(w, false)
    }
    fn end_array<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.close(w, false)
    }
    fn begin_array_value<W: ?Sized + Write>(&mut self, w: &mut W, first: bool) -> io::Result<()> {
        self.item(w, first, true)
    }
    fn end_array_value<W: ?Sized + Write>(&mut self, _w: &mut W) -> io::Result<()> {
        if let Some(frame) = self.stack.last_mut() {
            frame.pending_first = false;
        }
        Ok(())
    }
    fn begin_object<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.open(w, true)
    }
    fn end_object<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        self.close(w, true)
    }
    fn begin_object_key<W: ?Sized + Write>(&mut self, w: &mut W, first: bool) -> io::Result<()> {
        self.item(w, first, false)
    }
    fn begin_object_value<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        w.write_all(b": ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_puts_one_element_per_line() {
        let v = serde_json::json!({
            "a": [[1.0, 2.0], [3.0, 4.0]],
            "b": [{"type": "s", "list": [{"i": 0}, {"i": 1}]}, {"type": "g"}],
            "c": [],
        });
        let s = to_string(&v);
        let expected = "{\n  \"a\": [\n    [1.0, 2.0],\n    [3.0, 4.0]\n  ],\n  \"b\": [\n    {\"list\": [\n      {\"i\": 0},\n      {\"i\": 1}\n    ], \"type\": \"s\"},\n    {\"type\": \"g\"}\n  ],\n  \"c\": []\n}\n";
        assert_eq!(s, expected);
        assert_eq!(serde_json::from_str::<serde_json::Value>(&s).unwrap(), v);
    }
}
