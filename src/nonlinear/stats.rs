use std::time::Duration;

use crate::linsolve::LinearSolverKind;

/// Residual norms of the iterations of one solve (the first 32 are kept, without allocating).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResidualHistory {
    values: [f64; 32],
    len: usize,
}

impl Default for ResidualHistory {
    fn default() -> Self {
        Self { values: [0.0; 32], len: 0 }
    }
}

impl ResidualHistory {
    /// Records one residual (beyond 32 only the count grows).
    pub fn push(&mut self, r: f64) {
        if self.len < self.values.len() {
            self.values[self.len] = r;
        }
        self.len += 1;
    }

    /// The recorded residuals, oldest first.
    pub fn as_slice(&self) -> &[f64] {
        &self.values[..self.len.min(self.values.len())]
    }

    /// The last residual recorded, if any was kept.
    pub fn last(&self) -> Option<f64> {
        self.as_slice().last().copied()
    }

    /// How many residuals were recorded (including those beyond the 32 kept).
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Forgets everything.
    pub fn clear(&mut self) {
        self.len = 0;
    }
}

/// What one nonlinear solve did: counts, the residual history and where the time went.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveStats {
    /// Residual evaluations g(v).
    pub residual_evaluations: usize,
    /// System matrices written by the problem.
    pub matrix_assemblies: usize,
    /// Newton iterations (linear solves of the Newton system).
    pub iterations: usize,
    /// Iterations whose matrix was modified to be positive definite (projected or shifted).
    pub projected_iterations: usize,
    /// Numeric factorizations (or, for CG, preconditioner set-ups).
    pub factorizations: usize,
    /// Times a held factorization was reused instead.
    pub factorization_reuses: usize,
    /// Symbolic analyses of the pattern.
    pub symbolic_analyses: usize,
    /// Factorizations that found the matrix not positive definite.
    pub indefinite_fallbacks: usize,
    /// Conjugate-gradient iterations.
    pub cg_iterations: usize,
    /// GMRES iterations (Krylov mode: non-symmetric matrix, factorized definite preconditioner).
    pub krylov_iterations: usize,
    /// GMRES solves that missed their tolerance and fell back to LU on the exact matrix.
    pub krylov_fallbacks: usize,
    /// Line-search backtracks (trial points beyond the first; for the trust region, rejected
    /// steps re-solved in a smaller region).
    pub line_search_backtracks: usize,
    /// The linear solver of the factorization held last.
    pub linear_solver: Option<LinearSolverKind>,
    /// Residual norms: at the initial guess, then after every iteration.
    pub residuals: ResidualHistory,
    /// The residual norm at the last iterate (also beyond the 32 kept in `residuals`).
    pub residual: f64,
    /// The residual tolerance of the last test: atol + rtol·min(‖g₀‖, κ·‖v‖) at the last
    /// iterate (Newton, [`super::GUESS_RESIDUAL_CAP`]), atol + rtol·‖g₀‖ at the guess.
    pub residual_tolerance: f64,
    /// Time spent writing system matrices.
    pub time_assembly: Duration,
    /// Time spent in numeric factorizations.
    pub time_factorization: Duration,
    /// Time spent in triangular solves / CG.
    pub time_solve: Duration,
    /// Solves ended after their first update by the carried contraction, without a residual
    /// at the root ([`super::NewtonSettings::predicted_convergence`]).
    pub predicted_convergences: usize,
}
