//! Nonlinear solvers that know no particles and no time: Newton's method (with line searches
//! or a trust region, and factorization reuse) on a [`NonlinearProblem`] — a residual, a system matrix written into
//! a fixed sparse pattern, weights for the norms and optionally a potential.
//!
//! The implicit integrators reach it through a particle adapter
//! ([`crate::integrator::implicit::NewtonProblem`] describes one step's affine maps), the
//! energy minimizers ([`crate::minimize`]) through an energy adapter. Linear solves go to
//! [`crate::linsolve`].
//!
//! Not covered: constrained problems, and problems without an assembled matrix (matrix-free
//! Krylov on a user-supplied product).

mod error;
mod line_search;
mod linear_system;
mod newton;
mod newton_factorization;
mod newton_line_search;
mod problem;
mod quasi_newton;
mod settings;
mod stats;
#[cfg(test)]
mod test_support;
mod trust_region;

pub use error::{CheckedQuantity, NonFiniteQuantity, NonlinearError};
pub use newton::{Newton, CRAWL_LIMIT, GUESS_RESIDUAL_CAP, STEP_CHECK_RTOL};
pub use problem::{AssembledMatrix, MatrixKey, MatrixPattern, NonlinearProblem};
pub use quasi_newton::{InitialHessian, QuasiNewton, QuasiNewtonOutcome, QuasiNewtonSettings, MAX_MEMORY};
pub use settings::{Globalization, LinearSolverChoice, NewtonSettings, PcgOptions};
pub use stats::{ResidualHistory, SolveStats};
