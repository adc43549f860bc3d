//! How [`Newton`] gets the factorization each iteration solves with: assembling the
//! problem's matrix, factoring it (exact, projected, or shifted until definite), and keeping
//! it across iterations and solves while the problem's [`super::MatrixKey`] and modified
//! Newton allow (the driver, [`super::newton`], decides when each runs).

use std::time::Instant;

use super::newton::{Newton, KRYLOV_REUSE_ITERATIONS, SHIFTS};
use super::{LinearSolverChoice, MatrixKey, NewtonSettings, NonlinearError, NonlinearProblem, SolveStats};
use crate::linsolve::LinearSolveError;

impl Newton {
    /// True when the held factorization is of this problem's matrix.
    pub(super) fn holds<P: NonlinearProblem>(&self, problem: &P, s: &NewtonSettings, project: bool) -> bool {
        self.system.holds(problem.matrix_key(), project, s.linear_solver, problem.weights())
    }

    /// Writes the problem's matrix at the current iterate.
    pub(super) fn assemble<P: NonlinearProblem>(&mut self, problem: &mut P, project: bool, stats: &mut SolveStats) {
        let start = Instant::now();
        self.system.fit(problem.pattern());
        problem.write_matrix(&self.v, project, self.system.values_mut());
        stats.matrix_assemblies += 1;
        stats.time_assembly += start.elapsed();
    }

    /// Makes a factorization valid for this problem available, reusing the held one when the
    /// problem is linear or modified Newton allows it (never with `force`).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn ensure_factorization<P: NonlinearProblem>(
        &mut self,
        problem: &mut P,
        s: &NewtonSettings,
        linear: bool,
        project: bool,
        force: bool,
        iteration: usize,
        stats: &mut SolveStats,
    ) -> Result<(), NonlinearError> {
        let key = problem.matrix_key();
        let held = self.holds(problem, s, project);
        let krylov_reuse = !force
            && self.system.is_krylov()
            && self.system.last_krylov_iterations() <= KRYLOV_REUSE_ITERATIONS
            && (held
                || (s.modified_newton
                    && s.reuse_step_ratio > 0.0
                    && !self.refactor
                    && self.system.holds_near(key, project, s.linear_solver, problem.weights(), s.reuse_step_ratio)));
        if krylov_reuse && s.modified_newton {
            // Simplified Newton solves with P alone: nothing to rewrite.
            stats.factorization_reuses += 1;
            stats.linear_solver = self.system.kind();
            self.stale = true;
            return Ok(());
        }
        if krylov_reuse {
            // Only A is rewritten, at the current iterate and parameters: GMRES then computes the
            // exact Newton direction with the old factor of P as its preconditioner.
            let start = Instant::now();
            problem.write_matrix(&self.v, project, self.system.krylov_values_mut());
            stats.matrix_assemblies += 1;
            stats.time_assembly += start.elapsed();
            stats.factorization_reuses += 1;
            stats.linear_solver = self.system.kind();
            self.stale = false;
            return Ok(());
        }
        // Modified Newton may also keep a factorization for a nearby key.
        let near = s.modified_newton
            && s.reuse_step_ratio > 0.0
            && !held
            && self.system.holds_near(key, project, s.linear_solver, problem.weights(), s.reuse_step_ratio);
        let reuse = !force
            && ((held && ((linear && s.reuse_linear_factorization) || (s.modified_newton && !self.refactor)))
                || (near && !self.refactor));
        if reuse {
            stats.factorization_reuses += 1;
            stats.linear_solver = self.system.kind();
            self.stale = !held;
            return Ok(());
        }
        self.stale = false;
        self.verified = false;
        self.assemble(problem, project, stats);
        let symmetric = problem.is_symmetric();
        if !symmetric && !project && s.linear_solver == LinearSolverChoice::Direct {
            // Krylov mode, preconditioned by the factor of the symmetric part (A + Aᵀ)/2 (e.g.
            // springs whose exact damper Jacobian is the only non-symmetric part). The exact
            // symmetric part, not the problem's projection: with the projection P⁻¹A lost the
            // compressed springs' curvature, GMRES needed 27 iterations per solve and fell back
            // to LU 42 times on the damped 32×32 cloth, and Newton took 26.2 iterations per
            // step (15.7 with the symmetric part, 2.5× less wall; `examples/newton_counts`).
            let start = Instant::now();
            self.system.symmetric_part_into_precond();
            stats.time_assembly += start.elapsed();
            if self.system.precond_is_symmetric() {
                let result = self.system.factor_preconditioner(key, project, problem.weights(), stats);
                self.refactor = false;
                self.rate = None;
                // Simplified Newton's solves with P are not exact even on a linear problem.
                self.stale = s.modified_newton;
                if s.modified_newton {
                    self.system.report_preconditioner_solves();
                    stats.linear_solver = self.system.kind();
                }
                return result.map(|_| ()).map_err(|source| NonlinearError::LinearSolve { source, iteration });
            }
        }
        // A projected matrix is symmetric even where the exact one is not (the damper's
        // non-symmetric part is left out): Cholesky, not LU (with `projected_newton` on the
        // damped 32×32 cloth, 151 s → 73 s of factorization for 1 s of simulation).
        let symmetric = symmetric || (project && self.system.values_are_symmetric());
        let result = self.system.factor(key, project, s.linear_solver, symmetric, problem.weights(), stats);
        self.refactor = false;
        self.rate = None;
        result.map(|_| ()).map_err(|source| NonlinearError::LinearSolve { source, iteration })
    }

    /// Definite mode: factorizes the exact matrix, else the projected one, else the projected
    /// one shifted by [`SHIFTS`] times its largest diagonal entry, until Cholesky succeeds.
    /// Returns whether the exact matrix was not used.
    pub(super) fn factor_definite<P: NonlinearProblem>(
        &mut self,
        problem: &mut P,
        s: &NewtonSettings,
        iteration: usize,
        stats: &mut SolveStats,
    ) -> Result<bool, NonlinearError> {
        let key = problem.matrix_key();
        let err = |source: LinearSolveError| NonlinearError::LinearSolve { source, iteration };
        for project in [false, true] {
            self.assemble(problem, project, stats);
            let indefinite =
                self.system.factor(key, project, s.linear_solver, true, problem.weights(), stats).map_err(err)?;
            if !indefinite {
                return Ok(project);
            }
        }
        self.factor_shifted(problem, key, s.linear_solver, iteration, stats)?;
        Ok(true)
    }

    /// For a held projected matrix that is indefinite even so (e.g. attractive all-pairs
    /// forces) or singular (a free mode): shifts its diagonal by [`SHIFTS`] times its largest
    /// diagonal entry, refactoring (Cholesky) after each shift, until it is positive definite.
    pub(super) fn factor_shifted<P: NonlinearProblem>(
        &mut self,
        problem: &P,
        key: MatrixKey,
        solver: LinearSolverChoice,
        iteration: usize,
        stats: &mut SolveStats,
    ) -> Result<(), NonlinearError> {
        let err = |source: LinearSolveError| NonlinearError::LinearSolve { source, iteration };
        let scale = self.system.diagonal_scale();
        let mut added = 0.0;
        for mu in SHIFTS {
            let extra = mu * scale - added;
            self.system.shift_diagonal(extra);
            added += extra;
            if !self.system.factor(key, true, solver, true, problem.weights(), stats).map_err(err)? {
                return Ok(());
            }
        }
        Err(NonlinearError::Indefinite { iteration, shift: added })
    }
}
