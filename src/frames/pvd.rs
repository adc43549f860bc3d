//! The ParaView collection index (`.pvd`): a time-stamped list of frame files, written and
//! read here (a few lines of XML; no dependency).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::error::FrameError;

/// One dataset of a `.pvd` collection.
#[derive(Clone, Debug, PartialEq)]
pub struct PvdEntry {
    /// Simulated time.
    pub time: f64,
    /// The file, relative to the `.pvd` file's directory.
    pub file: PathBuf,
}

/// Writes a ParaView collection listing `entries` (time steps and their files).
pub fn write_pvd(path: &Path, entries: &[PvdEntry]) -> Result<(), FrameError> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for e in entries {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
            e.time,
            xml_escape(&e.file.to_string_lossy())
        );
    }
    s += "  </Collection>\n</VTKFile>\n";
    // Written to a temporary file and renamed, so that a reader never sees half an index.
    let tmp = path.with_extension("pvd.tmp");
    std::fs::write(&tmp, s).map_err(FrameError::io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(FrameError::io(path))
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('"', "&quot;").replace('<', "&lt;").replace('>', "&gt;")
}

fn attribute<'a>(line: &'a str, name: &str) -> Option<&'a str> {
    let key = format!("{name}=\"");
    let start = line.find(&key)? + key.len();
    let len = line[start..].find('"')?;
    Some(&line[start..start + len])
}

/// Reads the `DataSet` entries of a `.pvd` file written by [`write_pvd`] (one per line).
pub fn read_pvd(path: &Path) -> Result<Vec<PvdEntry>, FrameError> {
    let text = std::fs::read_to_string(path).map_err(FrameError::io(path))?;
    if !text.contains("type=\"Collection\"") {
        return Err(FrameError::parse(path, 1, "not a VTK Collection file"));
    }
    let mut entries = Vec::new();
    for (k, line) in text.lines().enumerate().filter(|(_, l)| l.contains("<DataSet")) {
        let bad = |m: &str| FrameError::parse(path, k + 1, m);
        let time = attribute(line, "timestep").and_then(|t| t.parse().ok()).ok_or_else(|| bad("no timestep"))?;
        let file = attribute(line, "file").ok_or_else(|| bad("no file"))?;
        let file = file.replace("&quot;", "\"").replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&");
        entries.push(PvdEntry { time, file: PathBuf::from(file) });
    }
    Ok(entries)
}
