/// A linear solve that failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LinearSolveError {
    /// Every factorization tried hit a zero pivot: the system matrix is singular.
    #[error("system matrix is singular (zero pivot at row {row}, dimension {dim})")]
    Singular {
        /// Row of the zero pivot.
        row: usize,
        /// Matrix dimension.
        dim: usize,
    },
    /// The factorization could not allocate or index its storage.
    #[error("factorization ran out of memory or index range (dimension {dim}, {nnz} nonzeros)")]
    OutOfMemory {
        /// Matrix dimension.
        dim: usize,
        /// Stored nonzeros.
        nnz: usize,
    },
    /// Conjugate gradients did not reach its tolerance.
    #[error("conjugate gradients stopped after {iterations} iterations with relative residual {residual:.3e} > {tolerance:.3e}")]
    CgNotConverged {
        /// Iterations done.
        iterations: usize,
        /// Relative residual reached.
        residual: f64,
        /// Tolerance asked for.
        tolerance: f64,
    },
    /// GMRES did not reach its tolerance within its iteration limit.
    #[error("GMRES stopped after {iterations} iterations with residual {residual:.3e} > {tolerance:.3e}")]
    KrylovNotConverged {
        /// Iterations done (over all restarts).
        iterations: usize,
        /// Residual reached (weighted norm).
        residual: f64,
        /// Tolerance asked for.
        tolerance: f64,
    },
    /// Conjugate gradients met a direction of non-positive curvature: the matrix is not
    /// positive definite (enable projection of the spring Jacobians, or use a direct solver).
    #[error("conjugate gradients broke down at iteration {iteration}: the system matrix is not positive definite")]
    CgBreakdown {
        /// Iteration at which pᵀAp ≤ 0 was found.
        iteration: usize,
    },
    /// The solve produced NaN or infinity although the factorization succeeded: the matrix is
    /// numerically singular.
    #[error("the solve produced a non-finite value: the system matrix (dimension {dim}) is numerically singular")]
    NonFiniteSolution {
        /// Matrix dimension.
        dim: usize,
    },
    /// The matrix contains NaN or infinity.
    #[error("system matrix has a non-finite entry")]
    NonFinite,
}

impl LinearSolveError {
    /// The error of a failed dense block solve whose first row is row `offset` of a matrix of
    /// dimension `dim`.
    pub fn from_block(e: crate::small_dense::SmallSolveError, offset: usize, dim: usize) -> Self {
        match e {
            crate::small_dense::SmallSolveError::Singular { row } => Self::Singular { row: offset + row, dim },
            _ => Self::NonFinite,
        }
    }
}
