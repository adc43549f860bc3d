use crate::linsolve::LinearSolveError;
use crate::model::SystemError;

/// Why a minimization or gradient-flow step failed. The system is left as it was.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MinimizeError {
    /// A force has no potential energy, so the scene has no energy to minimise.
    #[error("force {force} ('{name}') is not conservative: {reason}")]
    NonConservative {
        /// Index of the force in the system.
        force: usize,
        /// Its name.
        name: String,
        /// Why it does not qualify.
        reason: &'static str,
    },
    /// Newton needs every force's Jacobian.
    #[error("force {force} ('{name}') has no Jacobian, which Newton's method needs (use L-BFGS)")]
    MissingJacobian {
        /// Index of the force in the system.
        force: usize,
        /// Its name.
        name: String,
    },
    /// The energy or a force came out NaN or infinite.
    #[error("iteration {iteration}: the {quantity} is non-finite{}", particle.map(|p| format!(" at particle {p}")).unwrap_or_default())]
    NonFinite {
        /// "energy", "force" or "Hessian".
        quantity: &'static str,
        /// The first particle concerned, when there is one.
        particle: Option<usize>,
        /// Iteration at which it happened (0: the starting point).
        iteration: usize,
    },
    /// The iteration limit was reached with the residual force above the tolerance.
    #[error(
        "{method} stopped after {iterations} iterations with residual force {residual:.3e} > tolerance {tolerance:.3e}"
    )]
    NotConverged {
        /// "L-BFGS", "Newton" or "backward Euler".
        method: &'static str,
        /// Iterations done.
        iterations: usize,
        /// Max-norm of the force on the free particles at the last iterate.
        residual: f64,
        /// The tolerance asked for.
        tolerance: f64,
    },
    /// The line search found no decrease of the energy along a descent direction.
    #[error("{method}: line search failed at iteration {iteration} (residual force {residual:.3e})")]
    LineSearchFailed {
        /// "L-BFGS", "Newton" or "backward Euler".
        method: &'static str,
        /// Iteration at which it failed.
        iteration: usize,
        /// Max-norm of the force on the free particles there.
        residual: f64,
    },
    /// Newton's Hessian stayed indefinite or singular even projected and with its diagonal
    /// shifted by as much as its largest entry.
    #[error("Newton iteration {iteration}: the Hessian is not positive definite even shifted by {shift:.3e}")]
    IndefiniteHessian {
        /// Iteration at which it happened.
        iteration: usize,
        /// The largest diagonal shift tried.
        shift: f64,
    },
    /// An option is out of range.
    #[error("option {name} = {value} must be {requirement}")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// The system is not valid as it is (a force refers to a missing particle, a bad mass).
    #[error(transparent)]
    System(#[from] SystemError),
    /// A linear solve of a Newton step failed.
    #[error(transparent)]
    LinearSolve(#[from] LinearSolveError),
    /// argmin reported an error of its own.
    #[error("argmin: {message}")]
    Solver {
        /// argmin's message.
        message: String,
    },
}
