use std::path::PathBuf;

use crate::integrator::StepError;
use crate::scene::SceneError;

/// Why the benchmark suite (or one of its measurements) could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// `--case` names no registered case.
    #[error("unknown case '{name}' (see `stiff bench --list`)")]
    UnknownCase {
        /// The name given.
        name: String,
    },
    /// A scene could not be built.
    #[error("case {case}: the scene cannot be built: {source}")]
    Scene {
        /// Case name.
        case: String,
        /// Why.
        #[source]
        source: SceneError,
    },
    /// Adaptive options out of range.
    #[error("case {case}: {source}")]
    Adaptive {
        /// Case name.
        case: String,
        /// Why.
        #[source]
        source: crate::integrator::adaptive::AdaptiveError,
    },
    /// A step of a reference run failed.
    #[error("case {case}: the reference run with h = {h:.3e} failed: {source}")]
    ReferenceStep {
        /// Case name.
        case: String,
        /// Step size.
        h: f64,
        /// The step error.
        #[source]
        source: StepError,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A plot could not be drawn.
    #[error("plot {path}: {message}")]
    Plot {
        /// The output file.
        path: PathBuf,
        /// The drawing backend's message.
        message: String,
    },
    /// A line of a `results.jsonl` file that is not valid JSON.
    #[error("{}: line {line}: {message}", path.display())]
    ResultLine {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// serde_json's message.
        message: String,
    },
}
