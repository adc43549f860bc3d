use crate::linsolve::LinearSolveError;

/// What came out non-finite in a nonlinear solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NonFiniteQuantity {
    /// The residual g(v).
    Residual,
    /// The potential Φ(v).
    Potential,
}

/// What the check of an unconverged (single-iteration) step compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CheckedQuantity {
    /// The potential Φ, which the step must not raise.
    Potential,
    /// The residual norm ‖g‖, which the step must not raise (problems without a potential).
    Residual,
}

impl CheckedQuantity {
    /// "incremental potential" or "residual norm".
    pub fn name(self) -> &'static str {
        match self {
            Self::Potential => "incremental potential",
            Self::Residual => "residual norm",
        }
    }
}

/// Why a nonlinear solve failed. The problem is left at whatever iterate the solver last
/// evaluated; callers restore their own state.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NonlinearError {
    /// The iteration limit was reached above the tolerance.
    #[error("Newton did not converge in {iterations} iterations: residual {residual:.3e} > tolerance {tolerance:.3e}")]
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// Last residual norm.
        residual: f64,
        /// The tolerance it had to reach.
        tolerance: f64,
    },
    /// The residual passed its tolerance but the update test
    /// ([`super::NewtonSettings::update_test`]) did not, up to the iteration limit (or a crawl).
    #[error(
        "Newton did not converge in {iterations} iterations: residual {residual:.3e} passed, \
         but the estimated update error {update:.3e} > update tolerance {update_tolerance:.3e}"
    )]
    UpdateNotConverged {
        /// Iterations done.
        iterations: usize,
        /// Last residual norm (within its tolerance).
        residual: f64,
        /// The update test's estimate of the error left, θ/(1 − θ)·‖Δv‖ (‖Δv‖ when θ ≥ 1).
        update: f64,
        /// What it had to reach: update_atol + update_rtol·‖v‖.
        update_tolerance: f64,
    },
    /// The residual or the potential came out NaN or infinite.
    #[error("iteration {iteration}: the {quantity:?} is non-finite")]
    NonFinite {
        /// Which quantity.
        quantity: NonFiniteQuantity,
        /// Iteration at which it happened (0: the initial guess).
        iteration: usize,
        /// The residual norm there (NaN or infinite for the residual itself).
        residual: f64,
        /// The tolerance of the solve.
        tolerance: f64,
    },
    /// The descent line search found no decrease of the potential.
    #[error("line search failed at iteration {iteration} (residual {residual:.3e})")]
    LineSearchFailed {
        /// Iteration at which it failed.
        iteration: usize,
        /// Residual norm there.
        residual: f64,
    },
    /// The trust region ([`super::Globalization::TrustRegion`]) rejected more steps in a row
    /// than [`super::NewtonSettings::max_backtracks`] allows: the potential did not decrease
    /// even in a region shrunk to `radius`.
    #[error(
        "trust region failed at iteration {iteration}: no step decreased the potential down to radius \
         {radius:.3e} (residual {residual:.3e})"
    )]
    TrustRegionFailed {
        /// Iteration at which it failed.
        iteration: usize,
        /// The last radius tried, in the definite matrix's norm.
        radius: f64,
        /// Residual norm there.
        residual: f64,
    },
    /// The matrix stayed indefinite or singular even projected and shifted (definite mode).
    #[error("iteration {iteration}: the system matrix is not positive definite even shifted by {shift:.3e}")]
    Indefinite {
        /// Iteration at which it happened.
        iteration: usize,
        /// The largest diagonal shift tried.
        shift: f64,
    },
    /// A single-iteration solve ([`super::NewtonSettings::single_iteration`]) produced a point
    /// that raises Φ (or, without a potential, ‖g‖) beyond [`super::Newton`]'s check tolerance,
    /// or a non-finite one: it is not returned as a solution.
    #[error("the one Newton step raised the {} from {before:.6e} to {after:.6e}", quantity.name())]
    StepCheckFailed {
        /// What was compared.
        quantity: CheckedQuantity,
        /// Its value at the initial guess.
        before: f64,
        /// Its value after the step.
        after: f64,
    },
    /// A linear solve failed.
    #[error("iteration {iteration}: {source}")]
    LinearSolve {
        /// The failure.
        source: LinearSolveError,
        /// Iteration at which it happened.
        iteration: usize,
    },
}
