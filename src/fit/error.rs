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
