use std::path::PathBuf;

use stiff::scene::SceneError;

/// Everything that can stop the command-line tool.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A scene file that cannot be read, parsed or built.
    #[error("{}: {source}", file.display())]
    Scene {
        /// The scene file.
        file: PathBuf,
        /// What is wrong.
        source: SceneError,
    },
    /// A scene generated in memory that does not build (bad generator options).
    #[error("{0}")]
    Generated(SceneError),
    /// A scene too large to generate.
    #[error("{0}")]
    Size(#[from] stiff::scene::SizeError),
    /// `--output` names the scene file (possibly through a link): it would be overwritten.
    #[error("--output {} is the scene file {}: writing the report would overwrite the scene", output.display(), scene.display())]
    OutputIsInput {
        /// The scene file.
        scene: PathBuf,
        /// The output file asked for.
        output: PathBuf,
    },
    /// `--budget` with `--solver newton` (Newton runs to convergence, it has no budget).
    #[error("--budget applies to --solver quasi-newton; Newton runs to convergence (see --help)")]
    BudgetWithNewton,
    /// The run stopped early or was not started (limits, a failed step, the energy check).
    #[error(transparent)]
    Run(stiff::scene::RunError),
    /// An error-controlled run stopped; the state is the last accepted one.
    #[error("the adaptive run stopped after {steps} accepted steps: {source}")]
    Adaptive {
        /// Accepted steps.
        steps: usize,
        /// Why it stopped (names the time and, for a too small step, the minimum step).
        source: stiff::integrator::adaptive::AdaptiveError,
    },
    /// An output file that cannot be written.
    #[error("cannot write {}: {source}", file.display())]
    Write {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Serializing the output failed.
    #[error("cannot serialize the output: {0}")]
    Serialize(#[from] serde_json::Error),
    /// The benchmark suite or the stability search failed.
    #[error(transparent)]
    Bench(#[from] stiff::bench::BenchError),
    /// Writing or reading frames failed.
    #[error(transparent)]
    Frames {
        /// What failed.
        #[from]
        source: stiff::frames::FrameError,
    },
    /// Drawing a plot or a picture failed.
    #[error("cannot draw: {message}")]
    Plot {
        /// What failed, with the file.
        message: String,
    },
    /// A recorded motion (`stiff fit --target`) that cannot be read or does not fit the scene.
    #[error("--target: {source}")]
    Target {
        /// What is wrong.
        source: Box<stiff::fit::TargetError>,
    },
    /// `stiff fit --params` names a parameter the scene does not have.
    #[error("--params: {source}\n  valid names for this scene: {valid} (append [] for one value per element)")]
    Params {
        /// What is wrong.
        source: Box<stiff::gradient::GradientError>,
        /// The scene's valid parameter names, comma-separated.
        valid: String,
    },
    /// `stiff fit` with an integrator that has no discrete adjoint.
    #[error("integrator `{integrator}` has no discrete adjoint: pass --integrator backward-euler, bdf2 or implicit-midpoint")]
    NotDifferentiable {
        /// The scene's integrator.
        integrator: String,
    },
    /// A fit whose simulation or minimization failed.
    #[error("fit: {source}")]
    Fit {
        /// What failed.
        source: Box<stiff::fit::FitError>,
    },
    /// A fit that used all its iterations (the values printed are the best found).
    #[error("the fit did not converge in {iterations} L-BFGS iterations ({termination}); raise --max-iterations")]
    FitNotConverged {
        /// Iterations used.
        iterations: u64,
        /// argmin's termination reason.
        termination: String,
    },
    /// stdout was closed by its reader (e.g. `stiff scene cloth | head`): not an error.
    #[error("broken pipe")]
    BrokenPipe,
    /// Writing to stdout failed.
    #[error("cannot write to stdout: {0}")]
    Stdout(std::io::Error),
}

impl CliError {
    /// Wraps an error writing to stdout.
    pub fn stdout(e: std::io::Error) -> Self {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            Self::BrokenPipe
        } else {
            Self::Stdout(e)
        }
    }
}
