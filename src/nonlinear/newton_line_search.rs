//! The line-search globalizations of [`Newton`]: how an iterate moves along the Newton
//! direction under [`Globalization::Merit`], [`Globalization::Projected`] and
//! [`Globalization::Descent`] (the driver, [`super::newton`], decides when each runs; the
//! searches themselves are in [`super::line_search`]).

use super::line_search::{search_descent, search_potential, search_residual, Descent, ARMIJO_C1};
use super::newton::Newton;
use super::{
    Globalization, LinearSolverChoice, NewtonSettings, NonFiniteQuantity, NonlinearError, NonlinearProblem, SolveStats,
};

/// A full Newton step is accepted without a line search when it decreases the residual norm
/// sufficiently, ‖g(v + Δv)‖ ≤ (1 − c₁)·‖g(v)‖ (Armijo on ‖g‖, for which the exact Newton
/// direction always descends; c₁ = [`ARMIJO_C1`]). The potential is searched only when the
/// full step raises the residual: where the problem's Φ is only approximately the potential
/// of g (dampers whose dissipation depends on x), Φ's minimizer along Δv is not g's root, and
/// a Φ search that trims a residual-decreasing step stalled Newton for ten iterations at a time
/// (damped cloth, h = 1/30: 11.4 → 10.9 iterations per step, `examples/newton_counts`).
const LOCAL_CONTRACTION: f64 = 1.0 - ARMIJO_C1;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl Newton {
    /// Descent globalization: a backtracking search on Φ (see [`search_descent`]); leaves the
    /// previous iterate in `trial` and returns the residual norm at the new one.
    pub(super) fn descend<P: NonlinearProblem>(
        &mut self,
        problem: &mut P,
        s: &NewtonSettings,
        r: f64,
        tolerance: f64,
        iteration: usize,
        stats: &mut SolveStats,
    ) -> Result<f64, NonlinearError> {
        let (v, g, dir) = (&self.v, &self.g, &self.dir);
        let found =
            search_descent(problem, v, g, dir, self.phi, &mut self.trial, &mut self.g_trial, s.max_backtracks, stats);
        match found {
            Descent::Accepted { phi, residual } => {
                self.phi = phi;
                std::mem::swap(&mut self.v, &mut self.trial);
                std::mem::swap(&mut self.g, &mut self.g_trial);
                Ok(residual)
            }
            Descent::NonFinite => Err(NonlinearError::NonFinite {
                quantity: NonFiniteQuantity::Potential,
                iteration,
                residual: r,
                tolerance,
            }),
            Descent::Failed => Err(NonlinearError::LineSearchFailed { iteration, residual: r }),
        }
    }

    /// Moves v along dir, globalized as [`Globalization::Merit`] says; leaves the previous
    /// iterate in `trial`, the residual at the new v in `g`, and returns its norm and whether the
    /// step was found by the search on ‖g‖ after the full step failed.
    ///
    /// The full step is evaluated first and accepted when it decreases the residual
    /// sufficiently ([`LOCAL_CONTRACTION`]): merit tests on Φ would only slow it down. Otherwise,
    /// when the problem has a potential Φ, an Armijo search on Φ runs along a
    /// direction that descends Φ — the Newton direction, or, when A is indefinite and that
    /// direction ascends Φ, the direction of the projected (definite) matrix. Everywhere else,
    /// and when Φ cannot resolve the decrease, the search is on ‖g‖.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn update<P: NonlinearProblem>(
        &mut self,
        problem: &mut P,
        s: &NewtonSettings,
        linear: bool,
        r: f64,
        cg_target: f64,
        iteration: usize,
        stats: &mut SolveStats,
    ) -> Result<(f64, bool, bool), NonlinearError> {
        for ((t, vk), dk) in self.trial.iter_mut().zip(&self.v).zip(&self.dir) {
            *t = vk + dk;
        }
        let r_full = problem.residual(&self.trial, &mut self.g_trial);
        stats.residual_evaluations += 1;
        let mut r_new = r_full;
        let mut searched_residual = false;
        let local_phase = r_full <= LOCAL_CONTRACTION * r;
        // A trust region that does not apply to the problem (no potential, or a non-symmetric
        // matrix) falls back to the merit search.
        let searching =
            matches!(s.globalization, Globalization::Merit | Globalization::Projected | Globalization::TrustRegion);
        if searching && !linear && !local_phase {
            let mut full_step = Some(r_full);
            let mut accepted = None;
            if problem.has_potential() {
                let mut slope = dot(&self.g, &self.dir);
                // Projected globalization searches along the definite direction whenever the
                // exact full step is refused: the exact one may descend Φ and still wander.
                let definite_direction = slope >= 0.0 || s.globalization == Globalization::Projected;
                if definite_direction && !s.project_definite {
                    let err = |source| NonlinearError::LinearSolve { source, iteration };
                    if self.system.is_krylov() && self.system.precond_is_definite() {
                        // The preconditioner's factor is of a definite matrix: no new one.
                        self.system.solve_preconditioner(&self.g, &mut self.dir, stats).map_err(err)?;
                    } else {
                        self.ensure_factorization(problem, s, false, true, true, iteration, stats)?;
                        self.system
                            .solve(&self.g, &mut self.dir, &mut self.rhs, &self.cg_weights, cg_target, stats)
                            .map_err(err)?;
                    }
                    slope = dot(&self.g, &self.dir);
                    full_step = None;
                }
                if slope < 0.0 {
                    accepted = search_potential(
                        problem,
                        &self.v,
                        &self.g,
                        &self.dir,
                        full_step,
                        &mut self.trial,
                        &mut self.g_trial,
                        s.max_backtracks,
                        stats,
                    );
                }
            }
            searched_residual = accepted.is_none();
            r_new = match accepted {
                Some(r_accepted) => r_accepted,
                None => search_residual(
                    problem,
                    &self.v,
                    &self.dir,
                    r,
                    full_step,
                    &mut self.trial,
                    &mut self.g_trial,
                    s.max_backtracks,
                    stats,
                ),
            };
        }
        std::mem::swap(&mut self.v, &mut self.trial);
        std::mem::swap(&mut self.g, &mut self.g_trial);
        Ok((r_new, searched_residual, local_phase || linear || !searching))
    }

    /// Projected globalization, global phase: a factorization whose solve gives a direction
    /// of a positive definite matrix — the Krylov preconditioner's factor of the symmetric part
    /// when the exact matrix is non-symmetric and that part is definite (no GMRES is run), else
    /// the problem's projected matrix. Always refactored at the current iterate.
    pub(super) fn factor_projected<P: NonlinearProblem>(
        &mut self,
        problem: &mut P,
        s: &NewtonSettings,
        iteration: usize,
        stats: &mut SolveStats,
    ) -> Result<(), NonlinearError> {
        if !problem.is_symmetric() && s.linear_solver == LinearSolverChoice::Direct {
            self.ensure_factorization(problem, s, false, false, true, iteration, stats)?;
            if self.system.is_krylov() && self.system.precond_is_definite() {
                return Ok(());
            }
        }
        self.ensure_factorization(problem, s, false, true, true, iteration, stats)
    }

    /// Projected globalization, global phase: along the definite direction `dir` (which
    /// descends Φ), the full step when it meets Armijo on Φ, else Armijo backtracking on Φ,
    /// else (Φ cannot resolve the decrease, or no decrease found) backtracking on ‖g‖. Leaves
    /// the previous iterate in `trial` and returns the new residual norm, whether the residual
    /// was searched, and whether the full step was taken.
    pub(super) fn update_projected<P: NonlinearProblem>(
        &mut self,
        problem: &mut P,
        s: &NewtonSettings,
        r: f64,
        stats: &mut SolveStats,
    ) -> (f64, bool, bool) {
        for ((t, vk), dk) in self.trial.iter_mut().zip(&self.v).zip(&self.dir) {
            *t = vk + dk;
        }
        let r_full = problem.residual(&self.trial, &mut self.g_trial);
        stats.residual_evaluations += 1;
        let backtracks = stats.line_search_backtracks;
        let (v, g, dir) = (&self.v, &self.g, &self.dir);
        let mut accepted = None;
        if dot(g, dir) < 0.0 {
            accepted = search_potential(
                problem,
                v,
                g,
                dir,
                Some(r_full),
                &mut self.trial,
                &mut self.g_trial,
                s.max_backtracks,
                stats,
            );
        }
        let searched_residual = accepted.is_none();
        let r_new = accepted.unwrap_or_else(|| {
            search_residual(
                problem,
                v,
                dir,
                r,
                Some(r_full),
                &mut self.trial,
                &mut self.g_trial,
                s.max_backtracks,
                stats,
            )
        });
        let full_step = stats.line_search_backtracks == backtracks;
        std::mem::swap(&mut self.v, &mut self.trial);
        std::mem::swap(&mut self.g, &mut self.g_trial);
        (r_new, searched_residual, full_step)
    }
}
