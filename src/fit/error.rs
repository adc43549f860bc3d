use std::path::PathBuf;

use crate::gradient::GradientError;

/// Why a fit failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// A simulation or gradient of the fit failed (at the starting point, or at a trial point
    /// of the line search).
    #[error(transparent)]
    Gradient(#[from] GradientError),
    /// A transform that cannot start from the parameter's current value.
    #[error("parameter `{parameter}` = {value}: {reason}")]
    Transform {
        /// The parameter.
        parameter: String,
        /// Its starting value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// Not one transform per parameter.
    #[error("{expected} transforms expected (one per parameter), {found} given")]
    TransformCount {
        /// Number of parameters.
        expected: usize,
        /// Number given.
        found: usize,
    },
    /// argmin reported an error that is not a failed simulation.
    #[error("L-BFGS: {message}")]
    Solver {
        /// argmin's message.
        message: String,
    },
    /// The least-squares statistics need more observations than parameters, and a
    /// non-singular JᵀJ.
    #[error("standard errors: {reason}")]
    Statistics {
        /// What is missing.
        reason: &'static str,
    },
}

/// Why a recorded motion could not be read or mapped onto a run ([`crate::fit::RecordedMotion`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TargetError {
    /// Listing the directory or reading a file failed (missing, unreadable).
    #[error("{}: {source}", file.display())]
    Io {
        /// The directory or file.
        file: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The directory has no `frame_NNNNN.ply` file.
    #[error("{}: no frame_NNNNN.ply files (write them with `stiff run SCENE --frames DIR`)", dir.display())]
    NoFrames {
        /// The directory.
        dir: PathBuf,
    },
    /// More frame files than allowed.
    #[error("{}: more than {limit} frame files", dir.display())]
    TooManyFrames {
        /// The directory.
        dir: PathBuf,
        /// The limit.
        limit: usize,
    },
    /// A frame file above the size limit.
    #[error("{}: {bytes} bytes, above the limit of {limit} bytes per frame", file.display())]
    FileTooLarge {
        /// The file.
        file: PathBuf,
        /// Its size (or the bytes read when it stopped).
        bytes: u64,
        /// The limit.
        limit: u64,
    },
    /// The frame files together above the size limit.
    #[error("{}: the frame files hold more than {limit} bytes ({bytes} read so far)", dir.display())]
    TotalTooLarge {
        /// The directory.
        dir: PathBuf,
        /// Bytes read when it stopped.
        bytes: u64,
        /// The limit.
        limit: u64,
    },
    /// A frame name that is a directory, a device or a pipe.
    #[error("{}: not a regular file", file.display())]
    NotAFile {
        /// The path.
        file: PathBuf,
    },
    /// A frame file that is not UTF-8 text.
    #[error("{}: not text (an ASCII PLY file is expected)", file.display())]
    NotText {
        /// The file.
        file: PathBuf,
    },
    /// A frame file that is not a PLY frame (names the line).
    #[error(transparent)]
    Frame {
        /// What the PLY reader said.
        source: crate::frames::FrameError,
    },
    /// A frame without particles.
    #[error("{}: the frame has no particles", file.display())]
    NoParticles {
        /// The file.
        file: PathBuf,
    },
    /// A frame with another particle count than the first frame.
    #[error("{}: {found} particles, but the first frame has {first}", file.display())]
    ParticleCountChanges {
        /// The file.
        file: PathBuf,
        /// The first frame's count.
        first: usize,
        /// This frame's count.
        found: usize,
    },
    /// Velocities not one per particle (frames built in memory).
    #[error("{}: {found} velocities for {particles} particles", file.display())]
    VelocityCount {
        /// The file.
        file: PathBuf,
        /// Particles.
        particles: usize,
        /// Velocities.
        found: usize,
    },
    /// A non-finite time or coordinate.
    #[error("{}: {quantity}{} is {value}", file.display(), particle.map_or(String::new(), |p| format!(" of particle {p}")))]
    NonFinite {
        /// The file.
        file: PathBuf,
        /// The particle (None: the frame's time).
        particle: Option<usize>,
        /// "time", "position" or "velocity".
        quantity: &'static str,
        /// The value.
        value: f64,
    },
    /// A frame not later than the one before.
    #[error("{}: time {time} s is not after the previous frame's {previous} s", file.display())]
    TimeNotIncreasing {
        /// The file.
        file: PathBuf,
        /// Its time.
        time: f64,
        /// The previous frame's time.
        previous: f64,
    },
    /// The step size is not positive and finite.
    #[error("step size {h} s is not positive and finite")]
    InvalidStep {
        /// The step size.
        h: f64,
    },
    /// A frame whose particle count is not the system's.
    #[error("{}: {found} particles, but the scene has {expected}", file.display())]
    ParticleCount {
        /// The file.
        file: PathBuf,
        /// The scene's count.
        expected: usize,
        /// The frame's count.
        found: usize,
    },
    /// A frame before the start of the run.
    #[error("{}: time {time} s is before the scene's start time {start} s", file.display())]
    BeforeStart {
        /// The file.
        file: PathBuf,
        /// Its time.
        time: f64,
        /// The run's start.
        start: f64,
    },
    /// A frame time that is not t₀ + n·h.
    #[error("{}: time {time} s is not on the step grid {start} + n·{h} s (record and fit with the same --dt)", file.display())]
    OffGrid {
        /// The file.
        file: PathBuf,
        /// Its time.
        time: f64,
        /// The run's start.
        start: f64,
        /// The step size.
        h: f64,
    },
    /// Two frames observing one step.
    #[error("{}: a second frame at step {step}", file.display())]
    SameStep {
        /// The file.
        file: PathBuf,
        /// The step.
        step: usize,
    },
    /// The run to the last frame needs more steps than allowed.
    #[error("{}: the run to this frame takes {steps} steps, above the limit of {limit}", file.display())]
    TooManySteps {
        /// The file.
        file: PathBuf,
        /// Steps needed.
        steps: f64,
        /// The limit.
        limit: usize,
    },
    /// A planar system, but a frame with a nonzero z.
    #[error("{}: the scene is planar, but the {quantity} of particle {particle} has z = {value}", file.display())]
    NotPlanar {
        /// The file.
        file: PathBuf,
        /// The particle.
        particle: usize,
        /// "position" or "velocity".
        quantity: &'static str,
        /// Its z.
        value: f64,
    },
}
