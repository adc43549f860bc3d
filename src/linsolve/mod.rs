//! Linear solves of the Newton systems M − a·h·D − b·h²·K.
//!
//! [`SparseDirectSolver`] factorizes with faer (symbolic analysis once per pattern; Cholesky,
//! falling back to LDLᵀ and LU; dense patterns go to [`DenseDirectSolver`], faer's dense
//! Cholesky/LU, reported as [`LinearSolverKind::Dense`]); [`PcgSolver`] iterates with conjugate gradients and a
//! (block-)Jacobi preconditioner when the factor would not fit; [`Gmres`] solves non-symmetric
//! systems with a caller-supplied preconditioner (the Newton driver gives it the Cholesky factor
//! of the symmetric definite approximation). All read a [`CscRef`] in
//! full symmetric storage over the pattern of [`crate::assembly::JacobianPattern`].

mod dense;
mod direct;
mod error;
mod gmres;
mod kronecker;
mod matrix;
mod pcg;
mod preconditioner;

pub use dense::{DenseDirectSolver, DenseFactor};
// The solver's symbolic parameters, for the benchmark of bare faer beside a step (not part of the API).
#[doc(hidden)]
pub use direct::cholesky_symbolic_params;
pub use direct::{Factorization, SparseDirectSolver, DEFAULT_DENSE_FRACTION, DENSE_MIN_DIM};
pub use error::LinearSolveError;
pub use gmres::{Gmres, GmresOutcome};
pub use kronecker::KroneckerSolver;
pub use matrix::CscRef;
pub use pcg::{PcgOutcome, PcgSolver};
pub use preconditioner::Preconditioner;

/// Which linear solver produced a solution.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LinearSolverKind {
    /// Sparse Cholesky LLᵀ (faer, supernodal or simplicial).
    Cholesky,
    /// Sparse LDLᵀ without pivoting (fallback for indefinite symmetric matrices).
    Ldlt,
    /// Sparse LU with partial pivoting (fallback, and for non-symmetric Jacobians).
    Lu,
    /// Preconditioned conjugate gradients on the assembled matrix (no factorization).
    Pcg,
    /// Restarted GMRES on the exact (non-symmetric) system matrix, right-preconditioned by the
    /// Cholesky (or LDLᵀ) factor of its symmetric definite approximation — the default for
    /// springs with exact damper Jacobians (see `crate::force::DampingJacobian`).
    Gmres,
    /// Dense D×D block solves only: every free particle is uncoupled (the diagonal tail of
    /// the Jacobian pattern), so nothing is factorized sparse.
    Dense,
}

impl std::fmt::Display for LinearSolverKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Cholesky => "cholesky",
            Self::Ldlt => "ldlt",
            Self::Lu => "lu",
            Self::Pcg => "pcg",
            Self::Gmres => "gmres",
            Self::Dense => "dense",
        })
    }
}
