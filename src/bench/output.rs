//! Writes the report's files into the output directory: `results.json`, `results.csv`,
//! `results.txt` (the command line adds its SVG plots).

use std::path::{Path, PathBuf};

use super::error::BenchError;
use super::report::SuiteReport;

/// Writes every file; returns their paths.
pub fn write_all(report: &SuiteReport, dir: &Path) -> Result<Vec<PathBuf>, BenchError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| BenchError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let mut files = Vec::new();
    let json = serde_json::to_string_pretty(report).expect("plain data serializes");
    for (name, text) in [
        ("results.json", json),
        ("results.csv", super::csv::render(report)),
        ("results.txt", super::table::render(report)),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(io(&path))?;
        files.push(path);
    }
    Ok(files)
}
