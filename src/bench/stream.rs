//! `results.jsonl`: every result of a running suite, one JSON object per line, written and
//! flushed as each run finishes, so an interrupted suite keeps what it measured.
//!
//! Each line is `{"phase": P, "case": C, "integrator": I, "result": R}` (`case` and
//! `integrator` absent where they do not apply), with P one of `reference` (R a
//! [`super::report::ReferenceSummary`]), `stability` ([`super::StabilityResult`]),
//! `work-precision` and `tolerance-sweep` ([`super::work_precision::WorkPoint`]), `energy`
//! ([`super::energy_decay::EnergyDecay`]), `cost-growth` ([`super::cost_growth::CostGrowth`]),
//! and a last line `suite` with the wall time once the suite completes. A line is written with
//! one `write` call; a process killed during it can leave a last line without its newline,
//! which [`read_jsonl`] skips.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::Serialize;

use super::error::BenchError;

/// Appends result lines to a `results.jsonl` file.
pub struct ResultStream {
    file: Mutex<File>,
    path: PathBuf,
}

#[derive(Serialize)]
struct Line<'a, T: Serialize> {
    phase: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    case: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    integrator: Option<&'a str>,
    result: &'a T,
}

impl ResultStream {
    /// Creates (truncates) `path`, creating its directory.
    pub fn create(path: &Path) -> Result<Self, BenchError> {
        let io = |source| BenchError::Io { path: path.to_path_buf(), source };
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let file = File::create(path).map_err(io)?;
        Ok(Self { file: Mutex::new(file), path: path.to_path_buf() })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes one line and flushes it.
    pub fn record<T: Serialize>(
        &self,
        phase: &str,
        case: Option<&str>,
        integrator: Option<&str>,
        result: &T,
    ) -> Result<(), BenchError> {
        let mut text = serde_json::to_string(&Line { phase, case, integrator, result }).expect("plain data serializes");
        text.push('\n');
        let mut file = self.file.lock().unwrap_or_else(|e| e.into_inner());
        file.write_all(text.as_bytes())
            .and_then(|()| file.flush())
            .map_err(|source| BenchError::Io { path: self.path.clone(), source })
    }
}

/// Reads the complete lines of a `results.jsonl` (a last line without its newline, from an
/// interrupted write, is skipped) as JSON values.
pub fn read_jsonl(path: &Path) -> Result<Vec<serde_json::Value>, BenchError> {
    let text = std::fs::read_to_string(path).map_err(|source| BenchError::Io { path: path.to_path_buf(), source })?;
    let complete = match text.rfind('\n') {
        Some(end) => &text[..end],
        None => "",
    };
    complete
        .lines()
        .enumerate()
        .map(|(k, line)| {
            serde_json::from_str(line).map_err(|e| BenchError::ResultLine {
                path: path.to_path_buf(),
                line: k + 1,
                message: e.to_string(),
            })
        })
        .collect()
}
